//! `gltf-write`: reads a rig frame, writes a skinned glTF 2.0 model (.glb or .gltf + .bin).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, ValueEnum};
use gltf_write::Options;
use rig_ir::Rig;
use stage_cli::{input_name, Axis, CliError, IoArgs, Log, WriterArgs};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Format {
    /// One binary file (JSON + buffer).
    Glb,
    /// JSON in FILE.gltf, its buffer beside it in FILE.bin.
    Gltf,
}

/// Stage 5 of meshrig, glTF flavour: write a rig frame (from `skinweights`) as a skinned
/// glTF 2.0 model that three.js, Blender, Godot, Bevy, Unity (glTFast), Unreal and
/// Assimp-based engines import: the original mesh (positions, normals, UVs; vertices split
/// only at seams), four joints and weights per vertex, the joint tree with inverse bind
/// matrices and, with --demo-animation, a short clip that bends every chain.
///
/// The file is y-up and in metres, as glTF requires: a mesh said to be z- or x-up
/// (--up-axis) is turned, one in other units (--unit-meter) is scaled.
///
/// Example: mesh-graph cat.obj | contract | skeletonize | skinweights | gltf-write -o cat.glb
#[derive(Debug, Parser)]
#[command(name = "gltf-write", version, disable_version_flag = true)]
struct Cli {
    #[command(flatten)]
    io: IoArgs,
    /// File format [default: gltf when -o ends in .gltf, else glb]. A .gltf's buffer is
    /// written beside it, with the same name ending in .bin.
    #[arg(long, value_enum, value_name = "FORMAT")]
    format: Option<Format>,
    #[command(flatten)]
    writer: WriterArgs,
    /// Print the version of gltf-write.
    #[arg(short = 'V', long = "tool-version", action = clap::ArgAction::Version)]
    tool_version: Option<bool>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if cli.format == Some(Format::Gltf) && cli.io.output.is_none() {
        eprintln!(
            "gltf-write: error: --format gltf writes two files (.gltf and .bin): give -o FILE.gltf"
        );
        return ExitCode::from(2);
    }
    stage_cli::run_main("gltf-write", || run(cli))
}

/// `FILE.gltf` → `FILE.bin` (any other name: the name plus `.bin`).
fn bin_path(gltf: &Path) -> PathBuf {
    match gltf.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("gltf") => gltf.with_extension("bin"),
        _ => {
            let mut s = gltf.as_os_str().to_owned();
            s.push(".bin");
            PathBuf::from(s)
        }
    }
}

fn run(cli: Cli) -> Result<(), CliError> {
    cli.writer.check()?;
    let log = Log::new("gltf-write", cli.io.quiet);
    let path = cli.io.input.as_deref();
    let shown = input_name(path);
    let out = cli.io.output.as_deref();
    let by_name = out
        .and_then(|o| o.extension())
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf"));
    let format = cli.format.unwrap_or(if by_name { Format::Gltf } else { Format::Glb });
    let rig: Rig = stage_cli::read_frame(path)?;
    let declared = Options::for_rig(&rig);
    let w = &cli.writer;
    let options = Options {
        demo: w.demo_animation.map(stage_cli::DemoClip::demo),
        demo_degrees: w.demo_degrees,
        up_axis: w.up_axis.map_or(declared.up_axis, Axis::up),
        unit_meter: w.unit_meter.unwrap_or(declared.unit_meter),
    };
    let doc = gltf_write::build(&rig, &options).map_err(|e| CliError::about(&shown, &e))?;
    let bytes = match (format, out) {
        (Format::Gltf, Some(out)) => {
            let bin = bin_path(out);
            let name = bin.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
            let text = doc
                .gltf(&gltf_write::uri_of_file_name(&name))
                .map_err(|e| CliError::about(&shown, &e))?;
            // The buffer first: a .gltf never names a .bin that is not there.
            stage_cli::write_atomic(&bin, doc.bin())?;
            stage_cli::write_atomic(out, &text)?;
            text.len() + doc.bin().len()
        }
        (_, out) => {
            let glb = doc.glb().map_err(|e| CliError::about(&shown, &e))?;
            stage_cli::write_output_with(
                out,
                "refusing to write a binary .glb to a terminal: use -o FILE.glb or a pipe",
                |w| w.write_all(&glb),
            )?;
            glb.len()
        }
    };
    let s = &doc.summary;
    if s.truncated_vertices > 0 {
        log.info(format_args!(
            "{} vertices had more than {} influences: kept the strongest {}, renormalised",
            s.truncated_vertices,
            gltf_write::MAX_INFLUENCES,
            gltf_write::MAX_INFLUENCES
        ));
    }
    if let Some((from, to)) = s.renamed.first() {
        log.info(format_args!(
            "{} joint names changed to be unique and printable (first: {from:?} -> {to:?})",
            s.renamed.len()
        ));
    }
    log.done(format_args!(
        "glTF {} from {shown}: {} positions -> {} vertices, {} triangles, {} joints{}{}, {bytes} bytes",
        if format == Format::Gltf { ".gltf + .bin" } else { ".glb" },
        s.positions,
        s.vertices,
        s.triangles,
        s.joints,
        if s.computed_normals { ", normals computed" } else { "" },
        if s.animated_joints > 0 {
            let clip = match options.demo {
                Some(rig_geom::clip::Demo::Walk) => "walk",
                _ => "demo",
            };
            format!(", {clip} animation of {} joints", s.animated_joints)
        } else {
            String::new()
        },
    ));
    Ok(())
}
