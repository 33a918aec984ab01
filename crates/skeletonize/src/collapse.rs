//! Connectivity surgery (Au et al. 2008, section 4): half-edge collapses of the contracted
//! mesh in order of cost until no face is left, giving a curve skeleton whose every node
//! remembers the welded vertices collapsed into it.
//!
//! Cost of collapsing i into j: `w_a · F_a + w_b · F_b`, with the shape term
//! `F_a = p_jᵀ (Q_i + Q_j) p_j` (Q the sum over incident edges of `KᵀK`, K measuring the
//! squared distance to the edge's line; Q_j ← Q_i + Q_j after a collapse) and the sampling
//! term `F_b = |p_i − p_j| · Σ_{k∈N(i)} |p_i − p_k|`. Only edges that still bound a face are
//! collapsed. A binary heap with per-node versions (one for a node as the source of a
//! half-edge, one as its target) gives lazy invalidation: O(n log n).

use std::cmp::Reverse;

use rig_geom::{cross, dist, norm, sub, FastSet, Real, Vec3};

/// A packed symmetric 4×4 quadric: xx xy xz xw yy yz yw zz zw ww.
type Quadric = [Real; 10];

fn edge_quadric(pi: Vec3, pk: Vec3) -> Quadric {
    let d = sub(pk, pi);
    let l = norm(d);
    if l == 0.0 {
        return [0.0; 10];
    }
    let a = [d[0] / l, d[1] / l, d[2] / l];
    let b = cross(a, pi);
    // Rows of K (3×4): [a]× | −b.
    let rows = [[0.0, -a[2], a[1], -b[0]], [a[2], 0.0, -a[0], -b[1]], [-a[1], a[0], 0.0, -b[2]]];
    let mut q = [0.0; 10];
    let idx = [(0, 0), (0, 1), (0, 2), (0, 3), (1, 1), (1, 2), (1, 3), (2, 2), (2, 3), (3, 3)];
    for (k, &(r, c)) in idx.iter().enumerate() {
        q[k] = rows.iter().map(|row| row[r] * row[c]).sum();
    }
    q
}

fn eval(q: &Quadric, p: Vec3) -> Real {
    let (x, y, z) = (p[0], p[1], p[2]);
    q[0] * x * x
        + 2.0 * q[1] * x * y
        + 2.0 * q[2] * x * z
        + 2.0 * q[3] * x
        + q[4] * y * y
        + 2.0 * q[5] * y * z
        + 2.0 * q[6] * y
        + q[7] * z * z
        + 2.0 * q[8] * z
        + q[9]
}

/// The result: alive nodes with their members and the curve edges between them.
#[derive(Debug)]
pub(crate) struct Curve {
    pub members: Vec<Vec<u32>>,
    pub edges: Vec<[u32; 2]>,
    pub collapses: u64,
}

pub(crate) struct Complex {
    pos: Vec<Vec3>,
    members: Vec<Vec<u32>>,
    quadric: Vec<Quadric>,
    nbr: Vec<Vec<u32>>,
    faces: Vec<[u32; 3]>,
    face_alive: Vec<bool>,
    faces_of: Vec<Vec<u32>>,
    face_keys: FastSet<[u32; 3]>,
    alive: Vec<bool>,
    /// Bumped when a node's cost as the source of a half-edge (its neighbourhood) changes.
    src_version: Vec<u32>,
    /// Bumped when its cost as the target (its quadric) changes.
    tgt_version: Vec<u32>,
    live_faces: usize,
}

fn key(t: [u32; 3]) -> [u32; 3] {
    let mut k = t;
    k.sort_unstable();
    k
}

