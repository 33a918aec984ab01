//! The mirror plane of a mesh (bilateral symmetry), if it has one.
//!
//! Candidate planes pass through the area-weighted centroid, normal to the three axes and
//! to the three principal directions of the surface. Each is scored by the mean distance
//! from the mirror image of a sample of vertices to the surface (to the triangles around
//! the nearest vertex, of at most [`SEARCH`] vertices spread evenly); the best is refined
//! a few times as the plane that best bisects the sample and the nearest surface points of
//! its mirror image (pairs farther apart than twice the median are left out). The residual
//! is the mean distance after refinement.

use crate::{add, closest_on_triangle, cross, dot, norm, scale, sub, KdTree, Real, Vec3};

/// A plane `dot(p − point, normal) = 0`, `normal` of unit length, and how far the mirror
/// image of the surface lies from the surface on average (same units as the mesh).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MirrorPlane {
    pub point: Vec3,
    pub normal: Vec3,
    pub residual: Real,
}

impl MirrorPlane {
    /// Signed distance of `p` from the plane.
    #[inline]
    pub fn side(&self, p: Vec3) -> Real {
        dot(sub(p, self.point), self.normal)
    }

    /// The mirror image of `p`.
    #[inline]
    pub fn reflect(&self, p: Vec3) -> Vec3 {
        sub(p, scale(self.normal, 2.0 * self.side(p)))
    }

    /// `p` moved onto the plane.
    #[inline]
    pub fn project(&self, p: Vec3) -> Vec3 {
        sub(p, scale(self.normal, self.side(p)))
    }
}

/// Vertices sampled for scoring a plane.
const SAMPLES: usize = 1000;
/// Refinement rounds of the best candidate.
const ROUNDS: usize = 3;
/// The surface is searched through at most this many of its vertices (evenly spread) and
/// the triangles around them.
const SEARCH: usize = 40_000;

