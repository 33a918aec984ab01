//! Retarget-ready skeletons: what kind of body the tree is, and names for its joints.
//!
//! The tree is classified from its own structure and the mesh, without a template:
//! - **biped**: two leaves near the ground (the feet) whose chains meet at the hips, a
//!   head (the highest other leaf) above them, and two arms — the two longest branches off
//!   the spine between hips and head, of similar reach, on opposite sides;
//! - **quadruped**: four ground leaves in two pairs, one pair hanging from a rear junction
//!   (the hips) and one from a front junction (the chest) along a level back; the heavier
//!   end beyond the junctions is the head, the other the tail;
//! - **hand**: four or more leaves whose directions from one joint (the palm) lie within
//!   a cone, of comparable lengths;
//! - **other**: none of these — and, without a search, any tree of more than
//!   [`MAX_JOINTS`] joints or [`MAX_LEAVES`] leaves (the classifiers walk paths between
//!   pairs of leaves).
//!
//! The up direction is the one the file or `--up-axis` gives; when that does not make a
//! biped or a quadruped, the other five axis directions are tried and the best fit wins
//! (a z-up OBJ is still a horse). The body faces the way its toes point (a biped), or
//! from the hips to the chest (a quadruped); its left is up × forward.
//!
//! Bipeds and quadrupeds are re-rooted at the hips and named by a scheme ([`Scheme`]); a
//! hand on its own is re-rooted at its wrist ([`apply_hand`]).
//! Each named chain (spine, neck, arm, leg, finger) gets exactly the joints its names
//! need: the chain's joints are aligned to the names' usual places along it (fractions of
//! its length, [`align`]) — a joint that matches no name is merged into its neighbour up
//! the chain, a name that matches no joint gets a joint split off the chain's polyline
//! (so never off the limb); sharp bends (an elbow, an ankle) are expensive to merge.
//! Joints off the named chains (ears, a jaw, a trunk, spurs) keep their generic names.

use std::collections::{BTreeSet, VecDeque};

use rig_geom::{add, cross, dist, dot, norm, scale, sub, MirrorPlane, Real, Vec3};
use rig_ir::{BodyKind, BodyReport, Joint, Normalization};

use crate::embed::centroid;

/// Which kind of body to name the skeleton as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KindChoice {
    /// Classify from the skeleton and the mesh.
    Auto,
    Biped,
    Quadruped,
    /// Keep generic names (`root`, `joint_N`).
    None,
}

/// How named joints are spelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheme {
    /// Mixamo's humanoid names: `Hips`, `Spine`, `LeftArm`, `LeftHandIndex1`, `LeftUpLeg`.
    Mixamo,
    /// Unity's `HumanBodyBones`: `Hips`, `Chest`, `LeftUpperArm`, `LeftIndexProximal`.
    Unity,
    /// Blender/Rigify style with `.L`/`.R`: `hips`, `upper_arm.L`, `f_index.01.L`, `thigh.L`.
    Blender,
}

impl Scheme {
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Mixamo => "mixamo",
            Scheme::Unity => "unity",
            Scheme::Blender => "blender",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Side {
    Left,
    Right,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Digit {
    Thumb,
    Index,
    Middle,
    Ring,
    Pinky,
}

const DIGITS: [Digit; 5] = [Digit::Thumb, Digit::Index, Digit::Middle, Digit::Ring, Digit::Pinky];

/// A named joint's place in the body.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Hips,
    /// From the hips up (a biped's `Spine2` is the chest, where the arms hang).
    Spine(u8),
    Neck(u8),
    Head,
    HeadEnd,
    Tail(u8),
    Shoulder(Side),
    Arm(Side),
    ForeArm(Side),
    Hand(Side),
    /// Finger joints 1 (the knuckle) to 4 (the tip's end).
    Finger(Side, Digit, u8),
    /// A finger's (not the thumb's) metacarpal base: a hand's palm bones.
    Metacarpal(Side, Digit),
    UpLeg(Side),
    Leg(Side),
    Foot(Side),
    Toe(Side),
    /// A quadruped's front and hind legs' last joints (the hoof or paw's end).
    HandEnd(Side),
    ToeEnd(Side),
}

fn name_of(role: Role, scheme: Scheme, kind: BodyKind) -> String {
    let side = |s: Side| match (scheme, s) {
        (Scheme::Blender, Side::Left) => ".L",
        (Scheme::Blender, Side::Right) => ".R",
        (_, Side::Left) => "Left",
        (_, Side::Right) => "Right",
    };
    let numbered = |base: &str, k: u8, blender: &str| match scheme {
        Scheme::Blender if k == 0 => blender.to_string(),
        Scheme::Blender => format!("{blender}.{k:03}"),
        _ if k == 0 => base.to_string(),
        _ => format!("{base}{k}"),
    };
    // Mixamo, Unity and Blender spellings of each role.
    let limb = |s: Side, mixamo: &str, unity: &str, blender: &str| match scheme {
        Scheme::Mixamo => format!("{}{mixamo}", side(s)),
        Scheme::Unity => format!("{}{unity}", side(s)),
        Scheme::Blender => format!("{blender}{}", side(s)),
    };
    match role {
        Role::Hips => if scheme == Scheme::Blender { "hips" } else { "Hips" }.to_string(),
        Role::Spine(k) => match (scheme, kind) {
            (Scheme::Unity, BodyKind::Biped) => {
                ["Spine", "Chest", "UpperChest"][k.min(2) as usize].to_string()
            }
            (Scheme::Blender, BodyKind::Biped) if k == 2 => "chest".to_string(),
            _ => numbered("Spine", k, "spine"),
        },
        Role::Neck(k) => numbered("Neck", k, "neck"),
        Role::Head => if scheme == Scheme::Blender { "head" } else { "Head" }.to_string(),
        Role::HeadEnd => {
            if scheme == Scheme::Blender { "head_end" } else { "HeadTop_End" }.to_string()
        }
        Role::Tail(k) => numbered("Tail", k, "tail"),
        Role::Shoulder(s) => limb(s, "Shoulder", "Shoulder", "shoulder"),
        Role::Arm(s) => limb(s, "Arm", "UpperArm", "upper_arm"),
        Role::ForeArm(s) => limb(s, "ForeArm", "LowerArm", "forearm"),
        Role::Hand(s) => limb(s, "Hand", "Hand", "hand"),
        Role::Finger(s, d, k) => {
            let (mixamo, unity, blender) = match d {
                Digit::Thumb => ("Thumb", "Thumb", "thumb"),
                Digit::Index => ("Index", "Index", "f_index"),
                Digit::Middle => ("Middle", "Middle", "f_middle"),
                Digit::Ring => ("Ring", "Ring", "f_ring"),
                Digit::Pinky => ("Pinky", "Little", "f_pinky"),
            };
            let unity_k =
                ["Proximal", "Intermediate", "Distal", "Distal_End"][(k.clamp(1, 4) - 1) as usize];
            match scheme {
                Scheme::Mixamo => format!("{}Hand{mixamo}{k}", side(s)),
                Scheme::Unity => format!("{}{unity}{unity_k}", side(s)),
                Scheme::Blender => format!("{blender}.{k:02}{}", side(s)),
            }
        }
        Role::Metacarpal(s, d) => {
            let (mixamo, unity, k) = match d {
                // (The thumb's base is its first finger joint; named so only if asked.)
                Digit::Thumb => ("Thumb", "Thumb", 0),
                Digit::Index => ("Index", "Index", 1),
                Digit::Middle => ("Middle", "Middle", 2),
                Digit::Ring => ("Ring", "Ring", 3),
                Digit::Pinky => ("Pinky", "Little", 4),
            };
            match scheme {
                Scheme::Mixamo => format!("{}Hand{mixamo}Metacarpal", side(s)),
                Scheme::Unity => format!("{}{unity}Metacarpal", side(s)),
                // Rigify's palm bones, index to pinky.
                Scheme::Blender => format!("palm.{k:02}{}", side(s)),
            }
        }
        Role::UpLeg(s) => limb(s, "UpLeg", "UpperLeg", "thigh"),
        Role::Leg(s) => limb(s, "Leg", "LowerLeg", "shin"),
        Role::Foot(s) => limb(s, "Foot", "Foot", "foot"),
        Role::Toe(s) => limb(s, "ToeBase", "Toes", "toe"),
        Role::HandEnd(s) => limb(s, "Hand_End", "Hand_End", "hand_end"),
        Role::ToeEnd(s) => limb(s, "Toe_End", "Toes_End", "toe_end"),
    }
}

/// The joint tree as an undirected graph the naming can edit (merge, split, re-root),
/// positions normalised.
#[derive(Clone)]
struct Tree<'a> {
    /// The welded vertices (normalised).
    orig: &'a [Vec3],
    /// Each welded vertex's distance from its contracted place: the body's thickness there.
    radius: &'a [Real],
    /// The way a flat mesh (a cut-out) faces.
    flat: Option<Vec3>,
    pos: Vec<Vec3>,
    adj: Vec<BTreeSet<usize>>,
    vertices: Vec<Vec<u32>>,
    names: Vec<String>,
    volume: Vec<Real>,
    removed: Vec<bool>,
    /// The name each joint was given.
    role: Vec<Option<Role>>,
}

impl<'a> Tree<'a> {
    fn new(
        joints: &[Joint],
        orig: &'a [Vec3],
        radius: &'a [Real],
        flat: Option<Vec3>,
        norm: Normalization,
    ) -> Tree<'a> {
        let n = joints.len();
        let mut adj = vec![BTreeSet::new(); n];
        for (k, j) in joints.iter().enumerate() {
            if let Some(p) = j.parent {
                adj[k].insert(p as usize);
                adj[p as usize].insert(k);
            }
        }
        Tree {
            orig,
            radius,
            flat,
            pos: joints.iter().map(|j| norm.to_normalized(j.position)).collect(),
            adj,
            vertices: joints.iter().map(|j| j.vertices.clone()).collect(),
            names: joints.iter().map(|j| j.name.clone()).collect(),
            volume: joints.iter().map(|j| j.volume).collect(),
            removed: vec![false; n],
            role: vec![None; n],
        }
    }

    fn len(&self) -> usize {
        self.pos.len()
    }

    fn leaves(&self) -> Vec<usize> {
        (0..self.len()).filter(|&k| !self.removed[k] && self.adj[k].len() <= 1).collect()
    }

    /// Breadth-first parents from `from` (`usize::MAX` for `from` and unreachable joints).
    fn parents_from(&self, from: usize) -> Vec<usize> {
        self.breadth_first(from).1
    }

    /// The joints reached from `from` in breadth-first order, and each one's parent.
    fn breadth_first(&self, from: usize) -> (Vec<usize>, Vec<usize>) {
        let mut order = Vec::new();
        let mut parent = vec![usize::MAX; self.len()];
        let mut seen = vec![false; self.len()];
        seen[from] = true;
        let mut queue = VecDeque::from([from]);
        while let Some(a) = queue.pop_front() {
            order.push(a);
            for &b in &self.adj[a] {
                if !seen[b] {
                    seen[b] = true;
                    parent[b] = a;
                    queue.push_back(b);
                }
            }
        }
        (order, parent)
    }

    /// The joints from `a` to `b`, both included.
    fn path(&self, a: usize, b: usize) -> Vec<usize> {
        let parent = self.parents_from(a);
        let mut path = vec![b];
        let mut x = b;
        while x != a {
            x = parent[x];
            if x == usize::MAX {
                return Vec::new();
            }
            path.push(x);
        }
        path.reverse();
        path
    }

    /// The joint on all three paths between `a`, `b` and `c`.
    fn median(&self, a: usize, b: usize, c: usize) -> usize {
        let ab = self.path(a, b);
        let on: BTreeSet<usize> = ab.iter().copied().collect();
        // Walking from c towards a, the first joint on the path a–b.
        let parent = self.parents_from(a);
        let mut x = c;
        while !on.contains(&x) {
            x = parent[x];
        }
        x
    }

    fn arc(&self, path: &[usize]) -> Real {
        path.windows(2).map(|w| dist(self.pos[w[0]], self.pos[w[1]])).sum()
    }

    /// Merges `j` into `into` (a neighbour): its vertices and other neighbours go there.
    fn merge(&mut self, j: usize, into: usize) {
        let vs = std::mem::take(&mut self.vertices[j]);
        self.vertices[into].extend(vs);
        self.volume[into] += self.volume[j];
        let nbrs: Vec<usize> = self.adj[j].iter().copied().collect();
        for x in nbrs {
            self.adj[x].remove(&j);
            if x != into {
                self.adj[x].insert(into);
                self.adj[into].insert(x);
            }
        }
        self.adj[j].clear();
        self.removed[j] = true;
    }

    /// A new joint at `p` on the edge `a`–`b`.
    fn split(&mut self, a: usize, b: usize, p: Vec3) -> usize {
        let k = self.len();
        self.pos.push(p);
        self.adj.push(BTreeSet::from([a, b]));
        self.adj[a].remove(&b);
        self.adj[b].remove(&a);
        self.adj[a].insert(k);
        self.adj[b].insert(k);
        self.vertices.push(Vec::new());
        self.names.push(String::new());
        self.volume.push(0.0);
        self.removed.push(false);
        self.role.push(None);
        k
    }

    /// How thick the body is in `k`'s region: its vertices' median radius (0 for fewer
    /// than three vertices).
    fn thickness(&self, k: usize) -> Real {
        let mut r: Vec<Real> = self.vertices[k].iter().map(|&v| self.radius[v as usize]).collect();
        if r.len() < 3 {
            return 0.0;
        }
        let mid = r.len() / 2;
        *r.select_nth_unstable_by(mid, Real::total_cmp).1
    }

    /// The chain from `leaf` up to the joint before the first branching (leaf first), and
    /// that branching joint; `None` when the tree is one unbranched path.
    fn chain_to_branching(&self, leaf: usize) -> Option<(Vec<usize>, usize)> {
        let mut chain = vec![leaf];
        let mut prev = leaf;
        let mut x = *self.adj[leaf].iter().next()?;
        while self.adj[x].len() == 2 {
            chain.push(x);
            let next = *self.adj[x].iter().find(|&&b| b != prev)?;
            prev = x;
            x = next;
        }
        (self.adj[x].len() > 2).then_some((chain, x))
    }

    /// A new joint at `p` hanging from `parent`, standing for `vertices`.
    fn add(&mut self, parent: usize, p: Vec3, vertices: Vec<u32>, volume: Real) -> usize {
        let k = self.len();
        self.pos.push(p);
        self.adj.push(BTreeSet::from([parent]));
        self.adj[parent].insert(k);
        self.vertices.push(vertices);
        self.names.push(format!("joint_{k}"));
        self.volume.push(volume);
        self.removed.push(false);
        self.role.push(None);
        k
    }

    /// Hangs `child` (now a neighbour of `from`) from `to` instead.
    fn rehang(&mut self, child: usize, from: usize, to: usize) {
        self.adj[child].remove(&from);
        self.adj[from].remove(&child);
        self.adj[child].insert(to);
        self.adj[to].insert(child);
    }
}

