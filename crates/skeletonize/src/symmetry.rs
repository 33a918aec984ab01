//! Mirror-symmetric skeletons for mirror-symmetric bodies.
//!
//! When the mesh has a mirror plane ([`rig_geom::mirror_plane`], residual within the
//! tolerance), the joint tree is made symmetric:
//! 1. the root, joints whose subtree reaches both sides of the plane (the chest where the
//!    arms meet) and joints within [`CENTRAL`] of it that hang from central joints (neck,
//!    head, tail) are *central* and move onto the plane (where that stays inside the body);
//!    a chain on the plane that hangs from a joint off it (smplx's head from one of two
//!    shoulder joints where the collapse forked) is hung from the nearest central joint;
//! 2. a *limb* is the subtree of a joint off the plane whose parent is central; limbs on
//!    opposite sides are paired by how well one's mirror image covers the other (mean
//!    distance from each joint to the other limb's mirrored bones, both ways, at most
//!    [`PAIR`]); a limb that matches nothing (a posed arm, a tail to one side) is left as it is;
//! 3. of a pair, the limb with more joints is the template: each of its joints moves halfway
//!    to the mirror image of the other limb's nearest bone point, and the other limb is
//!    replaced by the template's mirror image, hung from the same central joint — so both
//!    sides have the same joints, mirrored. A vertex on the replaced side whose mirror image
//!    lies in the template's region goes to the image of that template joint (so the
//!    regions are mirrored too); the rest of the replaced limb's vertices go to the central
//!    joint their mirror image belongs to.
//!
//! Joints are then numbered breadth first again; the pairs are reported.

use std::collections::VecDeque;

use rig_geom::{closest_on_segment, dist, InsideTester, KdTree, MirrorPlane, Real, Vec3};
use rig_ir::{Joint, Normalization};

/// Joints this close to the plane (fraction of the diagonal, in normalised units) are
/// central.
pub const CENTRAL: Real = 0.015;
/// Two limbs are mirror images of each other when their mean distance, after mirroring,
/// is at most this (fraction of the diagonal).
pub const PAIR: Real = 0.03;
/// A vertex farther than this from the mirror image of a template limb's region cannot
/// take one of its joints, nor be taken for the mirror of a vertex (normalised units).
const REACH: Real = 0.03;
/// A mirror image not looked up yet.
const UNKNOWN: u32 = u32::MAX - 1;

/// The symmetric tree, its mirrored joint pairs and which joints are central (on the
/// plane), indexed as the new joints.
pub(crate) struct Symmetric {
    pub joints: Vec<Joint>,
    pub pairs: Vec<[u32; 2]>,
    pub central: Vec<bool>,
}

