//! `rig-inspect`: shows what a meshrig frame holds.

use std::fmt::Write as _;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use rig_ir::{Contracted, EdgeKind, Frame, MeshGraph, Skeleton};
use stage_cli::{input_name, CliError};

mod rig;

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
    /// mesh (or, with `--iteration`, a kept iteration); skeleton: joints and bones as lines;
    /// rig: the mesh with `v x y z r g b` vertex colours (the weights of `--joint` as a heat
    /// map, or every joint's colour blended by weight).
    #[arg(long, value_name = "PATH")]
    obj: Option<PathBuf>,
    /// With a rig frame and --obj or --png: show this joint's weights as a heat map (blue 0
    /// to red 1).
    #[arg(long, value_name = "NAME")]
    joint: Option<String>,
    /// With a rig frame and --png: draw it posed by linear blend skinning, every joint with
    /// a parent and a child bent by DEG degrees (default 30; negative: `--pose=-30`).
    #[arg(long, value_name = "DEG", num_args = 0..=1, default_missing_value = "30", requires = "png")]
    pose: Option<f64>,
    /// With `--obj` on a contracted frame written with `contract --keep-iterations`: export
    /// iteration K (1 = after the first step; 0 = the input mesh).
    #[arg(long, value_name = "K")]
    iteration: Option<usize>,
    /// Render the frame to a PNG: mesh-graph: the shaded welded mesh with joining edges
    /// (orange), removed spurious edges (magenta) and boundary edges (red); contracted: the
    /// original mesh translucent with the contracted mesh inside; skeleton: the mesh
    /// translucent, each joint's region in its own colour, bones (blue), joints (red), the
    /// root (green).
    #[arg(long, value_name = "PATH", conflicts_with_all = ["json", "obj"])]
    png: Option<PathBuf>,
    /// Camera for --png [front, side, top, iso; default: a 2×2 sheet of all four].
    #[arg(long, value_name = "VIEW", value_parser = parse_view, requires = "png")]
    view: Option<rig_render::View>,
    /// Image width and height in pixels for --png.
    #[arg(long, value_name = "PIXELS", default_value_t = 1024, value_parser = clap::value_parser!(u32).range(64..=8192), requires = "png")]
    size: u32,
    /// The model's up axis for --png, y or z (`--up` is the old spelling) [default: the
    /// axis the mesh file declared, else the one skeletonize found the body standing
    /// along, else y].
    #[arg(long = "up-axis", visible_alias = "up", value_name = "AXIS", value_parser = parse_up, requires = "png")]
    up: Option<rig_render::Up>,
    /// With --obj or --png on a frame contracted on a watertight proxy (`contract --proxy`):
    /// show the proxy as a mesh-graph frame is shown, instead of the user's mesh.
    #[arg(long)]
    proxy: bool,
}

fn parse_view(s: &str) -> Result<rig_render::View, String> {
    rig_render::View::parse(s).ok_or_else(|| format!("unknown view `{s}` (front, side, top, iso)"))
}

