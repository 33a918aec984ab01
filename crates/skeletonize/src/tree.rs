//! Steps 4–5: the root, and the tree over the curve skeleton — a maximum spanning tree
//! whose edges weigh by the smaller of their two regions, so a loop (genus > 0) is cut at
//! its least important edge.

use std::collections::VecDeque;

use petgraph::unionfind::UnionFind;
use rig_geom::Real;

/// The node whose region has the largest volume (the paper's root; the lowest index among
/// equals).
pub(crate) fn root_by_volume(volume: &[Real]) -> usize {
    (0..volume.len()).max_by(|&a, &b| volume[a].total_cmp(&volume[b]).then(b.cmp(&a))).unwrap_or(0)
}

/// A spanning tree of the curve skeleton: each node's tree neighbours (sorted) and the
/// curve edges left out (loops cut).
pub(crate) struct SpanningTree {
    pub adj: Vec<Vec<u32>>,
    pub cut: Vec<[u32; 2]>,
}

/// The maximum spanning tree of `edges` over nodes with these `members`, an edge weighing
/// the smaller of its two regions (ties by node index).
pub(crate) fn spanning_tree(edges: &[[u32; 2]], members: &[Vec<u32>]) -> SpanningTree {
    let m = members.len();
    let mut weighted: Vec<(usize, u32, u32)> = edges
        .iter()
        .map(|&[a, b]| {
            (members[a as usize].len().min(members[b as usize].len()), a.min(b), a.max(b))
        })
        .collect();
    weighted.sort_by(|x, y| y.0.cmp(&x.0).then((x.1, x.2).cmp(&(y.1, y.2))));
    let mut uf = UnionFind::<u32>::new(m);
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); m];
    let mut cut = Vec::new();
    for &(_, a, b) in &weighted {
        if uf.union(a, b) {
            adj[a as usize].push(b);
            adj[b as usize].push(a);
        } else {
            cut.push([a, b]);
        }
    }
    for l in &mut adj {
        l.sort_unstable();
    }
    SpanningTree { adj, cut }
}

/// The tree hung from `root`: nodes in breadth-first order and each node's parent
/// (`u32::MAX` for the root and for nodes it does not reach).
pub(crate) fn rooted(adj: &[Vec<u32>], root: usize) -> (Vec<u32>, Vec<u32>) {
    let m = adj.len();
    let mut order: Vec<u32> = Vec::with_capacity(m);
    let mut parent = vec![u32::MAX; m];
    let mut seen = vec![false; m];
    let mut queue = VecDeque::from([root as u32]);
    seen[root] = true;
    while let Some(a) = queue.pop_front() {
        order.push(a);
        for &b in &adj[a as usize] {
            if !seen[b as usize] {
                seen[b as usize] = true;
                parent[b as usize] = a;
                queue.push_back(b);
            }
        }
    }
    (order, parent)
}
