//! Embedding: where a joint sits in its region, the region's volume, the limb's
//! thickness, and Au et al.'s boundary-ring refinement (`--ring-embedding`).

use rig_geom::{add, dist, scale, sub, InsideTester, Real, Vec3};
use rig_ir::{Contracted, Joint};

/// How many of a region's contracted positions [`Surface::deepest`] looks at.
const DEEPEST_SAMPLES: usize = 512;
/// A junction's middle is at most this many times its depth from the joint; a deeper
/// point farther away must not make the joint's bones leave the surface more.
const DEEPEST_REACH: Real = 1.5;
/// Points per bone (ends excluded, plus one) at which [`Surface::deepest`] tests that a
/// bone stays inside.
const BONE_SAMPLES: usize = 8;

/// The surface a skeleton is embedded in (normalised positions).
pub(crate) struct Surface<'a> {
    pub orig: &'a [Vec3],
    pub cpos: &'a [Vec3],
    pub area: &'a [Real],
    /// For closed meshes.
    pub inside: Option<&'a InsideTester<'a>>,
    /// Vertices of small separate pieces (eyes, teeth): they neither place a joint nor
    /// make a tip (empty: none).
    pub in_piece: &'a [bool],
}

impl Surface<'_> {
    /// A limb's thickness over these vertices: the median distance from their original to
    /// their contracted, near-medial positions (`None` for no vertices).
    pub(crate) fn thickness(&self, vs: impl Iterator<Item = u32>) -> Option<Real> {
        let mut t: Vec<Real> =
            vs.map(|v| dist(self.orig[v as usize], self.cpos[v as usize])).collect();
        let mid = t.len() / 2;
        (!t.is_empty()).then(|| *t.select_nth_unstable_by(mid, |x, y| x.total_cmp(y)).1)
    }

    /// Where a node with these vertices sits: the centroid of their original positions.
    /// Small separate pieces' vertices do not count where there are others. The centroid of
    /// a curved surface patch (an ear, a bent paw) can fall outside a
    /// closed mesh: then the centroid of their contracted positions, which medial
    /// attraction keeps inside, or else the inside contracted vertex nearest to it.
    /// Returns whether it was moved.
    pub(crate) fn place(&self, ms: &[u32]) -> (Vec3, bool) {
        let own: Vec<u32>;
        let ms = if self.in_piece.is_empty() {
            ms
        } else {
            own = ms.iter().copied().filter(|&v| !self.in_piece[v as usize]).collect();
            if own.is_empty() {
                ms
            } else {
                &own
            }
        };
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

    /// The deepest point of a region: of its vertices' contracted (near-medial) positions
    /// inside the surface, the one farthest from the nearest surface vertex that lies within
    /// [`DEEPEST_REACH`] × that depth of `from` (where the joint is now) or whose bones to
    /// `ends` (its tree neighbours) leave the surface no more than they do from `from`.
    /// Where limbs meet (the hips) a region's centroid lies near the surface between them
    /// (the crotch); this is the middle of the junction. A region that spans an arc of a
    /// ring (bob's body, genus 1) can be deepest far along the arc, on the other side of
    /// the hole from a neighbour: its bone would cross the hole. `None` when no contracted
    /// position qualifies.
    pub(crate) fn deepest(
        &self,
        ms: &[u32],
        from: Vec3,
        ends: &[Vec3],
        surface: &rig_geom::KdTree,
    ) -> Option<Vec3> {
        // At most DEEPEST_SAMPLES positions, spread over the region; the inside tests (three
        // ray casts each) only for the deepest few, in order, until one passes.
        let step = ms.len().div_ceil(DEEPEST_SAMPLES).max(1);
        let mut depth: Vec<(Real, Vec3)> = ms
            .iter()
            .step_by(step)
            .map(|&v| self.cpos[v as usize])
            .map(|q| (surface.nearest(q).map_or(0.0, |x| x.1), q))
            .collect();
        depth.sort_by(|a, b| {
            b.0.total_cmp(&a.0).then(a.1.partial_cmp(&b.1).unwrap_or(std::cmp::Ordering::Equal))
        });
        let Some(inside) = self.inside else {
            return depth.first().map(|x| x.1);
        };
        // How many of the bones' sample points are outside.
        let outside = |q: Vec3| {
            let at = |e: Vec3, i: usize| add(q, scale(sub(e, q), i as Real / BONE_SAMPLES as Real));
            ends.iter()
                .map(|&e| (1..BONE_SAMPLES).filter(|&i| !inside.contains(at(e, i))).count())
                .sum::<usize>()
        };
        let now = outside(from);
        depth.into_iter().find_map(|(d2, q)| {
            let near = dist(q, from) <= DEEPEST_REACH * d2.sqrt();
            (inside.contains(q) && (near || outside(q) <= now)).then_some(q)
        })
    }

    /// A region's volume, estimated as Σ (vertex area × distance to the joint) / 3.
    pub(crate) fn volume(&self, ms: &[u32], c: Vec3) -> Real {
        ms.iter().map(|&v| self.area[v as usize] * dist(self.orig[v as usize], c)).sum::<Real>()
            / 3.0
    }
}

/// Au et al.'s embedding refinement: a joint with two or more tree neighbours moves to
/// the length-weighted mean of the centres of the boundary rings between its region and
/// theirs (each ring's centre is the mean of its edges' midpoints, on the original
/// surface) — the middle of the limb's cross-sections rather than the centroid of a patch
/// that may lean to one side. Leaves keep the centroid of their region. On a closed mesh a
/// position outside the surface is not taken.
pub(crate) fn refine_embedding(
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
        let mid = scale(add(pa, pb), 0.5 * len);
        let r = rings.entry((a.min(b), a.max(b))).or_insert(([0.0; 3], 0.0));
        r.0 = add(r.0, mid);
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
                    sum = add(sum, m);
                    weight += len;
                }
            }
        }
        if weight == 0.0 {
            continue;
        }
        let p = scale(sum, 1.0 / weight);
        if inside.is_none_or(|t| t.contains(p)) {
            joint.position = g.normalization.to_user(p);
        }
    }
}

pub(crate) fn centroid(points: impl Iterator<Item = Vec3>) -> Vec3 {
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
pub(crate) fn vertex_areas(v: &[Vec3], tris: &[[u32; 3]]) -> Vec<Real> {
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
