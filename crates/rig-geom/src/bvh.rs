//! A bounding-volume hierarchy over a triangle mesh, for "does this segment cross the
//! surface?" queries (bone-heat visibility).
//!
//! Built once in O(n log n) by median splits of the triangle centroids on the widest axis;
//! leaves hold up to [`LEAF`] triangles. A query walks the tree with an explicit stack,
//! prunes boxes by the slab test and tests triangles with Möller–Trumbore (Möller &
//! Trumbore 1997, doi:10.1080/10867651.1997.10487468).

use crate::{cross, dot, sub, Aabb, Real, Vec3};

const LEAF: usize = 4;

#[derive(Debug, Clone)]
struct Node {
    bbox: Aabb,
    start: u32,
    end: u32,
    /// Index of the left child; the right child is `left + 1`. 0 for a leaf.
    left: u32,
}

/// A BVH over `triangles` (indices into `positions`).
#[derive(Debug, Clone)]
pub struct TriangleBvh<'a> {
    positions: &'a [Vec3],
    triangles: &'a [[u32; 3]],
    order: Vec<u32>,
    nodes: Vec<Node>,
}

impl<'a> TriangleBvh<'a> {
    pub fn new(positions: &'a [Vec3], triangles: &'a [[u32; 3]]) -> TriangleBvh<'a> {
        let mut bvh = TriangleBvh {
            positions,
            triangles,
            order: (0..triangles.len() as u32).collect(),
            nodes: Vec::new(),
        };
        if !triangles.is_empty() {
            let centroids = crate::triangle_centroids(positions, triangles);
            let n = triangles.len();
            bvh.nodes.reserve(2 * n / LEAF + 2);
            bvh.nodes.push(Node { bbox: Aabb::EMPTY, start: 0, end: n as u32, left: 0 });
            let mut stack = vec![0usize];
            while let Some(node) = stack.pop() {
                if let Some(left) = bvh.split(node, &centroids) {
                    stack.push(left);
                    stack.push(left + 1);
                }
            }
        }
        bvh
    }

    /// Sets the node's box; splits it when it holds more than a leaf's worth and returns
    /// the index of its left child.
    fn split(&mut self, node: usize, centroids: &[Vec3]) -> Option<usize> {
        let (start, end) = (self.nodes[node].start as usize, self.nodes[node].end as usize);
        let mut bbox = Aabb::EMPTY;
        let mut cbox = Aabb::EMPTY;
        for &f in &self.order[start..end] {
            for &i in &self.triangles[f as usize] {
                bbox.grow(self.positions[i as usize]);
            }
            cbox.grow(centroids[f as usize]);
        }
        self.nodes[node].bbox = bbox;
        if end - start <= LEAF {
            return None;
        }
        let mid = start + crate::median_split(&mut self.order[start..end], centroids, &cbox);
        let left = self.nodes.len();
        self.nodes[node].left = left as u32;
        self.nodes.push(Node { bbox: Aabb::EMPTY, start: start as u32, end: mid as u32, left: 0 });
        self.nodes.push(Node { bbox: Aabb::EMPTY, start: mid as u32, end: end as u32, left: 0 });
        Some(left)
    }

    /// Whether the segment from `a` to `b` crosses a triangle strictly between its ends
    /// (parameter in `(t_min, 1 − t_min)`), ignoring triangles for which `skip(face)` holds.
    /// `stack` is scratch space, reused across calls.
    pub fn segment_hits(
        &self,
        a: Vec3,
        b: Vec3,
        t_min: Real,
        skip: impl Fn(u32) -> bool,
        stack: &mut Vec<u32>,
    ) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let d = sub(b, a);
        let inv = d.map(|x| 1.0 / x);
        let (t0, t1) = (t_min, 1.0 - t_min);
        stack.clear();
        stack.push(0);
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n as usize];
            if !slab(&node.bbox, a, inv, t0, t1) {
                continue;
            }
            if node.left == 0 {
                for &f in &self.order[node.start as usize..node.end as usize] {
                    if skip(f) {
                        continue;
                    }
                    let [p, q, r] = self.triangles[f as usize].map(|i| self.positions[i as usize]);
                    if let Some(t) = segment_triangle(a, d, p, q, r) {
                        if t > t0 && t < t1 {
                            return true;
                        }
                    }
                }
            } else {
                stack.push(node.left);
                stack.push(node.left + 1);
            }
        }
        false
    }
}

