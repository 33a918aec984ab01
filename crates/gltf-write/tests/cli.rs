//! The `gltf-write` binary: rig frames in, `.glb` / `.gltf` + `.bin` out, and its errors.

mod common;

use std::path::{Path, PathBuf};

use test_data::fixture;

fn tmp(name: &str) -> PathBuf {
    test_data::scratch_dir("gltf-cli", name)
}

fn run(dir: &Path, input: &[u8], args: &[&str], out: &str) -> (Option<i32>, String, bool) {
    let r = test_data::run_stage(env!("CARGO_BIN_EXE_gltf-write"), input, args, &dir.join(out));
    (r.code, r.stderr, r.wrote)
}

fn left_over(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into())
        .collect();
    v.sort();
    v
}

#[test]
fn writes_a_glb_or_a_gltf_with_its_bin_beside_it() {
    let d = tmp("ok");
    let rig = common::rig_of(&fixture("bob_small.ply"));
    let frame = rig_ir::encode_frame(&rig).unwrap();
    let (code, err, exists) = run(&d, &frame, &[], "bob.glb");
    assert_eq!(code, Some(0), "{err}");
    assert!(exists);
    assert!(err.contains("glTF .glb from <stdin>") && err.contains("joints"), "{err}");
    let glb = std::fs::read(d.join("bob.glb")).unwrap();
    assert_eq!(glb, common::glb_of(&rig, &Default::default()));

    // .gltf by name: the JSON names its buffer, written beside it; same content as the .glb.
    let (code, err, _) = run(&d, &frame, &["-q"], "my bob.gltf");
    assert_eq!(code, Some(0), "{err}");
    assert!(err.is_empty(), "{err}");
    assert_eq!(left_over(&d), ["bob.glb", "my bob.bin", "my bob.gltf"]);
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("my bob.gltf")).unwrap()).unwrap();
    assert_eq!(json["buffers"][0]["uri"], "my%20bob.bin");
    let bin = std::fs::read(d.join("my bob.bin")).unwrap();
    assert_eq!(json["buffers"][0]["byteLength"].as_u64(), Some(bin.len() as u64));
    let (glb_json, glb_bin) = common::chunks(&glb);
    assert_eq!(glb_bin, &bin[..]);
    assert_eq!(glb_json["accessors"], json["accessors"]);
    assert_eq!(glb_json["nodes"], json["nodes"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_frames_and_options_are_refused_without_output() {
    let d = tmp("bad");
    let good = common::rig_of(&fixture("bob_small.ply"));
    // A rig whose weights were broken, the wrong kind of frame, a truncated one, garbage.
    let mut broken = good.clone();
    broken.influences[0].weight *= 0.5;
    let rig_frame = rig_ir::encode_frame(&good).unwrap();
    // Found by the `frame` fuzz target: a NaN in the mirror plane (which orients the bind
    // frames) passed validation.
    let mut mirror = good.clone();
    mirror.skeleton.report.mirror = Some(rig_ir::MirrorReport {
        point: [0.0; 3],
        normal: [f64::NAN, 0.0, 0.0],
        residual: 0.0,
        used: true,
    });
    let cases: [(Vec<u8>, &str); 5] = [
        (
            rig_ir::encode_unvalidated(&mirror).unwrap(),
            "mirror plane's normal is not a unit vector",
        ),
        (rig_ir::encode_unvalidated(&broken).unwrap(), "rig frame is invalid"),
        (rig_ir::encode_frame(&good.skeleton).unwrap(), "expected a rig frame, got a skeleton"),
        (rig_frame[..rig_frame.len() / 2].to_vec(), "<stdin>"),
        (b"v 0 0 0\nf 1 1 1\n".to_vec(), "<stdin>"),
    ];
    for (bytes, want) in cases {
        let (code, err, exists) = run(&d, &bytes, &["-q"], "out.glb");
        assert_eq!(code, Some(1), "{want}: {err}");
        assert!(err.starts_with("gltf-write: error: ") && err.contains(want), "{want}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(!exists, "{want}");
        assert!(left_over(&d).is_empty(), "{:?}", left_over(&d));
    }
    // Usage errors: exit 2, naming the option, before any input is read.
    for (args, want) in [
        (&["--unit-meter", "0"][..], "--unit-meter 0: must be a positive number"),
        (&["--unit-meter", "nan"][..], "--unit-meter NaN: must be a positive number"),
        (&["--up-axis", "w"][..], "invalid value 'w' for '--up-axis"),
        (&["--format", "fbx"][..], "invalid value 'fbx' for '--format"),
        (&["--demo-degrees", "5"][..], "--demo-animation"),
    ] {
        let (code, err, exists) = run(&d, &rig_frame, args, "out.glb");
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!exists);
    }
    assert!(left_over(&d).is_empty(), "{:?}", left_over(&d));
    std::fs::remove_dir_all(&d).unwrap();
}

/// A rig whose mesh file declared z up in centimetres is turned and scaled by default.
#[test]
fn the_mesh_files_up_axis_and_unit_are_the_default() {
    let d = tmp("declared");
    let mut rig = common::rig_of(&fixture("bob_small.ply"));
    let src = &mut rig.skeleton.contracted.graph.source;
    src.up_axis = Some(2);
    src.meters_per_unit = Some(0.01);
    let frame = rig_ir::encode_frame(&rig).unwrap();
    let (code, err, _) = run(&d, &frame, &["-q"], "out.glb");
    assert_eq!(code, Some(0), "{err}");
    let got = std::fs::read(d.join("out.glb")).unwrap();
    let want = gltf_write::Options {
        up_axis: rig_geom::UpAxis::Z,
        unit_meter: 0.01,
        ..Default::default()
    };
    assert_eq!(got, common::glb_of(&rig, &want));
    assert_ne!(got, common::glb_of(&rig, &Default::default()));
    std::fs::remove_dir_all(&d).unwrap();
}