fn parse_up(s: &str) -> Result<rig_render::Up, String> {
    match s {
        "y" | "Y" => Ok(rig_render::Up::Y),
        "z" | "Z" => Ok(rig_render::Up::Z),
        _ => Err(format!("unknown up axis `{s}` (y, z)")),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    stage_cli::run_main("rig-inspect", || run(cli))
}

fn run(cli: Cli) -> Result<(), CliError> {
    let path = cli.input.as_deref();
    let bytes = stage_cli::read_input(path)?;
    let mut frame =
        rig_ir::decode_frame(&bytes).map_err(|e| CliError::about(&input_name(path), &e))?;
    drop(bytes);
    if cli.proxy {
        let contracted = match &frame {
            Frame::Contracted(c) => Some(&**c),
            Frame::Skeleton(k) => Some(&k.contracted),
            Frame::Rig(r) => Some(&r.skeleton.contracted),
            _ => None,
        };
        let Some(pg) = contracted.and_then(|c| c.proxy.as_ref()).and_then(|p| p.graph.clone())
        else {
            return Err(CliError::msg(format!(
                "{}: --proxy needs a frame contracted on a watertight proxy (contract --proxy watertight)",
                input_name(path)
            )));
        };
        frame = Frame::MeshGraph(Box::new(*pg));
    }
    if cli.json {
        let stdout = std::io::stdout();
        let mut w = std::io::BufWriter::new(stdout.lock());
        let r = match &frame {
            Frame::SourceMesh(m) => serde_json::to_writer(&mut w, m),
            Frame::MeshGraph(g) => serde_json::to_writer(&mut w, g),
            Frame::Contracted(c) => serde_json::to_writer(&mut w, c),
            Frame::Skeleton(k) => serde_json::to_writer(&mut w, k),
            Frame::Rig(r) => serde_json::to_writer(&mut w, r),
        };
        r.map_err(|e| CliError::msg(format!("<stdout>: {e}")))?;
        writeln!(w)
            .and_then(|()| w.flush())
            .map_err(|e| CliError::msg(format!("<stdout>: {e}")))?;
        return Ok(());
    }
    if cli.iteration.is_some() && cli.obj.is_none() && cli.png.is_none() {
        return Err(CliError::msg("--iteration goes with --obj or --png"));
    }
    if cli.iteration.is_some() && !matches!(frame, Frame::Contracted(_)) {
        return Err(CliError::msg(format!(
            "{}: --iteration needs a contracted frame, this is a {} frame",
            input_name(path),
            frame.kind().name()
        )));
    }
    let is_rig = matches!(frame, Frame::Rig(_));
    if (cli.joint.is_some() || cli.pose.is_some()) && !is_rig {
        return Err(CliError::msg(format!(
            "{}: --joint and --pose need a rig frame, this is a {} frame",
            input_name(path),
            frame.kind().name()
        )));
    }
    if let Some(deg) = cli.pose {
        if !deg.is_finite() || deg.abs() > 180.0 {
            return Err(CliError::msg(format!(
                "--pose {deg}: give an angle from -180 to 180 degrees"
            )));
        }
    }
    if let Some(png) = &cli.png {
        let bytes = render_png(&frame, &cli)?;
        return stage_cli::write_atomic(png, &bytes);
    }
    if let Some(obj) = &cli.obj {
        let text = match &frame {
            Frame::SourceMesh(m) => obj_text(&m.positions, &m.triangles, &[]),
            Frame::MeshGraph(g) => graph_obj(g),
            Frame::Contracted(c) => contracted_obj(c, cli.iteration)?,
            Frame::Skeleton(k) => skeleton_obj(k),
            Frame::Rig(r) => {
                let joint = cli.joint.as_deref().map(|n| rig::joint_index(r, n)).transpose()?;
                rig::colored_obj(r, joint)
            }
        };
        if obj.as_os_str() == "-" {
            let mut out = std::io::stdout().lock();
            out.write_all(text.as_bytes()).map_err(|e| CliError::msg(format!("<stdout>: {e}")))?;
        } else {
            stage_cli::write_atomic(obj, text.as_bytes())?;
        }
        return Ok(());
    }
    let text = summary(&frame, &input_name(path));
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        // `rig-inspect f | head`: the reader left; that is not an error.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r.map_err(|e| CliError::msg(format!("<stdout>: {e}"))),
    }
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
        Frame::Skeleton(k) => {
            graph_summary(&mut s, &k.contracted.graph);
            contracted_summary(&mut s, &k.contracted);
            skeleton_summary(&mut s, k);
        }
        Frame::Rig(r) => {
            let k = &r.skeleton;
            graph_summary(&mut s, &k.contracted.graph);
            contracted_summary(&mut s, &k.contracted);
            skeleton_summary(&mut s, k);
            rig::summary(&mut s, r);
        }
    }
    s
}

fn skeleton_summary(s: &mut String, k: &Skeleton) {
    let r = &k.report;
    let _ = writeln!(
        s,
        "  skeleton: {} joints from a curve skeleton of {} nodes ({} short-edge merges below {:.2e}, {} half-edge collapses, {} moved inside the surface, {} added at separate tips), {} loop edges cut",
        k.joints.len(),
        r.curve_nodes,
        r.short_edge_merges,
        r.short_edge_threshold,
        r.half_edge_collapses,
        r.moved_inside,
        r.tips_split,
        r.loops_cut.len()
    );
    if let Some(b) = &r.body {
        let _ = writeln!(
            s,
            "  body: {} (fit {:.2}), up ({:.2}, {:.2}, {:.2}), facing ({:.2}, {:.2}, {:.2}), names: {}",
            b.kind.name(),
            b.confidence,
            b.up[0],
            b.up[1],
            b.up[2],
            b.forward[0],
            b.forward[1],
            b.forward[2],
            if b.scheme.is_empty() { "generic" } else { &b.scheme }
        );
    }
    for cut in &r.loops_cut {
        let _ = writeln!(
            s,
            "    loop cut between ({:.4}, {:.4}, {:.4}) and ({:.4}, {:.4}, {:.4})",
            cut[0][0], cut[0][1], cut[0][2], cut[1][0], cut[1][1], cut[1][2]
        );
    }
    let children = rig_ir::children_of(&k.joints);
    // Depth-first, indented by depth.
    let mut stack = vec![(0usize, 0usize)];
    while let Some((j, depth)) = stack.pop() {
        let joint = &k.joints[j];
        let p = joint.position;
        let _ = writeln!(
            s,
            "  {:indent$}{} ({:.4}, {:.4}, {:.4}) {} vertices, volume {:.3e}",
            "",
            joint.name,
            p[0],
            p[1],
            p[2],
            joint.vertices.len(),
            joint.volume,
            indent = 2 * depth
        );
        for &c in children[j].iter().rev() {
            stack.push((c, depth + 1));
        }
    }
}

