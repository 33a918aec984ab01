//! Stage 4 of meshrig: skin weights, by bone heat or by inverse geodesic distance.
//!
//! [`SkinMethod::Heat`] (the [`heat`] module) is Baran & Popović's bone heat: each joint's
//! weights are the equilibrium of heat diffusing over the surface from the bones it
//! drives, with one sparse factorisation for all joints. When `contract` ran on a proxy,
//! heat runs on that proxy and every welded vertex takes the weights of its four nearest
//! proxy vertices, by inverse distance.
//!
//! [`SkinMethod::Geodesic`] is the paper's method. Madaras eq. (3): the geodesic distance from welded vertex `i` to control point `C_k` is
//! `gd(i, k) = D[i, j] + |C_k − v_j|`, with `v_j` the vertex nearest to `C_k` among the
//! vertices `C_k` represents and `D` the shortest-path distance on the mesh graph E
//! (joining edges included, so separate parts get weights too). `D[·, j]` is one Dijkstra
//! per joint — never an n × n matrix — run on all cores; each keeps only every vertex's
//! `S` nearest joints, so memory is O(n·S) per thread.
//!
//! Eq. (4): `w(i, k) = gd(i, k)^-p / Σ_{k' ∈ S} gd(i, k')^-p` over the set `S` of the
//! `max_influences` nearest joints (`p` = `falloff`, 1 in the paper). Eq. (4) jumps where a
//! joint enters or leaves `S`; by default ([`Options::smooth_cutoff`]) the first left-out
//! joint's `gd^-p` is subtracted first, so weights reach zero continuously there (measured
//! better against every ground truth of the dev set; `--hard-cutoff` is eq. 4 exactly).
//!
//! [`DistanceTo::Bones`] measures the distance to the bone segments a joint drives (from
//! the joint to each child) instead of to its point: a multi-source Dijkstra seeded at the
//! vertices nearest to points sampled along those bones. A leaf drives no bone and is
//! measured to its point.
//!
//! A skeleton from a file ([`with_skeleton_file`]) has no vertex regions; there the
//! nearest vertex is the nearest one whose normal faces away from the point (the point is
//! behind the surface there), and each joint's region becomes the vertices it dominates.
//!
//! With either method, small separate pieces of the mesh (eyes, teeth, buckles; see
//! [`pieces`]) are bound rigidly to the bone nearest to them, one influence each.

pub mod heat;
pub mod islands;
pub mod pieces;
/// Skeleton files (JSON, COLLADA, glTF) are read by `mesh-io`; re-exported here.
pub use mesh_io::skeleton_file;

use rig_geom::{add, dist2, dot, scale, sub, Aabb, Graph, Heap, KdTree, Real, Vec3};
use rig_ir::{
    Contracted, DistanceTo, EdgeKind, HeatReport, Influence, Joint, Rig, Skeleton, SkeletonReport,
    SkinMethod, SkinParams, SkinReport, StopReason,
};

pub use heat::HeatError;
/// How far the weight solve is: joints (heat columns or geodesic sweeps) done of all.
pub use rig_ir::Progress;
pub use skeleton_file::{FileJoint, SkeletonFileError};

/// Options of the `skinweights` stage; see `skinweights --help`.
#[derive(Debug, Clone)]
pub struct Options {
    pub method: SkinMethod,
    /// At most this many joints per vertex (the `S` of eq. 4).
    pub max_influences: u32,
    /// Weights ∝ distance^-falloff.
    pub falloff: Real,
    pub distance_to: DistanceTo,
    /// Subtract the (S+1)-th strongest joint's share, so weights fall to zero
    /// continuously at the edge of a joint's influence (eq. 4 jumps there).
    pub smooth_cutoff: bool,
    /// Bone heat's `c` in `H_ii = c / d_i²`: larger keeps weights closer to the nearest
    /// bone, smaller blends them further (Baran & Popović use 1; 4 scored best against
    /// the dev rigs' ground truth).
    pub heat_strength: Real,
    /// Bind small separate pieces rigidly to their nearest bone.
    pub rigid_pieces: bool,
    /// Worker threads; 0 = all cores.
    pub threads: usize,
    /// Where the weight solve reports how far it is (joints done of all), for a caller
    /// watching from another thread.
    pub progress: Option<std::sync::Arc<Progress>>,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            method: SkinMethod::Heat,
            max_influences: 4,
            falloff: 1.0,
            distance_to: DistanceTo::Bones,
            smooth_cutoff: true,
            heat_strength: 4.0,
            rigid_pieces: true,
            threads: 0,
            progress: None,
        }
    }
}

