//! Geometry kernels shared by the meshrig stages: `[f64; 3]` vector helpers, axis-aligned
//! bounding boxes, a static 3-D kd-tree (nearest neighbour with a filter, radius queries),
//! a CSR graph with Dijkstra, a triangle BVH for segment queries, a point-in-mesh test,
//! fast generalised winding numbers and plane sections.
//! Everything is deterministic: ties are broken by point index.

mod bvh;
pub mod clip;
mod frames;
mod graph;
mod inside;
mod kdtree;
mod mat4;
mod mirror;
pub mod par;
mod pieces;
mod section;
mod union_find;
mod winding;

pub use bvh::TriangleBvh;
pub use frames::{bind_frames, local_frames, quaternion_of, rotation_of_quaternion, UpAxis};
pub use graph::{Graph, Heap};
pub use inside::InsideTester;
pub use kdtree::KdTree;
pub use mat4::{
    mat4_apply, mat4_from, mat4_mul, mat4_rigid_inverse, mat4_rotation, mat4_scaling,
    mat4_translation, Mat4, MAT4_IDENTITY,
};
pub use mirror::{mirror_plane, MirrorPlane};
pub use pieces::{
    body_triangles, components, in_pieces, small_pieces, PIECE_MAX_AREA, PIECE_MAX_EXTENT,
};
pub use section::{section, Section};
pub use union_find::UnionFind;
pub use winding::WindingNumber;

pub type Real = f64;
pub type Vec3 = [Real; 3];

#[inline]
pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline]
pub fn scale(a: Vec3, s: Real) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
#[inline]
pub fn dot(a: Vec3, b: Vec3) -> Real {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
#[inline]
pub fn norm(a: Vec3) -> Real {
    dot(a, a).sqrt()
}
#[inline]
pub fn dist2(a: Vec3, b: Vec3) -> Real {
    let d = sub(a, b);
    dot(d, d)
}
#[inline]
pub fn dist(a: Vec3, b: Vec3) -> Real {
    dist2(a, b).sqrt()
}

/// Twice the area vector of triangle `(a, b, c)`.
#[inline]
pub fn triangle_normal(a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    cross(sub(b, a), sub(c, a))
}

/// Area-weighted vertex normals (unit length; zero where no triangle has area).
pub fn vertex_normals(v: &[Vec3], tris: &[[u32; 3]]) -> Vec<Vec3> {
    let mut n = vec![[0.0; 3]; v.len()];
    for t in tris {
        let f = triangle_normal(v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]);
        for &i in t {
            for k in 0..3 {
                n[i as usize][k] += f[k];
            }
        }
    }
    for x in &mut n {
        let l = norm(*x);
        if l > 0.0 {
            *x = [x[0] / l, x[1] / l, x[2] / l];
        }
    }
    n
}

/// The point of segment `[a, b]` nearest to `p` (`a` when the segment has no length).
#[inline]
pub fn closest_on_segment(p: Vec3, a: Vec3, b: Vec3) -> Vec3 {
    let d = sub(b, a);
    let l2 = dot(d, d);
    if !(l2 > 0.0) {
        return a;
    }
    let t = (dot(sub(p, a), d) / l2).clamp(0.0, 1.0);
    add(a, scale(d, t))
}

/// Total length of the boundary edges (edges used by exactly one triangle).
pub fn boundary_length(positions: &[Vec3], triangles: &[[u32; 3]]) -> Real {
    let mut edges: Vec<(u32, u32)> = triangles
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    edges.sort_unstable();
    let mut length = 0.0;
    let mut i = 0;
    while i < edges.len() {
        let j = edges[i..].iter().take_while(|&&e| e == edges[i]).count();
        if j == 1 {
            let (a, b) = edges[i];
            length += dist(positions[a as usize], positions[b as usize]);
        }
        i += j;
    }
    length
}

/// Whether the mesh encloses a volume, so that "inside" means something: closed, or open
/// only at small holes — their boundary at most a tenth of the bounding-box diagonal long
/// (a mesh missing a triangle, a mouth slit; an open wrist is far longer). A ray meets
/// such a hole rarely, and [`InsideTester`] takes the majority of three rays.
pub fn encloses(positions: &[Vec3], triangles: &[[u32; 3]]) -> bool {
    boundary_length(positions, triangles) <= 0.1 * Aabb::of_points(positions).diagonal()
}

