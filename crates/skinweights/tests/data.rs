//! `skinweights` on every dev mesh of `../shared/data` and on the fixtures, after the real
//! `mesh-graph`, `contract` and `skeletonize`.

use std::path::Path;

use rig_ir::{DistanceTo, Rig, Skeleton, SkinMethod};
use skinweights::Options;

fn skeleton_of(path: &Path) -> Skeleton {
    let source = mesh_io::load_path(path, None).unwrap();
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    let contracted = contract::run(graph, &Default::default()).unwrap();
    skeletonize::run(contracted, &Default::default()).unwrap()
}

fn geodesic(mode: DistanceTo) -> Options {
    Options { method: SkinMethod::Geodesic, distance_to: mode, ..Default::default() }
}

/// Every property is checked with bone heat (the default) and with the paper's geodesic
/// weights, to bones and to joint points.
fn configs() -> [(&'static str, Options); 3] {
    [
        ("heat", Options::default()),
        ("geo-bones", geodesic(DistanceTo::Bones)),
        ("geo-joints", geodesic(DistanceTo::Joints)),
    ]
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

/// Fraction of vertices whose strongest joint is their own region's joint or at most two
/// bones away from it: weights that stay on their limb.
/// Vertices of small separate pieces follow their own rule (one bone for the whole piece,
/// see `small_pieces_move_rigidly_with_one_bone`) and are not counted.
fn local_fraction(rig: &Rig) -> f64 {
    let s = &rig.skeleton;
    let welded = &s.contracted.graph.welded;
    let mut rigid = vec![false; s.joint_of_vertex.len()];
    for piece in skinweights::pieces::small_pieces(&welded.positions, &welded.triangles) {
        for v in piece {
            rigid[v as usize] = true;
        }
    }
    let free: Vec<usize> = (0..rigid.len()).filter(|&i| !rigid[i]).collect();
    let local = free
        .iter()
        .filter(|&&i| {
            let dominant = rig.influences_of(i)[0].joint as usize;
            tree_distance(s, dominant, s.joint_of_vertex[i] as usize) <= 2
        })
        .count();
    local as f64 / free.len() as f64
}

/// Every dev mesh (multi-component, open, non-manifold and genus-1 ones included) gets
/// 1..=4 influences per vertex summing to 1 with every method; the strongest joint stays on
/// the vertex's own limb (its region's joint or one at most two bones away) for at least
/// 85 % of vertices with bone heat, 80 % with geodesic distances to bones, 75 % to points.
#[test]
fn every_dev_mesh_gets_a_partition_of_unity_that_stays_local() {
    let mut meshes = test_data::dev_meshes();
    for f in ["hand_lowres.obj", "bob_small.ply", "spot_control_mesh.obj"] {
        meshes.push(test_data::fixture(f));
    }
    for path in meshes {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let s = skeleton_of(&path);
        for (config, options) in configs() {
            let rig = skinweights::run(s.clone(), &options).unwrap();
            assert_weights_sane(&name, &rig);
            let local = local_fraction(&rig);
            let per_vertex = rig.influences.len() as f64 / (rig.offsets.len() - 1) as f64;
            eprintln!(
                "{name:<28} {config:<10} joints {:>3}  influences/vertex {per_vertex:.2}  dominant on own limb {local:.3}  rigid pieces {}",
                s.joints.len(),
                rig.report.rigid_pieces
            );
            // Measured minimum over the dev set (within two bones, on skeletons with split
            // spines and mirrored limbs): bob_small, a 250-vertex genus-1 toy whose loop is
            // cut, is lowest for every method (heat 0.892, geodesic to bones 0.840, to joint
            // points 0.784); without it heat 0.957 (wuson), to bones 0.940 (smplx), to points
            // 0.892 (smplx: its points sit between elongated regions).
            let floor = match config {
                "heat" => 0.85,
                "geo-bones" => 0.8,
                _ => 0.75,
            };
            assert!(local >= floor, "{name} ({config}): only {local:.3} of vertices stay local");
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
    for (config, options) in configs() {
        let rig = skinweights::run(s.clone(), &options).unwrap();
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
            "{config}: {} branches, mean weight from other fingers at the tips {mean:.3}",
            root_children.len()
        );
        assert!(
            mean < 0.25,
            "{config}: fingertips take {mean:.3} of their weight from other fingers"
        );
    }
}

/// One thread or three, the same bytes, with either method.
#[test]
fn weights_do_not_depend_on_the_thread_count() {
    let s = skeleton_of(&test_data::fixture("cat_lowres.obj"));
    for (config, options) in configs() {
        let one = skinweights::run(s.clone(), &Options { threads: 1, ..options.clone() }).unwrap();
        let three = skinweights::run(s.clone(), &Options { threads: 3, ..options }).unwrap();
        let (a, b) = (rig_ir::encode_frame(&one).unwrap(), rig_ir::encode_frame(&three).unwrap());
        assert!(a == b, "{config}: the thread count changed the rig");
    }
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
        for (config, options) in configs() {
            let rig = skinweights::with_skeleton_file(
                skinweights::uncontracted(graph.clone()),
                &joints,
                gt,
                &options,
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
                "{gt:<52} {config:<10} {} joints, {weighted} dominate vertices",
                joints.len()
            );
        }
    }
}

/// The ground truth's weights per source vertex of its bind mesh, as (joint, weight) with
/// joints numbered as in `joints` (the file's joints as `skeleton_file::read` orders them);
/// weights given per bone belong to the bone's parent joint, as in linear blend skinning.
/// Also whether they were given per bone.
fn ground_truth_weights(
    gt: &Path,
    joints: &[skinweights::FileJoint],
) -> (Vec<Vec<(usize, f64)>>, bool) {
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(gt).unwrap()).unwrap();
    let ours: Vec<usize> = v["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| joints.iter().position(|f| f.name == j["name"].as_str().unwrap()).unwrap())
        .collect();
    let on_bones = v["weights_on"] == "bones";
    let owner: Vec<usize> = match on_bones {
        true => {
            v["bones"].as_array().unwrap().iter().map(|b| b[0].as_u64().unwrap() as usize).collect()
        }
        false => (0..ours.len()).collect(),
    };
    let rows = v["weights"]
        .as_array()
        .unwrap()
        .iter()
        .map(|row| {
            let mut m: Vec<(usize, f64)> = Vec::new();
            for kw in row.as_array().unwrap() {
                let j = ours[owner[kw[0].as_u64().unwrap() as usize]];
                let w = kw[1].as_f64().unwrap();
                match m.iter_mut().find(|x| x.0 == j) {
                    Some(x) => x.1 += w,
                    None => m.push((j, w)),
                }
            }
            let s: f64 = m.iter().map(|x| x.1).sum();
            m.iter_mut().for_each(|x| x.1 /= s);
            m
        })
        .collect();
    (rows, on_bones)
}

/// For every `v` line of an OBJ file, the welded vertex at that position (the reader may
/// number vertices in order of first use).
fn welded_of_obj_lines(obj: &Path, rig: &Rig) -> Vec<u32> {
    let g = &rig.skeleton.contracted.graph;
    let key = |p: [f64; 3]| p.map(f64::to_bits);
    let at: std::collections::HashMap<[u64; 3], u32> = g
        .source
        .positions
        .iter()
        .zip(&g.welded.vertex_of_source)
        .map(|(&p, &w)| (key(p), w))
        .collect();
    std::fs::read_to_string(obj)
        .unwrap()
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| {
            let c: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            at[&key([c[0], c[1], c[2]])]
        })
        .collect()
}

/// Σ_j |w − w_gt| per vertex of the ground truth's bind mesh, averaged: the scorer's
/// avg_l1 with the ground truth's own skeleton. Where the truth is given per bone, a leaf
/// (which drives no bone) counts for its parent, as the scorer credits it.
fn avg_l1(rig: &Rig, welded_of: &[u32], gt: &[Vec<(usize, f64)>], on_bones: bool) -> f64 {
    let joints = &rig.skeleton.joints;
    let children = rig_ir::children_of(joints);
    let credit = |k: usize| match (on_bones && children[k].is_empty(), joints[k].parent) {
        (true, Some(p)) => p as usize,
        _ => k,
    };
    let mut total = 0.0;
    let mut ours: Vec<(usize, f64)> = Vec::new();
    for (i, truth) in gt.iter().enumerate() {
        ours.clear();
        for x in rig.influences_of(welded_of[i] as usize) {
            let j = credit(x.joint as usize);
            match ours.iter_mut().find(|o| o.0 == j) {
                Some(o) => o.1 += x.weight,
                None => ours.push((j, x.weight)),
            }
        }
        let mut l1 = 0.0;
        for &(j, w) in truth {
            let o = ours.iter().find(|x| x.0 == j).map_or(0.0, |x| x.1);
            l1 += (o - w).abs();
        }
        for &(j, w) in &ours {
            if !truth.iter().any(|t| t.0 == j) {
                l1 += w;
            }
        }
        total += l1;
    }
    total / gt.len() as f64
}

/// On the artists' own skeletons, bone heat is at most 0.5 from their weights (Σ|w − w_gt|
/// per vertex) and closer than the paper's geodesic weights on each rig: webxr_hand_left
/// (artist-painted), the elephant and the arm (bounded biharmonic weights).
#[test]
fn bone_heat_is_closer_to_the_ground_truth_than_geodesic_weights() {
    let Some(data) = test_data::shared_data() else { return };
    for rig_name in ["webxr_hand_left", "elephant", "arm"] {
        let dir = data.join("rigged").join(rig_name);
        let gt = dir.join(format!("{rig_name}_gt.json"));
        let joints = skinweights::skeleton_file::read(&gt).unwrap();
        let bind = dir.join(format!("{rig_name}_bind.obj"));
        let source = mesh_io::load_path(&bind, None).unwrap();
        let graph = mesh_graph::run(source, &Default::default()).unwrap();
        let (truth, on_bones) = ground_truth_weights(&gt, &joints);
        let l1 = |options: &Options| {
            let c = skinweights::uncontracted(graph.clone());
            let rig = skinweights::with_skeleton_file(c, &joints, "gt", options).unwrap();
            avg_l1(&rig, &welded_of_obj_lines(&bind, &rig), &truth, on_bones)
        };
        let (heat, geo) = (l1(&Options::default()), l1(&geodesic(DistanceTo::Bones)));
        eprintln!("{rig_name:<16} avg_l1: heat {heat:.3}, geodesic {geo:.3}");
        assert!(heat <= 0.5, "{rig_name}: bone heat is {heat:.3} from the ground truth");
        assert!(heat < geo, "{rig_name}: heat {heat:.3} is not closer than geodesic {geo:.3}");
    }
}

/// Small separate pieces (SMPL-X's eyeballs, the 48 strands of wuson's tail tuft) move
/// with one bone each: every vertex of a piece has the same single influence, the joint
/// driving the bone nearest to the piece's centre.
#[test]
fn small_pieces_move_rigidly_with_one_bone() {
    for (name, at_least) in [("smplx_neutral.obj", 2), ("wuson.obj", 48)] {
        let Some(path) = test_data::shared_mesh(name) else { return };
        let s = skeleton_of(&path);
        let welded = &s.contracted.graph.welded;
        let pieces = skinweights::pieces::small_pieces(&welded.positions, &welded.triangles);
        assert!(pieces.len() >= at_least, "{name}: {} small pieces", pieces.len());
        for (config, options) in configs() {
            let rig = skinweights::run(s.clone(), &options).unwrap();
            assert_eq!(rig.report.rigid_pieces, pieces.len() as u64, "{name} {config}");
            for piece in &pieces {
                let first = rig.influences_of(piece[0] as usize);
                assert_eq!(first.len(), 1, "{name} {config}: piece at vertex {}", piece[0]);
                for &v in piece {
                    assert_eq!(rig.influences_of(v as usize), first, "{name} {config}: vertex {v}");
                }
            }
            let off = Options { rigid_pieces: false, ..options };
            let free = skinweights::run(s.clone(), &off).unwrap();
            assert_eq!(free.report.rigid_pieces, 0);
            let blended = pieces
                .iter()
                .flatten()
                .filter(|&&v| free.influences_of(v as usize).len() > 1)
                .count();
            eprintln!("{name} {config}: {} pieces; without the rule {blended} of their vertices blend joints", pieces.len());
        }
    }
}
