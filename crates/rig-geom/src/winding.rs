//! The generalised winding number of a triangle soup (Jacobson, Kavan, Sorkine-Hornung
//! 2013, doi:10.1145/2461912.2461916): the signed solid angle the triangles subtend at a
//! point over 4π. It is 1 inside a closed, outward-oriented surface, 0 outside, and
//! degrades smoothly where the surface has holes, is cut into pieces or is a soup —
//! which is why the watertight proxy decides "inside" by it.
//!
//! Evaluated with the tree approximation of Barill, Dickson, Schmidt, Levin, Jacobson
//! 2018 ("Fast winding numbers for soups and clouds", doi:10.1145/3197517.3201337), first
//! order: a node far from the query (distance > [`BETA`] × its radius) contributes as one
//! dipole, its area-weighted normal sum at its area-weighted centroid; near leaves are
//! summed exactly (van Oosterom & Strackee 1983, doi:10.1109/TBME.1983.325207).

use crate::{add, cross, dist, dot, norm, scale, sub, Aabb, Real, Vec3};

const LEAF: usize = 8;
/// Far-field criterion: with β = 2 the first-order sum is within about 2e-2 of the exact
/// winding number (plenty to threshold it at ½).
const BETA: Real = 2.0;

#[derive(Debug, Clone)]
struct Node {
    /// Area-weighted centroid and the radius of a ball about it holding every triangle.
    centre: Vec3,
    radius: Real,
    /// Σ area × unit normal = Σ ½ (b − a) × (c − a).
    normal: Vec3,
    start: u32,
    end: u32,
    /// Index of the left child; the right child is `left + 1`. 0 for a leaf.
    left: u32,
}

/// A tree over triangles answering winding-number queries in about O(log n).
#[derive(Debug, Clone)]
pub struct WindingNumber<'a> {
    positions: &'a [Vec3],
    triangles: &'a [[u32; 3]],
    order: Vec<u32>,
    nodes: Vec<Node>,
}

impl<'a> WindingNumber<'a> {
    pub fn new(positions: &'a [Vec3], triangles: &'a [[u32; 3]]) -> WindingNumber<'a> {
        let n = triangles.len();
        let mut w = WindingNumber {
            positions,
            triangles,
            order: (0..n as u32).collect(),
            nodes: Vec::new(),
        };
        if n == 0 {
            return w;
        }
        let centroids = crate::triangle_centroids(positions, triangles);
        w.nodes.reserve(2 * n / LEAF + 2);
        w.nodes.push(Node {
            centre: [0.0; 3],
            radius: 0.0,
            normal: [0.0; 3],
            start: 0,
            end: n as u32,
            left: 0,
        });
        let mut stack = vec![0usize];
        while let Some(node) = stack.pop() {
            if let Some(left) = w.split(node, &centroids) {
                stack.push(left);
                stack.push(left + 1);
            }
        }
        w
    }

    fn split(&mut self, node: usize, centroids: &[Vec3]) -> Option<usize> {
        let (start, end) = (self.nodes[node].start as usize, self.nodes[node].end as usize);
        let (mut area, mut weighted, mut normal) = (0.0, [0.0; 3], [0.0; 3]);
        let mut cbox = Aabb::EMPTY;
        for &f in &self.order[start..end] {
            let [a, b, c] = self.triangles[f as usize].map(|i| self.positions[i as usize]);
            let n2 = cross(sub(b, a), sub(c, a));
            let ar = 0.5 * norm(n2);
            area += ar;
            weighted = add(weighted, scale(centroids[f as usize], ar));
            normal = add(normal, scale(n2, 0.5));
            cbox.grow(centroids[f as usize]);
        }
        let centre = if area > 0.0 { scale(weighted, 1.0 / area) } else { cbox.center() };
        let mut radius: Real = 0.0;
        for &f in &self.order[start..end] {
            for &i in &self.triangles[f as usize] {
                radius = radius.max(dist(centre, self.positions[i as usize]));
            }
        }
        let nd = &mut self.nodes[node];
        (nd.centre, nd.radius, nd.normal) = (centre, radius, normal);
        if end - start <= LEAF {
            return None;
        }
        let mid = start + crate::median_split(&mut self.order[start..end], centroids, &cbox);
        let left = self.nodes.len();
        self.nodes[node].left = left as u32;
        for (s, e) in [(start, mid), (mid, end)] {
            self.nodes.push(Node {
                centre: [0.0; 3],
                radius: 0.0,
                normal: [0.0; 3],
                start: s as u32,
                end: e as u32,
                left: 0,
            });
        }
        Some(left)
    }

    /// The winding number at `p` (1 inside a closed outward-oriented surface, 0 outside);
    /// `stack` is scratch space, reused across calls.
    pub fn at(&self, p: Vec3, stack: &mut Vec<u32>) -> Real {
        self.at_counting(p, stack).0
    }

    /// [`at`](Self::at) and the tree nodes it visited (its cost: a query next to a large
    /// flat region of slivers visits many).
    pub fn at_counting(&self, p: Vec3, stack: &mut Vec<u32>) -> (Real, u64) {
        if self.nodes.is_empty() {
            return (0.0, 0);
        }
        let mut omega = 0.0;
        let mut visits = 0;
        stack.clear();
        stack.push(0);
        while let Some(n) = stack.pop() {
            visits += 1;
            let node = &self.nodes[n as usize];
            let d = sub(node.centre, p);
            let r = norm(d);
            if r > BETA * node.radius {
                omega += dot(node.normal, d) / (r * r * r);
            } else if node.left == 0 {
                for &f in &self.order[node.start as usize..node.end as usize] {
                    let [a, b, c] = self.triangles[f as usize].map(|i| self.positions[i as usize]);
                    omega += solid_angle(sub(a, p), sub(b, p), sub(c, p));
                }
            } else {
                stack.push(node.left);
                stack.push(node.left + 1);
            }
        }
        (omega / (4.0 * std::f64::consts::PI), visits)
    }
}

