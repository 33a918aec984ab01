//! `rig-inspect` on frames written by the real `mesh-graph` binary, through pipes and files.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn inspect() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rig-inspect"))
}

/// A stage binary built beside this one by `cargo test --workspace`.
fn stage_bin(name: &str) -> PathBuf {
    let here = Path::new(env!("CARGO_BIN_EXE_rig-inspect"));
    let p = here.with_file_name(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    assert!(p.is_file(), "{} missing: run the tests with `cargo test --workspace`", p.display());
    p
}

fn mesh_graph_bin() -> PathBuf {
    stage_bin("mesh-graph")
}

use test_data::fixture;

/// Runs the real mesh-graph on a fixture, writing `dir/g.bin`.
fn graph_file(dir: &Path, fixture_name: &str) -> PathBuf {
    let g = dir.join("g.bin");
    let st = Command::new(mesh_graph_bin())
        .arg(fixture(fixture_name))
        .arg("-o")
        .arg(&g)
        .arg("-q")
        .status()
        .unwrap();
    assert!(st.success(), "mesh-graph failed on {fixture_name}");
    g
}

fn tmp(name: &str) -> PathBuf {
    test_data::scratch_dir("rig-inspect", name)
}

#[test]
fn pipe_from_mesh_graph_stdin_to_rig_inspect() {
    // mesh-graph < hand_lowres.obj | rig-inspect
    let mut mg = Command::new(mesh_graph_bin())
        .arg("-q")
        .stdin(std::fs::File::open(fixture("hand_lowres.obj")).unwrap())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let out = inspect().stdin(mg.stdout.take().unwrap()).output().unwrap();
    assert!(mg.wait().unwrap().success());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("<stdin>: mesh-graph frame"), "{text}");
    assert!(text.contains("welded mesh: 810 vertices, 1602 triangles"), "{text}");
    assert!(text.contains("16 boundary edges"), "{text}");
}

#[test]
fn file_then_inspect_json_and_obj() {
    let d = tmp("file");
    let g = graph_file(&d, "bob_small.ply");
    let out = inspect().arg(&g).output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("250 vertices, 500 triangles"));

    let json = inspect().arg(&g).arg("--json").output().unwrap();
    assert!(json.status.success());
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(v["welded"]["triangles"].as_array().unwrap().len(), 500);

    let obj = d.join("g.obj");
    assert!(inspect().arg(&g).arg("--obj").arg(&obj).status().unwrap().success());
    let text = std::fs::read_to_string(&obj).unwrap();
    assert_eq!(text.lines().filter(|l| l.starts_with("v ")).count(), 250);
    assert_eq!(text.lines().filter(|l| l.starts_with("f ")).count(), 500);
    // The OBJ is in the user's units: it re-reads to the same topology.
    let again = Command::new(mesh_graph_bin())
        .arg(&obj)
        .args(["-o", "/dev/null", "-q", "--report-json"])
        .arg(d.join("r.json"))
        .status()
        .unwrap();
    assert!(again.success());
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("r.json")).unwrap()).unwrap();
    assert_eq!(r["exact"]["edges"], 750);
    std::fs::remove_dir_all(&d).unwrap();
}

fn rejected(bytes: &[u8], needle: &str) {
    let mut child = inspect()
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let _ = child.stdin.take().unwrap().write_all(bytes);
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains(needle), "expected `{needle}` in {err}");
    assert!(o.stdout.is_empty());
}

