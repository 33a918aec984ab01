//! Stage 3 of meshrig: from a contracted mesh to a joint tree.
//!
//! 1. merge every edge of the contracted mesh shorter than `short_edge_ratio` × the median
//!    contracted edge length — its ends are the same control point;
//! 2. half-edge collapses by shape + sampling cost until no face is left ([`collapse`],
//!    Au et al. 2008 section 4); every node keeps the welded vertices collapsed into it.
//!    When `contract` ran on a proxy (large meshes), phases 1 and 2 run on the proxy and
//!    each proxy vertex carries the welded vertices clustered into it;
//! 3. embedding: each node moves to the centroid of its vertices' *original* positions
//!    (the fallback of Au et al.'s refinement); on a closed mesh a centroid outside the
//!    surface is replaced by the centroid of the contracted positions (inside);
//! 4. each node's region volume is estimated as Σ (vertex area × distance to the node) / 3;
//!    the largest is the root;
//! 5. a maximum spanning tree over curve edges weighted by the smaller region cuts loops
//!    (genus > 0) at their least important edge; joints are numbered in BFS order from the
//!    root, and a child at its parent's position is merged into it (no zero-length bones).
//!
//! 6. unless `keep_curve_skeleton`: a leaf closer to its parent than `spur_ratio` × the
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
mod tips;

use std::collections::VecDeque;

use petgraph::unionfind::UnionFind;
use rig_geom::{dist, Graph, InsideTester, Real, Vec3};
use rig_ir::{Contracted, Joint, Skeleton, SkeletonReport};

/// Options of the `skeletonize` stage; see `skeletonize --help`.
#[derive(Debug, Clone)]
pub struct Options {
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
}

impl Default for Options {
    fn default() -> Options {
        Options {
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
        }
    }
}

/// Why a skeleton could not be made.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("option {name} = {value} is invalid: {why}")]
    BadOption { name: &'static str, value: Real, why: &'static str },
    #[error("--joints {asked}: this mesh has {available} welded vertices, so 1 to {available} joints are possible")]
    JointCount { asked: usize, available: usize },
}

