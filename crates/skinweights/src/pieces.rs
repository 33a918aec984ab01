//! The bones weights are measured to, and small separate pieces.
//!
//! A small separate piece ([`rig_geom::small_pieces`]: an eyeball, a tooth, a buckle, one
//! strand of a tuft) moves rigidly with one bone whatever the method: the one nearest to
//! its centre (smooth weights would shear it).

use rig_geom::{add, closest_on_segment, dist2, dot, scale, sub, Real, Vec3};

pub use rig_geom::{components, small_pieces};

/// A leaf beyond which the mesh runs on as a tube for more than this many times its radius
/// (the 90th percentile of the distances from the axis) is a real joint in mid-limb, not
/// an end marker, and drives the rest of the limb.
pub const LEAF_REACH: Real = 4.0;

/// The bones weights are measured to: joint `owner[b]` drives the segment `a[b]`–`b[b]`,
/// from the joint to one of its children. A leaf is usually an end marker and drives no
/// bone: the last bone of a limb, its parent's, holds the tip. But where the mesh runs on
/// beyond a leaf as a tube longer than [`LEAF_REACH`] times its radius (a joint placed in
/// mid-limb, as riggedsimple's), the leaf drives a bone along that continuation. A single
/// joint drives its point.
#[derive(Debug, Clone, Default)]
pub(crate) struct Bones {
    pub a: Vec<Vec3>,
    pub b: Vec<Vec3>,
    pub owner: Vec<u32>,
}

impl Bones {
    pub(crate) fn new(centre: &[Vec3], children: &[Vec<usize>], positions: &[Vec3]) -> Bones {
        let mut bones = Bones::default();
        // The bone ending at each leaf, for the reach test.
        let mut ends_at: Vec<Option<usize>> = vec![None; centre.len()];
        for (k, kids) in children.iter().enumerate() {
            for &c in kids {
                if children[c].is_empty() {
                    ends_at[c] = Some(bones.len());
                }
                bones.push(centre[k], centre[c], k);
            }
        }
        if bones.owner.is_empty() {
            if !centre.is_empty() {
                bones.push(centre[0], centre[0], 0);
            }
            return bones;
        }
        // Vertices past the end of a leaf's bone (their nearest bone is it, at its end):
        // how far they reach along it, and how far from its axis they lie.
        let mut past: Vec<(Real, Vec<Real>)> = vec![(0.0, Vec::new()); bones.len()];
        for &p in positions {
            let Some(k) = bones.nearest(p) else { continue };
            let d = sub(bones.b[k], bones.a[k]);
            let l2 = dot(d, d);
            let along = dot(sub(p, bones.b[k]), d);
            if !(l2 > 0.0 && along >= 0.0) {
                continue;
            }
            let along = along / l2.sqrt();
            let radial = (dist2(p, bones.b[k]) - along * along).max(0.0).sqrt();
            past[k].0 = past[k].0.max(along);
            past[k].1.push(radial);
        }
        for (leaf, end) in ends_at.iter().enumerate() {
            let Some(k) = *end else { continue };
            let (reach, radial) = &mut past[k];
            if radial.is_empty() {
                continue;
            }
            let p90 = radial.len() * 9 / 10;
            let r = *radial.select_nth_unstable_by(p90, |x, y| x.total_cmp(y)).1;
            if *reach > LEAF_REACH * r {
                let d = sub(bones.b[k], bones.a[k]);
                let u = scale(d, 1.0 / dot(d, d).sqrt());
                bones.push(centre[leaf], add(centre[leaf], scale(u, *reach)), leaf);
            }
        }
        bones
    }

    fn push(&mut self, a: Vec3, b: Vec3, owner: usize) {
        self.a.push(a);
        self.b.push(b);
        self.owner.push(owner as u32);
    }

    pub(crate) fn len(&self) -> usize {
        self.owner.len()
    }

    /// Squared distance from `p` to bone `k`, and the bone's point nearest to `p`.
    #[inline]
    pub(crate) fn nearest_point(&self, k: usize, p: Vec3) -> (Real, Vec3) {
        let q = closest_on_segment(p, self.a[k], self.b[k]);
        (dist2(p, q), q)
    }

    /// The bone nearest to `p` (the lowest index among equals).
    pub(crate) fn nearest(&self, p: Vec3) -> Option<usize> {
        (0..self.len())
            .map(|k| (self.nearest_point(k, p).0, k))
            .min_by(|x, y| x.0.total_cmp(&y.0))
            .map(|x| x.1)
    }
}

/// The joint whose bone is nearest to the centre of `piece`.
pub(crate) fn owner_of(piece: &[u32], positions: &[Vec3], bones: &Bones) -> Option<u32> {
    let mut c = [0.0; 3];
    for &v in piece {
        let p = positions[v as usize];
        for k in 0..3 {
            c[k] += p[k];
        }
    }
    let c = c.map(|x| x / piece.len().max(1) as Real);
    bones.nearest(c).map(|b| bones.owner[b])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_leaf_in_mid_limb_drives_the_rest_of_it_and_an_end_marker_does_not() {
        // A limb of radius 0.1 along x, from 0 to 2; joints at 0 and 1.
        let limb: Vec<Vec3> = (0..=40)
            .flat_map(|i| {
                let x = i as Real * 0.05;
                [[x, 0.1, 0.0], [x, -0.1, 0.0], [x, 0.0, 0.1], [x, 0.0, -0.1]]
            })
            .collect();
        let centre = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
        let children = vec![vec![1], vec![]];
        let bones = Bones::new(&centre, &children, &limb);
        assert_eq!(bones.owner, [0, 1]);
        assert_eq!((bones.a[1], bones.b[1]), ([1.0, 0.0, 0.0], [2.0, 0.0, 0.0]));
        // With the leaf at 1.9 the limb ends 0.1 past it: an end marker.
        let centre = [[0.0, 0.0, 0.0], [1.9, 0.0, 0.0]];
        assert_eq!(Bones::new(&centre, &children, &limb).owner, [0]);
    }

    #[test]
    fn a_piece_goes_to_the_bone_nearest_its_centre() {
        let centre = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]];
        let children = vec![vec![1], vec![2], vec![]];
        let p = vec![[0.5, 0.1, 0.0], [0.5, 0.2, 0.0], [1.1, 0.6, 0.0], [1.2, 0.5, 0.0]];
        let bones = Bones::new(&centre, &children, &p);
        // The leaf drives no bone.
        assert_eq!(bones.owner, [0, 1]);
        let single = Bones::new(&centre[..1], &[vec![]], &p);
        assert_eq!(
            (single.owner.as_slice(), single.a[0], single.b[0]),
            (&[0][..], centre[0], centre[0])
        );
        assert_eq!(owner_of(&[0, 1], &p, &bones), Some(0));
        assert_eq!(owner_of(&[2, 3], &p, &bones), Some(1));
    }
}
