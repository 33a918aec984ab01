//! Demo clips the writers add to a rig: keyed local transforms per joint.
//!
//! - [`bend_clip`]: every joint with a parent and a child bends about its own +x (any rig);
//! - [`walk_clip`]: a one-second walk cycle written against Mixamo's humanoid joint names
//!   only (`Hips`, `Spine1`, `LeftUpLeg`, `LeftLeg`, `LeftFoot`, `LeftArm`, `LeftForeArm`
//!   and their `Right…` mirrors; the Unity and Blender spellings `skeletonize --names`
//!   writes are read as the same joints), so the same clip plays on every biped rig: the
//!   thighs swing ±25° in antiphase, each knee bends up to 40° while its leg swings
//!   forward, the feet stay roughly level, the arms swing against the legs, the spine
//!   twists ±4°. Every swing moves a bone's direction towards or away from the body's
//!   forward direction about the axis `bone × forward`, so T-posed arms swing forward as
//!   hanging arms do; a bone along forward (a foot) pitches about `forward × up`.

use crate::{cross, mat4_mul, mat4_rotation, norm, scale, sub, Mat4, Real, Vec3};

/// Key times (seconds) and, per animated joint, its local transform at each key.
#[derive(Debug, Clone, PartialEq)]
pub struct Clip {
    pub name: &'static str,
    pub times: Vec<Real>,
    pub tracks: Vec<(usize, Vec<Mat4>)>,
}

/// Every joint with a parent and a child bends about its own +x by 0, half and all of
/// `degrees` at 0, 0.5 and 1 s. `local` are the joints' bind transforms relative to their
/// parents.
pub fn bend_clip(local: &[Mat4], parents: &[Option<u32>], degrees: Real) -> Clip {
    let mut has_child = vec![false; parents.len()];
    for p in parents.iter().flatten() {
        has_child[*p as usize] = true;
    }
    let times = vec![0.0, 0.5, 1.0];
    let tracks = (0..local.len())
        .filter(|&k| parents[k].is_some() && has_child[k])
        .map(|k| {
            let keys = times
                .iter()
                .map(|&t| {
                    mat4_mul(&local[k], &mat4_rotation([1.0, 0.0, 0.0], (degrees * t).to_radians()))
                })
                .collect();
            (k, keys)
        })
        .collect();
    Clip { name: "demo", times, tracks }
}

/// The Mixamo name a joint of any `skeletonize --names` scheme stands for.
pub fn mixamo_name(name: &str) -> Option<&'static str> {
    const ALIASES: [(&str, [&str; 3]); 14] = [
        ("Hips", ["Hips", "Hips", "hips"]),
        ("Spine", ["Spine", "Spine", "spine"]),
        ("Spine1", ["Spine1", "Chest", "spine.001"]),
        ("Spine2", ["Spine2", "UpperChest", "chest"]),
        ("LeftUpLeg", ["LeftUpLeg", "LeftUpperLeg", "thigh.L"]),
        ("LeftLeg", ["LeftLeg", "LeftLowerLeg", "shin.L"]),
        ("LeftFoot", ["LeftFoot", "LeftFoot", "foot.L"]),
        ("LeftArm", ["LeftArm", "LeftUpperArm", "upper_arm.L"]),
        ("LeftForeArm", ["LeftForeArm", "LeftLowerArm", "forearm.L"]),
        ("RightUpLeg", ["RightUpLeg", "RightUpperLeg", "thigh.R"]),
        ("RightLeg", ["RightLeg", "RightLowerLeg", "shin.R"]),
        ("RightFoot", ["RightFoot", "RightFoot", "foot.R"]),
        ("RightArm", ["RightArm", "RightUpperArm", "upper_arm.R"]),
        ("RightForeArm", ["RightForeArm", "RightLowerArm", "forearm.R"]),
    ];
    let bare = name.rsplit(':').next().unwrap_or(name);
    ALIASES.iter().find(|(_, spellings)| spellings.contains(&bare)).map(|(m, _)| *m)
}

/// Keys of the walk: 17 over one second (the last equals the first, so it loops).
pub const WALK_KEYS: usize = 17;

/// Each animated joint's angle (degrees) at cycle phase `phase` (radians): positive swings
/// the bone forward, negative back.
fn walk_angle(joint: &str, phase: Real) -> Option<Real> {
    let (s, c) = phase.sin_cos();
    // The right side is half a cycle behind the left.
    let (sr, cr) = (-s, -c);
    Some(match joint {
        "LeftUpLeg" => 25.0 * s,
        "RightUpLeg" => 25.0 * sr,
        // The knee folds (the shin swings back) while the leg swings forward.
        "LeftLeg" => -40.0 * c.max(0.0) - 5.0,
        "RightLeg" => -40.0 * cr.max(0.0) - 5.0,
        // The foot keeps roughly level: against the thigh and the knee.
        "LeftFoot" => -25.0 * s + 40.0 * c.max(0.0) * 0.5,
        "RightFoot" => -25.0 * sr + 40.0 * cr.max(0.0) * 0.5,
        "LeftArm" => 15.0 * sr,
        "RightArm" => 15.0 * s,
        "LeftForeArm" => 10.0 + 10.0 * sr.max(0.0),
        "RightForeArm" => 10.0 + 10.0 * s.max(0.0),
        _ => return None,
    })
}

