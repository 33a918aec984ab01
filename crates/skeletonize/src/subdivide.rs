//! Spines, necks and tails that bend: long bones through the body's trunk are split.
//!
//! A curve skeleton has joints where the body bends or branches; a torso is straight, so
//! after chain merging the spine is one bone from the hips to the chest, and a tail or a
//! neck often one bone too. Animators expect several joints there. A *trunk* bone is one
//! whose two joints are central (on the mirror plane of a symmetric body: spine, neck,
//! tail, the head) or, without a mirror plane, one that leads to a branching joint (the
//! spine between the hips and the chest) or to the highest leaf (a head, a raised tail);
//! other limbs, necks and tails end in leaves and cannot be told apart there. A trunk bone
//! longer than `segment` × the skeleton's
//! span (its longest leaf-to-leaf path) is split into equal parts, none shorter than three
//! times the bone's radius; the spine (from the root into its largest subtree, up to where
//! it branches) gets at least three parts and the chain to the highest leaf (a head) two.
//! Each new joint takes the
//! vertices of the two ends' regions that project onto its part of the bone (and lie
//! nearer to this bone than to their joint's other bones) and sits at their centre; the
//! two ends move to the centre of what is left of theirs (joints on the mirror plane stay
//! on it).

use rig_geom::{add, closest_on_segment, dist, dot, scale, sub, MirrorPlane, Real, Vec3};
use rig_ir::{Joint, Normalization};

use crate::symmetry::renumber;

/// The tree's longest leaf-to-leaf path, along the bones (user units).
pub(crate) fn span(joints: &[Joint]) -> Real {
    let n = joints.len();
    let children = rig_ir::children_of(joints);
    // Longest downward path from each joint, and the best sum of two below it.
    let mut down = vec![0.0; n];
    let mut best: Real = 0.0;
    for k in (0..n).rev() {
        let mut top = [0.0, 0.0];
        for &c in &children[k] {
            let l = down[c] + dist(joints[k].position, joints[c].position);
            if l > top[0] {
                top = [l, top[0]];
            } else if l > top[1] {
                top[1] = l;
            }
        }
        down[k] = top[0];
        best = best.max(top[0] + top[1]);
    }
    best
}

/// The body the skeleton is in: welded positions (normalised), the normalisation, the up
/// axis, where a region's joint goes and what is inside.
#[derive(Clone, Copy)]
pub(crate) struct Body<'a> {
    pub orig: &'a [Vec3],
    pub norm: Normalization,
    pub up: usize,
    pub place: &'a dyn Fn(&[u32]) -> Vec3,
    pub inside: &'a dyn Fn(Vec3) -> bool,
}

/// The median distance from the vertices of a bone's two regions that project inside it
/// to the bone: its radius (`None` when none do).
fn radius(joints: &[Joint], c: usize, orig: &[Vec3], norm: Normalization) -> Option<Real> {
    let p = joints[c].parent? as usize;
    let (a, b) = (norm.to_normalized(joints[p].position), norm.to_normalized(joints[c].position));
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    if !(l2 > 0.0) {
        return None;
    }
    let mut r: Vec<Real> = joints[p]
        .vertices
        .iter()
        .chain(&joints[c].vertices)
        .map(|&v| orig[v as usize])
        .filter(|&q| (0.0..=1.0).contains(&(dot(sub(q, a), ab) / l2)))
        .map(|q| dist(q, closest_on_segment(q, a, b)))
        .collect();
    let mid = r.len() / 2;
    (!r.is_empty()).then(|| *r.select_nth_unstable_by(mid, |x, y| x.total_cmp(y)).1)
}

