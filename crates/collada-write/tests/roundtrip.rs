//! What the document says, read back with roxmltree, equals the rig frame.

mod common;

use common::{dae_of, read_back, rig_of};
use test_data::fixture;

/// Mesh, joints (bind and scene pose, frames along the bones), hierarchy and weights survive
/// the round trip, on a mesh with UV seams and quads, an open one, and one whose file
/// splits vertices.
#[test]
fn skeleton_weights_and_mesh_read_back_equal_the_rig() {
    for name in ["spot_control_mesh.obj", "hand_lowres.obj", "webxr_hand_left_bind.obj"] {
        let rig = rig_of(&fixture(name));
        let text = String::from_utf8(dae_of(&rig, &Default::default())).unwrap();
        let back = read_back(&text);
        let src = &rig.skeleton.contracted.graph.source;
        assert_eq!(back.positions, src.positions, "{name}: positions are the user's, unchanged");
        assert_eq!(back.triangles, src.triangles, "{name}");
        let joints = &rig.skeleton.joints;
        assert_eq!(back.joint_names.len(), joints.len(), "{name}");
        for (k, j) in joints.iter().enumerate() {
            assert_eq!(back.joint_names[k], j.name, "{name}");
            let scale = 1.0 + j.position.iter().map(|c| c.abs()).fold(0.0, f64::max);
            for d in 0..3 {
                assert!(
                    (back.bind_positions[k][d] - j.position[d]).abs() <= 1e-12 * scale,
                    "{name}: joint {k} bind"
                );
                assert!(
                    (back.scene_positions[k][d] - j.position[d]).abs() <= 1e-12 * scale,
                    "{name}: joint {k} scene pose = bind pose"
                );
            }
            assert_eq!(back.parents[k], j.parent.map(|p| p as usize), "{name}: joint {k}");
            for r in 0..3 {
                for c in 0..4 {
                    let (a, b) = (back.bind_frames[k][r][c], back.scene_frames[k][r][c]);
                    assert!((a - b).abs() <= 1e-12 * scale, "{name}: joint {k} frame");
                }
            }
        }
        // Each joint's +y runs along its bone: to one of its children, or on from its
        // parent for a leaf.
        let children = rig_ir::children_of(joints);
        for (k, j) in joints.iter().enumerate() {
            let f = &back.bind_frames[k];
            let y = [f[0][1], f[1][1], f[2][1]];
            let unit = |v: [f64; 3]| rig_geom::scale(v, 1.0 / rig_geom::norm(v));
            let along = |v: [f64; 3]| rig_geom::dot(y, unit(v)) > 1.0 - 1e-9;
            let ok = match (children[k].is_empty(), j.parent) {
                (false, _) => children[k]
                    .iter()
                    .any(|&c| along(rig_geom::sub(joints[c].position, j.position))),
                (true, Some(p)) => along(rig_geom::sub(j.position, joints[p as usize].position)),
                (true, None) => true,
            };
            assert!(ok, "{name}: joint {k}'s +y is not along its bone");
            // Blender's profile puts the bone's tail on that child (a leaf: along +y).
            let tip = back.tips[k];
            assert!(along(tip), "{name}: joint {k}'s Blender tip is off its +y");
            if !children[k].is_empty() {
                let at_child = children[k].iter().any(|&c| {
                    rig_geom::dist(rig_geom::add(j.position, tip), joints[c].position)
                        <= 1e-9 * (1.0 + rig_geom::norm(j.position))
                });
                assert!(at_child, "{name}: joint {k}'s Blender tip is not at a child");
            }
        }
        let of_source = &rig.skeleton.contracted.graph.welded.vertex_of_source;
        assert_eq!(back.weights.len(), src.positions.len(), "{name}: one weight list per position");
        for (i, w) in back.weights.iter().enumerate() {
            let want = rig.influences_of(of_source[i] as usize);
            assert_eq!(w.len(), want.len(), "{name}: position {i}");
            for (got, x) in w.iter().zip(want) {
                assert_eq!(got.0, x.joint as usize, "{name}: position {i}");
                assert_eq!(got.1, x.weight, "{name}: position {i} (shortest round-trip digits)");
            }
        }
        assert_eq!(back.animations, 0);
    }
}

