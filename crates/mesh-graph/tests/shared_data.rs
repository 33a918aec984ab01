//! mesh-graph on every mesh of `../shared/data`, checked against `MANIFEST.tsv`, an
//! independent computation of each file's topology after merging identical positions.

mod common;

use common::*;
use rig_ir::EdgeKind;

const READABLE: [&str; 5] = ["obj", "off", "ply", "ply.gz", "stl"];

#[test]
fn manifest_topology_matches_and_every_graph_is_connected() {
    let Some(data) = shared_data() else { return };
    let rows = read_tsv(&data.join("MANIFEST.tsv"));
    let mut checked = 0;
    let mut mismatches = Vec::new();
    for row in &rows {
        if !READABLE.contains(&row["format"].as_str()) {
            continue;
        }
        let path = data.join(&row["file"]);
        let g = load_graph(&path);
        let got = (
            g.report.exact.components,
            g.report.exact.boundary_edges,
            g.report.exact.nonmanifold_edges,
        );
        let want: (u64, u64, u64) = (
            row["components_welded"].parse().unwrap(),
            row["boundary_edges_welded"].parse().unwrap(),
            row["nonmanifold_edges_welded"].parse().unwrap(),
        );
        if got != want {
            mismatches.push(format!("{}: got {got:?}, manifest {want:?}", row["file"]));
        }
        assert_eq!(
            g.report.source_vertices,
            row["vertices"].parse::<u64>().unwrap(),
            "{}: vertex count",
            row["file"]
        );
        assert_eq!(component_count(&g), 1, "{}: graph is not connected", row["file"]);
        assert_eq!(g.report.graph_components_after, 1);
        checked += 1;
    }
    assert!(
        mismatches.is_empty(),
        "topology differs from MANIFEST.tsv:\n{}",
        mismatches.join("\n")
    );
    // Every OBJ/OFF/PLY/STL mesh of the data set: 12 in meshes/, 7 in rigged/.
    assert!(checked >= 19, "only {checked} meshes checked");
}

/// SMPL-X's eyeballs are separate components; each must be joined to the head (the top
/// of the body, Y up), close by, not to some far-away vertex.
#[test]
fn smplx_eyeballs_join_the_head() {
    let Some(data) = shared_data() else { return };
    let g = load_graph(&data.join("meshes/smplx_neutral.obj"));
    assert_eq!(g.report.graph_components_before_join, 3);
    let joining: Vec<_> = g.edges.iter().filter(|e| e.kind == EdgeKind::Joining).collect();
    assert_eq!(joining.len(), 2);
    let p = &g.welded.positions;
    let (ymin, ymax) = p.iter().fold((f64::MAX, f64::MIN), |(a, b), q| (a.min(q[1]), b.max(q[1])));
    for e in joining {
        let (a, b) = (p[e.a as usize], p[e.b as usize]);
        for q in [a, b] {
            let height = (q[1] - ymin) / (ymax - ymin);
            assert!(
                height > 0.85,
                "joining edge end at {height:.2} of the height, not in the head"
            );
        }
        // Normalised units: the diagonal is 1. An eyeball sits in its socket.
        assert!(rig_geom::dist(a, b) < 0.01, "joining edge is {} long", rig_geom::dist(a, b));
    }
}

/// The same mesh welded with and without the bit-identical split vertices of webxr's hand:
/// welding closes the 400 seam boundary edges the raw file has.
#[test]
fn webxr_hand_seams_weld_closed() {
    let Some(data) = shared_data() else { return };
    let g = load_graph(&data.join("rigged/webxr_hand_left/webxr_hand_left_bind.obj"));
    assert_eq!(g.report.exact_duplicate_positions, 201);
    assert_eq!(g.report.repaired.boundary_edges, 0);
    assert_eq!(g.report.repaired.components, 1);
    // Every source position maps to the welded vertex at the same place.
    for (s, &w) in g.welded.vertex_of_source.iter().enumerate() {
        let back = g.normalization.to_user(g.welded.positions[w as usize]);
        assert!(rig_geom::dist(back, g.source.positions[s]) < 1e-9);
    }
}