/// The angle between a chain's bones into and out of `path[i]` (radians; 0 at the ends).
fn bend(tree: &Tree, path: &[usize], i: usize) -> Real {
    if i == 0 || i + 1 >= path.len() {
        return 0.0;
    }
    let a = sub(tree.pos[path[i]], tree.pos[path[i - 1]]);
    let b = sub(tree.pos[path[i + 1]], tree.pos[path[i]]);
    let (la, lb) = (norm(a), norm(b));
    if !(la > 0.0 && lb > 0.0) {
        return 0.0;
    }
    (dot(a, b) / (la * lb)).clamp(-1.0, 1.0).acos()
}

/// Where each name of a chain goes: one of the chain's joints, or a new joint at a
/// fraction of the chain's length.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Slot {
    Joint(usize),
    Split(Real),
}

/// Cost of a name without a joint of its own (a joint split off the chain).
const INSERT: Real = 0.3;
/// Cost of merging a joint away: this plus [`BEND_COST`] × its bend (radians), the bend
/// weighted down where its two bones together are under a quarter of the chain.
const MERGE: Real = 0.04;
const BEND_COST: Real = 0.5;

/// Aligns the chain `path` (joints after `base`; the last is the chain's end and takes the
/// last name) to names usually at `targets` (fractions of the chain's length from `base`,
/// increasing, the last 1): a monotone alignment minimising Σ |fraction − target| over
/// matched joints, `splits.insert` ([`INSERT`]) per name split in, [`MERGE`] +
/// `splits.bend_cost` ([`BEND_COST`]) × bend per joint merged away.
fn align(tree: &Tree, base: usize, path: &[usize], targets: &[Real], splits: Splits) -> Vec<Slot> {
    let insert = splits.insert;
    let m = path.len();
    let r = targets.len();
    let mut full = vec![base];
    full.extend_from_slice(path);
    let total = tree.arc(&full).max(1e-300);
    let mut t = Vec::with_capacity(m);
    let mut acc = 0.0;
    for w in full.windows(2) {
        acc += dist(tree.pos[w[0]], tree.pos[w[1]]);
        t.push(acc / total);
    }
    // A bend between short bones (the small joints of a hoof) counts for less.
    let merge_cost: Vec<Real> = (0..m)
        .map(|i| {
            let span = dist(tree.pos[full[i]], tree.pos[full[i + 1]])
                + full.get(i + 2).map_or(0.0, |&n| dist(tree.pos[full[i + 1]], tree.pos[n]));
            let weight = (span / (0.25 * total)).min(1.0);
            MERGE + splits.bend_cost * weight * bend(tree, &full, i + 1)
        })
        .collect();
    // dp[i][q]: the first i joints and the first q names placed. 0 merge, 1 match, 2 insert.
    let inf = Real::INFINITY;
    let mut dp = vec![vec![inf; r + 1]; m + 1];
    let mut how = vec![vec![0u8; r + 1]; m + 1];
    dp[0][0] = 0.0;
    for i in 0..=m {
        for q in 0..=r {
            let here = dp[i][q];
            if !here.is_finite() {
                continue;
            }
            // Merge joint i (never the chain's end).
            if i + 1 < m && here + merge_cost[i] < dp[i + 1][q] {
                dp[i + 1][q] = here + merge_cost[i];
                how[i + 1][q] = 0;
            }
            // Joint i takes name q (the end joint the last name, and only it).
            if i < m && q < r && (i + 1 == m) == (q + 1 == r) {
                let c = here + (t[i] - targets[q]).abs();
                if c < dp[i + 1][q + 1] {
                    dp[i + 1][q + 1] = c;
                    how[i + 1][q + 1] = 1;
                }
            }
            // Name q gets a joint split in (never the last name).
            if q + 1 < r && here + insert < dp[i][q + 1] {
                dp[i][q + 1] = here + insert;
                how[i][q + 1] = 2;
            }
        }
    }
    // Walk back.
    let mut slots = vec![Slot::Split(0.0); r];
    let (mut i, mut q) = (m, r);
    while i > 0 || q > 0 {
        match how[i][q] {
            0 => i -= 1,
            1 => {
                slots[q - 1] = Slot::Joint(i - 1);
                i -= 1;
                q -= 1;
            }
            _ => q -= 1,
        }
    }
    // A split name goes evenly between its matched neighbours' fractions (or, with
    // `splits.at_targets`, at its own where that lies between them).
    let frac = |s: &Slot| match *s {
        Slot::Joint(i) => t[i],
        Slot::Split(f) => f,
    };
    let mut q = 0;
    while q < r {
        if let Slot::Split(_) = slots[q] {
            let start = q;
            while q < r && matches!(slots[q], Slot::Split(_)) {
                q += 1;
            }
            let lo = if start == 0 { 0.0 } else { frac(&slots[start - 1]) };
            let hi = frac(&slots[q.min(r - 1)]);
            let count = (q - start + 1) as Real;
            let inside = targets[start..q].iter().all(|&x| x > lo && x < hi);
            for (k, s) in slots[start..q].iter_mut().enumerate() {
                *s = Slot::Split(if splits.at_targets && inside {
                    targets[start + k]
                } else {
                    lo + (hi - lo) * (k as Real + 1.0) / count
                });
            }
        } else {
            q += 1;
        }
    }
    slots.iter_mut().for_each(|s| {
        if let Slot::Joint(i) = *s {
            *s = Slot::Joint(path[i]);
        }
    });
    slots
}

/// Gives the chain `base` → `path` the names `roles` (placed at `targets`, see [`align`]):
/// merges the joints that match no name into the joint before them, splits joints in for
/// names without one, and hands the chain's vertices to the nearest of its new joints.
/// Returns the named joints (in chain order) and (merged, added) counts.
fn apply_chain(
    tree: &mut Tree,
    base: usize,
    path: &[usize],
    roles: &[Role],
    targets: &[Real],
) -> (Vec<usize>, u64, u64) {
    apply_chain_splitting(tree, base, path, roles, targets, Splits::USUAL)
}

/// How [`align`] splits names in: the cost of one, and whether it goes at its target.
#[derive(Clone, Copy)]
struct Splits {
    insert: Real,
    at_targets: bool,
    /// [`BEND_COST`].
    bend_cost: Real,
}

impl Splits {
    const USUAL: Splits = Splits { insert: INSERT, at_targets: false, bend_cost: BEND_COST };
    /// A hand's fingers: the contraction's joints along a finger are seldom its knuckles
    /// (the first often sits where the fingers' chains leave the palm), so only joints
    /// near a name's usual place keep it; the others are merged and the names split in
    /// where they usually are.
    const FINGER: Splits = Splits { insert: 0.02, at_targets: true, bend_cost: 0.0 };
}

/// [`apply_chain`] with [`Splits`].
fn apply_chain_splitting(
    tree: &mut Tree,
    base: usize,
    path: &[usize],
    roles: &[Role],
    targets: &[Real],
    splits: Splits,
) -> (Vec<usize>, u64, u64) {
    if path.is_empty() {
        return (Vec::new(), 0, 0);
    }
    let slots = align(tree, base, path, targets, splits);
    let mut full = vec![base];
    full.extend_from_slice(path);
    let total = tree.arc(&full).max(1e-300);
    // Points of the chain's polyline at a fraction of its length (computed before editing).
    let cum: Vec<Real> = std::iter::once(0.0)
        .chain(full.windows(2).scan(0.0, |acc, w| {
            *acc += dist(tree.pos[w[0]], tree.pos[w[1]]) / total;
            Some(*acc)
        }))
        .collect();
    let at = |f: Real, tree: &Tree| -> Vec3 {
        let i = cum.partition_point(|&c| c < f).clamp(1, full.len() - 1);
        let (a, b) = (tree.pos[full[i - 1]], tree.pos[full[i]]);
        let span = (cum[i] - cum[i - 1]).max(1e-300);
        let s = ((f - cum[i - 1]) / span).clamp(0.0, 1.0);
        add(a, scale(sub(b, a), s))
    };
    let kept: BTreeSet<usize> =
        slots.iter().filter_map(|s| if let Slot::Joint(j) = s { Some(*j) } else { None }).collect();
    // Merge every unmatched joint into the joint before it (walking down the chain, so
    // the one before is kept or already carries the merged ones).
    let mut merged = 0;
    let mut loose: BTreeSet<u32> = BTreeSet::new();
    let mut prev = base;
    for &j in path {
        if kept.contains(&j) {
            prev = j;
        } else {
            loose.extend(tree.vertices[j].iter().copied());
            tree.merge(j, prev);
            merged += 1;
        }
    }
    // Split in the missing names, in order along the (now shorter) chain.
    let mut named = Vec::with_capacity(roles.len());
    let mut added = 0;
    let mut last = base;
    let mut split = Vec::new();
    for (q, slot) in slots.iter().enumerate() {
        let j = match *slot {
            Slot::Joint(j) => j,
            Slot::Split(f) => {
                let p = at(f, tree);
                // The next matched joint down the chain is a neighbour of `last`.
                let next = slots[q + 1..]
                    .iter()
                    .find_map(|s| if let Slot::Joint(j) = s { Some(*j) } else { None })
                    .expect("the chain's end is always matched");
                added += 1;
                let k = tree.split(last, next, p);
                split.push(k);
                k
            }
        };
        tree.role[j] = Some(roles[q]);
        named.push(j);
        last = j;
    }
    // Vertices of merged joints go to the nearest joint of the chain (or its base), and a
    // split-in joint takes its neighbours' vertices that are nearer to it: regions stay
    // around their joints.
    let mut owners = vec![base];
    owners.extend_from_slice(&named);
    if !loose.is_empty() {
        for &o in &owners {
            tree.vertices[o].retain(|v| !loose.contains(v));
        }
        for &v in &loose {
            let p = orig_point(tree, v);
            let o = nearest(tree, &owners, p);
            tree.vertices[o].push(v);
        }
    }
    // (Not a vertex nearer to a third joint — the other front leg, where two legs were one
    // chain.)
    let live: Vec<usize> = (0..tree.len()).filter(|&j| !tree.removed[j]).collect();
    for &k in &split {
        let q = owners.iter().position(|&o| o == k).expect("a split joint is named");
        let mut taken = Vec::new();
        for &o in [owners[q - 1], owners[(q + 1).min(owners.len() - 1)]].iter() {
            let (pk, po) = (tree.pos[k], tree.pos[o]);
            let mut keep = Vec::new();
            for &v in &tree.vertices[o] {
                let p = orig_point(tree, v);
                let dk = dist(p, pk);
                if dk < dist(p, po)
                    && live.iter().all(|&j| j == k || j == o || dist(p, tree.pos[j]) >= dk)
                {
                    taken.push(v)
                } else {
                    keep.push(v)
                }
            }
            tree.vertices[o] = keep;
        }
        // (Added to what it holds already: merged joints' vertices nearest to it.)
        tree.vertices[k].extend(taken);
    }
    (named, merged, added)
}

fn orig_point(tree: &Tree, v: u32) -> Vec3 {
    tree.orig[v as usize]
}

fn nearest(tree: &Tree, among: &[usize], p: Vec3) -> usize {
    *among
        .iter()
        .min_by(|&&a, &&b| dist(tree.pos[a], p).total_cmp(&dist(tree.pos[b], p)))
        .expect("a chain has joints")
}

/// The facts a classification rests on.
struct Frame {
    up: Vec3,
    forward: Vec3,
}

impl Frame {
    fn left(&self) -> Vec3 {
        cross(self.up, self.forward)
    }
}

/// A classified body: its kind, fit, frame, and the chains to name.
struct Body {
    kind: BodyKind,
    confidence: Real,
    /// Tie-break between equally good fits: the arms' reach.
    reach: Real,
    frame: Frame,
    hips: usize,
    /// The joints where the arms (front legs) attach; for a biped the chest.
    chest: Option<usize>,
    /// (the joint the limb hangs from, its end, side, is it an arm / front leg)
    limbs: Vec<(usize, usize, Side, bool)>,
    head: Option<usize>,
    tail: Option<usize>,
    /// For each arm (biped), its hand joint and finger leaves.
    hands: Vec<(Side, usize, Vec<usize>)>,
}

fn unit(v: Vec3) -> Option<Vec3> {
    let l = norm(v);
    (l > 1e-12).then(|| scale(v, 1.0 / l))
}

