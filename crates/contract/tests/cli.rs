//! The `contract` binary: frames in and out, and its errors.

use std::path::{Path, PathBuf};

use test_data::fixture;

fn tmp(name: &str) -> PathBuf {
    test_data::scratch_dir("contract-cli", name)
}

fn graph_frame(obj: &str) -> Vec<u8> {
    let m = mesh_io::load_bytes(obj.as_bytes(), "m", Some(mesh_io::Format::Obj), None).unwrap();
    rig_ir::encode_frame(&mesh_graph::run(m, &Default::default()).unwrap()).unwrap()
}

fn run(dir: &Path, input: &[u8], args: &[&str]) -> (Option<i32>, String, bool) {
    let r = test_data::run_stage(env!("CARGO_BIN_EXE_contract"), input, args, &dir.join("out.bin"));
    (r.code, r.stderr, r.wrote)
}

#[test]
fn contracts_a_graph_frame_into_a_contracted_frame() {
    let d = tmp("ok");
    let m = mesh_io::load_path(&fixture("bob_small.ply"), None).unwrap();
    let frame = rig_ir::encode_frame(&mesh_graph::run(m, &Default::default()).unwrap()).unwrap();
    let (code, err, exists) = run(&d, &frame, &[]);
    assert_eq!(code, Some(0), "{err}");
    assert!(exists);
    assert!(
        err.contains("iteration  1:") && err.contains(" after ") && err.contains(" iterations"),
        "{err}"
    );
    let c: rig_ir::Contracted =
        rig_ir::decode_payload(&std::fs::read(d.join("out.bin")).unwrap()).unwrap();
    assert_eq!(c.positions.len(), 250);
    // The factor's size: at least its diagonal, at most the dense lower triangle.
    let entries: usize = err
        .split("a factor of ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no factor size in {err}"));
    assert!((250..=250 * 251 / 2).contains(&entries), "{err}");
    assert!(err.contains("Flop per numeric factorisation"), "{err}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn wrong_kind_is_refused_without_output() {
    let d = tmp("kind");
    let m = mesh_io::load_path(&fixture("bob_small.ply"), None).unwrap();
    let g = mesh_graph::run(m, &Default::default()).unwrap();
    let c = contract::run(g, &Default::default()).unwrap();
    let frame = rig_ir::encode_frame(&c).unwrap();
    let (code, err, exists) = run(&d, &frame, &["-q"]);
    assert_eq!(code, Some(1));
    assert_eq!(err.trim(), "contract: error: <stdin>: expected a mesh-graph frame, got a contracted frame from `contract`");
    assert!(!exists);
    let (code, err, exists) = run(&d, &std::fs::read(fixture("bob_small.ply")).unwrap(), &["-q"]);
    assert_eq!(code, Some(1));
    assert!(err.contains("looks like a mesh file: run `mesh-graph` on it first"), "{err}");
    assert!(!exists);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_mesh_with_no_area_cannot_be_contracted() {
    // Distinct vertices on one line: mesh-graph keeps the (zero-area) triangles.
    let obj = "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nv 4 0 0\nf 1 2 3\nf 2 3 4\nf 3 4 5\nf 1 3 5\nf 1 2 5\n";
    let d = tmp("flat");
    let (code, err, exists) = run(&d, &graph_frame(obj), &["-q"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("zero area"), "{err}");
    assert_eq!(err.lines().count(), 1);
    assert!(!exists);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn invalid_options_are_refused() {
    let d = tmp("opts");
    let m = mesh_io::load_path(&fixture("bob_small.ply"), None).unwrap();
    let frame = rig_ir::encode_frame(&mesh_graph::run(m, &Default::default()).unwrap()).unwrap();
    // Bad values are usage errors (exit 2) naming the option, found before any input is
    // read (an empty stdin would otherwise be the error).
    for (args, want) in [
        (&["--s-l", "0.5"][..], "contract: error: --s-l 0.5: must be at least 1"),
        (&["--target-ratio", "nan"][..], "contract: error: --target-ratio NaN: must be in (0, 1)"),
        (&["--w-h0=0"][..], "contract: error: --w-h0 0: must be a positive number"),
    ] {
        let (code, err, exists) = run(&d, b"", args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert_eq!(err.trim(), want);
        assert!(!exists);
    }
    let (code, _, _) = run(&d, &frame, &["--max-iterations", "-3"]);
    assert_eq!(code, Some(2));
    std::fs::remove_dir_all(&d).unwrap();
}

/// A frame with a finite but absurd coordinate (-4e281: every distance overflows) is
/// refused when it is read, naming the input, instead of failing later with a message
/// about the stage's own output.
#[test]
fn a_frame_with_an_absurd_coordinate_is_refused_on_reading() {
    let d = tmp("huge");
    let m = mesh_io::load_path(&fixture("bob_small.ply"), None).unwrap();
    let mut g = mesh_graph::run(m, &Default::default()).unwrap();
    g.welded.positions[3][1] = -4e281;
    let frame = rig_ir::encode_unvalidated(&g).unwrap();
    let (code, err, exists) = run(&d, &frame, &["-q"]);
    assert_eq!(code, Some(1), "{err}");
    assert_eq!(
        err.trim(),
        "contract: error: <stdin>: mesh-graph frame is invalid: welded position 3 has a coordinate beyond ±1e3"
    );
    assert!(!exists);
    // In the user's units the bound is 1e15: a mesh file beyond it is refused by its reader.
    let obj = "v 0 0 0\nv 1 0 0\nv 0 -4e281 0\nf 1 2 3\n";
    let e = mesh_io::load_bytes(obj.as_bytes(), "m", None, None).unwrap_err().to_string();
    assert!(e.contains("vertex 2 is at [0.0, -4e281, 0.0], beyond ±1e15"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}