/// Joint positions in the normalised frame the renderer draws in.
fn joint_points(joints: &[rig_ir::Joint], n: rig_ir::Normalization) -> Vec<[f64; 3]> {
    joints.iter().map(|j| n.to_normalized(j.position)).collect()
}

/// One `[parent, child]` segment per bone.
fn bone_segments(joints: &[rig_ir::Joint]) -> Vec<[u32; 2]> {
    joints.iter().enumerate().filter_map(|(i, j)| j.parent.map(|p| [p, i as u32])).collect()
}

/// Joints as vertices, bones as `l` lines (user units).
fn skeleton_obj(k: &Skeleton) -> String {
    let mut s =
        String::from("# skeleton written by rig-inspect: joints as vertices, bones as lines\n");
    for j in &k.joints {
        let _ = writeln!(s, "v {} {} {}", j.position[0], j.position[1], j.position[2]);
    }
    for [p, c] in bone_segments(&k.joints) {
        let _ = writeln!(s, "l {} {}", p + 1, c + 1);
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
        "  contraction: {} after {} iterations; W_L0 {:.4}, W_H0 {}, s_L {}, medial weight {}, stop below {:e} of the initial {} or at steps under {:e}",
        c.stop.describe(),
        c.iterations.len(),
        p.w_l0,
        p.w_h0,
        p.s_l,
        p.medial_weight,
        p.target_ratio,
        if p.by_volume { "volume" } else { "area" },
        p.min_step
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
    if let Some(px) = &c.proxy {
        let _ = writeln!(
            s,
            "  contracted on a {} proxy of {} vertices ({}{}), mapped back (statistics are the proxy's)",
            px.kind.describe(),
            px.rest.len(),
            px.reason,
            if px.cells > 0 { format!("; {} cells along the longest side", px.cells) } else { String::new() }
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

/// The positions of a contracted frame: the result, or kept iteration `k` (0 = input).
fn contracted_positions(c: &Contracted, iteration: Option<usize>) -> Result<&[[f64; 3]], CliError> {
    let g = &c.graph;
    Ok(match iteration {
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
    })
}

fn contracted_obj(c: &Contracted, iteration: Option<usize>) -> Result<String, CliError> {
    let g = &c.graph;
    let pos = contracted_positions(c, iteration)?;
    let user: Vec<[f64; 3]> = pos.iter().map(|&p| g.normalization.to_user(p)).collect();
    Ok(obj_text(&user, &g.welded.triangles, &[]))
}

/// Edges used by exactly one welded triangle.
fn boundary_edges(triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let mut e: Vec<[u32; 2]> = triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| [t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3])]))
        .collect();
    e.sort_unstable();
    let mut out = Vec::new();
    let mut i = 0;
    while i < e.len() {
        let mut j = i + 1;
        while j < e.len() && e[j] == e[i] {
            j += 1;
        }
        if j - i == 1 {
            out.push(e[i]);
        }
        i = j;
    }
    out
}

