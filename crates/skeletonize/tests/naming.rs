//! Retarget-ready names from the mesh alone: bipeds get every required Mixamo joint with
//! left and right by the body's own facing, quadrupeds and hands are recognised, and a
//! mesh turned on its side (no up axis declared) is still a biped.

use rig_geom::{cross, dot, sub, Real, Vec3};
use rig_ir::{BodyKind, Skeleton};
use skeletonize::{KindChoice, Options, Scheme};

fn skeleton_of_source(source: rig_ir::SourceMesh, options: &Options) -> Skeleton {
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    let contracted = contract::run(graph, &Default::default()).unwrap();
    skeletonize::run(contracted, options).unwrap()
}

fn skeleton_of(path: &std::path::Path, options: &Options) -> Skeleton {
    skeleton_of_source(mesh_io::load_path(path, None).unwrap(), options)
}

/// A dev mesh or a rigged model's mesh by file name.
fn data_mesh(name: &str) -> Option<std::path::PathBuf> {
    let data = test_data::shared_data()?;
    test_data::dev_meshes().into_iter().find(|p| p.file_name().is_some_and(|f| f == name)).or_else(
        || {
            let stem = name.split('.').next().unwrap();
            Some(data.join("rigged").join(stem).join(name)).filter(|p| p.exists())
        },
    )
}

const REQUIRED: [&str; 6] = ["Hips", "Spine", "Spine1", "Spine2", "Neck", "Head"];
const PER_SIDE: [&str; 8] =
    ["Shoulder", "Arm", "ForeArm", "Hand", "UpLeg", "Leg", "Foot", "ToeBase"];
/// Each named joint's Mixamo parent.
const PARENT: [(&str, &str); 13] = [
    ("Spine", "Hips"),
    ("Spine1", "Spine"),
    ("Spine2", "Spine1"),
    ("Neck", "Spine2"),
    ("Head", "Neck"),
    ("LeftShoulder", "Spine2"),
    ("LeftArm", "LeftShoulder"),
    ("LeftForeArm", "LeftArm"),
    ("LeftHand", "LeftForeArm"),
    ("LeftUpLeg", "Hips"),
    ("LeftLeg", "LeftUpLeg"),
    ("LeftFoot", "LeftLeg"),
    ("LeftToeBase", "LeftFoot"),
];

fn index(s: &Skeleton, name: &str) -> usize {
    s.joints
        .iter()
        .position(|j| j.name == name)
        .unwrap_or_else(|| panic!("no joint {name} in {:?}", names(s)))
}

fn names(s: &Skeleton) -> Vec<&str> {
    s.joints.iter().map(|j| j.name.as_str()).collect()
}

fn at(s: &Skeleton, name: &str) -> Vec3 {
    s.joints[index(s, name)].position
}

/// The mean of the mesh's vertices in the lowest 4 % of its height within `r` of `near`
/// (horizontally): a foot's sole, in user units.
fn sole(s: &Skeleton, near: Vec3, up: Vec3, r: Real) -> Option<Vec3> {
    let g = &s.contracted.graph;
    let p: Vec<Vec3> = g.welded.positions.iter().map(|&q| g.normalization.to_user(q)).collect();
    let (lo, hi) = p.iter().fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), q| {
        (a.min(dot(*q, up)), b.max(dot(*q, up)))
    });
    let level = |v: Vec3| sub(v, rig_geom::scale(up, dot(v, up)));
    let on: Vec<Vec3> = p
        .iter()
        .copied()
        .filter(|&q| dot(q, up) <= lo + 0.04 * (hi - lo))
        .filter(|&q| rig_geom::norm(level(sub(q, near))) <= r)
        .collect();
    (!on.is_empty()).then(|| {
        let s = on.iter().fold([0.0; 3], |a, &q| rig_geom::add(a, q));
        rig_geom::scale(s, 1.0 / on.len() as Real)
    })
}