/// `v` without its component along `up`.
fn level(v: Vec3, up: Vec3) -> Vec3 {
    sub(v, scale(up, dot(v, up)))
}

fn ratio(a: Real, b: Real) -> Real {
    if a.max(b) > 0.0 {
        a.min(b) / a.max(b)
    } else {
        0.0
    }
}

/// Maps x from [lo, hi] to [0, 1], clamped.
fn ramp(x: Real, lo: Real, hi: Real) -> Real {
    ((x - lo) / (hi - lo)).clamp(0.0, 1.0)
}

/// The mesh's extent along `up`.
fn extent(orig: &[Vec3], up: Vec3) -> (Real, Real) {
    orig.iter().fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), &p| {
        let h = dot(p, up);
        (lo.min(h), hi.max(h))
    })
}

/// Leaves in the lowest fifth of the body.
fn ground_leaves(tree: &Tree, up: Vec3, lo: Real, hi: Real) -> Vec<usize> {
    tree.leaves().into_iter().filter(|&k| dot(tree.pos[k], up) <= lo + 0.2 * (hi - lo)).collect()
}

/// Of `ground` leaves, the lowest of each foot: leaves joined by a path that stays in
/// the lowest fifth of the height (`h`: the height as a fraction) are toes of one foot. A
/// finely sampled foot may end in several leaves (smplx sampled 4× finer: its toes),
/// which made more than four ground leaves, no biped, and a body lying on its belly.
fn one_leaf_per_foot(tree: &Tree, mut ground: Vec<usize>, h: &dyn Fn(usize) -> Real) -> Vec<usize> {
    ground.sort_by(|&a, &b| h(a).total_cmp(&h(b)).then(a.cmp(&b)));
    let mut feet: Vec<usize> = Vec::new();
    for leaf in ground {
        let same_foot = |&f: &usize| tree.path(f, leaf).iter().all(|&k| h(k) <= 0.2);
        if !feet.iter().any(same_foot) {
            feet.push(leaf);
        }
    }
    feet
}

fn classify_biped(tree: &Tree, orig: &[Vec3], up: Vec3, lateral: Option<Vec3>) -> Option<Body> {
    let (lo, hi) = extent(orig, up);
    let height = hi - lo;
    if !(height > 0.0) {
        return None;
    }
    let h = |k: usize| (dot(tree.pos[k], up) - lo) / height;
    let mut ground = ground_leaves(tree, up, lo, hi);
    if ground.len() > 4 {
        ground = one_leaf_per_foot(tree, ground, &h);
    }
    if !(2..=4).contains(&ground.len()) {
        return None;
    }
    let leaves = tree.leaves();
    let weight =
        |ks: &[usize]| ks.iter().map(|&k| tree.vertices[k].len() as Real + 1.0).sum::<Real>();
    let mut best: Option<Body> = None;
    for (i, &a) in ground.iter().enumerate() {
        for &b in &ground[i + 1..] {
            // The hips: the joint between the feet from which the most of the body hangs.
            let legs = tree.path(a, b);
            let on_legs: BTreeSet<usize> = legs.iter().copied().collect();
            let mut hips = None;
            let mut heaviest = 0.0;
            for &x in &legs[1..legs.len() - 1] {
                let w: Real = tree.adj[x]
                    .iter()
                    .filter(|y| !on_legs.contains(y))
                    .map(|&y| weight(&beyond(tree, y, x)))
                    .sum();
                if w > heaviest {
                    heaviest = w;
                    hips = Some(x);
                }
            }
            let Some(hips) = hips else { continue };
            let (la, lb) = (tree.arc(&tree.path(hips, a)), tree.arc(&tree.path(hips, b)));
            let legs_first = [tree.path(hips, a)[1], tree.path(hips, b)[1]];
            let upper: BTreeSet<usize> = tree.adj[hips]
                .iter()
                .filter(|y| !on_legs.contains(y))
                .flat_map(|&y| beyond(tree, y, hips))
                .collect();
            let top_leaves: Vec<usize> =
                leaves.iter().copied().filter(|k| upper.contains(k)).collect();
            // The arms: two branches of one joint (the chest) that reach to opposite sides,
            // with more of the body (the head) above that joint.
            let mut seen = BTreeSet::new();
            for (p, &c1) in top_leaves.iter().enumerate() {
                for &c2 in &top_leaves[p + 1..] {
                    let chest = tree.median(c1, c2, hips);
                    if chest == c1 || chest == c2 || chest == hips {
                        continue;
                    }
                    let (p1, p2) = (tree.path(chest, c1), tree.path(chest, c2));
                    let (first1, first2) = (p1[1], p2[1]);
                    if !seen.insert((chest, first1.min(first2), first1.max(first2))) {
                        continue;
                    }
                    let far = |first: usize| {
                        beyond(tree, first, chest)
                            .into_iter()
                            .filter(|&k| tree.adj[k].len() <= 1)
                            .map(|k| (k, tree.arc(&tree.path(chest, k))))
                            .max_by(|x, y| x.1.total_cmp(&y.1))
                    };
                    let (Some((far1, reach1)), Some((far2, reach2))) = (far(first1), far(first2))
                    else {
                        continue;
                    };
                    let down = tree.path(chest, hips)[1];
                    let above: Vec<usize> = tree.adj[chest]
                        .iter()
                        .copied()
                        .filter(|&y| y != first1 && y != first2 && y != down)
                        .flat_map(|y| beyond(tree, y, chest))
                        .collect();
                    let Some(top) = above.iter().copied().max_by(|&x, &y| h(x).total_cmp(&h(y)))
                    else {
                        continue;
                    };
                    // Left and right: across the mirror plane, else across the arms' ends;
                    // hands and feet must be clearly apart on it.
                    let apart = |lat: Vec3| {
                        let side = |k: usize| dot(sub(tree.pos[k], tree.pos[hips]), lat);
                        let clear = 0.02 * height;
                        side(far1) * side(far2) < 0.0
                            && side(a) * side(b) < 0.0
                            && [far1, far2, a, b].iter().all(|&k| side(k).abs() >= clear)
                    };
                    let own = unit(level(sub(tree.pos[far1], tree.pos[far2]), up));
                    let Some(lat) = lateral.filter(|&l| apart(l)).or(own.filter(|&l| apart(l)))
                    else {
                        continue;
                    };
                    // A tail — any other branch at the hips — weighs less than the two
                    // legs together: a body lying on its front, whose legs hang from the
                    // chest as "legs", has its rear half for a "tail".
                    let up_trunk = tree.path(hips, chest)[1];
                    let tail = tree.adj[hips]
                        .iter()
                        .filter(|&&y| y != up_trunk && !on_legs.contains(&y))
                        .map(|&y| weight(&beyond(tree, y, hips)))
                        .fold(0.0, Real::max);
                    let leg_weight = weight(&beyond(tree, legs_first[0], hips))
                        + weight(&beyond(tree, legs_first[1], hips));
                    let conf = [
                        ramp(leg_weight / tail.max(1.0), 0.5, 1.0),
                        ramp(ratio(la, lb), 0.6, 0.9),
                        ramp(ratio(reach1, reach2), 0.5, 0.8),
                        ramp(h(hips), 0.15, 0.25) * ramp(0.85 - h(hips), 0.0, 0.1),
                        ramp(h(top) - h(chest), 0.0, 0.05),
                        ramp(h(chest) - h(hips), 0.05, 0.15),
                        if ground.len() == 2 { 1.0 } else { 0.7 },
                        ramp(reach1.min(reach2) / height, 0.1, 0.2),
                    ]
                    .into_iter()
                    .fold(1.0, Real::min);
                    let better = best.as_ref().is_none_or(|b| {
                        conf > b.confidence + 1e-9
                            || (conf > b.confidence - 1e-9 && reach1 + reach2 > b.reach + 1e-9)
                    });
                    if !better {
                        continue;
                    }
                    // Forward: the way the soles reach beyond the shins, else the way the
                    // head's vertices lie beyond the chest (both the mesh's, whichever way
                    // the collapse left the joints: the cartoon elephant's stumpy feet tell
                    // nothing, and the last bones of its feet pointed back in its soup),
                    // else the way the toes point (feet whose last bone is level), else the
                    // way the head leans over the chest, else the file's usual facing.
                    let Some(fwd_axis) = unit(cross(lat, up)) else { continue };
                    let toes: Real = [a, b]
                        .iter()
                        .map(|&leaf| {
                            let p = tree.path(hips, leaf);
                            let ankle = p[p.len().saturating_sub(2).max(1)];
                            let d = sub(tree.pos[leaf], tree.pos[ankle]);
                            match unit(d) {
                                Some(u) if norm(level(u, up)) >= 0.5 => dot(u, fwd_axis),
                                _ => 0.0,
                            }
                        })
                        .sum();
                    let lean = dot(sub(tree.pos[top], tree.pos[chest]), fwd_axis);
                    // The head's vertices (all above the chest but the arms): ahead of
                    // the chest, face, snout or trunk.
                    let head = if above.iter().any(|&k| !tree.vertices[k].is_empty()) {
                        let vs = above.iter().flat_map(|&k| &tree.vertices[k]);
                        let c = centroid(vs.map(|&v| tree.orig[v as usize]));
                        dot(sub(c, tree.pos[chest]), fwd_axis) / height
                    } else {
                        0.0
                    };
                    let soles = [a, b]
                        .iter()
                        .map(|&leaf| sole_ahead(tree, hips, leaf, up, height, fwd_axis))
                        .sum::<Real>()
                        / height;
                    let sign = if soles.abs() > AHEAD {
                        soles.signum()
                    } else if head.abs() > AHEAD {
                        head.signum()
                    } else if toes.abs() > 0.3 {
                        toes.signum()
                    } else if lean.abs() > 0.02 * height {
                        lean.signum()
                    } else if up[2].abs() > 0.5 {
                        -fwd_axis[1].signum()
                    } else if fwd_axis[2].abs() > 0.5 {
                        fwd_axis[2].signum()
                    } else {
                        fwd_axis[0].signum()
                    };
                    let frame = Frame {
                        up,
                        forward: scale(fwd_axis, if sign == 0.0 { 1.0 } else { sign }),
                    };
                    let left = frame.left();
                    let side_of = |k: usize| {
                        if dot(sub(tree.pos[k], tree.pos[hips]), left) > 0.0 {
                            Side::Left
                        } else {
                            Side::Right
                        }
                    };
                    let mut hands = Vec::new();
                    let mut limbs =
                        vec![(hips, a, side_of(a), false), (hips, b, side_of(b), false)];
                    for (first, far) in [(first1, far1), (first2, far2)] {
                        let (hand, fingers) = hand_of(tree, chest, first, far);
                        hands.push((side_of(far), hand, fingers));
                        limbs.push((chest, hand, side_of(far), true));
                    }
                    if limbs[0].2 == limbs[1].2 || limbs[2].2 == limbs[3].2 {
                        continue;
                    }
                    best = Some(Body {
                        kind: BodyKind::Biped,
                        confidence: conf,
                        reach: reach1 + reach2,
                        frame,
                        hips,
                        chest: Some(chest),
                        limbs,
                        head: Some(top),
                        tail: None,
                        hands,
                    });
                }
            }
        }
    }
    best
}

/// How far ahead (over the height) a biped's soles must reach beyond its shins, or its
/// head's vertices lie beyond its chest, to tell which way it faces.
const AHEAD: Real = 0.01;

/// How far (along `forward`) the sole of the leg from `hips` to `leaf` reaches ahead of
/// its shin: the centroid of the leg's vertices at most 3 % of the body's `height` above its
/// lowest one, less that of those 8–16 % above it (0 when either is empty). A foot
/// reaches forward of the ankle; the mesh says so whichever way the collapse left the
/// foot's last bone.
fn sole_ahead(
    tree: &Tree,
    hips: usize,
    leaf: usize,
    up: Vec3,
    height: Real,
    forward: Vec3,
) -> Real {
    let vs: Vec<Vec3> = beyond(tree, tree.path(hips, leaf)[1], hips)
        .into_iter()
        .flat_map(|k| &tree.vertices[k])
        .map(|&v| tree.orig[v as usize])
        .collect();
    let low = vs.iter().map(|&p| dot(p, up)).fold(Real::INFINITY, Real::min);
    let mean = |from: Real, to: Real| {
        let (mut sum, mut n) = (0.0, 0usize);
        for &p in &vs {
            let above = (dot(p, up) - low) / height;
            if (from..=to).contains(&above) {
                sum += dot(p, forward);
                n += 1;
            }
        }
        (n >= 3).then(|| sum / n as Real)
    };
    match (mean(0.0, 0.03), mean(0.08, 0.16)) {
        (Some(sole), Some(shin)) => sole - shin,
        _ => 0.0,
    }
}

/// The hand of the arm that leaves the spine at `attach` through `first` and reaches
/// farthest at `far`: the first joint along the arm where leaves in its outer part (the
/// last 40 % of its reach) branch off — the fingers — or the far leaf when none do.
fn hand_of(tree: &Tree, attach: usize, first: usize, far: usize) -> (usize, Vec<usize>) {
    let main = tree.path(attach, far);
    let reach = tree.arc(&main);
    let along: Vec<Real> = (0..main.len()).map(|i| tree.arc(&main[..=i])).collect();
    let index = |j: usize| main.iter().position(|&x| x == j);
    // Leaves of the arm's subtree.
    let parent = tree.parents_from(attach);
    let in_arm = |mut k: usize| {
        while k != attach && k != usize::MAX {
            if k == first {
                return true;
            }
            k = parent[k];
        }
        false
    };
    let mut fingers: Vec<(usize, usize)> = Vec::new(); // (leaf, where it leaves the main path)
    for leaf in tree.leaves() {
        if leaf == far || !in_arm(leaf) {
            continue;
        }
        let mut x = leaf;
        while index(x).is_none() {
            x = parent[x];
        }
        let i = index(x).unwrap();
        if along[i] >= 0.6 * reach {
            fingers.push((leaf, i));
        }
    }
    if fingers.is_empty() {
        return (far, Vec::new());
    }
    let i = fingers.iter().map(|f| f.1).min().unwrap();
    let mut leaves: Vec<usize> = fingers.into_iter().map(|f| f.0).collect();
    leaves.push(far);
    leaves.sort_unstable();
    (main[i], leaves)
}

