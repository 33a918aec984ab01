//! Shortest paths on the mesh graph E: CSR adjacency and a multi-source Dijkstra.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use rig_geom::{dist, Real, Vec3};
use rig_ir::GraphEdge;

/// The undirected graph E with Euclidean edge lengths, in CSR form.
#[derive(Debug)]
pub struct Graph {
    offsets: Vec<u32>,
    targets: Vec<u32>,
    lengths: Vec<Real>,
}

impl Graph {
    pub fn new(positions: &[Vec3], edges: &[GraphEdge]) -> Graph {
        let n = positions.len();
        let mut degree = vec![0u32; n + 1];
        for e in edges {
            degree[e.a as usize + 1] += 1;
            degree[e.b as usize + 1] += 1;
        }
        for i in 0..n {
            degree[i + 1] += degree[i];
        }
        let offsets = degree;
        let mut fill = offsets.clone();
        let mut targets = vec![0u32; offsets[n] as usize];
        let mut lengths = vec![0.0; offsets[n] as usize];
        for e in edges {
            let l = dist(positions[e.a as usize], positions[e.b as usize]);
            for (from, to) in [(e.a, e.b), (e.b, e.a)] {
                let slot = fill[from as usize] as usize;
                targets[slot] = to;
                lengths[slot] = l;
                fill[from as usize] += 1;
            }
        }
        Graph { offsets, targets, lengths }
    }

    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Distances from the nearest seed `(vertex, initial distance)` to every vertex
    /// (`INFINITY` where unreachable), written into `out` (length `#V`).
    pub fn distances(&self, seeds: &[(u32, Real)], out: &mut [Real], heap: &mut Heap) {
        out.fill(Real::INFINITY);
        heap.0.clear();
        for &(v, d) in seeds {
            if d < out[v as usize] {
                out[v as usize] = d;
                heap.0.push(Entry(d, v));
            }
        }
        while let Some(Entry(d, v)) = heap.0.pop() {
            if d > out[v as usize] {
                continue;
            }
            let (a, b) = (self.offsets[v as usize] as usize, self.offsets[v as usize + 1] as usize);
            for k in a..b {
                let w = self.targets[k];
                let nd = d + self.lengths[k];
                if nd < out[w as usize] {
                    out[w as usize] = nd;
                    heap.0.push(Entry(nd, w));
                }
            }
        }
    }
}

/// A reusable priority queue for [`Graph::distances`].
#[derive(Debug, Default)]
pub struct Heap(BinaryHeap<Entry>);

#[derive(Debug, Clone, Copy)]
struct Entry(Real, u32);

impl PartialEq for Entry {
    fn eq(&self, other: &Entry) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Entry) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    /// Reversed: the max-heap pops the smallest distance first (ties: smaller vertex).
    fn cmp(&self, other: &Entry) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rig_ir::EdgeKind;

    #[test]
    fn path_graph_distances_add_up_and_respect_seed_offsets() {
        let p: Vec<Vec3> = (0..5).map(|i| [i as Real, 0.0, 0.0]).collect();
        let edges: Vec<GraphEdge> =
            (0..4).map(|i| GraphEdge { a: i, b: i + 1, kind: EdgeKind::Mesh }).collect();
        let g = Graph::new(&p, &edges);
        let mut out = vec![0.0; 5];
        let mut heap = Heap::default();
        g.distances(&[(0, 0.5)], &mut out, &mut heap);
        assert_eq!(out, vec![0.5, 1.5, 2.5, 3.5, 4.5]);
        g.distances(&[(0, 0.0), (4, 0.25)], &mut out, &mut heap);
        assert_eq!(out, vec![0.0, 1.0, 2.0, 1.25, 0.25]);
    }

    #[test]
    fn unreachable_vertices_stay_infinite() {
        let p: Vec<Vec3> = (0..3).map(|i| [i as Real, 0.0, 0.0]).collect();
        let g = Graph::new(&p, &[GraphEdge { a: 0, b: 1, kind: EdgeKind::Mesh }]);
        let mut out = vec![0.0; 3];
        g.distances(&[(1, 0.0)], &mut out, &mut Heap::default());
        assert_eq!(out[0], 1.0);
        assert!(out[2].is_infinite());
    }
}
