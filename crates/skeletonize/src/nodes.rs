//! The node tree while it is simplified, and the split of leaves at separate tips.

use rig_geom::{dist, Graph, Real, Vec3};

use crate::embed::Surface;
use crate::tips;

/// The node tree while it is simplified: parent links over curve nodes (`u32::MAX` for
/// the root), each node's welded vertices, position and region volume, and which nodes
/// were merged away; `order` lists the nodes parents first.
pub(crate) struct Nodes {
    pub members: Vec<Vec<u32>>,
    pub parent: Vec<u32>,
    pub removed: Vec<bool>,
    pub centre: Vec<Vec3>,
    pub volume: Vec<Real>,
    /// Whether `Surface::place` moved the node inside the surface.
    pub moved: Vec<bool>,
    pub order: Vec<u32>,
}

impl Nodes {
    pub(crate) fn sizes(&self) -> Vec<usize> {
        self.members.iter().map(Vec::len).collect()
    }

    /// Places again (position, volume) every node still alive whose region grew since
    /// `before` (merging only ever hands vertices to the nodes that stay).
    pub(crate) fn replace_grown(&mut self, surface: &Surface, before: &[usize]) {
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
pub(crate) fn split_tips(
    nodes: &mut Nodes,
    surface: &Surface,
    graph: &Graph,
    root: u32,
    ratio: Real,
) -> u64 {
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
        // Small separate pieces (an eyeball joined to the head) are no tips: they stay
        // with the stem.
        let (region, pieces): (Vec<u32>, Vec<u32>) = nodes.members[au]
            .iter()
            .partition(|&&v| surface.in_piece.is_empty() || !surface.in_piece[v as usize]);
        let Some(mut split) =
            tips::split_region(&region, graph, &height, surface.area, &mut local, t)
        else {
            continue;
        };
        split.stem.extend(pieces);
        split.stem.sort_unstable();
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

/// Hands every node that stands for a small separate piece (most of its vertices lie in
/// one, `in_piece`) to its nearest ancestor that does not, with its vertices and its
/// children: an eyeball, a tooth or a strand of a tuft gets no joint of its own. The root
/// is never handed on. Returns how many nodes were removed.
pub(crate) fn absorb_pieces(nodes: &mut Nodes, in_piece: &[bool]) -> u64 {
    let mut removed = 0;
    for i in 0..nodes.order.len() {
        let a = nodes.order[i] as usize;
        let p = nodes.parent[a];
        if nodes.removed[a] || p == u32::MAX {
            continue;
        }
        let ms = &nodes.members[a];
        let inside = ms.iter().filter(|&&v| in_piece[v as usize]).count();
        if 2 * inside <= ms.len() {
            continue;
        }
        // Parents come first in `order`, so `p` is already a node that stays.
        let moved = std::mem::take(&mut nodes.members[a]);
        nodes.members[p as usize].extend(moved);
        for c in 0..nodes.parent.len() {
            if nodes.parent[c] == a as u32 {
                nodes.parent[c] = p;
            }
        }
        nodes.removed[a] = true;
        removed += 1;
    }
    removed
}