/// The most influences a vertex may have (COLLADA allows more, engines do not).
pub const MAX_INFLUENCES: u32 = 16;

/// Samples along each bone in [`DistanceTo::Bones`] mode (both ends included).
const BONE_SAMPLES: usize = 17;

/// Geodesic distances are clamped below to this (normalised units) so a vertex on a seed
/// does not get an infinite weight.
const MIN_DISTANCE: Real = 1e-9;

/// How far (fraction of the mesh's diagonal) a file's joint may lie outside the mesh's
/// bounding box.
pub const FILE_JOINT_MARGIN: Real = 0.25;

/// Why weights could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("--max-influences {0}: must be 1 to {MAX_INFLUENCES}")]
    MaxInfluences(u32),
    #[error("--falloff {0}: must be a positive number")]
    Falloff(Real),
    #[error(
        "joint {name} at ({:.4}, {:.4}, {:.4}) is far outside the mesh (more than {FILE_JOINT_MARGIN} of its diagonal beyond the bounding box); is the skeleton in the mesh's coordinates?",
        position[0], position[1], position[2]
    )]
    JointOutside { name: String, position: Vec3 },
    #[error("--heat-strength {0}: must be a positive number")]
    HeatStrength(Real),
    #[error("vertex {0} cannot reach any weighted joint on the mesh graph")]
    Unreachable(usize),
    #[error("bone heat: {0}")]
    Heat(#[from] HeatError),
    #[error(
        "no bone of the skeleton lies inside the mesh; is the skeleton in the mesh's coordinates?"
    )]
    BonesOutside,
    #[error("the mesh has {0} triangles; skinning needs at least 4")]
    TooFewTriangles(usize),
}

impl Error {
    /// Whether the error is about the skeleton (so a skeleton file is to blame) rather than
    /// about the mesh or the options.
    pub fn is_about_skeleton(&self) -> bool {
        matches!(
            self,
            Error::JointOutside { .. } | Error::BonesOutside | Error::Heat(HeatError::NoSource)
        )
    }
}

/// The options' own checks (also run by the stage): binaries call it before reading input.
pub fn check_options(options: &Options) -> Result<(), Error> {
    if options.max_influences == 0 || options.max_influences > MAX_INFLUENCES {
        return Err(Error::MaxInfluences(options.max_influences));
    }
    if !(options.falloff.is_finite() && options.falloff > 0.0) {
        return Err(Error::Falloff(options.falloff));
    }
    if !(options.heat_strength.is_finite() && options.heat_strength > 0.0) {
        return Err(Error::HeatStrength(options.heat_strength));
    }
    Ok(())
}

/// Runs stage 4 on a skeleton from `skeletonize`.
pub fn run(skeleton: Skeleton, options: &Options) -> Result<Rig, Error> {
    check_options(options)?;
    let regions: Vec<&[u32]> = skeleton.joints.iter().map(|j| j.vertices.as_slice()).collect();
    let (offsets, influences, report) = compute(&skeleton, Some(&regions), options)?;
    Ok(Rig { skeleton, offsets, influences, params: params(options, None), report })
}

/// Runs stage 4 with the joints of a skeleton file on a contracted (or, with
/// [`uncontracted`], a mesh-graph) frame: each joint's region is then the set of vertices
/// it dominates.
pub fn with_skeleton_file(
    contracted: Contracted,
    joints: &[FileJoint],
    file: &str,
    options: &Options,
) -> Result<Rig, Error> {
    check_options(options)?;
    let norm = contracted.graph.normalization;
    let bbox = Aabb::of_points(&contracted.graph.welded.positions);
    let names = unique_names(joints.iter().map(|j| j.name.as_str()));
    let mut out = Vec::with_capacity(joints.len());
    for (j, name) in joints.iter().zip(names) {
        // NaN-safe: a joint whose distance is not a number is outside too.
        if !(bbox.dist2_to(norm.to_normalized(j.position)).sqrt() <= FILE_JOINT_MARGIN) {
            return Err(Error::JointOutside { name: j.name.clone(), position: j.position });
        }
        out.push(Joint {
            name,
            position: j.position,
            parent: j.parent.map(|p| p as u32),
            vertices: Vec::new(),
            volume: 0.0,
        });
    }
    let mut skeleton = Skeleton {
        contracted,
        joints: out,
        joint_of_vertex: Vec::new(),
        report: SkeletonReport::default(),
    };
    let (offsets, influences, report) = compute(&skeleton, None, options)?;
    let n = skeleton.contracted.graph.welded.positions.len();
    skeleton.joint_of_vertex = (0..n).map(|i| influences[offsets[i] as usize].joint).collect();
    for (i, &j) in skeleton.joint_of_vertex.iter().enumerate() {
        skeleton.joints[j as usize].vertices.push(i as u32);
    }
    Ok(Rig {
        skeleton,
        offsets,
        influences,
        params: params(options, Some(file.to_string())),
        report,
    })
}

