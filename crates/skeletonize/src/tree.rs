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

/// The root at the body's centre: the node minimising the volume-weighted tree distance
/// to every node (the tree's weighted median: Σ_v volume_v · d(c, v), `d` the length of the
/// tree path), then, where there is one, the branching node where two or more limbs that
/// reach the ground meet (the hips of a biped; the hips or shoulders of a quadruped)
/// nearest to it along the tree. `low[v]` is the lowest point of node v's region along the
/// up axis, and a limb reaches the ground when its lowest point is at most `ground`. Only
/// the nodes connected to `start` take part.
pub(crate) fn centre_root(
    adj: &[Vec<u32>],
    start: usize,
    centre: &[rig_geom::Vec3],
    volume: &[Real],
    low: &[Real],
    ground: Real,
) -> usize {
    let m = adj.len();
    if m == 0 {
        return 0;
    }
    let (order, parent) = rooted(adj, start);
    let len = |a: usize, b: usize| rig_geom::dist(centre[a], centre[b]);
    // Subtree weights and Σ w·d within each subtree, leaves first.
    let mut sub_w = volume.to_vec();
    let mut down = vec![0.0; m];
    for &a in order.iter().rev() {
        let (a, p) = (a as usize, parent[a as usize]);
        if p != u32::MAX {
            let p = p as usize;
            sub_w[p] += sub_w[a];
            down[p] += down[a] + sub_w[a] * len(a, p);
        }
    }
    let total = sub_w[start];
    let mut cost = vec![0.0; m];
    cost[start] = down[start];
    for &a in &order[1..] {
        let (a, p) = (a as usize, parent[a as usize] as usize);
        cost[a] = cost[p] + len(a, p) * (total - 2.0 * sub_w[a]);
    }
    let reached: Vec<usize> = order.iter().map(|&a| a as usize).collect();
    let centroid = reached
        .iter()
        .copied()
        .min_by(|&a, &b| cost[a].total_cmp(&cost[b]).then(a.cmp(&b)))
        .unwrap_or(start);

    // Tree distance from the centroid, and the lowest point in each direction from a node.
    let (c_order, c_parent) = rooted(adj, centroid);
    let mut dist_c = vec![Real::INFINITY; m];
    dist_c[centroid] = 0.0;
    for &a in &c_order[1..] {
        let (a, p) = (a as usize, c_parent[a as usize] as usize);
        dist_c[a] = dist_c[p] + len(a, p);
    }
    let mut sub_low = low.to_vec();
    for &a in c_order.iter().rev() {
        let p = c_parent[a as usize];
        if p != u32::MAX {
            sub_low[p as usize] = sub_low[p as usize].min(sub_low[a as usize]);
        }
    }
    // The lowest point outside each node's subtree (hung from the centroid).
    let mut out_low = vec![Real::INFINITY; m];
    for &a in &c_order {
        let a = a as usize;
        let kids: Vec<usize> =
            adj[a].iter().map(|&b| b as usize).filter(|&b| c_parent[b] == a as u32).collect();
        for &k in &kids {
            let others =
                kids.iter().filter(|&&o| o != k).map(|&o| sub_low[o]).fold(low[a], Real::min);
            out_low[k] = out_low[a].min(others);
        }
    }
    let legs = |a: usize| -> usize {
        adj[a]
            .iter()
            .map(|&b| b as usize)
            .filter(|&b| {
                let l = if c_parent[b] == a as u32 { sub_low[b] } else { out_low[a] };
                l <= ground
            })
            .count()
    };
    reached
        .iter()
        .copied()
        .filter(|&a| adj[a].len() >= 3 && legs(a) >= 2)
        .min_by(|&a, &b| dist_c[a].total_cmp(&dist_c[b]).then(a.cmp(&b)))
        .unwrap_or(centroid)
}

/// Tree adjacency (sorted) from the parent links of the nodes still alive.
pub(crate) fn adjacency(parent: &[u32], removed: &[bool]) -> Vec<Vec<u32>> {
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); parent.len()];
    for (a, &p) in parent.iter().enumerate() {
        if !removed[a] && p != u32::MAX {
            adj[a].push(p);
            adj[p as usize].push(a as u32);
        }
    }
    for l in &mut adj {
        l.sort_unstable();
    }
    adj
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stick figure, y up: pelvis 1 with legs (2, 3 → feet at y = 0) and a spine to the
    /// chest 4, arms 5, 6, neck 7. Node 0 is the head, the heaviest region (a big head).
    #[test]
    fn the_root_goes_to_the_hips_not_the_heavy_head() {
        let centre = [
            [0.0, 2.0, 0.0],  // 0 head top
            [0.0, 1.0, 0.0],  // 1 pelvis
            [-0.2, 0.0, 0.0], // 2 left foot
            [0.2, 0.0, 0.0],  // 3 right foot
            [0.0, 1.5, 0.0],  // 4 chest
            [-0.6, 1.5, 0.0], // 5 left hand
            [0.6, 1.5, 0.0],  // 6 right hand
            [0.0, 1.7, 0.0],  // 7 neck
        ];
        let edges = [[0, 7], [7, 4], [4, 5], [4, 6], [4, 1], [1, 2], [1, 3]];
        let mut adj = vec![Vec::new(); 8];
        for [a, b] in edges {
            adj[a].push(b as u32);
            adj[b].push(a as u32);
        }
        let volume = [5.0, 3.0, 0.5, 0.5, 4.0, 0.3, 0.3, 0.5];
        let low: Vec<Real> = centre.iter().map(|c| c[1] - 0.05).collect();
        assert_eq!(root_by_volume(&volume), 0);
        assert_eq!(centre_root(&adj, 0, &centre, &volume, &low, 0.15), 1);
        // With no limb reaching the ground (it lies along z): the weighted centre, the
        // chest (Σ w·d = 5.98 there, 6.6 at the neck, 9.0 at the pelvis).
        let flat: Vec<Real> = centre.iter().map(|c| c[2] - 0.05).collect();
        assert_eq!(centre_root(&adj, 3, &centre, &volume, &flat, -1.0), 4);
    }
}
