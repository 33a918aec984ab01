//! Contraction of very large meshes on a simplified proxy (DESIGN 3.2).
//!
//! The proxy is a vertex clustering of the welded mesh on a uniform grid whose cell size
//! is searched so that about `target` cells are occupied; each cluster becomes one vertex
//! at the mean of its members, and triangles whose corners fall into three different
//! clusters survive. The proxy goes through `mesh-graph` (so it is welded, repaired and
//! joined like any input) and is contracted; every original vertex then moves by the
//! inverse-distance-weighted displacement of its four nearest proxy vertices.

use rig_geom::{FastMap, FastSet, KdTree, Real, Vec3};
use rig_ir::{MeshGraph, SourceMesh};

/// The proxy graph (positions in the original's normalised frame, re-normalised by
/// mesh-graph) and, for every welded vertex, its proxy vertex; `None` when clustering
/// cannot give a usable mesh.
pub(crate) fn build(g: &MeshGraph, target: usize) -> Option<(MeshGraph, Vec<u32>)> {
    let v = &g.welded.positions;
    let cell_of = |p: &Vec3, h: Real| -> [i64; 3] { p.map(|c| (c / h).floor() as i64) };
    // The cells occupied at size h, counted over the cores (each block's set, then their
    // union), each cell packed into one integer: the bisection below counts 30 times.
    // (The normalised mesh lies within ±1, h ≥ 1e-5: 21 bits a coordinate hold it.)
    let count = |h: Real| {
        let pack = |p: &Vec3| {
            let [x, y, z] = cell_of(p, h).map(|c| (c + (1 << 20)) as u64 & ((1 << 21) - 1));
            (x << 42) | (y << 21) | z
        };
        let sets = rig_geom::par::blocks(v.len(), &|r| {
            let mut m: FastSet<u64> = FastSet::with_capacity_and_hasher(target, Default::default());
            m.extend(v[r].iter().map(pack));
            m
        });
        let mut sets = sets.into_iter();
        let mut all = sets.next().unwrap_or_default();
        for s in sets {
            all.extend(s);
        }
        all.len()
    };
    // Occupied cells grow like 1/h² on a surface: bisect log h.
    let (mut lo, mut hi) = (1e-5_f64.ln(), 0.5_f64.ln());
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        if count(mid.exp()) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let h = hi.exp();
    let mut id: FastMap<[i64; 3], u32> =
        FastMap::with_capacity_and_hasher(target * 2, Default::default());
    let mut sum: Vec<[Real; 4]> = Vec::new();
    let cluster: Vec<u32> = v
        .iter()
        .map(|p| {
            let k = *id.entry(cell_of(p, h)).or_insert_with(|| {
                sum.push([0.0; 4]);
                (sum.len() - 1) as u32
            });
            let s = &mut sum[k as usize];
            s[0] += p[0];
            s[1] += p[1];
            s[2] += p[2];
            s[3] += 1.0;
            k
        })
        .collect();
    let positions: Vec<Vec3> =
        sum.iter().map(|s| [s[0] / s[3], s[1] / s[3], s[2] / s[3]]).collect();
    let triangles: Vec<[u32; 3]> = g
        .welded
        .triangles
        .iter()
        .map(|t| t.map(|i| cluster[i as usize]))
        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
        .collect();
    let source = SourceMesh {
        name: "proxy".into(),
        format: "proxy".into(),
        positions,
        triangles,
        ..Default::default()
    };
    let options = mesh_graph::Options { weld_tolerance: 0.0, ..Default::default() };
    let pg = mesh_graph::run(source, &options).ok()?;
    let of = &pg.welded.vertex_of_source;
    let vertex_of = cluster.iter().map(|&c| of[c as usize]).collect();
    Some((pg, vertex_of))
}

/// Moves every original vertex by the interpolated displacement of the proxy:
/// `rest` and `moved` are the proxy's positions before and after, in the original's frame.
pub(crate) fn map_back(original: &[Vec3], rest: &[Vec3], moved: &[Vec3]) -> Vec<Vec3> {
    let tree = KdTree::new(rest);
    rig_geom::par::map_with(
        original.len(),
        &|| Vec::with_capacity(4),
        &|i, near: &mut Vec<(u32, Real)>| {
            let p = original[i];
            tree.k_nearest(p, 4, near);
            let mut w_sum = 0.0;
            let mut d = [0.0; 3];
            for &(j, d2) in near.iter() {
                let w = 1.0 / (d2.sqrt() + 1e-9);
                w_sum += w;
                let (a, b) = (rest[j as usize], moved[j as usize]);
                for c in 0..3 {
                    d[c] += w * (b[c] - a[c]);
                }
            }
            [p[0] + d[0] / w_sum, p[1] + d[1] / w_sum, p[2] + d[2] / w_sum]
        },
        &mut |_| {},
    )
}