fn render_png(frame: &Frame, cli: &Cli) -> Result<Vec<u8>, CliError> {
    use rig_render::Layer;
    const MESH: [f32; 3] = [0.62, 0.72, 0.88];
    let g = match frame {
        Frame::MeshGraph(g) => &**g,
        Frame::Contracted(c) => &c.graph,
        Frame::Skeleton(k) => &k.contracted.graph,
        Frame::Rig(r) => &r.skeleton.contracted.graph,
        Frame::SourceMesh(_) => {
            return Err(CliError::msg(
                "--png: a source-mesh frame has nothing to render; run mesh-graph",
            ))
        }
    };
    let body_up = match frame {
        Frame::Skeleton(k) => k.report.body_up_axis(),
        Frame::Rig(r) => r.skeleton.report.body_up_axis(),
        _ => None,
    };
    let up = cli.up.unwrap_or(match g.source.up_axis.or(body_up) {
        Some(2) => rig_render::Up::Z,
        _ => rig_render::Up::Y,
    });
    let w = &g.welded;
    let mut bbox = rig_geom::Aabb::of_points(&w.positions);
    let line = (cli.size as f32 / 512.0).max(1.0);
    let joining: Vec<[u32; 2]> =
        g.edges.iter().filter(|e| e.kind == EdgeKind::Joining).map(|e| [e.a, e.b]).collect();
    let boundary = boundary_edges(&w.triangles);
    let graph_edges: Vec<[u32; 2]> = g.edges.iter().map(|e| [e.a, e.b]).collect();
    let contracted_pos;
    let joint_pos: Vec<[f64; 3]>;
    let bones: Vec<[u32; 2]>;
    let region_colors: Vec<[f32; 3]>;
    let posed_verts: Vec<[f64; 3]>;
    let layers: Vec<Layer<'_>> = match frame {
        Frame::Rig(r) => {
            let joint = cli.joint.as_deref().map(|n| rig::joint_index(r, n)).transpose()?;
            region_colors = rig::vertex_colors(r, joint);
            let toward = rig_render::camera_toward(cli.view.unwrap_or(rig_render::View::Front), up);
            // Posed: the skinned positions; otherwise the welded mesh itself (no copy).
            (posed_verts, joint_pos) = match cli.pose {
                Some(deg) => {
                    let (v, j) = rig::posed(r, deg, toward);
                    bbox = rig_geom::Aabb::of_points(&v);
                    (v, j)
                }
                None => (Vec::new(), joint_points(&r.skeleton.joints, g.normalization)),
            };
            let mesh_pos: &[[f64; 3]] =
                if cli.pose.is_some() { &posed_verts } else { &w.positions };
            bones = bone_segments(&r.skeleton.joints);
            vec![
                Layer::ColoredMesh {
                    positions: mesh_pos,
                    triangles: &w.triangles,
                    colors: &region_colors,
                    alpha: 1.0,
                },
                Layer::Lines {
                    positions: &joint_pos,
                    segments: &bones,
                    color: [0.1, 0.1, 0.1],
                    width: 1.5 * line,
                },
                Layer::Points {
                    positions: &joint_pos,
                    indices: None,
                    color: [0.1, 0.1, 0.1],
                    radius: 2.0 * line,
                },
            ]
        }
        Frame::Skeleton(k) => {
            joint_pos = joint_points(&k.joints, g.normalization);
            bones = bone_segments(&k.joints);
            region_colors =
                k.joint_of_vertex.iter().map(|&j| rig_render::palette(j as usize)).collect();
            vec![
                Layer::ColoredMesh {
                    positions: &w.positions,
                    triangles: &w.triangles,
                    colors: &region_colors,
                    alpha: 0.45,
                },
                Layer::Lines {
                    positions: &joint_pos,
                    segments: &bones,
                    color: [0.1, 0.25, 0.75],
                    width: 2.0 * line,
                },
                Layer::Points {
                    positions: &joint_pos,
                    indices: None,
                    color: [0.85, 0.2, 0.1],
                    radius: 2.5 * line,
                },
                Layer::Points {
                    positions: &joint_pos,
                    indices: Some(&[0]),
                    color: [0.1, 0.6, 0.1],
                    radius: 5.0 * line,
                },
            ]
        }
        Frame::Contracted(c) => {
            contracted_pos = contracted_positions(c, cli.iteration)?;
            // A contracted mesh is mostly degenerate (curves, sheets): its edges show it.
            vec![
                Layer::Mesh {
                    positions: &w.positions,
                    triangles: &w.triangles,
                    color: [0.5, 0.53, 0.58],
                    alpha: 0.3,
                },
                Layer::Mesh {
                    positions: contracted_pos,
                    triangles: &w.triangles,
                    color: [0.92, 0.36, 0.25],
                    alpha: 1.0,
                },
                Layer::Lines {
                    positions: contracted_pos,
                    segments: &graph_edges,
                    color: [0.75, 0.15, 0.1],
                    width: line,
                },
            ]
        }
        _ => vec![
            Layer::Mesh {
                positions: &w.positions,
                triangles: &w.triangles,
                color: MESH,
                alpha: 1.0,
            },
            Layer::Lines {
                positions: &w.positions,
                segments: &boundary,
                color: [0.85, 0.1, 0.1],
                width: line,
            },
            Layer::Lines {
                positions: &w.positions,
                segments: &g.removed_edges,
                color: [0.8, 0.1, 0.8],
                width: line,
            },
            Layer::Lines {
                positions: &w.positions,
                segments: &joining,
                color: [1.0, 0.55, 0.0],
                width: 2.0 * line,
            },
        ],
    };
    let img = match cli.view {
        Some(v) => rig_render::render(&layers, &bbox, v, up, cli.size, cli.size),
        None => rig_render::contact_sheet(&layers, &bbox, up, cli.size),
    };
    Ok(img.to_png())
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