/// The mean of the mesh's vertices in the top `f` of its height (user units).
fn top_centroid(s: &Skeleton, up: Vec3, f: Real) -> Vec3 {
    let g = &s.contracted.graph;
    let p: Vec<Vec3> = g.welded.positions.iter().map(|&q| g.normalization.to_user(q)).collect();
    let hi = p.iter().map(|q| dot(*q, up)).fold(Real::NEG_INFINITY, Real::max);
    let lo = p.iter().map(|q| dot(*q, up)).fold(Real::INFINITY, Real::min);
    let top: Vec<Vec3> = p.into_iter().filter(|q| dot(*q, up) >= hi - f * (hi - lo)).collect();
    let sum = top.iter().fold([0.0; 3], |a, &q| rig_geom::add(a, q));
    rig_geom::scale(sum, 1.0 / top.len() as Real)
}

/// smpl_man, smplx, the low-poly knight and test_animation are bipeds with every required
/// Mixamo joint in Mixamo's hierarchy, rooted at the hips; the left side is the body's own
/// left (up × forward), and forward is where the soles of the feet extend from the ankles.
#[test]
fn bipeds_get_every_required_mixamo_joint() {
    for name in ["smpl_man.obj", "smplx_neutral.obj", "decimated_knight.off", "test_animation.off"]
    {
        let Some(path) = data_mesh(name) else {
            assert!(std::env::var_os("MESHRIG_REQUIRE_DATA").is_none(), "{name} is missing");
            continue;
        };
        let s = skeleton_of(&path, &Options::default());
        let body = s.report.body.clone().unwrap_or_else(|| panic!("{name}: no body report"));
        assert_eq!(body.kind, BodyKind::Biped, "{name}: {body:?}");
        assert!(body.confidence >= 0.5, "{name}: {body:?}");
        assert_eq!(body.scheme, "mixamo");
        assert_eq!(s.joints[0].name, "Hips", "{name}");
        for n in REQUIRED {
            index(&s, n);
        }
        for side in ["Left", "Right"] {
            for n in PER_SIDE {
                index(&s, &format!("{side}{n}"));
            }
        }
        for (child, parent) in PARENT {
            for (a, b) in [
                (child.to_string(), parent.to_string()),
                (child.replace("Left", "Right"), parent.replace("Left", "Right")),
            ] {
                let p = s.joints[index(&s, &a)].parent.map(|p| s.joints[p as usize].name.as_str());
                assert_eq!(p, Some(b.as_str()), "{name}: the parent of {a}");
            }
        }
        let (up, forward) = (body.up, body.forward);
        let left = cross(up, forward);
        let hips = at(&s, "Hips");
        for n in ["Hand", "Foot", "Arm", "UpLeg"] {
            assert!(dot(sub(at(&s, &format!("Left{n}")), hips), left) > 0.0, "{name}: Left{n}");
            assert!(dot(sub(at(&s, &format!("Right{n}")), hips), left) < 0.0, "{name}: Right{n}");
        }
        // The soles reach forward of the ankles (the heel is short) or, where the feet are
        // blocks centred under the ankles (the knight), the head's mass is in front of the
        // neck; a figure with neither faces +z.
        let height = dot(sub(at(&s, "Head"), at(&s, "LeftFoot")), up);
        let reach: Real = ["Left", "Right"]
            .iter()
            .map(|side| {
                let foot = at(&s, &format!("{side}Foot"));
                let sole =
                    sole(&s, foot, up, 0.1 * height).unwrap_or_else(|| panic!("{name}: no sole"));
                dot(sub(sole, foot), forward)
            })
            .sum();
        if reach.abs() > 0.02 * height {
            assert!(reach > 0.0, "{name}: the soles are behind the ankles ({reach:.4})");
        } else {
            let head = top_centroid(&s, up, 0.12);
            let lean = dot(sub(head, at(&s, "Neck")), forward);
            if lean.abs() > 0.01 * height {
                assert!(lean > 0.0, "{name}: feet say nothing, and the head is behind the neck");
            } else {
                // Flat, front-back symmetric (test_animation): the y-up files' convention.
                assert!(forward[2] > 0.9, "{name}: no facing cue, and not +z: {forward:?}");
            }
        }
        eprintln!(
            "{name:<22} fit {:.2}, facing {:?}, {} joints",
            body.confidence,
            forward,
            s.joints.len()
        );
    }
}

