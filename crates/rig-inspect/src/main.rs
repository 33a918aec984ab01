//! `rig-inspect`: shows what a meshrig frame holds.

use std::fmt::Write as _;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use rig_ir::{EdgeKind, Frame, MeshGraph};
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
    /// Write the frame's geometry as OBJ to PATH (`-` for stdout). For a mesh-graph: the
    /// welded mesh in the user's units, joining edges as `l` lines.
    #[arg(long, value_name = "PATH")]
    obj: Option<PathBuf>,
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
        };
        r.map_err(|e| CliError::msg(format!("<stdout>: {e}")))?;
        writeln!(w)
            .and_then(|()| w.flush())
            .map_err(|e| CliError::msg(format!("<stdout>: {e}")))?;
        return Ok(());
    }
    if let Some(obj) = &cli.obj {
        let text = match &frame {
            Frame::SourceMesh(m) => obj_text(&m.positions, &m.triangles, &[]),
            Frame::MeshGraph(g) => graph_obj(g),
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
        Frame::MeshGraph(g) => {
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
    s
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
