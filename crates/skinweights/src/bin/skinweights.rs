//! `skinweights`: reads a skeleton frame, writes a rig frame.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, ValueEnum};
use rig_ir::{DistanceTo, Frame, SkinMethod};
use stage_cli::{input_name, CliError, IoArgs, Log};

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Method {
    /// Inverse geodesic distance on the mesh graph (Madaras eqs. 3–4).
    Geodesic,
    /// Bone heat (Baran & Popović 2007; Blender's automatic weights).
    Heat,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Mode {
    /// To the joint's point (Madaras eq. 3).
    Joints,
    /// To the bone segments the joint drives (from it to its children).
    Bones,
}

/// Stage 4 of meshrig: skin weights, up to --max-influences joints per vertex, summing to
/// 1. Reads a skeleton frame (from `skeletonize`), writes a rig frame.
///
/// --method geodesic: inversely proportional to the geodesic distance on the mesh graph
/// (Madaras eqs. 3–4). --method heat: bone heat, the equilibrium of heat diffusing over the
/// surface from the bones visible from each vertex (Baran & Popović 2007). Small separate
/// pieces (eyes, teeth, buckles) are bound rigidly to their nearest bone.
///
/// With --skeleton FILE the joints come from a file instead (JSON with a "joints" list of
/// {name, parent, position}, COLLADA JOINT nodes, or a glTF skin), in the mesh's own
/// coordinates; the input may then also be a contracted or mesh-graph frame.
///
/// Example: mesh-graph cat.obj | contract | skeletonize | skinweights | collada-write -o cat.dae
#[derive(Debug, Parser)]
#[command(name = "skinweights", version)]
struct Cli {
    #[command(flatten)]
    io: IoArgs,
    /// How weights are computed.
    #[arg(long, value_enum, default_value_t = Method::Heat)]
    method: Method,
    /// At most N joints influence a vertex (1 to 16; engines expect 4).
    #[arg(long, value_name = "N", default_value_t = skinweights::Options::default().max_influences)]
    max_influences: u32,
    /// Weights fall off as distance^-P (1 = the paper; larger is more local).
    #[arg(long, value_name = "P", default_value_t = skinweights::Options::default().falloff)]
    falloff: f64,
    /// What the geodesic distance is measured to (--method geodesic).
    #[arg(long, value_enum, default_value_t = Mode::Bones)]
    distance_to: Mode,
    /// Bone heat's c in H = c / d² (--method heat): larger keeps weights nearer their
    /// bone, smaller blends them over a longer stretch.
    #[arg(long, value_name = "C", default_value_t = skinweights::Options::default().heat_strength)]
    heat_strength: f64,
    /// Weight small separate pieces like the rest of the mesh instead of binding each
    /// rigidly to its nearest bone.
    #[arg(long)]
    no_rigid_pieces: bool,
    /// Take the joints from this skeleton file (.json, .dae, .gltf, .glb).
    #[arg(long, value_name = "FILE")]
    skeleton: Option<PathBuf>,
    /// Normalise over the S nearest joints exactly as eq. (4) of the paper, with a jump
    /// where a joint leaves them (default: its share reaches 0 continuously there).
    #[arg(long)]
    hard_cutoff: bool,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N", default_value_t = 0)]
    threads: usize,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    stage_cli::run_main("skinweights", || run(cli))
}

/// What the progress meter shows.
const LABEL: &str = "skin weights (joints solved)";

fn run(cli: Cli) -> Result<(), CliError> {
    let log = Log::new("skinweights", cli.io.quiet);
    let path = cli.io.input.as_deref();
    let shown = input_name(path);
    let progress = std::sync::Arc::new(skinweights::Progress::default());
    let options = skinweights::Options {
        method: match cli.method {
            Method::Geodesic => SkinMethod::Geodesic,
            Method::Heat => SkinMethod::Heat,
        },
        heat_strength: cli.heat_strength,
        rigid_pieces: !cli.no_rigid_pieces,
        max_influences: cli.max_influences,
        falloff: cli.falloff,
        distance_to: match cli.distance_to {
            Mode::Joints => DistanceTo::Joints,
            Mode::Bones => DistanceTo::Bones,
        },
        smooth_cutoff: !cli.hard_cutoff,
        threads: cli.threads,
        progress: Some(progress.clone()),
    };
    skinweights::check_options(&options).map_err(|e| CliError::usage(&e))?;
    let rig = match &cli.skeleton {
        None => {
            let skeleton = stage_cli::read_frame(path)?;
            log.watch(LABEL, &progress, || skinweights::run(skeleton, &options))
                .map_err(|e| CliError::about(&shown, &e))?
        }
        Some(file) => {
            let file_shown = stage_cli::show_path(file);
            let joints = skinweights::skeleton_file::read(file)
                .map_err(|e| CliError::about(&file_shown, &e))?;
            let bytes = stage_cli::read_input(path)?;
            let frame = rig_ir::decode_frame(&bytes).map_err(|e| CliError::about(&shown, &e))?;
            let contracted = match frame {
                Frame::MeshGraph(g) => skinweights::uncontracted(*g),
                Frame::Contracted(c) => *c,
                Frame::Skeleton(s) => s.contracted,
                Frame::Rig(r) => r.skeleton.contracted,
                Frame::SourceMesh(_) => {
                    return Err(CliError::msg(format!(
                        "{shown}: expected a mesh-graph, contracted or skeleton frame, got a source-mesh frame"
                    )))
                }
            };
            log.info(format_args!("{} joints from {file_shown}", joints.len()));
            // A skeleton that does not fit the mesh may be either file's fault (a skeleton in
            // other units, or a damaged frame): name the skeleton file and the mesh.
            log.watch(LABEL, &progress, || {
                skinweights::with_skeleton_file(contracted, &joints, &file_shown, &options)
            })
            .map_err(|e| {
                if e.is_about_skeleton() {
                    CliError::msg(format!(
                        "{file_shown}: {} (against the mesh of {shown})",
                        stage_cli::chain(&e)
                    ))
                } else {
                    CliError::about(&shown, &e)
                }
            })?
        }
    };
    if let Some(h) = &rig.report.heat {
        log.info(format_args!(
            "bone heat on {} vertices{}: {} hidden from their nearest bone, {} components saw no bone, {} left cold, {} influences in second patches removed",
            h.vertices,
            if h.on_proxy { " (the contraction proxy)" } else { "" },
            h.hidden_vertices,
            h.components_without_visible_bone,
            h.unweighted_vertices,
            h.island_influences_removed
        ));
    }
    if rig.report.rigid_pieces > 0 {
        log.info(format_args!(
            "{} small separate pieces ({} vertices) bound rigidly to their nearest bone",
            rig.report.rigid_pieces, rig.report.rigid_vertices
        ));
    }
    let unweighted = rig.report.dominant_vertices.iter().filter(|&&c| c == 0).count();
    log.info(format_args!(
        "{} vertices, {} influences ({:.2} per vertex), {} of {} joints dominate no vertex",
        rig.offsets.len() - 1,
        rig.influences.len(),
        rig.influences.len() as f64 / (rig.offsets.len() - 1) as f64,
        unweighted,
        rig.skeleton.joints.len()
    ));
    let size = stage_cli::write_frame(cli.io.output.as_deref(), &rig)?;
    log.done(format_args!("{:.1} MiB frame", size as f64 / (1 << 20) as f64));
    Ok(())
}
