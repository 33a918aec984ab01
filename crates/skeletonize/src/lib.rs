//! Stage 3 of meshrig: from a contracted mesh to a joint tree.
//!
//! 1. (`phase1`) merge every edge of the contracted mesh shorter than `short_edge_ratio`
//!    × the median contracted edge length — its ends are the same control point;
//! 2. (`collapse`) half-edge collapses by shape + sampling cost until no face is left
//!    (Au et al. 2008 section 4); every node keeps the welded vertices collapsed into it.
//!    When `contract` ran on a proxy (large meshes), phases 1 and 2 run on the proxy and
//!    each proxy vertex carries the welded vertices clustered into it;
//! 3. (`embed`) embedding: each node moves to the centroid of its vertices' *original* positions
//!    (the fallback of Au et al.'s refinement); on a closed mesh a centroid outside the
//!    surface is replaced by the centroid of the contracted positions (inside);
//! 4. each node's region volume is estimated as Σ (vertex area × distance to the node) / 3;
//!    the largest is the root (`tree`);
//! 5. (`tree`) a maximum spanning tree over curve edges weighted by the smaller region cuts loops
//!    (genus > 0) at their least important edge; joints are numbered in BFS order from the
//!    root, and a child at its parent's position is merged into it (no zero-length bones).
//!
//! 6. (`simplify`, `nodes`) unless `keep_curve_skeleton`: a leaf closer to its parent than `spur_ratio` × the
//!    parent's region radius is merged into the parent, and a joint with one child whose
//!    two bones bend less than `chain_angle` is merged away (its vertices go to the nearer
//!    of its neighbours) — except where that would leave a bone longer than `max_bone` ×
//!    the limb's thickness, which keeps the joint farthest off it (a straight arm keeps an
//!    elbow); a joint that took over merged joints' vertices is placed again as in 3; then
//!    a leaf whose region ends in two or more separate tips gets a child per tip (module
//!    `tips`, `tip_persistence`).
//!
//! `--joints N` splits leaves at separate tips first, then merges the shortest bones (child into parent) down to N; above the curve
//! skeleton's size it splits the longest bones at their middle instead.
//!
//! 7. with `ring_embedding`, Au et al.'s refinement: a joint with two or more neighbours
//!    moves to the weighted centre of the boundary rings between its region and theirs
//!    (off by default: it scored worse against ground truth, see [`Options`]).

mod collapse;
mod embed;
mod naming;
mod nodes;
mod phase1;
mod simplify;
mod subdivide;
mod symmetry;
mod tips;
mod tree;

use std::sync::atomic::{AtomicU64, Ordering};

use rig_geom::{dist, Graph, InsideTester, Real, Vec3};
use rig_ir::{BodyKind, Contracted, Joint, Skeleton, SkeletonReport};

pub use naming::{KindChoice, Scheme};

use embed::Surface;
use nodes::Nodes;

/// How the root is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RootRule {
    /// At the body's centre: the tree's volume-weighted median, moved to the branching
    /// joint where the limbs that reach the ground meet (the hips) when there is one.
    Centre,
    /// The joint whose region has the largest volume (the paper's rule).
    Volume,
}