/// The principal direction of `points` across `axis` (unit): the larger eigenvector of
/// their covariance in the plane normal to it (of a body's vertices across up: its length).
fn principal_across(points: &[Vec3], axis: Vec3) -> Option<Vec3> {
    let a = unit(level(if axis[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] }, axis))?;
    let b = cross(axis, a);
    let n = points.len().max(1) as Real;
    let (ma, mb) =
        points.iter().fold((0.0, 0.0), |(x, y), &p| (x + dot(p, a) / n, y + dot(p, b) / n));
    let (mut caa, mut cab, mut cbb) = (0.0, 0.0, 0.0);
    for &p in points {
        let (x, y) = (dot(p, a) - ma, dot(p, b) - mb);
        caa += x * x;
        cab += x * y;
        cbb += y * y;
    }
    // The larger eigenvector of [[caa, cab], [cab, cbb]].
    let theta = 0.5 * (2.0 * cab).atan2(caa - cbb);
    unit(add(scale(a, theta.cos()), scale(b, theta.sin())))
}

/// The joints reached from `from` without passing through `not`.
fn beyond(tree: &Tree, from: usize, not: usize) -> Vec<usize> {
    let mut seen = BTreeSet::from([not, from]);
    let mut out = vec![from];
    let mut i = 0;
    while i < out.len() {
        for &b in &tree.adj[out[i]] {
            if seen.insert(b) {
                out.push(b);
            }
        }
        i += 1;
    }
    out
}

/// The body's extent, measured once per classification: its lowest point and height along
/// `up`, its length along the long `axis`.
struct Span {
    up: Vec3,
    axis: Vec3,
    lo: Real,
    height: Real,
    length: Real,
}

impl Span {
    fn new(orig: &[Vec3], up: Vec3, axis: Vec3) -> Option<Span> {
        let (lo, hi) = extent(orig, up);
        let (alo, ahi) = extent(orig, axis);
        (hi - lo > 0.0).then_some(Span { up, axis, lo, height: hi - lo, length: ahi - alo })
    }

    /// `p`'s height above the lowest point, as a fraction of the height.
    fn h(&self, p: Vec3) -> Real {
        (dot(p, self.up) - self.lo) / self.height
    }
}

fn classify_quadruped(tree: &Tree, orig: &[Vec3], up: Vec3, lateral: Option<Vec3>) -> Option<Body> {
    if let Some(facing) = tree.flat.filter(|f| dot(*f, up).abs() < 0.3) {
        return classify_side_view(tree, orig, up, facing);
    }
    let axis = match lateral {
        Some(l) => unit(cross(l, up))?,
        None => principal_across(orig, up)?,
    };
    let span = Span::new(orig, up, axis)?;
    let h = |k: usize| span.h(tree.pos[k]);
    let mut ground = ground_leaves(tree, up, span.lo, span.lo + span.height);
    if ground.len() < 4 {
        return None;
    }
    ground.sort_by(|&a, &b| h(a).total_cmp(&h(b)));
    ground.truncate(8);
    let across = cross(up, axis);
    let mut best: Option<Body> = None;
    let g = ground.len();
    for i in 0..g {
        for j in i + 1..g {
            for k in j + 1..g {
                for l in k + 1..g {
                    let mut four = [ground[i], ground[j], ground[k], ground[l]];
                    four.sort_by(|&a, &b| {
                        dot(tree.pos[a], axis).total_cmp(&dot(tree.pos[b], axis))
                    });
                    let (r1, r2, f1, f2) = (four[0], four[1], four[2], four[3]);
                    let side = |k: usize| dot(tree.pos[k], across);
                    // Each pair straddles the four feet's middle across the body.
                    let mid = 0.25 * four.iter().map(|&k| side(k)).sum::<Real>();
                    if (side(r1) - mid) * (side(r2) - mid) >= 0.0
                        || (side(f1) - mid) * (side(f2) - mid) >= 0.0
                    {
                        continue;
                    }
                    let rear = tree.median(r1, r2, f1);
                    let front = tree.median(f1, f2, r1);
                    if rear == front
                        || [r1, r2, f1, f2].contains(&rear)
                        || [r1, r2, f1, f2].contains(&front)
                    {
                        continue;
                    }
                    if tree.path(rear, r1).contains(&front) || tree.path(front, f1).contains(&rear)
                    {
                        continue;
                    }
                    let Some(body) =
                        fit_quadruped(tree, &span, [rear, front], [&[r1, r2], &[f1, f2]])
                    else {
                        continue;
                    };
                    if best.as_ref().is_none_or(|b| body.confidence > b.confidence) {
                        best = Some(body);
                    }
                }
            }
        }
    }
    best
}

/// A quadruped drawn from the side: a flat mesh facing `facing` (square to up) shows one
/// leg of each pair (the alligator cut-out). Two ground leaves along the body, each at the
/// end of its own chain from a different junction, are its hind and front legs; they are
/// named on the side the mesh faces (its left when left = up × forward points the way the
/// mesh faces), the other side's names are absent.
fn classify_side_view(tree: &Tree, orig: &[Vec3], up: Vec3, facing: Vec3) -> Option<Body> {
    let axis = unit(cross(up, facing))?;
    let span = Span::new(orig, up, axis)?;
    let mut ground = ground_leaves(tree, up, span.lo, span.lo + span.height);
    let h = |k: usize| dot(tree.pos[k], up);
    ground.sort_by(|&a, &b| h(a).total_cmp(&h(b)));
    ground.truncate(8);
    let junction = |leaf: usize| tree.chain_to_branching(leaf).map(|(_, j)| j);
    let mut best: Option<Body> = None;
    for (i, &a) in ground.iter().enumerate() {
        for &b in &ground[i + 1..] {
            let (r, f) =
                if dot(tree.pos[a], axis) < dot(tree.pos[b], axis) { (a, b) } else { (b, a) };
            let (Some(rear), Some(front)) = (junction(r), junction(f)) else { continue };
            if rear == front {
                continue;
            }
            let Some(body) = fit_quadruped(tree, &span, [rear, front], [&[r], &[f]]) else {
                continue;
            };
            if best.as_ref().is_none_or(|x| body.confidence > x.confidence) {
                best = Some(body);
            }
        }
    }
    best
}

/// Where along an end of a quadruped its thickness is measured: the vertices this far from
/// the junction, as fractions of the farthest one's distance.
const BAND: (Real, Real) = (0.3, 0.7);

/// How well a quadruped fits with its rear and front junctions `at` (in that order along
/// `axis`) and the legs `feet` hanging from each (two each, or one each on a side view).
fn fit_quadruped(tree: &Tree, span: &Span, at: [usize; 2], feet: [&[usize]; 2]) -> Option<Body> {
    let [rear, front] = at;
    let Span { up, axis, length, .. } = *span;
    let h = |k: usize| span.h(tree.pos[k]);
    let spine = tree.path(rear, front);
    let on_spine: BTreeSet<usize> = spine.iter().copied().collect();
    let legs: Vec<(usize, usize)> =
        feet[0].iter().map(|&l| (rear, l)).chain(feet[1].iter().map(|&l| (front, l))).collect();
    let is_foot = |c: usize| legs.iter().any(|&(_, l)| l == c);
    // The ends beyond the junctions: the farthest other leaf attached there.
    let mut ends: [Option<(usize, Real)>; 2] = [None, None];
    for c in tree.leaves() {
        if is_foot(c) || on_spine.contains(&c) {
            continue;
        }
        let m = tree.median(c, rear, front);
        let e = if m == front {
            1
        } else if m == rear {
            0
        } else {
            continue;
        };
        let junction = at[e];
        let p = tree.path(junction, c);
        if legs.iter().any(|&(_, leaf)| tree.path(junction, leaf).get(1) == p.get(1)) {
            continue;
        }
        let reach = tree.arc(&p);
        if ends[e].is_none_or(|(_, r)| r < reach) {
            ends[e] = Some((c, reach));
        }
    }
    // The head is the thicker end: of the chains from each junction to its end (the
    // farthest leaf beyond it but the back and the legs), the thicker halfway along — the
    // median distance from where they contracted to (a head's radius; a tail is thin) of
    // the chain's vertices in the `BAND` of distances from the junction. Next to the
    // junction an end's joints may hold the body around it (a tail's first joint the
    // rump, a head's socket joint the whole head), at the far end a head's thin ears,
    // and other branches there may be stubs of the rump; so neither which joint holds
    // what decides it, nor do joints' places (a head may have one joint only, near the
    // face). Told by its thickest joint over all branches, the cat as a repaired soup
    // (its head held by its socket joint) and wuson cut into pieces (stubs off its rump)
    // were named facing their tails.
    let mass = |e: usize| {
        let Some((end, _)) = ends[e] else { return 0.0 };
        let junction = at[e];
        let pos = tree.pos[junction];
        let far: Vec<(Real, Real)> = tree.path(junction, end)[1..]
            .iter()
            .flat_map(|&k| &tree.vertices[k])
            .map(|&v| (dist(tree.orig[v as usize], pos), tree.radius[v as usize]))
            .collect();
        let reach = far.iter().map(|f| f.0).fold(0.0, Real::max);
        let mut band: Vec<Real> = far
            .iter()
            .filter(|f| f.0 >= BAND.0 * reach && f.0 <= BAND.1 * reach)
            .map(|f| f.1)
            .collect();
        if band.len() < 3 {
            return 0.0;
        }
        let mid = band.len() / 2;
        *band.select_nth_unstable_by(mid, Real::total_cmp).1
    };
    let (m0, m1) = (mass(0), mass(1));
    let head_at_front = m1 >= m0;
    // Ends alike (within 10 %) cannot tell the head from the tail.
    let telling = match m0.max(m1) {
        m if m > 0.0 => ramp(m / m0.min(m1), 1.1, 1.3),
        _ => 0.6,
    };
    let (hips, chest, hind, fore, head, tail) = if head_at_front {
        (rear, front, feet[0], feet[1], ends[1].map(|e| e.0), ends[0].map(|e| e.0))
    } else {
        (front, rear, feet[1], feet[0], ends[0].map(|e| e.0), ends[1].map(|e| e.0))
    };
    let forward = unit(level(sub(tree.pos[chest], tree.pos[hips]), up))?;
    let frame = Frame { up, forward };
    let left = frame.left();
    let sep = dot(sub(tree.pos[front], tree.pos[rear]), axis).abs() / length.max(1e-300);
    // A leg drops from its junction to its lowest joint (a paw's tip may curl up).
    let drop = |base: usize, leaf: usize| {
        let low = tree.path(base, leaf)[1..].iter().map(|&k| h(k)).fold(Real::INFINITY, Real::min);
        h(base) - low
    };
    // Each pair's drop is its shorter leg's. One pair stands under the body; the other may
    // reach forward or back (a stretching cat's front legs lie along the ground under a
    // lowered chest), but not up.
    let pair_drop =
        |e: usize| feet[e].iter().map(|&l| drop(at[e], l)).fold(Real::INFINITY, Real::min);
    let (d0, d1) = (pair_drop(0), pair_drop(1));
    // A pair's legs are about as long as each other.
    let pair_ratio = |e: usize| match feet[e] {
        [a, b] => ratio(tree.arc(&tree.path(at[e], *a)), tree.arc(&tree.path(at[e], *b))),
        _ => 1.0,
    };
    let conf = [
        ramp(sep, 0.05, 0.12),
        ramp(pair_ratio(0), 0.6, 0.9),
        ramp(pair_ratio(1), 0.6, 0.9),
        ramp(d0.max(d1), 0.1, 0.25),
        ramp(d0.min(d1), 0.02, 0.06),
        if head.is_some() { 1.0 } else { 0.6 },
        telling,
        // The back is level, not upright (that would be a biped's spine).
        ramp(norm(level(unit(sub(tree.pos[chest], tree.pos[hips]))?, up)), 0.5, 0.7),
    ];
    let confidence = conf.into_iter().fold(1.0, Real::min);
    // Of a pair, the leg farther to the body's left is the left one; a side view's legs
    // are on the side it faces.
    let sides = |pair: &[usize]| match *pair {
        [a, b] if dot(sub(tree.pos[a], tree.pos[b]), left) > 0.0 => vec![Side::Left, Side::Right],
        [_, _] => vec![Side::Right, Side::Left],
        _ => {
            let facing = tree.flat.unwrap_or(left);
            vec![if dot(facing, left) >= 0.0 { Side::Left } else { Side::Right }; pair.len()]
        }
    };
    let mut limbs = Vec::new();
    for (pair, base, arm) in [(hind, hips, false), (fore, chest, true)] {
        for (&leaf, side) in pair.iter().zip(sides(pair)) {
            limbs.push((base, leaf, side, arm));
        }
    }
    Some(Body {
        kind: BodyKind::Quadruped,
        confidence,
        reach: 0.0,
        frame,
        hips,
        chest: Some(chest),
        limbs,
        head,
        tail,
        hands: Vec::new(),
    })
}

/// How many times wider across the body than the other ground chains (their median) a
/// ground chain on the body's middle must be to be two legs modelled touching.
const FUSED_WIDTH: Real = 1.6;