/// SMPL's own convention: y up, facing +z, the left hand at +x.
#[test]
fn smpl_faces_plus_z_with_its_left_hand_at_plus_x() {
    let Some(path) = data_mesh("smpl_man.obj") else { return };
    let s = skeleton_of(&path, &Options::default());
    let body = s.report.body.clone().unwrap();
    assert!(body.forward[2] > 0.9, "{body:?}");
    assert!(at(&s, "LeftHand")[0] > 0.5 && at(&s, "RightHand")[0] < -0.5);
    // Five fingers a hand, the thumb in front (+z) of the pinky.
    for side in ["Left", "Right"] {
        for f in ["Thumb", "Index", "Middle", "Ring", "Pinky"] {
            for k in 1..=3 {
                index(&s, &format!("{side}Hand{f}{k}"));
            }
        }
        let thumb = at(&s, &format!("{side}HandThumb3"));
        let pinky = at(&s, &format!("{side}HandPinky3"));
        assert!(thumb[2] > pinky[2] + 0.05, "{side}: thumb {thumb:?}, pinky {pinky:?}");
    }
}

/// smpl_man lying on its back in a file without an up axis (y → z): the other axis
/// directions are tried and z fits.
#[test]
fn a_biped_turned_z_up_is_still_a_biped() {
    let Some(path) = data_mesh("smpl_man.obj") else { return };
    let mut source = mesh_io::load_path(&path, None).unwrap();
    for p in &mut source.positions {
        *p = [p[0], -p[2], p[1]];
    }
    source.normals.iter_mut().for_each(|n| *n = [n[0], -n[2], n[1]]);
    let s = skeleton_of_source(source, &Options::default());
    let body = s.report.body.clone().unwrap();
    assert_eq!(body.kind, BodyKind::Biped, "{body:?}");
    assert!(body.up[2] > 0.99, "{body:?}");
    assert!(body.forward[1] < -0.9, "+z became -y: {body:?}");
    assert!(at(&s, "LeftHand")[0] > 0.5);
}

/// The horse (posed, z up in a file that says nothing) and the camel are quadrupeds: legs,
/// spine, neck and head named, the head forward.
#[test]
fn quadrupeds_are_recognised_and_face_their_heads() {
    for (name, head_way) in
        [("horse_v1987.off", [0.0, -1.0, 0.0]), ("camel_b.obj", [0.0, 0.0, 1.0])]
    {
        let Some(path) = data_mesh(name) else { continue };
        let s = skeleton_of(&path, &Options::default());
        let body = s.report.body.clone().unwrap();
        assert_eq!(body.kind, BodyKind::Quadruped, "{name}: {body:?}");
        assert!(dot(body.forward, head_way) > 0.9, "{name}: {body:?}");
        assert_eq!(s.joints[0].name, "Hips");
        for n in ["Spine", "Neck", "Head"] {
            index(&s, n);
        }
        for side in ["Left", "Right"] {
            for n in ["UpLeg", "Leg", "Foot", "ToeBase", "Shoulder", "Arm", "ForeArm", "Hand"] {
                index(&s, &format!("{side}{n}"));
            }
        }
        assert!(dot(sub(at(&s, "Head"), at(&s, "Hips")), body.forward) > 0.0, "{name}");
    }
}

