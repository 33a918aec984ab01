//! Medial points by the shrinking-ball method (Ma, Bae, Kim, "3D medial axis point
//! approximation using nearest neighbors and the normal field", Visual Computer 2012).
//!
//! For a surface vertex p with outward normal n, the medial ball touching p has centre
//! `p − r n` for the largest r whose ball holds no other vertex: the ball tangent at p
//! through a vertex q has radius `f(q) = |p − q|² / (2 n·(p − q))`, so r is the smallest
//! f(q) over the vertices inside (n·(p − q) > 0), capped at the bounding-box diagonal.
//! Ma et al. find it by shrinking a large ball through the nearest vertex to its centre,
//! one nearest-neighbour query per round (7 rounds per vertex on koala_100k); here one
//! branch-and-bound pass over the kd-tree finds the minimum directly: a box is visited
//! only while it meets the current ball, which shrinks (the balls tangent at p are nested)
//! as better vertices are found, so the pass costs about one of those queries.
//!
//! Denoising (Ma et al.): q pins a ball at separation angle θ (between p and q as seen from
//! its centre), and θ = 2α for α the angle of p → q below the tangent plane at p; vertices
//! with θ < 15° are sampling noise on a curved surface and pin nothing. (Ma et al. stop the
//! shrinking at the first such vertex, keeping a ball that may still hold others; skipping
//! it instead gives the largest ball free of every non-noise vertex, independent of the
//! order of the search.)

use rig_geom::{dot, norm, sub, KdTree, Real, Vec3};

/// sin 7.5° (a separation angle of 15°): vertices seen from p this close to its tangent
/// plane pin no ball. (25° loses thin limbs: smpl_man's inside fraction drops from 0.95
/// to 0.85; 10° keeps polar noise on a coarse sphere.)
const NOISE_SIN: Real = 0.13052619222005157;

/// The medial point of every vertex (normalised units); the vertex itself where the
/// normal is undefined. `sign` flips normals (for inward-oriented meshes).
/// `progress` hears the fraction of vertices done.
pub(crate) fn medial_points(
    v: &[Vec3],
    tris: &[[u32; 3]],
    sign: Real,
    progress: &mut dyn FnMut(f64),
) -> Vec<Vec3> {
    let normals = rig_geom::vertex_normals(v, tris);
    let tree = KdTree::new(v);
    // No medial ball is larger than the bounding box.
    let r0 = rig_geom::Aabb::of_points(v).diagonal();
    // The radius of the ball tangent at p (inward normal n) through q, for the vertices
    // that pin one.
    let radius = |p: Vec3, n: Vec3, q: Vec3| -> Option<Real> {
        let w = sub(p, q);
        let h = dot(n, w);
        let len2 = dot(w, w);
        // Inside the tangent plane, and not within 7.5° of it (nor p itself).
        if !(h > 0.0) || h * h < NOISE_SIN * NOISE_SIN * len2 {
            return None;
        }
        let r = len2 / (2.0 * h);
        r.is_finite().then_some(r)
    };
    // The state each worker carries from vertex to vertex: the vertex that pinned the last
    // ball. Neighbouring indices are mostly neighbouring vertices, whose balls are pinned
    // by the same or nearby vertices: its ball at the next vertex is a tight first bound,
    // so the search visits little beyond the final ball. The minimum found is exact
    // whatever the bound, so the result does not depend on it (nor on the thread count).
    let ball = |i: usize, last: &mut Option<u32>| -> Vec3 {
        let (p, n0) = (v[i], normals[i]);
        let n = [n0[0] * sign, n0[1] * sign, n0[2] * sign];
        if norm(n) == 0.0 {
            return p;
        }
        let centre = |r: Real| [p[0] - r * n[0], p[1] - r * n[1], p[2] - r * n[2]];
        let seed = last
            .filter(|&q| q as usize != i)
            .and_then(|q| radius(p, n, v[q as usize]).map(|r| (q, r)))
            .filter(|&(_, r)| r < r0);
        let bound = seed.map_or(r0, |(_, r)| r);
        let found = tree.minimum(
            bound,
            |b, r| {
                let d = b.dist2_to(centre(r));
                (d < r * r).then_some(d)
            },
            |j| if j as usize == i { None } else { radius(p, n, v[j as usize]) },
        );
        let pinned = found.or(seed);
        *last = pinned.map(|(q, _)| q);
        centre(pinned.map_or(r0, |(_, r)| r))
    };
    rig_geom::par::map_with(v.len(), &|| None, &ball, progress)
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
            let m = medial_points(&v, &t, 1.0, &mut |_| {});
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
        let m = medial_points(&v, &t, 1.0, &mut |_| {});
        let tester = rig_geom::InsideTester::new(&v, &t);
        let inside = m.iter().filter(|p| tester.contains(**p)).count();
        assert!(inside as f64 >= 0.95 * m.len() as f64, "{inside} of {}", m.len());
        let mean_z = m.iter().map(|p| p[2].abs()).sum::<f64>() / m.len() as f64;
        assert!(mean_z < 0.1, "mean |z| {mean_z}");
    }
}
