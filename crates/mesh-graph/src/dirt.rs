//! Whether a repaired mesh is too dirty to contract as it is (DESIGN 3.2): then
//! `contract` works on a watertight proxy of its solid instead.
//!
//! A dirty mesh gets its cracks welded and small holes filled, kept when that makes it
//! clean. Thresholds by measurement on the dev set: every clean dev mesh stays as it is —
//! the open wrist of `hand_lowres` (boundary 0.59 × the diagonal), `smplx`'s two eyeballs
//! and their 32 boundary edges, the horse's one non-manifold edge — while `wuson` (51
//! parts, 50 of them small pieces, which count for neither the parts nor the boundary;
//! boundary 2.7 × without them; 14 non-manifold edges) and
//! `alligator` (boundary 2.8 ×) qualify; synthetic soups, hole-punched and cut versions of
//! the cat qualify and are repaired into closed meshes.

use rig_ir::MeshGraph;

/// Boundary longer than this many bounding-box diagonals: holes everywhere or a torn,
/// open surface.
pub const MAX_BOUNDARY: f64 = 1.0;
/// More separate parts than this, small pieces (`rig_geom::small_pieces`) aside.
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
    // Small pieces (debris, buttons, eyes) do not count, as parts or for their boundary:
    // each contracts on its own and follows the body joint nearest it, and the proxy
    // would melt a body's fingers for them.
    let pieces = match r.components {
        0 | 1 => Vec::new(),
        _ => rig_geom::small_pieces(&g.welded.positions, &g.welded.triangles),
    };
    let parts = r.components - pieces.len() as u64;
    if parts > MAX_PARTS {
        return Some(format!("{parts} separate parts"));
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
        let in_piece = rig_geom::in_pieces(g.welded.positions.len(), &pieces);
        let body = rig_geom::body_triangles(&g.welded.triangles, &in_piece);
        // Normalised coordinates: the diagonal is 1.
        let length = rig_geom::boundary_length(&g.welded.positions, &body);
        if length > MAX_BOUNDARY {
            return Some(format!(
                "open: {} boundary edges, {length:.1} × the diagonal long",
                r.boundary_edges
            ));
        }
    }
    None
}