/// The bundled stretching cat's front legs touch from the chest to the paws, so they
/// contract to one chain, twice as wide across the body as a hind leg. That chain is split
/// in two: the cat is a quadruped facing its head (−x), with both front legs named, one on
/// each side — their paws apart across the body by at least a third of the fused paws'
/// width, and each front leg's joints standing for vertices on its own side.
#[test]
fn front_legs_modelled_touching_become_two_legs() {
    let s = skeleton_of(&test_data::fixture("cat_lowres.obj"), &Options::default());
    let body = s.report.body.clone().unwrap();
    assert_eq!(body.kind, BodyKind::Quadruped, "{body:?}");
    assert_eq!(body.split, 1, "{body:?}");
    assert!(body.forward[0] < -0.9, "the cat's head is at -x: {body:?}");
    assert_eq!(s.joints[0].name, "Hips");
    for side in ["Left", "Right"] {
        for n in ["UpLeg", "Leg", "Foot", "Shoulder", "Arm", "ForeArm", "Hand", "Hand_End"] {
            index(&s, &format!("{side}{n}"));
        }
    }
    assert!(dot(sub(at(&s, "Head"), at(&s, "Hips")), body.forward) > 0.0);
    let left = cross(body.up, body.forward);
    let g = &s.contracted.graph;
    let across = |v: u32| dot(g.normalization.to_user(g.welded.positions[v as usize]), left);
    let (l, r) = (at(&s, "LeftHand_End"), at(&s, "RightHand_End"));
    let middle = 0.5 * (dot(l, left) + dot(r, left));
    // The fused paws' width across: their sole's extent.
    let paws = rig_geom::scale(rig_geom::add(l, r), 0.5);
    let sole: Vec<Real> = {
        let p: Vec<Vec3> = g.welded.positions.iter().map(|&q| g.normalization.to_user(q)).collect();
        let lo = p.iter().map(|q| dot(*q, body.up)).fold(Real::INFINITY, Real::min);
        let hi = p.iter().map(|q| dot(*q, body.up)).fold(Real::NEG_INFINITY, Real::max);
        p.iter()
            .filter(|q| dot(**q, body.up) <= lo + 0.1 * (hi - lo))
            .filter(|q| dot(sub(**q, paws), body.forward).abs() < 0.1 * (hi - lo))
            .map(|q| dot(*q, left))
            .collect()
    };
    let width = sole.iter().copied().fold(Real::NEG_INFINITY, Real::max)
        - sole.iter().copied().fold(Real::INFINITY, Real::min);
    let gap = dot(sub(l, r), left);
    eprintln!("cat: front paws {gap:.3} apart across, the fused paws {width:.3} wide");
    assert!(gap > width / 3.0, "front paws {gap:.3} apart, the paws {width:.3} wide");
    // Each front leg's regions lie on its side of the two paws' middle.
    let children = rig_ir::children_of(&s.joints);
    for (side, sign) in [("Left", 1.0), ("Right", -1.0)] {
        let mut stack = vec![index(&s, &format!("{side}Arm"))];
        let (mut on, mut all) = (0usize, 0usize);
        while let Some(k) = stack.pop() {
            for &v in &s.joints[k].vertices {
                all += 1;
                on += usize::from(sign * (across(v) - middle) > 0.0);
            }
            stack.extend(&children[k]);
        }
        assert!(all > 0 && on as Real >= 0.9 * all as Real, "{side}: {on} of {all} on its side");
    }
}

/// The alligator is a flat cut-out seen from the side (every z = 0, its triangles facing
/// +z): one leg of each pair shows. It is a quadruped facing its head (−x) whose two legs
/// are named on the side it faces (left = up × forward = +z); with its triangles reversed
/// (facing −z) the same legs are the right ones. No name of the hidden side is made up.
#[test]
fn a_side_view_cut_out_is_named_on_the_side_it_shows() {
    let Some(path) = data_mesh("alligator.obj") else { return };
    let m = mesh_io::load_path(&path, None).unwrap();
    let mut flipped = m.clone();
    flipped.triangles = m.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect();
    for (mesh, shown, hidden) in [(m, "Left", "Right"), (flipped, "Right", "Left")] {
        let s = skeleton_of_source(mesh, &Options::default());
        let body = s.report.body.clone().unwrap();
        assert_eq!(body.kind, BodyKind::Quadruped, "{shown}: {body:?}");
        assert!(body.forward[0] < -0.9, "the head is at -x: {body:?}");
        assert_eq!(s.joints[0].name, "Hips");
        for n in ["Spine", "Neck", "Head", "Tail"] {
            index(&s, n);
        }
        for n in ["UpLeg", "Leg", "Foot", "ToeBase", "Shoulder", "Arm", "ForeArm", "Hand"] {
            index(&s, &format!("{shown}{n}"));
            let h = format!("{hidden}{n}");
            assert!(!names(&s).contains(&h.as_str()), "{h} in {:?}", names(&s));
        }
        // The front leg is the one at the head's end.
        let (hand, foot) = (at(&s, &format!("{shown}Hand")), at(&s, &format!("{shown}Foot")));
        assert!(dot(sub(hand, foot), body.forward) > 0.0);
    }
}