/// Options of the `skeletonize` stage; see `skeletonize --help`.
#[derive(Debug, Clone)]
pub struct Options {
    pub root: RootRule,
    /// The model's up axis (0 = x, 1 = y, 2 = z): where "the ground" is for the root.
    /// `None`: the axis the mesh file declares (glTF, COLLADA), else y.
    pub up_axis: Option<usize>,
    /// Make the skeleton mirror-symmetric when the mesh's mirror plane has a residual of at
    /// most this fraction of the diagonal (0: never). The posed horse_v1987 has 0.034;
    /// smpl_man 0.0012, decimated_knight 0.0027, the elephant and test_animation 0.0002.
    pub symmetry: Real,
    /// Give every limb a joint where it leaves the body (hip and shoulder sockets, the
    /// knuckles of fingers that leave a palm): see `subdivide::attach_limbs`.
    pub sockets: bool,
    /// Split a trunk bone (spine, neck, tail: on the mirror plane, or thick) longer than
    /// this × the skeleton's span (its longest leaf-to-leaf path) into equal parts; 0: never.
    pub spine_segment: Real,
    /// Edges shorter than this × the median contracted edge length are merged first.
    pub short_edge_ratio: Real,
    /// Weight of the shape (quadric) cost, w_a in Au et al.
    pub w_shape: Real,
    /// Weight of the sampling cost, w_b in Au et al. (their 0.1 let a flat band — the cat's
    /// joined front legs — collapse along its length; 0.3 keeps a chain into it and scored
    /// better against the dev rigs' ground truth: elephant CD-J2B 0.066 vs 0.079).
    pub w_sampling: Real,
    /// Keep every node of the curve skeleton (no chain merging, no spur pruning).
    pub keep_curve_skeleton: bool,
    /// Merge a joint with one child when its bones bend less than this (degrees).
    pub chain_angle: Real,
    /// Prune a leaf closer to its parent than this × the parent's region radius.
    pub spur_ratio: Real,
    /// In chain simplification, two kept joints further apart than this × the limb's
    /// thickness along that bone keep the merged joint farthest off the line between them
    /// (a straight limb keeps its elbow); 0: no limit.
    pub max_bone: Real,
    /// Move joints with two or more neighbours to the centre of their boundary rings (Au et
    /// al.'s embedding refinement); otherwise every joint stays at its region's centroid.
    /// Off by default: against the dev rigs' ground truth it moved joints away (CD-J2B
    /// 0.036 vs 0.027 on webxr_hand_left, 0.086 vs 0.079 on the elephant).
    pub ring_embedding: bool,
    /// Collapse the full contracted mesh even when `contract` ran on a proxy (slow on
    /// large meshes: koala_1600k 28 s instead of 1.1 s).
    pub full_collapse: bool,
    /// Split a leaf whose region holds tips that stand out this far: persistence of the
    /// geodesic distance from the root, relative to the region's thickness (see `tips`);
    /// 0 never splits. At 1 the corners of the elephant's flat ear split; at 2 only
    /// koala_100k's head (snout and ear) and the spot control cage's head do.
    pub tip_persistence: Real,
    /// Exactly this many joints: from the full curve skeleton, the shortest bone is merged
    /// (child into parent) until the count is reached (replaces chain/spur simplification).
    pub joints: Option<usize>,
    /// What kind of body to name the skeleton as (see the `naming` module); not with an
    /// exact `joints` count or `keep_curve_skeleton`.
    pub kind: KindChoice,
    /// How a biped's, quadruped's or hand's joints are named.
    pub scheme: Scheme,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            root: RootRule::Centre,
            up_axis: None,
            symmetry: 0.005,
            spine_segment: 0.06,
            sockets: true,
            short_edge_ratio: 0.25,
            w_shape: 1.0,
            w_sampling: 0.3,
            keep_curve_skeleton: false,
            chain_angle: 20.0,
            spur_ratio: 0.5,
            max_bone: 10.0,
            joints: None,
            tip_persistence: 2.0,
            ring_embedding: false,
            full_collapse: false,
            kind: KindChoice::Auto,
            scheme: Scheme::Mixamo,
        }
    }
}

/// Why a skeleton could not be made.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("--{name} {value}: {why}")]
    BadOption { name: &'static str, value: Real, why: &'static str },
    #[error("--joints {asked}: this mesh has {available} welded vertices, so 1 to {available} joints are possible")]
    JointCount { asked: usize, available: usize },
}

/// Runs stage 3.
/// The options' own checks (also run by [`run`]): binaries call it before reading input.
pub fn check_options(options: &Options) -> Result<(), Error> {
    for (name, value) in [
        ("short-edge-ratio", options.short_edge_ratio),
        ("w-shape", options.w_shape),
        ("w-sampling", options.w_sampling),
        ("tip-persistence", options.tip_persistence),
        ("max-bone", options.max_bone),
        ("symmetry", options.symmetry),
        ("spine-segment", options.spine_segment),
        ("chain-angle", options.chain_angle),
        ("spur-ratio", options.spur_ratio),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(Error::BadOption {
                name,
                value,
                why: "must be a finite number, 0 or more",
            });
        }
    }
    if options.joints == Some(0) {
        return Err(Error::BadOption { name: "joints", value: 0.0, why: "must be at least 1" });
    }
    Ok(())
}

pub fn run(contracted: Contracted, options: &Options) -> Result<Skeleton, Error> {
    run_with_progress(contracted, options, &mut |_, _| {})
}