/// Runs stage 3.
pub fn run(contracted: Contracted, options: &Options) -> Result<Skeleton, Error> {
    for (name, value) in [
        ("short-edge-ratio", options.short_edge_ratio),
        ("w-shape", options.w_shape),
        ("w-sampling", options.w_sampling),
        ("tip-persistence", options.tip_persistence),
        ("max-bone", options.max_bone),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(Error::BadOption { name, value, why: "must be 0 or positive" });
        }
    }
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
            let p1 = phase1(cpos, &edges, tris, options.short_edge_ratio);
            let members = p1.members;
            (p1.threshold, p1.merges, p1.pos, members, p1.edges, p1.faces)
        }
        Some(px) => {
            let p1 = phase1(&px.contracted, &px.edges, &px.triangles, options.short_edge_ratio);
            let mut members = vec![Vec::new(); p1.members.len()];
            for (v, &q) in px.vertex_of.iter().enumerate() {
                members[p1.node_of[q as usize] as usize].push(v as u32);
            }
            (p1.threshold, p1.merges, p1.pos, members, p1.edges, p1.faces)
        }
    };

    // 2. Collapse to a curve.
    let curve = collapse::Complex::new(pos, members, &edges, &faces)
        .run(options.w_shape, options.w_sampling);
    let m = curve.members.len();

    // 3. Embedding on the original surface; 4. region volumes.
    let area = vertex_areas(orig, tris);
    let inside = encloses(&contracted).then(|| InsideTester::new(orig, tris));
    let surface = Surface { orig, cpos, area: &area, inside: inside.as_ref() };
    let (centre, moved): (Vec<Vec3>, Vec<bool>) =
        curve.members.iter().map(|ms| surface.place(ms)).unzip();
    let volume: Vec<Real> =
        curve.members.iter().zip(&centre).map(|(ms, &c)| surface.volume(ms, c)).collect();
    let root = (0..m).max_by(|&a, &b| volume[a].total_cmp(&volume[b]).then(b.cmp(&a))).unwrap_or(0);

    // 5. Tree: maximum spanning tree by importance, BFS order from the root.
    let mut weighted: Vec<(usize, u32, u32)> = curve
        .edges
        .iter()
        .map(|&[a, b]| {
            (
                curve.members[a as usize].len().min(curve.members[b as usize].len()),
                a.min(b),
                a.max(b),
            )
        })
        .collect();
    weighted.sort_by(|x, y| y.0.cmp(&x.0).then((x.1, x.2).cmp(&(y.1, y.2))));
    let mut tuf = UnionFind::<u32>::new(m);
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); m];
    let scale = 1.0 / g.normalization.scale;
    let mut loops_cut = Vec::new();
    for &(_, a, b) in &weighted {
        if tuf.union(a, b) {
            adj[a as usize].push(b);
            adj[b as usize].push(a);
        } else {
            loops_cut.push([
                g.normalization.to_user(centre[a as usize]),
                g.normalization.to_user(centre[b as usize]),
            ]);
        }
    }
    for l in &mut adj {
        l.sort_unstable();
    }
    let mut order: Vec<u32> = Vec::with_capacity(m);
    let mut parent_node = vec![u32::MAX; m];
    let mut seen = vec![false; m];
    let mut queue = VecDeque::from([root as u32]);
    seen[root] = true;
    while let Some(a) = queue.pop_front() {
        order.push(a);
        for &b in &adj[a as usize] {
            if !seen[b as usize] {
                seen[b as usize] = true;
                parent_node[b as usize] = a;
                queue.push_back(b);
            }
        }
    }
    // 6. Simplify: the tree as parent links over nodes; merged nodes hand their members on.
    // Leaves holding separate tips are split first when an exact count is asked for (the
    // count then merges the shortest bones), after chain merging and spur pruning otherwise.
    // A node that took over merged nodes' vertices moves to the centre of its new region.
    let removed = vec![false; m];
    let mut nodes = Nodes {
        members: curve.members,
        parent: parent_node,
        removed,
        centre,
        volume,
        moved,
        order,
    };
    let mut merged_nodes = 0u64;
    let mut tips_split = 0;
    if options.joints.is_none() && !options.keep_curve_skeleton {
        let before = nodes.sizes();
        merged_nodes = simplify(&mut nodes, &surface, options, contracted.proxy.is_some());
        nodes.replace_grown(&surface, &before);
    }
    if options.tip_persistence > 0.0 && (options.joints.is_some() || !options.keep_curve_skeleton) {
        let graph = Graph::new(orig, g.edges.iter().map(|e| [e.a, e.b]));
        tips_split = split_tips(&mut nodes, &surface, &graph, root as u32, options.tip_persistence);
    }
    if let Some(target) = options.joints {
        let alive = nodes.members.len();
        let before = nodes.sizes();
        merged_nodes = merge_to_count(&mut nodes, target.min(alive));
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
            (joints, vols) = split_to_count(joints, vols, &user, target);
        }
    }
    let mut joint_of_vertex = vec![0u32; n];
    for (j, joint) in joints.iter_mut().enumerate() {
        joint.name = if j == 0 { "root".to_string() } else { format!("joint_{j}") };
        joint.vertices.sort_unstable();
        joint.volume = vols[j] * scale * scale * scale;
        for &v in &joint.vertices {
            joint_of_vertex[v as usize] = j as u32;
        }
    }
    if options.ring_embedding {
        refine_embedding(&mut joints, &joint_of_vertex, &contracted, inside.as_ref());
    }
    let report = SkeletonReport {
        short_edge_threshold: threshold,
        short_edge_merges: merges,
        half_edge_collapses: curve.collapses,
        curve_nodes: m as u64,
        merged_nodes,
        moved_inside,
        tips_split,
        loops_cut,
    };
    Ok(Skeleton { contracted, joints, joint_of_vertex, report })
}