/// Makes `joints` (positions in user units, regions over welded vertices `orig`, which
/// are normalised) mirror-symmetric about `plane` (normalised). See the module docs.
pub(crate) fn symmetrize(
    joints: Vec<Joint>,
    orig: &[Vec3],
    norm: Normalization,
    plane: &MirrorPlane,
    inside: Option<&InsideTester>,
    unit_of: Option<&[u32]>,
) -> Symmetric {
    let n = joints.len();
    // Mirror images are looked up per unit — a vertex, or on a large mesh the proxy cluster
    // it was contracted in — through the unit's first vertex.
    let (units, rep): (usize, Vec<u32>) = match unit_of {
        Some(of) => {
            let count = of.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
            let mut rep = vec![u32::MAX; count];
            for (v, &c) in of.iter().enumerate() {
                if rep[c as usize] == u32::MAX {
                    rep[c as usize] = v as u32;
                }
            }
            (count, rep)
        }
        None => (orig.len(), (0..orig.len() as u32).collect()),
    };
    let unit = |v: usize| unit_of.map_or(v, |of| of[v] as usize);
    let mut pos: Vec<Vec3> = joints.iter().map(|j| norm.to_normalized(j.position)).collect();
    // Central: the root, a joint whose subtree reaches both sides (the chest, where the
    // arms meet, even when it leans), and a joint near the plane hanging from a central one
    // (neck, head, tail). Every other joint is on the side of its limb's first joint.
    let s: Vec<Real> = pos.iter().map(|&p| plane.side(p)).collect();
    let mut reach = vec![[false; 2]; n];
    for k in (0..n).rev() {
        if s[k] > CENTRAL {
            reach[k][0] = true;
        }
        if s[k] < -CENTRAL {
            reach[k][1] = true;
        }
        if let Some(p) = joints[k].parent {
            let r = reach[k];
            reach[p as usize][0] |= r[0];
            reach[p as usize][1] |= r[1];
        }
    }
    // A chain on the plane (a head, a tail) hanging from a joint off it (one shoulder of a
    // collapse that forked there) is hung from the nearest central joint above instead.
    let mut joints = joints;
    // below[k]: every joint below k is on the plane (and there is one).
    let mut on_plane = vec![true; n];
    let mut below = vec![None::<bool>; n];
    for k in (0..n).rev() {
        on_plane[k] &= s[k].abs() <= CENTRAL;
        if let Some(p) = joints[k].parent {
            let (o, p) = (on_plane[k], p as usize);
            on_plane[p] &= o;
            below[p] = Some(below[p].unwrap_or(true) && o);
        }
    }
    // A joint a little off the plane with everything below it on the plane (the base of a
    // tail that wobbles) is central too.
    for k in 0..n {
        if below[k] == Some(true) && s[k].abs() <= 3.0 * CENTRAL {
            on_plane[k] = true;
        }
    }
    let mut side = vec![0i8; n];
    for k in 1..n {
        let mut p = joints[k].parent.unwrap() as usize;
        if side[p] != 0 && on_plane[k] {
            while side[p] != 0 {
                p = joints[p].parent.unwrap() as usize;
            }
            joints[k].parent = Some(p as u32);
        }
        side[k] = if side[p] != 0 {
            side[p]
        } else if (reach[k][0] && reach[k][1]) || on_plane[k] || s[k].abs() <= CENTRAL {
            0
        } else if s[k] > 0.0 {
            1
        } else {
            -1
        };
    }
    let children = rig_ir::children_of(&joints);
    let is_in = |p: Vec3| inside.is_none_or(|t| t.contains(p));
    // 1. Central joints onto the plane.
    for k in 0..n {
        if side[k] == 0 {
            let q = plane.project(pos[k]);
            if is_in(q) {
                pos[k] = q;
            }
        }
    }
    // 2. Limbs and their pairing.
    let subtree = |r: usize| -> Vec<usize> {
        let mut out = vec![r];
        let mut i = 0;
        while i < out.len() {
            out.extend(children[out[i]].iter().copied());
            i += 1;
        }
        out
    };
    let limbs: Vec<usize> = (1..n)
        .filter(|&k| side[k] != 0 && joints[k].parent.is_some_and(|p| side[p as usize] == 0))
        .collect();
    let members: Vec<Vec<usize>> = limbs.iter().map(|&r| subtree(r)).collect();
    // Distance from a point to a limb's bones (its joints' bones inside the limb, and the
    // segment to the central joint it hangs from).
    let to_limb = |q: Vec3, limb: &[usize], pos: &[Vec3]| -> Real {
        limb.iter()
            .map(|&k| {
                let p = joints[k].parent.map_or(k, |p| p as usize);
                dist(q, closest_on_segment(q, pos[p], pos[k]))
            })
            .fold(Real::INFINITY, Real::min)
    };
    let mut candidates: Vec<(Real, usize, usize)> = Vec::new();
    for (a, la) in members.iter().enumerate() {
        for (b, lb) in members.iter().enumerate() {
            if side[limbs[a]] != 1 || side[limbs[b]] != -1 {
                continue;
            }
            let ab = la.iter().map(|&k| to_limb(plane.reflect(pos[k]), lb, &pos)).sum::<Real>();
            let ba = lb.iter().map(|&k| to_limb(plane.reflect(pos[k]), la, &pos)).sum::<Real>();
            let cost = 0.5 * (ab / la.len() as Real + ba / lb.len() as Real);
            if cost <= PAIR {
                candidates.push((cost, a, b));
            }
        }
    }
    candidates.sort_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
    let mut used = vec![false; limbs.len()];
    let mut matched: Vec<(usize, Option<usize>)> = Vec::new();
    for (_, a, b) in candidates {
        if !used[a] && !used[b] {
            used[a] = true;
            used[b] = true;
            matched.push((a, Some(b)));
        }
    }
    // A limb with no partner on a closed body (an ear the collapse gave no joint on the
    // other side) gets its mirror image where all of that lies inside.
    if inside.is_some() {
        for (a, limb) in members.iter().enumerate() {
            if !used[a] && limb.iter().all(|&k| is_in(plane.reflect(pos[k]))) {
                matched.push((a, None));
            }
        }
    }

    // 3. Mirror each pair's template onto the other side.
    let mut drop = vec![false; n];
    let mut pairs: Vec<[usize; 2]> = Vec::new();

    let none: Vec<usize> = Vec::new();
    let mut joint_of = vec![u32::MAX; orig.len()];
    for (j, joint) in joints.iter().enumerate() {
        for &v in &joint.vertices {
            joint_of[v as usize] = j as u32;
        }
    }
    for (a, b) in matched {
        let (t, o) = match b {
            Some(b) if members[b].len() > members[a].len() => (b, Some(a)),
            _ => (a, b),
        };
        let (lt, lo) = (&members[t], o.map_or(&none, |o| &members[o]));
        // Template joints halfway to the other limb's mirrored bones.
        let other = pos.clone();
        for &k in lt {
            let m = plane.reflect(pos[k]);
            let q = lo
                .iter()
                .map(|&j| {
                    let p = joints[j].parent.map_or(j, |p| p as usize);
                    closest_on_segment(m, other[p], other[j])
                })
                .min_by(|x, y| dist(*x, m).total_cmp(&dist(*y, m)));
            if let Some(q) = q.filter(|&q| dist(q, m) <= PAIR) {
                let mid = rig_geom::scale(rig_geom::add(pos[k], plane.reflect(q)), 0.5);
                if is_in(mid) && is_in(plane.reflect(mid)) {
                    pos[k] = mid;
                }
            }
        }
        // Both limbs hang from the central joint nearer to the template's root.
        let rt = limbs[t];
        let pt = joints[rt].parent.unwrap();
        let po = o.map_or(pt, |o| joints[limbs[o]].parent.unwrap());
        let hang = if dist(pos[pt as usize], pos[rt]) <= dist(pos[po as usize], pos[rt]) {
            pt
        } else {
            po
        };
        joints[rt].parent = Some(hang);
        // The mirror image of the template, joint for joint.
        let mut image = vec![u32::MAX; n];
        for &k in lt {
            image[k] = joints.len() as u32;
            let parent = match k == rt {
                true => Some(hang),
                false => joints[k].parent.map(|p| image[p as usize]),
            };
            joints.push(Joint {
                name: String::new(),
                position: [0.0; 3],
                parent,
                vertices: Vec::new(),
                volume: joints[k].volume,
            });
            pos.push(plane.reflect(pos[k]));
            drop.push(false);
            side.push(-side[k]);
            pairs.push([k, image[k] as usize]);
        }
        // Regions, mirrored: a vertex on the replaced side whose mirror image lies in the
        // template's region goes to the image of that template joint; one of the replaced
        // limb whose mirror image lies elsewhere goes where that is, if central (else to
        // the image of the template's root).
        // Only vertices near the template's mirror image can take its joints, and their
        // mirror images' nearest vertices lie near the template.
        let mut around = rig_geom::Aabb::EMPTY;
        for &k in lt {
            for &v in &joints[k].vertices {
                around.grow(orig[v as usize]);
            }
        }
        let near_template: Vec<u32> = rep
            .iter()
            .copied()
            .filter(|&v| v != u32::MAX && around.dist2_to(orig[v as usize]) <= REACH * REACH)
            .collect();
        let tree = KdTree::with_subset(orig, near_template);
        let mut mirror_of_unit = vec![UNKNOWN; units];
        let mut mirror_of_vertex = |v: usize| {
            let c = unit(v);
            if mirror_of_unit[c] == UNKNOWN {
                mirror_of_unit[c] = tree
                    .nearest(plane.reflect(orig[rep[c] as usize]))
                    .filter(|&(_, d2)| d2 <= REACH * REACH)
                    .map_or(u32::MAX, |x| x.0);
            }
            mirror_of_unit[c]
        };
        let o_side = -side[rt];
        let mut in_t = vec![false; joints.len()];
        for &k in lt {
            in_t[k] = true;
        }
        for &k in lo {
            drop[k] = true;
        }
        let mut moves: Vec<(usize, u32)> = Vec::new();
        for (v, &q) in orig.iter().enumerate() {
            let now = joint_of[v] as usize;
            if now == u32::MAX as usize {
                continue;
            }
            let replaced = drop[now];
            let on_o_side = (plane.side(q) > 0.0) == (o_side > 0);
            let near = around.dist2_to(plane.reflect(q)) <= REACH * REACH;
            if !(replaced || (on_o_side && near && (side[now] == 0 || in_t[now]))) {
                continue;
            }
            let u = match mirror_of_vertex(v) {
                u32::MAX => usize::MAX,
                m => joint_of[m as usize] as usize,
            };
            if u != usize::MAX && in_t[u] {
                moves.push((v, image[u]));
            } else if replaced {
                moves.push((v, if u != usize::MAX && side[u] == 0 { u as u32 } else { image[rt] }));
            }
        }
        for (v, to) in moves {
            joint_of[v] = to;
        }
    }
    // The regions, from every vertex's final joint.
    for joint in joints.iter_mut() {
        joint.vertices.clear();
    }
    for (v, &j) in joint_of.iter().enumerate() {
        if j != u32::MAX {
            joints[j as usize].vertices.push(v as u32);
        }
    }
    for (j, p) in joints.iter_mut().zip(&pos) {
        j.position = norm.to_user(*p);
    }

    // Drop the replaced limbs and number breadth first again.
    let (joints, new_index) = renumber(joints, &drop);
    let pairs = pairs.into_iter().map(|[a, b]| [new_index[a], new_index[b]]).collect();
    let mut central = vec![false; joints.len()];
    for (old, &new) in new_index.iter().enumerate() {
        if new != u32::MAX {
            central[new as usize] = side[old] == 0;
        }
    }
    Symmetric { joints, pairs, central }
}