/// The cotangent of triangle `p`'s angle at corner `k`, its cosine clamped to
/// ±`cos_clamp` (< 1) and the result to ≥ 0: the robust cotangent-Laplacian weight. A
/// corner with a zero-length edge has no angle and gives 0.
#[inline]
pub fn corner_cotangent(p: [Vec3; 3], k: usize, cos_clamp: Real) -> Real {
    let (e1, e2) = (sub(p[(k + 1) % 3], p[k]), sub(p[(k + 2) % 3], p[k]));
    let c = (dot(e1, e2) / (norm(e1) * norm(e2))).clamp(-cos_clamp, cos_clamp);
    // NaN (no angle) becomes 0 here: `max` ignores it.
    (c / (1.0 - c * c).sqrt()).max(0.0)
}

/// The point of triangle `(a, b, c)` nearest to `p` (Ericson, *Real-Time Collision
/// Detection*, 5.1.5).
pub fn closest_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return add(a, scale(ab, d1 / (d1 - d3)));
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return add(a, scale(ac, d2 / (d2 - d6)));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return add(b, scale(sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6))));
    }
    let denom = va + vb + vc;
    if !(denom.abs() > 0.0) {
        return a;
    }
    let (v, w) = (vb / denom, vc / denom);
    add(a, add(scale(ab, v), scale(ac, w)))
}

/// A rotation for every joint of a tree whose local +y axis runs along its bone — to its
/// child; where it branches, to the child most in line with the bone coming in (at the
/// root, the child with the largest subtree); from its parent for a leaf — with a stable
/// roll: local +x is `y × up` (`y × forward` where the bone runs
/// nearly along `up`), +z completes the right-handed frame. Row-major 3×3, the columns
/// are the local axes in world coordinates. `up` and `forward` (perpendicular unit
/// vectors) should lie in a mirror-symmetric body's plane: mirrored bones then get
/// mirrored frames (y and z mirrored, x mirrored and flipped), the convention of
/// animation tools' mirror operations. A joint with no bone length at all keeps its
/// parent's frame (identity at the root).
pub fn bone_frames(
    positions: &[Vec3],
    parents: &[Option<u32>],
    up: Vec3,
    forward: Vec3,
) -> Vec<[[Real; 3]; 3]> {
    let n = positions.len();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (k, p) in parents.iter().enumerate() {
        if let Some(p) = p {
            children[*p as usize].push(k);
        }
    }
    let mut size = vec![1usize; n];
    for k in (0..n).rev() {
        if let Some(p) = parents[k] {
            size[p as usize] += size[k];
        }
    }
    let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut out = vec![identity; n];
    for k in 0..n {
        // The chain goes on along the child most in line with the bone coming in (the neck
        // at the chest, not an arm); at the root, into the largest subtree.
        let main = match parents[k] {
            Some(p) => {
                let incoming = sub(positions[k], positions[p as usize]);
                let along = |c: usize| {
                    let d = sub(positions[c], positions[k]);
                    let l = norm(d) * norm(incoming);
                    if l > 0.0 {
                        dot(d, incoming) / l
                    } else {
                        -2.0
                    }
                };
                children[k]
                    .iter()
                    .copied()
                    .max_by(|&a, &b| along(a).total_cmp(&along(b)).then(b.cmp(&a)))
            }
            None => {
                children[k].iter().copied().max_by(|&a, &b| size[a].cmp(&size[b]).then(b.cmp(&a)))
            }
        };
        let dir = match (main, parents[k]) {
            (Some(c), _) => sub(positions[c], positions[k]),
            (None, Some(p)) => sub(positions[k], positions[p as usize]),
            (None, None) => [0.0; 3],
        };
        let l = norm(dir);
        let inherited = parents[k].map_or(identity, |p| out[p as usize]);
        if !(l > 0.0) {
            out[k] = inherited;
            continue;
        }
        let y = scale(dir, 1.0 / l);
        let reference = if dot(y, up).abs() < 0.9 { up } else { forward };
        let x = cross(y, reference);
        let lx = norm(x);
        if !(lx > 1e-12) {
            out[k] = inherited;
            continue;
        }
        let x = scale(x, 1.0 / lx);
        let z = cross(x, y);
        // Rounding noise (1e-21 where an axis is exactly along a coordinate) is zero.
        let c = |v: Real| if v.abs() < 1e-15 { 0.0 } else { v };
        out[k] =
            [[c(x[0]), c(y[0]), c(z[0])], [c(x[1]), c(y[1]), c(z[1])], [c(x[2]), c(y[2]), c(z[2])]];
    }
    out
}

/// Area of triangle `(a, b, c)`.
#[inline]
pub fn triangle_area(a: Vec3, b: Vec3, c: Vec3) -> Real {
    0.5 * norm(triangle_normal(a, b, c))
}