/// A contracted frame that says contraction was not run (for a mesh-graph frame given
/// with a skeleton file): contracted positions = welded positions.
pub fn uncontracted(graph: rig_ir::MeshGraph) -> Contracted {
    Contracted {
        positions: graph.welded.positions.clone(),
        graph,
        params: rig_ir::ContractParams {
            w_l0: 0.0,
            w_h0: 0.0,
            s_l: 0.0,
            max_w_l: 0.0,
            max_w_h: 0.0,
            target_ratio: 0.0,
            max_iterations: 0,
            medial_weight: 0.0,
            min_step: 0.0,
            proxy_vertices: 0,
            by_volume: false,
        },
        iterations: Vec::new(),
        stop: StopReason::Skipped,
        kept_iterations: Vec::new(),
        proxy: None,
    }
}

fn params(options: &Options, skeleton_file: Option<String>) -> SkinParams {
    SkinParams {
        method: options.method,
        max_influences: options.max_influences,
        falloff: options.falloff,
        distance_to: options.distance_to,
        smooth_cutoff: options.smooth_cutoff,
        heat_strength: options.heat_strength,
        skeleton_file,
    }
}

/// `[A-Za-z_][A-Za-z0-9_]*`, unique (a numeric suffix is added to repeats).
pub fn unique_names<'a>(names: impl Iterator<Item = &'a str>) -> Vec<String> {
    let mut seen = std::collections::HashSet::new();
    let mut out = Vec::new();
    for (i, raw) in names.enumerate() {
        let mut s: String =
            raw.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
        if s.is_empty() {
            s = format!("joint_{i}");
        }
        if s.starts_with(|c: char| c.is_ascii_digit()) {
            s.insert(0, '_');
        }
        let mut name = s.clone();
        let mut k = 2;
        while !seen.insert(name.clone()) {
            name = format!("{s}_{k}");
            k += 1;
        }
        out.push(name);
    }
    out
}

/// Joint points (normalised) and each joint's children.
fn joint_points(skeleton: &Skeleton) -> (Vec<Vec3>, Vec<Vec<usize>>) {
    let norm = skeleton.contracted.graph.normalization;
    let centre: Vec<Vec3> =
        skeleton.joints.iter().map(|j| norm.to_normalized(j.position)).collect();
    (centre, rig_ir::children_of(&skeleton.joints))
}

/// The seed for a point with no region to search: the nearest vertex whose normal faces
/// away from it (the point is behind the surface there), else the nearest vertex. The
/// kd-tree and normals are built on first use: with our own skeleton every joint has a
/// region, and this is only a fallback for an empty one.
fn facing_lookup<'a>(
    positions: &'a [Vec3],
    triangles: &'a [[u32; 3]],
) -> impl Fn(Vec3) -> Option<(u32, Real)> + 'a {
    let lookup = std::cell::OnceCell::new();
    move |p: Vec3| {
        let (tree, normals) = lookup.get_or_init(|| {
            (KdTree::new(positions), rig_geom::vertex_normals(positions, triangles))
        });
        tree.nearest_filtered(p, |v| {
            let v = v as usize;
            dot(normals[v], sub(positions[v], p)) >= 0.0
        })
        .or_else(|| tree.nearest(p))
        .map(|(v, d2)| (v, d2.sqrt()))
    }
}