/// Hands are hands; a fish and a rubber duck are none of the three.
#[test]
fn hands_and_other_bodies_are_told_apart() {
    for (name, kind) in [
        ("hand_lowres.obj", BodyKind::Hand),
        ("left.glb", BodyKind::Hand),
        ("blub_lowres.obj", BodyKind::Other),
        ("bob_small.ply", BodyKind::Other),
    ] {
        let path = match name {
            "left.glb" => {
                test_data::shared_data().map(|d| d.join("rigged/webxr_hand_left/left.glb"))
            }
            _ => data_mesh(name),
        };
        let Some(path) = path.filter(|p| p.exists()) else { continue };
        let s = skeleton_of(&path, &Options::default());
        let body = s.report.body.clone().unwrap();
        assert_eq!(body.kind, kind, "{name}: {body:?}");
        if kind == BodyKind::Hand {
            assert!(s.joints[0].name.ends_with("Hand"), "{name}: {:?}", names(&s));
        } else {
            // Neither a body nor a hand: the generic names stay.
            assert!(body.scheme.is_empty() && s.joints[0].name == "root", "{name}");
        }
    }
}

/// The default skeleton of a data mesh that must be a biped, and its body report; `None`
/// when the data is missing and not required.
fn biped(name: &str) -> Option<(Skeleton, rig_ir::BodyReport)> {
    let Some(path) = data_mesh(name) else {
        assert!(std::env::var_os("MESHRIG_REQUIRE_DATA").is_none(), "{name} is missing");
        return None;
    };
    let s = skeleton_of(&path, &Options::default());
    let body = s.report.body.clone().unwrap();
    assert_eq!(body.kind, BodyKind::Biped, "{name}: {body:?}");
    Some((s, body))
}

/// A head that ears, a trunk or a beak branch off still ends at its crown: the elephant's
/// and the penguin's `HeadTop_End` hangs from `Head`, above it, beside the other branches.
#[test]
fn a_head_with_ears_or_a_beak_still_ends_at_the_crown() {
    for name in ["elephant.obj", "penguin.obj"] {
        let Some((s, body)) = biped(name) else { continue };
        let (head, end) = (index(&s, "Head"), index(&s, "HeadTop_End"));
        assert_eq!(s.joints[end].parent, Some(head as u32), "{name}");
        let branches = s.joints.iter().filter(|j| j.parent == Some(head as u32)).count();
        assert!(branches >= 2, "{name}: the head has its other branches: {:?}", names(&s));
        let rise = dot(sub(at(&s, "HeadTop_End"), at(&s, "Head")), body.up);
        let neck = dot(sub(at(&s, "Head"), at(&s, "Hips")), body.up);
        assert!(rise > 0.1 * neck, "{name}: the crown {rise} above the head (hips to head {neck})");
    }
}

const DIGITS: [&str; 5] = ["Thumb", "Index", "Middle", "Ring", "Pinky"];

/// Every digit's chain from the wrist (`{side}Hand`, the root), in order.
fn finger_chains(s: &Skeleton, side: &str) -> Vec<Vec<usize>> {
    let hand = index(s, &format!("{side}Hand"));
    assert_eq!(hand, 0, "the wrist is the root: {:?}", names(s));
    DIGITS
        .iter()
        .map(|d| {
            let mut chain = vec![hand];
            if *d != "Thumb" {
                chain.push(index(s, &format!("{side}Hand{d}Metacarpal")));
            }
            chain.extend((1..=4).map(|k| index(s, &format!("{side}Hand{d}{k}"))));
            for w in chain.windows(2) {
                let parent = s.joints[w[1]].parent.map(|p| p as usize);
                assert_eq!(parent, Some(w[0]), "{d}: {:?}", names(s));
            }
            chain
        })
        .collect()
}

