//! The payload types. Shapes: `#V` positions, `#F` triangles; indices are `u32`.

use serde::{Deserialize, Serialize};

use crate::Real;

/// A mesh as the user's file gives it, triangulated, with its own vertex order.
///
/// `triangles[f]` index `positions`; `normal_corners[f]` and `uv_corners[f]` (either empty
/// or one per triangle) index `normals` and `uvs`, so seams stay seams on export.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct SourceMesh {
    /// File stem of the input, used to name exported objects.
    #[serde(deserialize_with = "crate::bounded::string")]
    pub name: String,
    /// Which reader produced it (`obj`, `off`, `ply`, `stl`, `gltf`, `dae`).
    #[serde(deserialize_with = "crate::bounded::string")]
    pub format: String,
    /// `#V × 3`, the user's units.
    pub positions: Vec<[Real; 3]>,
    pub normals: Vec<[Real; 3]>,
    pub uvs: Vec<[Real; 2]>,
    /// `#F × 3`, counter-clockwise as in the file; polygons are fan-triangulated.
    pub triangles: Vec<[u32; 3]>,
    pub normal_corners: Vec<[u32; 3]>,
    pub uv_corners: Vec<[u32; 3]>,
    /// How the file's faces were shaped before triangulation.
    pub polygons: PolygonCounts,
    /// The up axis the file declares (0 x, 1 y, 2 z): glTF's y, COLLADA's `<up_axis>`;
    /// `None` for formats that cannot say (OBJ, OFF, PLY, STL).
    pub up_axis: Option<u8>,
    /// Metres per unit the file declares (glTF: 1; COLLADA: `<unit meter>`).
    pub meters_per_unit: Option<Real>,
}

/// Face shapes as found in the input file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct PolygonCounts {
    pub triangles: u64,
    pub quads: u64,
    pub ngons: u64,
}

/// The map from the user's coordinates to the normalised ones every stage works in:
/// `normalised = (p - center) * scale`, so that the bounding box is centred on the origin
/// with unit diagonal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Normalization {
    pub center: [Real; 3],
    pub scale: Real,
}

impl Normalization {
    pub const IDENTITY: Normalization = Normalization { center: [0.0; 3], scale: 1.0 };

    pub fn to_normalized(&self, p: [Real; 3]) -> [Real; 3] {
        let c = self.center;
        [(p[0] - c[0]) * self.scale, (p[1] - c[1]) * self.scale, (p[2] - c[2]) * self.scale]
    }

    pub fn to_user(&self, p: [Real; 3]) -> [Real; 3] {
        let c = self.center;
        let s = 1.0 / self.scale;
        [p[0] * s + c[0], p[1] * s + c[1], p[2] * s + c[2]]
    }
}

/// The repaired mesh every later stage works on, in normalised coordinates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct WeldedMesh {
    /// `#W × 3`, normalised (see [`Normalization`]).
    pub positions: Vec<[Real; 3]>,
    /// `#T × 3` into `positions`; no index-degenerate or duplicate triangles.
    pub triangles: Vec<[u32; 3]>,
    /// For every source position, the welded vertex it became (`#V`).
    pub vertex_of_source: Vec<u32>,
}

/// Why an edge is in the graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
pub enum EdgeKind {
    /// An edge of a welded triangle.
    Mesh,
    /// Added to connect two components (closest vertex pair).
    Joining,
}

/// An undirected edge of the graph E, `a < b`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
pub struct GraphEdge {
    pub a: u32,
    pub b: u32,
    pub kind: EdgeKind,
}

/// Topology counts of one version of the mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct TopologyCounts {
    pub vertices: u64,
    pub triangles: u64,
    pub edges: u64,
    /// Connected components of the triangles (vertices no triangle uses are not counted).
    pub components: u64,
    /// Edges used by exactly one triangle.
    pub boundary_edges: u64,
    /// Edges used by three or more triangles.
    pub nonmanifold_edges: u64,
    /// Vertices no triangle uses.
    pub unreferenced_vertices: u64,
}