/// Seeds `(vertex, distance)` of one joint's multi-source Dijkstra.
fn seeds_of(
    k: usize,
    centre: &[Vec3],
    children: &[Vec<usize>],
    positions: &[Vec3],
    regions: Option<&[&[u32]]>,
    facing: &dyn Fn(Vec3) -> Option<(u32, Real)>,
    mode: DistanceTo,
) -> Vec<(u32, Real)> {
    // (sample point, the joints whose regions hold candidate vertices)
    let mut samples: Vec<(Vec3, [usize; 2])> = Vec::new();
    match mode {
        DistanceTo::Joints => samples.push((centre[k], [k, k])),
        DistanceTo::Bones => {
            for &c in &children[k] {
                for s in 0..BONE_SAMPLES {
                    let t = s as Real / (BONE_SAMPLES - 1) as Real;
                    let p = add(centre[k], scale(sub(centre[c], centre[k]), t));
                    samples.push((p, [k, c]));
                }
            }
            // A leaf drives no bone; it is measured to its point (for our own skeleton it
            // stands for a limb tip's region; for skeleton files this scored better on
            // the dev rigs than leaving end joints unweighted).
            if children[k].is_empty() {
                samples.push((centre[k], [k, k]));
            }
        }
    }
    let mut seeds: Vec<(u32, Real)> = Vec::with_capacity(samples.len());
    for (p, owners) in samples {
        let nearest = match regions {
            Some(regions) => {
                let mut best: Option<(u32, Real)> = None;
                for (o, &owner) in owners.iter().enumerate() {
                    if o == 1 && owner == owners[0] {
                        continue;
                    }
                    for &v in regions[owner] {
                        let d = dist2(p, positions[v as usize]);
                        if best.is_none_or(|(_, bd)| d < bd) {
                            best = Some((v, d));
                        }
                    }
                }
                best.map(|(v, d2)| (v, d2.sqrt())).or_else(|| facing(p))
            }
            None => facing(p),
        };
        if let Some(s) = nearest {
            seeds.push(s);
        }
    }
    seeds.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    seeds.dedup_by_key(|s| s.0);
    seeds
}

/// The per-vertex `S` nearest joints, sorted by (distance, joint). Bone heat keeps the
/// strongest joints in it with negated weights as distances.
pub(crate) struct Nearest {
    s: usize,
    d: Vec<Real>,
    j: Vec<u32>,
}

impl Nearest {
    pub(crate) fn new(n: usize, s: usize) -> Nearest {
        Nearest { s, d: vec![Real::INFINITY; n * s], j: vec![u32::MAX; n * s] }
    }

    pub(crate) fn insert(&mut self, i: usize, dd: Real, k: u32) {
        let (d, j) =
            (&mut self.d[i * self.s..(i + 1) * self.s], &mut self.j[i * self.s..(i + 1) * self.s]);
        let less = |a: (Real, u32), b: (Real, u32)| a.0 < b.0 || (a.0 == b.0 && a.1 < b.1);
        let last = self.s - 1;
        if !less((dd, k), (d[last], j[last])) {
            return;
        }
        let mut p = last;
        while p > 0 && less((dd, k), (d[p - 1], j[p - 1])) {
            d[p] = d[p - 1];
            j[p] = j[p - 1];
            p -= 1;
        }
        d[p] = dd;
        j[p] = k;
    }

    pub(crate) fn merge(&mut self, other: &Nearest) {
        for i in 0..self.d.len() / self.s {
            for q in 0..self.s {
                let (dd, k) = (other.d[i * self.s + q], other.j[i * self.s + q]);
                if dd.is_finite() {
                    self.insert(i, dd, k);
                }
            }
        }
    }
}

type Weights = (Vec<u32>, Vec<Influence>, SkinReport);

fn threads_for(options: &Options) -> usize {
    match options.threads {
        0 => std::thread::available_parallelism().map_or(1, |t| t.get()),
        t => t,
    }
}

