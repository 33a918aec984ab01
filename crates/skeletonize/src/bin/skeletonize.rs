//! `skeletonize`: reads a contracted frame, writes a skeleton frame.

use std::process::ExitCode;

use clap::{Parser, ValueEnum};
use rig_ir::Contracted;
use stage_cli::{input_name, Axis, CliError, IoArgs, Log};

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Root {
    /// The body's centre: the tree's volume-weighted median, moved to the joint where the
    /// limbs that reach the ground meet (the hips) when there is one.
    Centre,
    /// The joint whose region has the largest volume (the paper's rule).
    Volume,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Kind {
    /// Classify from the skeleton and the mesh (biped, quadruped, hand, other).
    Auto,
    /// Two legs, two arms, a head.
    Biped,
    /// Four legs, a head, a tail when present.
    Quadruped,
    /// Keep generic names (`root`, `joint_N`, `_L`/`_R` for mirrored pairs).
    None,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Names {
    /// Mixamo's humanoid names: Hips, Spine, Spine1, Spine2, Neck, Head, LeftArm,
    /// LeftForeArm, LeftHand, LeftHandIndex1, LeftUpLeg, LeftLeg, LeftFoot, LeftToeBase.
    Mixamo,
    /// Unity's HumanBodyBones: Hips, Spine, Chest, UpperChest, LeftUpperArm,
    /// LeftLowerArm, LeftIndexProximal, LeftUpperLeg, LeftLowerLeg, LeftToes.
    Unity,
    /// Blender/Rigify style: hips, spine, chest, neck, head, upper_arm.L, forearm.L,
    /// hand.L, f_index.01.L, thigh.L, shin.L, foot.L, toe.L.
    Blender,
}

/// Stage 3 of meshrig: collapse the contracted mesh to a curve skeleton (Au et al. 2008),
/// place each joint at the centre of the surface region it represents, build the joint
/// tree (loops are cut) and root it at the body's centre. Small separate pieces (eyes,
/// teeth, buckles) get no joints. Bipeds and quadrupeds are recognised and get names
/// that retargeting tools know (Mixamo by default), rooted at the hips. Reads a contracted frame (from `contract`), writes a
/// skeleton frame.
///
/// Example: mesh-graph cat.obj | contract | skeletonize | rig-inspect
#[derive(Debug, Parser)]
#[command(name = "skeletonize", version)]
struct Cli {
    #[command(flatten)]
    io: IoArgs,
    /// Where the root goes.
    #[arg(long, value_enum, default_value_t = Root::Centre)]
    root: Root,
    /// The model's up axis (where the ground is, for the root; which side is left)
    /// [default: the axis the mesh file declares (glTF, COLLADA), else y].
    #[arg(long, value_enum)]
    up_axis: Option<Axis>,
    /// Make the skeleton mirror-symmetric (paired limbs mirrored, named `_L`/`_R`) when the
    /// mesh's mirror plane has a residual of at most TOL × its diagonal.
    #[arg(long, value_name = "TOL", default_value_t = skeletonize::Options::default().symmetry)]
    symmetry: f64,
    /// Never make the skeleton symmetric (same as --symmetry 0).
    #[arg(long)]
    no_symmetry: bool,
    /// Split a trunk bone (spine, neck, tail, head) longer than RATIO × the skeleton's
    /// span into equal parts. 0: never.
    #[arg(long, value_name = "RATIO", default_value_t = skeletonize::Options::default().spine_segment)]
    spine_segment: f64,
    /// No joint where a limb leaves the body (by default, hips and shoulders get one when
    /// the limb's first bone starts deep in the body).
    #[arg(long)]
    no_sockets: bool,
    /// Merge contracted edges shorter than this × their median length first.
    #[arg(long, value_name = "RATIO", default_value_t = skeletonize::Options::default().short_edge_ratio)]
    short_edge_ratio: f64,
    /// Weight of the shape cost (Au et al.'s w_a).
    #[arg(long, value_name = "W", default_value_t = skeletonize::Options::default().w_shape)]
    w_shape: f64,
    /// Weight of the sampling cost (Au et al.'s w_b).
    #[arg(long, value_name = "W", default_value_t = skeletonize::Options::default().w_sampling)]
    w_sampling: f64,
    /// Keep every node of the curve skeleton (no chain merging or spur pruning).
    #[arg(long, conflicts_with = "joints")]
    keep_curve_skeleton: bool,
    /// Exactly N joints: shortest bones are merged away down to N; above the curve
    /// skeleton's size the longest bones are split at their middle.
    #[arg(long, value_name = "N")]
    joints: Option<usize>,
    /// Collapse the full contracted mesh even when `contract` ran on a proxy (large
    /// meshes; much slower, a little more detail).
    #[arg(long)]
    full_collapse: bool,
    /// Move each joint with two or more neighbours to the centre of the boundary rings
    /// between its region and theirs (Au et al.'s refinement; default: region centroids).
    #[arg(long)]
    ring_embedding: bool,
    /// Merge a joint with one child when its two bones bend less than this (degrees).
    #[arg(long, value_name = "DEG", default_value_t = skeletonize::Options::default().chain_angle)]
    chain_angle: f64,
    /// Prune a leaf closer to its parent than this × the parent's region radius.
    #[arg(long, value_name = "RATIO", default_value_t = skeletonize::Options::default().spur_ratio)]
    spur_ratio: f64,
    /// Where two kept chain joints end up further apart than this × the limb's thickness,
    /// keep the merged joint farthest off the line between them (a straight limb keeps
    /// its elbow). 0: no limit.
    #[arg(long, value_name = "RATIO", default_value_t = skeletonize::Options::default().max_bone)]
    max_bone: f64,
    /// Split a leaf whose region ends in separate tips (two extremities left on one
    /// chain): a tip counts when it stands out by this × the region's thickness in
    /// geodesic distance from the root, over at least a hemisphere's area. 0: never.
    #[arg(long, value_name = "RATIO", default_value_t = skeletonize::Options::default().tip_persistence)]
    tip_persistence: f64,
    /// What kind of body to name the skeleton as. Bipeds and quadrupeds are re-rooted at
    /// the hips and named (see --names); each named chain gets the joints its names need
    /// (joints merged along the chain or split off it). With `auto`, a hand on its own is
    /// recognised too, rooted at its wrist and named finger by finger.
    #[arg(long, value_enum, default_value_t = Kind::Auto)]
    skeleton_kind: Kind,
    /// How a biped's, quadruped's or hand's joints are named (sides by the body's own
    /// left: up × the way its toes point; a hand's by where its palm faces).
    #[arg(long, value_enum, default_value_t = Names::Mixamo)]
    names: Names,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    stage_cli::run_main("skeletonize", || run(cli))
}

fn run(cli: Cli) -> Result<(), CliError> {
    let log = Log::new("skeletonize", cli.io.quiet);
    let path = cli.io.input.as_deref();
    let shown = input_name(path);
    let options = skeletonize::Options {
        root: match cli.root {
            Root::Centre => skeletonize::RootRule::Centre,
            Root::Volume => skeletonize::RootRule::Volume,
        },
        up_axis: cli.up_axis.map(|a| a as usize),
        symmetry: if cli.no_symmetry { 0.0 } else { cli.symmetry },
        spine_segment: cli.spine_segment,
        sockets: !cli.no_sockets,
        short_edge_ratio: cli.short_edge_ratio,
        w_shape: cli.w_shape,
        w_sampling: cli.w_sampling,
        keep_curve_skeleton: cli.keep_curve_skeleton,
        chain_angle: cli.chain_angle,
        spur_ratio: cli.spur_ratio,
        max_bone: cli.max_bone,
        joints: cli.joints,
        ring_embedding: cli.ring_embedding,
        full_collapse: cli.full_collapse,
        tip_persistence: cli.tip_persistence,
        kind: match cli.skeleton_kind {
            Kind::Auto => skeletonize::KindChoice::Auto,
            Kind::Biped => skeletonize::KindChoice::Biped,
            Kind::Quadruped => skeletonize::KindChoice::Quadruped,
            Kind::None => skeletonize::KindChoice::None,
        },
        scheme: match cli.names {
            Names::Mixamo => skeletonize::Scheme::Mixamo,
            Names::Unity => skeletonize::Scheme::Unity,
            Names::Blender => skeletonize::Scheme::Blender,
        },
    };
    skeletonize::check_options(&options).map_err(|e| CliError::usage(&e))?;
    let contracted: Contracted = stage_cli::read_frame(path)?;
    let mut meter = log.meter("collapsing the contracted mesh");
    let s = skeletonize::run_with_progress(contracted, &options, &mut |_, f| meter.set(f))
        .map_err(|e| CliError::about(&shown, &e))?;
    drop(meter);
    let r = &s.report;
    log.info(format_args!(
        "{} short-edge merges, {} half-edge collapses, curve skeleton of {} nodes ({} merged away, {} moved inside the surface, {} added at separate tips), {} loop edges cut, {} joints added in the trunk, {} at limb sockets",
        r.short_edge_merges,
        r.half_edge_collapses,
        r.curve_nodes,
        r.merged_nodes,
        r.moved_inside,
        r.tips_split,
        r.loops_cut.len(),
        r.trunk_joints_added,
        r.socket_joints_added
    ));
    if let Some(m) = &r.mirror {
        log.info(format_args!(
            "mirror plane normal ({:.3}, {:.3}, {:.3}), residual {:.4} of the diagonal: {}",
            m.normal[0],
            m.normal[1],
            m.normal[2],
            m.residual,
            if m.used {
                format!(
                    "{} joint pairs mirrored, central joints on the plane",
                    r.mirror_pairs.len()
                )
            } else {
                "not symmetric enough, skeleton left as it is".to_string()
            }
        ));
    }
    if !r.small_pieces.is_empty() {
        log.info(format_args!(
            "{} small separate pieces ({} vertices) joined their nearest joint instead of getting their own ({} nodes)",
            r.small_pieces.len(),
            r.small_pieces.iter().map(|p| p.vertices).sum::<u64>(),
            r.pieces_absorbed
        ));
    }
    if r.empty_ends_merged > 0 {
        log.info(format_args!(
            "{} end joints of the watertight proxy's skeleton held fewer than 3 of the mesh's vertices: merged into their parents",
            r.empty_ends_merged
        ));
    }
    if r.collapse_restarts > 0 {
        let fits = r.body.as_ref().is_some_and(|b| b.kind != rig_ir::BodyKind::Other);
        log.info(format_args!(
            "the first collapse fitted no body; run again on contracted positions moved by up to 1e-5 of the diagonal: {}",
            if fits {
                format!("run {} fits", r.collapse_restarts + 1)
            } else {
                format!("{} more runs, none fits", r.collapse_restarts)
            }
        ));
    }
    if let Some(b) = &r.body {
        let axis = |v: [f64; 3]| format!("({:.2}, {:.2}, {:.2})", v[0], v[1], v[2]);
        log.info(format_args!(
            "body: {} (fit {:.2}){}",
            b.kind.name(),
            b.confidence,
            if b.scheme.is_empty() {
                String::new()
            } else {
                format!(
                    ", up {}, facing {}, {} names, {} joints merged and {} added along named chains{}{}",
                    axis(b.up),
                    axis(b.forward),
                    b.scheme,
                    b.merged,
                    b.added,
                    match b.split {
                        0 => String::new(),
                        n => format!(
                            ", {n} chain{} of two legs modelled touching split in two",
                            if n == 1 { "" } else { "s" }
                        ),
                    },
                    if b.hubs_split > 0 {
                        ", the trunk's one hub split into hips and chest"
                    } else {
                        ""
                    }
                )
            }
        ));
    }
    let size = stage_cli::write_frame(cli.io.output.as_deref(), &s)?;
    log.done(format_args!(
        "{} joints, {:.1} MiB frame",
        s.joints.len(),
        size as f64 / (1 << 20) as f64
    ));
    Ok(())
}
