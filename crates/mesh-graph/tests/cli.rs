//! The `mesh-graph` binary on good and bad input: one line on stderr, exit code 1, and
//! no output file left behind.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use common::fixtures;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mesh-graph"))
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mesh-graph-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs mesh-graph on `content` written to `dir/name`, with `-o dir/out.bin`.
fn run_on(dir: &Path, name: &str, content: &[u8]) -> (Output, PathBuf) {
    let input = dir.join(name);
    std::fs::write(&input, content).unwrap();
    let out = dir.join("out.bin");
    let o = bin().arg(&input).arg("-o").arg(&out).arg("-q").output().unwrap();
    (o, out)
}

/// Asserts a clean failure: exit 1, one stderr line naming the file and `needle`,
/// no output file and no temporary file.
fn assert_rejected(name: &str, content: &[u8], needle: &str) {
    let dir = tmpdir(&name.replace('.', "_"));
    let (o, out) = run_on(&dir, name, content);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{name}: status {:?}, stderr {err}", o.status);
    assert_eq!(err.lines().count(), 1, "{name}: expected one line, got {err}");
    assert!(err.contains(name), "{name}: message does not name the file: {err}");
    assert!(err.contains(needle), "{name}: expected `{needle}` in: {err}");
    assert!(!err.contains("panicked"), "{name}: {err}");
    assert!(!out.exists(), "{name}: output file left behind");
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left.len(), 1, "{name}: stray files {left:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

const TRI: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n";

#[test]
fn empty_file() {
    assert_rejected("empty.obj", b"", "file is empty");
}

#[test]
fn binary_garbage() {
    let garbage: Vec<u8> = (0..4096u32).map(|i| (i.wrapping_mul(2654435761) >> 13) as u8).collect();
    assert_rejected("garbage.bin", &garbage, "not a mesh file");
}

#[test]
fn obj_face_index_past_the_end() {
    let obj = format!("{TRI}f 1 2 3\nf 1 2 9\n");
    assert_rejected("past.obj", obj.as_bytes(), "refers to vertex 9, but the file has 4 vertices");
}

#[test]
fn obj_face_index_zero() {
    let obj = format!("{TRI}f 0 1 2\n");
    assert_rejected("zero.obj", obj.as_bytes(), "OBJ indices start at 1");
}

#[test]
fn obj_negative_relative_indices_work() {
    let dir = tmpdir("negative");
    let obj = format!("{TRI}f -4 -2 -3\nf -4 -3 -1\nf -3 -2 -1\nf -4 -1 -2\n");
    let (o, out) = run_on(&dir, "neg.obj", obj.as_bytes());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let g: rig_ir::MeshGraph = rig_ir::decode_payload(&std::fs::read(&out).unwrap()).unwrap();
    assert_eq!(g.welded.triangles.len(), 4);
    assert_eq!(g.report.repaired.boundary_edges, 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn obj_nan_and_inf_coordinates() {
    assert_rejected(
        "nan.obj",
        b"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
        "vertex 1 has a non-finite coordinate",
    );
    assert_rejected(
        "inf.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n",
        "vertex 2 has a non-finite coordinate",
    );
}

#[test]
fn ply_promising_a_trillion_vertices_fails_fast() {
    let ply = "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\0\0\0\0";
    assert_rejected("huge.ply", ply.as_bytes(), "promises 1000000000000 vertices");
}

#[test]
fn truncated_binary_ply() {
    let full = std::fs::read(fixtures().join("bob_small.ply")).unwrap();
    assert_rejected("cut.ply", &full[..full.len() - 100], "truncated");
}

#[test]
fn mesh_without_faces() {
    assert_rejected("points.obj", TRI.as_bytes(), "no faces");
}

#[test]
fn single_triangle() {
    let obj = format!("{TRI}f 1 2 3\n");
    assert_rejected("one.obj", obj.as_bytes(), "1 usable triangles");
}

#[test]
fn a_frame_instead_of_a_mesh() {
    let g = common::load_graph(&fixtures().join("bob_small.ply"));
    let bytes = rig_ir::encode_frame(&g).unwrap();
    assert_rejected("graph.bin", &bytes, "this is a meshrig mesh-graph frame, not a mesh file");
}

#[test]
fn bad_option_is_a_usage_error() {
    let o = bin()
        .args(["--weld-tolerance", "abc"])
        .arg(fixtures().join("bob_small.ply"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    // Values clap parses but the stage refuses: exit 2 too, naming the option, not the file.
    for (value, want) in [
        ("0.5", "mesh-graph: error: --weld-tolerance 0.5: must be in [0, 0.1)"),
        ("nan", "mesh-graph: error: --weld-tolerance NaN: must be in [0, 0.1)"),
    ] {
        let o = bin()
            .args(["--weld-tolerance", value, "-o", "/dev/null"])
            .arg(fixtures().join("bob_small.ply"))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2));
        assert_eq!(String::from_utf8_lossy(&o.stderr).trim(), want);
    }
}

#[test]
fn stdin_to_stdout_matches_file_to_file() {
    let input = fixtures().join("spot_control_mesh.obj");
    let dir = tmpdir("stdio");
    let out = dir.join("g.bin");
    let o = bin().arg(&input).arg("-o").arg(&out).arg("-q").output().unwrap();
    assert!(o.status.success());
    let mut child = bin()
        .arg("-q")
        .stdin(std::fs::File::open(&input).unwrap())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut piped = Vec::new();
    std::io::Read::read_to_end(child.stdout.as_mut().unwrap(), &mut piped).unwrap();
    assert!(child.wait().unwrap().success());
    let a: rig_ir::MeshGraph = rig_ir::decode_payload(&std::fs::read(&out).unwrap()).unwrap();
    let b: rig_ir::MeshGraph = rig_ir::decode_payload(&piped).unwrap();
    // Only the mesh name differs (a pipe has no file name).
    assert_eq!(a.welded, b.welded);
    assert_eq!(a.edges, b.edges);
    assert_eq!(b.source.name, "mesh");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn report_json_has_the_counts() {
    let dir = tmpdir("report");
    let json = dir.join("r.json");
    let o = bin()
        .arg(fixtures().join("hand_lowres.obj"))
        .args(["-o", "/dev/null", "--report", "--report-json"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = std::fs::read_to_string(&json).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["exact"]["boundary_edges"], 16);
    assert_eq!(v["graph_components_after"], 1);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("16 boundary edges"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Content decides before the name: an OBJ saved as `.ply` or `.stl` is read as OBJ; a
/// byte-order mark does not hide the first vertex; CR-only line ends (old Mac) read.
#[test]
fn obj_content_under_other_names_with_a_bom_or_cr_line_ends() {
    let obj = format!("{TRI}f 1 2 3\nf 1 2 4\n");
    for (name, content) in [
        ("named.ply", obj.clone().into_bytes()),
        ("named.stl", obj.clone().into_bytes()),
        ("bom.obj", [b"\xEF\xBB\xBF".as_slice(), obj.as_bytes()].concat()),
        ("cr.obj", obj.replace('\n', "\r").into_bytes()),
        ("crlf.obj", obj.replace('\n', "\r\n").into_bytes()),
    ] {
        let m = mesh_io::load_bytes(&content, "m", mesh_io::Format::from_path(name.as_ref()), None)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(m.format, "obj", "{name}");
        assert_eq!(m.positions.len(), 4, "{name}: every vertex, the first one too");
        assert_eq!(m.triangles.len(), 2, "{name}");
        assert_eq!(m.positions[0], [0.0, 0.0, 0.0], "{name}");
    }
}

/// A file name with a newline and a terminal escape cannot forge a second error line or
/// move the cursor: it is printed escaped, on one line.
#[cfg(unix)]
#[test]
fn control_characters_in_a_path_are_escaped() {
    let dir = tmpdir("controls");
    let name = "bad\nmesh-graph: error: forged\u{1b}[2J.obj";
    let (o, out) = run_on(&dir, name, b"not a mesh\n");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err:?}");
    assert!(!err.contains('\u{1b}'), "{err:?}");
    assert!(err.contains(r"bad\nmesh-graph: error: forged\u{1b}[2J.obj"), "{err:?}");
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A gzip bomb (1.6 MB of repeated gzip members inflating to 1.6 GB) is refused at the
/// input limit with a message saying so, within 4 GB of address space; a file larger
/// than the limit is refused before it is read.
#[cfg(unix)]
#[test]
fn input_beyond_the_limit_is_refused_with_the_limit_named() {
    use std::io::Write;
    let dir = tmpdir("limits");
    let mut member = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    member.write_all(&vec![0u8; 8 << 20]).unwrap();
    let member = member.finish().unwrap();
    let bomb: Vec<u8> = std::iter::repeat_n(&member[..], 200).flatten().copied().collect();
    assert!(bomb.len() < 4 << 20, "{}", bomb.len());
    let input = dir.join("bomb.obj.gz");
    std::fs::write(&input, &bomb).unwrap();
    let out = dir.join("out.bin");
    let o = Command::new("sh")
        .arg("-c")
        .arg(r#"ulimit -v 4000000 && exec "$0" "$1" --max-input-gib 1 -q -o "$2""#)
        .arg(env!("CARGO_BIN_EXE_mesh-graph"))
        .arg(&input)
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("bomb.obj.gz: gzip stream inflates to more than 1024 MiB (the input limit; raise it with --max-input-gib)"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(!out.exists());
    // A (sparse) 1.5 GiB file against a 1 GiB limit: refused from its size.
    let big = dir.join("big.obj");
    std::fs::File::create(&big).unwrap().set_len(3 << 29).unwrap();
    let o = bin().arg(&big).args(["--max-input-gib", "1", "-q", "-o"]).arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("big.obj: larger than the input limit of 1 GiB"), "{err}");
    let o = bin().arg(&big).args(["--max-input-gib", "0"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}