/// Splits every trunk bone longer than `segment` × the span (see the module docs);
/// `central`, when given, says which joints lie on the mirror plane (and the plane, onto
/// which new joints between central ones go). A new joint is placed by `place` (the centre
/// of its region, normalised) or, for an empty region, on the bone. Returns the new joints
/// (breadth first), each old joint's new index, and how many were added.
pub(crate) fn subdivide(
    joints: Vec<Joint>,
    central: Option<(&[bool], &MirrorPlane)>,
    body: &Body<'_>,
    segment: Real,
) -> (Vec<Joint>, Vec<u32>, u64) {
    let Body { orig, norm, up, place, inside } = *body;
    let n = joints.len();
    if n < 2 || !(segment > 0.0) {
        return (joints, (0..n as u32).collect(), 0);
    }
    let limit = segment * span(&joints);
    let children = rig_ir::children_of(&joints);
    // Whether a joint's subtree holds a branching joint (children after parents).
    let mut branches = vec![false; n];
    for k in (0..n).rev() {
        branches[k] = children[k].len() >= 2 || children[k].iter().any(|&c| branches[c]);
    }
    // And the chain up to the highest leaf (a head, a raised tail), from where it leaves
    // the branching part.
    let mut to_top = vec![false; n];
    let top = (0..n)
        .filter(|&k| children[k].is_empty())
        .max_by(|&a, &b| joints[a].position[up].total_cmp(&joints[b].position[up]).then(b.cmp(&a)));
    let mut k = top;
    while let Some(x) = k.filter(|&x| !branches[x]) {
        to_top[x] = true;
        k = joints[x].parent.map(|p| p as usize);
    }
    let trunk: Vec<bool> = (0..n)
        .map(|c| match (joints[c].parent, central) {
            (None, _) => false,
            (Some(p), Some((central, _))) => central[p as usize] && central[c],
            (Some(_), None) => branches[c] || to_top[c],
        })
        .collect();
    let length = |c: usize| {
        joints[c].parent.map_or(0.0, |p| dist(joints[p as usize].position, joints[c].position))
    };
    // Parts per bone: by length, none shorter than three times the bone's radius (a compact
    // body, or a lone tube, does not get a joint every few vertices). The chain to the
    // highest leaf without a mirror plane only gets the minimum below: it may be a head or
    // the one chain of a cylinder.
    let mut parts: Vec<usize> = (0..n)
        .map(|c| {
            if !trunk[c] || (central.is_none() && to_top[c] && !branches[c]) {
                return 1;
            }
            let len = length(c);
            let r = radius(&joints, c, orig, norm).map_or(0.0, |r| r / norm.scale);
            ((len / limit.max(3.0 * r)).ceil() as usize).max(1)
        })
        .collect();
    // The spine — the chain from the root into its largest subtree, up to where it
    // branches — gets at least three parts, and the chain to the highest leaf (a head)
    // two: a spine with a chest, and a neck.
    let size = {
        let mut size = vec![1usize; n];
        for k in (1..n).rev() {
            let p = joints[k].parent.unwrap() as usize;
            size[p] += size[k];
        }
        size
    };
    let mut spine = Vec::new();
    let mut x = 0;
    while let Some(&c) = children[x].iter().max_by(|&&a, &&b| size[a].cmp(&size[b]).then(b.cmp(&a)))
    {
        spine.push(c);
        if children[c].len() != 1 {
            break;
        }
        x = c;
    }
    let head: Vec<usize> = (1..n).filter(|&c| to_top[c]).collect();
    for (chain, least) in [(spine, 3), (head, 2)] {
        let chain: Vec<usize> = chain.into_iter().filter(|&c| trunk[c]).collect();
        while !chain.is_empty() && chain.iter().map(|&c| parts[c]).sum::<usize>() < least {
            let &c = chain
                .iter()
                .max_by(|&&a, &&b| {
                    (length(a) / parts[a] as Real).total_cmp(&(length(b) / parts[b] as Real))
                })
                .unwrap();
            parts[c] += 1;
        }
    }
    let mut joints = joints;
    let mut added = 0;
    for c in 1..n {
        let p = joints[c].parent.unwrap() as usize;
        let (a, b) = (joints[p].position, joints[c].position);
        let k = parts[c];
        if k < 2 {
            continue;
        }
        let (na, nb) = (norm.to_normalized(a), norm.to_normalized(b));
        let ab = sub(nb, na);
        let l2 = dot(ab, ab);
        let t = |q: Vec3| dot(sub(q, na), ab) / l2;
        // A vertex of p's region goes along only if this is its nearest bone of p's.
        let others: Vec<Vec3> = children[p]
            .iter()
            .filter(|&&o| o != c)
            .map(|&o| norm.to_normalized(joints[o].position))
            .collect();
        let nearest_is_this = |q: Vec3| {
            let d = dist(q, closest_on_segment(q, na, nb));
            others.iter().all(|&no| d <= dist(q, closest_on_segment(q, na, no)))
        };
        let mut taken: Vec<Vec<u32>> = vec![Vec::new(); k - 1];
        let slot = |tv: Real| -> Option<usize> {
            let i = (tv * k as Real).round() as i64;
            (1..k as i64).contains(&i).then(|| i as usize - 1)
        };
        let mut kept: Vec<Vec<u32>> = vec![Vec::new(); 2];
        for (e, end) in [p, c].into_iter().enumerate() {
            for &v in &joints[end].vertices {
                let q = orig[v as usize];
                match slot(t(q)).filter(|_| end == c || nearest_is_this(q)) {
                    Some(i) => taken[i].push(v),
                    None => kept[e].push(v),
                }
            }
        }
        // Where each new joint goes: its region's centre (on the plane for central ones), or
        // else the point of the bone, inside the body; a bone whose new joints cannot all be
        // inside is left whole.
        let at: Vec<Option<Vec3>> = taken
            .iter()
            .enumerate()
            .map(|(i, vertices)| {
                let f = (i + 1) as Real / k as Real;
                let on_bone = add(na, scale(ab, f));
                let centre = match vertices.is_empty() {
                    true => on_bone,
                    false => place(vertices),
                };
                // Between two joints on the mirror plane, the bone lies on it too.
                let centre = central.map_or(centre, |(_, plane)| plane.project(centre));
                [centre, on_bone].into_iter().find(|&q| inside(q))
            })
            .collect();
        if at.iter().any(Option::is_none) {
            continue;
        }
        let [keep_p, keep_c] = [std::mem::take(&mut kept[0]), std::mem::take(&mut kept[1])];
        joints[p].vertices = keep_p;
        joints[c].vertices = keep_c;
        let first = joints.len();
        for (i, (vertices, at)) in taken.into_iter().zip(at).enumerate() {
            let at = at.unwrap();
            let parent = if i == 0 { p } else { first + i - 1 };
            joints.push(Joint {
                name: String::new(),
                position: norm.to_user(at),
                parent: Some(parent as u32),
                vertices,
                volume: joints[c].volume / k as Real,
            });
            added += 1;
        }
        joints[c].parent = Some((first + k - 2) as u32);
        // The ends gave part of their regions away: their centres moved (not the root's,
        // which has its own rule).
        for end in [p, c] {
            if end != 0 && !joints[end].vertices.is_empty() {
                let at = place(&joints[end].vertices);
                let at = match central {
                    Some((on, plane)) if on[end] => Some(plane.project(at)).filter(|&q| inside(q)),
                    _ => Some(at),
                };
                if let Some(at) = at {
                    joints[end].position = norm.to_user(at);
                }
            }
        }
    }
    let drop = vec![false; joints.len()];
    let (joints, mut new_index) = renumber(joints, &drop);
    new_index.truncate(n);
    (joints, new_index, added)
}