/// The walk cycle on a rig whose joints are named (see the module docs); `world` are the
/// joints' bind frames (rigid, the user's coordinates), `up` and `forward` the body's
/// directions (unit). `None` when the rig lacks the legs' names.
pub fn walk_clip(
    names: &[&str],
    world: &[Mat4],
    parents: &[Option<u32>],
    up: Vec3,
    forward: Vec3,
) -> Option<Clip> {
    let canonical: Vec<Option<&str>> = names.iter().map(|n| mixamo_name(n)).collect();
    let find = |m: &str| canonical.iter().position(|c| *c == Some(m));
    for required in ["Hips", "LeftUpLeg", "LeftLeg", "RightUpLeg", "RightLeg"] {
        find(required)?;
    }
    let n = names.len();
    let mut child = vec![None; n];
    for (k, p) in parents.iter().enumerate() {
        if let Some(p) = p {
            child[*p as usize].get_or_insert(k);
        }
    }
    let origin = |m: &Mat4| [m[0][3], m[1][3], m[2][3]];
    let local = crate::local_frames(world, parents);
    let times: Vec<Real> = (0..WALK_KEYS).map(|i| i as Real / (WALK_KEYS - 1) as Real).collect();
    let mut tracks = Vec::new();
    for k in 0..n {
        let Some(name) = canonical[k] else { continue };
        // The world axis of the swing: the bone's direction × forward (a spine twists
        // about up instead).
        let axis = if name == "Spine1" {
            up
        } else {
            if walk_angle(name, 0.0).is_none() {
                continue;
            }
            let from = origin(&world[k]);
            let to = match child[k] {
                Some(c) => origin(&world[c]),
                None => match parents[k] {
                    Some(p) => crate::add(from, sub(from, origin(&world[p as usize]))),
                    None => continue,
                },
            };
            let d = sub(to, from);
            let a = cross(d, forward);
            if norm(a) > 0.2 * norm(d) {
                scale(a, 1.0 / norm(a))
            } else {
                // A bone along forward (a foot): about forward × up, toes up for positive.
                let a = cross(forward, up);
                scale(a, 1.0 / norm(a).max(1e-300))
            }
        };
        // In the joint's own bind frame.
        let r = &world[k];
        let axis_local = [
            r[0][0] * axis[0] + r[1][0] * axis[1] + r[2][0] * axis[2],
            r[0][1] * axis[0] + r[1][1] * axis[1] + r[2][1] * axis[2],
            r[0][2] * axis[0] + r[1][2] * axis[1] + r[2][2] * axis[2],
        ];
        let keys = times
            .iter()
            .map(|&t| {
                let phase = 2.0 * std::f64::consts::PI * t;
                let deg = if name == "Spine1" {
                    4.0 * phase.sin()
                } else {
                    walk_angle(name, phase).unwrap_or(0.0)
                };
                mat4_mul(&local[k], &mat4_rotation(axis_local, deg.to_radians()))
            })
            .collect();
        tracks.push((k, keys));
    }
    Some(Clip { name: "walk", times, tracks })
}

/// World transforms of every joint at key `key` of `clip` (joints without a track keep
/// their bind local transforms); parents before children.
pub fn pose(clip: &Clip, key: usize, local: &[Mat4], parents: &[Option<u32>]) -> Vec<Mat4> {
    let mut here: Vec<Mat4> = local.to_vec();
    for (k, keys) in &clip.tracks {
        here[*k] = keys[key];
    }
    let mut world = here.clone();
    for k in 0..local.len() {
        if let Some(p) = parents[k] {
            world[k] = mat4_mul(&world[p as usize], &here[k]);
        }
    }
    world
}

/// Which demo clip a writer adds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Demo {
    /// [`bend_clip`].
    Bend,
    /// [`walk_clip`].
    Walk,
}

/// The clip `demo` asks for on a rig with bind frames `world` (`names`, `parents` as the
/// joints'): `forward` is the body's facing (`None` when the skeleton was not named as a
/// body standing along `up`). An error says why a rig cannot walk.
pub fn demo_clip(
    demo: Demo,
    names: &[&str],
    world: &[Mat4],
    parents: &[Option<u32>],
    up: Vec3,
    forward: Option<Vec3>,
    degrees: Real,
) -> Result<Clip, &'static str> {
    match demo {
        Demo::Bend => Ok(bend_clip(&crate::local_frames(world, parents), parents, degrees)),
        Demo::Walk => {
            let forward = forward.ok_or(
                "the walk needs a rig named as a biped standing along the up axis (skeletonize --skeleton-kind biped, --up-axis)",
            )?;
            walk_clip(names, world, parents, up, forward).ok_or(
                "the walk needs the joints Hips, LeftUpLeg, LeftLeg, RightUpLeg and RightLeg",
            )
        }
    }
}
