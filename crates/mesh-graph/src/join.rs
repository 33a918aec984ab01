//! Joining components: the Euclidean minimum spanning tree of the components, where two
//! components are as far apart as their closest vertex pair.
//!
//! Borůvka rounds: every component except the largest finds its closest vertex outside
//! itself (a kd-tree query per vertex; small components filter a global tree, large ones
//! query a tree of everything else), and those pairs are added, shortest first, as
//! joining edges. Each such pair is a minimum-spanning-tree edge, and every round at least
//! halves the number of components, so the whole is O(n log² n) and never looks at all
//! pairs.

use petgraph::unionfind::UnionFind;
use rig_geom::{KdTree, Real, Vec3};

/// Components at most this large filter the global tree instead of building their own.
const SMALL: usize = 4096;

#[derive(Debug)]
pub(crate) struct Joined {
    pub edges: Vec<[u32; 2]>,
    pub components_before: usize,
}

pub(crate) fn join_components(positions: &[Vec3], edges: &[[u32; 2]]) -> Joined {
    let n = positions.len();
    let mut uf = UnionFind::<u32>::new(n);
    for &[a, b] in edges {
        uf.union(a, b);
    }
    let mut out = Vec::new();
    let mut components_before = None;
    // Built when there is something to join (most meshes are one component).
    let mut global: Option<KdTree> = None;
    loop {
        // Label components 0.. in order of their lowest vertex.
        let mut label = vec![u32::MAX; n];
        let mut root_label = vec![u32::MAX; n];
        let mut count = 0u32;
        for v in 0..n {
            let r = uf.find_mut(v as u32) as usize;
            if root_label[r] == u32::MAX {
                root_label[r] = count;
                count += 1;
            }
            label[v] = root_label[r];
        }
        components_before.get_or_insert(count as usize);
        if count <= 1 {
            break;
        }
        let tree = global.get_or_insert_with(|| KdTree::new(positions));
        let mut members: Vec<Vec<u32>> = vec![Vec::new(); count as usize];
        for v in 0..n {
            members[label[v] as usize].push(v as u32);
        }
        let largest =
            (0..members.len()).max_by_key(|&c| (members[c].len(), usize::MAX - c)).unwrap();
        let mut candidates: Vec<(Real, u32, u32)> = Vec::new();
        for (c, verts) in members.iter().enumerate() {
            if c == largest {
                continue;
            }
            let c32 = c as u32;
            let mut best: Option<(Real, u32, u32)> = None;
            let small_tree;
            let (query_tree, filter_own) = if verts.len() <= SMALL {
                (&*tree, true)
            } else {
                let others: Vec<u32> =
                    (0..n as u32).filter(|&j| label[j as usize] != c32).collect();
                small_tree = KdTree::with_subset(positions, others);
                (&small_tree, false)
            };
            for &v in verts {
                let bound = best.map_or(Real::INFINITY, |b| b.0);
                let hit = query_tree.nearest_within(positions[v as usize], bound, |j| {
                    !filter_own || label[j as usize] != c32
                });
                if let Some((j, d2)) = hit {
                    let cand = (d2, v.min(j), v.max(j));
                    if best.is_none_or(|b| cand < b) {
                        best = Some(cand);
                    }
                }
            }
            candidates.extend(best);
        }
        candidates.sort_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
        for (_, a, b) in candidates {
            if uf.union(a, b) {
                out.push([a, b]);
            }
        }
    }
    Joined { edges: out, components_before: components_before.unwrap_or(0) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chain_of_islands_is_joined_by_closest_pairs() {
        // Islands at x = 0, 10, 12 (each two points joined by an edge).
        let p = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [10.0, 0.0, 0.0],
            [11.0, 0.0, 0.0],
            [12.5, 0.0, 0.0],
            [13.0, 0.0, 0.0],
        ];
        let e = vec![[0, 1], [2, 3], [4, 5]];
        let j = join_components(&p, &e);
        assert_eq!(j.components_before, 3);
        let mut got = j.edges.clone();
        got.sort();
        assert_eq!(got, vec![[1, 2], [3, 4]]);
    }

    #[test]
    fn isolated_vertices_are_joined_too() {
        let p = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [5.0, 0.0, 0.0]];
        let j = join_components(&p, &[[0, 1]]);
        assert_eq!(j.edges, vec![[1, 2]]);
    }
}