#[test]
fn demo_animation_animates_every_inner_joint_and_versions_differ_only_in_the_header() {
    let rig = rig_of(&fixture("hand_lowres.obj"));
    let opts =
        collada_write::Options { demo: Some(rig_geom::clip::Demo::Bend), ..Default::default() };
    let v15 = String::from_utf8(dae_of(&rig, &opts)).unwrap();
    let inner = rig
        .skeleton
        .joints
        .iter()
        .enumerate()
        .filter(|(k, j)| {
            j.parent.is_some() && rig.skeleton.joints.iter().any(|c| c.parent == Some(*k as u32))
        })
        .count();
    assert!(inner > 0);
    assert_eq!(read_back(&v15).animations, inner);
    let v141 = String::from_utf8(dae_of(
        &rig,
        &collada_write::Options { version: collada_write::Version::V1_4_1, ..opts },
    ))
    .unwrap();
    assert!(v15.contains(r#"xmlns="http://www.collada.org/2008/03/COLLADASchema" version="1.5.0""#));
    assert!(
        v141.contains(r#"xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1""#)
    );
    let strip = |s: &str| {
        s.replace("2008/03", "").replace("2005/11", "").replace("1.5.0", "").replace("1.4.1", "")
    };
    assert_eq!(strip(&v15), strip(&v141));
}

#[test]
fn the_same_rig_gives_the_same_bytes() {
    let rig = rig_of(&fixture("bob_small.ply"));
    let opts =
        collada_write::Options { demo: Some(rig_geom::clip::Demo::Bend), ..Default::default() };
    assert_eq!(dae_of(&rig, &opts), dae_of(&rig, &opts));
}

/// Names that are not NCNames (a skeleton file's "left hand:01", Mixamo's
/// "mixamorig:Hips") give sanitised ids and sids, unique even when a joint is named like
/// the mesh, while the joint node's `name` — the bone name importers show — stays as given.
#[test]
fn names_are_sanitised_and_unique() {
    let mut rig = rig_of(&fixture("bob_small.ply"));
    rig.skeleton.contracted.graph.source.name = "bob small".into();
    rig.skeleton.joints[0].name = "bob_small".into();
    rig.skeleton.joints[1].name = "left hand:01".into();
    let text = String::from_utf8(dae_of(&rig, &Default::default())).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let mut ids: Vec<&str> = doc.descendants().filter_map(|n| n.attribute("id")).collect();
    let n = ids.len();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), n, "ids are unique");
    let ncname = |s: &str| {
        s.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
            && s.chars().all(|c| c.is_ascii_alphanumeric() || "_.-".contains(c))
    };
    assert!(ids.iter().all(|i| ncname(i)), "{ids:?}");
    let back = read_back(&text);
    assert_eq!(back.joint_names[0], "bob_small");
    assert_eq!(back.joint_names[1], "left_hand_01");
    let joint = |sid: &str| {
        doc.descendants()
            .find(|n| n.attribute("type") == Some("JOINT") && n.attribute("sid") == Some(sid))
            .and_then(|n| n.attribute("name"))
    };
    assert_eq!(joint("left_hand_01"), Some("left hand:01"));
    assert_eq!(joint("bob_small_2").or(joint("bob_small")), Some("bob_small"));
}

/// meshrig's own COLLADA reader gives back the user's mesh from a written document: every
/// triangle's corners at the same positions, with the same UVs and normals.
#[test]
fn mesh_io_reads_a_written_document_back_as_the_users_mesh() {
    for mesh in ["spot_control_mesh.obj", "blub_lowres.obj"] {
        let rig = rig_of(&fixture(mesh));
        let dae = dae_of(&rig, &Default::default());
        let back = mesh_io::load_bytes(&dae, "back", None, None).unwrap();
        assert_eq!(back.format, "dae");
        let src = &rig.skeleton.contracted.graph.source;
        assert_eq!(back.positions, src.positions, "{mesh}: positions in order, exactly");
        assert_eq!(back.triangles, src.triangles, "{mesh}");
        assert_eq!(back.uv_corners, src.uv_corners, "{mesh}");
        assert_eq!(back.uvs, src.uvs, "{mesh}");
        assert_eq!(back.normal_corners, src.normal_corners, "{mesh}");
        for (a, b) in back.normals.iter().zip(&src.normals) {
            let b = rig_geom::scale(*b, 1.0 / rig_geom::norm(*b));
            assert!(rig_geom::dist(*a, b) < 1e-12, "{mesh}: {a:?} vs {b:?}");
        }
    }
}

/// A named symmetric biped's rest pose is mirror-symmetric, rolls included: read back from
/// the document, every `Right…` joint's bind frame is its `Left…` twin's reflected across
/// the mirror plane (bone axis +y and roll axis +z reflected, +x reflected and negated to
/// stay right-handed: Blender's convention for `.L`/`.R` bones), and bones along the up
/// axis roll towards the body's forward direction.
#[test]
fn named_left_and_right_bind_frames_are_mirror_images() {
    let Some(path) = test_data::shared_mesh("smpl_man.obj") else {
        assert!(std::env::var_os("MESHRIG_REQUIRE_DATA").is_none(), "smpl_man.obj is missing");
        return;
    };
    let rig = rig_of(&path);
    let m = rig.skeleton.report.mirror.expect("smpl_man has a mirror plane");
    let body = rig.skeleton.report.body.clone().expect("smpl_man is named");
    let n = m.normal;
    let reflect = |v: [f64; 3]| {
        let d = rig_geom::dot(v, n);
        rig_geom::sub(v, rig_geom::scale(n, 2.0 * d))
    };
    let text = String::from_utf8(dae_of(&rig, &Default::default())).unwrap();
    let back = read_back(&text);
    let column = |f: &rig_geom::Mat4, c: usize| [f[0][c], f[1][c], f[2][c]];
    let mut pairs = 0;
    let mut worst: f64 = 0.0;
    for (l, name) in back.joint_names.iter().enumerate() {
        let Some(stem) = name.strip_prefix("Left") else { continue };
        let r = back.joint_names.iter().position(|x| *x == format!("Right{stem}")).unwrap();
        let (fl, fr) = (&back.bind_frames[l], &back.bind_frames[r]);
        for (c, sign) in [(0, -1.0), (1, 1.0), (2, 1.0)] {
            let want = rig_geom::scale(reflect(column(fl, c)), sign);
            let err = rig_geom::dist(column(fr, c), want);
            worst = worst.max(err);
            assert!(err < 0.05, "{name} / Right{stem}: axis {c} off by {err:.4}");
        }
        pairs += 1;
    }
    eprintln!("smpl_man: {pairs} named pairs, worst axis difference {worst:.2e}");
    assert!(pairs >= 20, "{pairs}");
    // The spine's bones point up; their +z rolls towards the body's front.
    let spine = back.joint_names.iter().position(|x| x == "Spine").unwrap();
    let z = column(&back.bind_frames[spine], 2);
    assert!(rig_geom::dot(z, body.forward) > 0.9, "Spine's +z {z:?}");
}

/// An OBJ/OFF declares no up axis; the writers then record the one the named body stands
/// along: the horse (hooves at −z) is written Z_UP, smpl_man stays Y_UP.
#[test]
fn the_named_body_gives_the_up_axis_a_file_did_not_declare() {
    for (name, up) in
        [("horse_v1987.off", rig_geom::UpAxis::Z), ("smpl_man.obj", rig_geom::UpAxis::Y)]
    {
        let Some(path) = test_data::shared_mesh(name) else {
            assert!(std::env::var_os("MESHRIG_REQUIRE_DATA").is_none(), "{name} is missing");
            continue;
        };
        let rig = rig_of(&path);
        assert!(rig.skeleton.contracted.graph.source.up_axis.is_none());
        let options = collada_write::Options::for_rig(&rig);
        assert_eq!(options.up_axis, up, "{name}");
        let text = String::from_utf8(dae_of(&rig, &options)).unwrap();
        let want = format!("<up_axis>{}</up_axis>", collada_write::up_axis_name(up));
        assert!(text.contains(&want), "{name}: {want}");
    }
}
