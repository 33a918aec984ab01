//! Shortest paths on an undirected graph with Euclidean edge lengths (meshrig's mesh graph
//! E): CSR adjacency and a multi-source Dijkstra.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::{dist, Real, Vec3};

/// An undirected graph with Euclidean edge lengths, in CSR form.
#[derive(Debug)]
pub struct Graph {
    offsets: Vec<u32>,
    targets: Vec<u32>,
    lengths: Vec<Real>,
}

impl Graph {
    /// The graph over `positions` with the given edges (`[a, b]`, each listed once).
    pub fn new<E>(positions: &[Vec3], edges: E) -> Graph
    where
        E: IntoIterator<Item = [u32; 2]>,
        E::IntoIter: Clone,
    {
        let n = positions.len();
        let edges = edges.into_iter();
        let mut degree = vec![0u32; n + 1];
        for [a, b] in edges.clone() {
            degree[a as usize + 1] += 1;
            degree[b as usize + 1] += 1;
        }
        for i in 0..n {
            degree[i + 1] += degree[i];
        }
        let offsets = degree;
        let mut fill = offsets.clone();
        let mut targets = vec![0u32; offsets[n] as usize];
        let mut lengths = vec![0.0; offsets[n] as usize];
        for [a, b] in edges {
            let l = dist(positions[a as usize], positions[b as usize]);
            for (from, to) in [(a, b), (b, a)] {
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

    /// The neighbours of `v` with the lengths of the edges to them.
    pub fn neighbours(&self, v: u32) -> impl Iterator<Item = (u32, Real)> + '_ {
        let (a, b) = (self.offsets[v as usize] as usize, self.offsets[v as usize + 1] as usize);
        self.targets[a..b].iter().copied().zip(self.lengths[a..b].iter().copied())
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

    #[test]
    fn path_graph_distances_add_up_and_respect_seed_offsets() {
        let p: Vec<Vec3> = (0..5).map(|i| [i as Real, 0.0, 0.0]).collect();
        let g = Graph::new(&p, (0..4).map(|i| [i, i + 1]));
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
        let g = Graph::new(&p, [[0, 1]]);
        let mut out = vec![0.0; 3];
        g.distances(&[(1, 0.0)], &mut out, &mut Heap::default());
        assert_eq!(out[0], 1.0);
        assert!(out[2].is_infinite());
    }
}
