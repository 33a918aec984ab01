//! The watertight proxy itself: a closed 2-manifold of the mesh's solid, whatever the
//! dirt.

use rig_geom::{Real, Vec3};
use rig_ir::{ProxyKind, SourceMesh};
use test_data::dirty;

fn volume(v: &[Vec3], t: &[[u32; 3]]) -> Real {
    t.iter()
        .map(|f| {
            let [a, b, c] = f.map(|i| v[i as usize]);
            rig_geom::dot(a, rig_geom::cross(b, c)) / 6.0
        })
        .sum()
}

/// The cat as a soup, with 5 % of its triangles in holes and cut into 40 pieces: each
/// proxy is one closed, manifold, outward surface (no boundary, no non-manifold edge or
/// vertex merged), whose volume is the clean cat's or up to 20 % more (the cells the
/// surface passes through are solid too: +12 % at the cat's 85 cells), and every welded
/// vertex of the user's mesh is within two cells of its proxy vertex. (mesh-graph's crack
/// weld and hole filling are off here: they would make each a closed cat again.)
#[test]
fn dirty_cats_get_closed_manifold_proxies_of_the_cats_volume() {
    let Some(path) = test_data::shared_mesh("cat_lowres.obj") else { return };
    let m = mesh_io::load_path(&path, None).unwrap();
    let clean = volume(&m.positions, &m.triangles);
    let with = |(positions, triangles): (Vec<Vec3>, Vec<[u32; 3]>)| SourceMesh {
        positions,
        triangles,
        ..Default::default()
    };
    for (what, mesh) in [
        ("soup", with(dirty::soup(&m.positions, &m.triangles, 11))),
        ("holes", with(dirty::holes(&m.positions, &m.triangles, 0.05, 12))),
        ("cut", with(dirty::cut(&m.positions, &m.triangles, 40, 13))),
    ] {
        let options = mesh_graph::Options {
            weld_tolerance: 0.0,
            crack_ratio: 0.0,
            fill_holes_below: 0.0,
            ..Default::default()
        };
        let g = mesh_graph::run(mesh, &options).unwrap();
        assert!(g.report.dirty.is_some(), "{what}");
        let options = contract::Options { max_iterations: 1, ..Default::default() };
        let c = contract::run(g, &options).unwrap();
        let px = c.proxy.as_ref().unwrap();
        assert_eq!(px.kind, ProxyKind::Watertight, "{what}");
        let pg = px.graph.as_deref().unwrap();
        let r = &pg.report.exact;
        assert_eq!(
            (r.components, r.boundary_edges, r.nonmanifold_edges),
            (1, 0, 0),
            "{what}: {r:?}"
        );
        assert_eq!(pg.report.exact_duplicate_positions, 0, "{what}");
        let user: Vec<Vec3> =
            pg.welded.positions.iter().map(|&p| pg.normalization.to_user(p)).collect();
        let v = volume(&user, &pg.welded.triangles);
        let ratio = v / clean;
        eprintln!(
            "cat {what}: proxy {} vertices, volume {ratio:.3} of the clean cat's, {} cells",
            user.len(),
            px.cells
        );
        assert!((0.95..=1.2).contains(&ratio), "{what}: volume ratio {ratio:.3}");
        let cell = Real::from(px.cells).recip()
            * rig_geom::Aabb::of_points(&c.graph.welded.positions).diagonal();
        for (w, &q) in c.graph.welded.positions.iter().zip(&px.vertex_of) {
            let d = rig_geom::dist(*w, px.rest[q as usize]);
            assert!(d <= 2.0 * cell, "{what}: a vertex {d:.4} from its proxy vertex");
        }
    }
}

/// A double cone fanned from two vertices into 60,000 triangles: its normal matrix would
/// hold 1.8 billion entries around the apexes. `contract` refuses it with one line naming
/// the vertex instead of trying to allocate (by default the watertight proxy is tried
/// first and found too costly for its slivers).
#[test]
fn a_hub_vertex_is_refused_not_allocated() {
    let n = 30_000u32;
    let mut positions: Vec<Vec3> = (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * f64::from(k) / f64::from(n);
            [a.cos(), a.sin(), 0.0]
        })
        .collect();
    positions.extend([[0.0, 0.0, 1.0], [0.0, 0.0, -0.2]]);
    let triangles = (0..n).flat_map(|k| [[k, (k + 1) % n, n], [(k + 1) % n, k, n + 1]]).collect();
    let g = mesh_graph::run(
        SourceMesh { positions, triangles, ..Default::default() },
        &Default::default(),
    )
    .unwrap();
    assert!(g.report.dirty.as_deref().is_some_and(|d| d.contains("hub")), "{:?}", g.report.dirty);
    for proxy in [contract::ProxyMode::Auto, contract::ProxyMode::None] {
        let options = contract::Options { proxy, ..Default::default() };
        let e = contract::run(g.clone(), &options).unwrap_err();
        assert!(matches!(e, contract::Error::Dense { degree: 30_000, .. }), "{e}");
        assert!(e.to_string().contains("has 30000 neighbours"), "{e}");
    }
}