fn compute(
    skeleton: &Skeleton,
    regions: Option<&[&[u32]]>,
    options: &Options,
) -> Result<Weights, Error> {
    let graph_frame = &skeleton.contracted.graph;
    let positions = &graph_frame.welded.positions;
    let n = positions.len();
    let triangles = graph_frame.welded.triangles.len();
    if triangles < 4 {
        return Err(Error::TooFewTriangles(triangles));
    }
    let (centre, children) = joint_points(skeleton);
    let bones = pieces::Bones::new(&centre, &children, positions);
    let s = options.max_influences as usize;
    // With a smooth cutoff the (S+1)-th strongest joint is needed too.
    let kept = s + usize::from(options.smooth_cutoff);
    let (near, mut heat_report) = match options.method {
        SkinMethod::Geodesic => (geodesic(skeleton, regions, options, kept)?, None),
        SkinMethod::Heat => {
            let (near, report) = heat_weights(skeleton, &bones, options, kept, regions.is_none())?;
            (near, Some(report))
        }
    };

    let mut report = SkinReport {
        max_nearest_distance: 0.0,
        dominant_vertices: vec![0; centre.len()],
        ..Default::default()
    };
    // Small separate pieces: one influence, the bone nearest to the piece.
    let mut rigid: Vec<u32> = vec![u32::MAX; n];
    if options.rigid_pieces {
        for piece in pieces::small_pieces(positions, &graph_frame.welded.triangles) {
            if let Some(owner) = pieces::owner_of(&piece, positions, &bones) {
                report.rigid_pieces += 1;
                report.rigid_vertices += piece.len() as u64;
                for v in piece {
                    rigid[v as usize] = owner;
                }
            }
        }
    }

    let mut offsets = Vec::with_capacity(n + 1);
    let mut influences = Vec::with_capacity(n * s);
    offsets.push(0u32);
    let mut w: Vec<(u32, Real)> = Vec::with_capacity(s);
    for i in 0..n {
        let (d, j) = (&near.d[i * kept..(i + 1) * kept], &near.j[i * kept..(i + 1) * kept]);
        w.clear();
        if rigid[i] != u32::MAX {
            w.push((rigid[i], 1.0));
        } else {
            match options.method {
                SkinMethod::Geodesic => {
                    if !d[0].is_finite() {
                        return Err(Error::Unreachable(i));
                    }
                    report.max_nearest_distance = report.max_nearest_distance.max(d[0]);
                    inverse_distance(d, j, s, options, &mut w);
                }
                SkinMethod::Heat => heat_shares(d, j, s, options.smooth_cutoff, &mut w),
            }
            if w.is_empty() {
                // Heat left this vertex cold (a far, hidden corner): its nearest bone.
                let b = bones.nearest(positions[i]).unwrap_or(0);
                w.push((bones.owner.get(b).copied().unwrap_or(0), 1.0));
                if let Some(r) = heat_report.as_mut() {
                    r.unweighted_vertices += 1;
                }
            }
        }
        let total: Real = w.iter().map(|x| x.1).sum();
        for &(joint, x) in &w {
            influences.push(Influence { joint, weight: x / total });
        }
        report.dominant_vertices[w[0].0 as usize] += 1;
        offsets.push(influences.len() as u32);
    }
    // Bone heat: one patch per joint and mesh part.
    if let Some(h) = heat_report.as_mut() {
        let (part, _) = rig_geom::components(n, &graph_frame.welded.triangles);
        // Normalising again can lift a small weight over the threshold, and that weight can
        // make a new patch: until no weight was lifted.
        for _ in 0..4 {
            let mesh_edges =
                graph_frame.edges.iter().filter(|e| e.kind == EdgeKind::Mesh).map(|e| [e.a, e.b]);
            let done = islands::remove_islands(&offsets, &mut influences, mesh_edges, &part);
            offsets = done.offsets;
            h.island_influences_removed += done.removed;
            if !done.lifted {
                break;
            }
        }
        report.dominant_vertices.iter_mut().for_each(|d| *d = 0);
        for i in 0..n {
            report.dominant_vertices[influences[offsets[i] as usize].joint as usize] += 1;
        }
    }
    report.heat = heat_report;
    Ok((offsets, influences, report))
}

/// Eq. (4) over the `s` nearest of a vertex's `(d, j)`, into `w` (strongest first).
fn inverse_distance(d: &[Real], j: &[u32], s: usize, options: &Options, w: &mut Vec<(u32, Real)>) {
    let d0 = d[0].max(MIN_DISTANCE);
    // (d0 / d)^p ≤ 1: no overflow when d0 → 0.
    let inv = |dq: Real| (d0 / dq.max(MIN_DISTANCE)).powf(options.falloff);
    // Smooth cutoff: subtract the first left-out joint's share, so a joint's weight
    // falls to 0 exactly where it leaves the S nearest (no seam in the skin).
    let floor = if options.smooth_cutoff && d[s].is_finite() { inv(d[s]) } else { 0.0 };
    for q in 0..s {
        if d[q].is_finite() {
            let x = inv(d[q]) - floor;
            if x > 1e-12 {
                w.push((j[q], x));
            }
        }
    }
    if w.is_empty() {
        // S + 1 joints at the same distance: the plain formula.
        w.extend((0..s).filter(|&q| d[q].is_finite()).map(|q| (j[q], inv(d[q]))));
    }
}

