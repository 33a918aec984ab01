//! `cargo xtask`: meshrig's developer tasks, one module per task (clap, serde_json).
//!
//! - `cargo xtask pipeline [MESH]... [-o OUT] [--keep DIR] [-j N]`: build the stage
//!   binaries (release) and run them as a pipeline on MESH (default: the bundled cat), or
//!   on many meshes in parallel processes with a summary and a contact sheet.
//! - `cargo xtask bench [--quick] [--peers auto|cgal|none]`: criterion benches, then a
//!   size-series table of each stage binary's wall time and peak memory, then the whole
//!   pipeline against CGAL's mean-curvature skeleton on every dev mesh CGAL accepts.
//! - `cargo xtask golden`: regenerate the golden outputs the tests compare against.
//! - `cargo xtask score`: rig the dev rigs and score them with the shared scorer.

mod bench;
mod golden;
mod pipeline;
mod score;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use clap::{CommandFactory, Parser, Subcommand};

/// The pipeline's stages in order; a stage runs once its crate exists.
pub const STAGES: [&str; 5] =
    ["mesh-graph", "contract", "skeletonize", "skinweights", "collada-write"];

/// meshrig's developer tasks: rig meshes with the stage binaries (one or a batch), benches,
/// golden outputs, scores against the dev rigs' ground truth.
#[derive(Debug, Parser)]
#[command(name = "cargo xtask", bin_name = "cargo xtask")]
struct Cli {
    #[command(subcommand)]
    task: Task,
}

#[derive(Debug, Subcommand)]
enum Task {
    /// Build the stage binaries (release) and rig MESH, or a batch of meshes.
    Pipeline(Box<pipeline::Args>),
    /// Criterion benches, then a size-series table of the stage binaries' time and memory.
    Bench {
        /// Skip the criterion benches (the size series only; one run per mesh against
        /// CGAL instead of three).
        #[arg(long)]
        quick: bool,
        /// CGAL's mean-curvature skeleton side by side: `auto` when its headers are
        /// installed (`apt-get install libcgal-dev libeigen3-dev`; the driver in
        /// ../shared/peers is built into target/peers), `cgal` to require it, `none`.
        #[arg(long, value_enum, default_value_t = bench::Peers::Auto)]
        peers: bench::Peers,
        /// Leave meshes larger than this (welded vertices) out of the CGAL comparison (its
        /// time grows to minutes above 50k vertices).
        #[arg(long, value_name = "N", default_value_t = 100_000)]
        peer_max_vertices: usize,
        /// Interleaved runs per mesh against CGAL (default 3, with --quick 1); the table
        /// shows medians.
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=20))]
        peer_repeats: Option<u32>,
        /// Runs of each stage on each mesh of the size series, one after the other; the
        /// tables show the median time (and the largest peak memory), and a run whose
        /// output differs from the first's is reported.
        #[arg(long, value_name = "N", default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=20))]
        series_repeats: u32,
    },
    /// Regenerate the golden outputs the tests compare byte for byte.
    Golden,
    /// Rig the dev rigs and score them with ../shared/tools/score_rig.py (markdown tables):
    /// [--only skin|full|default|nogt] [--method heat|geodesic]... [--skeletonize ARG]...
    /// and any skinweights option.
    Score {
        /// --only TABLE, --method M, --skeletonize ARG, and skinweights options.
        #[arg(allow_hyphen_values = true, trailing_var_arg = true, value_name = "OPTIONS")]
        args: Vec<String>,
    },
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    // `score` forwards unknown options: its --help is answered here.
    if args.get(1).map(String::as_str) == Some("score")
        && args[2..].iter().any(|a| a == "-h" || a == "--help")
    {
        let mut cmd = Cli::command();
        let score = cmd.find_subcommand_mut("score").expect("score is a task");
        let _ = score.print_long_help();
        return ExitCode::SUCCESS;
    }
    let cli = match Cli::try_parse_from(&args) {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match cli.task {
        Task::Pipeline(a) => pipeline::run(*a),
        Task::Bench { quick, peers, peer_max_vertices, peer_repeats, series_repeats } => {
            let repeats = peer_repeats.unwrap_or(if quick { 1 } else { 3 }) as usize;
            bench::run(quick, peers, peer_max_vertices, repeats, series_repeats as usize)
        }
        Task::Golden => golden::run(),
        Task::Score { args } => score::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => match e.strip_prefix(USAGE_ERROR) {
            Some(usage) => {
                eprintln!("xtask: error: {usage}\n\nFor more information, try '--help'.");
                ExitCode::from(2)
            }
            None => {
                eprintln!("xtask: error: {e}");
                ExitCode::from(1)
            }
        },
    }
}

/// Prefix of a task's error that is about its arguments (exit 2, not 1).
pub const USAGE_ERROR: &str = "usage: ";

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

/// The five stages' binaries and `rig-inspect`.
pub const STAGES_AND_INSPECT: [&str; 6] =
    ["mesh-graph", "contract", "skeletonize", "skinweights", "collada-write", "rig-inspect"];

/// Builds the given binaries in release mode (cargo's progress on stderr); returns the
/// directory holding them. With `MESHRIG_BIN_DIR` set, nothing is built and that directory
/// is used (tests, or binaries installed elsewhere).
pub fn build_release(packages: &[&str]) -> Result<PathBuf, String> {
    if let Some(dir) = std::env::var_os("MESHRIG_BIN_DIR") {
        return Ok(PathBuf::from(dir));
    }
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(root()).args(["build", "--release"]);
    for p in packages {
        cmd.args(["-p", p]);
    }
    run_ok(&mut cmd, "cargo build --release")?;
    let target =
        std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root().join("target"), PathBuf::from);
    Ok(target.join("release"))
}
