//! One patch of weight per joint and mesh part.
//!
//! Bone heat can leave a joint a second, small patch of weight away from its bone — where
//! that bone was also the nearest visible one for a few vertices across a gap, or where it
//! re-enters a vertex's strongest few. A joint whose weight above [`THRESHOLD`] forms more
//! than one connected patch within one part of the mesh (mesh edges only) keeps the patch
//! with the most weight and every patch of at least [`MINOR`] of it; the smaller ones lose
//! that joint and their vertices are normalised again (a vertex that would lose every
//! joint keeps its weights).

use rig_geom::Real;
use rig_ir::Influence;

/// Weights above this make up a joint's patch (the scorer's island threshold).
pub const THRESHOLD: Real = 0.02;
/// A second patch is removed when it holds less than this fraction of the weight of the
/// joint's main patch in that part; comparable patches are both the joint's (removing
/// patches of up to 0.7 of the main one made the webxr hand's ground-truth score worse,
/// avg_l1 0.250 → 0.297; up to 0.5 changed nothing there).
pub const MINOR: Real = 0.5;

/// Removes secondary patches in place; says how many influences were removed.
pub(crate) fn remove_islands(
    offsets: &[u32],
    influences: &mut Vec<Influence>,
    edges: impl Iterator<Item = [u32; 2]>,
    part: &[u32],
) -> Removed {
    let m = influences.len();
    let mut sets = rig_geom::UnionFind::new(m);
    let range = |i: u32| offsets[i as usize] as usize..offsets[i as usize + 1] as usize;
    for [a, b] in edges {
        for ea in range(a) {
            let x = influences[ea];
            if x.weight <= THRESHOLD {
                continue;
            }
            for eb in range(b) {
                let y = influences[eb];
                if y.joint == x.joint && y.weight > THRESHOLD {
                    sets.union(ea as u32, eb as u32);
                }
            }
        }
    }
    // Each entry's patch (its set's root; none below the threshold) and each patch's mass.
    let heavy = |e: usize| influences[e].weight > THRESHOLD;
    let root: Vec<u32> =
        (0..m).map(|e| if heavy(e) { sets.find(e as u32) } else { NONE }).collect();
    let mut mass = vec![0.0; m];
    for e in 0..m {
        if root[e] != NONE {
            mass[root[e] as usize] += influences[e].weight;
        }
    }
    // The heaviest patch of each (joint, part), over the patches' roots only.
    let roots: Vec<(usize, (u32, u32))> = (0..m)
        .filter(|&e| root[e] == e as u32)
        .map(|e| {
            let vertex = offsets.partition_point(|&o| o as usize <= e) - 1;
            (e, (influences[e].joint, part[vertex]))
        })
        .collect();
    let mut best: rig_geom::FastMap<(u32, u32), (Real, u32)> = Default::default();
    for &(r, key) in &roots {
        let cand = (mass[r], r as u32);
        let slot = best.entry(key).or_insert(cand);
        // Heaviest; ties to the lower entry.
        if cand.0 > slot.0 || (cand.0 == slot.0 && cand.1 < slot.1) {
            *slot = cand;
        }
    }
    let mut minor = vec![false; m];
    let mut any = false;
    for &(r, key) in &roots {
        let b = best[&key];
        minor[r] = b.1 != r as u32 && mass[r] < MINOR * b.0;
        any |= minor[r];
    }
    if !any {
        return Removed { offsets: offsets.to_vec(), removed: 0, lifted: false };
    }
    let drop = |e: usize| root[e] != NONE && minor[root[e] as usize];
    let n = offsets.len() - 1;
    let mut out = Vec::with_capacity(m);
    let mut new_offsets = Vec::with_capacity(offsets.len());
    new_offsets.push(0u32);
    let mut removed = 0;
    let mut lifted = false;
    for i in 0..n as u32 {
        let r = range(i);
        let (kept, total) = r
            .clone()
            .filter(|&e| !drop(e))
            .fold((0usize, 0.0), |(k, t), e| (k + 1, t + influences[e].weight));
        if kept == 0 || !(total > 0.0) {
            out.extend_from_slice(&influences[r]);
        } else {
            removed += (r.len() - kept) as u64;
            for e in r.filter(|&e| !drop(e)) {
                let x = influences[e];
                let weight = x.weight / total;
                lifted |= x.weight <= THRESHOLD && weight > THRESHOLD;
                out.push(Influence { weight, ..x });
            }
        }
        new_offsets.push(out.len() as u32);
    }
    *influences = out;
    Removed { offsets: new_offsets, removed, lifted }
}

