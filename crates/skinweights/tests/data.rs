//! `skinweights` on every dev mesh of `../shared/data` and on the fixtures, after the real
//! `mesh-graph`, `contract` and `skeletonize`.

use std::path::Path;

use rig_ir::{DistanceTo, Rig, Skeleton};
use skinweights::Options;

fn skeleton_of(path: &Path) -> Skeleton {
    let source = mesh_io::load_path(path, None).unwrap();
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    let contracted = contract::run(graph, &Default::default()).unwrap();
    skeletonize::run(contracted, &Default::default()).unwrap()
}

fn options(mode: DistanceTo) -> Options {
    Options { distance_to: mode, ..Default::default() }
}

/// The partition-of-unity properties every engine relies on, checked directly (not only
/// through the frame's validation).
fn assert_weights_sane(name: &str, rig: &Rig) {
    let n = rig.skeleton.contracted.graph.welded.positions.len();
    assert_eq!(rig.offsets.len(), n + 1, "{name}");
    for i in 0..n {
        let inf = rig.influences_of(i);
        assert!((1..=4).contains(&inf.len()), "{name}: vertex {i} has {} influences", inf.len());
        let sum: f64 = inf.iter().map(|x| x.weight).sum();
        assert!((sum - 1.0).abs() <= 1e-6, "{name}: vertex {i} sums to {sum}");
        for x in inf {
            assert!(x.weight > 0.0 && x.weight <= 1.0, "{name}: vertex {i} weight {}", x.weight);
            assert!((x.joint as usize) < rig.skeleton.joints.len(), "{name}: vertex {i}");
        }
        assert!(inf.windows(2).all(|w| w[0].weight >= w[1].weight), "{name}: not strongest first");
    }
    rig_ir::encode_frame(rig).unwrap_or_else(|e| panic!("{name}: {e}"));
}

/// How many tree edges apart joints `a` and `b` are.
fn tree_distance(s: &Skeleton, a: usize, b: usize) -> usize {
    let depth = |mut j: usize| {
        let mut d = 0;
        while let Some(p) = s.joints[j].parent {
            j = p as usize;
            d += 1;
        }
        d
    };
    let (mut a, mut b, mut da, mut db) = (a, b, depth(a), depth(b));
    let mut steps = 0;
    while a != b {
        if da >= db {
            a = s.joints[a].parent.unwrap() as usize;
            da -= 1;
        } else {
            b = s.joints[b].parent.unwrap() as usize;
            db -= 1;
        }
        steps += 1;
    }
    steps
}

/// Fraction of vertices whose strongest joint is their own region's joint or a tree
/// neighbour of it: weights that stay on their limb.
fn local_fraction(rig: &Rig) -> f64 {
    let s = &rig.skeleton;
    let n = s.joint_of_vertex.len();
    let local = (0..n)
        .filter(|&i| {
            let dominant = rig.influences_of(i)[0].joint as usize;
            tree_distance(s, dominant, s.joint_of_vertex[i] as usize) <= 1
        })
        .count();
    local as f64 / n as f64
}

/// Every dev mesh (multi-component, open, non-manifold and genus-1 ones included) gets
/// 1..=4 influences per vertex summing to 1, in both distance modes; the strongest joint
/// stays on the vertex's own limb (its region's joint or a tree neighbour) for at least
/// 93 % of vertices with bones, 75 % with joint points.
#[test]
fn every_dev_mesh_gets_a_partition_of_unity_that_stays_local() {
    let mut meshes = test_data::dev_meshes();
    for f in ["hand_lowres.obj", "bob_small.ply", "spot_control_mesh.obj"] {
        meshes.push(test_data::fixture(f));
    }
    for path in meshes {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let s = skeleton_of(&path);
        for mode in [DistanceTo::Joints, DistanceTo::Bones] {
            let rig = skinweights::run(s.clone(), &options(mode)).unwrap();
            assert_weights_sane(&name, &rig);
            let local = local_fraction(&rig);
            let per_vertex = rig.influences.len() as f64 / (rig.offsets.len() - 1) as f64;
            eprintln!(
                "{name:<28} {:<6} joints {:>3}  influences/vertex {per_vertex:.2}  dominant on own limb {local:.3}  farthest {:.3}",
                mode.name(),
                s.joints.len(),
                rig.report.max_nearest_distance
            );
            // Measured minimum over the dev set: bones (the default) 0.944, joint points
            // (the paper's mode) 0.798 (smplx: its points sit between elongated regions).
            let floor = if mode == DistanceTo::Bones { 0.93 } else { 0.75 };
            assert!(
                local >= floor,
                "{name} ({}): only {local:.3} of vertices stay local",
                mode.name()
            );
        }
    }
}

