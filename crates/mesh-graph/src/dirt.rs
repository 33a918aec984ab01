//! Whether a repaired mesh is too dirty to contract as it is (DESIGN 3.2): then
//! `contract` works on a watertight proxy of its solid instead.
//!
//! A dirty mesh gets its cracks welded and small holes filled, kept when that makes it
//! clean. Thresholds by measurement on the dev set: every clean dev mesh stays as it is —
//! the open wrist of `hand_lowres` (boundary 0.59 × the diagonal), `smplx`'s two eyeballs
//! and their 32 boundary edges, the horse's one non-manifold edge — while `wuson` (51
//! parts, boundary 6.7 ×, 14 non-manifold edges; 20 parts after the repairs) and
//! `alligator` (boundary 2.8 ×) qualify; synthetic soups, hole-punched and cut versions of
//! the cat qualify and are repaired into closed meshes.

use rig_ir::MeshGraph;

/// Boundary longer than this many bounding-box diagonals: holes everywhere or a torn,
/// open surface.
pub const MAX_BOUNDARY: f64 = 1.0;
/// More separate parts than this.
pub const MAX_PARTS: u64 = 8;
/// More non-manifold edges than this.
pub const MAX_NONMANIFOLD: u64 = 8;
/// A vertex with more edges than this (the hub of a fan-triangulated polygon or cone):
/// contraction's 2-ring pattern grows with the square of it.
pub const MAX_DEGREE: usize = 256;

/// Each welded vertex's number of graph edges.
pub fn degrees(g: &MeshGraph) -> Vec<usize> {
    let mut degree = vec![0usize; g.welded.positions.len()];
    for e in &g.edges {
        degree[e.a as usize] += 1;
        degree[e.b as usize] += 1;
    }
    degree
}

/// The reason to contract `g` on a watertight proxy, or `None` for a clean enough mesh.
pub fn watertight_reason(g: &MeshGraph) -> Option<String> {
    let r = &g.report.repaired;
    let tris = g.welded.triangles.len() as u64;
    if r.components >= 16 && r.components * 8 > tris {
        return Some(format!("a triangle soup ({} pieces of {tris} triangles)", r.components));
    }
    if r.components > MAX_PARTS {
        return Some(format!("{} separate parts", r.components));
    }
    if r.nonmanifold_edges > MAX_NONMANIFOLD {
        return Some(format!("{} non-manifold edges", r.nonmanifold_edges));
    }
    if let Some((v, &d)) = degrees(g).iter().enumerate().max_by_key(|&(_, d)| d) {
        if d > MAX_DEGREE {
            return Some(format!("vertex {v} has {d} edges (a fan's hub)"));
        }
    }
    if r.boundary_edges > 0 {
        // Normalised coordinates: the diagonal is 1.
        let length = rig_geom::boundary_length(&g.welded.positions, &g.welded.triangles);
        if length > MAX_BOUNDARY {
            return Some(format!(
                "open: {} boundary edges, {length:.1} × the diagonal long",
                r.boundary_edges
            ));
        }
    }
    None
}
