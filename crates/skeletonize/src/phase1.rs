//! Phase 1: every edge of the contracted mesh shorter than a ratio of the median
//! contracted edge length is merged — its ends are the same control point.

use petgraph::unionfind::UnionFind;
use rig_geom::{dist, Real, Vec3};

use crate::embed::centroid;

/// Phase 1 on one mesh: nodes are the classes of edges shorter than `ratio` × the median
/// contracted edge length.
pub(crate) struct Phase1 {
    pub threshold: Real,
    pub merges: u64,
    pub node_of: Vec<u32>,
    pub members: Vec<Vec<u32>>,
    pub pos: Vec<Vec3>,
    pub edges: Vec<[u32; 2]>,
    pub faces: Vec<[u32; 3]>,
}

pub(crate) fn phase1(cpos: &[Vec3], edges: &[[u32; 2]], tris: &[[u32; 3]], ratio: Real) -> Phase1 {
    let n = cpos.len();
    let mut lengths: Vec<Real> =
        edges.iter().map(|e| dist(cpos[e[0] as usize], cpos[e[1] as usize])).collect();
    let threshold = if lengths.is_empty() {
        0.0
    } else {
        let mid = lengths.len() / 2;
        ratio * *lengths.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1
    };
    let mut uf = UnionFind::<u32>::new(n);
    let mut merges = 0;
    for e in edges {
        if dist(cpos[e[0] as usize], cpos[e[1] as usize]) < threshold && uf.union(e[0], e[1]) {
            merges += 1;
        }
    }
    let mut node_of = vec![u32::MAX; n];
    let mut members: Vec<Vec<u32>> = Vec::new();
    for v in 0..n {
        let r = uf.find_mut(v as u32) as usize;
        if node_of[r] == u32::MAX {
            node_of[r] = members.len() as u32;
            members.push(Vec::new());
        }
        let id = node_of[r];
        node_of[v] = id;
        members[id as usize].push(v as u32);
    }
    let pos: Vec<Vec3> =
        members.iter().map(|m| centroid(m.iter().map(|&v| cpos[v as usize]))).collect();
    let node_edges: Vec<[u32; 2]> =
        edges.iter().map(|e| [node_of[e[0] as usize], node_of[e[1] as usize]]).collect();
    let faces: Vec<[u32; 3]> = tris.iter().map(|t| t.map(|v| node_of[v as usize])).collect();
    Phase1 { threshold, merges, node_of, members, pos, edges: node_edges, faces }
}