/// Two legs modelled touching along their length (the stretching cat's front legs lie
/// side by side to the paws) contract to one chain on the body's middle, as wide across
/// the body as two legs. Such a ground chain — from its leaf to the first branching, at
/// least [`FUSED_WIDTH`] × as wide across as the other ground chains' median (the width
/// of its joints' vertices from the 10th to the 90th percentile), its middle within a
/// quarter of that width from the body's middle — is split into two chains, one on each
/// side: each joint's vertices go to the side they lie on, and each side's joint stands
/// at its vertices' mean across the body (along the chain it keeps the joint's place).
/// `across` is the mirror plane's normal when there is one, else level and square to the
/// body's long axis. Returns how many chains were split.
fn split_fused_legs(tree: &mut Tree, up: Vec3, lateral: Option<Vec3>) -> usize {
    let orig = tree.orig;
    let Some(across) = lateral.or_else(|| principal_across(orig, up).map(|a| cross(up, a))) else {
        return 0;
    };
    let (lo, hi) = extent(orig, up);
    let ground = ground_leaves(tree, up, lo, hi);
    if ground.len() < 3 {
        return 0;
    }
    let s = |v: u32| dot(orig[v as usize], across);
    // Vertices' spread across the body (10th to 90th percentile) and their middle (median).
    let spread = |vs: &mut dyn Iterator<Item = u32>| {
        let mut c: Vec<Real> = vs.map(s).collect();
        if c.len() < 8 {
            return None;
        }
        c.sort_by(Real::total_cmp);
        let q = |f: Real| c[((c.len() - 1) as Real * f).round() as usize];
        Some((q(0.9) - q(0.1), q(0.5)))
    };
    // A limb is as thick as its narrowest joint's region (the socket's is the hip's width);
    // its middle is all its vertices' median.
    let spread = |chain: &[usize]| {
        let width = chain
            .iter()
            .filter_map(|&k| spread(&mut tree.vertices[k].iter().copied()).map(|w| w.0))
            .fold(Real::INFINITY, Real::min);
        let (_, middle) =
            spread(&mut chain.iter().flat_map(|&k| tree.vertices[k].iter().copied()))?;
        Some((width, middle))
    };
    let chains: Vec<(Vec<usize>, usize, Real, Real)> = ground
        .iter()
        .filter_map(|&leaf| {
            let (chain, junction) = tree.chain_to_branching(leaf)?;
            let (width, middle) = spread(&chain)?;
            Some((chain, junction, width, middle))
        })
        .collect();
    if chains.len() < 3 {
        return 0;
    }
    let body_middle = orig.iter().map(|&p| dot(p, across)).sum::<Real>() / orig.len() as Real;
    let mut split = 0;
    for (i, (chain, junction, width, middle)) in chains.iter().enumerate() {
        let mut others: Vec<Real> =
            chains.iter().enumerate().filter(|&(j, _)| j != i).map(|(_, c)| c.2).collect();
        others.sort_by(Real::total_cmp);
        let typical = others[others.len() / 2];
        if !(*width >= FUSED_WIDTH * typical) || (middle - body_middle).abs() > 0.25 * width {
            continue;
        }
        // Each side's offset from the chain's middle: the mean of its vertices'.
        let offset = |near: bool| {
            let (sum, n) = chain
                .iter()
                .flat_map(|&k| tree.vertices[k].iter().map(|&v| s(v) - middle))
                .filter(|&d| (d >= 0.0) == near)
                .fold((0.0, 0usize), |(a, n), d| (a + d, n + 1));
            sum / n.max(1) as Real
        };
        let (dn, df) = (offset(true), offset(false));
        // A tip of a few vertices (a paw's last curl) is too small to split: it merges into
        // the joint before it.
        let mut chain = chain.clone();
        while chain.len() > 1 && tree.vertices[chain[0]].len() < 8 {
            tree.merge(chain[0], chain[1]);
            chain.remove(0);
        }
        // From the junction outwards: each joint keeps one side, a twin takes the other,
        // each moved across by its side's offset.
        let mut parent = *junction;
        for &k in chain.iter().rev() {
            let (near, far): (Vec<u32>, Vec<u32>) =
                tree.vertices[k].iter().partition(|&&v| s(v) >= *middle);
            let p = tree.pos[k];
            let volume = 0.5 * tree.volume[k];
            tree.pos[k] = add(p, scale(across, dn));
            tree.volume[k] = volume;
            tree.vertices[k] = near;
            let twin = tree.add(parent, add(p, scale(across, df)), far, volume);
            parent = twin;
        }
        split += 1;
    }
    split
}

/// A hand: a joint (the palm) with four or more branches that are fingers — chains of
/// two or more joints whose farthest leaves lie within 60° of their mean direction from
/// the palm, with lengths within a factor 3 of each other — and the palm and fingers hold
/// a good part of the mesh ([`MAX_BEYOND_HAND`]). The best fit: the palm and the fingers'
/// farthest leaves.
fn classify_hand(tree: &Tree) -> Option<HandFit> {
    let total: usize = tree.vertices.iter().map(Vec::len).sum();
    let mut best: Option<HandFit> = None;
    for q in 0..tree.len() {
        if tree.removed[q] || tree.adj[q].len() < 4 {
            continue;
        }
        // Each branch's farthest leaf, its direction and length.
        let dirs: Vec<(Vec3, Real, usize)> = tree.adj[q]
            .iter()
            .filter_map(|&first| {
                let part = beyond(tree, first, q);
                let (leaf, len) = part
                    .iter()
                    .filter(|&&k| tree.adj[k].len() <= 1)
                    .map(|&k| (k, tree.arc(&tree.path(q, k))))
                    .max_by(|x, y| x.1.total_cmp(&y.1))?;
                (tree.path(q, leaf).len() >= 3).then_some(())?;
                unit(sub(tree.pos[leaf], tree.pos[q])).map(|u| (u, len, leaf))
            })
            .collect();
        let mut chosen: Vec<usize> = (0..dirs.len()).collect();
        for _ in 0..3 {
            let Some(mean) = unit(chosen.iter().fold([0.0; 3], |m, &i| add(m, dirs[i].0))) else {
                break;
            };
            chosen = (0..dirs.len()).filter(|&i| dot(dirs[i].0, mean) >= 0.5).collect();
        }
        if chosen.len() < 4 {
            continue;
        }
        // The hand's far side (wrist, forearm: every branch but the fingers) holds at most
        // [`MAX_BEYOND_HAND`] of the mesh.
        let held = |leaf: usize| -> usize {
            let first = tree.path(q, leaf)[1];
            beyond(tree, first, q).iter().map(|&k| tree.vertices[k].len()).sum()
        };
        let in_hand: usize =
            tree.vertices[q].len() + chosen.iter().map(|&i| held(dirs[i].2)).sum::<usize>();
        if (total - in_hand.min(total)) as Real > MAX_BEYOND_HAND * total as Real {
            continue;
        }
        let (mn, mx) = chosen
            .iter()
            .fold((Real::INFINITY, 0.0 as Real), |(a, b), &i| (a.min(dirs[i].1), b.max(dirs[i].1)));
        let fit = ramp(mn / mx.max(1e-300), 0.2, 0.35);
        if best.as_ref().is_none_or(|b| fit > b.fit) {
            let fingers = chosen.iter().map(|&i| dirs[i].2).collect();
            best = Some(HandFit { fit, palm: q, fingers });
        }
    }
    best
}

/// The largest share of the mesh's vertices a hand's far side (its branches other than
/// the fingers: the wrist and forearm of a hand model) may hold. A body whose torso
/// collapsed askew (a diagonal chord from a hip to a shoulder) fits no biped, but its
/// hand still has five fingers: such a "hand" leaves the legs, the head and the other
/// arm beyond it — smpl_man subdivided once, 94 % of its vertices.
const MAX_BEYOND_HAND: Real = 0.75;

/// A tree that fits a hand: its palm joint and its fingers' leaves.
struct HandFit {
    fit: Real,
    palm: usize,
    fingers: Vec<usize>,
}

/// Merges into the palm `hand` every joint that several fingers' chains (to `leaves`)
/// share; returns how many.
fn merge_palm(tree: &mut Tree, hand: usize, leaves: &[usize]) -> u64 {
    let mut merged = 0;
    loop {
        let paths: Vec<Vec<usize>> = leaves.iter().map(|&l| tree.path(hand, l)).collect();
        let shared = paths.iter().find_map(|p| {
            let j = *p.get(1)?;
            (paths.iter().filter(|q| q.get(1) == Some(&j)).count() > 1 && !leaves.contains(&j))
                .then_some(j)
        });
        match shared {
            Some(j) => {
                tree.merge(j, hand);
                merged += 1;
            }
            None => return merged,
        }
    }
}

/// What [`name_skeleton`] made of the joints.
pub(crate) struct Named {
    pub joints: Vec<Joint>,
    /// Each old joint's new index (`u32::MAX` for a joint merged away).
    pub new_index: Vec<u32>,
    /// Mirrored pairs among the named joints (left, right), new indices.
    pub pairs: Vec<[u32; 2]>,
    pub report: BodyReport,
}

/// Below this fit the classification is not trusted (the joints keep generic names).
pub const MIN_CONFIDENCE: Real = 0.5;
/// An up direction the user did not give that is neither +y nor +z (upside down, on a
/// side) is taken only with at least this fit.
pub const UNUSUAL_UP_CONFIDENCE: Real = 0.95;
/// Trees with more joints or leaves than these are `other` without a search (the dev
/// meshes' skeletons have at most 56 joints and 22 leaves).
pub const MAX_JOINTS: usize = 600;
pub const MAX_LEAVES: usize = 80;

/// The mesh the joints' regions are over.
pub(crate) struct BodyMesh<'a> {
    /// The welded vertices, normalised.
    pub orig: &'a [Vec3],
    /// Each welded vertex's distance from its contracted place.
    pub radius: &'a [Real],
    /// The way the mesh faces when it is flat (a cut-out, every vertex in one plane).
    pub flat: Option<Vec3>,
    pub norm: Normalization,
    /// The welded triangles (trunk joints are centred in the body's cross-sections).
    pub tris: &'a [[u32; 3]],
}

/// Classifies `joints` (user units; regions over `mesh`) and, for a biped, quadruped or
/// hand, names them by `scheme` (see the module docs). `up` is the up axis (0..3) and
/// whether the file or the user gave it (else every axis direction is tried); `lateral`
/// the mirror plane's normal when the skeleton was made symmetric.
/// `None` when `choice` is [`KindChoice::None`].
pub(crate) fn name_skeleton(
    joints: Vec<Joint>,
    mesh: BodyMesh<'_>,
    up: (usize, bool),
    plane: Option<&MirrorPlane>,
    choice: KindChoice,
    scheme: Scheme,
) -> Result<Named, Vec<Joint>> {
    if choice == KindChoice::None || joints.len() < 3 {
        return Err(joints);
    }
    let BodyMesh { orig, radius, flat, norm, tris } = mesh;
    let tree = Tree::new(&joints, orig, radius, flat, norm);
    // The classifiers walk paths between pairs of leaves: a tree far larger than any body's
    // (a triangle soup's thousands of joints) is not a body, and is not searched.
    if joints.len() > MAX_JOINTS || tree.leaves().len() > MAX_LEAVES {
        drop(tree);
        return Ok(unnamed(joints, BodyKind::Other, 0.0, up.0));
    }
    let axis = |a: usize, s: Real| {
        let mut v = [0.0; 3];
        v[a] = s;
        v
    };
    let mut ups = vec![axis(up.0, 1.0)];
    if !up.1 {
        for a in [1, 2, 0] {
            for s in [1.0, -1.0] {
                if !(a == up.0 && s == 1.0) {
                    ups.push(axis(a, s));
                }
            }
        }
    }
    let search = |tree: &Tree| {
        let mut best: Option<Body> = None;
        for (i, &u) in ups.iter().enumerate() {
            let lateral = plane.map(|p| p.normal).filter(|n| dot(*n, u).abs() < 0.3);
            for kind in [BodyKind::Biped, BodyKind::Quadruped] {
                let wanted = match choice {
                    KindChoice::Auto => true,
                    KindChoice::Biped => kind == BodyKind::Biped,
                    KindChoice::Quadruped => kind == BodyKind::Quadruped,
                    KindChoice::None => false,
                };
                if !wanted {
                    continue;
                }
                let body = match kind {
                    BodyKind::Biped => classify_biped(tree, orig, u, lateral),
                    _ => classify_quadruped(tree, orig, u, lateral),
                };
                // Models are made standing on +y or +z; upside down or on a side only
                // when the body fits fully that way (a holed armadillo's proxy skeleton
                // fitted a biped lying on its back at 0.91).
                let usual = i == 0 || u[1] == 1.0 || u[2] == 1.0;
                let body = body.filter(|b| usual || b.confidence >= UNUSUAL_UP_CONFIDENCE);
                if let Some(b) = body {
                    if best.as_ref().is_none_or(|x| b.confidence > x.confidence) {
                        best = Some(b);
                    }
                }
            }
            // The given up direction wins when it fits well enough.
            if i == 0 && best.as_ref().is_some_and(|b| b.confidence >= MIN_CONFIDENCE) {
                break;
            }
        }
        best
    };
    let mut tree = tree;
    let mut best = search(&tree);
    // Two branchings a short bone apart (the arms off two neighbouring spine joints, the
    // legs off two joints of the pelvis) are one junction to an animator: when the tree as
    // it is fits no body, they are merged and the search runs again.
    let mut merged = None;
    if best.as_ref().is_none_or(|b| b.confidence < MIN_CONFIDENCE) {
        let mut m = tree.clone();
        if merge_close_junctions(&mut m, JUNCTION_GAP) > 0 {
            if let Some(b) = search(&m) {
                if best.as_ref().is_none_or(|x| b.confidence > x.confidence) {
                    best = Some(b);
                    tree = m.clone();
                }
            }
            merged = Some(m);
        }
    }
    // Two legs modelled touching are one wide chain: when still no body fits, such chains
    // are split in two (in the tree as it is, then with close branchings merged) and the
    // search runs again.
    let mut fused = 0;
    let mut chosen = None;
    if choice != KindChoice::Biped && best.as_ref().is_none_or(|b| b.confidence < MIN_CONFIDENCE) {
        'trees: for base in std::iter::once(&tree).chain(merged.as_ref()) {
            for &u in &ups {
                let mut split = base.clone();
                let lateral = plane.map(|p| p.normal).filter(|n| dot(*n, u).abs() < 0.3);
                let n = split_fused_legs(&mut split, u, lateral);
                if n == 0 {
                    continue;
                }
                let Some(b) = search(&split).filter(|b| b.kind == BodyKind::Quadruped) else {
                    continue;
                };
                if best.as_ref().is_none_or(|x| b.confidence > x.confidence) {
                    let done = b.confidence >= MIN_CONFIDENCE;
                    best = Some(b);
                    fused = n as u64;
                    chosen = Some(split);
                    if done {
                        break 'trees;
                    }
                }
            }
        }
    }
    if let Some(split) = chosen {
        tree = split;
    }
    // A trunk collapsed into one node — every limb off one hub: which way the collapse of
    // the torso's medial sheet goes turns on moves of 1e-4 of the diagonal — is a hips
    // and a chest to an animator. When still no body fits, the joint with the most
    // branches (five or more) is split in two at each gap between its branches along
    // each up direction in turn, and the search runs again; the first split that fits a
    // body well enough is kept.
    let mut hubs = 0;
    if best.as_ref().is_none_or(|b| b.confidence < MIN_CONFIDENCE) {
        let mut found = None;
        'hubs: for base in std::iter::once(&tree).chain(merged.as_ref()) {
            for &u in &ups {
                for split in hub_splits(base, u) {
                    let Some(b) = search(&split).filter(|b| b.confidence >= MIN_CONFIDENCE) else {
                        continue;
                    };
                    best = Some(b);
                    hubs = 1;
                    found = Some(split);
                    break 'hubs;
                }
            }
        }
        if let Some(split) = found {
            tree = split;
        }
    }
    let forced = choice != KindChoice::Auto;
    let body = match best.filter(|b| forced || b.confidence >= MIN_CONFIDENCE) {
        Some(b) => b,
        None => {
            if let Some(hand) = classify_hand(&tree).filter(|h| h.fit >= MIN_CONFIDENCE) {
                let fit = hand.fit;
                return Ok(match apply_hand(tree, hand, norm, scheme, up.0, tris) {
                    Some(named) => named,
                    None => unnamed(joints, BodyKind::Hand, fit, up.0),
                });
            }
            drop(tree);
            return Ok(unnamed(joints, BodyKind::Other, 0.0, up.0));
        }
    };
    let mut named = apply(tree, body, norm, scheme, plane, tris);
    named.report.split = fused;
    named.report.hubs_split = hubs;
    Ok(named)
}

