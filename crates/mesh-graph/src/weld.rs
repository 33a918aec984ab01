//! Welding coinciding positions.

use petgraph::unionfind::UnionFind;
use rig_geom::{KdTree, Real, Vec3};

/// A map from input points to unique points, in order of first occurrence.
#[derive(Debug)]
pub(crate) struct Welded {
    pub unique: Vec<Vec3>,
    pub id_of: Vec<u32>,
}

fn key(p: &Vec3) -> [u64; 3] {
    // +0.0 turns -0.0 into 0.0: equal values are the same position.
    p.map(|c| (c + 0.0).to_bits())
}

/// Merges positions that are exactly equal. (By sorting the positions' bits with their
/// indices: a third of the time a hash map took on koala_1600k's 800k points.)
pub(crate) fn exact(points: &[Vec3]) -> Welded {
    let n = points.len();
    let mut sorted: Vec<([u64; 3], u32)> =
        points.iter().enumerate().map(|(i, p)| (key(p), i as u32)).collect();
    sorted.sort_unstable();
    // Each point's first equal point (equal keys sort by index, the first first).
    let mut first = vec![0u32; n];
    for run in sorted.chunk_by(|a, b| a.0 == b.0) {
        for &(_, i) in run {
            first[i as usize] = run[0].1;
        }
    }
    let mut unique = Vec::with_capacity(n);
    let mut id_of = vec![0u32; n];
    for i in 0..n {
        let f = first[i] as usize;
        id_of[i] = if f == i {
            unique.push(points[i]);
            (unique.len() - 1) as u32
        } else {
            id_of[f]
        };
    }
    Welded { unique, id_of }
}

/// Merges points within `tol` of each other (transitively); each merged group takes the
/// position of its lowest-index point. `tol == 0` is the identity.
pub(crate) fn within(points: &[Vec3], tol: Real) -> Welded {
    let n = points.len();
    if tol <= 0.0 || n == 0 {
        return Welded { unique: points.to_vec(), id_of: (0..n as u32).collect() };
    }
    let pairs = close_pairs(points, tol).unwrap_or_else(|| {
        // Cells too small for the coordinates' range: radius queries over the cores.
        let tree = KdTree::new(points);
        let later = rig_geom::par::map(n, &|i| {
            let mut close = Vec::new();
            tree.within_radius(points[i], tol, |j, _| {
                if j as usize > i {
                    close.push((i as u32, j));
                }
            });
            close
        });
        later.into_iter().flatten().collect()
    });
    merge(points, &pairs)
}

/// Merges the points of each pair (transitively); each merged group takes the position of
/// its lowest-index point.
pub(crate) fn merge(points: &[Vec3], pairs: &[(u32, u32)]) -> Welded {
    let n = points.len();
    if pairs.is_empty() {
        return Welded { unique: points.to_vec(), id_of: (0..n as u32).collect() };
    }
    // The sets do not depend on the order of the unions.
    let mut uf = UnionFind::<u32>::new(n);
    for &(i, j) in pairs {
        uf.union(i, j);
    }
    // Representative = lowest index of each set.
    let mut rep_low = vec![u32::MAX; n];
    for i in 0..n {
        let r = uf.find_mut(i as u32) as usize;
        rep_low[r] = rep_low[r].min(i as u32);
    }
    let mut new_id = vec![u32::MAX; n];
    let mut unique = Vec::new();
    let id_of = (0..n)
        .map(|i| {
            let low = rep_low[uf.find_mut(i as u32) as usize] as usize;
            if new_id[low] == u32::MAX {
                new_id[low] = unique.len() as u32;
                unique.push(points[low]);
            }
            new_id[low]
        })
        .collect();
    Welded { unique, id_of }
}

