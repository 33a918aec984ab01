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

/// Dirty versions of the cat and smpl_man made here (`test_data::dirty`), with the
/// tolerance weld off: a soup of loose triangles and 40 pieces cut along random planes
/// (every copy of a vertex moved by up to 1e-6 of the diagonal) weld back across their
/// cracks into exactly the clean mesh's topology; 5 % of the triangles punched out in
/// small holes are filled — closed, manifold, consistently oriented, one part. With both
/// repairs off the soup stays a soup. hand_lowres's open wrist (0.59 of the diagonal
/// around) stays open.
#[test]
fn cracks_weld_and_small_holes_fill_back_to_a_closed_mesh() {
    let Some(data) = shared_data() else { return };
    let no_weld = mesh_graph::Options { weld_tolerance: 0.0, ..Default::default() };
    let run = |m: &rig_ir::SourceMesh, (positions, triangles), o: &mesh_graph::Options| {
        let dirty = rig_ir::SourceMesh { positions, triangles, ..m.clone() };
        mesh_graph::run(dirty, o).unwrap()
    };
    for (name, seed) in [("cat_lowres.obj", 4), ("smpl_man.obj", 1)] {
        let m = mesh_io::load_path(&data.join("meshes").join(name), None).unwrap();
        let clean = mesh_graph::run(m.clone(), &no_weld).unwrap().report.repaired;
        assert_eq!((clean.components, clean.boundary_edges), (1, 0), "{name}");
        for (what, variant) in [
            ("soup", test_data::dirty::soup(&m.positions, &m.triangles, seed)),
            ("cut", test_data::dirty::cut(&m.positions, &m.triangles, 40, seed + 1)),
        ] {
            let g = run(&m, variant.clone(), &no_weld);
            assert!(g.report.exact.components > 8, "{name} {what}: not torn");
            assert!(g.report.crack_vertices_welded > 0);
            assert_eq!(g.report.repaired, clean, "{name} {what}");
            assert_eq!(g.report.dirty, None, "{name} {what}");
            // Each source vertex is welded to a vertex at its place.
            for (s, &w) in g.welded.vertex_of_source.iter().enumerate() {
                let back = g.normalization.to_user(g.welded.positions[w as usize]);
                let d = rig_geom::dist(back, g.source.positions[s]) * g.normalization.scale;
                assert!(d < 1e-5, "{name} {what}: source vertex {s} moved {d:.1e}");
            }
            if what == "soup" {
                let off =
                    mesh_graph::Options { crack_ratio: 0.0, fill_holes_below: 0.0, ..no_weld };
                let g = run(&m, variant, &off);
                assert_eq!(g.report.crack_vertices_welded, 0);
                assert!(g.report.repaired.components > 1000, "{name}: the soup stays a soup");
            }
        }
        let g =
            run(&m, test_data::dirty::holes(&m.positions, &m.triangles, 0.05, seed + 2), &no_weld);
        let r = &g.report;
        assert!(r.exact.boundary_edges > 100, "{name}: holes");
        assert!(r.holes_filled > 50 && r.holes_left_open == 0, "{name}: {r:?}");
        assert_eq!((r.repaired.boundary_edges, r.repaired.nonmanifold_edges), (0, 0), "{name}");
        assert_eq!(r.repaired.components, 1, "{name}");
        assert_eq!(r.dirty, None, "{name}");
        let mut directed: Vec<[u32; 2]> = g
            .welded
            .triangles
            .iter()
            .flat_map(|t| (0..3).map(move |k| [t[k], t[(k + 1) % 3]]))
            .collect();
        directed.sort_unstable();
        let n = directed.len();
        directed.dedup();
        assert_eq!(directed.len(), n, "{name}: a filled hole is oriented against its rim");
    }
    // hand_lowres is clean (its open wrist is short): left as it is. With holes punched
    // into it, they are filled and the wrist, 0.59 of the diagonal around, stays open.
    let hand = load_graph(&data.join("meshes/hand_lowres.obj"));
    assert_eq!((hand.report.holes_filled, hand.report.repaired.boundary_edges), (0, 16));
    let m = mesh_io::load_path(&data.join("meshes/hand_lowres.obj"), None).unwrap();
    let g = run(&m, test_data::dirty::holes(&m.positions, &m.triangles, 0.05, 7), &no_weld);
    let r = &g.report;
    // (Measured: 48 filled, the wrist and one 7-edge loop left open.)
    assert!(r.holes_filled > 10 && r.holes_left_open <= 2, "{r:?}");
    assert!((r.largest_open_hole - 0.59).abs() < 0.01, "{}", r.largest_open_hole);
    assert!(r.repaired.boundary_edges < 40 && r.dirty.is_none(), "{r:?}");
}