/// What `mesh-graph` found and repaired.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct GraphReport {
    /// Source file counts.
    pub source_vertices: u64,
    pub source_polygons: PolygonCounts,
    pub source_normals: u64,
    pub source_uvs: u64,
    /// After merging only bit-identical positions, before any other repair.
    pub exact: TopologyCounts,
    /// Source positions that were bit-identical to an earlier one.
    pub exact_duplicate_positions: u64,
    /// Weld tolerance actually used, in the user's units.
    pub weld_tolerance: Real,
    /// Further vertices merged by the tolerance weld (beyond the bit-identical ones).
    pub welded_within_tolerance: u64,
    pub degenerate_triangles_dropped: u64,
    pub duplicate_triangles_dropped: u64,
    /// Triangles flipped to cross their edges against their neighbours (each patch
    /// joined by manifold edges as most of its triangles face).
    pub triangles_flipped: u64,
    /// Boundary vertices merged into another across a crack.
    pub crack_vertices_welded: u64,
    /// Boundary loops filled, the triangles that took, and the loops left open (longer
    /// than the limit or without a valid triangulation); the longest open loop's
    /// perimeter as a fraction of the diagonal.
    pub holes_filled: u64,
    pub hole_triangles_added: u64,
    pub holes_left_open: u64,
    pub largest_open_hole: Real,
    /// Triangles of (near) zero area that were kept (contraction skips them).
    pub zero_area_triangles: u64,
    /// After all repairs, before joining.
    pub repaired: TopologyCounts,
    /// Graph components (isolated vertices included) before joining.
    pub graph_components_before_join: u64,
    pub joining_edges_added: u64,
    pub spurious_edges_removed: u64,
    pub graph_components_after: u64,
    /// Length thresholds used (normalised units).
    pub median_edge_length: Real,
    pub spurious_length_threshold: Real,
    /// Why the mesh is too dirty to contract as it is (then `contract` uses a watertight
    /// proxy by default); `None` for a clean enough mesh.
    #[serde(deserialize_with = "crate::bounded::opt_string")]
    pub dirty: Option<String>,
}

/// Output of `mesh-graph`: the source mesh, the welded mesh and the graph E.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeshGraph {
    pub source: SourceMesh,
    pub welded: WeldedMesh,
    pub normalization: Normalization,
    /// Sorted, unique; mesh edges minus removed spurious edges, plus joining edges.
    pub edges: Vec<GraphEdge>,
    /// Mesh edges removed as spurious (`a < b`), sorted.
    pub removed_edges: Vec<[u32; 2]>,
    pub report: GraphReport,
}

/// Why contraction stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopReason {
    /// Volume (closed meshes) or area (open meshes) fell below the target ratio.
    Converged,
    /// Steps became smaller than the rest threshold: the flow has come to rest.
    Stationary,
    /// The iteration limit was reached.
    MaxIterations,
    /// A step was non-finite, blew up, or the system could not be factorised; the last
    /// good positions were kept.
    Reverted,
    /// Contraction was not run: the skeleton came from a file (`skinweights --skeleton`).
    Skipped,
}

impl StopReason {
    pub fn describe(self) -> &'static str {
        match self {
            StopReason::Converged => "converged (volume/area ratio below target)",
            StopReason::Stationary => "came to rest (mean step below threshold)",
            StopReason::MaxIterations => "iteration limit reached",
            StopReason::Reverted => "stopped at a bad step; kept the last good positions",
            StopReason::Skipped => "not run (the skeleton came from a file)",
        }
    }
}