/// The best mirror plane of the mesh and its residual (whether that is small enough to
/// call the mesh symmetric is the caller's choice). `None` for a mesh without area.
pub fn mirror_plane(positions: &[Vec3], triangles: &[[u32; 3]]) -> Option<MirrorPlane> {
    let (centroid, cov) = area_moments(positions, triangles)?;
    let stride = positions.len().div_ceil(SEARCH).max(1);
    let tree =
        KdTree::with_subset(positions, (0..positions.len() as u32).step_by(stride).collect());
    // The triangles around each searched vertex (CSR; vertex v is searched when v % stride
    // is 0).
    let slots = positions.len().div_ceil(stride);
    let mut start = vec![0u32; slots + 1];
    for t in triangles {
        for &v in t {
            if v as usize % stride == 0 {
                start[v as usize / stride + 1] += 1;
            }
        }
    }
    for i in 0..slots {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut faces = vec![0u32; start[slots] as usize];
    for (f, t) in triangles.iter().enumerate() {
        for &v in t {
            if v as usize % stride == 0 {
                let s = &mut fill[v as usize / stride];
                faces[*s as usize] = f as u32;
                *s += 1;
            }
        }
    }
    let distance = |q: Vec3| -> (Real, Vec3) {
        let Some((v, d2)) = tree.nearest(q) else { return (Real::INFINITY, q) };
        let mut best = (d2.sqrt(), positions[v as usize]);
        let slot = v as usize / stride;
        for &f in &faces[start[slot] as usize..start[slot + 1] as usize] {
            let [a, b, c] = triangles[f as usize].map(|i| positions[i as usize]);
            let x = closest_on_triangle(q, a, b, c);
            let d = norm(sub(q, x));
            if d < best.0 {
                best = (d, x);
            }
        }
        best
    };
    let step = positions.len().div_ceil(SAMPLES).max(1);
    let sample: Vec<Vec3> = positions.iter().step_by(step).copied().collect();
    let score = |plane: &MirrorPlane| -> Real {
        sample.iter().map(|&p| distance(plane.reflect(p)).0).sum::<Real>() / sample.len() as Real
    };
    let mut normals: Vec<Vec3> = vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    normals.extend(principal_axes(cov));
    let mut best: Option<MirrorPlane> = None;
    for n in normals {
        let mut plane = MirrorPlane { point: centroid, normal: n, residual: 0.0 };
        plane.residual = score(&plane);
        if best.is_none_or(|b| plane.residual < b.residual) {
            best = Some(plane);
        }
    }
    let mut plane = best?;
    for _ in 0..ROUNDS {
        // Pairs (p, the surface point nearest to p's mirror image).
        let mut pairs: Vec<(Vec3, Vec3, Real)> = sample
            .iter()
            .map(|&p| {
                let (d, q) = distance(plane.reflect(p));
                (p, q, d)
            })
            .collect();
        let mut ds: Vec<Real> = pairs.iter().map(|x| x.2).collect();
        let mid = ds.len() / 2;
        let median = *ds.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1;
        pairs.retain(|x| x.2 <= 2.0 * median + 1e-12);
        // The plane bisecting each p and q: normal along p − q (oriented with the current
        // normal), through the midpoints.
        let (mut n, mut mid_sum, mut k) = ([0.0; 3], [0.0; 3], 0.0);
        for &(p, q, _) in &pairs {
            let d = sub(p, q);
            let d = if dot(d, plane.normal) < 0.0 { scale(d, -1.0) } else { d };
            n = add(n, d);
            mid_sum = add(mid_sum, scale(add(p, q), 0.5));
            k += 1.0;
        }
        let l = norm(n);
        if !(l > 0.0) || k == 0.0 {
            break;
        }
        let next = MirrorPlane {
            point: scale(mid_sum, 1.0 / k),
            normal: scale(n, 1.0 / l),
            residual: 0.0,
        };
        let residual = score(&next);
        if residual >= plane.residual {
            break;
        }
        plane = MirrorPlane { residual, ..next };
    }
    Some(plane)
}

/// The area-weighted centroid of the surface and its second-moment matrix about it.
fn area_moments(positions: &[Vec3], triangles: &[[u32; 3]]) -> Option<(Vec3, [[Real; 3]; 3])> {
    let mut total = 0.0;
    let mut c = [0.0; 3];
    for t in triangles {
        let [a, b, d] = t.map(|i| positions[i as usize]);
        let area = 0.5 * norm(cross(sub(b, a), sub(d, a)));
        total += area;
        c = add(c, scale(add(add(a, b), d), area / 3.0));
    }
    if !(total > 0.0) {
        return None;
    }
    let c = scale(c, 1.0 / total);
    let mut m = [[0.0; 3]; 3];
    for t in triangles {
        let [a, b, d] = t.map(|i| positions[i as usize]);
        let area = 0.5 * norm(cross(sub(b, a), sub(d, a)));
        for p in [a, b, d] {
            let x = sub(p, c);
            for i in 0..3 {
                for j in 0..3 {
                    m[i][j] += area / 3.0 * x[i] * x[j];
                }
            }
        }
    }
    Some((c, m))
}

/// The eigenvectors of a symmetric 3×3 matrix (Jacobi rotations), unit length.
fn principal_axes(mut a: [[Real; 3]; 3]) -> Vec<Vec3> {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..50 {
        let (mut p, mut q, mut big) = (0, 1, 0.0);
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            if a[i][j].abs() > big {
                (p, q, big) = (i, j, a[i][j].abs());
            }
        }
        if big < 1e-15 {
            break;
        }
        let theta = 0.5 * (2.0 * a[p][q]).atan2(a[q][q] - a[p][p]);
        let (s, c) = theta.sin_cos();
        let mut r = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        r[p][p] = c;
        r[q][q] = c;
        r[p][q] = s;
        r[q][p] = -s;
        // a = rᵀ a r, v = v r
        let mut ar = [[0.0; 3]; 3];
        let mut vr = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                ar[i][j] = (0..3).map(|k| a[i][k] * r[k][j]).sum();
                vr[i][j] = (0..3).map(|k| v[i][k] * r[k][j]).sum();
            }
        }
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] = (0..3).map(|k| r[k][i] * ar[k][j]).sum();
            }
        }
        v = vr;
    }
    (0..3)
        .map(|j| {
            let e = [v[0][j], v[1][j], v[2][j]];
            let l = norm(e);
            if l > 0.0 {
                scale(e, 1.0 / l)
            } else {
                e
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A box [0, 2] × [0, 1] × [0, 0.5] with its top edge at x = 2 pulled out along x:
    /// mirror-symmetric across the plane y = 0.5 only.
    fn bumped_box() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let (p, t) = crate::unit_cube();
        let mut p: Vec<Vec3> = p.iter().map(|q| [2.0 * q[0], q[1], 0.5 * q[2]]).collect();
        for q in &mut p {
            if q[0] > 1.0 && q[2] > 0.25 {
                q[0] += 0.7;
            }
        }
        (p, t)
    }

    #[test]
    fn finds_the_one_mirror_plane_of_a_sheared_box() {
        let (p, t) = bumped_box();
        let plane = mirror_plane(&p, &t).unwrap();
        assert!(plane.residual < 1e-9, "{plane:?}");
        assert!((plane.normal[1].abs() - 1.0).abs() < 1e-9, "{plane:?}");
        assert!((plane.point[1] - 0.5).abs() < 1e-9, "{plane:?}");
        let q = plane.reflect([2.7, 0.2, 0.1]);
        assert!((plane.side(q) + plane.side([2.7, 0.2, 0.1])).abs() < 1e-12);
        assert!(plane.side(plane.project(q)).abs() < 1e-12);
    }

    #[test]
    fn principal_axes_of_a_diagonal_matrix_are_the_axes() {
        let axes = principal_axes([[3.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0]]);
        for a in axes {
            let big = a.iter().filter(|x| x.abs() > 0.999).count();
            assert_eq!(big, 1, "{a:?}");
        }
        let m = [[2.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, 5.0]];
        for a in principal_axes(m) {
            // m a = λ a
            let ma: Vec3 = [0, 1, 2].map(|i| (0..3).map(|k| m[i][k] * a[k]).sum());
            let lambda = dot(ma, a);
            assert!(norm(sub(ma, scale(a, lambda))) < 1e-9, "{a:?}");
        }
    }
}