/// Whether the mesh encloses a volume, so that "inside" means something
/// ([`rig_geom::encloses`]: closed, or open only at small holes — horse_v1987 after repair
/// lacks one triangle, smplx's mouth is a slit; hand_lowres's open wrist is far longer).
pub fn encloses(contracted: &Contracted) -> bool {
    let g = &contracted.graph;
    if contracted.params.by_volume {
        return true;
    }
    if g.report.repaired.boundary_edges == 0 {
        return false;
    }
    rig_geom::encloses(&g.welded.positions, &g.welded.triangles)
}

/// The surface a skeleton is embedded in (normalised positions).
struct Surface<'a> {
    orig: &'a [Vec3],
    cpos: &'a [Vec3],
    area: &'a [Real],
    /// For closed meshes.
    inside: Option<&'a InsideTester<'a>>,
}

impl Surface<'_> {
    /// A limb's thickness over these vertices: the median distance from their original to
    /// their contracted, near-medial positions (`None` for no vertices).
    fn thickness(&self, vs: impl Iterator<Item = u32>) -> Option<Real> {
        let mut t: Vec<Real> =
            vs.map(|v| dist(self.orig[v as usize], self.cpos[v as usize])).collect();
        let mid = t.len() / 2;
        (!t.is_empty()).then(|| *t.select_nth_unstable_by(mid, |x, y| x.total_cmp(y)).1)
    }

    /// Where a node with these vertices sits: the centroid of their original positions.
    /// The centroid of a curved surface patch (an ear, a bent paw) can fall outside a
    /// closed mesh: then the centroid of their contracted positions, which medial
    /// attraction keeps inside, or else the inside contracted vertex nearest to it.
    /// Returns whether it was moved.
    fn place(&self, ms: &[u32]) -> (Vec3, bool) {
        let c = centroid(ms.iter().map(|&v| self.orig[v as usize]));
        // The centroid of up to three vertices lies on the surface itself, where the
        // inside test can go either way: it counts as outside.
        let Some(inside) = self.inside.filter(|t| ms.len() < 4 || !t.contains(c)) else {
            return (c, false);
        };
        let inner = centroid(ms.iter().map(|&v| self.cpos[v as usize]));
        let fallback = || {
            ms.iter()
                .map(|&v| self.cpos[v as usize])
                .filter(|&q| inside.contains(q))
                .min_by(|a, b| dist(*a, c).total_cmp(&dist(*b, c)))
        };
        match Some(inner).filter(|&q| inside.contains(q)).or_else(fallback) {
            Some(q) => (q, true),
            None => (c, false),
        }
    }

    /// A region's volume, estimated as Σ (vertex area × distance to the joint) / 3.
    fn volume(&self, ms: &[u32], c: Vec3) -> Real {
        ms.iter().map(|&v| self.area[v as usize] * dist(self.orig[v as usize], c)).sum::<Real>()
            / 3.0
    }
}

/// The node tree while it is simplified: parent links over curve nodes (`u32::MAX` for
/// the root), each node's welded vertices, position and region volume, and which nodes
/// were merged away; `order` lists the nodes parents first.
struct Nodes {
    members: Vec<Vec<u32>>,
    parent: Vec<u32>,
    removed: Vec<bool>,
    centre: Vec<Vec3>,
    volume: Vec<Real>,
    /// Whether `Surface::place` moved the node inside the surface.
    moved: Vec<bool>,
    order: Vec<u32>,
}

impl Nodes {
    fn sizes(&self) -> Vec<usize> {
        self.members.iter().map(Vec::len).collect()
    }

    /// Places again (position, volume) every node still alive whose region grew since
    /// `before` (merging only ever hands vertices to the nodes that stay).
    fn replace_grown(&mut self, surface: &Surface, before: &[usize]) {
        for (a, &n) in before.iter().enumerate() {
            if !self.removed[a] && self.members[a].len() != n {
                let (c, moved) = surface.place(&self.members[a]);
                self.volume[a] = surface.volume(&self.members[a], c);
                self.centre[a] = c;
                self.moved[a] = moved;
            }
        }
    }
}