/// Statistics of one contraction iteration (no wall times: frames are deterministic).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IterationStats {
    pub iteration: u32,
    /// Contraction weight used in this iteration's solve.
    pub w_l: Real,
    /// Mean attraction weight used in this iteration's solve.
    pub mean_w_h: Real,
    /// Enclosed volume / initial volume after the step (1 when the mesh is open).
    pub volume_ratio: Real,
    /// Surface area / initial area after the step.
    pub area_ratio: Real,
    /// RMS of |L V'| (normalised units): what remains of the curvature flow.
    pub laplacian_rms: Real,
    /// Mean displacement of this step (normalised units).
    pub mean_step: Real,
    /// Rows of L that fell back to uniform weights.
    pub uniform_rows: u64,
}

/// The contraction parameters actually used.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContractParams {
    pub w_l0: Real,
    pub w_h0: Real,
    pub s_l: Real,
    pub max_w_l: Real,
    pub max_w_h: Real,
    pub target_ratio: Real,
    pub max_iterations: u32,
    /// Medial attraction μ (W_M = μ·W_L); 0 = none.
    pub medial_weight: Real,
    pub min_step: Real,
    /// Vertices of the proxy the contraction ran on (0: the mesh itself); see
    /// [`Contracted::proxy`]. Iteration statistics are then the proxy's.
    pub proxy_vertices: u64,
    /// Whether the stop test used volume (closed) or area (open).
    pub by_volume: bool,
}

/// Which proxy a mesh was contracted on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum ProxyKind {
    /// A vertex clustering of a large clean mesh (`contract --proxy-above`).
    #[default]
    Cluster,
    /// A closed manifold surface of the mesh's solid (voxels filled by the winding number),
    /// for dirty meshes: holes, cuts, soups, non-manifold spots, many parts.
    Watertight,
}

impl ProxyKind {
    pub fn describe(self) -> &'static str {
        match self {
            ProxyKind::Cluster => "cluster",
            ProxyKind::Watertight => "watertight",
        }
    }
}

/// The mesh a mesh was contracted on instead of itself (see `contract --proxy`), kept so
/// that `skeletonize` and `skinweights` can work on it instead of the full mesh.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContractionProxy {
    pub kind: ProxyKind,
    /// Why this proxy was used (the flaw that chose a watertight one, "forced", …).
    #[serde(deserialize_with = "crate::bounded::string")]
    pub reason: String,
    /// Watertight: cells of the voxel grid along the longest side; 0 for a cluster proxy.
    pub cells: u32,
    /// Watertight: a flat cut-out, inflated into a pillow before its surface was taken.
    pub inflated: bool,
    /// For every welded vertex, the proxy vertex it was clustered into or is nearest to
    /// (`#W`).
    pub vertex_of: Vec<u32>,
    /// `#P × 3`: the proxy's positions before and after contraction, in the original's
    /// normalised frame.
    pub rest: Vec<[Real; 3]>,
    pub contracted: Vec<[Real; 3]>,
    /// Proxy triangles and graph edges (`a < b`), indices into the proxy vertices.
    pub triangles: Vec<[u32; 3]>,
    pub edges: Vec<[u32; 2]>,
    /// Watertight: the proxy as a mesh graph of its own, whose normalisation maps to the
    /// user's units (`skeletonize` builds the skeleton on it).
    pub graph: Option<Box<MeshGraph>>,
}

/// Output of `contract`: the mesh graph plus the contracted positions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contracted {
    pub graph: MeshGraph,
    /// `#W × 3`, normalised; one per welded vertex.
    pub positions: Vec<[Real; 3]>,
    pub params: ContractParams,
    pub iterations: Vec<IterationStats>,
    pub stop: StopReason,
    /// With `--keep-iterations`: the positions after each accepted iteration.
    pub kept_iterations: Vec<Vec<[Real; 3]>>,
    /// The proxy, when contraction ran on one.
    pub proxy: Option<ContractionProxy>,
}

/// One joint of the skeleton.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    /// Unique: `root`, `joint_N` (`joint_N_L`/`_R` for mirrored pairs), a name of the
    /// naming scheme `skeletonize` chose (`Hips`, `LeftForeArm`, `upper_arm.L`), or any
    /// name a skeleton file gave.
    #[serde(deserialize_with = "crate::bounded::string")]
    pub name: String,
    /// In the user's units.
    pub position: [Real; 3],
    /// `None` only for the root.
    pub parent: Option<u32>,
    /// The welded vertices this joint represents (sorted).
    pub vertices: Vec<u32>,
    /// Volume of the region it represents (user units³, estimated).
    pub volume: Real,
}

