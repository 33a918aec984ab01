//! Stage 1 of meshrig: from a loaded [`SourceMesh`] to a [`MeshGraph`].
//!
//! 1. merge bit-identical positions and count the topology as found (components,
//!    boundary and non-manifold edges) — before any repair;
//! 2. weld positions closer than `weld_tolerance × bbox diagonal` (UV seams, soups);
//! 3. drop index-degenerate and duplicate triangles;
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
mod join;
mod report;
mod spurious;
mod topology;
mod weld;

use rig_geom::Aabb;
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
    let mut triangles = Vec::with_capacity(source.triangles.len());
    for t in &exact_tris {
        let w = t.map(|v| tol_weld.id_of[v as usize]);
        if w[0] == w[1] || w[1] == w[2] || w[0] == w[2] {
            report.degenerate_triangles_dropped += 1;
            continue;
        }
        triangles.push(w);
    }
    let repeated = topology::repeats(tol_weld.unique.len(), &triangles);
    let before = triangles.len();
    let mut k = 0;
    triangles.retain(|_| {
        k += 1;
        !repeated[k - 1]
    });
    report.duplicate_triangles_dropped += (before - triangles.len()) as u64;
    if triangles.len() < options.min_triangles {
        return Err(Error::TooFewTriangles {
            found: triangles.len(),
            needed: options.min_triangles,
        });
    }

    // 4. Normalise.
    let wbox = Aabb::of_points(&tol_weld.unique);
    let wdiag = wbox.diagonal();
    if wdiag <= 0.0 {
        return Err(Error::NoExtent(source.positions.len()));
    }
    let normalization = Normalization { center: wbox.center(), scale: 1.0 / wdiag };
    let positions: Vec<[Real; 3]> =
        tol_weld.unique.iter().map(|&p| normalization.to_normalized(p)).collect();
    let area_eps = 1e-14; // of a unit-diagonal mesh
    report.zero_area_triangles = triangles
        .iter()
        .filter(|t| {
            let [a, b, c] = t.map(|v| positions[v as usize]);
            rig_geom::triangle_area(a, b, c) <= area_eps
        })
        .count() as u64;
    // Nothing welded or dropped (the usual case): the counts as found stand.
    report.repaired = if positions.len() == exact.unique.len() && triangles == exact_tris {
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
        source,
        welded: WeldedMesh { positions, triangles, vertex_of_source },
        normalization,
        edges,
        removed_edges: sp.removed,
        report,
    };
    graph.report.dirty = watertight_reason(&graph);
    Ok(graph)
}

/// The options' own checks (also run by [`run`]): binaries call it before reading input.
pub fn check_options(o: &Options) -> Result<(), Error> {
    let bad = |name, value, why| Err(Error::BadOption { name, value, why });
    if !(o.weld_tolerance >= 0.0 && o.weld_tolerance < 0.1) {
        return bad("weld-tolerance", o.weld_tolerance, "must be in [0, 0.1)");
    }
    if o.spurious_local_ratio.is_nan() || o.spurious_local_ratio <= 1.0 {
        return bad("spurious-local-ratio", o.spurious_local_ratio, "must be greater than 1");
    }
    if o.spurious_global_ratio.is_nan() || o.spurious_global_ratio <= 1.0 {
        return bad("spurious-global-ratio", o.spurious_global_ratio, "must be greater than 1");
    }
    Ok(())
}
