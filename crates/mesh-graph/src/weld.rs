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
    let tree = KdTree::new(points);
    // The close pairs over the cores; the sets do not depend on the order of the unions.
    let later = rig_geom::par::map(n, &|i| {
        let mut close = Vec::new();
        tree.within_radius(points[i], tol, |j, _| {
            if j as usize > i {
                close.push(j);
            }
        });
        close
    });
    let mut uf = UnionFind::<u32>::new(n);
    let mut any = false;
    for (i, close) in later.into_iter().enumerate() {
        for j in close {
            uf.union(i as u32, j);
            any = true;
        }
    }
    if !any {
        return Welded { unique: points.to_vec(), id_of: (0..n as u32).collect() };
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_merges_equal_values_including_signed_zero() {
        let w = exact(&[[0.0, 1.0, 2.0], [-0.0, 1.0, 2.0], [0.0, 1.0, 2.0000001]]);
        assert_eq!(w.id_of, vec![0, 0, 1]);
        assert_eq!(w.unique.len(), 2);
    }

    #[test]
    fn tolerance_merges_close_points_to_the_first() {
        let pts = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1e-9, 0.0, 0.0], [1.0, 1e-9, 0.0]];
        let w = within(&pts, 1e-6);
        assert_eq!(w.id_of, vec![0, 1, 0, 1]);
        assert_eq!(w.unique, vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]);
    }
}