/// Runs stage 3, telling `progress` how far the long phases are: (`"collapsing"`, the
/// fraction of the contracted mesh's faces collapsed).
///
/// A mesh contracted on a watertight proxy is skeletonized on the proxy as its surface
/// (embedding, volumes, inside tests, symmetry, names all from the proxy's closed solid);
/// each joint then represents the user's vertices whose nearest proxy vertex it holds.
pub fn run_with_progress(
    contracted: Contracted,
    options: &Options,
    progress: &mut dyn FnMut(&'static str, f64),
) -> Result<Skeleton, Error> {
    // A flat cut-out is flat in the user's mesh, not in its inflated proxy.
    let flat = facing(&contracted.graph.welded.positions, &contracted.graph.welded.triangles);
    let Some((px, pg)) =
        contracted.proxy.as_ref().and_then(|px| px.graph.as_deref().map(|pg| (px, pg)))
    else {
        return with_restarts(contracted, options, flat, progress);
    };
    let (n0, pn) = (contracted.graph.normalization, pg.normalization);
    let view = Contracted {
        graph: pg.clone(),
        positions: px.contracted.iter().map(|&p| pn.to_normalized(n0.to_user(p))).collect(),
        params: contracted.params,
        iterations: Vec::new(),
        stop: contracted.stop,
        kept_iterations: Vec::new(),
        proxy: None,
    };
    let on_proxy = with_restarts(view, options, flat, progress)?;
    let joint_of_vertex: Vec<u32> =
        px.vertex_of.iter().map(|&q| on_proxy.joint_of_vertex[q as usize]).collect();
    let mut joints = on_proxy.joints;
    for j in &mut joints {
        j.vertices.clear();
    }
    for (v, &j) in joint_of_vertex.iter().enumerate() {
        joints[j as usize].vertices.push(v as u32);
    }
    let mut report = on_proxy.report;
    let (joints, joint_of_vertex) = drop_empty_ends(joints, joint_of_vertex, &mut report);
    Ok(Skeleton { contracted, joints, joint_of_vertex, report })
}

/// How many more times the collapse is run, on contracted positions moved by
/// [`RESTART_MOVE`], when the skeleton fits no body.
const RESTARTS: u64 = 6;
/// How far the restarts move each contracted coordinate at most (normalised units).
const RESTART_MOVE: Real = 1e-5;

/// [`skeleton_of`], run again on slightly moved contracted positions when the skeleton
/// fits no body: which way the collapse of a medial sheet goes turns on moves of 1e-5
/// of the diagonal (the bundled cat's contracted positions moved so far lost a front
/// leg's chain for each of three seeds), so a lost limb is looked for among collapses
/// equally true to the contraction. The run that fits a biped or a quadruped best is
/// kept, upright ones first (the earliest among equals; with the true positions in its
/// frame); a run that fits a hand only when none fits a body.
fn with_restarts(
    contracted: Contracted,
    options: &Options,
    flat: Option<Vec3>,
    progress: &mut dyn FnMut(&'static str, f64),
) -> Result<Skeleton, Error> {
    let first = skeleton_of(contracted, options, flat, progress)?;
    let other = |s: &Skeleton| s.report.body.as_ref().is_some_and(|b| b.kind == BodyKind::Other);
    if !other(&first) || options.kind != KindChoice::Auto {
        return Ok(first);
    }
    // Standing as models are made: on the given up axis, +y or +z (as `naming` has it).
    let upright = |up: Vec3| {
        let axis = options
            .up_axis
            .unwrap_or_else(|| first.contracted.graph.source.up_axis.map_or(1, usize::from));
        up[axis] == 1.0 || up[1] == 1.0 || up[2] == 1.0
    };
    // The runs are independent: over the cores, each seed's run its own.
    let run = |seed: u64| -> Result<Option<(Real, Skeleton)>, Error> {
        let mut c = first.contracted.clone();
        for p in &mut c.positions {
            // Each move a hash of the point itself (SplitMix64 finaliser) rounded to 1e-9,
            // not of its index: renumbering the vertices, which moves the contraction by
            // rounding errors only, does not change the runs.
            let key = p.iter().fold(seed, |h, x| mix(h ^ (x * 1e9).round() as i64 as u64));
            for (k, x) in p.iter_mut().enumerate() {
                let u = (mix(key.wrapping_add(k as u64)) >> 11) as Real / (1u64 << 53) as Real;
                *x += (2.0 * u - 1.0) * RESTART_MOVE;
            }
        }
        let mut s = skeleton_of(c, options, flat, &mut |_, _| {})?;
        s.report.collapse_restarts = seed;
        // A body first: a restart looks for the limbs the first run lost. A body
        // standing upright ranks above any lying another way (which `naming` accepts
        // only at a fit of 0.95 or more): a human whose torso's sheet collapsed askew
        // may fit a quadruped on its belly fully, and a biped upright at 0.7. A hand
        // ranks below every body: kept only when no run fits one (hand_lowres sampled
        // 4× finer lost a finger's chain in its first collapse; four of its six
        // restarts fit its five fingers).
        let fit = s.report.body.as_ref().and_then(|b| match b.kind {
            BodyKind::Biped | BodyKind::Quadruped => {
                Some(b.confidence + if upright(b.up) { 1.0 } else { 0.0 })
            }
            BodyKind::Hand => Some(b.confidence - 1.0),
            _ => None,
        });
        Ok(fit.map(|f| (f, s)))
    };
    // A full fit standing upright cannot be beaten, and among equals the earliest seed
    // wins: once a seed has one, no later seed is run (the result is the same as running
    // them all, whatever the threads' timing; the armadillo's fourth run fits fully).
    let perfect = AtomicU64::new(u64::MAX);
    let run_unless_beaten = |seed: u64| -> Result<Option<(Real, Skeleton)>, Error> {
        if perfect.load(Ordering::Acquire) < seed {
            return Ok(None);
        }
        let r = run(seed)?;
        if r.as_ref().is_some_and(|(f, _)| *f >= 2.0) {
            perfect.fetch_min(seed, Ordering::AcqRel);
        }
        Ok(r)
    };
    let threads = std::thread::available_parallelism().map_or(1, |t| t.get()) as u64;
    let threads = threads.clamp(1, RESTARTS);
    let runs: Vec<Result<Option<(Real, Skeleton)>, Error>> = std::thread::scope(|scope| {
        let run = &run_unless_beaten;
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                scope.spawn(move || {
                    (1..=RESTARTS).filter(|s| s % threads == t).map(run).collect::<Vec<_>>()
                })
            })
            .collect();
        let mut all = Vec::new();
        for h in handles {
            all.extend(h.join().expect("a restart thread panicked"));
        }
        all
    });
    let mut best: Option<(Real, Skeleton)> = None;
    for r in runs {
        if let Some((f, s)) = r? {
            // The best fit; among equals, the earliest seed.
            let better = best.as_ref().is_none_or(|(g, b)| {
                f > *g || (f == *g && s.report.collapse_restarts < b.report.collapse_restarts)
            });
            if better {
                best = Some((f, s));
            }
        }
    }
    let Some((_, mut s)) = best else {
        let mut first = first;
        first.report.collapse_restarts = RESTARTS;
        return Ok(first);
    };
    s.contracted.positions = first.contracted.positions;
    Ok(s)
}

