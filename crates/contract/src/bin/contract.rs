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
    /// What to contract: `auto` a watertight proxy of a dirty mesh (holes, cuts, soups,
    /// many parts, non-manifold edges: `mesh-graph --report` says), a clustering proxy of
    /// a clean mesh above --proxy-above vertices, else the mesh itself.
    #[arg(long, value_enum, value_name = "KIND", default_value_t = ProxyArg::Auto)]
    proxy: ProxyArg,
    /// With `--proxy auto`: contract clean meshes with more welded vertices than this on a
    /// clustering proxy and map the result back (0: never).
    #[arg(long, value_name = "N", default_value_t = contract::Options::default().proxy_above)]
    proxy_above: usize,
    /// Size of the clustering proxy, in vertices.
    #[arg(long, value_name = "N", default_value_t = contract::Options::default().proxy_vertices)]
    proxy_vertices: usize,
    /// Voxel cells of the watertight proxy along the mesh's longest side (16–512)
    /// [default: from the surface area, for about 12,000 proxy vertices, within 48–256].
    #[arg(long, value_name = "CELLS")]
    proxy_resolution: Option<u32>,
    /// Keep every iteration's positions in the frame (see `rig-inspect --iteration`).
    #[arg(long)]
    keep_iterations: bool,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum ProxyArg {
    Auto,
    Watertight,
    Cluster,
    None,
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
        proxy: match cli.proxy {
            ProxyArg::Auto => contract::ProxyMode::Auto,
            ProxyArg::Watertight => contract::ProxyMode::Watertight,
            ProxyArg::Cluster => contract::ProxyMode::Cluster,
            ProxyArg::None => contract::ProxyMode::None,
        },
        proxy_above: cli.proxy_above,
        proxy_vertices: cli.proxy_vertices,
        proxy_resolution: cli.proxy_resolution,
        keep_iterations: cli.keep_iterations,
    };
    contract::check_options(&options).map_err(|e| CliError::usage(&e))?;
    let graph: MeshGraph = stage_cli::read_frame(path)?;
    let n = graph.welded.positions.len();
    log.info(format_args!("{shown}: {n} vertices, {} triangles", graph.welded.triangles.len()));
    let dirty = graph.report.dirty.clone();
    // The proxy's volume is not tracked (its column would read 1.00 every iteration).
    let mut by_volume = graph.report.repaired.boundary_edges == 0;
    let mut said_setup = false;
    let mut setup = std::time::Duration::ZERO;
    let mut last_elapsed = std::time::Duration::ZERO;
    // The numeric factorisations: their time, and their work (flops) each.
    let (mut factorising, mut flops) = (std::time::Duration::ZERO, 0.0);
    let mut proxy_build = None;
    let mut meter = Some(log.meter("medial points (shrinking balls)"));
    let out = contract::run_reporting(graph, &options, &mut |e| {
        let p = match e {
            contract::Event::Proxy(kind, build) => {
                by_volume = false;
                proxy_build = Some(build);
                match kind {
                    rig_ir::ProxyKind::Watertight => log.info(format_args!(
                        "contracting a watertight proxy: {} (--proxy none: the mesh itself)",
                        dirty.as_deref().unwrap_or("forced")
                    )),
                    rig_ir::ProxyKind::Cluster => log.info(format_args!(
                        "contracting a clustering proxy of about {} vertices (--proxy none: the full mesh)",
                        cli.proxy_vertices
                    )),
                }
                return;
            }
            contract::Event::MedialPoints(f) => {
                if let Some(m) = meter.as_mut() {
                    m.set(f);
                }
                return;
            }
            contract::Event::NoSolid => {
                log.info(format_args!(
                    "no watertight proxy: the surface encloses no volume (a sheet or a flat cut-out); contracting the mesh itself"
                ));
                return;
            }
            contract::Event::ProxyTooCostly => {
                log.info(format_args!(
                    "no watertight proxy: deciding its solid would take too long (large regions of sliver triangles); contracting the mesh itself"
                ));
                return;
            }
            contract::Event::Iteration(p) => p,
        };
        meter = None;
        if !said_setup {
            said_setup = true;
            let ph = p.phases;
            log.info(format_args!(
                "set-up {:.2} s: medial points {:.2} s, inside test {:.2} s, Laplacian pattern and ordering {:.2} s, symbolic factorisation {:.2} s (a factor of {} entries, {} per numeric factorisation)",
                p.setup.as_secs_f64(),
                ph.medial.as_secs_f64(),
                ph.inside.as_secs_f64(),
                ph.pattern.as_secs_f64(),
                ph.symbolic.as_secs_f64(),
                ph.factor_entries,
                match ph.factor_flops {
                    f if f >= 1e9 => format!("{:.2} GFlop", f * 1e-9),
                    f => format!("{:.1} MFlop", f * 1e-6),
                }
            ));
            setup = p.setup;
            flops = ph.factor_flops;
        }
        last_elapsed = p.elapsed;
        factorising += p.factorisation;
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
    if let Some(px) = &out.proxy {
        if px.kind == rig_ir::ProxyKind::Watertight {
            log.info(format_args!(
                "watertight proxy: {} vertices, {} triangles from {} cells along the longest side{}, built in {:.2} s",
                px.rest.len(),
                px.triangles.len(),
                px.cells,
                if px.inflated { " (a flat cut-out, inflated)" } else { "" },
                proxy_build.unwrap_or_default().as_secs_f64()
            ));
        }
    }
    let size = stage_cli::write_frame(cli.io.output.as_deref(), &out)?;
    log.done(format_args!(
        "{} after {} iterations ({}; set-up {:.2} s, iterations {:.2} s, of them numeric factorisations {:.2} s{}), {:.1} MiB frame",
        out.stop.describe(),
        out.iterations.len(),
        if out.params.by_volume { "volume" } else { "area" },
        setup.as_secs_f64(),
        last_elapsed.saturating_sub(setup).as_secs_f64(),
        factorising.as_secs_f64(),
        match factorising.as_secs_f64() {
            t if t >= 0.01 => format!(
                " at {:.1} GFlop/s",
                flops * out.iterations.len() as f64 / t * 1e-9
            ),
            _ => String::new(),
        },
        size as f64 / (1 << 20) as f64
    ));
    Ok(())
}