/// Fewest branches of a hub that [`hub_splits`] splits.
const HUB_BRANCHES: usize = 5;

/// The joint with the most neighbours ([`HUB_BRANCHES`] or more; the most vertices among
/// equals) split in two along `up`, once at each gap of at least [`HUB_GAP`] between its
/// neighbours sorted by height above it: the joint keeps the lower neighbours and the
/// vertices of its region below the gap's middle, a new joint above takes the upper ones
/// and the rest; both stand on the line through the hub along `up`, at the heights of
/// the nearest branch on their side. None if there is no such joint.
fn hub_splits<'a>(tree: &Tree<'a>, up: Vec3) -> Vec<Tree<'a>> {
    let hub = (0..tree.len())
        .filter(|&x| !tree.removed[x] && tree.adj[x].len() >= HUB_BRANCHES)
        .max_by_key(|&x| (tree.adj[x].len(), tree.vertices[x].len(), std::cmp::Reverse(x)));
    let Some(x) = hub else { return Vec::new() };
    let at = tree.pos[x];
    let h = |p: Vec3| dot(sub(p, at), up);
    let mut around: Vec<(Real, usize)> = tree.adj[x].iter().map(|&y| (h(tree.pos[y]), y)).collect();
    around.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut out = Vec::new();
    for k in 0..around.len() - 1 {
        if around[k + 1].0 - around[k].0 < HUB_GAP {
            continue;
        }
        let middle = 0.5 * (around[k].0 + around[k + 1].0);
        let mut t = tree.clone();
        let (low, high): (Vec<u32>, Vec<u32>) =
            t.vertices[x].iter().partition(|&&v| h(t.orig[v as usize]) < middle);
        let volume = 0.5 * t.volume[x];
        // Both joints on the line through the hub along `up` (the hub stands in the
        // trunk's middle), the lower at the height of the highest branch below the gap
        // (the legs' tops), the upper at the lowest above it (the arms'). (At their
        // vertices' mean heights instead, 17 of 20 moved test_animations were bipeds,
        // against 18.)
        let (lo, hi) = (around[k].0, around[k + 1].0);
        let upper_at = add(at, scale(up, hi));
        t.pos[x] = add(at, scale(up, lo));
        t.volume[x] = volume;
        t.vertices[x] = low;
        let top = t.add(x, upper_at, high, volume);
        for &(_, y) in &around[k + 1..] {
            t.rehang(y, x, top);
        }
        out.push(t);
    }
    out
}

/// The least gap (normalised) between a hub's lower and upper branches that
/// [`hub_splits`] splits at.
const HUB_GAP: Real = 0.05;

/// Branchings at most this far apart (normalised: a fraction of the diagonal) count as
/// one junction when the tree as it is fits no body.
const JUNCTION_GAP: Real = 0.05;

/// Merges every pair of neighbouring branchings (three or more neighbours each) at most
/// `gap` apart, the one with fewer vertices into the other; returns how many merged.
fn merge_close_junctions(tree: &mut Tree, gap: Real) -> usize {
    let mut merged = 0;
    loop {
        let pair = (0..tree.len())
            .filter(|&x| !tree.removed[x] && tree.adj[x].len() >= 3)
            .flat_map(|x| tree.adj[x].iter().map(move |&y| (x, y)))
            .filter(|&(x, y)| x < y && tree.adj[y].len() >= 3)
            .map(|(x, y)| (x, y, dist(tree.pos[x], tree.pos[y])))
            .filter(|&(_, _, d)| d <= gap)
            .min_by(|a, b| a.2.total_cmp(&b.2).then((a.0, a.1).cmp(&(b.0, b.1))));
        let Some((x, y, _)) = pair else { return merged };
        let (from, into) =
            if tree.vertices[x].len() < tree.vertices[y].len() { (x, y) } else { (y, x) };
        tree.merge(from, into);
        merged += 1;
    }
}

/// Where a hand's finger joints usually are, as fractions of the chain from the wrist to
/// the tip's end: the metacarpal's base, the knuckle, the middle and the last joint, the
/// tip's end. From segment lengths as fractions of the hand's length (Buchholz, Armstrong
/// and Goldstein 1992; middle finger: carpometacarpal joint 0.07 from the wrist,
/// metacarpal 0.373, phalanges 0.277, 0.170, 0.108; index and little finger alike within
/// 0.02).
const FINGER_AT: [Real; 5] = [0.075, 0.46, 0.73, 0.89, 1.0];
/// The thumb's: the carpometacarpal joint, the knuckle, the joint, the tip's end
/// (the same source: 0.1 from the wrist, metacarpal 0.251, phalanges 0.196 and 0.158).
const THUMB_AT: [Real; 4] = [0.14, 0.5, 0.78, 1.0];

/// Names a hand on its own (see [`HandFit`]) and roots it at the wrist. Joints the
/// fingers share are merged into the palm joint, which becomes the wrist (`Hand`): moved
/// to the wrist's end of its region when nothing else hangs from it (else the longest
/// other branch, a forearm, leads to the root). The fingers fan out across the hand; the
/// thumb is the fan's end that points farther from the other fingers, then index, middle,
/// ring and pinky; each finger gets a metacarpal and four joints at [`FINGER_AT`], the
/// thumb four at [`THUMB_AT`]. The side follows from where the palm faces — where the
/// thumb stands out of the fingers' fan and the fingers curl to: a left hand's palm faces
/// fingers × thumb. `None` (the joints keep generic names) when fewer than four fingers
/// or no directions come out.
fn apply_hand(
    mut tree: Tree<'_>,
    hand: HandFit,
    norm: Normalization,
    scheme: Scheme,
    up: usize,
    tris: &[[u32; 3]],
) -> Option<Named> {
    let old_n = tree.len();
    let palm = hand.palm;
    let base = tree.pos[palm];
    let chain = |tree: &Tree, l: usize| tree.path(palm, l)[1..].to_vec();
    let length = |tree: &Tree, l: usize| tree.arc(&tree.path(palm, l));
    let dir = |tree: &Tree, l: usize| unit(sub(tree.pos[l], base)).unwrap_or([0.0; 3]);
    let mean_dir =
        |tree: &Tree, ls: &[usize]| unit(ls.iter().fold([0.0; 3], |m, &l| add(m, dir(tree, l))));
    // Every branch's farthest leaf. Fingers outside the classifier's cone (a pinky spread
    // wide) join while they point no farther back than sideways and are not short; an
    // arm points back.
    let seed = mean_dir(&tree, &hand.fingers)?;
    let mut branches: Vec<(usize, Real)> = tree.adj[palm]
        .iter()
        .filter_map(|&first| {
            beyond(&tree, first, palm)
                .into_iter()
                .filter(|&k| tree.adj[k].len() <= 1)
                .map(|k| (k, length(&tree, k)))
                .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
        })
        .collect();
    branches.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let mut leaves: Vec<usize> =
        branches.iter().map(|b| b.0).filter(|l| hand.fingers.contains(l)).take(5).collect();
    let longest =
        branches.iter().filter(|b| leaves.contains(&b.0)).map(|b| b.1).fold(0.0, Real::max);
    for &(l, len) in &branches {
        if leaves.len() < 5
            && !leaves.contains(&l)
            && dot(dir(&tree, l), seed) > -0.6
            && len >= 0.3 * longest
        {
            leaves.push(l);
        }
    }
    if leaves.len() < 4 {
        return None;
    }
    let along = mean_dir(&tree, &leaves)?;
    let arm = branches
        .iter()
        .find(|&&(l, len)| {
            !leaves.contains(&l) && dot(dir(&tree, l), along) < -0.6 && len > 0.5 * longest
        })
        .map(|b| b.0);
    let mut merged = merge_palm(&mut tree, palm, &leaves);
    let mut added = 0;
    // Each finger's place: the mean of its chain's joints; across the hand: the direction
    // the fingers fan out in (the principal one of their places across `along`).
    let places: Vec<Vec3> = leaves
        .iter()
        .map(|&l| {
            let c = chain(&tree, l);
            let m = c.iter().fold([0.0; 3], |m, &k| add(m, tree.pos[k]));
            sub(scale(m, 1.0 / c.len() as Real), base)
        })
        .collect();
    let mut across = principal_across(&places, along)?;
    // The thumb is the one of the fan's two ends that points farther from the other
    // fingers (a thumb always diverges); `across` points to it.
    let mut order: Vec<usize> = (0..leaves.len()).collect();
    order.sort_by(|&x, &y| {
        dot(places[x], across).total_cmp(&dot(places[y], across)).then(x.cmp(&y))
    });
    let away = |tree: &Tree, i: usize| {
        let rest: Vec<usize> = leaves.iter().copied().filter(|&k| k != leaves[i]).collect();
        mean_dir(tree, &rest).map_or(1.0, |m| dot(dir(tree, leaves[i]), m))
    };
    let (first, last) = (order[0], order[order.len() - 1]);
    if away(&tree, first) < away(&tree, last) {
        across = scale(across, -1.0);
        order.reverse();
    }
    let (t, fan) = order.split_last()?;
    let thumb = leaves[*t];
    // Index to pinky from the thumb's side.
    let others: Vec<usize> = fan.iter().rev().map(|&i| leaves[i]).collect();
    let rest = fan.iter().fold([0.0; 3], |m, &i| add(m, places[i]));
    let thumb_at = sub(places[*t], scale(rest, 1.0 / fan.len() as Real));
    // The palm faces where the thumb stands out of the fingers' fan and the fingers curl
    // to; a left hand's palm faces along × across.
    let normal = cross(along, across);
    let curl: Real = others
        .iter()
        .map(|&l| {
            let c = chain(&tree, l);
            dot(sub(tree.pos[l], tree.pos[c[0]]), normal)
        })
        .sum::<Real>()
        / others.len() as Real;
    let palm_side = dot(thumb_at, normal) + curl;
    let side = if palm_side >= 0.0 { Side::Left } else { Side::Right };
    // The wrist.
    let root = match arm {
        Some(end) => {
            // The wrist where the hand stops narrowing towards the forearm: the palm joint
            // moves there, taking the forearm's joints before it.
            if let Some(w) = wrist_section(tree.orig, tris, base, along) {
                // From the palm along the forearm, while in front of the wrist (each one a
                // neighbour of the palm joint when it is merged).
                let path = tree.path(palm, end);
                for &j in path.iter().skip(1).take(path.len().saturating_sub(2)) {
                    if dot(sub(tree.pos[j], w), along) <= 0.0 {
                        break;
                    }
                    tree.merge(j, palm);
                    merged += 1;
                }
                tree.pos[palm] = w;
            }
            end
        }
        None => match wrist_section(tree.orig, tris, base, along) {
            Some(w) => {
                tree.pos[palm] = w;
                palm
            }
            None => {
                // The palm's part behind the joint is a tube from the joint to the wrist's end:
                // its vertices' mean depth is half the way there (also where the end is cut at
                // a slant). The joint moves back along the fingers' direction (it is centred).
                let behind: Vec<Vec3> = tree.vertices[palm]
                    .iter()
                    .map(|&v| sub(tree.orig[v as usize], base))
                    .filter(|&d| dot(d, along) < 0.0)
                    .collect();
                if behind.len() >= 3 {
                    let c = scale(
                        behind.iter().fold([0.0; 3], |m, &d| add(m, d)),
                        1.0 / behind.len() as Real,
                    );
                    let depth = 2.0 * dot(c, along);
                    tree.pos[palm] = add(base, scale(along, depth));
                }
                palm
            }
        },
    };
    tree.role[palm] = Some(Role::Hand(side));
    let digits = std::iter::once(thumb).chain(others.iter().copied());
    for (d, leaf) in digits.enumerate() {
        let digit = DIGITS[d];
        let targets: &[Real] = if digit == Digit::Thumb { &THUMB_AT } else { &FINGER_AT };
        let metacarpal = (digit != Digit::Thumb).then_some(Role::Metacarpal(side, digit));
        let roles: Vec<Role> =
            metacarpal.into_iter().chain((1..=4).map(|k| Role::Finger(side, digit, k))).collect();
        let path = chain(&tree, leaf);
        let (_, m, a) =
            apply_chain_splitting(&mut tree, palm, &path, &roles, targets, Splits::FINGER);
        merged += m;
        added += a;
    }
    let mut up_v = [0.0; 3];
    up_v[up] = 1.0;
    // The hand faces where its palm does (across up, as a body's facing is): the bind
    // frames of fingers along up roll about it, so that they curl about their x axes.
    let palm_faces = scale(normal, if palm_side >= 0.0 { 1.0 } else { -1.0 });
    let report = BodyReport {
        kind: BodyKind::Hand,
        confidence: hand.fit,
        up: up_v,
        forward: unit(level(palm_faces, up_v)).unwrap_or(palm_faces),
        scheme: scheme.name().to_string(),
        merged,
        added,
        split: 0,
        hubs_split: 0,
    };
    Some(finish(tree, old_n, root, norm, scheme, report))
}

