//! Where tests and benches find meshes: the bundled `fixtures/` and the shared data set
//! (`../shared/data` beside the workspace, or `$MESHRIG_DATA`).
//!
//! With `MESHRIG_REQUIRE_DATA=1` (as CI sets) a missing data set is a panic, so tests that
//! need it fail instead of skipping.

pub mod dirty;
pub mod shapes;

use std::path::{Path, PathBuf};

/// The workspace root.
pub fn root() -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    here.join("../..").canonicalize().unwrap_or_else(|_| here.join("../.."))
}

/// A file in `fixtures/`.
pub fn fixture(name: &str) -> PathBuf {
    root().join("fixtures").join(name)
}

/// The shared data set, if present (see the crate docs for when absence panics).
pub fn shared_data() -> Option<PathBuf> {
    let dir = std::env::var_os("MESHRIG_DATA")
        .map_or_else(|| root().join("../shared/data"), PathBuf::from);
    if dir.join("MANIFEST.tsv").is_file() {
        return Some(dir);
    }
    if std::env::var("MESHRIG_REQUIRE_DATA").as_deref() == Ok("1") {
        panic!("MESHRIG_REQUIRE_DATA=1 but {} has no MANIFEST.tsv", dir.display());
    }
    eprintln!("note: {} not found; set MESHRIG_DATA to run the data tests", dir.display());
    None
}

/// `meshes/NAME` of the shared data set, if present.
pub fn shared_mesh(name: &str) -> Option<PathBuf> {
    shared_data().map(|d| d.join("meshes").join(name)).filter(|p| p.is_file())
}

/// Every OBJ/OFF/PLY mesh of the shared data set's dev meshes and rigged models, sorted;
/// the 1.6M-face koala is left out (it is for benchmarks). Empty if the set is absent.
pub fn dev_meshes() -> Vec<PathBuf> {
    let Some(data) = shared_data() else { return Vec::new() };
    let mut v = Vec::new();
    for dir in [
        "meshes",
        "rigged/elephant",
        "rigged/riggedsimple",
        "rigged/simpleskin",
        "rigged/test_animation",
        "rigged/webxr_hand_left",
    ] {
        let Ok(entries) = std::fs::read_dir(data.join(dir)) else { continue };
        for e in entries.flatten() {
            let p = e.path();
            let name = p.file_name().unwrap_or_default().to_string_lossy().to_string();
            if (name.ends_with(".obj") || name.ends_with(".off") || name.ends_with(".ply"))
                && !name.contains("1600k")
            {
                v.push(p);
            }
        }
    }
    v.sort();
    v
}

/// A fresh, empty scratch directory `$TMPDIR/{tool}-{pid}-{name}`.
pub fn scratch_dir(tool: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("{tool}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// What a stage binary did: exit code, stderr, and whether its `-o` file exists.
#[derive(Debug)]
pub struct StageRun {
    pub code: Option<i32>,
    pub stderr: String,
    pub wrote: bool,
}

/// Runs stage binary `bin` with `args`, `input` on stdin and `-o out`. A usage error exits
/// before reading stdin, so a broken pipe while feeding it is ignored.
pub fn run_stage(bin: &str, input: &[u8], args: &[&str], out: &Path) -> StageRun {
    use std::io::Write;
    use std::process::{Command, Stdio};
    let mut child = Command::new(bin)
        .args(args)
        .arg("-o")
        .arg(out)
        .env_remove("SOURCE_DATE_EPOCH")
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let _ = child.stdin.take().unwrap().write_all(input);
    let o = child.wait_with_output().unwrap();
    StageRun {
        code: o.status.code(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
        wrote: out.exists(),
    }
}

/// A shared checker script (`check-dae`, `check-gltf`): `$env_path` if set, else `default`
/// relative to the workspace root. Missing, it fails the test when `MESHRIG_REQUIRE_DATA=1`
/// or `$env_require` is set (CI), and returns `None` (skip) otherwise.
pub fn checker(env_path: &str, default: &str, env_require: &str) -> Option<PathBuf> {
    let p = std::env::var_os(env_path).map_or_else(|| root().join(default), PathBuf::from);
    if p.is_file() {
        return Some(p);
    }
    let required = std::env::var("MESHRIG_REQUIRE_DATA").as_deref() == Ok("1")
        || std::env::var_os(env_require).is_some();
    assert!(!required, "{} not found (set {env_path})", p.display());
    eprintln!("{} not found: skipping", p.display());
    None
}
