//! Separate tips inside one leaf region.
//!
//! A leaf region normally ends in one tip. Where the collapse left one chain for two
//! extremities, the leaf's region holds both: koala_100k's head region holds an ear as
//! well as the snout; limbs that touch along their length contract into one band and end
//! in two paws. Such a region is found and split from the surface alone: f =
//! geodesic distance over the mesh from the root joint; its maxima in the region are tips
//! (the superlevel filtration runs over the region's own edges), and a tip is *separate*
//! when its persistence (the drop in f from the tip to the saddle where its superlevel
//! component meets a higher tip's, elder rule) is at least `min_persistence` and the
//! surface above that saddle has at least `min_area` (a bump or the corner of a flat ear
//! has little). Each separate tip's part is the vertices of its component just before it
//! met another separate tip's; the rest (the shared stem) stays with the leaf.

use rig_geom::{Graph, Real};

/// The parts of one region, one per separate tip (at least two); every other vertex of the
/// region is in `stem`.
pub(crate) struct Split {
    pub parts: Vec<Vec<u32>>,
    pub stem: Vec<u32>,
}

/// Local state of one superlevel component.
struct Component {
    /// The highest vertex (local index) and its height.
    tip: u32,
    height: Real,
    /// Vertices (local) not yet handed to a part or the stem, and their area; `None` once
    /// the component holds two separate tips (closed).
    open: Option<(Vec<u32>, Real)>,
}

/// When a tip counts as separate.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Thresholds {
    pub min_persistence: Real,
    pub min_area: Real,
}

/// Splits a leaf's `region` (welded vertex ids) among its separate tips, or returns `None`
/// when it has fewer than two. `graph` is the mesh graph, `height` the geodesic distance
/// from the root of every welded vertex, `area` their areas; `local` is scratch of one
/// `u32::MAX` per welded vertex, left as found.
pub(crate) fn split_region(
    region: &[u32],
    graph: &Graph,
    height: &[Real],
    area: &[Real],
    local: &mut [u32],
    t: Thresholds,
) -> Option<Split> {
    if region.len() < 3 {
        return None;
    }
    for (i, &v) in region.iter().enumerate() {
        local[v as usize] = i as u32;
    }
    let split = split_marked(region, graph, height, area, local, t);
    for &v in region {
        local[v as usize] = u32::MAX;
    }
    split
}