#[test]
fn truncated_future_and_foreign_frames_are_refused() {
    let d = tmp("bad");
    let g = graph_file(&d, "spot_control_mesh.obj");
    let full = std::fs::read(&g).unwrap();
    rejected(&full[..full.len() / 2], "<stdin>: mesh-graph frame is truncated or corrupt");
    rejected(&full[..5], "frame is truncated");
    let mut future = full.clone();
    let newer = rig_ir::FORMAT_VERSION + 1;
    future[4..6].copy_from_slice(&newer.to_le_bytes());
    rejected(
        &future,
        &format!(
            "format version {newer}, but this build reads version {} (written by a newer meshrig",
            rig_ir::FORMAT_VERSION
        ),
    );
    rejected(
        &std::fs::read(fixture("spot_control_mesh.obj")).unwrap(),
        "looks like an OBJ mesh: run `mesh-graph` on it first",
    );
    rejected(b"", "input is empty");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn contracted_frame_from_a_three_stage_pipe() {
    // mesh-graph bob_small.ply | contract --keep-iterations | rig-inspect
    let mut mg = Command::new(mesh_graph_bin())
        .arg(fixture("bob_small.ply"))
        .arg("-q")
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let d = tmp("contracted");
    let c = d.join("c.bin");
    let st = Command::new(stage_bin("contract"))
        .args(["-q", "--keep-iterations", "-o"])
        .arg(&c)
        .stdin(mg.stdout.take().unwrap())
        .status()
        .unwrap();
    assert!(mg.wait().unwrap().success() && st.success());
    let out = inspect().arg(&c).output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("contracted frame") && text.contains("contraction: "), "{text}");
    let kept: usize = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("kept iterations: "))
        .and_then(|r| r.split_whitespace().next())
        .and_then(|k| k.parse().ok())
        .expect("kept iterations line");
    assert!(kept >= 1);
    // Each kept iteration exports, the one past the end is a clear error.
    let obj = d.join("it.obj");
    assert!(inspect()
        .arg(&c)
        .arg("--obj")
        .arg(&obj)
        .arg("--iteration")
        .arg(kept.to_string())
        .status()
        .unwrap()
        .success());
    let text = std::fs::read_to_string(&obj).unwrap();
    assert_eq!(text.lines().filter(|l| l.starts_with("v ")).count(), 250);
    let bad = inspect()
        .arg(&c)
        .arg("--obj")
        .arg(&obj)
        .arg("--iteration")
        .arg((kept + 1).to_string())
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(1));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains(&format!("kept iterations 1 to {kept}")), "{err}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// The golden picture: bob_small's mesh-graph frame as a 256-pixel contact sheet. Refresh
/// with `cargo xtask golden` after an intended rendering change, and look at it.
#[test]
fn png_matches_the_golden_picture_and_is_deterministic() {
    let d = tmp("png");
    let g = graph_file(&d, "bob_small.ply");
    let (a, b) = (d.join("a.png"), d.join("b.png"));
    for p in [&a, &b] {
        let st = inspect().arg(&g).arg("--png").arg(p).args(["--size", "256"]).status().unwrap();
        assert!(st.success());
    }
    let bytes = std::fs::read(&a).unwrap();
    assert_eq!(bytes, std::fs::read(&b).unwrap(), "two renders differ");
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/bob_small_graph.png");
    assert!(
        bytes == std::fs::read(&golden).unwrap(),
        "differs from {}; run `cargo xtask golden` if intended",
        golden.display()
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn png_errors_are_clear() {
    let d = tmp("pngerr");
    let g = graph_file(&d, "bob_small.ply");
    let out = d.join("x.png");
    let o = inspect().arg(&g).arg("--png").arg(&out).args(["--iteration", "2"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--iteration needs a contracted frame"));
    assert!(!out.exists());
    let o = inspect().arg(&g).arg("--png").arg(&out).args(["--view", "below"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown view `below`"));
    std::fs::remove_dir_all(&d).unwrap();
}

/// mesh-graph | contract | skeletonize | skinweights, written to `dir/r.rig`.
fn rig_file(dir: &Path, fixture_name: &str) -> PathBuf {
    let mut input = fixture(fixture_name);
    for stage in ["mesh-graph", "contract", "skeletonize", "skinweights"] {
        let out = dir.join(format!("{stage}.out"));
        let st = Command::new(stage_bin(stage))
            .arg(&input)
            .arg("-q")
            .arg("-o")
            .arg(&out)
            .status()
            .unwrap();
        assert!(st.success(), "{stage} failed on {fixture_name}");
        input = out;
    }
    input
}

#[test]
fn rig_frames_summarise_weights_and_export_pictures_and_colours() {
    let d = tmp("rig");
    let rig = rig_file(&d, "hand_lowres.obj");
    let out = inspect().arg(&rig).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("skin: up to 4 influences, distance to bones"), "{text}");
    assert!(text.contains("weights: 810 vertices"), "{text}");
    assert!(text.contains("dominant") && text.contains("weight sum"), "{text}");
    // Heat map of one joint (the root, the hand's wrist) as OBJ vertex colours: 810
    // coloured vertices.
    let json = inspect().arg(&rig).arg("--json").output().unwrap();
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    let name = |k: usize| v["skeleton"]["joints"][k]["name"].as_str().unwrap().to_string();
    let root = name(0);
    assert_eq!(root, "LeftHand");
    let obj = d.join("w.obj");
    let st = inspect().arg(&rig).args(["--joint", &root, "--obj"]).arg(&obj).status().unwrap();
    assert!(st.success());
    let obj_text = std::fs::read_to_string(&obj).unwrap();
    let coloured = obj_text.lines().filter(|l| l.starts_with("v ") && l.split(' ').count() == 7);
    assert_eq!(coloured.count(), 810);
    // Posed and unposed pictures differ (posing moves vertices), and both are deterministic.
    let png = |args: &[&str], name: &str| {
        let p = d.join(name);
        let st = inspect()
            .arg(&rig)
            .arg("--png")
            .arg(&p)
            .args(["--size", "128"])
            .args(args)
            .status()
            .unwrap();
        assert!(st.success(), "{args:?}");
        std::fs::read(p).unwrap()
    };
    let rest = png(&[], "rest.png");
    let posed = png(&["--pose", "40"], "posed.png");
    assert_ne!(rest, posed);
    assert_eq!(posed, png(&["--pose", "40"], "posed2.png"));
    assert_ne!(rest, png(&["--joint", &name(1)], "heat.png"));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn rig_option_errors_are_clear() {
    let d = tmp("rig-err");
    let rig = rig_file(&d, "bob_small.ply");
    let graph = graph_file(&d, "bob_small.ply");
    let cases: [(&PathBuf, &[&str], &str); 4] = [
        (
            &rig,
            &["--joint", "elbow", "--obj", "-"],
            "--joint elbow: no joint has that name (this rig has",
        ),
        (
            &graph,
            &["--joint", "root", "--obj", "-"],
            "--joint and --pose need a rig frame, this is a mesh-graph frame",
        ),
        (&graph, &["--pose", "--png", "x.png"], "--joint and --pose need a rig frame"),
        (
            &rig,
            &["--pose", "400", "--png", "x.png"],
            "--pose 400: give an angle from -180 to 180 degrees",
        ),
    ];
    for (input, args, want) in cases {
        let out = inspect().arg(input).args(args).current_dir(&d).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(want) && err.lines().count() == 1, "{args:?}: {err}");
    }
    assert!(!d.join("x.png").exists());
    std::fs::remove_dir_all(&d).unwrap();
}