impl Complex {
    /// `pos[i]`, `members[i]` per node; `edges` and `faces` between nodes (no self loops).
    pub(crate) fn new(
        pos: Vec<Vec3>,
        members: Vec<Vec<u32>>,
        edges: &[[u32; 2]],
        faces: &[[u32; 3]],
    ) -> Complex {
        let n = pos.len();
        let mut nbr: Vec<Vec<u32>> = vec![Vec::new(); n];
        let add = |a: u32, b: u32, nbr: &mut Vec<Vec<u32>>| {
            if a != b {
                nbr[a as usize].push(b);
                nbr[b as usize].push(a);
            }
        };
        for &[a, b] in edges {
            add(a, b, &mut nbr);
        }
        let mut face_keys = FastSet::default();
        let mut kept = Vec::new();
        for &f in faces {
            if f[0] != f[1] && f[1] != f[2] && f[0] != f[2] && face_keys.insert(key(f)) {
                kept.push(f);
                for k in 0..3 {
                    add(f[k], f[(k + 1) % 3], &mut nbr);
                }
            }
        }
        for l in &mut nbr {
            l.sort_unstable();
            l.dedup();
        }
        let mut faces_of = vec![Vec::new(); n];
        for (fi, f) in kept.iter().enumerate() {
            for &v in f {
                faces_of[v as usize].push(fi as u32);
            }
        }
        let quadric = (0..n)
            .map(|i| {
                let mut q = [0.0; 10];
                for &k in &nbr[i] {
                    let e = edge_quadric(pos[i], pos[k as usize]);
                    for c in 0..10 {
                        q[c] += e[c];
                    }
                }
                q
            })
            .collect();
        let live_faces = kept.len();
        Complex {
            pos,
            members,
            quadric,
            nbr,
            face_alive: vec![true; kept.len()],
            faces: kept,
            faces_of,
            face_keys,
            alive: vec![true; n],
            src_version: vec![0; n],
            tgt_version: vec![0; n],
            live_faces,
        }
    }

    fn bounds_a_face(&self, i: u32, j: u32) -> bool {
        self.faces_of[i as usize]
            .iter()
            .any(|&f| self.face_alive[f as usize] && self.faces[f as usize].contains(&j))
    }

    /// The nodes that share a live face with `i`, sorted, into `out`: `j` is among them
    /// exactly when [`Complex::bounds_a_face`]`(i, j)` (one pass over i's faces for all
    /// its neighbours).
    fn face_mates(&self, i: u32, out: &mut Vec<u32>) {
        out.clear();
        for &f in &self.faces_of[i as usize] {
            if self.face_alive[f as usize] {
                out.extend(self.faces[f as usize].iter().filter(|&&v| v != i));
            }
        }
        out.sort_unstable();
        out.dedup();
    }

    /// The summed length of i's edges (the sampling term's factor for every half-edge out
    /// of i).
    fn spread(&self, i: u32) -> Real {
        let pi = self.pos[i as usize];
        self.nbr[i as usize].iter().map(|&k| dist(pi, self.pos[k as usize])).sum()
    }

    fn cost(&self, i: u32, j: u32, w_shape: Real, w_sampling: Real) -> Real {
        self.cost_spread(i, j, self.spread(i), w_shape, w_sampling)
    }

    /// [`Complex::cost`] with i's [`Complex::spread`] given.
    fn cost_spread(&self, i: u32, j: u32, spread: Real, w_shape: Real, w_sampling: Real) -> Real {
        let (pi, pj) = (self.pos[i as usize], self.pos[j as usize]);
        let (qi, qj) = (&self.quadric[i as usize], &self.quadric[j as usize]);
        let mut q = [0.0; 10];
        for c in 0..10 {
            q[c] = qi[c] + qj[c];
        }
        let shape = eval(&q, pj).max(0.0);
        w_shape * shape + w_sampling * dist(pi, pj) * spread
    }