fn split_marked(
    region: &[u32],
    graph: &Graph,
    height: &[Real],
    area: &[Real],
    local: &[u32],
    t: Thresholds,
) -> Option<Split> {
    let n = region.len();
    let inside = |w: u32| Some(local[w as usize]).filter(|&j| j != u32::MAX);
    let f: Vec<Real> = region.iter().map(|&v| height[v as usize]).collect();
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.sort_by(|&a, &b| f[b as usize].total_cmp(&f[a as usize]).then(a.cmp(&b)));

    // Superlevel filtration with union-find; components merge by the elder rule.
    let mut uf = petgraph::unionfind::UnionFind::<u32>::new(n);
    let mut comp: Vec<Option<Component>> = (0..n).map(|_| None).collect();
    let mut done = vec![false; n];
    let mut parts: Vec<Vec<u32>> = Vec::new();
    let mut stem: Vec<u32> = Vec::new();
    for &i in &order {
        let v = region[i as usize];
        let mut roots: Vec<u32> = graph
            .neighbours(v)
            .filter_map(|(w, _)| inside(w))
            .filter(|&j| done[j as usize])
            .map(|j| uf.find_mut(j))
            .collect();
        roots.sort_unstable();
        roots.dedup();
        done[i as usize] = true;
        let own_area = area[v as usize];
        if roots.is_empty() {
            let open = Some((vec![i], own_area));
            comp[i as usize] = Some(Component { tip: i, height: f[i as usize], open });
            continue;
        }
        // Eldest first (highest tip; ties to the lower tip index).
        roots.sort_by(|&a, &b| {
            let (ca, cb) = (comp[a as usize].as_ref().unwrap(), comp[b as usize].as_ref().unwrap());
            cb.height.total_cmp(&ca.height).then(ca.tip.cmp(&cb.tip))
        });
        let mut acc = comp[roots[0] as usize].take().unwrap();
        for &r in &roots[1..] {
            let young = comp[r as usize].take().unwrap();
            let saddle = f[i as usize];
            let stands_out = |c: &Component| match &c.open {
                None => true, // it holds two separate tips already
                Some((_, a)) => c.height - saddle >= t.min_persistence && *a >= t.min_area,
            };
            if stands_out(&young) {
                // A branch: each side's open vertices become its tip's part (a bump that
                // is the elder only by height stays with the stem).
                let elder_is_tip = stands_out(&acc);
                for (open, is_tip) in [(acc.open.take(), elder_is_tip), (young.open, true)] {
                    match open {
                        Some((list, _)) if is_tip => parts.push(list),
                        Some((list, _)) => stem.extend(list),
                        None => {}
                    }
                }
            } else {
                let (list, a) = young.open.expect("a closed component always stands out");
                match &mut acc.open {
                    Some((own, own_a)) => {
                        own.extend(list);
                        *own_a += a;
                    }
                    None => stem.extend(list),
                }
            }
        }
        match &mut acc.open {
            Some((own, a)) => {
                own.push(i);
                *a += own_area;
            }
            None => stem.push(i),
        }
        for &r in &roots[1..] {
            uf.union(roots[0], r);
        }
        uf.union(roots[0], i);
        let root = uf.find_mut(i);
        comp[root as usize] = Some(acc);
    }
    // Components that never met a separate tip hand their vertices to the stem.
    for c in comp.into_iter().flatten() {
        if let Some((list, _)) = c.open {
            stem.extend(list);
        }
    }
    if parts.len() < 2 {
        return None;
    }
    let global = |l: Vec<u32>| -> Vec<u32> {
        let mut g: Vec<u32> = l.into_iter().map(|i| region[i as usize]).collect();
        g.sort_unstable();
        g
    };
    Some(Split { parts: parts.into_iter().map(global).collect(), stem: global(stem) })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A path 0..=8 with heights 0 1 2 3 2 1 2 3 4: tips at 3 (persistence 2, saddle at 5)
    /// and 8 (the highest), unit area per vertex.
    fn path() -> (Graph, Vec<Real>, Vec<Real>) {
        let p: Vec<rig_geom::Vec3> = (0..9).map(|i| [i as Real, 0.0, 0.0]).collect();
        let g = Graph::new(&p, (0..8).map(|i| [i, i + 1]));
        let h = vec![0.0, 1.0, 2.0, 3.0, 2.0, 1.0, 2.0, 3.0, 4.0];
        (g, h, vec![1.0; 9])
    }

    #[test]
    fn two_tips_that_stand_out_split_at_their_saddle() {
        let (g, h, a) = path();
        let region: Vec<u32> = (0..9).collect();
        let mut local = vec![u32::MAX; 9];
        let t = Thresholds { min_persistence: 1.5, min_area: 3.0 };
        let s = split_region(&region, &g, &h, &a, &mut local, t).expect("two tips");
        let mut parts = s.parts.clone();
        parts.sort();
        assert_eq!(parts, vec![vec![1, 2, 3, 4], vec![6, 7, 8]]);
        assert_eq!(s.stem, vec![0, 5]);
        assert!(local.iter().all(|&l| l == u32::MAX), "scratch left as found");
    }

    #[test]
    fn a_low_or_small_tip_is_no_split() {
        let (g, h, a) = path();
        let region: Vec<u32> = (0..9).collect();
        let mut local = vec![u32::MAX; 9];
        for t in [
            Thresholds { min_persistence: 2.5, min_area: 0.0 },
            Thresholds { min_persistence: 0.0, min_area: 4.5 },
        ] {
            assert!(split_region(&region, &g, &h, &a, &mut local, t).is_none(), "{t:?}");
        }
        // Only part of the path: one tip left.
        let half: Vec<u32> = (0..5).collect();
        let t = Thresholds { min_persistence: 0.0, min_area: 0.0 };
        assert!(split_region(&half, &g, &h, &a, &mut local, t).is_none());
    }
}