/// Each joint's children, in joint order (parent indices must be in range).
pub fn children_of(joints: &[Joint]) -> Vec<Vec<usize>> {
    let mut children = vec![Vec::new(); joints.len()];
    for (k, j) in joints.iter().enumerate() {
        if let Some(p) = j.parent {
            children[p as usize].push(k);
        }
    }
    children
}

/// What `skeletonize` did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct SkeletonReport {
    /// Edges shorter than this (normalised units) were merged first.
    pub short_edge_threshold: Real,
    pub short_edge_merges: u64,
    pub half_edge_collapses: u64,
    /// Nodes of the curve skeleton (when no face was left).
    pub curve_nodes: u64,
    /// Curve-skeleton nodes merged away (straight chain links, short spurs).
    pub merged_nodes: u64,
    /// Joints whose region's centroid fell outside the closed mesh (or lay on it: a region
    /// of up to three vertices) and that were placed inside instead.
    pub moved_inside: u64,
    /// Joints added where a leaf's region ended in two or more separate tips.
    pub tips_split: u64,
    /// Joints added to split long trunk bones (spine, neck, tail).
    pub trunk_joints_added: u64,
    /// Joints added where a limb leaves the body (hip and shoulder sockets).
    pub socket_joints_added: u64,
    /// Small separate pieces of the mesh (eyes, teeth, buckles), which get no joint of
    /// their own, and the curve nodes that stood for them.
    pub small_pieces: Vec<SmallPiece>,
    pub pieces_absorbed: u64,
    /// Generic end joints of a watertight proxy's skeleton that held almost none of the
    /// user's vertices (fewer than 3), merged into their parents.
    pub empty_ends_merged: u64,
    /// Further runs of the collapse, on contracted positions moved by up to 1e-5 of the
    /// diagonal, because the skeleton fitted no body: the run kept (0: the first), or all
    /// of them when none fitted.
    pub collapse_restarts: u64,
    /// The mesh's best mirror plane (whether or not it was close enough to be used).
    pub mirror: Option<MirrorReport>,
    /// Joint pairs `[a, b]` that are mirror images of each other (`a` named `…_L` or `…_R`
    /// and `b` the other); empty when the skeleton was not made symmetric.
    pub mirror_pairs: Vec<[u32; 2]>,
    /// Curve-skeleton edges removed to make a tree (joint indices after renumbering are
    /// not stable for removed edges, so these are the two joints' positions, user units).
    pub loops_cut: Vec<[[Real; 3]; 2]>,
    /// What kind of body the skeleton was recognised as, and how it was named.
    pub body: Option<BodyReport>,
}

impl SkeletonReport {
    /// The axis (0 = x, 1 = y, 2 = z) the named body stands along when that is a positive
    /// axis direction: the up axis to record where the file declared none.
    pub fn body_up_axis(&self) -> Option<u8> {
        let b = self.body.as_ref().filter(|b| !b.scheme.is_empty())?;
        (0..3u8).find(|&a| b.up[a as usize] > 0.99)
    }