/// Splits every leaf whose region holds two or more separate tips (module `tips`): the leaf
/// keeps the shared stem and gets one child per tip. A tip is separate when its
/// persistence is at least `ratio` × the region's thickness (the median distance of its
/// vertices from their contracted, near-medial positions). Returns the nodes added.
fn split_tips(nodes: &mut Nodes, surface: &Surface, graph: &Graph, root: u32, ratio: Real) -> u64 {
    let m = nodes.members.len();
    let mut has_child = vec![false; m];
    for a in 0..m {
        if !nodes.removed[a] && nodes.parent[a] != u32::MAX {
            has_child[nodes.parent[a] as usize] = true;
        }
    }
    let leaves: Vec<u32> = nodes
        .order
        .iter()
        .copied()
        .filter(|&a| {
            let a = a as usize;
            !nodes.removed[a] && nodes.parent[a] != u32::MAX && !has_child[a]
        })
        .collect();
    // Height: geodesic distance from the surface vertex nearest the root joint.
    let c = nodes.centre[root as usize];
    let Some(source) = (0..surface.orig.len() as u32).min_by(|&a, &b| {
        dist(surface.orig[a as usize], c).total_cmp(&dist(surface.orig[b as usize], c))
    }) else {
        return 0;
    };
    let mut height = vec![0.0; surface.orig.len()];
    graph.distances(&[(source, 0.0)], &mut height, &mut rig_geom::Heap::default());
    for h in &mut height {
        if !h.is_finite() {
            *h = 0.0;
        }
    }
    let mut local = vec![u32::MAX; surface.orig.len()];
    let mut added = 0;
    for a in leaves {
        let au = a as usize;
        let Some(r) = surface.thickness(nodes.members[au].iter().copied()) else { continue };
        // A tube of radius r capped above the saddle: at least a hemisphere's area.
        let t = tips::Thresholds {
            min_persistence: ratio * r,
            min_area: 2.0 * std::f64::consts::PI * r * r,
        };
        let region = &nodes.members[au];
        let Some(split) = tips::split_region(region, graph, &height, surface.area, &mut local, t)
        else {
            continue;
        };
        let at = nodes.order.iter().position(|&x| x == a).unwrap() + 1;
        let mut new_nodes = Vec::new();
        for part in split.parts {
            let (c, was_moved) = surface.place(&part);
            new_nodes.push(nodes.members.len() as u32);
            nodes.volume.push(surface.volume(&part, c));
            nodes.centre.push(c);
            nodes.moved.push(was_moved);
            nodes.members.push(part);
            nodes.parent.push(a);
            nodes.removed.push(false);
            added += 1;
        }
        let (c, was_moved) = surface.place(&split.stem);
        nodes.volume[au] = surface.volume(&split.stem, c);
        nodes.centre[au] = c;
        nodes.moved[au] = was_moved;
        nodes.members[au] = split.stem;
        nodes.order.splice(at..at, new_nodes);
    }
    added
}