    /// Collapses until no face is left; returns the curve skeleton. `progress` hears the
    /// fraction of faces gone, every hundredth.
    pub(crate) fn run(
        mut self,
        w_shape: Real,
        w_sampling: Real,
        progress: &mut dyn FnMut(f64),
    ) -> Curve {
        type Entry = Reverse<(u64, u32, u32, u32, u32)>;
        let mut heap: QuadHeap<Entry> = QuadHeap::default();
        let entry = |c: &Complex, i: u32, j: u32, cost: Real| -> Entry {
            Reverse((cost.to_bits(), i, j, c.src_version[i as usize], c.tgt_version[j as usize]))
        };
        let push = |c: &Complex, heap: &mut QuadHeap<Entry>, i: u32, j: u32| {
            if c.bounds_a_face(i, j) {
                heap.push(entry(c, i, j, c.cost(i, j, w_shape, w_sampling)));
            }
        };
        // Both half-edges of a pair that bounds a face, i's spread and face mates found
        // once for all its half-edges: the queue holds what `push` would give it (the
        // order of pushes does not matter: the heap pops by the entries' total order).
        let mut mates = Vec::new();
        for i in 0..self.pos.len() as u32 {
            self.face_mates(i, &mut mates);
            let spread = self.spread(i);
            for &j in &self.nbr[i as usize] {
                if mates.binary_search(&j).is_ok() {
                    let cost = self.cost_spread(i, j, spread, w_shape, w_sampling);
                    heap.push(entry(&self, i, j, cost));
                }
            }
        }
        let mut collapses = 0;
        // Collapses since the queue was last cleared of entries of dead nodes.
        let mut since_compaction = 0;
        let total = self.live_faces.max(1);
        let step = (total / 100).max(1);
        let mut next = total.saturating_sub(step);
        while self.live_faces > 0 {
            if self.live_faces <= next {
                progress(1.0 - self.live_faces as f64 / total as f64);
                next = self.live_faces.saturating_sub(step);
            }
            let Some(Reverse((_, i, j, vi, vj))) = heap.pop() else {
                // Every face still has edges: requeue them (only after stale drops).
                let mut any = false;
                for f in 0..self.faces.len() {
                    if self.face_alive[f] {
                        let t = self.faces[f];
                        for k in 0..3 {
                            push(&self, &mut heap, t[k], t[(k + 1) % 3]);
                            push(&self, &mut heap, t[(k + 1) % 3], t[k]);
                        }
                        any = true;
                    }
                }
                if any && !heap.is_empty() {
                    continue;
                }
                break;
            };
            let (iu, ju) = (i as usize, j as usize);
            if !self.alive[iu] || !self.alive[ju] {
                continue;
            }
            if self.src_version[iu] != vi || self.tgt_version[ju] != vj {
                // Lazy invalidation: a neighbourhood changed; requeue at the current cost.
                push(&self, &mut heap, i, j);
                continue;
            }
            if !self.bounds_a_face(i, j) {
                continue;
            }
            self.collapse(i, j);
            collapses += 1;
            since_compaction += 1;
            if since_compaction * COMPACTION_RATIO >= heap.len() {
                since_compaction = 0;
                let alive = &self.alive;
                heap.retain(|Reverse((_, i, j, _, _))| alive[*i as usize] && alive[*j as usize]);
            }
            self.face_mates(j, &mut mates);
            let spread = self.spread(j);
            for &m in &self.nbr[ju] {
                // j and m bound a face exactly when m and j do.
                if mates.binary_search(&m).is_ok() {
                    heap.push(entry(
                        &self,
                        j,
                        m,
                        self.cost_spread(j, m, spread, w_shape, w_sampling),
                    ));
                    heap.push(entry(&self, m, j, self.cost(m, j, w_shape, w_sampling)));
                }
            }
        }
        // Compact: alive nodes and their edges.
        let mut new_id = vec![u32::MAX; self.pos.len()];
        let mut members = Vec::new();
        for i in 0..self.pos.len() {
            if self.alive[i] {
                new_id[i] = members.len() as u32;
                members.push(std::mem::take(&mut self.members[i]));
            }
        }
        let mut edges = Vec::new();
        for i in 0..self.pos.len() {
            if self.alive[i] {
                for &k in &self.nbr[i] {
                    if (i as u32) < k {
                        edges.push([new_id[i], new_id[k as usize]]);
                    }
                }
            }
        }
        Curve { members, edges, collapses }
    }

