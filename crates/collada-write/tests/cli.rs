//! The `collada-write` binary: rig frames in, documents out, and its errors.

mod common;

use std::path::{Path, PathBuf};

use test_data::fixture;

fn tmp(name: &str) -> PathBuf {
    test_data::scratch_dir("collada-cli", name)
}

fn run(dir: &Path, input: &[u8], args: &[&str]) -> (Option<i32>, String, bool) {
    let r = test_data::run_stage(
        env!("CARGO_BIN_EXE_collada-write"),
        input,
        args,
        &dir.join("out.dae"),
    );
    (r.code, r.stderr, r.wrote)
}

fn left_over(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into())
        .collect()
}

#[test]
fn writes_a_document_with_the_asked_version_and_date() {
    let d = tmp("ok");
    let rig = rig_ir::encode_frame(&common::rig_of(&fixture("bob_small.ply"))).unwrap();
    let (code, err, exists) = run(
        &d,
        &rig,
        &["--version", "1.4.1", "--created", "2026-12-13T10:00:00Z", "--up-axis", "z"],
    );
    assert_eq!(code, Some(0), "{err}");
    assert!(exists);
    let text = std::fs::read_to_string(d.join("out.dae")).unwrap();
    assert!(text.contains(r#"version="1.4.1""#));
    assert!(text.contains("<created>2026-12-13T10:00:00Z</created>"));
    assert!(text.contains("<up_axis>Z_UP</up_axis>"));
    // Default date: fixed, so the same input gives the same bytes.
    let (code, err, _) = run(&d, &rig, &["-q"]);
    assert_eq!(code, Some(0), "{err}");
    let a = std::fs::read(d.join("out.dae")).unwrap();
    let (code, _, _) = run(&d, &rig, &["-q"]);
    assert_eq!(code, Some(0));
    assert_eq!(a, std::fs::read(d.join("out.dae")).unwrap());
    assert!(String::from_utf8(a).unwrap().contains("<created>1970-01-01T00:00:00Z</created>"));
    std::fs::remove_dir_all(&d).unwrap();
}

/// Hand-crafted broken rig frames: weights that do not sum to 1, an out-of-range joint,
/// too many influences, a NaN weight. Each is one clear line; no file is left behind.
#[test]
fn inconsistent_rig_frames_are_refused_without_output() {
    let d = tmp("bad");
    let good = common::rig_of(&fixture("bob_small.ply"));
    type Breaker = fn(&mut rig_ir::Rig);
    let cases: [(&str, Breaker); 6] = [
        ("weights sum to", |r| r.influences[0].weight *= 0.5),
        ("weight offsets run past the influence list", |r| r.offsets[1] = u32::MAX),
        ("joint 99 out of range", |r| r.influences[3].joint = 99),
        ("weight NaN is not in (0, 1]", |r| r.influences[1].weight = f64::NAN),
        ("influences (allowed 1 to 2)", |r| r.params.max_influences = 2),
        ("weight offsets do not span", |r| {
            r.offsets.pop();
            r.offsets.push(0);
        }),
    ];
    for (want, breaker) in cases {
        let mut rig = good.clone();
        breaker(&mut rig);
        let bytes = rig_ir::encode_unvalidated(&rig).unwrap();
        let (code, err, exists) = run(&d, &bytes, &["-q"]);
        assert_eq!(code, Some(1), "{want}: {err}");
        assert!(err.contains("rig frame is invalid") && err.contains(want), "{want}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(!exists, "{want}");
        assert!(left_over(&d).is_empty(), "{:?}", left_over(&d));
    }
    // Wrong kind, bad options.
    let skel = rig_ir::encode_frame(&good.skeleton).unwrap();
    let (code, err, exists) = run(&d, &skel, &["-q"]);
    assert_eq!(code, Some(1));
    assert!(err.contains("expected a rig frame, got a skeleton frame from `skeletonize`"), "{err}");
    assert!(!exists);
    let rig = rig_ir::encode_frame(&good).unwrap();
    for (args, want) in [
        (&["--version", "2.0"][..], "unknown COLLADA version `2.0`"),
        (&["--created", "yesterday"][..], "is not a date-time"),
        (&["--unit-meter", "0"][..], "--unit-meter 0: must be a positive number"),
        (&["--created", "2026-13-45T99:99:99Z"][..], "is not a date-time"),
        (&["--demo-animation", "--demo-degrees", "inf"][..], "--demo-degrees inf: must be finite"),
    ] {
        let (code, err, exists) = run(&d, &rig, args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!exists);
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// The golden document of the smallest fixture (quads, n-gons and UV seams), full
/// pipeline, fixed date. Regenerate with `cargo xtask golden` and look at the diff.
#[test]
fn golden_document_of_spot_control_mesh() {
    let rig = common::rig_of(&fixture("spot_control_mesh.obj"));
    let opts =
        collada_write::Options { demo: Some(rig_geom::clip::Demo::Bend), ..Default::default() };
    let got = String::from_utf8(common::dae_of(&rig, &opts)).unwrap();
    let path = test_data::root().join("crates/collada-write/tests/golden/spot_control_mesh.dae");
    let want = std::fs::read_to_string(&path).unwrap_or_default();
    if got != want {
        let line = got.lines().zip(want.lines()).position(|(a, b)| a != b).unwrap_or(0);
        panic!(
            "{} differs from the pipeline's output at line {} (run `cargo xtask golden` if the change is intended)\n  got:  {}\n  want: {}",
            path.display(),
            line + 1,
            got.lines().nth(line).unwrap_or("").chars().take(200).collect::<String>(),
            want.lines().nth(line).unwrap_or("").chars().take(200).collect::<String>()
        );
    }
}

/// The up axis and unit the mesh file declared (a z-up COLLADA in centimetres) are what
/// the document says unless the options say otherwise.
#[test]
fn the_mesh_files_up_axis_and_unit_are_the_default() {
    let d = tmp("declared");
    let mut rig = common::rig_of(&fixture("bob_small.ply"));
    let src = &mut rig.skeleton.contracted.graph.source;
    src.up_axis = Some(2);
    src.meters_per_unit = Some(0.01);
    let frame = rig_ir::encode_frame(&rig).unwrap();
    let (code, err, _) = run(&d, &frame, &["-q"]);
    assert_eq!(code, Some(0), "{err}");
    let text = std::fs::read_to_string(d.join("out.dae")).unwrap();
    assert!(text.contains("<up_axis>Z_UP</up_axis>"), "declared z up");
    assert!(text.contains(r#"<unit name="centimeter" meter="0.01" />"#), "declared cm");
    let (code, err, _) = run(&d, &frame, &["-q", "--up-axis", "y", "--unit-meter", "1"]);
    assert_eq!(code, Some(0), "{err}");
    let text = std::fs::read_to_string(d.join("out.dae")).unwrap();
    assert!(text.contains("<up_axis>Y_UP</up_axis>"));
    assert!(text.contains(r#"<unit name="meter" meter="1" />"#));
    std::fs::remove_dir_all(&d).unwrap();
}

/// SIGTERM, SIGINT or SIGHUP while the document is being written removes the partial
/// file (the write is held open by the test hook `MESHRIG_TEST_STALL_WRITE_MS`), and a
/// file size limit (SIGXFSZ) is an ordinary "File too large" error: nothing is left.
#[cfg(unix)]
#[test]
fn signals_and_size_limits_mid_write_leave_no_partial_file() {
    use std::io::Write;
    use std::process::{Command, Stdio};
    let d = tmp("signals");
    let frame = rig_ir::encode_frame(&common::rig_of(&fixture("hand_lowres.obj"))).unwrap();
    for (sig, code) in [("TERM", 143), ("INT", 130), ("HUP", 129)] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_collada-write"))
            .arg("-o")
            .arg(d.join("out.dae"))
            .env("MESHRIG_TEST_STALL_WRITE_MS", "30000")
            .stdin(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        child.stdin.take().unwrap().write_all(&frame).unwrap();
        // Up to 4000 polls of 5 ms for the temporary file to appear.
        let mut polls = 0;
        while left_over(&d).is_empty() {
            polls += 1;
            assert!(polls < 4000, "no temporary file appeared");
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        let tmp_name = left_over(&d).remove(0);
        assert!(tmp_name.starts_with(".out.dae.") && tmp_name.ends_with(".tmp"), "{tmp_name}");
        let kill = Command::new("kill").arg(format!("-{sig}")).arg(child.id().to_string()).status();
        assert!(kill.unwrap().success());
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "SIG{sig}: {err}");
        assert!(
            err.contains(&format!("interrupted by SIG{sig}; 1 partial file(s) removed")),
            "{err}"
        );
        assert!(left_over(&d).is_empty(), "SIG{sig}: {:?}", left_over(&d));
    }
    // A 4 KiB file size limit: the write fails, the temporary file goes.
    let frame_path = d.join("hand.rig");
    std::fs::write(&frame_path, &frame).unwrap();
    let o = Command::new("sh")
        .arg("-c")
        .arg(r#"ulimit -f 8 && exec "$0" "$1" -q -o "$2""#)
        .arg(env!("CARGO_BIN_EXE_collada-write"))
        .arg(&frame_path)
        .arg(d.join("out.dae"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("File too large"), "{err}");
    std::fs::remove_file(&frame_path).unwrap();
    assert!(left_over(&d).is_empty(), "{:?}", left_over(&d));
    std::fs::remove_dir_all(&d).unwrap();
}
