//! `mesh-graph`: reads a mesh file, writes a mesh-graph frame.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use stage_cli::{input_name, CliError, IoArgs, Log};

/// Stage 1 of meshrig: load a mesh (OBJ, OFF, PLY, STL, optionally gzipped), weld and
/// repair it, and build its connected edge graph. Writes a mesh-graph frame for `contract`.
///
/// Example: mesh-graph creature.obj | contract | skeletonize | skinweights | collada-write -o creature.dae
#[derive(Debug, Parser)]
#[command(name = "mesh-graph", version)]
struct Cli {
    #[command(flatten)]
    io: IoArgs,
    /// Input format, when the content and file name do not say [obj, off, ply, stl, gltf
    /// (also .glb), dae, fbx].
    #[arg(long, value_name = "FORMAT", value_parser = parse_format)]
    format: Option<mesh_io::Format>,
    /// Weld positions closer than this fraction of the bounding-box diagonal (0: only
    /// identical positions).
    #[arg(long, value_name = "FRACTION", default_value_t = mesh_graph::Options::default().weld_tolerance)]
    weld_tolerance: f64,
    /// Weld boundary vertices closer than this fraction of the shortest edge at either of
    /// them: the two sides of a crack (0: none).
    #[arg(long, value_name = "RATIO", default_value_t = mesh_graph::Options::default().crack_ratio)]
    crack_ratio: f64,
    /// Fill holes (boundary loops) whose perimeter is at most this fraction of the
    /// bounding-box diagonal, from their own vertices; longer openings stay open (0: none).
    #[arg(long, value_name = "FRACTION", default_value_t = mesh_graph::Options::default().fill_holes_below)]
    fill_holes: f64,
    /// An edge is spurious if longer than this many times the median edge length at both
    /// of its ends…
    #[arg(long, value_name = "RATIO", default_value_t = mesh_graph::Options::default().spurious_local_ratio)]
    spurious_local_ratio: f64,
    /// …and than this many times the median edge length of the whole mesh.
    #[arg(long, value_name = "RATIO", default_value_t = mesh_graph::Options::default().spurious_global_ratio)]
    spurious_global_ratio: f64,
    /// Keep every mesh edge, spurious or not.
    #[arg(long)]
    keep_spurious: bool,
    /// Rig only the object(s) of this name (an OBJ `o`/`g` group, a glTF or FBX mesh node,
    /// a COLLADA node); `--report` lists them. Default: every object, as one mesh.
    #[arg(long, value_name = "NAME")]
    object: Option<String>,
    /// Print what was found and repaired (and the file's objects) to stderr.
    #[arg(long)]
    report: bool,
    /// Write the report as JSON to this file.
    #[arg(long, value_name = "PATH")]
    report_json: Option<PathBuf>,
}

fn parse_format(s: &str) -> Result<mesh_io::Format, String> {
    mesh_io::Format::from_name(s)
        .ok_or_else(|| format!("unknown format `{s}` (obj, off, ply, stl, gltf, dae, fbx)"))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    stage_cli::run_main("mesh-graph", || run(cli))
}

fn run(cli: Cli) -> Result<(), CliError> {
    let log = Log::new("mesh-graph", cli.io.quiet);
    let path = cli.io.input.as_deref();
    let shown = input_name(path);
    let options = mesh_graph::Options {
        weld_tolerance: cli.weld_tolerance,
        crack_ratio: cli.crack_ratio,
        fill_holes_below: cli.fill_holes,
        spurious_local_ratio: cli.spurious_local_ratio,
        spurious_global_ratio: cli.spurious_global_ratio,
        remove_spurious: !cli.keep_spurious,
        ..Default::default()
    };
    mesh_graph::check_options(&options).map_err(|e| CliError::usage(&e))?;
    mesh_io::set_max_decompressed_bytes(stage_cli::max_input_bytes());
    let bytes = stage_cli::read_input(path)?;
    if bytes.starts_with(&rig_ir::MAGIC) {
        let what = match rig_ir::peek_header(&bytes) {
            Ok(h) => format!("a meshrig {} frame", h.kind.name()),
            Err(_) => "a meshrig frame".to_string(),
        };
        return Err(CliError::msg(format!(
            "{shown}: this is {what}, not a mesh file; mesh-graph reads OBJ, OFF, PLY, STL, glTF, COLLADA or FBX"
        )));
    }
    let (name, hint) = match path {
        Some(p) => (mesh_io::mesh_name(p), mesh_io::Format::from_path(p)),
        None => ("mesh".to_string(), None),
    };
    let dir = path.map(mesh_io::folder_of);
    let scene = mesh_io::load_scene(&bytes, &name, hint, cli.format, dir)
        .map_err(|e| CliError::about(&shown, &e))?;
    drop(bytes);
    if cli.report && scene.objects.len() > 1 {
        eprintln!("mesh-graph: {shown} holds {} objects:", scene.objects.len());
        for o in &scene.objects {
            eprintln!("  {:?}: {} triangles", o.name, o.triangles.len());
        }
    }
    let source = match &cli.object {
        Some(o) => scene.only(o).map_err(|e| CliError::about(&shown, &e))?,
        None => scene.mesh,
    };
    log.info(format_args!(
        "loaded {shown}: {} vertices, {} triangles ({})",
        source.positions.len(),
        source.triangles.len(),
        source.format
    ));
    let axis = |a: u8| ["x", "y", "z"].get(usize::from(a)).copied().unwrap_or("?");
    match (source.up_axis, source.meters_per_unit) {
        (Some(a), m) => log.info(format_args!(
            "the file says: {} up, {} m per unit; skeletonize and the writers use that unless told otherwise",
            axis(a),
            m.unwrap_or(1.0)
        )),
        (None, _) => {
            // The file cannot say; a model much taller along z than along y is probably z-up.
            let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
            for p in &source.positions {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
            let ext: Vec<f64> = (0..3).map(|k| hi[k] - lo[k]).collect();
            if ext[2] > 1.5 * ext[1] && ext[2] >= ext[0] {
                log.info(format_args!(
                    "hint: the model is longest along z ({:.1}x its y extent); if z is its up axis, pass --up-axis z to skeletonize and the writer",
                    ext[2] / ext[1].max(f64::MIN_POSITIVE)
                ));
            }
        }
    }
    let graph = mesh_graph::run(source, &options).map_err(|e| CliError::about(&shown, &e))?;
    let r = &graph.report;
    if cli.report {
        eprint!("mesh-graph: report for {shown}\n{}", mesh_graph::report_text(r));
    }
    if let Some(p) = &cli.report_json {
        let json = serde_json::to_string_pretty(r).map_err(CliError::msg)?;
        stage_cli::write_atomic(p, format!("{json}\n").as_bytes())?;
    }
    let size = stage_cli::write_frame(cli.io.output.as_deref(), &graph)?;
    log.done(format_args!(
        "{} vertices, {} triangles, {} edges ({} joining, {} spurious removed), {:.1} MiB frame",
        graph.welded.positions.len(),
        graph.welded.triangles.len(),
        graph.edges.len(),
        r.joining_edges_added,
        r.spurious_edges_removed,
        size as f64 / (1 << 20) as f64
    ));
    Ok(())
}
