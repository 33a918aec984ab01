//! The walk clip, written against Mixamo's names only, plays on different bipeds: the
//! feet swing forward and back in turn and lift off the ground while they swing, as read
//! back from the `.glb` (node transforms and rotation keys, forward kinematics here).

mod common;

use gltf_write::Options;
use rig_geom::clip::Demo;

fn shared(name: &str) -> Option<std::path::PathBuf> {
    let path = test_data::shared_mesh(name);
    if path.is_none() {
        assert!(std::env::var_os("MESHRIG_REQUIRE_DATA").is_none(), "{name} is missing");
    }
    path
}

#[test]
fn the_walk_moves_the_feet_of_two_bipeds_alternately() {
    for name in ["smpl_man.obj", "decimated_knight.off"] {
        let Some(path) = shared(name) else { continue };
        let rig = common::rig_of(&path);
        let body = rig.skeleton.report.body.clone().unwrap();
        let glb = common::glb_of(&rig, &Options { demo: Some(Demo::Walk), ..Default::default() });
        let keys = common::key_count(&glb);
        assert!(keys >= 9, "{name}: {keys} keys");
        let f = body.forward;
        let at = |m: &[[f64; 4]; 4]| [m[0][3], m[1][3], m[2][3]];
        let mut forward = [Vec::new(), Vec::new()];
        let mut height = [Vec::new(), Vec::new()];
        let mut hips_height = 0.0;
        for key in 0..keys {
            let pose = common::posed(&glb, key);
            let hips = at(&pose["Hips"]);
            hips_height = hips[1];
            for (i, side) in ["LeftFoot", "RightFoot"].iter().enumerate() {
                let p = at(&pose[*side]);
                forward[i].push(rig_geom::dot(rig_geom::sub(p, hips), f));
                height[i].push(p[1]);
            }
        }
        // Antiphase: the feet's forward offsets are strongly anti-correlated.
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let (ml, mr) = (mean(&forward[0]), mean(&forward[1]));
        let cov: f64 = forward[0].iter().zip(&forward[1]).map(|(a, b)| (a - ml) * (b - mr)).sum();
        let var = |v: &[f64], m: f64| v.iter().map(|a| (a - m) * (a - m)).sum::<f64>();
        let corr = cov / (var(&forward[0], ml) * var(&forward[1], mr)).sqrt();
        assert!(corr < -0.9, "{name}: the feet move together (correlation {corr:.3})");
        // Each foot swings by a good part of the hip height and lifts while it swings.
        for i in 0..2 {
            let span = |v: &[f64]| {
                v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                    - v.iter().cloned().fold(f64::INFINITY, f64::min)
            };
            let (stride, lift) = (span(&forward[i]), span(&height[i]));
            assert!(stride > 0.3 * hips_height, "{name}: foot {i} strides {stride:.3}");
            assert!(lift > 0.03 * hips_height, "{name}: foot {i} lifts {lift:.3}");
            eprintln!("{name}: foot {i} strides {stride:.3}, lifts {lift:.3} (hips at {hips_height:.3}), correlation {corr:.3}");
        }
        // The highest point of each foot comes half a cycle after the other's.
        let top = |v: &[f64]| (0..v.len()).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap();
        let gap = (top(&height[0]) as f64 - top(&height[1]) as f64).abs() / (keys - 1) as f64;
        assert!((gap - 0.5).abs() <= 0.15, "{name}: the feet lift {gap:.2} of a cycle apart");
        // The cycle loops: the last key is the first.
        let (a, b) = (common::posed(&glb, 0), common::posed(&glb, keys - 1));
        for (k, m) in &a {
            let d = rig_geom::dist(at(m), at(&b[k]));
            assert!(d < 1e-5, "{name}: {k} moves {d} between the first and last key");
        }
    }
}

/// A rig that is not a named biped cannot walk: one clear error, no file.
#[test]
fn a_rig_without_biped_names_cannot_walk() {
    let rig = common::rig_of(&test_data::fixture("hand_lowres.obj"));
    let err = gltf_write::build(&rig, &Options { demo: Some(Demo::Walk), ..Default::default() })
        .map(|_| ())
        .expect_err("a hand cannot walk");
    assert!(err.to_string().contains("--demo-animation"), "{err}");
}