/// Au et al.'s embedding refinement: a joint with two or more tree neighbours moves to
/// the length-weighted mean of the centres of the boundary rings between its region and
/// theirs (each ring's centre is the mean of its edges' midpoints, on the original
/// surface) — the middle of the limb's cross-sections rather than the centroid of a patch
/// that may lean to one side. Leaves keep the centroid of their region. On a closed mesh a
/// position outside the surface is not taken.
fn refine_embedding(
    joints: &mut [Joint],
    joint_of_vertex: &[u32],
    contracted: &Contracted,
    inside: Option<&InsideTester>,
) {
    let g = &contracted.graph;
    let orig = &g.welded.positions;
    // ring (a < b) -> (Σ midpoint · length, Σ length)
    let mut rings: rig_geom::FastMap<(u32, u32), (Vec3, Real)> = Default::default();
    for e in &g.edges {
        if e.kind != rig_ir::EdgeKind::Mesh {
            continue;
        }
        let (a, b) = (joint_of_vertex[e.a as usize], joint_of_vertex[e.b as usize]);
        if a == b {
            continue;
        }
        let (pa, pb) = (orig[e.a as usize], orig[e.b as usize]);
        let len = dist(pa, pb);
        let mid = rig_geom::scale(rig_geom::add(pa, pb), 0.5 * len);
        let r = rings.entry((a.min(b), a.max(b))).or_insert(([0.0; 3], 0.0));
        r.0 = rig_geom::add(r.0, mid);
        r.1 += len;
    }
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); joints.len()];
    for (j, joint) in joints.iter().enumerate() {
        if let Some(p) = joint.parent {
            neighbours[j].push(p);
            neighbours[p as usize].push(j as u32);
        }
    }
    for (j, joint) in joints.iter_mut().enumerate() {
        if neighbours[j].len() < 2 {
            continue;
        }
        let (mut sum, mut weight) = ([0.0; 3], 0.0);
        for &k in &neighbours[j] {
            let key = ((j as u32).min(k), (j as u32).max(k));
            if let Some(&(m, len)) = rings.get(&key) {
                if len > 0.0 {
                    // Each ring counts by its length: its centre is m / len.
                    sum = rig_geom::add(sum, m);
                    weight += len;
                }
            }
        }
        if weight == 0.0 {
            continue;
        }
        let p = rig_geom::scale(sum, 1.0 / weight);
        if inside.is_none_or(|t| t.contains(p)) {
            joint.position = g.normalization.to_user(p);
        }
    }
}

/// More joints than the curve skeleton has: splits the longest bone at its middle until
/// there are `target` joints. The new joint takes, from the two ends' regions, the vertices
/// whose projection on the bone falls on its side of the quarter points; joints are then
/// renumbered breadth first (parents before children).
fn split_to_count(
    mut joints: Vec<Joint>,
    mut vols: Vec<Real>,
    user: &[Vec3],
    target: usize,
) -> (Vec<Joint>, Vec<Real>) {
    while joints.len() < target {
        let Some((c, _)) = joints
            .iter()
            .enumerate()
            .filter_map(|(c, j)| {
                j.parent.map(|p| (c, dist(j.position, joints[p as usize].position)))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
        else {
            break; // a single joint has no bone
        };
        let p = joints[c].parent.unwrap() as usize;
        let (a, b) = (joints[p].position, joints[c].position);
        let ab = rig_geom::sub(b, a);
        let len2 = rig_geom::dot(ab, ab).max(1e-300);
        let t = |v: u32| rig_geom::dot(rig_geom::sub(user[v as usize], a), ab) / len2;
        let mut taken = Vec::new();
        joints[c].vertices.retain(|&v| {
            let keep = t(v) >= 0.75;
            if !keep {
                taken.push(v);
            }
            keep
        });
        joints[p].vertices.retain(|&v| {
            let keep = !(0.25..=1.0).contains(&t(v));
            if !keep {
                taken.push(v);
            }
            keep
        });
        taken.sort_unstable();
        let k = joints.len() as u32;
        joints.push(Joint {
            name: String::new(),
            position: rig_geom::scale(rig_geom::add(a, b), 0.5),
            parent: Some(p as u32),
            vertices: taken,
            volume: 0.0,
        });
        let half = 0.5 * vols[c];
        vols[c] -= half;
        vols.push(half);
        joints[c].parent = Some(k);
    }
    // Breadth-first renumbering from the root.
    let children = rig_ir::children_of(&joints);
    let mut order = Vec::with_capacity(joints.len());
    let mut queue = VecDeque::from([0usize]);
    while let Some(j) = queue.pop_front() {
        order.push(j);
        queue.extend(children[j].iter().copied());
    }
    let mut new_index = vec![0u32; joints.len()];
    for (i, &j) in order.iter().enumerate() {
        new_index[j] = i as u32;
    }
    let mut slots: Vec<Option<Joint>> = joints.into_iter().map(Some).collect();
    let out_j: Vec<Joint> = order
        .iter()
        .map(|&j| {
            let mut joint = slots[j].take().unwrap();
            joint.parent = joint.parent.map(|p| new_index[p as usize]);
            joint
        })
        .collect();
    let out_v = order.iter().map(|&j| vols[j]).collect();
    (out_j, out_v)
}

/// Merges the node with the shortest bone into its parent until `target` nodes remain.
/// Returns how many nodes were merged away.
fn merge_to_count(nodes: &mut Nodes, target: usize) -> u64 {
    let Nodes { members, parent, removed, centre, .. } = nodes;
    let m = members.len();
    let mut alive = m;
    let mut merged = 0;
    while alive > target {
        // Shortest bone; ties to the lower index. The root has no bone.
        let mut best: Option<(Real, usize)> = None;
        for a in 0..m {
            let p = parent[a];
            if removed[a] || p == u32::MAX {
                continue;
            }
            let d = dist(centre[a], centre[p as usize]);
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, a));
            }
        }
        let Some((_, a)) = best else { break };
        let p = parent[a];
        let moved = std::mem::take(&mut members[a]);
        members[p as usize].extend(moved);
        for c in 0..m {
            if parent[c] == a as u32 {
                parent[c] = p;
            }
        }
        removed[a] = true;
        alive -= 1;
        merged += 1;
    }
    merged
}

