//! Edges, components, boundary and non-manifold counts of a triangle list.

use petgraph::unionfind::UnionFind;
use rig_ir::TopologyCounts;

/// Unique undirected edges `[a, b]`, `a < b`, sorted.
pub(crate) fn unique_edges(triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let mut e = sorted_half_edge_keys(triangles);
    e.dedup();
    e.into_iter().map(unkey).collect()
}

/// A counting sort: the values of `items` grouped by their bucket (below `n`), in the
/// order they come within each bucket, and where each bucket starts (`n + 1` offsets).
/// `items` is walked twice: once to count, once to place.
pub(crate) fn bucketed<T: Copy + Default, I: Iterator<Item = (u32, T)>>(
    n: usize,
    items: impl Fn() -> I,
) -> (Vec<u32>, Vec<T>) {
    let mut start = vec![0u32; n + 1];
    for (b, _) in items() {
        start[b as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut next = start.clone();
    let mut values = vec![T::default(); start[n] as usize];
    for (b, x) in items() {
        values[next[b as usize] as usize] = x;
        next[b as usize] += 1;
    }
    (start, values)
}

/// Every half-edge as a key (`min << 32 | max`; none for a repeated corner), sorted: a
/// counting sort by the lower vertex, then each vertex's few keys sorted — linear, where
/// sorting koala_1600k's 4.8 million keys by comparison took a tenth of a second a time.
fn sorted_half_edge_keys(triangles: &[[u32; 3]]) -> Vec<u64> {
    let n = triangles.iter().flatten().max().map_or(0, |&m| m as usize + 1);
    let (start, mut keys) = bucketed(n, || {
        triangles.iter().flat_map(|&t| {
            (0..3).filter_map(move |k| {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                (a != b).then(|| (a.min(b), ((a.min(b) as u64) << 32) | a.max(b) as u64))
            })
        })
    });
    for w in start.windows(2) {
        keys[w[0] as usize..w[1] as usize].sort_unstable();
    }
    keys
}

/// Whether each triangle (over `n` vertices) has the same corners as an earlier one, in
/// any order. Bucketed by the lowest corner and sorted within each bucket (linear; a hash
/// set of koala_1600k's 1.6 million triangles took three times as long).
pub(crate) fn repeats(n: usize, triangles: &[[u32; 3]]) -> Vec<bool> {
    let (start, mut bucket) = bucketed(n, || {
        triangles.iter().enumerate().map(|(i, t)| {
            let mut k = *t;
            k.sort_unstable();
            (k[0], ([k[1], k[2]], i as u32))
        })
    });
    let mut repeated = vec![false; triangles.len()];
    for w in start.windows(2) {
        let b = &mut bucket[w[0] as usize..w[1] as usize];
        b.sort_unstable();
        for run in b.chunk_by(|x, y| x.0 == y.0) {
            for &(_, i) in &run[1..] {
                repeated[i as usize] = true;
            }
        }
    }
    repeated
}

fn unkey(k: u64) -> [u32; 2] {
    [(k >> 32) as u32, k as u32]
}

/// Counts of a triangle mesh over `n` vertices. Components are those of the triangles;
/// vertices no triangle uses are counted apart, not as components.
pub fn topology_counts(n: usize, triangles: &[[u32; 3]]) -> TopologyCounts {
    let keys = sorted_half_edge_keys(triangles);
    let (mut edges, mut boundary, mut nonmanifold) = (0u64, 0u64, 0u64);
    let mut i = 0;
    while i < keys.len() {
        let mut j = i + 1;
        while j < keys.len() && keys[j] == keys[i] {
            j += 1;
        }
        edges += 1;
        match j - i {
            1 => boundary += 1,
            2 => {}
            _ => nonmanifold += 1,
        }
        i = j;
    }
    let mut used = vec![false; n];
    let mut uf = UnionFind::<u32>::new(n);
    for t in triangles {
        for &v in t {
            used[v as usize] = true;
        }
        uf.union(t[0], t[1]);
        uf.union(t[1], t[2]);
    }
    let mut roots = vec![false; n];
    let mut components = 0u64;
    for v in 0..n {
        if used[v] {
            let r = uf.find_mut(v as u32) as usize;
            if !roots[r] {
                roots[r] = true;
                components += 1;
            }
        }
    }
    let unreferenced = used.iter().filter(|&&u| !u).count() as u64;
    TopologyCounts {
        vertices: n as u64,
        triangles: triangles.len() as u64,
        edges,
        components,
        boundary_edges: boundary,
        nonmanifold_edges: nonmanifold,
        unreferenced_vertices: unreferenced,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bucketed sort gives what a comparison sort gives; a repeat is any triangle with
    /// an earlier one's corners, in any order or orientation, and the first one stays.
    #[test]
    fn bucketed_keys_and_repeats_match_the_obvious_ones() {
        let mut t = Vec::new();
        let mut x = 7u64;
        for _ in 0..2000 {
            let mut c = [0u32; 3];
            for v in &mut c {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                *v = (x >> 33) as u32 % 40;
            }
            t.push(c);
        }
        let mut keys = Vec::new();
        for c in &t {
            for k in 0..3 {
                let (a, b) = (c[k], c[(k + 1) % 3]);
                if a != b {
                    keys.push(((a.min(b) as u64) << 32) | a.max(b) as u64);
                }
            }
        }
        keys.sort_unstable();
        assert_eq!(sorted_half_edge_keys(&t), keys);
        let proper: Vec<[u32; 3]> =
            t.into_iter().filter(|c| c[0] != c[1] && c[1] != c[2] && c[0] != c[2]).collect();
        let mut seen = std::collections::HashSet::new();
        let obvious: Vec<bool> = proper
            .iter()
            .map(|c| {
                let mut k = *c;
                k.sort_unstable();
                !seen.insert(k)
            })
            .collect();
        assert!(obvious.iter().any(|&r| r), "the sample has repeats");
        assert_eq!(repeats(40, &proper), obvious);
    }

    #[test]
    fn tetrahedron_is_closed_and_manifold() {
        let t = [[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]];
        let c = topology_counts(4, &t);
        assert_eq!((c.edges, c.boundary_edges, c.nonmanifold_edges, c.components), (6, 0, 0, 1));
    }

    #[test]
    fn fin_edge_is_nonmanifold_and_islands_count() {
        // three triangles on edge (0,1), plus a separate triangle and an unused vertex
        let t = [[0, 1, 2], [1, 0, 3], [0, 1, 4], [5, 6, 7]];
        let c = topology_counts(9, &t);
        assert_eq!(c.nonmanifold_edges, 1);
        assert_eq!(c.components, 2);
        assert_eq!(c.unreferenced_vertices, 1);
        assert_eq!(c.boundary_edges, 6 + 3);
    }
}