/// The `s` strongest heat weights of a vertex (stored negated in `d`), into `w`; with a
/// smooth cutoff the first left-out joint's weight is subtracted.
fn heat_shares(d: &[Real], j: &[u32], s: usize, smooth: bool, w: &mut Vec<(u32, Real)>) {
    let floor = if smooth && d[s].is_finite() { -d[s] } else { 0.0 };
    for q in 0..s {
        if d[q].is_finite() {
            let x = -d[q] - floor;
            if x > 1e-12 {
                w.push((j[q], x));
            }
        }
    }
    if w.is_empty() {
        // Ties at the cutoff: the plain weights.
        w.extend((0..s).filter(|&q| d[q].is_finite() && -d[q] > 0.0).map(|q| (j[q], -d[q])));
    }
}

/// The `kept` nearest joints of every vertex by geodesic distance (eq. 3).
fn geodesic(
    skeleton: &Skeleton,
    regions: Option<&[&[u32]]>,
    options: &Options,
    kept: usize,
) -> Result<Nearest, Error> {
    let graph_frame = &skeleton.contracted.graph;
    let positions = &graph_frame.welded.positions;
    let n = positions.len();
    let (centre, children) = joint_points(skeleton);
    let graph = Graph::new(positions, graph_frame.edges.iter().map(|e| [e.a, e.b]));
    let facing = facing_lookup(positions, &graph_frame.welded.triangles);
    let seeds: Vec<Vec<(u32, Real)>> = (0..centre.len())
        .map(|k| seeds_of(k, &centre, &children, positions, regions, &facing, options.distance_to))
        .collect();
    let work: Vec<usize> = (0..centre.len()).filter(|&k| !seeds[k].is_empty()).collect();
    let threads = threads_for(options).clamp(1, work.len().max(1));
    let progress = options.progress.as_deref();
    if let Some(p) = progress {
        p.start(work.len());
    }
    let mut parts: Vec<Nearest> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let (work, seeds, graph) = (&work, &seeds, &graph);
                scope.spawn(move || {
                    let mut near = Nearest::new(n, kept);
                    let mut d = vec![0.0; n];
                    let mut heap = Heap::default();
                    for &k in work.iter().skip(t).step_by(threads) {
                        graph.distances(&seeds[k], &mut d, &mut heap);
                        for (i, &di) in d.iter().enumerate() {
                            if di.is_finite() {
                                near.insert(i, di, k as u32);
                            }
                        }
                        if let Some(p) = progress {
                            p.add(1);
                        }
                    }
                    near
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("skin weight worker panicked")).collect()
    });
    let mut near = parts.swap_remove(0);
    for p in &parts {
        near.merge(p);
    }
    Ok(near)
}

/// Bone heat on the welded mesh, or on the contraction proxy when there is one.
fn heat_weights(
    skeleton: &Skeleton,
    bones: &pieces::Bones,
    options: &Options,
    kept: usize,
    from_file: bool,
) -> Result<(Nearest, HeatReport), Error> {
    let g = &skeleton.contracted.graph;
    let joints = skeleton.joints.len();
    let threads = threads_for(options);
    let solve = |surface: &heat::Surface<'_>| {
        let progress = options.progress.as_deref();
        heat::solve(surface, bones, joints, options.heat_strength, kept, threads, progress)
    };
    // A skeleton from `skeletonize` is inside by construction; a file's may not be.
    if from_file && !any_bone_inside(&g.welded.positions, &g.welded.triangles, bones) {
        return Err(Error::BonesOutside);
    }
    if let Some(proxy) = &skeleton.contracted.proxy {
        let rest = &proxy.rest;
        let surface = heat::Surface {
            positions: rest,
            triangles: &proxy.triangles,
            edges: proxy.edges.clone(),
            joining: non_face_edges(&proxy.edges, &proxy.triangles),
        };
        let (top, mut report) = solve(&surface)?;
        report.on_proxy = true;
        return Ok((interpolate(&g.welded.positions, rest, &top, kept), report));
    }
    let surface = heat::Surface {
        positions: &g.welded.positions,
        triangles: &g.welded.triangles,
        edges: g.edges.iter().map(|e| [e.a, e.b]).collect(),
        joining: g.edges.iter().map(|e| e.kind == EdgeKind::Joining).collect(),
    };
    Ok(solve(&surface)?)
}

