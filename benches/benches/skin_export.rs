//! Criterion benches of stage 4 (`skinweights`: bone heat, and geodesic weights in both
//! distance modes) and stage 5 (`collada-write` and `gltf-write`'s `.glb`, into memory) on the cat fixture and, when
//! `../shared/data` is present, koala_100k with a 30-joint skeleton (the reference case).

use std::path::Path;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rig_ir::{DistanceTo, SkinMethod};

fn skeleton(path: &Path, joints: Option<usize>) -> rig_ir::Skeleton {
    let graph =
        mesh_graph::run(mesh_io::load_path(path, None).unwrap(), &Default::default()).unwrap();
    let contracted = contract::run(graph, &Default::default()).unwrap();
    let options = skeletonize::Options { joints, ..Default::default() };
    skeletonize::run(contracted, &options).unwrap()
}

fn bench(c: &mut Criterion) {
    let mut cases = vec![(test_data::fixture("cat_lowres.obj"), None)];
    if let Some(p) = test_data::shared_mesh("koala_100k.obj") {
        cases.push((p, Some(30)));
    }
    let mut skin = c.benchmark_group("skinweights");
    skin.sample_size(10);
    let mut rigs = Vec::new();
    for (path, joints) in &cases {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let s = skeleton(path, *joints);
        let label = format!("{name} ({} joints)", s.joints.len());
        let heat = skinweights::Options::default();
        skin.bench_function(BenchmarkId::new("heat", &label), |b| {
            b.iter(|| skinweights::run(s.clone(), &heat).unwrap())
        });
        for mode in [DistanceTo::Bones, DistanceTo::Joints] {
            let options = skinweights::Options {
                method: SkinMethod::Geodesic,
                distance_to: mode,
                ..Default::default()
            };
            let id = format!("geodesic-{}", mode.name());
            skin.bench_function(BenchmarkId::new(id, &label), |b| {
                b.iter(|| skinweights::run(s.clone(), &options).unwrap())
            });
        }
        rigs.push((label, skinweights::run(s, &Default::default()).unwrap()));
    }
    skin.finish();
    let mut write = c.benchmark_group("writers");
    write.sample_size(10);
    for (label, rig) in &rigs {
        write.bench_function(BenchmarkId::new("1.5.0", label), |b| {
            b.iter(|| {
                let mut out = Vec::with_capacity(1 << 20);
                collada_write::write_document(rig, &Default::default(), &mut out).unwrap();
                out.len()
            })
        });
        write.bench_function(BenchmarkId::new("glb", label), |b| {
            b.iter(|| gltf_write::build(rig, &Default::default()).unwrap().glb().unwrap().len())
        });
    }
    write.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
