//! `cargo xtask golden`: regenerates the golden outputs that tests compare byte for byte
//! (rig-inspect's picture of bob_small's graph, collada-write's document of spot_control_mesh).
//! Look at the result (and `git diff --stat`) before committing it.

use std::process::Command;

use crate::{build_release, root, run_ok, STAGES_AND_INSPECT};

pub fn run() -> Result<(), String> {
    let bin = build_release(&STAGES_AND_INSPECT)?;
    let tmp = std::env::temp_dir().join(format!("meshrig-golden-{}.graph", std::process::id()));
    run_ok(
        Command::new(bin.join("mesh-graph"))
            .arg(root().join("fixtures/bob_small.ply"))
            .arg("-q")
            .arg("-o")
            .arg(&tmp),
        "mesh-graph",
    )?;
    let golden = root().join("crates/rig-inspect/tests/golden/bob_small_graph.png");
    let drawn = run_ok(
        Command::new(bin.join("rig-inspect"))
            .arg(&tmp)
            .arg("--png")
            .arg(&golden)
            .args(["--size", "256"]),
        "rig-inspect --png",
    );
    let _ = std::fs::remove_file(&tmp);
    drawn?;
    eprintln!("xtask: wrote {}", golden.display());
    golden_dae(&bin)
}

/// `crates/collada-write/tests/golden/spot_control_mesh.dae`: the whole pipeline on the
/// smallest fixture, with the demo animation and the default (fixed) date.
fn golden_dae(bin: &std::path::Path) -> Result<(), String> {
    let golden = root().join("crates/collada-write/tests/golden/spot_control_mesh.dae");
    let mut input = root().join("fixtures/spot_control_mesh.obj");
    let tmp = std::env::temp_dir().join(format!("meshrig-golden-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).map_err(|e| e.to_string())?;
    for stage in ["mesh-graph", "contract", "skeletonize", "skinweights", "collada-write"] {
        let out = if stage == "collada-write" { golden.clone() } else { tmp.join(stage) };
        let mut cmd = Command::new(bin.join(stage));
        cmd.arg(&input).arg("-q").arg("-o").arg(&out).env_remove("SOURCE_DATE_EPOCH");
        if stage == "collada-write" {
            cmd.arg("--demo-animation");
        }
        if let Err(e) = run_ok(&mut cmd, stage) {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e);
        }
        input = out;
    }
    let _ = std::fs::remove_dir_all(&tmp);
    eprintln!("xtask: wrote {}", golden.display());
    Ok(())
}