/// Spur pruning and chain simplification on the node tree (see the module docs). Returns
/// how many nodes were merged away.
fn simplify(nodes: &mut Nodes, surface: &Surface, options: &Options, clustered: bool) -> u64 {
    let m = nodes.members.len();
    let mut merged = 0;
    // Mean distance of a node's vertices to its centre; recomputed only when its members
    // change (the root's region can hold most of a 1.6M-vertex mesh).
    let mut radius: Vec<Option<Real>> = vec![None; m];
    loop {
        if let Some((a, p)) = spur(nodes, surface.orig, options, clustered, &mut radius) {
            let moved = std::mem::take(&mut nodes.members[a]);
            nodes.members[p].extend(moved);
            radius[p] = None;
            nodes.removed[a] = true;
            merged += 1;
            continue;
        }
        let chains = simplify_chains(nodes, surface, options, &mut radius);
        if chains == 0 {
            return merged;
        }
        merged += chains;
    }
}

/// The first leaf (in tree order) closer to its parent than `spur_ratio` × the parent's
/// region radius — on a proxy also a leaf standing for under 0.1 % of the surface (cells
/// cut at the edge of the clustering) — with its parent.
fn spur(
    nodes: &Nodes,
    orig: &[Vec3],
    options: &Options,
    clustered: bool,
    radius: &mut [Option<Real>],
) -> Option<(usize, usize)> {
    let Nodes { members, parent, removed, centre, order, .. } = nodes;
    let mut has_child = vec![false; members.len()];
    for &a in order {
        if !removed[a as usize] && parent[a as usize] != u32::MAX {
            has_child[parent[a as usize] as usize] = true;
        }
    }
    order.iter().map(|&a| a as usize).find_map(|a| {
        let p = parent[a];
        if removed[a] || p == u32::MAX || has_child[a] {
            return None;
        }
        let p = p as usize;
        let r = *radius[p].get_or_insert_with(|| {
            members[p].iter().map(|&v| dist(orig[v as usize], centre[p])).sum::<Real>()
                / members[p].len().max(1) as Real
        });
        let tiny = clustered && members[a].len() * 1000 < orig.len();
        (tiny || dist(centre[a], centre[p]) < options.spur_ratio * r).then_some((a, p))
    })
}

