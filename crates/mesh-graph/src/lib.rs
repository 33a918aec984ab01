//! Stage 1 of meshrig: from a loaded [`SourceMesh`] to a [`MeshGraph`].
//!
//! 1. merge bit-identical positions and count the topology as found (components,
//!    boundary and non-manifold edges) — before any repair;
//! 2. weld positions closer than `weld_tolerance × bbox diagonal` (UV seams, soups);
//! 3. drop index-degenerate and duplicate triangles; flip those wound against their
//!    neighbours (each patch as most of it faces); weld cracks (boundary vertices much
//!    closer than their own shortest edges) and fill holes (boundary loops up to a
//!    quarter of the diagonal around) from their own vertices;
//! 4. normalise: centre the bounding box on the origin, scale to unit diagonal;
//! 5. build the edge graph E; remove spurious edges (much longer than both the local
//!    edge lengths and the global median): if that splits a part off, step 6 reconnects
//!    it by its closest vertex pair, which is never longer than the edge removed;
//! 6. join components into one by the Euclidean minimum spanning tree over
//!    closest-vertex pairs between components (Borůvka rounds, kd-tree queries).
//!
//! Madaras, "Extraction of skinning data by mesh contraction with Collada 1.5 support",
//! section "graph conversion"; DESIGN.md 3.1.

mod dirt;
mod holes;
mod join;
mod orient;
mod report;
mod spurious;
mod topology;
mod weld;

use rig_geom::{Aabb, Vec3};
use rig_ir::{
    EdgeKind, GraphEdge, GraphReport, MeshGraph, Normalization, Real, SourceMesh, WeldedMesh,
};

pub use dirt::{degrees, watertight_reason, MAX_BOUNDARY, MAX_DEGREE, MAX_NONMANIFOLD, MAX_PARTS};
pub use report::report_text;
pub use topology::topology_counts;

/// Options of the `mesh-graph` stage; see `mesh-graph --help`.
#[derive(Debug, Clone)]
pub struct Options {
    /// Positions closer than this fraction of the bounding-box diagonal are welded.
    /// 0 welds only identical positions.
    pub weld_tolerance: Real,
    /// Boundary vertices closer than this fraction of the shortest edge at either of them
    /// are welded (a crack's two sides); 0 welds none.
    pub crack_ratio: Real,
    /// Boundary loops with a perimeter up to this fraction of the bounding-box diagonal
    /// are filled; 0 fills none.
    pub fill_holes_below: Real,
    /// An edge is spurious if longer than this many times the median edge length at
    /// both its ends…
    pub spurious_local_ratio: Real,
    /// …and longer than this many times the median edge length of the whole mesh.
    pub spurious_global_ratio: Real,
    /// Whether to look for spurious edges at all.
    pub remove_spurious: bool,
    /// Fewest triangles (after repair) accepted; fewer cannot be rigged.
    pub min_triangles: usize,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            weld_tolerance: 1e-6,
            crack_ratio: 0.05,
            fill_holes_below: 0.25,
            spurious_local_ratio: 10.0,
            spurious_global_ratio: 10.0,
            remove_spurious: true,
            min_triangles: 4,
        }
    }
}

/// Why a mesh cannot become a graph.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("mesh has {found} usable triangles after repair; rigging needs at least {needed}")]
    TooFewTriangles { found: usize, needed: usize },
    #[error("all {0} vertices coincide: the mesh has no extent")]
    NoExtent(usize),
    #[error("--{name} {value}: {why}")]
    BadOption { name: &'static str, value: Real, why: &'static str },
}