/// The signed solid angle of the triangle (a, b, c) seen from the origin.
fn solid_angle(a: Vec3, b: Vec3, c: Vec3) -> Real {
    let (la, lb, lc) = (norm(a), norm(b), norm(c));
    let num = dot(a, cross(b, c));
    let den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
    2.0 * num.atan2(den)
}

#[cfg(test)]
mod tests {
    use super::*;

    use test_data::shapes::octahedron;

    #[test]
    fn one_inside_zero_outside_half_on_an_open_side() {
        let (v, t) = octahedron();
        let w = WindingNumber::new(&v, &t);
        let mut s = Vec::new();
        assert!((w.at([0.1, -0.2, 0.05], &mut s) - 1.0).abs() < 1e-9);
        assert!(w.at([2.0, 1.0, 0.5], &mut s).abs() < 1e-9);
        // Without its lower half the shape is a dome: the centre of its opening sees half.
        let upper: Vec<[u32; 3]> = t[..4].to_vec();
        let w = WindingNumber::new(&v, &upper);
        assert!((w.at([0.0, 0.0, 0.0], &mut s) - 0.5).abs() < 1e-9);
    }

    #[test]
    fn the_far_field_agrees_with_the_exact_sum() {
        // A finely split sphere: far queries go through the dipoles, near ones are exact.
        let (mut v, mut t) = octahedron();
        for _ in 0..4 {
            let mut next = Vec::new();
            for tri in &t {
                let m = [(0, 1), (1, 2), (2, 0)].map(|(i, j)| {
                    let p = scale(add(v[tri[i] as usize], v[tri[j] as usize]), 0.5);
                    v.push(scale(p, 1.0 / norm(p)));
                    (v.len() - 1) as u32
                });
                next.extend([[tri[0], m[0], m[2]], [m[0], tri[1], m[1]], [m[2], m[1], tri[2]], m]);
            }
            t = next;
        }
        let w = WindingNumber::new(&v, &t);
        let mut s = Vec::new();
        for p in [[0.3, 0.2, -0.1], [0.0, 0.9, 0.0], [1.2, 0.0, 0.0], [3.0, -2.0, 1.0]] {
            let exact: Real = t
                .iter()
                .map(|f| {
                    let [a, b, c] = f.map(|i| sub(v[i as usize], p));
                    solid_angle(a, b, c)
                })
                .sum::<Real>()
                / (4.0 * std::f64::consts::PI);
            let got = w.at(p, &mut s);
            assert!((got - exact).abs() < 3e-2, "{p:?}: {got} vs {exact}");
        }
    }
}