/// A hand on its own is rooted at its wrist, each finger a metacarpal and four joints,
/// the thumb four. The WebXR left hand is named a left hand and mirrored a right one (the
/// palm faces where the thumb stands out of the fingers' fan), each named digit's tip is
/// nearest the artist's tip of that digit, and the wrist is near the artist's wrist.
#[test]
fn a_hand_alone_is_rooted_at_the_wrist_with_named_fingers() {
    let Some(data) = test_data::shared_data() else { return };
    let dir = data.join("rigged/webxr_hand_left");
    let gt: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("webxr_hand_left_gt.json")).unwrap(),
    )
    .unwrap();
    let gt_joint = |name: &str| -> Vec3 {
        let j = gt["joints"].as_array().unwrap().iter().find(|j| j["name"] == name);
        let p = j.unwrap_or_else(|| panic!("{name}"))["position"].as_array().unwrap().clone();
        [0, 1, 2].map(|i| p[i].as_f64().unwrap() as Real)
    };
    let gt_tip = |digit: &str| match digit {
        "Thumb" => gt_joint("thumb-tip"),
        d => gt_joint(&format!("{}-finger-tip", d.to_lowercase())),
    };
    let m = mesh_io::load_path(&dir.join("webxr_hand_left_bind.obj"), None).unwrap();
    let mut mirrored = m.clone();
    mirrored.positions.iter_mut().chain(&mut mirrored.normals).for_each(|p| p[0] = -p[0]);
    mirrored.triangles = m.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect();
    for (mesh, side, flip) in [(m, "Left", 1.0), (mirrored, "Right", -1.0)] {
        let s = skeleton_of_source(mesh, &Options::default());
        let body = s.report.body.clone().unwrap();
        assert_eq!(body.kind, BodyKind::Hand, "{side}: {body:?}");
        let chains = finger_chains(&s, side);
        for digit in DIGITS {
            let mut tip = gt_tip(digit);
            tip[0] *= flip;
            let nearest = (0..5)
                .min_by(|&a, &b| {
                    let end = |c: usize| s.joints[*chains[c].last().unwrap()].position;
                    let (da, db) = (rig_geom::dist(end(a), tip), rig_geom::dist(end(b), tip));
                    da.total_cmp(&db)
                })
                .unwrap();
            assert_eq!(DIGITS[nearest], digit, "{side}: {:?}", names(&s));
        }
        // The wrist where the hand stops narrowing, short of the mesh's cut: 0.011 of the
        // diagonal from the artist's wrist (at the cut's end of the palm's region, before:
        // 0.051).
        let mut wrist = gt_joint("wrist");
        wrist[0] *= flip;
        let off =
            rig_geom::dist(s.joints[0].position, wrist) * s.contracted.graph.normalization.scale;
        assert!(off <= 0.025, "{side}: the wrist {off:.4} of the diagonal from the artist's");
    }
    // The bundled low-poly hand: the same chains (its side is not asserted: its thumb
    // hardly stands out of the fan).
    let Some(path) = data_mesh("hand_lowres.obj") else { return };
    let s = skeleton_of(&path, &Options::default());
    let side = if s.joints[0].name.starts_with("Left") { "Left" } else { "Right" };
    finger_chains(&s, side);
}