/// Simplifies every chain (a run of joints with one child each, between a branching
/// joint or the root and a leaf or branching joint): a joint whose two bones bend less
/// than `chain_angle` is dropped, the first such joint from the chain's start each time,
/// until every joint left bends it. Then, so that a straight limb (an arm in a T-pose)
/// does not become one long bone, two kept joints further apart than `max_bone` × the
/// limb's thickness along the bone (the median distance from their contracted,
/// near-medial positions of the vertices of the joints dropped between them) get back the
/// dropped joint that lies farthest off the line through them, until no bone is that long
/// or none is left to take back (a limb of no measurable thickness, where contraction
/// left the vertices in place, has no limit). A dropped joint hands each vertex to the
/// nearer of the two kept joints around it. Returns the joints removed.
fn simplify_chains(
    nodes: &mut Nodes,
    surface: &Surface,
    options: &Options,
    radius: &mut [Option<Real>],
) -> u64 {
    let m = nodes.members.len();
    let mut child: Vec<Vec<u32>> = vec![Vec::new(); m];
    for &a in &nodes.order {
        let p = nodes.parent[a as usize];
        if !nodes.removed[a as usize] && p != u32::MAX {
            child[p as usize].push(a);
        }
    }
    let in_chain = |a: u32| nodes.parent[a as usize] != u32::MAX && child[a as usize].len() == 1;
    let mut chains: Vec<Vec<u32>> = Vec::new();
    for &a in &nodes.order {
        if nodes.removed[a as usize] || !in_chain(a) || in_chain(nodes.parent[a as usize]) {
            continue;
        }
        // The anchor, the chain's joints, the joint it ends at.
        let mut chain = vec![nodes.parent[a as usize], a];
        let mut x = a;
        while in_chain(x) {
            x = child[x as usize][0];
            chain.push(x);
        }
        chains.push(chain);
    }
    let cos_max = options.chain_angle.to_radians().cos();
    let mut removed = 0;
    for chain in chains {
        let k = chain.len();
        let at = |i: usize| nodes.centre[chain[i] as usize];
        // Indices into `chain` of the joints kept, in order.
        let mut kept: Vec<usize> = (0..k).collect();
        'drop: loop {
            for w in 1..kept.len() - 1 {
                let (p, a, c) = (at(kept[w - 1]), at(kept[w]), at(kept[w + 1]));
                let (u, v) = (rig_geom::sub(a, p), rig_geom::sub(c, a));
                let (lu, lv) = (rig_geom::norm(u), rig_geom::norm(v));
                if lu > 0.0 && lv > 0.0 && rig_geom::dot(u, v) >= cos_max * lu * lv {
                    kept.remove(w);
                    continue 'drop;
                }
            }
            break;
        }
        if kept.len() == k {
            continue;
        }
        if options.max_bone > 0.0 {
            // The limb's thickness along a bone: over the joints it replaced.
            let thickness = |i: usize, j: usize| {
                let vs = chain[i + 1..j].iter().flat_map(|&a| &nodes.members[a as usize]);
                surface.thickness(vs.copied())
            };
            let mut w = 0;
            while w + 1 < kept.len() {
                let (i, j) = (kept[w], kept[w + 1]);
                let (a, b) = (at(i), at(j));
                let too_long = j > i + 1
                    && thickness(i, j)
                        .is_some_and(|r| r > 0.0 && dist(a, b) > options.max_bone * r);
                if too_long {
                    let far = (i + 1..j)
                        .max_by(|&x, &y| {
                            let (dx, dy) = (
                                point_line_distance(at(x), a, b),
                                point_line_distance(at(y), a, b),
                            );
                            dx.total_cmp(&dy).then(y.cmp(&x))
                        })
                        .unwrap();
                    kept.insert(w + 1, far);
                } else {
                    w += 1;
                }
            }
        }
        for w in 1..kept.len() {
            let (i, j) = (kept[w - 1], kept[w]);
            let (l, rr) = (chain[i] as usize, chain[j] as usize);
            nodes.parent[rr] = l as u32;
            for &gone in &chain[i + 1..j] {
                let moved = std::mem::take(&mut nodes.members[gone as usize]);
                for v in moved {
                    let q = surface.orig[v as usize];
                    let to =
                        if dist(q, nodes.centre[l]) <= dist(q, nodes.centre[rr]) { l } else { rr };
                    nodes.members[to].push(v);
                }
                nodes.removed[gone as usize] = true;
                removed += 1;
            }
            if j > i + 1 {
                radius[l] = None;
                radius[rr] = None;
            }
        }
    }
    removed
}