/// Runs stage 1.
pub fn run(source: SourceMesh, options: &Options) -> Result<MeshGraph, Error> {
    check_options(options)?;
    let mut report = GraphReport {
        source_vertices: source.positions.len() as u64,
        source_polygons: source.polygons,
        source_normals: source.normals.len() as u64,
        source_uvs: source.uvs.len() as u64,
        ..Default::default()
    };

    // 1. Bit-identical merge and the topology as found.
    let exact = weld::exact(&source.positions);
    report.exact_duplicate_positions = (source.positions.len() - exact.unique.len()) as u64;
    let exact_tris: Vec<[u32; 3]> =
        source.triangles.iter().map(|t| t.map(|v| exact.id_of[v as usize])).collect();
    report.exact = topology_counts(exact.unique.len(), &exact_tris);

    // 2. Tolerance weld, on the unique positions.
    let bbox = Aabb::of_points(&source.positions);
    let diag = bbox.diagonal();
    if diag <= 0.0 || !diag.is_finite() {
        return Err(Error::NoExtent(source.positions.len()));
    }
    let tol = options.weld_tolerance * diag;
    report.weld_tolerance = tol;
    let tol_weld = weld::within(&exact.unique, tol);
    report.welded_within_tolerance = (exact.unique.len() - tol_weld.unique.len()) as u64;
    let vertex_of_source: Vec<u32> =
        exact.id_of.iter().map(|&e| tol_weld.id_of[e as usize]).collect();

    // 3. Triangles on welded vertices; drop degenerate and duplicates.
    let mut unique = tol_weld.unique;
    let mut vertex_of_source = vertex_of_source;
    let on_welded = exact_tris.iter().map(|t| t.map(|v| tol_weld.id_of[v as usize]));
    let mut triangles = proper_triangles(unique.len(), on_welded, &mut report);
    report.triangles_flipped = orient::orient_consistently(&unique, &mut triangles);
    if triangles.len() < options.min_triangles {
        return Err(Error::TooFewTriangles {
            found: triangles.len(),
            needed: options.min_triangles,
        });
    }

    // 3b. Cracks welded and small holes filled — tried only on a mesh too dirty to
    // contract as it is, and kept only when they make it clean (a clean mesh with a short
    // boundary, such as smplx's, stays as it is; a mesh that goes through the proxy
    // anyway, such as wuson, goes as it was). (Nothing welded or dropped: the count as
    // found says whether there is a boundary at all.)
    let unchanged = unique.len() == exact.unique.len() && triangles.len() == exact_tris.len();
    let n_source = source.positions.len();
    let same_as_found = (exact.unique.len(), exact_tris.as_slice());
    if unchanged && report.exact.boundary_edges == 0 {
        let mut g =
            finish(unique, triangles, vertex_of_source, report, same_as_found, n_source, options)?;
        g.source = source;
        return Ok(g);
    }
    let mut plain = finish(
        unique.clone(),
        triangles.clone(),
        vertex_of_source.clone(),
        report.clone(),
        same_as_found,
        n_source,
        options,
    )?;
    if plain.report.dirty.is_some() {
        let mut boundary = holes::boundary_half_edges(unique.len(), &triangles);
        let (u, t, v) = (&mut unique, &mut triangles, &mut vertex_of_source);
        if repair(u, t, v, &mut boundary, &mut report, diag, options).is_some() {
            let mut g = finish(
                unique,
                triangles,
                vertex_of_source,
                report,
                same_as_found,
                n_source,
                options,
            )?;
            if g.report.dirty.is_none() {
                g.source = source;
                return Ok(g);
            }
        }
    }
    plain.source = source;
    Ok(plain)
}

/// Welds the cracks and fills the small holes of the mesh with the given boundary;
/// `None` if neither changed anything.
fn repair(
    unique: &mut Vec<Vec3>,
    triangles: &mut Vec<[u32; 3]>,
    vertex_of_source: &mut [u32],
    boundary: &mut Vec<[u32; 2]>,
    report: &mut GraphReport,
    diag: Real,
    options: &Options,
) -> Option<()> {
    if boundary.is_empty() {
        return None;
    }
    let pairs = holes::crack_pairs(unique, triangles, boundary, options.crack_ratio);
    if !pairs.is_empty() {
        let w = weld::merge(unique, &pairs);
        report.crack_vertices_welded = (unique.len() - w.unique.len()) as u64;
        for v in vertex_of_source.iter_mut() {
            *v = w.id_of[*v as usize];
        }
        let on_merged: Vec<[u32; 3]> =
            triangles.iter().map(|t| t.map(|v| w.id_of[v as usize])).collect();
        *unique = w.unique;
        *triangles = proper_triangles(unique.len(), on_merged.into_iter(), report);
        // The welded cracks join triangles that may be wound against each other.
        report.triangles_flipped += orient::orient_consistently(unique, triangles);
        *boundary = holes::boundary_half_edges(unique.len(), triangles);
    }
    if options.fill_holes_below > 0.0 && !boundary.is_empty() {
        let f = holes::fill_holes(unique, triangles, boundary, options.fill_holes_below * diag);
        report.holes_filled = f.holes_filled;
        report.hole_triangles_added = f.triangles.len() as u64;
        report.holes_left_open = f.holes_open;
        report.largest_open_hole = f.largest_open / diag;
        triangles.extend(f.triangles);
    }
    (report.crack_vertices_welded > 0 || report.holes_filled > 0).then_some(())
}