    /// Half-edge collapse of i into j (j keeps its position).
    fn collapse(&mut self, i: u32, j: u32) {
        let (iu, ju) = (i as usize, j as usize);
        let moved = std::mem::take(&mut self.members[iu]);
        self.members[ju].extend(moved);
        let qi = self.quadric[iu];
        for c in 0..10 {
            self.quadric[ju][c] += qi[c];
        }
        let faces_i = std::mem::take(&mut self.faces_of[iu]);
        for f in faces_i {
            let fu = f as usize;
            if !self.face_alive[fu] {
                continue;
            }
            let old = self.faces[fu];
            self.face_keys.remove(&key(old));
            if old.contains(&j) {
                self.face_alive[fu] = false;
                self.live_faces -= 1;
                continue;
            }
            let new = old.map(|v| if v == i { j } else { v });
            if self.face_keys.insert(key(new)) {
                self.faces[fu] = new;
                self.faces_of[ju].push(f);
                // The face's third vertex keeps f in its list already.
            } else {
                self.face_alive[fu] = false;
                self.live_faces -= 1;
            }
        }
        // Keep only live faces in j's list, so face tests stay proportional to live faces.
        let alive = &self.face_alive;
        self.faces_of[ju].retain(|&f| alive[f as usize]);
        let nbr_i = std::mem::take(&mut self.nbr[iu]);
        for k in nbr_i {
            let ku = k as usize;
            if let Ok(p) = self.nbr[ku].binary_search(&i) {
                self.nbr[ku].remove(p);
            }
            if k != j {
                if let Err(p) = self.nbr[ku].binary_search(&j) {
                    self.nbr[ku].insert(p, j);
                }
                if let Err(p) = self.nbr[ju].binary_search(&k) {
                    self.nbr[ju].insert(p, k);
                }
            }
        }
        self.alive[iu] = false;
        // j's quadric (its cost as a target) and neighbourhood (as a source) changed; its
        // neighbours' neighbourhoods changed (their cost as sources). Their cost as targets
        // depends only on their own position and quadric: still valid.
        self.src_version[ju] += 1;
        self.tgt_version[ju] += 1;
        for &k in &self.nbr[ju] {
            self.src_version[k as usize] += 1;
        }
    }
}

/// The collapse queue is cleared of the entries of dead nodes (which a pop would only
/// discard) after a heap's length / `COMPACTION_RATIO` collapses: koala_100k's collapse popped
/// 943k entries, 674k of them dead, and spent most of its time in the cache misses of their
/// sift-downs; cleared so, 372k pops and the collapse 0.69–0.83 → 0.52–0.57 s (three runs
/// each; 512: 0.57–0.83 s, 2048: 0.97–1.36 s). The work of clearing grows as this ratio
/// times the collapses. The kept entries pop in the same order, so the skeleton is the same.
const COMPACTION_RATIO: usize = 128;

/// A max-heap with four children per node: half the levels of a binary heap, which is
/// what a pop on a heap of millions of entries pays for in cache misses. Pops in the same
/// order as `std::collections::BinaryHeap` for a total order.
struct QuadHeap<T> {
    items: Vec<T>,
}

impl<T> Default for QuadHeap<T> {
    fn default() -> Self {
        QuadHeap { items: Vec::new() }
    }
}

impl<T: Ord + Copy> QuadHeap<T> {
    fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    fn push(&mut self, item: T) {
        let mut k = self.items.len();
        self.items.push(item);
        while k > 0 {
            let p = (k - 1) / 4;
            if self.items[p] >= item {
                break;
            }
            self.items[k] = self.items[p];
            k = p;
        }
        self.items[k] = item;
    }