/// `joints` as they are, with a report of their kind (not named) and the up axis `up`.
fn unnamed(joints: Vec<Joint>, kind: BodyKind, confidence: Real, up: usize) -> Named {
    let mut up_v = [0.0; 3];
    up_v[up] = 1.0;
    let report = BodyReport {
        kind,
        confidence,
        up: up_v,
        forward: [0.0; 3],
        scheme: String::new(),
        merged: 0,
        added: 0,
        split: 0,
        hubs_split: 0,
    };
    let new_index = (0..joints.len() as u32).collect();
    Named { joints, new_index, pairs: Vec::new(), report }
}

/// Names the chains of a classified body, re-roots at the hips, numbers breadth first.
fn apply(
    mut tree: Tree<'_>,
    body: Body,
    norm: Normalization,
    scheme: Scheme,
    plane: Option<&MirrorPlane>,
    tris: &[[u32; 3]],
) -> Named {
    let old_n = tree.len();
    let (mut merged, mut added) = (0u64, 0u64);
    macro_rules! count {
        ($chain:expr) => {{
            let (_, m, a) = $chain;
            merged += m;
            added += a;
        }};
    }
    let hips = body.hips;
    let chest = body.chest.unwrap_or(hips);
    let forward = body.frame.forward;
    let up = body.frame.up;
    let biped = body.kind == BodyKind::Biped;
    // Arms hang from the chest (an arm that forked off lower down is hung there).
    for &(attach, end, _, arm) in &body.limbs {
        if arm && attach != chest {
            let first = tree.path(attach, end)[1];
            tree.rehang(first, attach, chest);
        }
    }
    // Fingers: joints shared by several fingers' chains are the palm (merged into the
    // hand); the thumb is the finger reaching farthest forward, then index to pinky.
    for (side, hand, leaves) in &body.hands {
        let (side, hand) = (*side, *hand);
        merged += merge_palm(&mut tree, hand, leaves);
        let mut fingers: Vec<(usize, Real)> =
            leaves.iter().map(|&l| (l, dot(sub(tree.pos[l], tree.pos[hand]), forward))).collect();
        fingers.sort_by(|a, b| b.1.total_cmp(&a.1));
        for (d, &(leaf, _)) in fingers.iter().take(5).enumerate() {
            let path: Vec<usize> = tree.path(hand, leaf)[1..].to_vec();
            let digit = DIGITS[d];
            let (roles, targets): (Vec<Role>, &[Real]) = if path.len() >= 4 {
                ((1..=4).map(|k| Role::Finger(side, digit, k)).collect(), &[0.5, 0.73, 0.87, 1.0])
            } else {
                ((1..=3).map(|k| Role::Finger(side, digit, k)).collect(), &[0.5, 0.75, 1.0])
            };
            count!(apply_chain(&mut tree, hand, &path, &roles, targets));
        }
    }
    // Limbs.
    for &(_, end, side, arm) in &body.limbs {
        let base = if arm { chest } else { hips };
        let path: Vec<usize> = tree.path(base, end)[1..].to_vec();
        let (shoulder, arm_, fore, hand) =
            (Role::Shoulder(side), Role::Arm(side), Role::ForeArm(side), Role::Hand(side));
        if arm && biped {
            let roles = [shoulder, arm_, fore, hand];
            count!(apply_chain(&mut tree, base, &path, &roles, &[0.08, 0.25, 0.62, 1.0]));
            continue;
        }
        if arm {
            // Scapula, elbow, knee (carpus), fetlock, the hoof's end.
            let roles = [shoulder, arm_, fore, hand, Role::HandEnd(side)];
            count!(apply_chain(&mut tree, base, &path, &roles, &[0.1, 0.3, 0.6, 0.85, 1.0]));
            continue;
        }
        if !biped {
            // Hip, stifle, hock, fetlock, the hoof's end.
            let roles = [
                Role::UpLeg(side),
                Role::Leg(side),
                Role::Foot(side),
                Role::Toe(side),
                Role::ToeEnd(side),
            ];
            count!(apply_chain(&mut tree, base, &path, &roles, &[0.1, 0.4, 0.7, 0.85, 1.0]));
            continue;
        }
        let prev = if path.len() >= 2 { path[path.len() - 2] } else { base };
        let steep = unit(sub(tree.pos[end], tree.pos[prev])).is_none_or(|d| dot(d, up).abs() > 0.7);
        if biped && steep {
            // The chain ends at the ankle: the foot's front part becomes the toe.
            let roles = [Role::UpLeg(side), Role::Leg(side), Role::Foot(side)];
            count!(apply_chain(&mut tree, base, &path, &roles, &[0.1, 0.55, 1.0]));
            let fwd = |v: u32| dot(sub(tree.orig[v as usize], tree.pos[end]), forward);
            let reach = tree.vertices[end].iter().map(|&v| fwd(v)).fold(0.0, Real::max);
            let (front, heel): (Vec<u32>, Vec<u32>) =
                tree.vertices[end].iter().partition(|&&v| fwd(v) > 0.5 * reach);
            if reach > 0.01 && front.len() >= 3 {
                let c = front.iter().fold([0.0; 3], |s, &v| add(s, tree.orig[v as usize]));
                let mut c = scale(c, 1.0 / front.len() as Real);
                // A foot on the mirror plane (a flat figure, symmetric front to back) keeps
                // its toe on the plane too.
                if let Some(p) =
                    plane.filter(|p| p.side(tree.pos[end]).abs() < crate::symmetry::CENTRAL)
                {
                    c = sub(c, scale(p.normal, p.side(c)));
                }
                // Level with the ankle's height above the sole, in front of it.
                tree.vertices[end] = heel;
                let k = tree.add(end, c, front, 0.0);
                tree.role[k] = Some(Role::Toe(side));
                added += 1;
            }
        } else {
            let roles = [Role::UpLeg(side), Role::Leg(side), Role::Foot(side), Role::Toe(side)];
            let targets: &[Real] =
                if biped { &[0.09, 0.44, 0.86, 1.0] } else { &[0.1, 0.4, 0.75, 1.0] };
            count!(apply_chain(&mut tree, base, &path, &roles, targets));
        }
    }
    // Spine, neck and head, tail.
    let spine: Vec<usize> = tree.path(hips, chest)[1..].to_vec();
    if biped {
        if !spine.is_empty() {
            let roles = [Role::Spine(0), Role::Spine(1), Role::Spine(2)];
            count!(apply_chain(&mut tree, hips, &spine, &roles, &[1.0 / 3.0, 2.0 / 3.0, 1.0]));
        }
        if let Some(head) = body.head {
            let neck: Vec<usize> = tree.path(chest, head)[1..].to_vec();
            if tree.adj[head].len() <= 1 {
                let roles = [Role::Neck(0), Role::Head, Role::HeadEnd];
                count!(apply_chain(&mut tree, chest, &neck, &roles, &[0.3, 0.6, 1.0]));
            } else {
                // Ears, a jaw or a trunk branch off the head: it is the chain's end, and
                // the crown gets the head's end (on the axis from the neck) with the head's
                // vertices in its upper half.
                let (named, m, a) =
                    apply_chain(&mut tree, chest, &neck, &[Role::Neck(0), Role::Head], &[0.5, 1.0]);
                merged += m;
                added += a;
                let head = named.last().copied().unwrap_or(chest);
                let below = if named.len() >= 2 { named[named.len() - 2] } else { chest };
                if let Some(d) = unit(sub(tree.pos[head], tree.pos[below])) {
                    let h = |v: u32| dot(sub(tree.orig[v as usize], tree.pos[head]), d);
                    let reach = tree.vertices[head].iter().map(|&v| h(v)).fold(0.0, Real::max);
                    let (crown, face): (Vec<u32>, Vec<u32>) =
                        tree.vertices[head].iter().partition(|&&v| h(v) > 0.5 * reach);
                    if reach > 0.01 && crown.len() >= 3 {
                        // On the axis at the crown's mean height: inside the head, as a
                        // leaf joint sits at its region's centre.
                        let rise = crown.iter().map(|&v| h(v)).sum::<Real>() / crown.len() as Real;
                        let top = add(tree.pos[head], scale(d, rise));
                        tree.vertices[head] = face;
                        let k = tree.add(head, top, crown, 0.0);
                        tree.role[k] = Some(Role::HeadEnd);
                        added += 1;
                    }
                }
            }
        }
    } else {
        for (k, &j) in spine.iter().enumerate() {
            tree.role[j] = Some(Role::Spine(k as u8));
        }
        if let Some(head) = body.head.filter(|&h| h != chest) {
            let mut neck: Vec<usize> = tree.path(chest, head).into_iter().skip(1).collect();
            // Where the head's end has sibling leaves (ears), the head is their parent.
            if neck.len() >= 2 {
                let p = neck[neck.len() - 2];
                if tree.adj[p].iter().filter(|&&k| k != head && tree.adj[k].len() <= 1).count() > 0
                {
                    neck.pop();
                }
            }
            // Where the ears or horns branch off before the path's end (a muzzle or one
            // of the horns beyond), that joint is the head.
            let junction = head_junction(&tree, chest, &neck);
            let beyond = junction.map(|h| neck.split_off(h + 1));
            if neck.len() == 1 {
                // No joint between the chest and the head: the neck is split in.
                let (named, m, a) =
                    apply_chain(&mut tree, chest, &neck, &[Role::Neck(0), Role::Head], &[0.5, 1.0]);
                merged += m;
                added += a;
                if !named.is_empty() {
                    neck = named;
                }
            }
            let head = neck[neck.len() - 1];
            let from = if neck.len() >= 2 { neck[neck.len() - 2] } else { chest };
            if beyond.is_some() || tree.adj[head].len() > 1 {
                // The head's end is the muzzle: of the chains off the head that end in a
                // leaf on the mirror plane, the one reaching farthest (ears and horns come in
                // pairs off the plane); without a plane, the way the path went on.
                let end = match plane {
                    None => beyond.as_ref().and_then(|b| b.last().copied()),
                    Some(p) => tree.adj[head]
                        .iter()
                        .filter(|&&c| c != from)
                        .filter_map(|&c| chain_end(&tree, head, c))
                        .filter(|&e| p.side(tree.pos[e]).abs() < crate::symmetry::CENTRAL)
                        .max_by(|&a, &b| {
                            let d = |e: usize| dist(tree.pos[e], tree.pos[head]);
                            d(a).total_cmp(&d(b)).then(b.cmp(&a))
                        }),
                };
                if let Some(e) = end {
                    tree.role[e] = Some(Role::HeadEnd);
                }
            }
            let l = neck.len();
            let end_is_leaf = tree.adj[neck[l - 1]].len() <= 1;
            for (k, &j) in neck.iter().enumerate() {
                // The last joint is the head, or (a leaf) the head's end after it.
                let ends = if end_is_leaf && l >= 3 { 2 } else { 1 };
                tree.role[j] = Some(if k + ends < l {
                    Role::Neck(k as u8)
                } else if k + ends == l {
                    Role::Head
                } else {
                    Role::HeadEnd
                });
            }
        }
        if let Some(tail) = body.tail {
            let path: Vec<usize> = tree.path(hips, tail)[1..].to_vec();
            for (k, &j) in path.iter().enumerate() {
                tree.role[j] = Some(Role::Tail(k as u8));
            }
        }
    }
    tree.role[hips] = Some(Role::Hips);
    centre_trunk(&mut tree, hips, body.head.unwrap_or(chest), tris, plane);
    let report = BodyReport {
        kind: body.kind,
        confidence: body.confidence,
        up,
        forward,
        scheme: scheme.name().to_string(),
        merged,
        added,
        split: 0,
        hubs_split: 0,
    };
    finish(tree, old_n, hips, norm, scheme, report)
}