/// The Unity and Blender spellings, and `none`.
#[test]
fn unity_and_blender_spellings() {
    let Some(path) = data_mesh("decimated_knight.off") else { return };
    let source = mesh_io::load_path(&path, None).unwrap();
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    let contracted = contract::run(graph, &Default::default()).unwrap();
    let with = |scheme, kind| {
        let o = Options { scheme, kind, ..Options::default() };
        skeletonize::run(contracted.clone(), &o).unwrap()
    };
    let unity = with(Scheme::Unity, KindChoice::Auto);
    for n in [
        "Hips",
        "Chest",
        "UpperChest",
        "LeftUpperArm",
        "LeftLowerArm",
        "RightUpperLeg",
        "RightLowerLeg",
        "LeftToes",
    ] {
        index(&unity, n);
    }
    let blender = with(Scheme::Blender, KindChoice::Auto);
    for n in [
        "hips",
        "spine",
        "chest",
        "neck",
        "head",
        "upper_arm.L",
        "forearm.R",
        "thigh.L",
        "shin.R",
        "foot.L",
        "toe.R",
    ] {
        index(&blender, n);
    }
    let mixamo = with(Scheme::Mixamo, KindChoice::Auto);
    // The same joints, spelled differently.
    assert_eq!(mixamo.joints.len(), unity.joints.len());
    assert_eq!(mixamo.joints.len(), blender.joints.len());
    for (a, b) in mixamo.joints.iter().zip(&blender.joints) {
        assert_eq!(a.position, b.position);
    }
    let none = with(Scheme::Mixamo, KindChoice::None);
    assert_eq!(none.joints[0].name, "root");
    assert!(none.report.body.is_none());
}

/// The nearest hit of the ray from `o` along `d` on the triangles (brute force).
fn ray_hit(v: &[Vec3], tris: &[[u32; 3]], o: Vec3, d: Vec3) -> Option<Real> {
    let mut best: Option<Real> = None;
    for t in tris {
        let [a, b, c] = t.map(|i| v[i as usize]);
        let (e1, e2) = (sub(b, a), sub(c, a));
        let p = cross(d, e2);
        let det = dot(e1, p);
        if det.abs() < 1e-15 {
            continue;
        }
        let s = sub(o, a);
        let u = dot(s, p) / det;
        let q = cross(s, e1);
        let w = dot(d, q) / det;
        if u < 0.0 || w < 0.0 || u + w > 1.0 {
            continue;
        }
        let t = dot(e2, q) / det;
        if t > 0.0 && best.is_none_or(|b| t < b) {
            best = Some(t);
        }
    }
    best
}

/// Spine joints stand in the middle of the trunk, front to back: a joint at its region's
/// vertex centroid leaned to the side the region covers (the elephant's `Spine1` region is
/// mostly its back: the joint stood at a fifth of the trunk's depth from the back).
/// Measured, the lean |front − back| / (front + back) of the surface along the body's facing:
/// before the joints were centred in the trunk's cross-sections, elephant `Spine1` 0.44,
/// smplx `Spine2` 0.50 and smpl_man `Spine2` 0.63 (the chest joint at the back or the
/// breast); after, at most 0.21 (smpl_man's chest section holds the T-posed arms) and
/// 0.14 elsewhere.
#[test]
fn spine_joints_stand_in_the_middle_of_the_trunk() {
    for name in [
        "elephant.obj",
        "smplx_neutral.obj",
        "smpl_man.obj",
        "test_animation.off",
        "decimated_knight.off",
        "penguin.obj",
    ] {
        let Some((s, body)) = biped(name) else { continue };
        let g = &s.contracted.graph;
        let (v, tris) = (&g.welded.positions, &g.welded.triangles);
        let mut worst: Real = 0.0;
        for spine in ["Spine", "Spine1", "Spine2"] {
            let p = g.normalization.to_normalized(at(&s, spine));
            let f = body.forward;
            let back = [-f[0], -f[1], -f[2]];
            let (Some(front), Some(behind)) = (ray_hit(v, tris, p, f), ray_hit(v, tris, p, back))
            else {
                panic!("{name}: {spine} is not inside the trunk");
            };
            let lean = (front - behind).abs() / (front + behind);
            eprintln!("{name}: {spine} front {front:.4} back {behind:.4} lean {lean:.3}");
            worst = worst.max(lean);
        }
        assert!(worst <= 0.25, "{name}: a spine joint leans {worst:.3} to the front or back");
    }
}

