//! The `skinweights` binary: frames in and out, and its errors.

use std::path::{Path, PathBuf};

use test_data::fixture;

fn tmp(name: &str) -> PathBuf {
    test_data::scratch_dir("skinweights-cli", name)
}

fn run(dir: &Path, input: &[u8], args: &[&str]) -> (Option<i32>, String, bool) {
    let r =
        test_data::run_stage(env!("CARGO_BIN_EXE_skinweights"), input, args, &dir.join("out.rig"));
    (r.code, r.stderr, r.wrote)
}

fn graph_of(name: &str) -> rig_ir::MeshGraph {
    let m = mesh_io::load_path(&fixture(name), None).unwrap();
    mesh_graph::run(m, &Default::default()).unwrap()
}

fn skeleton_frame(name: &str) -> Vec<u8> {
    let c = contract::run(graph_of(name), &Default::default()).unwrap();
    rig_ir::encode_frame(&skeletonize::run(c, &Default::default()).unwrap()).unwrap()
}

#[test]
fn weights_a_skeleton_frame() {
    let d = tmp("ok");
    let (code, err, exists) = run(&d, &skeleton_frame("bob_small.ply"), &[]);
    assert_eq!(code, Some(0), "{err}");
    assert!(exists && err.contains("influences"), "{err}");
    let rig: rig_ir::Rig =
        rig_ir::decode_payload(&std::fs::read(d.join("out.rig")).unwrap()).unwrap();
    assert_eq!(rig.offsets.len(), 251);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn wrong_kind_and_bad_options_are_refused_without_output() {
    let d = tmp("bad");
    let graph = rig_ir::encode_frame(&graph_of("bob_small.ply")).unwrap();
    let (code, err, exists) = run(&d, &graph, &["-q"]);
    assert_eq!(code, Some(1));
    assert_eq!(
        err.trim(),
        "skinweights: error: <stdin>: expected a skeleton frame, got a mesh-graph frame from `mesh-graph`"
    );
    assert!(!exists);
    let skel = skeleton_frame("bob_small.ply");
    for (args, want) in [
        (&["--max-influences", "0"][..], "--max-influences 0: must be 1 to 16"),
        (&["--max-influences", "17"][..], "--max-influences 17: must be 1 to 16"),
        (&["--falloff", "0"][..], "--falloff 0: must be a positive number"),
        (&["--falloff", "nan"][..], "--falloff NaN: must be a positive number"),
        (&["--heat-strength", "0"][..], "--heat-strength 0: must be a positive number"),
        (&["--heat-strength", "inf"][..], "--heat-strength inf: must be a positive number"),
    ] {
        // A usage error (exit 2) naming the option, not the input.
        let (code, err, exists) = run(&d, &skel, args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert_eq!(err.trim(), format!("skinweights: error: {want}"), "{args:?}");
        assert!(!exists);
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_skeleton_files_are_refused_with_their_name() {
    let d = tmp("file");
    let graph = rig_ir::encode_frame(&graph_of("hand_lowres.obj")).unwrap();
    let deep =
        format!("<COLLADA>{}{}</COLLADA>", "<node>".repeat(20_000), "</node>".repeat(20_000));
    let attrs = format!(
        "<COLLADA {}/>",
        (0..150_000).map(|k| format!("a{k}=\"\"")).collect::<Vec<_>>().join(" ")
    );
    let overflow = r#"<COLLADA><library_visual_scenes><visual_scene>
        <node id="a" type="JOINT"><scale>1e308 1e308 1e308</scale>
        <node id="b" type="JOINT"><scale>1e308 1e308 1e308</scale>
        <node id="c" type="JOINT"><translate>1 1 1</translate></node></node></node>
        </visual_scene></library_visual_scenes></COLLADA>"#
        .to_string();
    let cases: [(&str, &str, &str); 11] = [
        ("empty.json", r#"{"joints": []}"#, "the skeleton has no joints"),
        ("nojoints.json", r#"{"bones": []}"#, "no \"joints\" array"),
        (
            "broken.json",
            r#"{"joints": [{"name": "a", "position": [0, 0]}]}"#,
            "\"position\" is not three finite numbers",
        ),
        (
            "tworoots.json",
            r#"{"joints": [{"name": "a", "position": [0, 0, 0]}, {"name": "b", "position": [0, 0, 0]}]}"#,
            "2 roots (a, b)",
        ),
        (
            "far.json",
            r#"{"joints": [{"name": "hip", "position": [0, 0, 0]}, {"name": "moon", "parent": 0, "position": [0, 300000, 0]}]}"#,
            "joint moon at (0.0000, 300000.0000, 0.0000) is far outside the mesh",
        ),
        (
            "nodes.dae",
            "<COLLADA><library_visual_scenes><visual_scene/></library_visual_scenes></COLLADA>",
            "no node of type=\"JOINT\"",
        ),
        ("garbage.dae", "<COLLADA><oops></COLLADA>", "not usable XML"),
        // roxmltree recurses per level (20,000 overflowed the stack) and checks attributes
        // pairwise (150,000 took 20 s): both are refused before parsing.
        ("deep.dae", &deep, "nested deeper than 256 levels"),
        ("attrs.dae", &attrs, "more than 256 attributes"),
        // Scales of 1e308 on nested joints overflow to a non-finite position.
        (
            "overflow.dae",
            &overflow,
            "joint c is at (inf, inf, inf): its transforms do not give a usable position",
        ),
        ("skel.txt", "whatever", "unknown skeleton format"),
    ];
    for (file, text, want) in cases {
        let p = d.join(file);
        std::fs::write(&p, text).unwrap();
        let (code, err, exists) = run(&d, &graph, &["-q", "--skeleton", p.to_str().unwrap()]);
        assert_eq!(code, Some(1), "{file}: {err}");
        assert!(
            err.contains(file) && err.contains(want) && err.lines().count() == 1,
            "{file}: {err}"
        );
        assert!(!exists, "{file}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_skeleton_file_works_on_a_mesh_graph_frame() {
    let d = tmp("byo");
    // Hand from wrist to middle fingertip, roughly (hand_lowres is about 0.2 units long).
    let g = graph_of("hand_lowres.obj");
    let b = rig_geom::Aabb::of_points(&g.source.positions);
    let (lo, hi) = (b.min, b.max);
    let mid = |t: f64| [0.5 * (lo[0] + hi[0]), lo[1] + t * (hi[1] - lo[1]), 0.5 * (lo[2] + hi[2])];
    let json = format!(
        r#"{{"joints": [{{"name": "wrist", "position": {:?}}}, {{"name": "palm", "parent": 0, "position": {:?}}}, {{"name": "tip", "parent": 1, "position": {:?}}}]}}"#,
        mid(0.1),
        mid(0.5),
        mid(0.9)
    );
    let p = d.join("hand.json");
    std::fs::write(&p, json).unwrap();
    let frame = rig_ir::encode_frame(&g).unwrap();
    let (code, err, exists) = run(&d, &frame, &["--skeleton", p.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{err}");
    assert!(exists);
    let rig: rig_ir::Rig =
        rig_ir::decode_payload(&std::fs::read(d.join("out.rig")).unwrap()).unwrap();
    let names: Vec<&str> = rig.skeleton.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["wrist", "palm", "tip"]);
    assert_eq!(rig.skeleton.contracted.stop, rig_ir::StopReason::Skipped);
    std::fs::remove_dir_all(&d).unwrap();
}

/// A real binary glTF: the WebXR hand's skin lists 25 joints with a flat hierarchy (its
/// convention), which is refused with the roots named; the JSON form with parents works.
#[test]
fn a_flat_glb_skin_is_refused_with_its_roots_named() {
    let Some(data) = test_data::shared_data() else { return };
    let dir = data.join("rigged/webxr_hand_left");
    let d = tmp("glb");
    let m = mesh_io::load_path(&dir.join("webxr_hand_left_bind.obj"), None).unwrap();
    let frame = rig_ir::encode_frame(&mesh_graph::run(m, &Default::default()).unwrap()).unwrap();
    let glb = dir.join("left.glb");
    let (code, err, exists) = run(&d, &frame, &["-q", "--skeleton", glb.to_str().unwrap()]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("left.glb: the skeleton has 25 roots (pinky-finger-tip"), "{err}");
    assert!(!exists);
    let json = dir.join("webxr_hand_left_gt.json");
    let (code, err, exists) = run(&d, &frame, &["-q", "--skeleton", json.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{err}");
    assert!(exists);
    std::fs::remove_dir_all(&d).unwrap();
}

/// Bone heat needs a bone inside the body: a skeleton wholly outside a closed mesh (but
/// within the bounding-box margin) is refused, naming the file; so is a mesh-graph frame
/// of fewer than four triangles (mesh-graph itself refuses such meshes).
#[test]
fn a_skeleton_outside_the_mesh_and_a_one_triangle_mesh_are_refused() {
    let d = tmp("outside");
    let g = graph_of("cat_lowres.obj");
    let b = rig_geom::Aabb::of_points(&g.source.positions);
    // Two joints just above the cat's back, corner of the box: outside the body.
    let (lo, hi) = (b.min, b.max);
    let at = |t: f64| [hi[0] - t * (hi[0] - lo[0]), hi[1], hi[2]];
    let json = format!(
        r#"{{"joints": [{{"name": "a", "position": {:?}}}, {{"name": "b", "parent": 0, "position": {:?}}}]}}"#,
        at(0.05),
        at(0.1)
    );
    let p = d.join("outside.json");
    std::fs::write(&p, json).unwrap();
    let frame = rig_ir::encode_frame(&g).unwrap();
    let (code, err, exists) = run(&d, &frame, &["-q", "--skeleton", p.to_str().unwrap()]);
    assert_eq!(code, Some(1), "{err}");
    assert_eq!(
        err.trim(),
        format!(
            "skinweights: error: {}: no bone of the skeleton lies inside the mesh; is the skeleton in the mesh's coordinates? (against the mesh of <stdin>)",
            p.display()
        )
    );
    assert!(!exists);
    // The paper's method does not need the bones inside.
    let (code, err, _) =
        run(&d, &frame, &["-q", "--method", "geodesic", "--skeleton", p.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{err}");
    std::fs::remove_file(d.join("out.rig")).unwrap();

    let mut tiny = graph_of("bob_small.ply");
    tiny.welded.triangles.truncate(1);
    let frame = rig_ir::encode_frame(&tiny).unwrap();
    let inside = d.join("inside.json");
    std::fs::write(&inside, r#"{"joints": [{"name": "a", "position": [0, 0, 0]}]}"#).unwrap();
    let (code, err, exists) = run(&d, &frame, &["-q", "--skeleton", inside.to_str().unwrap()]);
    assert_eq!(code, Some(1), "{err}");
    assert_eq!(
        err.trim(),
        "skinweights: error: <stdin>: the mesh has 1 triangles; skinning needs at least 4"
    );
    assert!(err.lines().count() == 1 && !exists, "{err}");
    std::fs::remove_dir_all(&d).unwrap();
}
