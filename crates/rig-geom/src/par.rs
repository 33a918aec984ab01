//! Index-parallel maps over the cores (`std::thread::scope`, no pool): contiguous blocks,
//! one per core, so that the result is the same for any thread count as long as each
//! value depends on its index only.

use std::sync::atomic::{AtomicUsize, Ordering};

/// Below this many indices per extra thread, a thread costs more than it saves.
const MIN_PER_THREAD: usize = 2048;

/// `0..n` cut into contiguous blocks, one per core (fewer for small `n`), in order.
fn ranges(n: usize) -> impl Iterator<Item = std::ops::Range<usize>> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .min(n / MIN_PER_THREAD + 1)
        .max(1);
    let block = n.div_ceil(threads).max(1);
    (0..threads).map(move |t| (t * block).min(n)..((t + 1) * block).min(n))
}

/// `f(i)` for every `i < n`, in order.
pub fn map<T: Send>(n: usize, f: &(dyn Fn(usize) -> T + Sync)) -> Vec<T> {
    map_with(n, &|| (), &|i, _: &mut ()| f(i), &mut |_| {})
}

/// Like [`map`]; for 20,000 indices or more, `progress` hears the fraction done about every
/// 20 ms, on the calling thread.
pub fn map_reporting<T: Send>(
    n: usize,
    f: &(dyn Fn(usize) -> T + Sync),
    progress: &mut dyn FnMut(f64),
) -> Vec<T> {
    map_with(n, &|| (), &|i, _: &mut ()| f(i), progress)
}

/// Like [`map_reporting`], with a state each worker starts from `init()` and hands from
/// one index to the next in increasing order (a scratch buffer, a search's warm start):
/// `f` must return the same value whatever the state, or the result depends on the thread
/// count.
pub fn map_with<T: Send, S>(
    n: usize,
    init: &(dyn Fn() -> S + Sync),
    f: &(dyn Fn(usize, &mut S) -> T + Sync),
    progress: &mut dyn FnMut(f64),
) -> Vec<T> {
    let done = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        let parts: Vec<_> = ranges(n)
            .map(|range| {
                let done = &done;
                scope.spawn(move || {
                    let mut out = Vec::with_capacity(range.len());
                    let mut state = init();
                    for i in range {
                        out.push(f(i, &mut state));
                        if i % 256 == 255 {
                            done.fetch_add(256, Ordering::Relaxed);
                        }
                    }
                    out
                })
            })
            .collect();
        // Small inputs finish well under a second: no polling (and no latency from it).
        while n >= 20_000 && parts.iter().any(|h| !h.is_finished()) {
            progress(done.load(Ordering::Relaxed) as f64 / n as f64);
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        progress(1.0);
        let mut out = Vec::with_capacity(n);
        for h in parts {
            out.extend(h.join().expect("a worker thread panicked"));
        }
        out
    })
}

/// `f` of each of one contiguous block of `0..n` per core, in order (for work that folds a
/// block into one value: a set, a sum).
pub fn blocks<T: Send>(n: usize, f: &(dyn Fn(std::ops::Range<usize>) -> T + Sync)) -> Vec<T> {
    std::thread::scope(|scope| {
        let parts: Vec<_> = ranges(n).map(|range| scope.spawn(move || f(range))).collect();
        parts.into_iter().map(|h| h.join().expect("a worker thread panicked")).collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_cover_the_range_in_order() {
        for n in [0, 1, 5000, 100_000] {
            let parts = blocks(n, &|r| r);
            let mut next = 0;
            for r in parts {
                assert_eq!(r.start, next);
                next = r.end;
            }
            assert_eq!(next, n);
        }
    }

    #[test]
    fn map_keeps_index_order_and_state_is_per_worker() {
        let n = 10_000;
        assert_eq!(map(n, &|i| i * 2), (0..n).map(|i| i * 2).collect::<Vec<_>>());
        // Each worker counts its own calls: the counts restart at every block.
        let counts = map_with(
            n,
            &|| 0usize,
            &|_, c| {
                *c += 1;
                *c
            },
            &mut |_| {},
        );
        assert_eq!(counts.len(), n);
        assert_eq!(counts[0], 1);
        assert!(counts.windows(2).all(|w| w[1] == w[0] + 1 || w[1] == 1));
        assert!(map(0, &|i| i).is_empty());
    }
}
