//! Criterion bench of stage 2 (the whole contraction, default options) on the fixtures
//! and, when `../shared/data` is present, armadillo (29k faces) and koala (100k faces).

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

fn bench(c: &mut Criterion) {
    let mut paths: Vec<PathBuf> =
        ["bob_small.ply", "cat_lowres.obj"].iter().map(|m| test_data::fixture(m)).collect();
    let data = test_data::shared_data().unwrap_or_default();
    for m in ["armadillo_29k.obj", "koala_100k.obj"] {
        let p = data.join("meshes").join(m);
        if p.is_file() {
            paths.push(p);
        }
    }
    let mut g = c.benchmark_group("contract");
    g.sample_size(10);
    for path in paths {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let graph =
            mesh_graph::run(mesh_io::load_path(&path, None).unwrap(), &Default::default()).unwrap();
        g.bench_function(BenchmarkId::new("run", &name), |b| {
            b.iter(|| contract::run(graph.clone(), &Default::default()).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
