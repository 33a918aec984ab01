//! The human-readable `--report`.

use std::fmt::Write;

use rig_ir::{GraphReport, TopologyCounts};

fn topo(out: &mut String, title: &str, t: &TopologyCounts) {
    let _ = writeln!(
        out,
        "  {title:<34} {} vertices, {} triangles, {} edges, {} components, {} boundary edges, {} non-manifold edges, {} unreferenced vertices",
        t.vertices, t.triangles, t.edges, t.components, t.boundary_edges, t.nonmanifold_edges, t.unreferenced_vertices
    );
}

/// Multi-line report of what was found and repaired.
pub fn report_text(r: &GraphReport) -> String {
    let mut s = String::new();
    let p = r.source_polygons;
    let _ = writeln!(
        s,
        "  {:<34} {} vertices, {} faces ({} triangles, {} quads, {} n-gons), {} normals, {} uvs",
        "source:",
        r.source_vertices,
        p.triangles + p.quads + p.ngons,
        p.triangles,
        p.quads,
        p.ngons,
        r.source_normals,
        r.source_uvs
    );
    topo(&mut s, "as found (identical positions merged):", &r.exact);
    let _ = writeln!(s, "  {:<34} {}", "identical positions merged:", r.exact_duplicate_positions);
    let _ = writeln!(
        s,
        "  {:<34} {} (tolerance {:.3e} in file units)",
        "further welded within tolerance:", r.welded_within_tolerance, r.weld_tolerance
    );
    let _ = writeln!(
        s,
        "  {:<34} {} degenerate, {} duplicate; {} zero-area kept",
        "triangles dropped:",
        r.degenerate_triangles_dropped,
        r.duplicate_triangles_dropped,
        r.zero_area_triangles
    );
    let _ = writeln!(
        s,
        "  {:<34} {} triangles flipped to face as their neighbours",
        "orientation:", r.triangles_flipped
    );
    let _ = writeln!(
        s,
        "  {:<34} {} boundary vertices welded; {} holes filled ({} triangles), {} left open{}",
        "cracks and holes:",
        r.crack_vertices_welded,
        r.holes_filled,
        r.hole_triangles_added,
        r.holes_left_open,
        if r.holes_left_open > 0 {
            format!(" (the longest {:.2} × the diagonal around)", r.largest_open_hole)
        } else {
            String::new()
        }
    );
    topo(&mut s, "after repair:", &r.repaired);
    let _ = writeln!(
        s,
        "  {:<34} {} removed (longer than {:.4} of the diagonal; median edge {:.4})",
        "spurious edges:",
        r.spurious_edges_removed,
        r.spurious_length_threshold,
        r.median_edge_length
    );
    let _ = writeln!(
        s,
        "  {:<34} {} before, {} joining edges added, {} after",
        "graph components:",
        r.graph_components_before_join,
        r.joining_edges_added,
        r.graph_components_after
    );
    let _ = writeln!(
        s,
        "  {:<34} {}",
        "watertight proxy:",
        match &r.dirty {
            Some(why) => format!("yes, by default ({why})"),
            None => "no (clean enough to contract as it is)".into(),
        }
    );
    s
}