/// The 3×3 rotation (row-major) by `radians` about the unit vector `axis`
/// (right-handed: counter-clockwise looking down the axis).
pub fn rotation_matrix(axis: Vec3, radians: Real) -> [[Real; 3]; 3] {
    let [x, y, z] = axis;
    let (s, c) = radians.sin_cos();
    let t = 1.0 - c;
    [
        [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
        [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
        [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
    ]
}

/// Each triangle's centroid.
pub fn triangle_centroids(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0)
        })
        .collect()
}

/// Splits `order` (indices into `points`, whose box is `bbox`) at its middle along the
/// box's widest axis, ties by index (deterministic): the tree builders' step. Returns the
/// split position within `order`.
pub(crate) fn median_split(order: &mut [u32], points: &[Vec3], bbox: &Aabb) -> usize {
    let axis = bbox.widest_axis();
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&a, &b| {
        let (pa, pb) = (points[a as usize][axis], points[b as usize][axis]);
        pa.total_cmp(&pb).then(a.cmp(&b))
    });
    mid
}

/// Axis-aligned bounding box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb { min: [Real::INFINITY; 3], max: [Real::NEG_INFINITY; 3] };

    pub fn of_points<'a>(points: impl IntoIterator<Item = &'a Vec3>) -> Aabb {
        let mut b = Aabb::EMPTY;
        for p in points {
            b.grow(*p);
        }
        b
    }

    #[inline]
    pub fn grow(&mut self, p: Vec3) {
        for k in 0..3 {
            self.min[k] = self.min[k].min(p[k]);
            self.max[k] = self.max[k].max(p[k]);
        }
    }

    pub fn is_empty(&self) -> bool {
        self.min[0] > self.max[0]
    }

    pub fn center(&self) -> Vec3 {
        scale(add(self.min, self.max), 0.5)
    }

    /// The axis along which the box is longest (the lowest of equals).
    pub fn widest_axis(&self) -> usize {
        let e = sub(self.max, self.min);
        if e[0] >= e[1] && e[0] >= e[2] {
            0
        } else if e[1] >= e[2] {
            1
        } else {
            2
        }
    }

    pub fn diagonal(&self) -> Real {
        if self.is_empty() {
            0.0
        } else {
            dist(self.min, self.max)
        }
    }

    /// Squared distance from `p` to the box (0 inside).
    #[inline]
    pub fn dist2_to(&self, p: Vec3) -> Real {
        let mut d = 0.0;
        for k in 0..3 {
            let e = (self.min[k] - p[k]).max(p[k] - self.max[k]).max(0.0);
            d += e * e;
        }
        d
    }
}