/// SplitMix64's finaliser.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A generic end joint holding fewer of the user's vertices than this drives next to
/// nothing.
const MIN_END_VERTICES: usize = 3;

/// Merges generic-named end joints (and the chains they leave bare) that hold fewer than
/// [`MIN_END_VERTICES`] of the user's vertices into their parents. On a watertight proxy
/// a joint's region is a part of the proxy's surface; where the user's mesh is coarse
/// (wuson: 2,110 vertices against its proxy's 11,800) a spur's region can hold none of
/// them — four spokes from wuson's hips and a chain under its belly held 0 or 1 each.
/// Named joints stay, with or without vertices (retargeting needs them); a generic end's
/// mirror image goes with it. Joints keep their order; mirror pairs with a dropped joint
/// go.
fn drop_empty_ends(
    mut joints: Vec<Joint>,
    mut joint_of_vertex: Vec<u32>,
    report: &mut SkeletonReport,
) -> (Vec<Joint>, Vec<u32>) {
    let n = joints.len();
    let mut children: Vec<usize> = rig_ir::children_of(&joints).iter().map(Vec::len).collect();
    let mut gone = vec![false; n];
    // Children come after their parents: one pass from the end merges whole bare chains.
    for k in (1..n).rev() {
        let generic = joints[k].name.starts_with("joint_");
        let Some(p) = joints[k].parent.map(|p| p as usize) else { continue };
        if !generic || children[k] > 0 || joints[k].vertices.len() >= MIN_END_VERTICES {
            continue;
        }
        gone[k] = true;
        children[p] -= 1;
        let vs = std::mem::take(&mut joints[k].vertices);
        joints[p].vertices.extend(vs);
    }
    // A mirror image goes with its twin when it is a generic end too: the skeleton stays
    // symmetric.
    for &[a, b] in &report.mirror_pairs {
        for (x, y) in [(a as usize, b as usize), (b as usize, a as usize)] {
            let end = children[y] == 0 && joints[y].name.starts_with("joint_");
            if let Some(p) = joints[y].parent.filter(|_| gone[x] && !gone[y] && end) {
                gone[y] = true;
                children[p as usize] -= 1;
                let vs = std::mem::take(&mut joints[y].vertices);
                joints[p as usize].vertices.extend(vs);
            }
        }
    }
    if !gone.contains(&true) {
        return (joints, joint_of_vertex);
    }
    let mut new_index = vec![u32::MAX; n];
    let mut kept = 0u32;
    for k in 0..n {
        if !gone[k] {
            new_index[k] = kept;
            kept += 1;
        }
    }
    // A dropped joint's vertices belong to its nearest kept ancestor (the root stays).
    let owner = |mut k: usize| {
        while gone[k] {
            k = joints[k].parent.map_or(0, |p| p as usize);
        }
        k
    };
    for j in &mut joint_of_vertex {
        *j = new_index[owner(*j as usize)];
    }
    report.empty_ends_merged = gone.iter().filter(|&&g| g).count() as u64;
    report.mirror_pairs.retain(|pair| pair.iter().all(|&k| !gone[k as usize]));
    for pair in &mut report.mirror_pairs {
        *pair = pair.map(|k| new_index[k as usize]);
    }
    let joints = joints
        .into_iter()
        .zip(&gone)
        .filter(|(_, &g)| !g)
        .map(|(mut j, _)| {
            j.parent = j.parent.map(|p| new_index[p as usize]);
            j.vertices.sort_unstable();
            j
        })
        .collect();
    (joints, joint_of_vertex)
}

