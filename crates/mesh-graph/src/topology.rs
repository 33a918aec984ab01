//! Edges, components, boundary and non-manifold counts of a triangle list.

use petgraph::unionfind::UnionFind;
use rig_ir::TopologyCounts;

/// Unique undirected edges `[a, b]`, `a < b`, sorted.
pub(crate) fn unique_edges(triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let mut e = half_edge_keys(triangles);
    e.sort_unstable();
    e.dedup();
    e.into_iter().map(unkey).collect()
}

fn half_edge_keys(triangles: &[[u32; 3]]) -> Vec<u64> {
    let mut e = Vec::with_capacity(triangles.len() * 3);
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if a != b {
                e.push(((a.min(b) as u64) << 32) | a.max(b) as u64);
            }
        }
    }
    e
}

fn unkey(k: u64) -> [u32; 2] {
    [(k >> 32) as u32, k as u32]
}

/// Counts of a triangle mesh over `n` vertices. Components are those of the triangles;
/// vertices no triangle uses are counted apart, not as components.
pub fn topology_counts(n: usize, triangles: &[[u32; 3]]) -> TopologyCounts {
    let mut keys = half_edge_keys(triangles);
    keys.sort_unstable();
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
