//! `rig-inspect`: shows what a meshrig frame holds.

use std::fmt::Write as _;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use rig_ir::{Contracted, EdgeKind, Frame, MeshGraph};
use stage_cli::{input_name, CliError};

/// Prints any meshrig frame (from a file or stdin) as a summary, as JSON (`--json`), or
/// exports the geometry it holds as OBJ (`--obj`).
///
/// Example: mesh-graph cat.obj | rig-inspect
#[derive(Debug, Parser)]
#[command(name = "rig-inspect", version)]
struct Cli {
    /// Frame file (default: standard input).
    #[arg(value_name = "FRAME")]
    input: Option<PathBuf>,
    /// Print the whole frame as JSON on stdout.
    #[arg(long, conflicts_with = "obj")]
    json: bool,
    /// Write the frame's geometry as OBJ to PATH (`-` for stdout), in the user's units.
    /// mesh-graph: the welded mesh, joining edges as `l` lines; contracted: the contracted
    /// mesh (or, with `--iteration`, a kept iteration).
    #[arg(long, value_name = "PATH")]
    obj: Option<PathBuf>,
    /// With `--obj` on a contracted frame written with `contract --keep-iterations`: export
    /// iteration K (1 = after the first step; 0 = the input mesh).
    #[arg(long, value_name = "K", requires = "obj")]
    iteration: Option<usize>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    stage_cli::run_main("rig-inspect", || run(cli))
}

fn run(cli: Cli) -> Result<(), CliError> {
    let path = cli.input.as_deref();
    let bytes = stage_cli::read_input(path)?;
    let frame = rig_ir::decode_frame(&bytes).map_err(|e| CliError::about(&input_name(path), &e))?;
    drop(bytes);
    if cli.json {
        let stdout = std::io::stdout();
        let mut w = std::io::BufWriter::new(stdout.lock());
        let r = match &frame {
            Frame::SourceMesh(m) => serde_json::to_writer(&mut w, m),
            Frame::MeshGraph(g) => serde_json::to_writer(&mut w, g),
            Frame::Contracted(c) => serde_json::to_writer(&mut w, c),
        };
        r.map_err(|e| CliError::msg(format!("<stdout>: {e}")))?;
        writeln!(w)
            .and_then(|()| w.flush())
            .map_err(|e| CliError::msg(format!("<stdout>: {e}")))?;
        return Ok(());
    }
    if cli.iteration.is_some() && !matches!(frame, Frame::Contracted(_)) {
        return Err(CliError::msg(format!(
            "{}: --iteration needs a contracted frame, this is a {} frame",
            input_name(path),
            frame.kind().name()
        )));
    }
    if let Some(obj) = &cli.obj {
        let text = match &frame {
            Frame::SourceMesh(m) => obj_text(&m.positions, &m.triangles, &[]),
            Frame::MeshGraph(g) => graph_obj(g),
            Frame::Contracted(c) => contracted_obj(c, cli.iteration)?,
        };
        if obj.as_os_str() == "-" {
            let mut out = std::io::stdout().lock();
            out.write_all(text.as_bytes()).map_err(|e| CliError::msg(format!("<stdout>: {e}")))?;
        } else {
            stage_cli::write_atomic(obj, text.as_bytes())?;
        }
        return Ok(());
    }
    print!("{}", summary(&frame, &input_name(path)));
    Ok(())
}

fn summary(frame: &Frame, shown: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{shown}: {} frame (format version {})",
        frame.kind().name(),
        rig_ir::FORMAT_VERSION
    );
    match frame {
        Frame::SourceMesh(m) => {
            let _ = writeln!(
                s,
                "  source mesh `{}` ({}): {} positions, {} triangles, {} normals, {} uvs",
                m.name,
                m.format,
                m.positions.len(),
                m.triangles.len(),
                m.normals.len(),
                m.uvs.len()
            );
        }
        Frame::MeshGraph(g) => graph_summary(&mut s, g),
        Frame::Contracted(c) => {
            graph_summary(&mut s, &c.graph);
            contracted_summary(&mut s, c);
        }
    }
    s
}