/// Whether some point of some bone is inside the mesh; always true when the mesh does not
/// enclose a volume (then "inside" cannot be told).
fn any_bone_inside(positions: &[Vec3], triangles: &[[u32; 3]], bones: &pieces::Bones) -> bool {
    if !rig_geom::encloses(positions, triangles) {
        return true;
    }
    let inside = rig_geom::InsideTester::new(positions, triangles);
    (0..bones.len()).any(|k| {
        (0..=8).any(|s| {
            let p = add(bones.a[k], scale(sub(bones.b[k], bones.a[k]), s as Real / 8.0));
            inside.contains(p)
        })
    })
}

/// Edges of `edges` that belong to no triangle (links between separate parts).
fn non_face_edges(edges: &[[u32; 2]], triangles: &[[u32; 3]]) -> Vec<bool> {
    let mut on_face = vec![false; edges.len()];
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let key = if a < b { [a, b] } else { [b, a] };
            if let Ok(e) = edges.binary_search(&key) {
                on_face[e] = true;
            }
        }
    }
    on_face.into_iter().map(|f| !f).collect()
}

/// Every welded vertex takes the inverse-distance blend of the weight lists of its four
/// nearest proxy vertices (`top` over `rest`), cut to the `kept` strongest.
fn interpolate(welded: &[Vec3], rest: &[Vec3], top: &Nearest, kept: usize) -> Nearest {
    let tree = KdTree::new(rest);
    // The blends over the cores, inserted in vertex order (the same result for any count).
    let blends = rig_geom::par::map_with(
        welded.len(),
        &|| Vec::with_capacity(4),
        &|i, near: &mut Vec<(u32, Real)>| {
            tree.k_nearest(welded[i], 4, near);
            let mut acc: Vec<(u32, Real)> = Vec::with_capacity(4 * kept);
            let mut w_sum = 0.0;
            for &(q, d2) in near.iter() {
                let w = 1.0 / (d2.sqrt() + 1e-9);
                w_sum += w;
                let q = q as usize;
                for r in 0..kept {
                    let (d, j) = (top.d[q * kept + r], top.j[q * kept + r]);
                    if d.is_finite() {
                        match acc.iter_mut().find(|x| x.0 == j) {
                            Some(x) => x.1 += w * -d,
                            None => acc.push((j, w * -d)),
                        }
                    }
                }
            }
            for x in &mut acc {
                x.1 = -x.1 / w_sum;
            }
            acc
        },
        &mut |_| {},
    );
    let mut out = Nearest::new(welded.len(), kept);
    for (i, acc) in blends.into_iter().enumerate() {
        for (j, d) in acc {
            out.insert(i, d, j);
        }
    }
    out
}

/// Geodesic distance from every welded vertex to joint `k` as `skinweights` measures it
/// (for tests and inspection).
pub fn distances_to_joint(skeleton: &Skeleton, k: usize, mode: DistanceTo) -> Vec<Real> {
    let g = &skeleton.contracted.graph;
    let positions = &g.welded.positions;
    let (centre, children) = joint_points(skeleton);
    let regions: Vec<&[u32]> = skeleton.joints.iter().map(|j| j.vertices.as_slice()).collect();
    let facing = facing_lookup(positions, &g.welded.triangles);
    let seeds = seeds_of(k, &centre, &children, positions, Some(&regions), &facing, mode);
    let mut out = vec![0.0; positions.len()];
    Graph::new(positions, g.edges.iter().map(|e| [e.a, e.b])).distances(
        &seeds,
        &mut out,
        &mut Heap::default(),
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_keeps_the_s_smallest_in_order() {
        let mut n = Nearest::new(1, 3);
        for (d, k) in [(5.0, 0), (1.0, 1), (3.0, 5), (0.5, 3), (3.0, 2), (9.0, 4)] {
            n.insert(0, d, k);
        }
        // Equal distances: the smaller joint index first.
        assert_eq!(n.d, vec![0.5, 1.0, 3.0]);
        assert_eq!(n.j, vec![3, 1, 2]);
    }

    #[test]
    fn names_are_sanitised_and_unique() {
        let names = unique_names(["pinky-tip", "pinky tip", "", "3d", "ok_1"].into_iter());
        assert_eq!(names, ["pinky_tip", "pinky_tip_2", "joint_2", "_3d", "ok_1"]);
    }
}