/// Whether the ray `a + t·d`, `t ∈ [t0, t1]`, meets the box (`inv` = 1/d per axis).
#[inline]
fn slab(b: &Aabb, a: Vec3, inv: Vec3, t0: Real, t1: Real) -> bool {
    let (mut lo, mut hi) = (t0, t1);
    for k in 0..3 {
        let (mut ta, mut tb) = ((b.min[k] - a[k]) * inv[k], (b.max[k] - a[k]) * inv[k]);
        if ta > tb {
            std::mem::swap(&mut ta, &mut tb);
        }
        // NaN (0 · ∞ on a box face) keeps the box: `max`/`min` ignore it.
        lo = lo.max(ta);
        hi = hi.min(tb);
        if lo > hi {
            return false;
        }
    }
    true
}

/// The ray parameter where `a + t·d` crosses triangle `(p, q, r)`, if it does.
#[inline]
fn segment_triangle(a: Vec3, d: Vec3, p: Vec3, q: Vec3, r: Vec3) -> Option<Real> {
    let (e1, e2) = (sub(q, p), sub(r, p));
    let h = cross(d, e2);
    let det = dot(e1, h);
    if det.abs() < 1e-300 {
        return None;
    }
    let f = 1.0 / det;
    let s = sub(a, p);
    let u = f * dot(s, h);
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let qv = cross(s, e1);
    let v = f * dot(d, qv);
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some(f * dot(e2, qv))
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::unit_cube as cube;

    #[test]
    fn segments_inside_do_not_hit_and_crossing_ones_do() {
        let (p, t) = cube();
        let bvh = TriangleBvh::new(&p, &t);
        let mut stack = Vec::new();
        let none = |_| false;
        assert!(!bvh.segment_hits([0.2, 0.3, 0.4], [0.8, 0.7, 0.6], 1e-6, none, &mut stack));
        assert!(bvh.segment_hits([0.5, 0.5, 0.5], [1.5, 0.5, 0.5], 1e-6, none, &mut stack));
        assert!(bvh.segment_hits([-1.0, 0.3, 0.3], [0.5, 0.3, 0.3], 1e-6, none, &mut stack));
        assert!(!bvh.segment_hits([2.0, 2.0, 2.0], [3.0, 2.5, 2.0], 1e-6, none, &mut stack));
        // Axis-parallel segment (zero direction components) still found.
        assert!(bvh.segment_hits([0.5, 0.5, -1.0], [0.5, 0.5, 0.5], 1e-6, none, &mut stack));
        // Skipping the two triangles of the face x = 1 lets the segment out.
        let skip = |f: u32| f == 10 || f == 11;
        assert!(!bvh.segment_hits([0.5, 0.5, 0.5], [1.5, 0.5, 0.5], 1e-6, skip, &mut stack));
    }

    #[test]
    fn agrees_with_brute_force_on_many_segments() {
        // A grid of cubes' worth of triangles and pseudo-random segments.
        let (p, t) = cube();
        let mut pos = Vec::new();
        let mut tris = Vec::new();
        for c in 0..27u32 {
            let off = [(c % 3) as f64 * 1.5, ((c / 3) % 3) as f64 * 1.5, (c / 9) as f64 * 1.5];
            let base = pos.len() as u32;
            pos.extend(p.iter().map(|x| [x[0] + off[0], x[1] + off[1], x[2] + off[2]]));
            tris.extend(t.iter().map(|f| f.map(|i| i + base)));
        }
        let bvh = TriangleBvh::new(&pos, &tris);
        let mut stack = Vec::new();
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 4.5
        };
        let mut hits = 0;
        for _ in 0..500 {
            let a = [rnd(), rnd(), rnd()];
            let b = [rnd(), rnd(), rnd()];
            let d = sub(b, a);
            let brute = tris.iter().any(|f| {
                let [x, y, z] = f.map(|i| pos[i as usize]);
                segment_triangle(a, d, x, y, z).is_some_and(|t| t > 1e-9 && t < 1.0 - 1e-9)
            });
            assert_eq!(bvh.segment_hits(a, b, 1e-9, |_| false, &mut stack), brute);
            hits += brute as usize;
        }
        assert!(hits > 50 && hits < 450, "{hits}");
    }
}
