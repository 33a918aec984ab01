//! `contract`: reads a mesh-graph frame, writes a contracted frame.

use std::process::ExitCode;

use clap::Parser;
use rig_ir::MeshGraph;
use stage_cli::{input_name, CliError, IoArgs, Log};

/// Stage 2 of meshrig: contract the mesh towards its curve skeleton by iterated
/// cotangent-Laplacian smoothing with attraction (Au et al. 2008, eq. 2). Reads a
/// mesh-graph frame (from `mesh-graph`), writes a contracted frame for `skeletonize`.
///
/// Example: mesh-graph cat.obj | contract | rig-inspect
#[derive(Debug, Parser)]
#[command(name = "contract", version)]
struct Cli {
    #[command(flatten)]
    io: IoArgs,
    /// Initial contraction weight W_L⁰ [default: 1/(10·√mean face area) of the normalised mesh].
    #[arg(long, value_name = "W")]
    w_l0: Option<f64>,
    /// Initial attraction weight W_H⁰.
    #[arg(long, value_name = "W", default_value_t = contract::Options::default().w_h0)]
    w_h0: f64,
    /// Factor by which W_L grows each iteration.
    #[arg(long, value_name = "S", default_value_t = contract::Options::default().s_l)]
    s_l: f64,
    /// Upper bound of W_L.
    #[arg(long, value_name = "W", default_value_t = contract::Options::default().max_w_l)]
    max_w_l: f64,
    /// Upper bound of W_H.
    #[arg(long, value_name = "W", default_value_t = contract::Options::default().max_w_h)]
    max_w_h: f64,
    /// Stop when the volume (area, for open meshes) falls below this fraction.
    #[arg(long, value_name = "RATIO", default_value_t = contract::Options::default().target_ratio)]
    target_ratio: f64,
    /// Stop after this many iterations.
    #[arg(long, value_name = "N", default_value_t = contract::Options::default().max_iterations)]
    max_iterations: u32,
    /// Attraction to the medial axis, μ (W_M = μ·W_L); 0 is plain Au et al. 2008.
    #[arg(long, value_name = "MU", default_value_t = contract::Options::default().medial_weight)]
    medial_weight: f64,
    /// Stop once the mean step is below this (fraction of the bounding-box diagonal).
    #[arg(long, value_name = "D", default_value_t = contract::Options::default().min_step)]
    min_step: f64,
    /// Contract meshes with more welded vertices than this on a simplified proxy and map the
    /// result back (0: never).
    #[arg(long, value_name = "N", default_value_t = contract::Options::default().proxy_above)]
    proxy_above: usize,
    /// Size of that proxy, in vertices.
    #[arg(long, value_name = "N", default_value_t = contract::Options::default().proxy_vertices)]
    proxy_vertices: usize,
    /// Keep every iteration's positions in the frame (see `rig-inspect --iteration`).
    #[arg(long)]
    keep_iterations: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    stage_cli::run_main("contract", || run(cli))
}

fn run(cli: Cli) -> Result<(), CliError> {
    let log = Log::new("contract", cli.io.quiet);
    let path = cli.io.input.as_deref();
    let shown = input_name(path);
    let options = contract::Options {
        w_l0: cli.w_l0,
        w_h0: cli.w_h0,
        s_l: cli.s_l,
        max_w_l: cli.max_w_l,
        max_w_h: cli.max_w_h,
        target_ratio: cli.target_ratio,
        max_iterations: cli.max_iterations,
        medial_weight: cli.medial_weight,
        min_step: cli.min_step,
        proxy_above: cli.proxy_above,
        proxy_vertices: cli.proxy_vertices,
        keep_iterations: cli.keep_iterations,
    };
    contract::check_options(&options).map_err(|e| CliError::usage(&e))?;
    let graph: MeshGraph = stage_cli::read_frame(path)?;
    let n = graph.welded.positions.len();
    log.info(format_args!("{shown}: {n} vertices, {} triangles", graph.welded.triangles.len()));
    if cli.proxy_above > 0 && n > cli.proxy_above {
        log.info(format_args!(
            "contracting a proxy of about {} vertices (--proxy-above 0: the full mesh)",
            cli.proxy_vertices
        ));
    }
    // The proxy's volume is not tracked (its column would read 1.00 every iteration).
    let on_proxy = cli.proxy_above > 0 && n > cli.proxy_above;
    let by_volume = graph.report.repaired.boundary_edges == 0 && !on_proxy;
    let mut said_setup = false;
    let mut meter = Some(log.meter("medial points (shrinking balls)"));
    let out = contract::run_reporting(graph, &options, &mut |e| {
        let p = match e {
            contract::Event::MedialPoints(f) => {
                if let Some(m) = meter.as_mut() {
                    m.set(f);
                }
                return;
            }
            contract::Event::Iteration(p) => p,
        };
        meter = None;
        if !said_setup {
            said_setup = true;
            log.info(format_args!(
                "set-up (medial points, Laplacian pattern, symbolic analysis): {:.2} s",
                p.setup.as_secs_f64()
            ));
        }
        let s = p.stats;
        log.info(format_args!(
            "iteration {:>2}: W_L {:>8.2}, mean W_H {:>7.2}, {}area {:.2e}, |LV| {:.2e}, step {:.2e}{} (at {:.2} s since start; factorisation {:.2} s)",
            s.iteration,
            s.w_l,
            s.mean_w_h,
            if by_volume { format!("volume {:.2e}, ", s.volume_ratio) } else { String::new() },
            s.area_ratio,
            s.laplacian_rms,
            s.mean_step,
            if s.uniform_rows > 0 { format!(", {} uniform rows", s.uniform_rows) } else { String::new() },
            p.elapsed.as_secs_f64(),
            p.factorisation.as_secs_f64()
        ));
    })
    .map_err(|e| CliError::about(&shown, &e))?;
    let size = stage_cli::write_frame(cli.io.output.as_deref(), &out)?;
    log.done(format_args!(
        "{} after {} iterations ({}), {:.1} MiB frame",
        out.stop.describe(),
        out.iterations.len(),
        if out.params.by_volume { "volume" } else { "area" },
        size as f64 / (1 << 20) as f64
    ));
    Ok(())
}