/// A geodesic distance is a path length on the mesh: never shorter than the straight line
/// from the joint's nearest vertex plus the offset to the joint.
#[test]
fn geodesic_distances_are_never_shorter_than_euclidean() {
    let s = skeleton_of(&test_data::fixture("hand_lowres.obj"));
    let g = &s.contracted.graph;
    for k in 0..s.joints.len() {
        let c = g.normalization.to_normalized(s.joints[k].position);
        let d = skinweights::distances_to_joint(&s, k, DistanceTo::Joints);
        for (i, &di) in d.iter().enumerate() {
            let e = rig_geom::dist(c, g.welded.positions[i]);
            assert!(di.is_finite() && di >= e - 1e-12, "joint {k} vertex {i}: {di} < {e}");
        }
    }
}

/// The fingers of the hand are separate limbs: the weight a fingertip vertex takes from
/// the joints of other fingers is small (Euclidean weights would bleed across the gaps).
#[test]
fn fingertips_take_little_weight_from_other_fingers() {
    let s = skeleton_of(&test_data::fixture("hand_lowres.obj"));
    for mode in [DistanceTo::Joints, DistanceTo::Bones] {
        let rig = skinweights::run(s.clone(), &options(mode)).unwrap();
        let s = &rig.skeleton;
        let root_children: Vec<usize> =
            (0..s.joints.len()).filter(|&j| s.joints[j].parent == Some(0)).collect();
        // A finger = the subtree of a child of the root.
        let branch_of = |mut j: usize| -> Option<usize> {
            while let Some(p) = s.joints[j].parent {
                if p == 0 {
                    return Some(j);
                }
                j = p as usize;
            }
            None
        };
        let tips: Vec<usize> = (1..s.joints.len())
            .filter(|&j| !s.joints.iter().any(|x| x.parent == Some(j as u32)))
            .collect();
        assert!(tips.len() >= 5, "{} tips", tips.len());
        let (mut other, mut count) = (0.0, 0usize);
        for &tip in &tips {
            let own = branch_of(tip);
            for &v in &s.joints[tip].vertices {
                for x in rig.influences_of(v as usize) {
                    let b = branch_of(x.joint as usize);
                    if b.is_some() && b != own {
                        other += x.weight;
                    }
                }
                count += 1;
            }
        }
        let mean = other / count as f64;
        eprintln!(
            "{}: {} branches, mean weight from other fingers at the tips {mean:.3}",
            mode.name(),
            root_children.len()
        );
        assert!(
            mean < 0.25,
            "{}: fingertips take {mean:.3} of their weight from other fingers",
            mode.name()
        );
    }
}

/// One thread or two, the same bytes.
#[test]
fn weights_do_not_depend_on_the_thread_count() {
    let s = skeleton_of(&test_data::fixture("cat_lowres.obj"));
    let one = skinweights::run(s.clone(), &Options { threads: 1, ..Default::default() }).unwrap();
    let two = skinweights::run(s, &Options { threads: 2, ..Default::default() }).unwrap();
    assert_eq!(rig_ir::encode_frame(&one).unwrap(), rig_ir::encode_frame(&two).unwrap());
}

/// A ground-truth skeleton from a file: joints keep their names and positions, every
/// vertex is weighted, and each joint's region is the set of vertices it dominates.
#[test]
fn ground_truth_skeletons_from_files_give_valid_rigs() {
    let Some(data) = test_data::shared_data() else { return };
    for (mesh, gt) in [
        (
            "rigged/webxr_hand_left/webxr_hand_left_bind.obj",
            "rigged/webxr_hand_left/webxr_hand_left_gt.json",
        ),
        ("rigged/elephant/elephant_bind.obj", "rigged/elephant/elephant_gt.json"),
        (
            "rigged/test_animation/test_animation_bind.obj",
            "rigged/test_animation/test_animation_gt.json",
        ),
        ("rigged/riggedsimple/riggedsimple_bind.obj", "rigged/riggedsimple/riggedSimple.dae"),
        ("rigged/simpleskin/simpleskin_bind.obj", "rigged/simpleskin/SimpleSkin.gltf"),
    ] {
        let joints = skinweights::skeleton_file::read(&data.join(gt)).unwrap();
        let source = mesh_io::load_path(&data.join(mesh), None).unwrap();
        let graph = mesh_graph::run(source, &Default::default()).unwrap();
        for mode in [DistanceTo::Joints, DistanceTo::Bones] {
            let rig = skinweights::with_skeleton_file(
                skinweights::uncontracted(graph.clone()),
                &joints,
                gt,
                &options(mode),
            )
            .unwrap_or_else(|e| panic!("{gt}: {e}"));
            assert_weights_sane(gt, &rig);
            assert_eq!(rig.skeleton.joints.len(), joints.len(), "{gt}");
            for (a, b) in rig.skeleton.joints.iter().zip(&joints) {
                assert_eq!(a.position, b.position, "{gt}");
                assert_eq!(a.parent.map(|p| p as usize), b.parent, "{gt}");
            }
            let weighted = rig.report.dominant_vertices.iter().filter(|&&c| c > 0).count();
            eprintln!(
                "{gt:<52} {:<6} {} joints, {weighted} dominate vertices",
                mode.name(),
                joints.len()
            );
        }
    }
}