/// Steps 4–6 on the welded mesh: normalise, graph edges without spurious ones, components
/// joined; the graph's `source` is left empty for the caller.
fn finish(
    unique: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    vertex_of_source: Vec<u32>,
    mut report: GraphReport,
    (found_vertices, found_triangles): (usize, &[[u32; 3]]),
    n_source: usize,
    options: &Options,
) -> Result<MeshGraph, Error> {
    let (unique, triangles, vertex_of_source) =
        drop_unreferenced(unique, triangles, vertex_of_source);
    // 4. Normalise.
    let wbox = Aabb::of_points(&unique);
    let wdiag = wbox.diagonal();
    if wdiag <= 0.0 {
        return Err(Error::NoExtent(n_source));
    }
    let normalization = Normalization { center: wbox.center(), scale: 1.0 / wdiag };
    let positions: Vec<[Real; 3]> =
        unique.iter().map(|&p| normalization.to_normalized(p)).collect();
    let area_eps = 1e-14; // of a unit-diagonal mesh
    report.zero_area_triangles = triangles
        .iter()
        .filter(|t| {
            let [a, b, c] = t.map(|v| positions[v as usize]);
            rig_geom::triangle_area(a, b, c) <= area_eps
        })
        .count() as u64;
    // Nothing welded or dropped (the usual case): the counts as found stand.
    report.repaired = if unique.len() == found_vertices && triangles == found_triangles {
        report.exact
    } else {
        topology_counts(positions.len(), &triangles)
    };

    // 5. Graph edges and spurious ones.
    let mesh_edges = topology::unique_edges(&triangles);
    let sp = if options.remove_spurious {
        spurious::find(&positions, &mesh_edges, options)
    } else {
        spurious::Spurious::none(&positions, &mesh_edges)
    };
    report.median_edge_length = sp.median_length;
    report.spurious_length_threshold = sp.global_threshold;
    report.spurious_edges_removed = sp.removed.len() as u64;
    let kept: Vec<[u32; 2]> = {
        let removed: rig_geom::FastSet<[u32; 2]> = sp.removed.iter().copied().collect();
        mesh_edges.iter().copied().filter(|e| !removed.contains(e)).collect()
    };

    // 6. Join components.
    let joined = join::join_components(&positions, &kept);
    report.graph_components_before_join = joined.components_before as u64;
    report.joining_edges_added = joined.edges.len() as u64;
    report.graph_components_after = 1;

    let mut edges: Vec<GraphEdge> = kept
        .iter()
        .map(|&[a, b]| GraphEdge { a, b, kind: EdgeKind::Mesh })
        .chain(joined.edges.iter().map(|&[a, b]| GraphEdge { a, b, kind: EdgeKind::Joining }))
        .collect();
    edges.sort_unstable_by_key(|e| (e.a, e.b));

    let mut graph = MeshGraph {
        source: SourceMesh::default(),
        welded: WeldedMesh { positions, triangles, vertex_of_source },
        normalization,
        edges,
        removed_edges: sp.removed,
        report,
    };
    graph.report.dirty = watertight_reason(&graph);
    Ok(graph)
}

/// The welded mesh without the vertices no triangle uses (left over from deleted faces,
/// or by the welds and drops above): the source vertices welded into one follow the
/// nearest vertex that is kept. Kept, such a vertex became a part of its own, joined to
/// the mesh by an edge, that the contraction leaves where it is: a one-vertex limb
/// (a cat with holes read from OFF got two) — and a stray one far away widened the
/// normalisation. Nothing changes (not even the numbering) when every vertex is used.
fn drop_unreferenced(
    unique: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    vertex_of_source: Vec<u32>,
) -> (Vec<Vec3>, Vec<[u32; 3]>, Vec<u32>) {
    let mut used = vec![false; unique.len()];
    for t in &triangles {
        for &v in t {
            used[v as usize] = true;
        }
    }
    if !used.contains(&false) || !used.contains(&true) {
        return (unique, triangles, vertex_of_source);
    }
    let mut new_id = vec![u32::MAX; unique.len()];
    let mut kept = Vec::new();
    for (v, _) in used.iter().enumerate().filter(|(_, &u)| u) {
        new_id[v] = kept.len() as u32;
        kept.push(v as u32);
    }
    let tree = rig_geom::KdTree::with_subset(&unique, kept.clone());
    for v in (0..unique.len()).filter(|&v| !used[v]) {
        if let Some((near, _)) = tree.nearest(unique[v]) {
            new_id[v] = new_id[near as usize];
        }
    }
    let positions = kept.iter().map(|&v| unique[v as usize]).collect();
    let triangles = triangles.into_iter().map(|t| t.map(|v| new_id[v as usize])).collect();
    let vertex_of_source = vertex_of_source.into_iter().map(|v| new_id[v as usize]).collect();
    (positions, triangles, vertex_of_source)
}

