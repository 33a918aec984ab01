//! Geometry kernels shared by the meshrig stages: `[f64; 3]` vector helpers, axis-aligned
//! bounding boxes, a static 3-D kd-tree, a CSR graph with Dijkstra (nearest neighbour with a filter, radius
//! queries). Everything is deterministic: ties are broken by point index.

mod graph;
mod inside;
mod kdtree;
mod mat4;

pub use graph::{Graph, Heap};
pub use inside::InsideTester;
pub use kdtree::KdTree;
pub use mat4::{
    mat4_apply, mat4_mul, mat4_rotation, mat4_scaling, mat4_translation, Mat4, MAT4_IDENTITY,
};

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

#[cfg(test)]
mod tests {
    use super::*;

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
