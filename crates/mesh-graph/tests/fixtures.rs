//! Invariants of mesh-graph on the bundled fixtures, looped over their property tags.

mod common;

use common::*;
use rig_ir::{EdgeKind, MeshGraph};

fn each_fixture(mut f: impl FnMut(&str, &[&str], &MeshGraph)) {
    let rows = read_tsv(&fixtures().join("INDEX.tsv"));
    assert!(rows.len() >= 7);
    for row in &rows {
        let tags: Vec<&str> = row["tags"].split(',').collect();
        let g = load_graph(&fixtures().join(&row["file"]));
        assert_eq!(
            g.source.polygons.triangles + g.source.polygons.quads + g.source.polygons.ngons,
            row["faces"].parse::<u64>().unwrap(),
            "{}: face count",
            row["file"]
        );
        f(&row["file"], &tags, &g);
    }
}

#[test]
fn tagged_properties_hold() {
    each_fixture(|name, tags, g| {
        let r = &g.report;
        if tags.contains(&"closed") {
            assert_eq!(r.repaired.boundary_edges, 0, "{name} is tagged closed");
        }
        if tags.contains(&"open") {
            assert!(r.exact.boundary_edges > 0, "{name} is tagged open");
        }
        if tags.contains(&"manifold") {
            assert_eq!(r.exact.nonmanifold_edges, 0, "{name} is tagged manifold");
        }
        if tags.contains(&"quads") {
            assert!(r.source_polygons.quads > 0, "{name} is tagged quads");
        }
        if tags.contains(&"ngons") {
            assert!(r.source_polygons.ngons > 0, "{name} is tagged ngons");
        }
        if tags.contains(&"seams") {
            assert!(
                !g.source.uv_corners.is_empty() && g.source.uvs.len() != g.source.positions.len(),
                "{name} is tagged seams: UVs indexed apart from positions"
            );
        }
        if tags.contains(&"split-vertices") {
            assert!(r.exact_duplicate_positions > 0, "{name} is tagged split-vertices");
        }
        if tags.contains(&"genus1") {
            // Euler characteristic V - E + F = 2 - 2g for a closed connected surface.
            let chi =
                r.repaired.vertices as i64 - r.repaired.edges as i64 + r.repaired.triangles as i64;
            assert_eq!(chi, 0, "{name} is tagged genus1");
        } else if tags.contains(&"closed")
            && tags.contains(&"manifold")
            && r.repaired.components == 1
        {
            let chi =
                r.repaired.vertices as i64 - r.repaired.edges as i64 + r.repaired.triangles as i64;
            assert_eq!(chi, 2, "{name}: closed genus-0 surface");
        }
    });
}

#[test]
fn graph_invariants_hold_on_every_fixture() {
    each_fixture(|name, _, g| {
        assert_eq!(component_count(g), 1, "{name}");
        // Normalised: centred bounding box with unit diagonal.
        let b = rig_geom::Aabb::of_points(&g.welded.positions);
        assert!((b.diagonal() - 1.0).abs() < 1e-12, "{name}: diagonal {}", b.diagonal());
        for c in b.center() {
            assert!(c.abs() < 1e-12, "{name}: centre {c}");
        }
        // Every mesh edge of a welded triangle is in E unless removed as spurious.
        let set: std::collections::HashSet<(u32, u32)> =
            g.edges.iter().filter(|e| e.kind == EdgeKind::Mesh).map(|e| (e.a, e.b)).collect();
        for t in &g.welded.triangles {
            for k in 0..3 {
                let (a, b) = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
                assert!(
                    set.contains(&(a, b)) || g.removed_edges.contains(&[a, b]),
                    "{name}: edge ({a},{b}) missing"
                );
            }
        }
        // Original corners survive: every source triangle maps to a welded one or was dropped.
        assert_eq!(g.welded.vertex_of_source.len(), g.source.positions.len());
    });
}

#[test]
fn output_is_deterministic() {
    let path = fixtures().join("spot_triangulated.obj");
    let a = rig_ir::encode_frame(&load_graph(&path)).unwrap();
    let b = rig_ir::encode_frame(&load_graph(&path)).unwrap();
    assert_eq!(a, b);
}

/// Scale and translation change nothing but the normalisation.
#[test]
fn normalised_graph_is_scale_and_translation_invariant() {
    let path = fixtures().join("hand_lowres.obj");
    let base = mesh_io::load_path(&path, None).unwrap();
    let g0 = mesh_graph::run(base.clone(), &Default::default()).unwrap();
    for (s, t) in [(1e-3, [5.0, -2.0, 1.0]), (1e3, [-400.0, 0.0, 7e3])] {
        let mut m = base.clone();
        for p in &mut m.positions {
            *p = [p[0] * s + t[0], p[1] * s + t[1], p[2] * s + t[2]];
        }
        let g = mesh_graph::run(m, &Default::default()).unwrap();
        assert_eq!(g.welded.triangles, g0.welded.triangles);
        assert_eq!(g.edges, g0.edges);
        for (a, b) in g.welded.positions.iter().zip(&g0.welded.positions) {
            assert!(rig_geom::dist(*a, *b) < 1e-9);
        }
    }
}

/// An STL export of a fixture (a soup: three corners per triangle, as every STL is) reads
/// back as the fixture's own connected mesh: one position per distinct point, so writers
/// export it welded instead of as loose triangles.
#[test]
fn an_stl_export_reads_back_as_a_connected_mesh() {
    for name in ["cat_lowres.obj", "hand_lowres.obj"] {
        let src = mesh_io::load_path(&fixtures().join(name), None).unwrap();
        let mut stl = vec![0u8; 80];
        stl.extend_from_slice(&(src.triangles.len() as u32).to_le_bytes());
        for t in &src.triangles {
            stl.extend_from_slice(&[0u8; 12]);
            for &v in t {
                for c in src.positions[v as usize] {
                    stl.extend_from_slice(&(c as f32).to_le_bytes());
                }
            }
            stl.extend_from_slice(&[0, 0]);
        }
        let back = mesh_io::load_bytes(&stl, "soup", None, None).unwrap();
        assert_eq!(back.format, "stl");
        assert_eq!(back.triangles.len(), src.triangles.len(), "{name}");
        // Every fixture position is used and distinct, so the counts agree exactly.
        assert_eq!(back.positions.len(), src.positions.len(), "{name}");
        let g = mesh_graph::run(back, &Default::default()).unwrap();
        assert_eq!(g.report.exact_duplicate_positions, 0, "{name}");
        assert_eq!(g.report.exact.components, 1, "{name}: one connected piece");
    }
}
