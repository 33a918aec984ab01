//! `contract` on every dev mesh of `../shared/data` and on the fixtures.

use std::path::Path;

use rig_geom::InsideTester;
use rig_ir::{Contracted, StopReason};

use test_data::{root, shared_data};

fn contract_file(path: &Path, options: &contract::Options) -> Contracted {
    let source = mesh_io::load_path(path, None).unwrap();
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    contract::run(graph, options).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Fraction of contracted vertices inside the original (welded, normalised) surface.
fn inside_fraction(c: &Contracted) -> f64 {
    let w = &c.graph.welded;
    let tester = InsideTester::new(&w.positions, &w.triangles);
    let inside = c.positions.iter().filter(|p| tester.contains(**p)).count();
    inside as f64 / c.positions.len() as f64
}

/// Every dev mesh contracts without NaN, without a reverted step, within the iteration
/// limit. Closed meshes (genus 0 and bob's genus 1) end with ≥ 95 % of their contracted
/// vertices inside the original surface, and meshes of 2000+ vertices keep ≥ 60 % of their
/// extent (no limb is swallowed).
#[test]
fn every_dev_mesh_contracts_finitely_inside_and_keeps_its_extent() {
    // (Coarse meshes below 2000 vertices can still collapse along their axis: riggedsimple.)
    if shared_data().is_none() {
        return;
    }
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    for path in test_data::dev_meshes() {
        let c = contract_file(&path, &Default::default());
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        assert!(c.positions.iter().flatten().all(|x| x.is_finite()), "{name}: non-finite");
        for s in &c.iterations {
            for x in [s.w_l, s.mean_w_h, s.volume_ratio, s.area_ratio, s.laplacian_rms, s.mean_step]
            {
                assert!(x.is_finite(), "{name}: non-finite statistic in {s:?}");
            }
        }
        let last = c.iterations.last().unwrap();
        let r = &c.graph.report.repaired;
        // On a watertight proxy the stop test measured the proxy's volume: the user's mesh
        // may still be open.
        let watertight = c.proxy.as_ref().is_some_and(|p| p.kind == rig_ir::ProxyKind::Watertight);
        let closed = c.params.by_volume && !watertight && r.nonmanifold_edges == 0;
        let inside = if closed { inside_fraction(&c) } else { f64::NAN };
        let extent = rig_geom::Aabb::of_points(&c.positions).diagonal();
        rows.push(format!(
            "{name:<28} {:?} after {:>2} iterations, volume {:.2e}, area {:.2e}, extent {extent:.3}, inside {inside:.3}",
            c.stop, c.iterations.len(), last.volume_ratio, last.area_ratio
        ));
        if c.stop == StopReason::Reverted {
            failures.push(format!("{name}: a step was reverted"));
        }
        if c.iterations.len() > 20 {
            failures.push(format!("{name}: {} iterations", c.iterations.len()));
        }
        // An inflated cut-out's proxy flattens to a two-sided sheet at once (the alligator:
        // area 1.2 of the pillow's); only its collapse finds the limbs.
        let inflated = c.proxy.as_ref().is_some_and(|p| p.inflated);
        if !(last.area_ratio < 1.0) && !inflated {
            failures.push(format!("{name}: area ratio {:.3} after contraction", last.area_ratio));
        }
        if closed && inside < 0.95 {
            failures.push(format!("{name}: only {inside:.3} of contracted vertices inside"));
        }
        if c.positions.len() >= 2000 && extent < 0.6 {
            failures.push(format!("{name}: contracted to extent {extent:.3}"));
        }
    }
    eprintln!("{}", rows.join("\n"));
    assert!(rows.len() >= 16, "only {} meshes", rows.len());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn first_iteration_already_contracts() {
    for name in ["cat_lowres.obj", "hand_lowres.obj", "bob_small.ply"] {
        let c = contract_file(&root().join("fixtures").join(name), &Default::default());
        let first = c.iterations[0];
        assert!(
            first.area_ratio < 0.9,
            "{name}: first step kept {:.3} of the area",
            first.area_ratio
        );
    }
}

#[test]
fn scale_and_translation_do_not_change_the_result() {
    let path = root().join("fixtures/spot_triangulated.obj");
    let base = mesh_io::load_path(&path, None).unwrap();
    let run = |s: f64, t: [f64; 3]| {
        let mut m = base.clone();
        for p in &mut m.positions {
            *p = [p[0] * s + t[0], p[1] * s + t[1], p[2] * s + t[2]];
        }
        let g = mesh_graph::run(m, &Default::default()).unwrap();
        contract::run(g, &Default::default()).unwrap()
    };
    let a = run(1.0, [0.0; 3]);
    for (s, t) in [(1e-3, [3.0, -1.0, 2.0]), (1e3, [-500.0, 20.0, 1e4])] {
        let b = run(s, t);
        assert_eq!(a.iterations.len(), b.iterations.len());
        // Mapped back to user units and compared relative to the diagonal.
        let diag = 1.0 / b.graph.normalization.scale;
        for (p, q) in a.positions.iter().zip(&b.positions) {
            let qa = b.graph.normalization.to_user(*q);
            let expect = a.graph.normalization.to_user(*p);
            let expect = [expect[0] * s + t[0], expect[1] * s + t[1], expect[2] * s + t[2]];
            assert!(rig_geom::dist(qa, expect) / diag < 1e-6, "scale {s}: {qa:?} vs {expect:?}");
        }
    }
}

/// Also through either proxy (the frame holds no build times).
#[test]
fn two_runs_give_identical_frames() {
    let path = root().join("fixtures/cat_lowres.obj");
    for proxy in [contract::ProxyMode::None, contract::ProxyMode::Watertight] {
        let opts = contract::Options { keep_iterations: true, proxy, ..Default::default() };
        let a = rig_ir::encode_frame(&contract_file(&path, &opts)).unwrap();
        let b = rig_ir::encode_frame(&contract_file(&path, &opts)).unwrap();
        assert!(a == b, "{proxy:?}: frames differ");
    }
    let opts = contract::Options { proxy_above: 5000, proxy_vertices: 3000, ..Default::default() };
    let a = rig_ir::encode_frame(&contract_file(&path, &opts)).unwrap();
    let b = rig_ir::encode_frame(&contract_file(&path, &opts)).unwrap();
    assert!(a == b, "cluster: frames differ");
}

/// The proxy path, forced on the cat (7.9k vertices) with a 3000-vertex proxy: the mapped
/// result stays inside and close to the direct contraction.
#[test]
fn proxy_contraction_agrees_with_the_direct_one() {
    let path = test_data::fixture("cat_lowres.obj");
    let direct = contract_file(&path, &Default::default());
    let opts = contract::Options { proxy_above: 5000, proxy_vertices: 3000, ..Default::default() };
    let proxy = contract_file(&path, &opts);
    assert!(
        proxy.params.proxy_vertices > 2000 && proxy.params.proxy_vertices < 4000,
        "{}",
        proxy.params.proxy_vertices
    );
    assert_eq!(direct.params.proxy_vertices, 0);
    assert_eq!(proxy.positions.len(), direct.positions.len());
    let dev: Vec<f64> = proxy
        .positions
        .iter()
        .zip(&direct.positions)
        .map(|(a, b)| rig_geom::dist(*a, *b))
        .collect();
    let mean = dev.iter().sum::<f64>() / dev.len() as f64;
    let max = dev.iter().copied().fold(0.0, f64::max);
    assert!(mean < 0.03 && max < 0.15, "deviation from direct: mean {mean:.4}, max {max:.4}");
    assert!(inside_fraction(&proxy) >= 0.95, "inside {:.3}", inside_fraction(&proxy));
}