    /// The way the named body faces (unit), when it stands along `up`.
    pub fn facing(&self, up: [Real; 3]) -> Option<[Real; 3]> {
        let dot = |a: [Real; 3], b: [Real; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        self.body
            .as_ref()
            .filter(|b| !b.scheme.is_empty() && dot(b.up, up) > 0.99)
            .map(|b| b.forward)
    }

    /// The direction bind frames take as the body's side for bones along `up` (unit): the
    /// named body's left when it stands along `up`, else the mirror plane's normal when the
    /// skeleton was made symmetric about it.
    pub fn lateral(&self, up: [Real; 3]) -> Option<[Real; 3]> {
        match self.facing(up) {
            Some(f) => {
                let u = up;
                Some([
                    u[1] * f[2] - u[2] * f[1],
                    u[2] * f[0] - u[0] * f[2],
                    u[0] * f[1] - u[1] * f[0],
                ])
            }
            None => self.mirror.filter(|m| m.used).map(|m| m.normal),
        }
    }
}

/// The kind of body a skeleton is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BodyKind {
    /// Two legs down, two arms, a head.
    Biped,
    /// Four legs, a head, a tail when present.
    Quadruped,
    /// A palm with four or five fingers.
    Hand,
    /// None of these.
    Other,
}

impl BodyKind {
    pub fn name(self) -> &'static str {
        match self {
            BodyKind::Biped => "biped",
            BodyKind::Quadruped => "quadruped",
            BodyKind::Hand => "hand",
            BodyKind::Other => "other",
        }
    }
}

/// How `skeletonize` classified and named the skeleton.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BodyReport {
    pub kind: BodyKind,
    /// 0 to 1: how well the skeleton fits the kind (1 for a kind forced by the user).
    pub confidence: Real,
    /// The body's up and forward (the way it faces) directions, unit vectors; its left is
    /// up × forward.
    pub up: [Real; 3],
    pub forward: [Real; 3],
    /// The naming scheme used (`mixamo`, `unity`, `blender`), or empty when the joints kept
    /// their generic names.
    #[serde(deserialize_with = "crate::bounded::string")]
    pub scheme: String,
    /// Joints merged into a neighbour along a chain, and joints added (split off a bone),
    /// to give each named chain its joints.
    pub merged: u64,
    pub added: u64,
    /// Chains split in two because they were two legs modelled touching along their
    /// length (a stretching cat's front legs).
    pub split: u64,
    /// Joints with every limb off them split into a lower and an upper joint (a trunk
    /// collapsed into one node) before the body fitted.
    pub hubs_split: u64,
}

/// A mirror plane `dot(p − point, normal) = 0` (user units) and its residual: the mean
/// distance of the mirrored surface from the surface, as a fraction of the diagonal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MirrorReport {
    pub point: [Real; 3],
    pub normal: [Real; 3],
    pub residual: Real,
    /// Whether the skeleton was made symmetric about it.
    pub used: bool,
}

/// A small separate piece of the mesh.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SmallPiece {
    pub vertices: u64,
    /// The mean of its vertices, in the user's units.
    pub centre: [Real; 3],
}

/// Output of `skeletonize`: the contracted frame plus the joint tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Skeleton {
    pub contracted: Contracted,
    /// Parents come before children (the root is joint 0).
    pub joints: Vec<Joint>,
    /// For every welded vertex, its joint.
    pub joint_of_vertex: Vec<u32>,
    pub report: SkeletonReport,
}

/// What a joint's geodesic distance is measured to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DistanceTo {
    /// The joint's point (Madaras eq. 3).
    Joints,
    /// The bone segments from the joint to its children (see `skinweights` for leaves).
    Bones,
}

impl DistanceTo {
    pub fn name(self) -> &'static str {
        match self {
            DistanceTo::Joints => "joints",
            DistanceTo::Bones => "bones",
        }
    }
}

/// How `skinweights` computed the weights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SkinMethod {
    /// Inverse geodesic distance (Madaras eqs. 3–4).
    Geodesic,
    /// Bone heat (Baran & Popović 2007): steady-state heat diffusion from the bones.
    Heat,
}

impl SkinMethod {
    pub fn name(self) -> &'static str {
        match self {
            SkinMethod::Geodesic => "geodesic",
            SkinMethod::Heat => "heat",
        }
    }
}