/// On a quadruped's path from the chest to its head's end (`neck`, the chest left out), the
/// joint that the ears or horns branch off, when the path goes on past it to a muzzle or one
/// of the horns: the last joint with a branch of its own that lies at least 0.4 of the
/// path's length from the chest and is at least as thick as every joint after it. Its
/// index in `neck`. (koala_100k's head region, 4,350 vertices with both ears, was `Neck1`
/// and its nose `Head`; wuson's head, 770 vertices, was `Neck` and a horn `Head`.)
fn head_junction(tree: &Tree, chest: usize, neck: &[usize]) -> Option<usize> {
    let l = neck.len();
    if l < 2 {
        return None;
    }
    let mut along = Vec::with_capacity(l);
    let mut run = 0.0;
    let mut prev = chest;
    for &j in neck {
        run += dist(tree.pos[prev], tree.pos[j]);
        along.push(run);
        prev = j;
    }
    (0..l - 1).rev().find(|&i| {
        let j = neck[i];
        let t = tree.thickness(j);
        tree.adj[j].len() > 2
            && along[i] >= 0.4 * run
            && neck[i + 1..].iter().all(|&k| tree.thickness(k) <= t)
    })
}

/// Steps of the walk from the palm to the wrist (normalised: a fraction of the diagonal).
const WRIST_STEP: Real = 0.01;

/// Where a lone hand's wrist is: walking back from the palm joint `from` against the
/// fingers' direction `along` in steps of [`WRIST_STEP`], each step from the last cross-
/// section's centre ([`rig_geom::section`], normal to `along`), the hand's section
/// narrows from the palm to the wrist and stops narrowing there: the first section, once
/// the area has fallen below 0.9 × the largest so far, less than 1.5 % smaller than the
/// one before. Its centre — inside the hand, short of where the mesh is cut off (the
/// WebXR hand's artist put the wrist in the middle of the tube between its palm and its
/// cut, 0.01 m before the cut). `None` when the sections end first (a cut, a hole).
fn wrist_section(orig: &[Vec3], tris: &[[u32; 3]], from: Vec3, along: Vec3) -> Option<Vec3> {
    let back = scale(along, -WRIST_STEP);
    let (mut at, mut prev, mut most) = (from, None::<Real>, 0.0);
    for _ in 0..(1.0 / WRIST_STEP) as usize {
        let s = rig_geom::section(orig, tris, add(at, back), along)?;
        if prev.is_some_and(|a| s.area < 0.9 * most && s.area > (1.0 - 0.015) * a) {
            return Some(s.centre);
        }
        most = Real::max(most, s.area);
        prev = Some(s.area);
        at = s.centre;
    }
    None
}

/// The leaf that the branch from `from` through `first` ends in, if it is a chain (no
/// further branching).
fn chain_end(tree: &Tree, from: usize, first: usize) -> Option<usize> {
    let (mut prev, mut at) = (from, first);
    loop {
        match tree.adj[at].len() {
            1 => return Some(at),
            2 => {
                let next = *tree.adj[at].iter().find(|&&k| k != prev)?;
                (prev, at) = (at, next);
            }
            _ => return None,
        }
    }
}

/// Moves the spine joints on the path from `hips` to `end` to the middle of the body's
/// cross-section normal to the trunk there ([`rig_geom::section`]), on the mirror plane
/// if they were on it (not the neck: a neck's cut often runs through the ears or the jaw,
/// the elephant's moved 8 units back into its ears). A joint sits at its region's vertex centroid, which
/// leans to the side the region covers: the elephant's `Spine1` region is mostly its back,
/// and the joint stood 9 units (5 % of the diagonal) behind the artist's spine line. A
/// joint whose section has no closed loop around it (an open or holed surface) stays.
fn centre_trunk(
    tree: &mut Tree,
    hips: usize,
    end: usize,
    tris: &[[u32; 3]],
    plane: Option<&MirrorPlane>,
) {
    let path = tree.path(hips, end);
    let pos: Vec<Vec3> = path.iter().map(|&k| tree.pos[k]).collect();
    for i in 1..path.len().saturating_sub(1) {
        let k = path[i];
        if !matches!(tree.role[k], Some(Role::Spine(_))) {
            continue;
        }
        let Some(along) = unit(sub(pos[i + 1], pos[i - 1])) else { continue };
        let Some(mut c) = rig_geom::section(tree.orig, tris, pos[i], along).map(|s| s.centre)
        else {
            continue;
        };
        if let Some(p) = plane.filter(|p| p.side(pos[i]).abs() < crate::symmetry::CENTRAL) {
            c = p.project(c);
        }
        tree.pos[k] = c;
    }
}

/// Numbers the named tree breadth first from `root` and pairs its left and right joints.
fn finish(
    mut tree: Tree<'_>,
    old_n: usize,
    root: usize,
    norm: Normalization,
    scheme: Scheme,
    report: BodyReport,
) -> Named {
    let (order, parent) = tree.breadth_first(root);
    let mut new_index = vec![u32::MAX; tree.len()];
    for (i, &a) in order.iter().enumerate() {
        new_index[a] = i as u32;
    }
    let mut taken = BTreeSet::new();
    let mut joints = Vec::with_capacity(order.len());
    for &a in &order {
        let mut name = match tree.role[a] {
            Some(r) => name_of(r, scheme, report.kind),
            None if tree.names[a] == "root" || tree.names[a].is_empty() => format!("joint_{a}"),
            None => tree.names[a].clone(),
        };
        if taken.contains(&name) {
            let base = name.clone();
            let mut k = 2;
            while taken.contains(&name) {
                name = format!("{base}_{k}");
                k += 1;
            }
        }
        taken.insert(name.clone());
        let mut vertices = std::mem::take(&mut tree.vertices[a]);
        vertices.sort_unstable();
        vertices.dedup();
        joints.push(Joint {
            name,
            position: norm.to_user(tree.pos[a]),
            parent: (a != root).then(|| new_index[parent[a]]),
            vertices,
            volume: tree.volume[a],
        });
    }
    // Left/right pairs among the named joints.
    let mut pairs = Vec::new();
    for &a in &order {
        let Some(r) = tree.role[a] else { continue };
        let mirrored = mirror_role(r);
        if mirrored == r || side_of_role(r) != Some(Side::Left) {
            continue;
        }
        if let Some(&b) = order.iter().find(|&&b| tree.role[b] == Some(mirrored)) {
            pairs.push([new_index[a], new_index[b]]);
        }
    }
    new_index.truncate(old_n);
    Named { joints, new_index, pairs, report }
}

fn side_of_role(r: Role) -> Option<Side> {
    match r {
        Role::Shoulder(s)
        | Role::Arm(s)
        | Role::ForeArm(s)
        | Role::Hand(s)
        | Role::Finger(s, _, _)
        | Role::Metacarpal(s, _)
        | Role::UpLeg(s)
        | Role::Leg(s)
        | Role::Foot(s)
        | Role::Toe(s)
        | Role::HandEnd(s)
        | Role::ToeEnd(s) => Some(s),
        _ => None,
    }
}

fn mirror_role(r: Role) -> Role {
    let o = |s: Side| if s == Side::Left { Side::Right } else { Side::Left };
    match r {
        Role::Shoulder(s) => Role::Shoulder(o(s)),
        Role::Arm(s) => Role::Arm(o(s)),
        Role::ForeArm(s) => Role::ForeArm(o(s)),
        Role::Hand(s) => Role::Hand(o(s)),
        Role::Finger(s, d, k) => Role::Finger(o(s), d, k),
        Role::Metacarpal(s, d) => Role::Metacarpal(o(s), d),
        Role::UpLeg(s) => Role::UpLeg(o(s)),
        Role::Leg(s) => Role::Leg(o(s)),
        Role::Foot(s) => Role::Foot(o(s)),
        Role::Toe(s) => Role::Toe(o(s)),
        Role::HandEnd(s) => Role::HandEnd(o(s)),
        Role::ToeEnd(s) => Role::ToeEnd(o(s)),
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn joint(position: Vec3, parent: Option<u32>) -> Joint {
        Joint { name: String::new(), position, parent, vertices: Vec::new(), volume: 0.0 }
    }

    /// Two feet and a spine of 2,000 joints each with a side leaf (the many-joint trees
    /// a triangle soup can give) is `other` at once: searched pair by pair (every two side
    /// leaves as arms), it would take minutes.
    #[test]
    fn a_huge_tree_is_other_without_a_search() {
        let mut joints = vec![joint([0.0, 1.0, 0.0], None)];
        joints.push(joint([0.3, 0.0, 0.0], Some(0)));
        joints.push(joint([-0.3, 0.0, 0.0], Some(0)));
        let mut spine = 0u32;
        for k in 0..2000 {
            let y = 1.0 + (k + 1) as Real * 0.001;
            joints.push(joint([0.0, y, 0.0], Some(spine)));
            spine = joints.len() as u32 - 1;
            let side = if k % 2 == 0 { 0.5 } else { -0.5 };
            joints.push(joint([side, y, 0.0], Some(spine)));
        }
        let orig: Vec<Vec3> = joints.iter().map(|j| j.position).collect();
        let start = std::time::Instant::now();
        let radius = vec![0.0; orig.len()];
        let mesh = BodyMesh {
            orig: &orig,
            radius: &radius,
            flat: None,
            norm: Normalization::IDENTITY,
            tris: &[],
        };
        let named = name_skeleton(joints, mesh, (1, true), None, KindChoice::Auto, Scheme::Mixamo)
            .ok()
            .unwrap();
        assert_eq!(named.report.kind, BodyKind::Other);
        assert_eq!(named.joints.len(), 4003);
        assert!(start.elapsed().as_secs() < 10);
    }

    /// A palm with five three-joint fingers fanning upward is a hand; the same palm with
    /// the rest of a body hanging beyond it (a chain holding most of the vertices) is not.
    #[test]
    fn a_hand_holds_a_good_part_of_the_mesh() {
        let fingers = |joints: &mut Vec<Joint>| {
            for f in 0..5 {
                let x = (f as Real - 2.0) * 0.03;
                let mut parent = 0u32;
                for k in 1..=3 {
                    let mut j = joint([x * k as Real, 0.1 * k as Real, 0.0], Some(parent));
                    j.vertices = (0..10).collect();
                    joints.push(j);
                    parent = joints.len() as u32 - 1;
                }
            }
        };
        let mut palm = joint([0.0, 0.0, 0.0], None);
        palm.vertices = (0..100).collect();
        let mut hand = vec![palm];
        fingers(&mut hand);
        let orig = vec![[0.0; 3]];
        let radius = vec![0.0];
        let tree = Tree::new(&hand, &orig, &radius, None, Normalization::IDENTITY);
        let fit = classify_hand(&tree).expect("a hand");
        assert_eq!((fit.palm, fit.fingers.len()), (0, 5));
        // A forearm holding half the mesh is still a hand model's wrist.
        let mut with_arm = hand.clone();
        let mut forearm = joint([0.0, -0.5, 0.0], Some(0));
        forearm.vertices = (0..250).collect();
        with_arm.push(forearm);
        let tree = Tree::new(&with_arm, &orig, &radius, None, Normalization::IDENTITY);
        assert!(classify_hand(&tree).is_some());
        // A body beyond the palm (five times the hand's vertices) is not.
        let mut body = hand.clone();
        let mut parent = 0u32;
        for k in 1..=4 {
            let mut j = joint([0.0, -0.5 * k as Real, 0.0], Some(parent));
            j.vertices = (0..300).collect();
            body.push(j);
            parent = body.len() as u32 - 1;
        }
        let tree = Tree::new(&body, &orig, &radius, None, Normalization::IDENTITY);
        assert!(classify_hand(&tree).is_none());
    }

    /// The alignment keeps a sharp bend (an elbow) and splits a name in where no joint is.
    #[test]
    fn alignment_keeps_bends_and_splits_missing_names() {
        let pos = |p: Vec3| p;
        let mut joints = vec![joint(pos([0.0, 0.0, 0.0]), None)];
        // Straight to x = 1, a right-angle bend, down to y = -1; extra straight joints.
        for (k, p) in
            [[0.25, 0.0, 0.0], [0.5, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, -0.5, 0.0], [1.0, -1.0, 0.0]]
                .into_iter()
                .enumerate()
        {
            joints.push(joint(p, Some(k as u32)));
        }
        let orig: Vec<Vec3> = joints.iter().map(|j| j.position).collect();
        let radius = vec![0.0; orig.len()];
        let tree = Tree::new(&joints, &orig, &radius, None, Normalization::IDENTITY);
        let path = [1, 2, 3, 4, 5];
        // Names at 0.1, 0.5 (the bend), 1: the bend joint (3, at fraction 0.5) is kept.
        let slots = align(&tree, 0, &path, &[0.1, 0.5, 1.0], Splits::USUAL);
        assert_eq!(slots[1], Slot::Joint(3));
        assert_eq!(slots[2], Slot::Joint(5));
        // Five names on a two-joint chain: three are split in, in order.
        let slots = align(&tree, 0, &[3, 5], &[0.2, 0.4, 0.6, 0.8, 1.0], Splits::USUAL);
        assert_eq!(slots.iter().filter(|s| matches!(s, Slot::Split(_))).count(), 3);
        let mut last = 0.0;
        for s in &slots {
            if let Slot::Split(f) = s {
                assert!(*f > last);
                last = *f;
            }
        }
    }
}
