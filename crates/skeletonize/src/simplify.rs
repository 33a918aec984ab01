//! Simplification of the node tree for animation: spur pruning, chain merging with the
//! `--max-bone` limit, and exact joint counts (`--joints N`).

use std::collections::VecDeque;

use rig_geom::{dist, Real, Vec3};
use rig_ir::Joint;

use crate::embed::Surface;
use crate::nodes::Nodes;
use crate::Options;

/// Spur pruning and chain simplification on the node tree (see the module docs). Returns
/// how many nodes were merged away.
pub(crate) fn simplify(
    nodes: &mut Nodes,
    surface: &Surface,
    options: &Options,
    clustered: bool,
) -> u64 {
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
pub(crate) fn spur(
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
pub(crate) fn simplify_chains(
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
pub(crate) fn point_line_distance(p: Vec3, a: Vec3, b: Vec3) -> Real {
    let ab = rig_geom::sub(b, a);
    let ap = rig_geom::sub(p, a);
    let l = rig_geom::norm(ab);
    if l == 0.0 {
        return rig_geom::norm(ap);
    }
    rig_geom::norm(rig_geom::cross(ab, ap)) / l
}

/// Merges the node with the shortest bone into its parent until `target` nodes remain.
/// Returns how many nodes were merged away.
pub(crate) fn merge_to_count(nodes: &mut Nodes, target: usize) -> u64 {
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

/// More joints than the curve skeleton has: splits the longest bone at its middle until
/// there are `target` joints. The new joint takes, from the two ends' regions, the vertices
/// whose projection on the bone falls on its side of the quarter points; joints are then
/// renumbered breadth first (parents before children).
pub(crate) fn split_to_count(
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