/// The skinning parameters actually used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkinParams {
    pub method: SkinMethod,
    pub max_influences: u32,
    /// Weights ∝ gd^-falloff.
    pub falloff: Real,
    pub distance_to: DistanceTo,
    /// The (S+1)-th nearest joint's share was subtracted (weights reach 0 continuously).
    pub smooth_cutoff: bool,
    /// Bone heat's `c` in `H_ii = c / d_i²` (unused by the geodesic method).
    pub heat_strength: Real,
    /// `None`: the skeleton came from `skeletonize`; otherwise the file it was read from.
    #[serde(deserialize_with = "crate::bounded::opt_string")]
    pub skeleton_file: Option<String>,
}

/// One (joint, weight) pair of a vertex.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Influence {
    pub joint: u32,
    /// In (0, 1]; a vertex's weights sum to 1.
    pub weight: Real,
}

/// What `skinweights` measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct SkinReport {
    /// Largest geodesic distance to a vertex's nearest joint (normalised units; the
    /// geodesic method only).
    pub max_nearest_distance: Real,
    /// Vertices whose strongest joint is each joint (`#J`).
    pub dominant_vertices: Vec<u64>,
    /// Small separate pieces (eyes, teeth, buckles) bound rigidly to their nearest bone,
    /// and how many welded vertices they hold.
    pub rigid_pieces: u64,
    pub rigid_vertices: u64,
    /// What bone heat did, when it was the method.
    pub heat: Option<HeatReport>,
}

/// What bone heat did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct HeatReport {
    /// Vertices the heat equation ran on (the proxy's when `on_proxy`).
    pub vertices: u64,
    pub on_proxy: bool,
    /// Vertices whose nearest bone is hidden behind the surface (no heat source there).
    pub hidden_vertices: u64,
    /// Mesh components from none of whose vertices a bone is visible; there the nearest
    /// bone heats every vertex regardless of visibility.
    pub components_without_visible_bone: u64,
    /// Vertices the solution left without weight (bound to their nearest bone instead).
    pub unweighted_vertices: u64,
    /// Influences removed because they formed a second patch of their joint's weight.
    pub island_influences_removed: u64,
}

/// Output of `skinweights`: the skeleton frame plus skin weights per welded vertex.
///
/// The influences of welded vertex `i` are `influences[offsets[i]..offsets[i + 1]]`,
/// strongest first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rig {
    pub skeleton: Skeleton,
    /// `#W + 1`, non-decreasing, from 0 to `influences.len()`.
    pub offsets: Vec<u32>,
    pub influences: Vec<Influence>,
    pub params: SkinParams,
    pub report: SkinReport,
}

impl Rig {
    /// The rig's up axis (0 = x, 1 = y, 2 = z): what the mesh file declared, else the axis
    /// the named body stands along ([`SkeletonReport::body_up_axis`]).
    pub fn up_axis(&self) -> Option<u8> {
        let source = &self.skeleton.contracted.graph.source;
        source.up_axis.or_else(|| self.skeleton.report.body_up_axis())
    }

    /// The influences of welded vertex `i`, strongest first.
    pub fn influences_of(&self, i: usize) -> &[Influence] {
        &self.influences[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }
}

/// How far a long computation is, shared with a thread that shows it: steps done of all.
#[derive(Debug, Default)]
pub struct Progress {
    done: std::sync::atomic::AtomicU64,
    total: std::sync::atomic::AtomicU64,
}

impl Progress {
    /// 0 to 1 (0 before [`Progress::start`]).
    pub fn fraction(&self) -> f64 {
        use std::sync::atomic::Ordering::Relaxed;
        match self.total.load(Relaxed) {
            0 => 0.0,
            total => (self.done.load(Relaxed) as f64 / total as f64).min(1.0),
        }
    }

    /// A new computation of `total` steps.
    pub fn start(&self, total: usize) {
        use std::sync::atomic::Ordering::Relaxed;
        self.done.store(0, Relaxed);
        self.total.store(total as u64, Relaxed);
    }

    /// `n` more steps done.
    pub fn add(&self, n: usize) {
        self.done.fetch_add(n as u64, std::sync::atomic::Ordering::Relaxed);
    }
}
