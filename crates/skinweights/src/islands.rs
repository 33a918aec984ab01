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

/// Removes secondary patches in place; returns how many influences were removed.
pub(crate) fn remove_islands(
    offsets: &[u32],
    influences: &mut Vec<Influence>,
    edges: impl Iterator<Item = [u32; 2]>,
    part: &[u32],
) -> (Vec<u32>, u64) {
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
    // Mass of each patch, and the heaviest patch of each (joint, part).
    let n = offsets.len() - 1;
    let mut vertex_of = vec![0u32; m];
    for i in 0..n {
        for e in range(i as u32) {
            vertex_of[e] = i as u32;
        }
    }
    let mut mass = vec![0.0; m];
    for e in 0..m {
        if influences[e].weight > THRESHOLD {
            let r = sets.find(e as u32) as usize;
            mass[r] += influences[e].weight;
        }
    }
    let mut best: rig_geom::FastMap<(u32, u32), (Real, u32)> = Default::default();
    for e in 0..m {
        if influences[e].weight > THRESHOLD && sets.find(e as u32) == e as u32 {
            let key = (influences[e].joint, part[vertex_of[e] as usize]);
            let cand = (mass[e], e as u32);
            let slot = best.entry(key).or_insert(cand);
            // Heaviest; ties to the lower entry.
            if cand.0 > slot.0 || (cand.0 == slot.0 && cand.1 < slot.1) {
                *slot = cand;
            }
        }
    }
    let mut drop = vec![false; m];
    for e in 0..m {
        if influences[e].weight > THRESHOLD {
            let r = sets.find(e as u32);
            let key = (influences[e].joint, part[vertex_of[e] as usize]);
            drop[e] = best.get(&key).is_some_and(|b| b.1 != r && mass[r as usize] < MINOR * b.0);
        }
    }
    let mut out = Vec::with_capacity(m);
    let mut new_offsets = Vec::with_capacity(offsets.len());
    new_offsets.push(0u32);
    let mut removed = 0;
    for i in 0..n as u32 {
        let r = range(i);
        let kept: Vec<Influence> = r.clone().filter(|&e| !drop[e]).map(|e| influences[e]).collect();
        let total: Real = kept.iter().map(|x| x.weight).sum();
        if kept.is_empty() || !(total > 0.0) {
            out.extend_from_slice(&influences[r]);
        } else {
            removed += (r.len() - kept.len()) as u64;
            out.extend(kept.into_iter().map(|x| Influence { weight: x.weight / total, ..x }));
        }
        new_offsets.push(out.len() as u32);
    }
    *influences = out;
    (new_offsets, removed)
}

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
        let (offsets, removed) =
            remove_islands(&offsets, &mut influences, edges.into_iter(), &[0; 5]);
        assert_eq!(removed, 2);
        assert_eq!(offsets, [0, 2, 3, 4, 5, 6]);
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
        let (_, removed) =
            remove_islands(&[0, 2, 3, 4, 6, 8], &mut even, edges.into_iter(), &[0; 5]);
        assert_eq!(removed, 0);
        // In another part of the mesh the second patch would stay.
        let mut influences2 = Vec::new();
        let mut offsets2 = vec![0u32];
        for l in &lists {
            influences2.extend(l.iter().map(|&(joint, weight)| Influence { joint, weight }));
            offsets2.push(influences2.len() as u32);
        }
        let (_, removed) = remove_islands(
            &offsets2,
            &mut influences2,
            [[0, 1], [1, 2], [3, 4]].into_iter(),
            &[0, 0, 0, 1, 1],
        );
        assert_eq!(removed, 0);
    }
}
