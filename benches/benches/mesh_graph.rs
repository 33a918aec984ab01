//! Criterion benches of stage 1: loading (per format) and graph building, on the bundled
//! fixtures and, when `../shared/data` is present, on the 100k and 1.6M-face koala.

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

fn meshes() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = ["bob_small.ply", "spot_triangulated.obj", "cat_lowres.obj"]
        .iter()
        .map(|m| test_data::fixture(m))
        .collect();
    let data = test_data::shared_data().unwrap_or_default();
    for m in ["koala_100k.obj", "koala_1600k_subdiv.ply.gz"] {
        let p = data.join("meshes").join(m);
        if p.is_file() {
            v.push(p);
        }
    }
    v
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("mesh-graph");
    group.sample_size(10);
    for path in meshes() {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let bytes = std::fs::read(&path).unwrap();
        let hint = mesh_io::Format::from_path(&path);
        // Baseline: parsing alone, so the ratio graph/load shows what stage 1 adds.
        group.bench_function(BenchmarkId::new("load", &name), |b| {
            b.iter(|| mesh_io::load_bytes(&bytes, "m", hint, None).unwrap())
        });
        let source = mesh_io::load_bytes(&bytes, "m", hint, None).unwrap();
        group.bench_function(BenchmarkId::new("graph", &name), |b| {
            b.iter(|| mesh_graph::run(source.clone(), &Default::default()).unwrap())
        });
        let graph = mesh_graph::run(source.clone(), &Default::default()).unwrap();
        group.bench_function(BenchmarkId::new("encode+decode frame", &name), |b| {
            b.iter(|| {
                let f = rig_ir::encode_frame(&graph).unwrap();
                rig_ir::decode_payload::<rig_ir::MeshGraph>(&f).unwrap()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
