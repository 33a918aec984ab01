//! `cargo xtask`: meshrig's developer tasks, one module per task (std + serde_json).
//!
//! - `cargo xtask pipeline [MESH] [-o OUT] [--keep DIR]`: build the stage binaries
//!   (release) and run them as a pipeline on MESH (default: the bundled cat).
//! - `cargo xtask bench [--quick]`: criterion benches, then a size-series table of each
//!   stage binary's wall time and peak memory.
//! - `cargo xtask golden`: regenerate the golden outputs the tests compare against.
//! - `cargo xtask score`: rig the dev rigs and score them with the shared scorer.

mod bench;
mod golden;
mod pipeline;
mod score;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// The pipeline's stages in order; a stage runs once its crate exists.
pub const STAGES: [&str; 5] =
    ["mesh-graph", "contract", "skeletonize", "skinweights", "collada-write"];

const USAGE: &str = "usage: cargo xtask <task>

tasks:
  pipeline [MESH] [-o OUT] [--keep DIR]   rig MESH (default: fixtures/cat_lowres.obj)
                                          into OUT (default: out/<mesh>.dae; a .glb or
                                          .gltf OUT is written by gltf-write); --keep
                                          keeps every frame and a picture of each
    [--joints N] [--skeleton-kind auto|biped|quadruped|none] [--names mixamo|unity|blender]
    [--skeleton FILE] [--method heat|geodesic] [--heat-strength C] [--distance-to joints|bones]
    [--demo-animation [bend|walk]] [--collada-version 1.5.0|1.4.1] [--up-axis x|y|z]
                                          passed on to the stage they belong to
  bench [--quick]                         criterion benches (skipped with --quick),
                                          then a size-series table of the stage binaries
  golden                                  regenerate the golden outputs the tests compare
  score [--only skin|full|default|nogt] [--method heat|geodesic]... [--skeletonize ARG]...
        [SKINWEIGHTS OPTIONS...]
                                          rig the dev rigs and score them with
                                          ../shared/tools/score_rig.py (markdown tables)
";

/// Prefix of a task's error that is about its arguments (exit 2, not 1).
pub const USAGE_ERROR: &str = "usage: ";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    // `cargo xtask TASK --help`: the usage of every task (score forwards its other
    // options to skinweights, but not this one).
    if args.len() > 1 && args[1..].iter().any(|a| a == "-h" || a == "--help") {
        print!("{USAGE}");
        return ExitCode::SUCCESS;
    }
    let result = match args.first().map(String::as_str) {
        Some("pipeline") => pipeline::run(&args[1..]),
        Some("bench") => bench::run(&args[1..]),
        Some("golden") => golden::run(&args[1..]),
        Some("score") => score::run(&args[1..]),
        Some("-h" | "--help" | "help") => {
            print!("{USAGE}");
            return ExitCode::SUCCESS;
        }
        Some(other) => {
            eprint!("xtask: unknown task `{other}`\n\n{USAGE}");
            return ExitCode::from(2);
        }
        None => {
            eprint!("{USAGE}");
            return ExitCode::from(2);
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => match e.strip_prefix(USAGE_ERROR) {
            Some(usage) => {
                eprint!("xtask: error: {usage}\n\n{USAGE}");
                ExitCode::from(2)
            }
            None => {
                eprintln!("xtask: error: {e}");
                ExitCode::from(1)
            }
        },
    }
}

/// The workspace root (the parent of this crate).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// Stages whose crates exist today.
pub fn existing_stages() -> Vec<&'static str> {
    STAGES.iter().copied().filter(|s| root().join("crates").join(s).is_dir()).collect()
}

/// Runs `cmd` to completion; a failure names `what` (its own message is above, on stderr).
pub fn run_ok(cmd: &mut Command, what: &str) -> Result<(), String> {
    let st = cmd.status().map_err(|e| format!("cannot start {what}: {e}"))?;
    if st.success() {
        Ok(())
    } else {
        Err(format!("{what} failed ({st}); its message is above"))
    }
}

/// Builds the given binaries in release mode; returns the directory holding them.
pub fn build_release(packages: &[&str]) -> Result<PathBuf, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(root()).args(["build", "--release", "--quiet"]);
    for p in packages {
        cmd.args(["-p", p]);
    }
    run_ok(&mut cmd, "cargo build --release")?;
    let target =
        std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root().join("target"), PathBuf::from);
    Ok(target.join("release"))
}