/// A unit cube's twelve triangles, outward facing (for tests).
#[cfg(test)]
pub(crate) fn unit_cube() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let p: Vec<Vec3> =
        (0..8).map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64]).collect();
    let quads =
        [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let t = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    (p, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cotangents_of_a_right_isosceles_triangle() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!(corner_cotangent(p, 0, 0.999).abs() < 1e-12);
        assert!((corner_cotangent(p, 1, 0.999) - 1.0).abs() < 1e-12);
        // An obtuse corner and a corner with a zero-length edge give 0; a needle corner
        // is capped by the cosine clamp.
        let obtuse = [[0.0, 0.0, 0.0], [1.0, 0.1, 0.0], [-1.0, 0.1, 0.0]];
        assert_eq!(corner_cotangent(obtuse, 0, 0.999), 0.0);
        assert_eq!(corner_cotangent([[0.0; 3], [0.0; 3], [1.0, 0.0, 0.0]], 0, 0.999), 0.0);
        let needle = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1e-9, 0.0]];
        let cap = 0.999 / (1.0 - 0.999f64 * 0.999).sqrt();
        assert!((corner_cotangent(needle, 0, 0.999) - cap).abs() < 1e-9);
    }

    #[test]
    fn aabb_of_points_and_diagonal() {
        let b = Aabb::of_points(&[[0.0, 0.0, 0.0], [1.0, 2.0, 2.0]]);
        assert_eq!(b.diagonal(), 3.0);
        assert_eq!(b.center(), [0.5, 1.0, 1.0]);
        assert_eq!(b.dist2_to([0.5, 1.0, 1.0]), 0.0);
        assert_eq!(b.dist2_to([-1.0, 1.0, 1.0]), 1.0);
        assert!(Aabb::EMPTY.is_empty());
    }

    #[test]
    fn closest_point_on_a_segment_is_clamped_to_its_ends() {
        let (a, b) = ([0.0, 0.0, 0.0], [2.0, 0.0, 0.0]);
        assert_eq!(closest_on_segment([1.0, 3.0, 0.0], a, b), [1.0, 0.0, 0.0]);
        assert_eq!(closest_on_segment([-1.0, 1.0, 0.0], a, b), a);
        assert_eq!(closest_on_segment([5.0, 1.0, 1.0], a, b), b);
        assert_eq!(closest_on_segment([5.0, 1.0, 1.0], a, a), a);
    }

    #[test]
    fn closest_point_on_a_triangle_in_every_region() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        assert!(dist(closest_on_triangle([0.2, 0.2, 1.0], a, b, c), [0.2, 0.2, 0.0]) < 1e-12);
        assert_eq!(closest_on_triangle([-1.0, -1.0, 0.0], a, b, c), a);
        assert_eq!(closest_on_triangle([2.0, -0.5, 0.0], a, b, c), b);
        assert_eq!(closest_on_triangle([0.5, -1.0, 0.0], a, b, c), [0.5, 0.0, 0.0]);
        let q = closest_on_triangle([1.0, 1.0, 0.0], a, b, c);
        assert!(dist(q, [0.5, 0.5, 0.0]) < 1e-12, "{q:?}");
    }

    #[test]
    fn bone_frames_point_y_along_bones_and_mirror_with_the_body() {
        // Hips, a chest with arms out along ±x (two joints each) and a head up; y up,
        // facing +z.
        let p = [
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 0.0],
            [1.0, 0.1, 0.0],
            [-1.0, 0.1, 0.0],
            [0.0, 1.0, 0.0],
            [2.0, 0.1, 0.0],
            [-2.0, 0.1, 0.0],
        ];
        let parents = [None, Some(0), Some(1), Some(1), Some(1), Some(2), Some(3)];
        let f = bone_frames(&p, &parents, [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
        let axis = |k: usize, c: usize| [f[k][0][c], f[k][1][c], f[k][2][c]];
        // Right-handed and orthonormal.
        for k in 0..7 {
            let (x, y, z) = (axis(k, 0), axis(k, 1), axis(k, 2));
            assert!(dist(cross(x, y), z) < 1e-12);
            assert!((norm(x) - 1.0).abs() < 1e-12 && dot(x, y).abs() < 1e-12);
        }
        // The hips and the chest point up the body (at the chest, the neck goes on in line
        // with the spine, not an arm).
        assert!(dist(axis(0, 1), [0.0, 1.0, 0.0]) < 1e-12);
        assert!(dist(axis(1, 1), [0.0, 1.0, 0.0]) < 1e-12);
        // The left arm's y runs to the hand; the leaf (hand) keeps the arm's direction.
        assert!(dist(axis(2, 1), [1.0, 0.0, 0.0]) < 1e-12);
        assert!(dist(axis(5, 1), [1.0, 0.0, 0.0]) < 1e-12);
        // Mirror (x → −x): y and z mirror, x mirrors and flips.
        let m = |v: Vec3| [-v[0], v[1], v[2]];
        for (a, b) in [(2, 3), (5, 6)] {
            assert!(dist(axis(b, 1), m(axis(a, 1))) < 1e-12);
            assert!(dist(axis(b, 2), m(axis(a, 2))) < 1e-12);
            assert!(dist(axis(b, 0), scale(m(axis(a, 0)), -1.0)) < 1e-12);
        }
        // Bones along up take their roll from forward.
        assert!(dist(axis(1, 0), cross([0.0, 1.0, 0.0], [0.0, 0.0, 1.0])) < 1e-12);
    }

    #[test]
    fn triangle_area_is_half_cross() {
        assert_eq!(triangle_area([0.0; 3], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]), 2.0);
    }
}

/// A fast, deterministic hasher for integer keys (vertex ids, coordinate bits): a
/// multiply-rotate mix in the style of rustc's FxHash. Not DoS-resistant; only used on
/// keys derived from geometry, never on strings from a file.
#[derive(Debug, Default, Clone, Copy)]
pub struct FastHasher(u64);

impl std::hash::Hasher for FastHasher {
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut b = [0u8; 8];
            b[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(b));
        }
    }
    #[inline]
    fn write_u32(&mut self, i: u32) {
        self.write_u64(i as u64);
    }
    #[inline]
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    #[inline]
    fn write_usize(&mut self, i: usize) {
        self.write_u64(i as u64);
    }
    #[inline]
    fn finish(&self) -> u64 {
        // Final avalanche so that low bits (used by hashbrown) depend on every input bit.
        let mut h = self.0;
        h ^= h >> 33;
        h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^= h >> 33;
        h
    }
}

/// `BuildHasher` for [`FastHasher`].
pub type FastBuild = std::hash::BuildHasherDefault<FastHasher>;
/// A `HashMap` with [`FastHasher`].
pub type FastMap<K, V> = std::collections::HashMap<K, V, FastBuild>;
/// A `HashSet` with [`FastHasher`].
pub type FastSet<K> = std::collections::HashSet<K, FastBuild>;