    fn len(&self) -> usize {
        self.items.len()
    }

    /// Keeps the items `keep` accepts and restores the heap order (Floyd's bottom-up
    /// heapify, linear in the items kept). The heap pops by the items' total order, so the
    /// kept items pop in the order they would have before.
    fn retain(&mut self, keep: impl FnMut(&T) -> bool) {
        self.items.retain(keep);
        let n = self.items.len();
        if n < 2 {
            return;
        }
        for start in (0..=(n - 2) / 4).rev() {
            let item = self.items[start];
            self.sift_down(start, item);
        }
    }

    /// Places `item` at `k` or below, moving the larger children up.
    fn sift_down(&mut self, mut k: usize, item: T) {
        let n = self.items.len();
        loop {
            let first = 4 * k + 1;
            if first >= n {
                break;
            }
            let mut best = first;
            for c in first + 1..(first + 4).min(n) {
                if self.items[c] > self.items[best] {
                    best = c;
                }
            }
            if self.items[best] <= item {
                break;
            }
            self.items[k] = self.items[best];
            k = best;
        }
        self.items[k] = item;
    }

    fn pop(&mut self) -> Option<T> {
        let last = self.items.pop()?;
        if self.items.is_empty() {
            return Some(last);
        }
        let top = self.items[0];
        self.sift_down(0, last);
        Some(top)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quad_heap_pops_like_the_binary_heap() {
        let mut q = QuadHeap::default();
        let mut b = std::collections::BinaryHeap::new();
        let mut x: u64 = 12345;
        for round in 0..5000u64 {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let item = ((x >> 40) % 997, round);
            q.push(item);
            b.push(item);
            if x % 3 == 0 {
                assert_eq!(q.pop(), b.pop());
            }
        }
        while let Some(item) = b.pop() {
            assert_eq!(q.pop(), Some(item));
        }
        assert!(q.is_empty() && q.pop().is_none());
    }

    #[test]
    fn a_cleared_quad_heap_pops_the_kept_items_in_order() {
        let mut q = QuadHeap::default();
        let mut b = std::collections::BinaryHeap::new();
        let mut x: u64 = 777;
        for round in 0..20_000u64 {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let item = ((x >> 40) % 1999, round % 7, round);
            q.push(item);
            b.push(item);
            if x % 5 == 0 {
                assert_eq!(q.pop(), b.pop());
            }
            // Clear a changing class of items now and then, as the collapse clears the
            // entries of dead nodes.
            if round % 1500 == 1499 {
                let gone = round % 7;
                q.retain(|it| it.1 != gone);
                b.retain(|it| it.1 != gone);
                assert_eq!(q.len(), b.len());
            }
        }
        while let Some(item) = b.pop() {
            assert_eq!(q.pop(), Some(item));
        }
        assert!(q.pop().is_none());
    }

    #[test]
    fn quadric_measures_squared_distance_to_the_edge_line() {
        let q = edge_quadric([0.0, 0.0, 0.0], [2.0, 0.0, 0.0]);
        assert!((eval(&q, [5.0, 3.0, 4.0]) - 25.0).abs() < 1e-12);
        assert!(eval(&q, [-7.0, 0.0, 0.0]).abs() < 1e-12);
    }

    #[test]
    fn a_tetrahedron_collapses_to_a_curve_keeping_every_member() {
        let pos = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let members = (0..4).map(|i| vec![i]).collect();
        let faces = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]];
        let curve = Complex::new(pos, members, &[], &faces).run(1.0, 0.1, &mut |_| {});
        let mut all: Vec<u32> = curve.members.iter().flatten().copied().collect();
        all.sort();
        assert_eq!(all, vec![0, 1, 2, 3]);
        assert!(
            curve.members.len() >= 2 && curve.members.len() < 4,
            "{} nodes",
            curve.members.len()
        );
        assert!(!curve.edges.is_empty());
    }
}