/// A limb's first bone from where it branches off the body (the root for legs, the chest
/// for arms) starts at the body's centre: the joint there drives the top of the limb too,
/// so a thigh cannot turn without the hips. Where such a bone is longer than
/// [`SOCKET_REACH`] times the body's depth at its joint (its distance to the surface), a
/// joint is put into the limb one depth out from the body's centre — at the centre of the
/// limb's cross-section there (the centre of the parent's vertices that lie along this
/// bone about that far out), the hip or shoulder socket —
/// and takes the parent's vertices along the bone beyond it. The chain that goes on in
/// line with the body (the spine at the root, the neck at the chest) is not a limb.
/// Returns the joints (breadth first), each old joint's new index, and how many were added.
pub(crate) fn attach_limbs(
    joints: Vec<Joint>,
    body: &Body<'_>,
    depth: &dyn Fn(Vec3) -> Real,
    medial: &dyn Fn(&[u32]) -> Option<Vec3>,
) -> (Vec<Joint>, Vec<u32>, u64) {
    let n = joints.len();
    let Body { orig, norm, .. } = *body;
    let children = rig_ir::children_of(&joints);
    let at: Vec<Vec3> = joints.iter().map(|j| norm.to_normalized(j.position)).collect();
    let positions: Vec<Vec3> = joints.iter().map(|j| j.position).collect();
    let parents: Vec<Option<u32>> = joints.iter().map(|j| j.parent).collect();
    // The chain's own direction, as the bind frames see it.
    let frames = rig_geom::bone_frames(&positions, &parents, [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
    let mut joints = joints;
    let mut added = 0;
    for p in 0..n {
        if children[p].len() < 2 {
            continue;
        }
        let y = [frames[p][0][1], frames[p][1][1], frames[p][2][1]];
        let main = children[p].iter().copied().max_by(|&a, &b| {
            let d = |c: usize| dot(sub(at[c], at[p]), y) / dist(at[c], at[p]).max(1e-300);
            d(a).total_cmp(&d(b)).then(b.cmp(&a))
        });
        let r = depth(at[p]);
        let bones: Vec<usize> = children[p].clone();
        for &c in &bones {
            let len = dist(at[p], at[c]);
            if Some(c) == main || !(r > 0.0 && len > SOCKET_REACH * r) {
                continue;
            }
            let t0 = r / len;
            let ab = sub(at[c], at[p]);
            let l2 = dot(ab, ab);
            let t = |q: Vec3| dot(sub(q, at[p]), ab) / l2;
            let this = |q: Vec3| {
                let d = dist(q, closest_on_segment(q, at[p], at[c]));
                bones.iter().all(|&o| o == c || d <= dist(q, closest_on_segment(q, at[p], at[o])))
            };
            let along: Vec<u32> =
                joints[p].vertices.iter().copied().filter(|&v| this(orig[v as usize])).collect();
            let slab: Vec<u32> = along
                .iter()
                .copied()
                .filter(|&v| (0.5 * t0..=1.5 * t0).contains(&t(orig[v as usize])))
                .collect();
            let socket = medial(&slab).unwrap_or_else(|| add(at[p], scale(ab, t0)));
            let mut beyond: Vec<u32> =
                along.iter().copied().filter(|&v| t(orig[v as usize]) >= t0).collect();
            beyond.sort_unstable();
            joints[p].vertices.retain(|v| beyond.binary_search(v).is_err());
            let k = joints.len();
            joints.push(Joint {
                name: String::new(),
                position: norm.to_user(socket),
                parent: Some(p as u32),
                vertices: beyond,
                volume: 0.0,
            });
            joints[c].parent = Some(k as u32);
            added += 1;
        }
    }
    let drop = vec![false; joints.len()];
    let (joints, mut new_index) = renumber(joints, &drop);
    new_index.truncate(n);
    (joints, new_index, added)
}

/// See [`attach_limbs`].
pub const SOCKET_REACH: Real = 2.0;

#[cfg(test)]
mod tests {
    use super::*;

    fn joint(position: Vec3, parent: Option<u32>) -> Joint {
        Joint { name: String::new(), position, parent, vertices: Vec::new(), volume: 0.0 }
    }

    #[test]
    fn the_span_is_the_longest_leaf_to_leaf_path() {
        // A T: root at the middle, arms of 1 and 2, a leg of 3.
        let j = vec![
            joint([0.0, 0.0, 0.0], None),
            joint([-1.0, 0.0, 0.0], Some(0)),
            joint([2.0, 0.0, 0.0], Some(0)),
            joint([0.0, -3.0, 0.0], Some(0)),
        ];
        assert_eq!(span(&j), 5.0);
    }

    #[test]
    fn a_long_central_bone_is_split_evenly_and_hands_on_its_vertices() {
        // Spine from 0 to 1 along y with vertices along it, arms at the top.
        let orig: Vec<Vec3> = (0..=20).map(|i| [0.1, i as Real * 0.05, 0.0]).collect();
        let mut j = vec![
            joint([0.0, 0.0, 0.0], None),
            joint([0.0, 1.0, 0.0], Some(0)),
            joint([-0.3, 1.0, 0.0], Some(1)),
            joint([0.3, 1.0, 0.0], Some(1)),
        ];
        j[0].vertices = (0..10).collect();
        j[1].vertices = (10..=20).collect();
        let central = [true, true, false, false];
        // Span: leaf to leaf, root to an arm, 1 + 0.3 = 1.3.
        let plane = MirrorPlane { point: [0.0; 3], normal: [0.0, 0.0, 1.0], residual: 0.0 };
        // "The centre of a region": x = 0, the mean height, off the plane at z = 0.05.
        let centre = |vs: &[u32]| -> Vec3 {
            let y = vs.iter().map(|&v| orig[v as usize][1]).sum::<Real>() / vs.len() as Real;
            [0.0, y, 0.05]
        };
        let all = |_: Vec3| true;
        let body = Body {
            orig: &orig,
            norm: Normalization::IDENTITY,
            up: 1,
            place: &centre,
            inside: &all,
        };
        let (out, index, added) = subdivide(j, Some((&central, &plane)), &body, 0.3);
        assert_eq!(index.len(), 4);
        // 1.0 / (0.3 × 1.3) → 3 parts: two new joints at y = 1/3 and 2/3.
        assert_eq!(added, 2);
        assert_eq!(out.len(), 6);
        // Root, the two new joints, the chest, the arms. Each new joint sits at its
        // region's centre, moved onto the plane z = 0; the chest moved to the centre of
        // what it kept (its vertices above y = 5/6).
        let centre_of = |x: &Joint| {
            x.vertices.iter().map(|&v| orig[v as usize][1]).sum::<Real>() / x.vertices.len() as Real
        };
        for x in &out[1..4] {
            assert!(!x.vertices.is_empty());
            assert_eq!(x.position, [0.0, centre_of(x), 0.0]);
        }
        assert!(out[3].vertices.iter().all(|&v| orig[v as usize][1] > 5.0 / 6.0));
        assert_eq!(out[0].position, [0.0; 3], "the root keeps its place");
        // Every vertex still has exactly one joint; the new ones took some.
        let mut all: Vec<u32> = out.iter().flat_map(|x| x.vertices.clone()).collect();
        all.sort_unstable();
        assert_eq!(all, (0..=20).collect::<Vec<u32>>());

        // Parents still come first.
        assert!(out.iter().enumerate().all(|(i, x)| x.parent.is_none_or(|p| (p as usize) < i)));
        // Without a plane the spine (it leads to the arms' branching) is trunk, the arms
        // (they end in leaves) are not.
        let mut j = vec![
            joint([0.0, 0.0, 0.0], None),
            joint([0.0, 1.0, 0.0], Some(0)),
            joint([-0.9, 1.0, 0.0], Some(1)),
            joint([0.9, 1.0, 0.0], Some(1)),
            joint([0.0, 1.5, 0.0], Some(1)),
        ];
        j[0].vertices = (0..10).collect();
        j[1].vertices = (10..=20).collect();
        let (out, _, added) = subdivide(j.clone(), None, &body, 0.3);
        // Span 1.9 (arm to root), limit 0.57: the spine (1.0) would be in two, but a spine
        // gets at least three parts, and the chain to the highest leaf (the head) two. The
        // arms (0.9) are limbs.
        assert_eq!(added, 3);
        assert_eq!(out.len(), 8);
        let arms: Vec<&Joint> = out.iter().filter(|x| x.position[0] != 0.0).collect();
        assert_eq!(arms.len(), 2);
        assert!(arms.iter().all(|x| x.position[1] == 1.0));
        // A bone whose new joint would be outside the body is left whole.
        let nowhere = |_: Vec3| false;
        let (_, _, none) = subdivide(j, None, &Body { inside: &nowhere, ..body }, 0.3);
        assert_eq!(none, 0);
    }
}