/// `triangles` without those with a repeated corner and without repeats of an earlier
/// one (any order of corners), counted in `report`.
fn proper_triangles(
    n: usize,
    triangles: impl Iterator<Item = [u32; 3]>,
    report: &mut GraphReport,
) -> Vec<[u32; 3]> {
    let mut out = Vec::with_capacity(triangles.size_hint().0);
    for w in triangles {
        if w[0] == w[1] || w[1] == w[2] || w[0] == w[2] {
            report.degenerate_triangles_dropped += 1;
        } else {
            out.push(w);
        }
    }
    let repeated = topology::repeats(n, &out);
    let before = out.len();
    let mut k = 0;
    out.retain(|_| {
        k += 1;
        !repeated[k - 1]
    });
    report.duplicate_triangles_dropped += (before - out.len()) as u64;
    out
}

/// The options' own checks (also run by [`run`]): binaries call it before reading input.
pub fn check_options(o: &Options) -> Result<(), Error> {
    let bad = |name, value, why| Err(Error::BadOption { name, value, why });
    if !(o.weld_tolerance >= 0.0 && o.weld_tolerance < 0.1) {
        return bad("weld-tolerance", o.weld_tolerance, "must be in [0, 0.1)");
    }
    if !(o.crack_ratio >= 0.0 && o.crack_ratio <= 0.5) {
        return bad("crack-ratio", o.crack_ratio, "must be in [0, 0.5]");
    }
    if !(o.fill_holes_below >= 0.0 && o.fill_holes_below.is_finite()) {
        return bad("fill-holes", o.fill_holes_below, "must be 0 or positive");
    }
    if o.spurious_local_ratio.is_nan() || o.spurious_local_ratio <= 1.0 {
        return bad("spurious-local-ratio", o.spurious_local_ratio, "must be greater than 1");
    }
    if o.spurious_global_ratio.is_nan() || o.spurious_global_ratio <= 1.0 {
        return bad("spurious-global-ratio", o.spurious_global_ratio, "must be greater than 1");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn octahedron() -> SourceMesh {
        let (positions, triangles) = test_data::shapes::octahedron();
        SourceMesh { name: "octahedron".into(), positions, triangles, ..Default::default() }
    }

    /// Vertices no triangle uses — one inside near a corner, one far away — are not in
    /// the welded mesh: no joining edge to them, the normalisation of the octahedron
    /// alone, and their source vertices follow the nearest kept vertex.
    #[test]
    fn unreferenced_vertices_are_dropped_and_follow_their_nearest_vertex() {
        let clean = run(octahedron(), &Options::default()).unwrap();
        let mut m = octahedron();
        m.positions.insert(2, [0.0, 0.0, 0.9]);
        m.positions.push([40.0, 0.0, 0.0]);
        for t in &mut m.triangles {
            for v in t {
                *v += u32::from(*v >= 2);
            }
        }
        let g = run(m, &Options::default()).unwrap();
        assert_eq!(g.report.exact.unreferenced_vertices, 2);
        assert_eq!(g.report.repaired.unreferenced_vertices, 0);
        assert_eq!(g.welded.positions, clean.welded.positions);
        assert_eq!(g.welded.triangles, clean.welded.triangles);
        assert_eq!(g.normalization, clean.normalization);
        assert_eq!(g.report.joining_edges_added, 0);
        assert!(g.edges.iter().all(|e| e.kind == EdgeKind::Mesh));
        // Source 2 (inside, near +z) follows welded vertex 4 (+z); source 7 (far out on
        // +x) follows welded vertex 0 (+x); the others keep theirs.
        assert_eq!(g.welded.vertex_of_source, vec![0, 1, 4, 2, 3, 4, 5, 0]);
        rig_ir::Validate::validate(&g).unwrap();
    }
}
