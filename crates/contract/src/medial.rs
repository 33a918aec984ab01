//! Medial points by the shrinking-ball method (Ma, Bae, Kim, "3D medial axis point
//! approximation using nearest neighbors and the normal field", Visual Computer 2012).
//!
//! For a surface vertex p with outward normal n, the medial ball touching p has centre
//! `p − r n` for the largest r whose ball holds no other vertex. Start with a large r;
//! while the nearest vertex q to the centre lies inside the ball, shrink to the ball tangent
//! at p through q: `r = |p − q|² / (2 n·(p − q))`, unless q and p are less than 15° apart
//! as seen from the new centre (Ma et al.'s denoising: such a q is sampling noise).

use rig_geom::{dot, norm, sub, KdTree, Real, Vec3};

/// cos 15°: balls pinned by points closer than this separation angle are rejected. (25°
/// loses thin limbs: smpl_man's inside fraction drops from 0.95 to 0.85; 10° keeps polar
/// noise on a coarse sphere.)
const SEPARATION_COS: Real = 0.9659258262890683;

/// The medial point of every vertex (normalised units); the vertex itself where the
/// normal is undefined and for the `detached` ones (small separate pieces, which neither
/// get a medial ball nor stop the others'; empty: none). `sign` flips normals (for
/// inward-oriented meshes). `progress` hears the fraction of vertices done.
pub(crate) fn medial_points(
    v: &[Vec3],
    tris: &[[u32; 3]],
    detached: &[bool],
    sign: Real,
    progress: &mut dyn FnMut(f64),
) -> Vec<Vec3> {
    let normals = rig_geom::vertex_normals(v, tris);
    let off = |i: usize| detached.get(i).copied().unwrap_or(false);
    let tree = if detached.is_empty() {
        KdTree::new(v)
    } else {
        KdTree::with_subset(v, (0..v.len() as u32).filter(|&i| !off(i as usize)).collect())
    };
    // No medial ball is larger than the bounding box.
    let r0 = rig_geom::Aabb::of_points(v).diagonal();
    let ball = |i: usize| -> Vec3 {
        let (p, n0) = (v[i], normals[i]);
        let n = [n0[0] * sign, n0[1] * sign, n0[2] * sign];
        if norm(n) == 0.0 || off(i) {
            return p;
        }
        let mut r = r0;
        for _ in 0..40 {
            let c = [p[0] - r * n[0], p[1] - r * n[1], p[2] - r * n[2]];
            let Some((q, d2)) = tree.nearest_filtered(c, |j| j as usize != i) else { break };
            let qp = sub(p, v[q as usize]);
            if d2 >= r * r * (1.0 - 1e-9) {
                break;
            }
            let denom = 2.0 * dot(n, qp);
            if !(denom > 0.0) {
                break;
            }
            let nr = dot(qp, qp) / denom;
            if !(nr.is_finite() && nr > 0.0) || nr >= r {
                break;
            }
            // Denoising (Ma et al.): a ball pinned by a point seen from its centre at a
            // small angle from p is a sampling artefact, not a medial ball.
            let c_new = [p[0] - nr * n[0], p[1] - nr * n[1], p[2] - nr * n[2]];
            let (a, b) = (sub(p, c_new), sub(v[q as usize], c_new));
            if dot(a, b) > SEPARATION_COS * norm(a) * norm(b) {
                break;
            }
            r = nr;
        }
        [p[0] - r * n[0], p[1] - r * n[1], p[2] - r * n[2]]
    };
    rig_geom::par::map_reporting(v.len(), &ball, progress)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A UV sphere of radius 1 (outward normals): every medial point is near the centre.
    fn sphere(rings: usize, segs: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut v = vec![[0.0, 0.0, 1.0]];
        for r in 1..rings {
            let th = std::f64::consts::PI * r as f64 / rings as f64;
            for s in 0..segs {
                let ph = 2.0 * std::f64::consts::PI * s as f64 / segs as f64;
                v.push([th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()]);
            }
        }
        v.push([0.0, 0.0, -1.0]);
        let last = v.len() as u32 - 1;
        let ring = |r: usize, s: usize| (1 + (r - 1) * segs + s % segs) as u32;
        let mut t = Vec::new();
        for s in 0..segs {
            t.push([0, ring(1, s), ring(1, s + 1)]);
            t.push([last, ring(rings - 1, s + 1), ring(rings - 1, s)]);
        }
        for r in 1..rings - 1 {
            for s in 0..segs {
                t.push([ring(r, s), ring(r + 1, s), ring(r + 1, s + 1)]);
                t.push([ring(r, s), ring(r + 1, s + 1), ring(r, s + 1)]);
            }
        }
        (v, t)
    }

    /// Medial points of a UV sphere approach its centre, closer the finer the sampling
    /// (near the poles the triangles are skinny and vertex normals a little off-radial).
    #[test]
    fn sphere_medial_points_approach_the_centre() {
        let error = |rings, segs| {
            let (v, t) = sphere(rings, segs);
            let m = medial_points(&v, &t, &[], 1.0, &mut |_| {});
            let max = m.iter().map(|p| norm(*p)).fold(0.0, f64::max);
            let mean = m.iter().map(|p| norm(*p)).sum::<f64>() / m.len() as f64;
            (mean, max)
        };
        let (coarse, coarse_max) = error(16, 24);
        let (fine, fine_max) = error(48, 72);
        assert!(coarse_max < 0.25, "coarse: max {coarse_max}");
        assert!(fine < 0.5 * coarse && fine < 0.04, "mean error {coarse} -> {fine}");
        assert!(fine_max < coarse_max, "max error {coarse_max} -> {fine_max}");
    }

    #[test]
    fn squashed_sphere_medial_points_lie_inside_and_near_the_middle_plane() {
        let (mut v, t) = sphere(16, 24);
        for p in &mut v {
            p[2] *= 0.3;
        }
        let m = medial_points(&v, &t, &[], 1.0, &mut |_| {});
        let tester = rig_geom::InsideTester::new(&v, &t);
        let inside = m.iter().filter(|p| tester.contains(**p)).count();
        assert!(inside as f64 >= 0.95 * m.len() as f64, "{inside} of {}", m.len());
        let mean_z = m.iter().map(|p| p[2].abs()).sum::<f64>() / m.len() as f64;
        assert!(mean_z < 0.1, "mean |z| {mean_z}");
    }
}