/// `flat`: the way the user's mesh faces when it is a flat cut-out ([`facing`]).
fn skeleton_of(
    contracted: Contracted,
    options: &Options,
    flat: Option<Vec3>,
    progress: &mut dyn FnMut(&'static str, f64),
) -> Result<Skeleton, Error> {
    let up_axis = options
        .up_axis
        .unwrap_or_else(|| contracted.graph.source.up_axis.map_or(1, usize::from))
        .min(2);
    check_options(options)?;
    let g = &contracted.graph;
    let (orig, cpos, tris) = (&g.welded.positions, &contracted.positions, &g.welded.triangles);
    let n = orig.len();
    if let Some(target) = options.joints.filter(|&t| t == 0 || t > n) {
        return Err(Error::JointCount { asked: target, available: n });
    }

    // 1. Short edges — on the contraction proxy when there is one (large meshes): its
    // nodes then carry the welded vertices clustered into them.
    let proxy = contracted.proxy.as_ref().filter(|_| !options.full_collapse);
    let (threshold, merges, pos, members, edges, faces) = match proxy {
        None => {
            let edges: Vec<[u32; 2]> = g.edges.iter().map(|e| [e.a, e.b]).collect();
            let p1 = phase1::phase1(cpos, &edges, tris, options.short_edge_ratio);
            let members = p1.members;
            (p1.threshold, p1.merges, p1.pos, members, p1.edges, p1.faces)
        }
        Some(px) => {
            let p1 =
                phase1::phase1(&px.contracted, &px.edges, &px.triangles, options.short_edge_ratio);
            let mut members = vec![Vec::new(); p1.members.len()];
            for (v, &q) in px.vertex_of.iter().enumerate() {
                members[p1.node_of[q as usize] as usize].push(v as u32);
            }
            (p1.threshold, p1.merges, p1.pos, members, p1.edges, p1.faces)
        }
    };

    // 2. Collapse to a curve.
    let curve = collapse::Complex::new(pos, members, &edges, &faces).run(
        options.w_shape,
        options.w_sampling,
        &mut |f| progress("collapsing", f),
    );
    let m = curve.members.len();

    // 3. Embedding on the original surface; 4. region volumes.
    let area = embed::vertex_areas(orig, tris);
    // Small separate pieces (eyes, teeth, a tuft's strands) give no joint of their own.
    let pieces = match g.report.repaired.components {
        1 => Vec::new(),
        _ => rig_geom::small_pieces(orig, tris),
    };
    let in_piece = rig_geom::in_pieces(n, &pieces);
    // Inside the body: a stray triangle, open, would flip the parity of the rays through it.
    let body_tris = (!pieces.is_empty()).then(|| rig_geom::body_triangles(tris, &in_piece));
    let inside = encloses(&contracted)
        .then(|| InsideTester::new(orig, body_tris.as_deref().unwrap_or(tris)));
    let surface = Surface { orig, cpos, area: &area, inside: inside.as_ref(), in_piece: &in_piece };
    let (centre, moved): (Vec<Vec3>, Vec<bool>) =
        curve.members.iter().map(|ms| surface.place(ms)).unzip();
    let volume: Vec<Real> =
        curve.members.iter().zip(&centre).map(|(ms, &c)| surface.volume(ms, c)).collect();
    let heaviest = tree::root_by_volume(&volume);

    // 5. Tree: maximum spanning tree by importance, BFS order from the root.
    let tree = tree::spanning_tree(&curve.edges, &curve.members);
    let loops_cut = tree
        .cut
        .iter()
        .map(|&[a, b]| {
            [
                g.normalization.to_user(centre[a as usize]),
                g.normalization.to_user(centre[b as usize]),
            ]
        })
        .collect();
    let scale = 1.0 / g.normalization.scale;
    let (order, parent) = tree::rooted(&tree.adj, heaviest);
    let removed = vec![false; m];
    let mut nodes = Nodes { members: curve.members, parent, removed, centre, volume, moved, order };

    let absorbed = if pieces.is_empty() { 0 } else { nodes::absorb_pieces(&mut nodes, &in_piece) };

    // The root: at the body's centre (where the legs meet), or the paper's largest region.
    let root = match options.root {
        RootRule::Volume => heaviest,
        RootRule::Centre => {
            let adj = tree::adjacency(&nodes.parent, &nodes.removed);
            let up = up_axis;
            let low: Vec<Real> = nodes
                .members
                .iter()
                .map(|ms| ms.iter().map(|&v| orig[v as usize][up]).fold(Real::INFINITY, Real::min))
                .collect();
            let (lo, hi) = orig.iter().fold((Real::INFINITY, Real::NEG_INFINITY), |(l, h), p| {
                (l.min(p[up]), h.max(p[up]))
            });
            tree::centre_root(
                &adj,
                heaviest,
                &nodes.centre,
                &nodes.volume,
                &low,
                lo + 0.1 * (hi - lo),
            )
        }
    };
    if root != heaviest || absorbed > 0 {
        let adj = tree::adjacency(&nodes.parent, &nodes.removed);
        let (order, parent) = tree::rooted(&adj, root);
        nodes.order = order;
        nodes.parent = parent;
    }

    // 6. Simplify: the tree as parent links over nodes; merged nodes hand their members on.
    // Leaves holding separate tips are split first when an exact count is asked for (the
    // count then merges the shortest bones), after chain merging and spur pruning otherwise.
    // A node that took over merged nodes' vertices moves to the centre of its new region.
    let mut merged_nodes = 0u64;
    let mut tips_split = 0;
    if options.joints.is_none() && !options.keep_curve_skeleton {
        let before = nodes.sizes();
        merged_nodes =
            simplify::simplify(&mut nodes, &surface, options, contracted.proxy.is_some());
        nodes.replace_grown(&surface, &before);
    }
    if options.tip_persistence > 0.0 && (options.joints.is_some() || !options.keep_curve_skeleton) {
        let graph = Graph::new(orig, g.edges.iter().map(|e| [e.a, e.b]));
        tips_split =
            nodes::split_tips(&mut nodes, &surface, &graph, root as u32, options.tip_persistence);
    }
    if let Some(target) = options.joints {
        let alive = nodes.members.len();
        let before = nodes.sizes();
        merged_nodes = simplify::merge_to_count(&mut nodes, target.min(alive));
        nodes.replace_grown(&surface, &before);
    }
    let moved_inside =
        (0..nodes.members.len()).filter(|&a| !nodes.removed[a] && nodes.moved[a]).count() as u64;
    let Nodes { members, parent: parent_node, removed, centre, volume, order, .. } = nodes;
    let order: Vec<u32> = order.into_iter().filter(|&a| !removed[a as usize]).collect();

    // Joints in BFS order; a node at its parent's position joins the parent.
    let eps = 1e-9;
    let mut joint_of_node = vec![u32::MAX; members.len()];
    let mut joints: Vec<Joint> = Vec::new();
    let mut vols: Vec<Real> = Vec::new();
    for &a in &order {
        let au = a as usize;
        let p = parent_node[au];
        if p != u32::MAX {
            let pj = joint_of_node[p as usize];
            if options.joints.is_none() && dist(centre[au], centre[p as usize]) < eps {
                joint_of_node[au] = pj;
                joints[pj as usize].vertices.extend(&members[au]);
                vols[pj as usize] += volume[au];
                continue;
            }
        }
        joint_of_node[au] = joints.len() as u32;
        joints.push(Joint {
            name: String::new(),
            position: g.normalization.to_user(centre[au]),
            parent: (p != u32::MAX).then(|| joint_of_node[p as usize]),
            vertices: members[au].clone(),
            volume: 0.0,
        });
        vols.push(volume[au]);
    }
    if let Some(target) = options.joints {
        if target > joints.len() {
            let user: Vec<Vec3> = orig.iter().map(|&p| g.normalization.to_user(p)).collect();
            (joints, vols) = simplify::split_to_count(joints, vols, &user, target);
        }
    }
    // The root, where limbs meet, goes to the middle of the junction (see `deepest`; an
    // open surface has no inside to be deep in).
    if options.root == RootRule::Centre && joints.len() > 1 && surface.inside.is_some() {
        // Depth to within the spacing of at most 20k surface vertices is enough to choose.
        let step = n.div_ceil(20_000).max(1);
        let tree = rig_geom::KdTree::with_subset(orig, (0..n as u32).step_by(step).collect());
        let ends: Vec<Vec3> = joints
            .iter()
            .filter(|j| j.parent == Some(0))
            .map(|j| g.normalization.to_normalized(j.position))
            .collect();
        let from = g.normalization.to_normalized(joints[0].position);
        if let Some(p) = surface.deepest(&joints[0].vertices, from, &ends, &tree) {
            joints[0].position = g.normalization.to_user(p);
        }
    }
    for (joint, v) in joints.iter_mut().zip(&vols) {
        joint.volume = v * scale * scale * scale;
    }
    // Limbs get a joint where they leave the body (hips, shoulders).
    let mut sockets = 0;
    if options.sockets
        && options.joints.is_none()
        && !options.keep_curve_skeleton
        && surface.inside.is_some()
    {
        let step = n.div_ceil(20_000).max(1);
        let tree = rig_geom::KdTree::with_subset(orig, (0..n as u32).step_by(step).collect());
        let depth = |q: Vec3| tree.nearest(q).map_or(0.0, |x| x.1.sqrt());
        // The centre of the limb's cross-section: its surface ring's centroid (inside).
        let medial = |vs: &[u32]| (!vs.is_empty()).then(|| surface.place(vs).0);
        let place = |vs: &[u32]| surface.place(vs).0;
        let everywhere = |_: Vec3| true;
        let body = subdivide::Body {
            orig,
            norm: g.normalization,
            up: up_axis,
            place: &place,
            inside: &everywhere,
        };
        (joints, _, sockets) = subdivide::attach_limbs(joints, &body, &depth, &medial);
    }
    // A mirror-symmetric body gets a mirror-symmetric skeleton (not with an exact count).
    // On a large mesh contracted through a proxy, the proxy's shape is searched for the
    // plane: the same body, a fraction of the vertices.
    let plane = (options.symmetry > 0.0 && options.joints.is_none())
        .then(|| match &contracted.proxy {
            Some(px) => rig_geom::mirror_plane(&px.rest, &px.triangles),
            None => rig_geom::mirror_plane(orig, tris),
        })
        .flatten();
    let mut mirror_pairs = Vec::new();
    let mut central = None;
    let used = plane.filter(|p| p.residual <= options.symmetry);
    if let Some(p) = used {
        let units = proxy.map(|px| px.vertex_of.as_slice());
        let sym = symmetry::symmetrize(joints, orig, g.normalization, &p, inside.as_ref(), units);
        joints = sym.joints;
        mirror_pairs = sym.pairs;
        // Central means trunk only where the plane has limbs on both sides (a flat figure
        // lying in its own mirror plane has every joint central).
        central = (!mirror_pairs.is_empty()).then_some(sym.central);
    }
    // Long trunk bones (spine, neck, tail) get joints.
    let mut subdivided = 0;
    if options.joints.is_none() && !options.keep_curve_skeleton {
        let index;
        let place = |vs: &[u32]| surface.place(vs).0;
        let is_in = |q: Vec3| surface.inside.is_none_or(|t| t.contains(q));
        let body = subdivide::Body {
            orig,
            norm: g.normalization,
            up: up_axis,
            place: &place,
            inside: &is_in,
        };
        (joints, index, subdivided) = subdivide::subdivide(
            joints,
            central.as_deref().zip(used.as_ref()),
            &body,
            options.spine_segment,
        );
        for pair in &mut mirror_pairs {
            *pair = pair.map(|k| index[k as usize]);
        }
    }
    // A small piece belongs to the joint of the body vertex nearest its centre (where it
    // attaches), so that no joint stands for pieces alone.
    if !pieces.is_empty() {
        let body: Vec<u32> = (0..n as u32).filter(|&v| !in_piece[v as usize]).collect();
        let tree = rig_geom::KdTree::with_subset(orig, body);
        let mut joint_of = vec![0u32; n];
        for (j, joint) in joints.iter().enumerate() {
            for &v in &joint.vertices {
                joint_of[v as usize] = j as u32;
            }
        }
        for joint in joints.iter_mut() {
            joint.vertices.retain(|&v| !in_piece[v as usize]);
        }
        for piece in &pieces {
            let c = embed::centroid(piece.iter().map(|&v| orig[v as usize]));
            let v = tree.nearest(c).map_or(piece[0], |x| x.0);
            joints[joint_of[v as usize] as usize].vertices.extend(piece);
        }
    }
    let sides = match plane.filter(|_| !mirror_pairs.is_empty()) {
        Some(p) => symmetry::side_names(&joints, &mirror_pairs, &p, g.normalization, up_axis),
        None => vec![""; joints.len()],
    };
    let base: Vec<usize> = {
        let mut b: Vec<usize> = (0..joints.len()).collect();
        for &[x, y] in &mirror_pairs {
            let m = x.min(y) as usize;
            b[x as usize] = m;
            b[y as usize] = m;
        }
        b
    };
    for (j, joint) in joints.iter_mut().enumerate() {
        joint.name = match j {
            0 => "root".to_string(),
            _ => format!("joint_{}{}", base[j], sides[j]),
        };
    }
    // Bipeds and quadrupeds get names that retargeting tools know, rooted at the hips; a hand
    // on its own, rooted at its wrist.
    let mut body = None;
    if options.joints.is_none() && !options.keep_curve_skeleton {
        let given = options.up_axis.is_some() || g.source.up_axis.is_some();
        // How thick the body is at each vertex (a quadruped's head is its thicker end).
        let radius: Vec<Real> = orig.iter().zip(cpos.iter()).map(|(&p, &q)| dist(p, q)).collect();
        let named = naming::name_skeleton(
            joints,
            naming::BodyMesh { orig, radius: &radius, flat, norm: g.normalization, tris },
            (up_axis, given),
            used.as_ref(),
            options.kind,
            options.scheme,
        );
        joints = match named {
            Ok(named) => {
                if !named.report.scheme.is_empty() {
                    let keep = |[a, b]: [u32; 2]| {
                        let (a, b) = (named.new_index[a as usize], named.new_index[b as usize]);
                        let generic = |k: u32| named.joints[k as usize].name.starts_with("joint_");
                        (a != u32::MAX && b != u32::MAX && generic(a) && generic(b))
                            .then_some([a, b])
                    };
                    // Named pairs are mirror images where the plane is the body's own.
                    let left = rig_geom::cross(named.report.up, named.report.forward);
                    let symmetric = !mirror_pairs.is_empty()
                        && used.is_some_and(|p| rig_geom::dot(p.normal, left).abs() > 0.9);
                    mirror_pairs = mirror_pairs.iter().filter_map(|&p| keep(p)).collect();
                    if symmetric {
                        mirror_pairs.extend(named.pairs);
                    }
                    mirror_pairs.sort_unstable();
                }
                body = Some(named.report);
                named.joints
            }
            Err(joints) => joints,
        };
    }
    let mut joint_of_vertex = vec![0u32; n];
    for (j, joint) in joints.iter_mut().enumerate() {
        joint.vertices.sort_unstable();
        for &v in &joint.vertices {
            joint_of_vertex[v as usize] = j as u32;
        }
    }
    if options.ring_embedding {
        embed::refine_embedding(&mut joints, &joint_of_vertex, &contracted, inside.as_ref());
    }
    let report = SkeletonReport {
        short_edge_threshold: threshold,
        short_edge_merges: merges,
        half_edge_collapses: curve.collapses,
        curve_nodes: m as u64,
        merged_nodes,
        moved_inside,
        tips_split,
        trunk_joints_added: subdivided,
        socket_joints_added: sockets,
        small_pieces: pieces
            .iter()
            .map(|piece| rig_ir::SmallPiece {
                vertices: piece.len() as u64,
                centre: g
                    .normalization
                    .to_user(embed::centroid(piece.iter().map(|&v| orig[v as usize]))),
            })
            .collect(),
        pieces_absorbed: absorbed,
        empty_ends_merged: 0,
        collapse_restarts: 0,
        mirror: plane.map(|p| rig_ir::MirrorReport {
            point: g.normalization.to_user(p.point),
            normal: p.normal,
            residual: p.residual,
            used: used.is_some(),
        }),
        mirror_pairs,
        loops_cut,
        body,
    };
    Ok(Skeleton { contracted, joints, joint_of_vertex, report })
}

/// The way a flat mesh faces: its triangles' area-weighted mean normal, when nearly all of
/// them face that way (90 % of their area, net) and the mesh is thinner along it than 1 %
/// of the diagonal (the alligator, a cut-out, every z = 0). `v` normalised.
fn facing(v: &[Vec3], tris: &[[u32; 3]]) -> Option<Vec3> {
    let (mut sum, mut area) = ([0.0; 3], 0.0);
    for t in tris {
        let [a, b, c] = t.map(|i| v[i as usize]);
        let n = rig_geom::cross(rig_geom::sub(b, a), rig_geom::sub(c, a));
        sum = rig_geom::add(sum, n);
        area += rig_geom::norm(n);
    }
    let len = rig_geom::norm(sum);
    if !(area > 0.0) || len < 0.9 * area {
        return None;
    }
    let n = rig_geom::scale(sum, 1.0 / len);
    let (lo, hi) = v.iter().fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), &p| {
        let d = rig_geom::dot(p, n);
        (lo.min(d), hi.max(d))
    });
    (hi - lo < 0.01).then_some(n)
}

/// Whether the mesh encloses a volume, so that "inside" means something
/// ([`rig_geom::encloses`]: closed, or open only at small holes — horse_v1987 after repair
/// lacks one triangle, smplx's mouth is a slit; hand_lowres's open wrist is far longer).
///
/// Contracted on a watertight proxy, the stop test measured the proxy's volume: then the
/// mesh's own boundary decides.
pub fn encloses(contracted: &Contracted) -> bool {
    let g = &contracted.graph;
    let watertight =
        contracted.proxy.as_ref().is_some_and(|p| p.kind == rig_ir::ProxyKind::Watertight);
    if contracted.params.by_volume && !watertight {
        return true;
    }
    if g.report.repaired.boundary_edges == 0 {
        return watertight;
    }
    rig_geom::encloses(&g.welded.positions, &g.welded.triangles)
}
