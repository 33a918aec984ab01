//! Batch runs: `cargo xtask pipeline A B DIR/ -o OUT -j 2` rigs every mesh past failures
//! and writes a summary and a contact sheet; the documented GNU parallel recipe rigs the
//! same meshes with the stage binaries. The stage binaries come from this build's target
//! directory (`cargo test --workspace` builds them; `MESHRIG_BIN_DIR` tells xtask not to
//! build again).

use std::path::{Path, PathBuf};
use std::process::Command;

/// The directory holding this build's binaries (the test runs from `target/<profile>/deps`).
fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap().parent().unwrap().to_path_buf();
    for stage in [
        "mesh-graph",
        "contract",
        "skeletonize",
        "skinweights",
        "collada-write",
        "gltf-write",
        "rig-inspect",
    ] {
        assert!(
            dir.join(stage).is_file(),
            "{} is missing: build the workspace first (cargo test --workspace)",
            dir.join(stage).display()
        );
    }
    dir
}

fn fixture(name: &str) -> PathBuf {
    test_data::fixture(name)
}

fn xtask(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .env("MESHRIG_BIN_DIR", bin_dir())
        .output()
        .unwrap()
}

#[test]
fn a_batch_rigs_every_mesh_past_failures_with_a_summary_and_a_contact_sheet() {
    let tmp = test_data::scratch_dir("xtask-batch", "run");
    let inputs = tmp.join("in");
    std::fs::create_dir_all(&inputs).unwrap();
    std::fs::copy(fixture("bob_small.ply"), inputs.join("bob_small.ply")).unwrap();
    // A mesh that refers to vertices it does not have: one clear failure.
    std::fs::write(inputs.join("broken.obj"), "v 0 0 0\nf 1 2 3\n").unwrap();
    std::fs::write(inputs.join("notes.txt"), "not a mesh").unwrap();
    let out = tmp.join("out");
    let o = xtask(&[
        "pipeline".as_ref(),
        fixture("cat_lowres.obj").as_os_str(),
        fixture("hand_lowres.obj").as_os_str(),
        inputs.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
        "-j".as_ref(),
        "2".as_ref(),
        "--format".as_ref(),
        "glb".as_ref(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "one mesh failed: {stderr}");
    assert!(stderr.contains("1 of 4 meshes failed"), "{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let rows = summary["meshes"].as_array().unwrap();
    assert_eq!(rows.len(), 4, "the text file is not a mesh");
    for row in rows {
        let name = row["name"].as_str().unwrap();
        if name == "broken" {
            assert_eq!(row["status"], "failed");
            let error = row["error"].as_str().unwrap();
            assert!(error.contains("broken.obj") && error.contains("vertex"), "{error}");
            continue;
        }
        assert_eq!(row["status"], "ok", "{row}");
        let glb = std::fs::read(out.join(row["output"].as_str().unwrap())).unwrap();
        assert_eq!(&glb[..4], b"glTF", "{name}");
        assert!(row["joints"].as_u64().unwrap() >= 5, "{row}");
        assert!(row["peak_memory_mib"].as_f64().unwrap() > 0.0, "{row}");
        for stage in ["mesh-graph", "contract", "skeletonize", "skinweights", "gltf-write"] {
            assert!(row["stage_seconds"][stage].as_f64().is_some(), "{name}: {stage}");
        }
    }
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5, "{csv}");
    assert!(csv.lines().next().unwrap().starts_with("mesh,status,error,joints,seconds"));
    // The contact sheet shows every stage picture of the rigged meshes, and the pictures exist.
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let pictures: Vec<&str> =
        html.split("<img src=\"").skip(1).map(|s| &s[..s.find('"').unwrap()]).collect();
    assert_eq!(pictures.len(), 3 * 5, "three meshes, five pictures each");
    for p in pictures {
        assert!(out.join(p).is_file(), "{p}");
    }
    assert!(html.contains("failed in mesh-graph"));
}

#[test]
fn batch_and_single_options_are_checked() {
    let cat = fixture("cat_lowres.obj");
    let hand = fixture("hand_lowres.obj");
    for (args, want) in [
        (vec![cat.as_os_str(), "-j".as_ref(), "2".as_ref()], "-j is for a batch"),
        (
            vec![cat.as_os_str(), hand.as_os_str(), "--keep".as_ref(), "x".as_ref()],
            "--keep is for one mesh",
        ),
        (vec![cat.as_os_str(), "--stage-args".as_ref(), "nope=--x".as_ref()], "no stage `nope`"),
        (vec!["--bogus".as_ref()], "unexpected argument '--bogus'"),
    ] {
        let mut all: Vec<&std::ffi::OsStr> = vec!["pipeline".as_ref()];
        all.extend(args);
        let o = xtask(&all);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{all:?}: {stderr}");
        assert!(stderr.contains(want), "{all:?}: {stderr}");
    }
    for task in ["pipeline", "bench", "golden", "score"] {
        let o = xtask(&[task.as_ref(), "--help".as_ref()]);
        assert_eq!(o.status.code(), Some(0), "{task} --help");
        assert!(String::from_utf8_lossy(&o.stdout).contains("Usage"), "{task}");
    }
}

/// The GNU parallel recipe of docs/batch.md, as written there: one pipe of the stage
/// binaries per mesh, two at a time, a job log. Fails when parallel is missing and CI
/// requires it (`MESHRIG_REQUIRE_PARALLEL=1`), skips otherwise.
#[test]
fn the_gnu_parallel_recipe_rigs_every_mesh() {
    let found =
        Command::new("parallel").arg("--version").output().is_ok_and(|o| o.status.success());
    if !found {
        assert!(
            std::env::var_os("MESHRIG_REQUIRE_PARALLEL").is_none(),
            "GNU parallel is required (apt-get install -y parallel)"
        );
        eprintln!("GNU parallel not installed: skipped");
        return;
    }
    let tmp = test_data::scratch_dir("xtask-parallel", "run");
    let out = tmp.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let list: String = ["cat_lowres.obj", "hand_lowres.obj", "bob_small.ply"]
        .iter()
        .map(|m| format!("{}\n", fixture(m).display()))
        .collect();
    let recipe = recipe_of(&root().join("docs/batch.md"));
    let path = format!("{}:{}", bin_dir().display(), std::env::var("PATH").unwrap_or_default());
    let mut child = Command::new("bash")
        .arg("-c")
        .arg(&recipe)
        .current_dir(&tmp)
        .env("PATH", path)
        .stdin(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    child.stdin.take().unwrap().write_all(list.as_bytes()).unwrap();
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{recipe}\n{}", String::from_utf8_lossy(&o.stderr));
    for m in ["cat_lowres", "hand_lowres", "bob_small"] {
        let dae = std::fs::read_to_string(out.join(format!("{m}.dae"))).unwrap();
        assert!(dae.contains("<library_controllers>"), "{m}");
    }
    let log = std::fs::read_to_string(out.join("joblog.tsv")).unwrap();
    assert_eq!(log.lines().count(), 4, "a header and three jobs:\n{log}");
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// The shell block after the line `<!-- gnu-parallel-recipe -->` in `doc`.
fn recipe_of(doc: &Path) -> String {
    let text = std::fs::read_to_string(doc).unwrap();
    let after = text.split("<!-- gnu-parallel-recipe -->").nth(1).expect("the recipe marker");
    let block = after.split("```sh\n").nth(1).unwrap();
    block[..block.find("```").unwrap()].to_string()
}
