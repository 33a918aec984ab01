//! Rig frames: weight statistics, weight colours, posing.

use std::fmt::Write as _;

use rig_geom::{
    add, cross, mat4_apply, mat4_mul, mat4_rotation, mat4_translation, norm, scale, sub, Real,
    Vec3, MAT4_IDENTITY,
};
use rig_ir::Rig;
use stage_cli::CliError;

/// The joint called `name`, or an error listing a few that exist.
pub fn joint_index(rig: &Rig, name: &str) -> Result<usize, CliError> {
    let joints = &rig.skeleton.joints;
    joints.iter().position(|j| j.name == name).ok_or_else(|| {
        let some: Vec<&str> = joints.iter().take(8).map(|j| j.name.as_str()).collect();
        CliError::msg(format!(
            "--joint {name}: no joint has that name (this rig has {}: {}{})",
            joints.len(),
            some.join(", "),
            if joints.len() > some.len() { ", ..." } else { "" }
        ))
    })
}

pub fn summary(s: &mut String, rig: &Rig) {
    let n = rig.offsets.len() - 1;
    let p = &rig.params;
    let _ = writeln!(
        s,
        "  skin: up to {} influences, distance to {}, falloff {}, {} cutoff, skeleton from {}",
        p.max_influences,
        p.distance_to.name(),
        p.falloff,
        if p.smooth_cutoff { "smooth" } else { "hard (eq. 4)" },
        p.skeleton_file.as_deref().unwrap_or("skeletonize")
    );
    let mut per_count = vec![0u64; p.max_influences as usize + 1];
    let mut min_w = Real::INFINITY;
    let mut max_sum_err: Real = 0.0;
    let mut mass = vec![0.0; rig.skeleton.joints.len()];
    let mut touched = vec![0u64; rig.skeleton.joints.len()];
    for i in 0..n {
        let inf = rig.influences_of(i);
        per_count[inf.len()] += 1;
        let mut sum = 0.0;
        for x in inf {
            min_w = min_w.min(x.weight);
            sum += x.weight;
            mass[x.joint as usize] += x.weight;
            touched[x.joint as usize] += 1;
        }
        max_sum_err = max_sum_err.max((sum - 1.0).abs());
    }
    let counts: Vec<String> =
        per_count.iter().enumerate().skip(1).map(|(k, c)| format!("{k}: {c}")).collect();
    let _ = writeln!(
        s,
        "  weights: {} vertices, {:.2} influences per vertex ({}), smallest weight {:.3e}, largest |sum - 1| {:.1e}, farthest nearest joint {:.4} (normalised)",
        n,
        rig.influences.len() as f64 / n as f64,
        counts.join(", "),
        min_w,
        max_sum_err,
        rig.report.max_nearest_distance
    );
    let _ =
        writeln!(s, "  {:<24} {:>9} {:>9} {:>11}", "joint", "dominant", "touched", "weight sum");
    for (k, j) in rig.skeleton.joints.iter().enumerate() {
        let _ = writeln!(
            s,
            "  {:<24} {:>9} {:>9} {:>11.1}",
            j.name, rig.report.dominant_vertices[k], touched[k], mass[k]
        );
    }
}

/// A blue → green → yellow → red ramp for t in [0, 1].
pub fn heat(t: Real) -> [f32; 3] {
    let t = t.clamp(0.0, 1.0) as f32;
    let stops = [[0.15, 0.2, 0.75], [0.1, 0.7, 0.6], [0.95, 0.85, 0.15], [0.85, 0.1, 0.1]];
    let x = t * 3.0;
    let i = (x as usize).min(2);
    let f = x - i as f32;
    let (a, b) = (stops[i], stops[i + 1]);
    [a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f, a[2] + (b[2] - a[2]) * f]
}

/// Per welded vertex: the heat of `joint`'s weight, or every joint's colour blended by
/// weight.
pub fn vertex_colors(rig: &Rig, joint: Option<usize>) -> Vec<[f32; 3]> {
    (0..rig.offsets.len() - 1)
        .map(|i| {
            let inf = rig.influences_of(i);
            match joint {
                Some(k) => {
                    heat(inf.iter().find(|x| x.joint as usize == k).map_or(0.0, |x| x.weight))
                }
                None => {
                    let mut c = [0.0f32; 3];
                    for x in inf {
                        let p = rig_render::palette(x.joint as usize);
                        for d in 0..3 {
                            c[d] += p[d] * x.weight as f32;
                        }
                    }
                    c
                }
            }
        })
        .collect()
}

/// The welded mesh (user units) with `v x y z r g b` vertex colours (MeshLab, Blender and
/// CloudCompare read them).
pub fn colored_obj(rig: &Rig, joint: Option<usize>) -> String {
    let g = &rig.skeleton.contracted.graph;
    let colors = vertex_colors(rig, joint);
    let mut s = String::with_capacity(g.welded.positions.len() * 60);
    let _ = writeln!(
        s,
        "# rig weights written by rig-inspect: {}",
        match joint {
            Some(k) => format!("heat map of joint {}", rig.skeleton.joints[k].name),
            None => "every joint's colour blended by weight".into(),
        }
    );
    for (p, c) in g.welded.positions.iter().zip(&colors) {
        let p = g.normalization.to_user(*p);
        let _ = writeln!(s, "v {} {} {} {:.4} {:.4} {:.4}", p[0], p[1], p[2], c[0], c[1], c[2]);
    }
    for t in &g.welded.triangles {
        let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s
}

/// The welded positions (normalised) and joint positions after linear blend skinning with
/// every joint that has a parent and children bent by `degrees` about the axis
/// perpendicular to its bone and the view direction `toward`.
pub fn posed(rig: &Rig, degrees: Real, toward: Vec3) -> (Vec<Vec3>, Vec<Vec3>) {
    let g = &rig.skeleton.contracted.graph;
    let joints = &rig.skeleton.joints;
    let rest = crate::joint_points(joints, g.normalization);
    let children = rig_ir::children_of(joints);
    let mut world = vec![MAT4_IDENTITY; joints.len()];
    for (k, j) in joints.iter().enumerate() {
        let parent = j.parent.map_or(MAT4_IDENTITY, |p| world[p as usize]);
        let local = match (j.parent, children[k].first()) {
            (Some(_), Some(&c)) => {
                let bone = sub(rest[c], rest[k]);
                let mut axis = cross(bone, toward);
                if norm(axis) < 1e-12 * norm(bone).max(1e-30) {
                    axis = cross(bone, [1.0, 0.0, 0.0]);
                }
                let l = norm(axis);
                if l > 0.0 {
                    // Rotate about the joint's rest position.
                    let r = mat4_rotation(scale(axis, 1.0 / l), degrees.to_radians());
                    let to = mat4_mul(&mat4_translation(rest[k]), &r);
                    mat4_mul(&to, &mat4_translation(scale(rest[k], -1.0)))
                } else {
                    MAT4_IDENTITY
                }
            }
            _ => MAT4_IDENTITY,
        };
        world[k] = mat4_mul(&parent, &local);
    }
    let verts = g
        .welded
        .positions
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let mut out = [0.0; 3];
            for x in rig.influences_of(i) {
                out = add(out, scale(mat4_apply(&world[x.joint as usize], v), x.weight));
            }
            out
        })
        .collect();
    let joints_posed = rest.iter().enumerate().map(|(k, &p)| mat4_apply(&world[k], p)).collect();
    (verts, joints_posed)
}
