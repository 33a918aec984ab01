//! `cargo xtask golden`: regenerates the golden outputs that tests compare byte for byte.
//! Look at the result (and `git diff --stat`) before committing it.

use std::process::Command;

use crate::{build_release, root};

pub fn run(args: &[String]) -> Result<(), String> {
    if let Some(a) = args.first() {
        return Err(format!("unexpected argument `{a}`"));
    }
    let bin = build_release(&["mesh-graph", "rig-inspect"])?;
    let tmp = std::env::temp_dir().join(format!("meshrig-golden-{}.graph", std::process::id()));
    let st = Command::new(bin.join("mesh-graph"))
        .arg(root().join("fixtures/bob_small.ply"))
        .arg("-q")
        .arg("-o")
        .arg(&tmp)
        .status()
        .map_err(|e| e.to_string())?;
    if !st.success() {
        return Err("mesh-graph failed".into());
    }
    let golden = root().join("crates/rig-inspect/tests/golden/bob_small_graph.png");
    let st = Command::new(bin.join("rig-inspect"))
        .arg(&tmp)
        .arg("--png")
        .arg(&golden)
        .args(["--size", "256"])
        .status()
        .map_err(|e| e.to_string())?;
    let _ = std::fs::remove_file(&tmp);
    if !st.success() {
        return Err("rig-inspect --png failed".into());
    }
    eprintln!("xtask: wrote {}", golden.display());
    Ok(())
}