/// Distance from `p` to the line through `a` and `b` (to `a` when they coincide).
fn point_line_distance(p: Vec3, a: Vec3, b: Vec3) -> Real {
    let ab = rig_geom::sub(b, a);
    let ap = rig_geom::sub(p, a);
    let l = rig_geom::norm(ab);
    if l == 0.0 {
        return rig_geom::norm(ap);
    }
    rig_geom::norm(rig_geom::cross(ab, ap)) / l
}

/// Phase 1 on one mesh: nodes are the classes of edges shorter than `ratio` × the median
/// contracted edge length.
struct Phase1 {
    threshold: Real,
    merges: u64,
    node_of: Vec<u32>,
    members: Vec<Vec<u32>>,
    pos: Vec<Vec3>,
    edges: Vec<[u32; 2]>,
    faces: Vec<[u32; 3]>,
}

fn phase1(cpos: &[Vec3], edges: &[[u32; 2]], tris: &[[u32; 3]], ratio: Real) -> Phase1 {
    let n = cpos.len();
    let mut lengths: Vec<Real> =
        edges.iter().map(|e| dist(cpos[e[0] as usize], cpos[e[1] as usize])).collect();
    let threshold = if lengths.is_empty() {
        0.0
    } else {
        let mid = lengths.len() / 2;
        ratio * *lengths.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1
    };
    let mut uf = UnionFind::<u32>::new(n);
    let mut merges = 0;
    for e in edges {
        if dist(cpos[e[0] as usize], cpos[e[1] as usize]) < threshold && uf.union(e[0], e[1]) {
            merges += 1;
        }
    }
    let mut node_of = vec![u32::MAX; n];
    let mut members: Vec<Vec<u32>> = Vec::new();
    for v in 0..n {
        let r = uf.find_mut(v as u32) as usize;
        if node_of[r] == u32::MAX {
            node_of[r] = members.len() as u32;
            members.push(Vec::new());
        }
        let id = node_of[r];
        node_of[v] = id;
        members[id as usize].push(v as u32);
    }
    let pos: Vec<Vec3> =
        members.iter().map(|m| centroid(m.iter().map(|&v| cpos[v as usize]))).collect();
    let node_edges: Vec<[u32; 2]> =
        edges.iter().map(|e| [node_of[e[0] as usize], node_of[e[1] as usize]]).collect();
    let faces: Vec<[u32; 3]> = tris.iter().map(|t| t.map(|v| node_of[v as usize])).collect();
    Phase1 { threshold, merges, node_of, members, pos, edges: node_edges, faces }
}

fn centroid(points: impl Iterator<Item = Vec3>) -> Vec3 {
    let (mut s, mut k) = ([0.0; 3], 0.0);
    for p in points {
        for c in 0..3 {
            s[c] += p[c];
        }
        k += 1.0;
    }
    if k == 0.0 {
        return s;
    }
    [s[0] / k, s[1] / k, s[2] / k]
}

/// A third of the area of each vertex's incident triangles.
fn vertex_areas(v: &[Vec3], tris: &[[u32; 3]]) -> Vec<Real> {
    let mut a = vec![0.0; v.len()];
    for t in tris {
        let ar =
            rig_geom::triangle_area(v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]) / 3.0;
        for &i in t {
            a[i as usize] += ar;
        }
    }
    a
}