fn graph_summary(s: &mut String, g: &MeshGraph) {
    {
        {
            let _ = writeln!(
                s,
                "  source mesh `{}` ({}): {} positions, {} triangles, {} normals, {} uvs",
                g.source.name,
                g.source.format,
                g.source.positions.len(),
                g.source.triangles.len(),
                g.source.normals.len(),
                g.source.uvs.len()
            );
            let joining = g.edges.iter().filter(|e| e.kind == EdgeKind::Joining).count();
            let _ = writeln!(
                s,
                "  welded mesh: {} vertices, {} triangles; graph: {} edges ({} joining), {} removed as spurious",
                g.welded.positions.len(),
                g.welded.triangles.len(),
                g.edges.len(),
                joining,
                g.removed_edges.len()
            );
            let n = g.normalization;
            let _ = writeln!(
                s,
                "  normalisation: centre ({:.6}, {:.6}, {:.6}), scale {:.6e} (diagonal {:.6} in file units)",
                n.center[0],
                n.center[1],
                n.center[2],
                n.scale,
                1.0 / n.scale
            );
            s.push_str(&mesh_graph::report_text(&g.report));
        }
    }
}

fn contracted_summary(s: &mut String, c: &Contracted) {
    let p = c.params;
    let _ = writeln!(
        s,
        "  contraction: {} after {} iterations; W_L0 {:.4}, W_H0 {}, s_L {}, stop below {:e} of the initial {}",
        c.stop.describe(),
        c.iterations.len(),
        p.w_l0,
        p.w_h0,
        p.s_l,
        p.target_ratio,
        if p.by_volume { "volume" } else { "area" }
    );
    let _ = writeln!(
        s,
        "  {:>4} {:>9} {:>9} {:>10} {:>10} {:>10} {:>10} {:>8}",
        "iter", "W_L", "mean W_H", "volume", "area", "|LV| rms", "mean step", "uniform"
    );
    for it in &c.iterations {
        let vol = if p.by_volume { format!("{:.3e}", it.volume_ratio) } else { "-".to_string() };
        let _ = writeln!(
            s,
            "  {:>4} {:>9.2} {:>9.2} {:>10} {:>10.3e} {:>10.3e} {:>10.3e} {:>8}",
            it.iteration,
            it.w_l,
            it.mean_w_h,
            vol,
            it.area_ratio,
            it.laplacian_rms,
            it.mean_step,
            it.uniform_rows
        );
    }
    if !c.kept_iterations.is_empty() {
        let _ = writeln!(
            s,
            "  kept iterations: {} (export one with --obj PATH --iteration K)",
            c.kept_iterations.len()
        );
    }
}

fn contracted_obj(c: &Contracted, iteration: Option<usize>) -> Result<String, CliError> {
    let g = &c.graph;
    let pos: &[[f64; 3]] = match iteration {
        None => &c.positions,
        Some(0) => &g.welded.positions,
        Some(k) if k <= c.kept_iterations.len() => &c.kept_iterations[k - 1],
        Some(k) => {
            return Err(CliError::msg(if c.kept_iterations.is_empty() {
                format!("--iteration {k}: this frame kept no iterations (run contract with --keep-iterations)")
            } else {
                format!(
                    "--iteration {k}: this frame kept iterations 1 to {}",
                    c.kept_iterations.len()
                )
            }))
        }
    };
    let user: Vec<[f64; 3]> = pos.iter().map(|&p| g.normalization.to_user(p)).collect();
    Ok(obj_text(&user, &g.welded.triangles, &[]))
}

fn graph_obj(g: &MeshGraph) -> String {
    let user: Vec<[f64; 3]> =
        g.welded.positions.iter().map(|&p| g.normalization.to_user(p)).collect();
    let lines: Vec<[u32; 2]> =
        g.edges.iter().filter(|e| e.kind == EdgeKind::Joining).map(|e| [e.a, e.b]).collect();
    obj_text(&user, &g.welded.triangles, &lines)
}

fn obj_text(positions: &[[f64; 3]], triangles: &[[u32; 3]], lines: &[[u32; 2]]) -> String {
    let mut s = String::with_capacity(positions.len() * 40 + triangles.len() * 24);
    s.push_str("# written by rig-inspect\n");
    for p in positions {
        let _ = writeln!(s, "v {} {} {}", p[0], p[1], p[2]);
    }
    for t in triangles {
        let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    if !lines.is_empty() {
        s.push_str("g joining_edges\n");
        for l in lines {
            let _ = writeln!(s, "l {} {}", l[0] + 1, l[1] + 1);
        }
    }
    s
}
