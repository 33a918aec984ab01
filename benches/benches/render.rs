//! Criterion bench of `rig-render`: the mesh-graph picture (shaded mesh, 1024²) of cat and,
//! when `../shared/data` is present, of the 1.6M-face koala; one view and the 2×2 sheet.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rig_render::{Layer, Up, View};

fn bench(c: &mut Criterion) {
    let mut paths = vec![test_data::fixture("cat_lowres.obj")];
    let data = test_data::shared_data().unwrap_or_default();
    let big = data.join("meshes/koala_1600k_subdiv.ply.gz");
    if big.is_file() {
        paths.push(big);
    }
    let mut g = c.benchmark_group("render 1024");
    g.sample_size(10);
    for path in paths {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let graph =
            mesh_graph::run(mesh_io::load_path(&path, None).unwrap(), &Default::default()).unwrap();
        let w = &graph.welded;
        let bbox = rig_geom::Aabb::of_points(&w.positions);
        let layers = [Layer::Mesh {
            positions: &w.positions,
            triangles: &w.triangles,
            color: [0.6, 0.7, 0.9],
            alpha: 1.0,
        }];
        g.bench_function(BenchmarkId::new("iso view + png", &name), |b| {
            b.iter(|| rig_render::render(&layers, &bbox, View::Iso, Up::Y, 1024, 1024).to_png())
        });
        g.bench_function(BenchmarkId::new("2x2 sheet + png", &name), |b| {
            b.iter(|| rig_render::contact_sheet(&layers, &bbox, Up::Y, 1024).to_png())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