/// Every pair (i, j), i < j, of points at most `tol` apart. The points are sorted by their
/// cell of side just over `tol` (a close pair's cells differ by at most one along each
/// axis); each cell is checked against itself and the 13 neighbouring cells that sort
/// after it, found by one cursor per neighbour that only moves forward (adding an offset
/// keeps the cells' order). On koala_1600k's 800k points this replaced a k-d tree and a
/// radius query per point. `None` when a cell index would not fit (or a coordinate is not
/// finite).
pub(crate) fn close_pairs(points: &[Vec3], tol: Real) -> Option<Vec<(u32, u32)>> {
    let h = tol * (1.0 + 1e-6);
    let limit = (1u64 << 52) as Real;
    let mut cells: Vec<([i64; 3], u32)> = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        let c = p.map(|x| (x / h).floor());
        if !c.iter().all(|x| x.abs() < limit) {
            return None;
        }
        cells.push((c.map(|x| x as i64), i as u32));
    }
    cells.sort_unstable();
    let runs: Vec<&[([i64; 3], u32)]> = cells.chunk_by(|a, b| a.0 == b.0).collect();
    let mut offsets = Vec::with_capacity(13);
    for dx in -1..=1i64 {
        for dy in -1..=1i64 {
            for dz in -1..=1i64 {
                if [dx, dy, dz] > [0, 0, 0] {
                    offsets.push([dx, dy, dz]);
                }
            }
        }
    }
    let tol2 = tol * tol;
    let mut pairs = Vec::new();
    let mut check = |a: u32, b: u32| {
        if rig_geom::dist2(points[a as usize], points[b as usize]) <= tol2 {
            pairs.push((a.min(b), a.max(b)));
        }
    };
    let mut cursor = vec![0usize; offsets.len()];
    for run in &runs {
        let key = run[0].0;
        for (k, a) in run.iter().enumerate() {
            for b in &run[k + 1..] {
                check(a.1, b.1);
            }
        }
        for (o, off) in offsets.iter().enumerate() {
            let target = [key[0] + off[0], key[1] + off[1], key[2] + off[2]];
            while cursor[o] < runs.len() && runs[cursor[o]][0].0 < target {
                cursor[o] += 1;
            }
            if let Some(other) = runs.get(cursor[o]).filter(|r| r[0].0 == target) {
                for a in run.iter() {
                    for b in other.iter() {
                        check(a.1, b.1);
                    }
                }
            }
        }
    }
    Some(pairs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_merges_equal_values_including_signed_zero() {
        let w = exact(&[[0.0, 1.0, 2.0], [-0.0, 1.0, 2.0], [0.0, 1.0, 2.0000001]]);
        assert_eq!(w.id_of, vec![0, 0, 1]);
        assert_eq!(w.unique.len(), 2);
    }

    /// The cell sweep finds the same close pairs as radius queries, on points clustered
    /// so that cells hold several and neighbouring cells both hold points.
    #[test]
    fn the_cell_sweep_finds_every_close_pair() {
        let mut state = 7u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as Real / (1u64 << 53) as Real
        };
        let tol = 0.01;
        let mut pts: Vec<Vec3> = Vec::new();
        for _ in 0..400 {
            let c = [next() - 0.5, next() - 0.5, next() - 0.5];
            for _ in 0..4 {
                pts.push([0, 1, 2].map(|k| c[k] + 0.02 * (next() - 0.5)));
            }
        }
        let mut sweep = close_pairs(&pts, tol).unwrap();
        sweep.sort_unstable();
        let tree = KdTree::new(&pts);
        let mut queries = Vec::new();
        for (i, p) in pts.iter().enumerate() {
            tree.within_radius(*p, tol, |j, _| {
                if j as usize > i {
                    queries.push((i as u32, j));
                }
            });
        }
        queries.sort_unstable();
        assert!(queries.len() > 100, "{} pairs", queries.len());
        assert_eq!(sweep, queries);
        assert!(close_pairs(&[[1e300, 0.0, 0.0]], 1e-6).is_none());
    }

    #[test]
    fn tolerance_merges_close_points_to_the_first() {
        let pts = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1e-9, 0.0, 0.0], [1.0, 1e-9, 0.0]];
        let w = within(&pts, 1e-6);
        assert_eq!(w.id_of, vec![0, 1, 0, 1]);
        assert_eq!(w.unique, vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]);
    }
}