/// What [`remove_islands`] did.
pub(crate) struct Removed {
    /// The new offsets of each vertex's influences.
    pub offsets: Vec<u32>,
    /// How many influences went.
    pub removed: u64,
    /// Whether normalising again lifted a weight over [`THRESHOLD`], so that it may form
    /// a new patch (otherwise a second pass finds nothing: patches only lost entries).
    pub lifted: bool,
}

/// No patch: an entry at or below the threshold.
const NONE: u32 = u32::MAX;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_patch_of_a_joint_is_removed_and_weights_renormalised() {
        // A path 0-1-2-3-4; joint 7 has weight at 0 and at 3-4 (two patches), less than
        // half as much at 3-4.
        let lists: Vec<Vec<(u32, Real)>> = vec![
            vec![(7, 0.8), (1, 0.2)],
            vec![(1, 1.0)],
            vec![(1, 1.0)],
            vec![(1, 0.9), (7, 0.1)],
            vec![(1, 0.75), (7, 0.25)],
        ];
        let mut offsets = vec![0u32];
        let mut influences = Vec::new();
        for l in &lists {
            influences.extend(l.iter().map(|&(joint, weight)| Influence { joint, weight }));
            offsets.push(influences.len() as u32);
        }
        let edges = [[0, 1], [1, 2], [2, 3], [3, 4]];
        let done = remove_islands(&offsets, &mut influences, edges.into_iter(), &[0; 5]);
        assert_eq!(done.removed, 2);
        assert_eq!(done.offsets, [0, 2, 3, 4, 5, 6]);
        assert!(!done.lifted, "joint 1's weights were above the threshold already");
        assert!(influences[4..].iter().all(|x| x.joint == 1 && x.weight == 1.0));
        // A second patch as heavy as half the first stays: both are the joint's.
        let mut even: Vec<Influence> = lists
            .iter()
            .flatten()
            .map(|&(joint, weight)| Influence {
                joint,
                weight: if joint == 7 { 0.8 } else { weight },
            })
            .collect();
        let done = remove_islands(&[0, 2, 3, 4, 6, 8], &mut even, edges.into_iter(), &[0; 5]);
        assert_eq!(done.removed, 0);
        // In another part of the mesh the second patch would stay.
        let mut influences2 = Vec::new();
        let mut offsets2 = vec![0u32];
        for l in &lists {
            influences2.extend(l.iter().map(|&(joint, weight)| Influence { joint, weight }));
            offsets2.push(influences2.len() as u32);
        }
        let done = remove_islands(
            &offsets2,
            &mut influences2,
            [[0, 1], [1, 2], [3, 4]].into_iter(),
            &[0, 0, 0, 1, 1],
        );
        assert_eq!(done.removed, 0);
    }

    /// Normalising a vertex again after its minor patch went can lift another joint's
    /// small weight over the threshold: that is reported, so the caller looks again.
    #[test]
    fn a_weight_lifted_over_the_threshold_is_reported() {
        // Joint 7's second patch at vertex 2 goes; there joint 3's 0.015 becomes 0.15.
        let lists: Vec<Vec<(u32, Real)>> =
            vec![vec![(7, 0.9), (1, 0.1)], vec![(1, 1.0)], vec![(1, 0.085), (7, 0.9), (3, 0.015)]];
        let mut offsets = vec![0u32];
        let mut influences = Vec::new();
        for l in &lists {
            influences.extend(l.iter().map(|&(joint, weight)| Influence { joint, weight }));
            offsets.push(influences.len() as u32);
        }
        // Joint 7's patch at 0 outweighs the one at 2 only with more mass: make 0 heavier
        // by a fourth vertex next to it.
        influences.push(Influence { joint: 7, weight: 1.0 });
        offsets.push(influences.len() as u32);
        let edges = [[0, 1], [1, 2], [0, 3]];
        let done = remove_islands(&offsets, &mut influences, edges.into_iter(), &[0; 4]);
        assert_eq!(done.removed, 1);
        assert!(done.lifted);
        let at2 = &influences[done.offsets[2] as usize..done.offsets[3] as usize];
        assert!(at2.iter().any(|x| x.joint == 3 && (x.weight - 0.15).abs() < 1e-12), "{at2:?}");
    }
}