/// The joints not dropped, numbered breadth first from the root (parents before children,
/// children in their old order), and each old joint's new index (`u32::MAX` if dropped).
pub(crate) fn renumber(joints: Vec<Joint>, drop: &[bool]) -> (Vec<Joint>, Vec<u32>) {
    let children = rig_ir::children_of(&joints);
    let mut order = Vec::with_capacity(joints.len());
    let mut queue = VecDeque::from([0usize]);
    while let Some(j) = queue.pop_front() {
        if drop[j] {
            continue;
        }
        order.push(j);
        queue.extend(children[j].iter().copied());
    }
    let mut new_index = vec![u32::MAX; joints.len()];
    for (i, &j) in order.iter().enumerate() {
        new_index[j] = i as u32;
    }
    let mut slots: Vec<Option<Joint>> = joints.into_iter().map(Some).collect();
    let out = order
        .iter()
        .map(|&j| {
            let mut joint = slots[j].take().unwrap();
            joint.parent = joint.parent.map(|p| new_index[p as usize]);
            joint.vertices.sort_unstable();
            joint
        })
        .collect();
    (out, new_index)
}

/// `_L` or `_R` for each joint of a mirrored pair (`""` for the others), from the body's
/// own left: with `up` the up axis and the forward direction along the plane, the way the
/// feet point (from the joint above each lowest leaf to the leaf; +z or +x when the feet do
/// not say), a character's left is up × forward.
pub(crate) fn side_names(
    joints: &[Joint],
    pairs: &[[u32; 2]],
    plane: &MirrorPlane,
    norm: Normalization,
    up: usize,
) -> Vec<&'static str> {
    let mut up_v = [0.0; 3];
    up_v[up] = 1.0;
    let pos: Vec<Vec3> = joints.iter().map(|j| norm.to_normalized(j.position)).collect();
    let mut names = vec![""; joints.len()];
    let f = rig_geom::cross(plane.normal, up_v);
    let l = rig_geom::norm(f);
    if !(l > 1e-6) {
        // The plane is level (up lies along its normal): no left or right.
        return names;
    }
    let f = rig_geom::scale(f, 1.0 / l);
    // The feet: leaves in the lowest tenth of the skeleton's height.
    let children = rig_ir::children_of(joints);
    let (lo, hi) = pos
        .iter()
        .fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), p| (a.min(p[up]), b.max(p[up])));
    let toes: Real = (0..joints.len())
        .filter(|&k| children[k].is_empty() && pos[k][up] <= lo + 0.1 * (hi - lo))
        .filter_map(|k| {
            joints[k].parent.map(|p| rig_geom::dot(rig_geom::sub(pos[k], pos[p as usize]), f))
        })
        .sum();
    let default = if f[2].abs() > 0.5 { f[2] } else { f[0] };
    let forward = if toes.abs() > 1e-9 { toes.signum() } else { default.signum() };
    let forward = rig_geom::scale(f, if forward == 0.0 { 1.0 } else { forward });
    let left = rig_geom::cross(up_v, forward);
    for &[a, b] in pairs {
        for k in [a, b] {
            let s = plane.side(pos[k as usize]) * rig_geom::dot(plane.normal, left);
            names[k as usize] = if s > 0.0 { "_L" } else { "_R" };
        }
    }
    names
}