/// A quadruped's `Head` is where its ears or horns branch off, not an ear, a horn or the
/// muzzle beyond: its region holds more of the mesh than any joint below it, a `Neck`
/// comes between it and the chest, the branches off it in mirror pairs keep generic names,
/// and a `HeadTop_End`, if any, is on the mirror plane. (Before, koala_100k's `Head` was on
/// its left cheek and `HeadTop_End` on its left ear; wuson's `Head` was a horn.)
#[test]
fn a_quadrupeds_head_is_where_its_ears_or_horns_branch_off() {
    for name in ["koala_100k.obj", "wuson.obj"] {
        let Some(path) = data_mesh(name) else {
            assert!(std::env::var_os("MESHRIG_REQUIRE_DATA").is_none(), "{name} is missing");
            continue;
        };
        let s = skeleton_of(&path, &Options::default());
        let body = s.report.body.clone().unwrap();
        assert_eq!(body.kind, BodyKind::Quadruped, "{name}: {body:?}");
        let head = index(&s, "Head");
        let below: Vec<usize> = (0..s.joints.len())
            .filter(|&k| {
                let mut p = s.joints[k].parent;
                while let Some(q) = p {
                    if q as usize == head {
                        return true;
                    }
                    p = s.joints[q as usize].parent;
                }
                false
            })
            .collect();
        let size = |k: usize| s.joints[k].vertices.len();
        for &k in &below {
            assert!(size(head) > size(k), "{name}: {} is larger than Head", s.joints[k].name);
        }
        let neck = s.joints[head].parent.unwrap() as usize;
        assert!(s.joints[neck].name.starts_with("Neck"), "{name}: {:?}", names(&s));
        let mirror = s.report.mirror.unwrap();
        let side = |k: usize| {
            let p = sub(s.joints[k].position, mirror.point);
            dot(p, mirror.normal) * s.contracted.graph.normalization.scale
        };
        let pairs = s.report.mirror_pairs.iter().filter(|[a, b]| {
            [a, b].iter().all(|&&k| s.joints[k as usize].parent == Some(head as u32))
        });
        assert!(pairs.count() >= 1, "{name}: no mirrored branches off the head: {:?}", names(&s));
        for &k in &below {
            let n = &s.joints[k].name;
            assert!(n == "HeadTop_End" || n.starts_with("joint_"), "{name}: {n} below Head");
            if n == "HeadTop_End" {
                assert!(side(k).abs() < 0.02, "{name}: HeadTop_End {} off the plane", side(k));
            }
        }
    }
}

/// An arm that ends in a hand (rigged/arm, BBW's) is rooted at its far end, and its hand
/// joint is at the wrist — where the hand stops narrowing towards the forearm — with the
/// named fingers' chains from it: 0.030 of the diagonal from its artist's wrist (before,
/// the joint stayed in the palm, 0.090 away).
#[test]
fn an_arm_ending_in_a_hand_has_its_hand_joint_at_the_wrist() {
    let Some(data) = test_data::shared_data() else { return };
    let dir = data.join("rigged/arm");
    let gt: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("arm_gt.json")).unwrap()).unwrap();
    // The artist's chain: shoulder, upper arm, elbow, wrist, hand's end.
    let p = gt["joints"][3]["position"].as_array().unwrap().clone();
    let wrist: Vec3 = [0, 1, 2].map(|i| p[i].as_f64().unwrap() as Real);
    let s = skeleton_of(&dir.join("arm_bind.obj"), &Options::default());
    assert_eq!(s.report.body.as_ref().unwrap().kind, BodyKind::Hand);
    let hand = (0..s.joints.len())
        .find(|&k| s.joints[k].name.ends_with("Hand"))
        .unwrap_or_else(|| panic!("no hand joint: {:?}", names(&s)));
    assert_ne!(hand, 0, "the root is the arm's far end");
    // Its named fingers hang from it (the pinky's chain reaches the palm through the
    // others' and keeps generic names).
    let fingers = s
        .joints
        .iter()
        .filter(|j| j.parent == Some(hand as u32) && j.name.starts_with(&s.joints[hand].name))
        .count();
    assert!(fingers >= 4, "{fingers} named fingers off the hand: {:?}", names(&s));
    let off =
        rig_geom::dist(s.joints[hand].position, wrist) * s.contracted.graph.normalization.scale;
    assert!(off <= 0.045, "the hand joint {off:.4} of the diagonal from the artist's wrist");
}
