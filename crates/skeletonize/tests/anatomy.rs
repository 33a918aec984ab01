//! What an animator expects of a skeleton, checked from the mesh alone on the dev meshes:
//! the root in the torso, no joints on small separate pieces.

use rig_geom::{Graph, Heap, InsideTester, KdTree, Real};
use rig_ir::Skeleton;
use skeletonize::{Options, RootRule};

fn skeleton_of(path: &std::path::Path, options: &Options) -> Skeleton {
    let source = mesh_io::load_path(path, None).unwrap();
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    let contracted = contract::run(graph, &Default::default()).unwrap();
    skeletonize::run(contracted, options).unwrap()
}

fn dev_mesh(name: &str) -> Option<std::path::PathBuf> {
    test_data::dev_meshes().into_iter().find(|p| p.file_name().is_some_and(|f| f == name))
}

/// How central a joint is on the surface: the largest geodesic distance from its nearest
/// vertex to any vertex, over the mesh's geodesic diameter (double sweep). About 0.5 at
/// the hips of a standing human, 0.7 or more at the head or a limb.
fn eccentricity(s: &Skeleton, j: usize) -> Real {
    let g = &s.contracted.graph;
    let p = &g.welded.positions;
    let graph = Graph::new(p, g.edges.iter().map(|e| [e.a, e.b]));
    let tree = KdTree::new(p);
    let at = g.normalization.to_normalized(s.joints[j].position);
    let (v, _) = tree.nearest(at).unwrap();
    let mut d = vec![0.0; p.len()];
    let mut heap = Heap::default();
    let far = |d: &[Real]| {
        (0..d.len()).filter(|&i| d[i].is_finite()).max_by(|&a, &b| d[a].total_cmp(&d[b])).unwrap()
    };
    graph.distances(&[(v, 0.0)], &mut d, &mut heap);
    let own = d[far(&d)];
    graph.distances(&[(0, 0.0)], &mut d, &mut heap);
    let a = far(&d);
    graph.distances(&[(a as u32, 0.0)], &mut d, &mut heap);
    own / d[far(&d)]
}

/// Distance from a joint to the nearest vertex, over the largest such distance of any joint:
/// 1 at the thickest part of the body.
fn thickness(s: &Skeleton, j: usize) -> Real {
    let g = &s.contracted.graph;
    let tree = KdTree::new(&g.welded.positions);
    let depth = |k: usize| {
        let at = g.normalization.to_normalized(s.joints[k].position);
        tree.nearest(at).unwrap().1.sqrt()
    };
    let deepest = (0..s.joints.len()).map(depth).fold(0.0, Real::max);
    depth(j) / deepest
}

/// The root sits in the torso — inside the body, in one of its thickest parts, and central
/// on the surface — on humans, quadrupeds and a low-poly knight. (Measured: eccentricity
/// 0.53–0.60 and the deepest joint of each; at the hips' region centroid, before the root
/// moved to the middle of the junction, smpl_man's root was at the crotch, thickness 0.18.)
#[test]
fn the_root_is_in_the_torso() {
    if test_data::shared_data().is_none() {
        return;
    }
    let meshes = [
        "smpl_man.obj",
        "smplx_neutral.obj",
        "decimated_knight.off",
        "test_animation.off",
        "cat_lowres.obj",
        "horse_v1987.off",
        "camel_b.obj",
    ];
    for name in meshes {
        let path = dev_mesh(name).unwrap_or_else(|| panic!("{name} is not in the dev set"));
        for rule in [RootRule::Centre, RootRule::Volume] {
            let s = skeleton_of(&path, &Options { root: rule, ..Default::default() });
            let g = &s.contracted.graph;
            let inside = InsideTester::new(&g.welded.positions, &g.welded.triangles)
                .contains(g.normalization.to_normalized(s.joints[0].position));
            let (e, t) = (eccentricity(&s, 0), thickness(&s, 0));
            eprintln!(
                "{name:<22} {rule:?}: inside {inside}, eccentricity {e:.3}, thickness {t:.3}"
            );
            // A quadruped's root is its hips, where the hind legs meet the spine (at the
            // rear: not central on the surface).
            let quadruped =
                s.report.body.as_ref().is_some_and(|b| b.kind == rig_ir::BodyKind::Quadruped);
            if quadruped {
                assert_eq!(s.joints[0].name, "Hips", "{name}");
                for leg in ["LeftUpLeg", "RightUpLeg"] {
                    let k = s.joints.iter().position(|j| j.name == leg).unwrap();
                    assert_eq!(s.joints[k].parent, Some(0), "{name}: {leg}");
                }
            }
            if rule == RootRule::Centre {
                assert!(inside, "{name}: the root is outside the body");
                assert!(
                    quadruped || e <= 0.65,
                    "{name}: the root is off-centre (eccentricity {e:.3})"
                );
                // A quadruped's hips are thinner than its chest, where its spine runs
                // through the middle of the trunk (camel_b: 0.46 of its chest joint's
                // depth; its legs' and tail's joints 0.06–0.21).
                let thick = if quadruped { 0.4 } else { 0.5 };
                assert!(t >= thick, "{name}: the root is in a thin part (thickness {t:.3})");
            }
        }
    }
}

/// Small separate pieces get no joint: no joint's region is made of them alone (SMPL-X's
/// eyeballs, wuson's 48 tuft strands and two horns), and the report lists them. (Before,
/// smplx had four joints in its eyes and wuson 113 joints, a fan of them in the tuft.)
/// Wuson is contracted as it is here (`--proxy none`): by default its 51 parts take it
/// through the watertight proxy, where the pieces are part of one solid.
#[test]
fn small_separate_pieces_get_no_joints() {
    if test_data::shared_data().is_none() {
        return;
    }
    for (name, pieces) in [("smplx_neutral.obj", 2), ("wuson.obj", 50)] {
        let path = dev_mesh(name).unwrap();
        let source = mesh_io::load_path(&path, None).unwrap();
        let graph = mesh_graph::run(source, &Default::default()).unwrap();
        let direct = contract::Options { proxy: contract::ProxyMode::None, ..Default::default() };
        let s =
            skeletonize::run(contract::run(graph, &direct).unwrap(), &Options::default()).unwrap();
        let welded = &s.contracted.graph.welded;
        let small = rig_geom::small_pieces(&welded.positions, &welded.triangles);
        assert_eq!(small.len(), pieces, "{name}");
        assert_eq!(s.report.small_pieces.len(), pieces, "{name}");
        let mut in_piece = vec![false; welded.positions.len()];
        for &v in small.iter().flatten() {
            in_piece[v as usize] = true;
        }
        for j in &s.joints {
            let k = j.vertices.iter().filter(|&&v| in_piece[v as usize]).count();
            assert!(
                k == 0 || k < j.vertices.len(),
                "{name}: {} stands for small pieces only",
                j.name
            );
        }
        eprintln!("{name}: {} joints, {} nodes absorbed", s.joints.len(), s.report.pieces_absorbed);
    }
}

/// The diagonal of the source mesh's bounding box (user units).
fn diagonal(s: &Skeleton) -> Real {
    rig_geom::Aabb::of_points(&s.contracted.graph.source.positions).diagonal()
}

/// Symmetric bodies get mirror-symmetric skeletons: every joint has a joint at its mirror
/// image within 2 % of the diagonal, as many joints on each side of the plane, and paired
/// joints named `…_L` / `…_R` with the same stem. test_animation's plane is normal to z,
/// its figure lying in it: every joint is on the plane.
#[test]
fn symmetric_bodies_get_mirrored_skeletons() {
    if test_data::shared_data().is_none() {
        return;
    }
    for name in [
        "smpl_man.obj",
        "smplx_neutral.obj",
        "decimated_knight.off",
        "test_animation.off",
        "camel_b.obj",
    ] {
        let s = skeleton_of(&dev_mesh(name).unwrap(), &Options::default());
        let m = s.report.mirror.unwrap_or_else(|| panic!("{name}: no mirror plane"));
        assert!(m.used, "{name}: residual {:.4}, not used", m.residual);
        let plane = rig_geom::MirrorPlane { point: m.point, normal: m.normal, residual: 0.0 };
        let tol = 0.02 * diagonal(&s);
        let mut worst: Real = 0.0;
        for j in &s.joints {
            let image = plane.reflect(j.position);
            let d = s
                .joints
                .iter()
                .map(|k| rig_geom::dist(k.position, image))
                .fold(Real::INFINITY, Real::min);
            worst = worst.max(d / diagonal(&s));
            assert!(
                d <= tol,
                "{name}: {} has no mirror image ({:.4} of the diagonal)",
                j.name,
                d / diagonal(&s)
            );
        }
        let side = |k: &rig_ir::Joint| plane.side(k.position) / diagonal(&s);
        let left = s.joints.iter().filter(|k| side(k) > 0.015).count();
        let right = s.joints.iter().filter(|k| side(k) < -0.015).count();
        assert_eq!(left, right, "{name}");
        for &[a, b] in &s.report.mirror_pairs {
            let (x, y) = (&s.joints[a as usize].name, &s.joints[b as usize].name);
            // Generic `joint_N_L` / `joint_N_R`, or named `LeftArm` / `RightArm`.
            if let (Some(l), Some(r)) = (x.strip_prefix("Left"), y.strip_prefix("Right")) {
                assert_eq!(l, r, "{name}: {x} / {y}");
                continue;
            }
            let stem = |n: &str| n.trim_end_matches("_L").trim_end_matches("_R").to_string();
            assert_eq!(stem(x), stem(y), "{name}");
            let mut ends = [&x[x.len() - 2..], &y[y.len() - 2..]];
            ends.sort();
            assert_eq!(ends, ["_L", "_R"], "{name}: {x} / {y}");
        }
        eprintln!(
            "{name:<22} residual {:.4}: {} pairs, {left} joints a side, worst mirror distance {worst:.4}",
            m.residual,
            s.report.mirror_pairs.len()
        );
    }
}

/// The posed horse (its mirror residual is over 3 % of the diagonal) is not forced into
/// symmetry: no pairs, no side names.
#[test]
fn a_posed_horse_is_not_made_symmetric() {
    let Some(path) = dev_mesh("horse_v1987.off") else { return };
    let s = skeleton_of(&path, &Options::default());
    let m = s.report.mirror.unwrap();
    assert!(m.residual > 0.03 && !m.used, "{m:?}");
    assert!(s.report.mirror_pairs.is_empty());
    assert!(s.joints.iter().all(|j| !j.name.ends_with("_L") && !j.name.ends_with("_R")));
}

/// Humanoids have a spine and a neck: on the path from the root (the hips) to the head (the
/// highest leaf), at least three joints up to and including the one where the arms branch
/// off, and a neck joint between that one and the head.
#[test]
fn humanoids_have_a_spine_and_a_neck() {
    if test_data::shared_data().is_none() {
        return;
    }
    for name in ["smpl_man.obj", "smplx_neutral.obj", "decimated_knight.off", "test_animation.off"]
    {
        let s = skeleton_of(&dev_mesh(name).unwrap(), &Options::default());
        let children = rig_ir::children_of(&s.joints);
        let head = (0..s.joints.len())
            .filter(|&k| children[k].is_empty())
            .max_by(|&a, &b| s.joints[a].position[1].total_cmp(&s.joints[b].position[1]))
            .unwrap();
        let mut path = vec![head];
        while let Some(p) = s.joints[*path.last().unwrap()].parent {
            path.push(p as usize);
        }
        path.reverse();
        // The chest: the highest joint on the path where an arm (a chain of two joints or
        // more) branches off.
        let size = |k: usize| {
            let mut n = 0;
            let mut stack = vec![k];
            while let Some(x) = stack.pop() {
                n += 1;
                stack.extend(children[x].iter().copied());
            }
            n
        };
        let chest = (1..path.len() - 1)
            .rev()
            .find(|&i| children[path[i]].iter().any(|&c| c != path[i + 1] && size(c) >= 2));
        let spine = chest.unwrap_or(0);
        let neck = chest.map_or(0, |c| path.len() - 2 - c);
        let names: Vec<&str> = path.iter().map(|&k| s.joints[k].name.as_str()).collect();
        eprintln!("{name:<22} root → head {names:?}: {spine} spine joints, {neck} neck");
        assert!(spine >= 3, "{name}: {spine} spine joints: {names:?}");
        assert!(neck >= 1, "{name}: no neck: {names:?}");
    }
}

/// A leg turns at the hip, not at the body's centre: every chain from the root down to a
/// foot has its first joint in the top third of the leg (the hip socket), so that the
/// root's bone into it is short and a thigh can turn on its own.
#[test]
fn legs_have_a_joint_at_the_hip() {
    if test_data::shared_data().is_none() {
        return;
    }
    for name in ["smpl_man.obj", "smplx_neutral.obj", "decimated_knight.off", "test_animation.off"]
    {
        let s = skeleton_of(&dev_mesh(name).unwrap(), &Options::default());
        let children = rig_ir::children_of(&s.joints);
        let y = |k: usize| s.joints[k].position[1];
        let lowest = |mut k: usize| {
            let mut low = y(k);
            let mut stack = vec![k];
            while let Some(x) = stack.pop() {
                low = low.min(y(x));
                stack.extend(children[x].iter().copied());
                k = x;
            }
            let _ = k;
            low
        };
        let foot = (0..s.joints.len()).map(y).fold(Real::INFINITY, Real::min);
        let hips = y(0);
        let legs: Vec<usize> = children[0]
            .iter()
            .copied()
            .filter(|&c| lowest(c) <= foot + 0.05 * (hips - foot))
            .collect();
        assert_eq!(legs.len(), 2, "{name}: {} legs from the root", legs.len());
        for c in legs {
            let at = (hips - y(c)) / (hips - foot);
            eprintln!("{name:<22} {}: {at:.2} of the way down the leg", s.joints[c].name);
            assert!(
                at <= 1.0 / 3.0,
                "{name}: the leg's first joint {} is {at:.2} down",
                s.joints[c].name
            );
        }
    }
}

/// On a ring-shaped body (bob, genus 1: the root's region is an arc of the ring) the bones
/// stay inside: none crosses the hole. (Before, the root went to the deepest point of its
/// arc, on the far side of the hole from one child, and that bone ran across the hole.)
#[test]
fn bones_do_not_cross_a_hole() {
    if test_data::shared_data().is_none() {
        return;
    }
    let path = dev_mesh("bob_small.ply").expect("bob_small.ply is not in the dev set");
    let s = skeleton_of(&path, &Options::default());
    let g = &s.contracted.graph;
    let inside = InsideTester::new(&g.welded.positions, &g.welded.triangles);
    let at = |k: usize| g.normalization.to_normalized(s.joints[k].position);
    for (k, joint) in s.joints.iter().enumerate() {
        let Some(p) = joint.parent else { continue };
        let (a, b) = (at(p as usize), at(k));
        let out = (1..8)
            .map(|i| rig_geom::add(a, rig_geom::scale(rig_geom::sub(b, a), i as Real / 8.0)))
            .filter(|&q| !inside.contains(q))
            .count();
        let parent = &s.joints[p as usize].name;
        eprintln!("bob: bone {parent} → {}: {out} of 7 points outside", joint.name);
        assert!(
            out <= 1,
            "bob: the bone {parent} → {} leaves the body ({out} of 7 points)",
            joint.name
        );
    }
}

/// `c` with every contracted coordinate moved by up to `amount` (normalised units; a
/// deterministic generator of `seed`).
fn moved(c: &rig_ir::Contracted, seed: u64, amount: Real) -> rig_ir::Contracted {
    let mut c = c.clone();
    let mut rng = test_data::dirty::Rng::new(seed);
    for p in &mut c.positions {
        for x in p.iter_mut() {
            *x += (2.0 * rng.unit() - 1.0) * amount;
        }
    }
    c
}

/// Whether test_animation's torso — a medial sheet after contraction — collapses into a
/// hips and a chest joint or into one hub with every limb off it turns on moves far below
/// anything visible. Its contracted positions moved by up to 5e-4 of the diagonal (a
/// deterministic generator, 20 seeds) give the hub nearly every time: without splitting
/// it, 19 of 20 were `other`. The hub is split into hips and chest along the up axis when
/// nothing else fits: at least 16 of the 20 are bipeds (measured 18), each with its hips
/// below its chest and as many leaves as the unmoved skeleton, each within 10 % of the
/// diagonal of one of its leaves (measured: at most 7.4 %, mostly 3.1 %: the moves
/// themselves shift the limbs' regions; the named hands, feet and head's end move as
/// much, one foot once 11 %, named at another joint of its chain).
#[test]
fn a_trunk_collapsed_into_one_hub_is_still_a_biped() {
    let Some(path) = test_data::shared_data()
        .map(|d| d.join("rigged/test_animation/test_animation.off"))
        .filter(|p| p.exists())
    else {
        assert!(test_data::shared_data().is_none(), "test_animation.off is missing");
        return;
    };
    let source = mesh_io::load_path(&path, None).unwrap();
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    let contracted = contract::run(graph, &Default::default()).unwrap();
    let clean = skeletonize::run(contracted.clone(), &Options::default()).unwrap();
    let d = diagonal(&clean);
    let leaves = |s: &Skeleton| -> Vec<[Real; 3]> {
        let children = rig_ir::children_of(&s.joints);
        s.joints
            .iter()
            .zip(&children)
            .filter(|(_, c)| c.is_empty())
            .map(|(j, _)| j.position)
            .collect()
    };
    let farthest = |from: &[[Real; 3]], to: &[[Real; 3]]| {
        from.iter()
            .map(|p| to.iter().map(|q| rig_geom::dist(*p, *q)).fold(Real::INFINITY, Real::min))
            .fold(0.0, Real::max)
    };
    let clean_leaves = leaves(&clean);
    let (mut bipeds, mut split) = (0, 0);
    for seed in 1..=20 {
        let c = moved(&contracted, seed, 5e-4);
        let s = skeletonize::run(c, &Options::default()).unwrap();
        let body = s.report.body.as_ref().unwrap();
        if body.kind != rig_ir::BodyKind::Biped {
            continue;
        }
        bipeds += 1;
        split += body.hubs_split;
        let mine = leaves(&s);
        let off = farthest(&clean_leaves, &mine).max(farthest(&mine, &clean_leaves)) / d;
        let named =
            |s: &Skeleton, name: &str| s.joints.iter().find(|j| j.name == name).map(|j| j.position);
        let ends = ["LeftHand", "RightHand", "LeftFoot", "RightFoot", "HeadTop_End"];
        let moved = ends
            .iter()
            .map(|e| rig_geom::dist(named(&s, e).unwrap(), named(&clean, e).unwrap()) / d)
            .fold(0.0, Real::max);
        eprintln!(
            "seed {seed}: biped, hubs split {}, leaves {off:.3} off, named ends {moved:.3}",
            body.hubs_split
        );
        assert_eq!(mine.len(), clean_leaves.len(), "seed {seed}");
        assert!(off <= 0.1, "seed {seed}: a leaf {off:.3} of the diagonal off");
        let at = |name: &str| s.joints.iter().find(|j| j.name == name).unwrap().position;
        let h = |p: [Real; 3]| rig_geom::dot(p, body.up);
        assert!(h(at("Hips")) < h(at("Spine2")), "seed {seed}: the hips above the chest");
    }
    assert!(bipeds >= 16, "{bipeds} of 20 bipeds");
    assert!(split > 0, "no seed collapsed the trunk into a hub");
}

/// A skeleton that fits no body is collapsed again on contracted positions moved by up to
/// 1e-5 of the diagonal (six more runs), and the one that fits a biped or a quadruped
/// best is kept. The cat's contracted positions moved by up to 1e-4 (ten seeds) lose a
/// front leg's chain for nine of them; the restarts find the quadruped again for six (a
/// lottery: a run finds it about one time in four), and the frame keeps the positions it
/// was given. The armadillo as it is — its torso one hub with no head
/// chain, `other` before — is a biped whose hips stand between its legs, its hands
/// named.
#[test]
fn a_collapse_that_lost_a_limb_is_run_again() {
    let (Some(cat), Some(armadillo)) = (dev_mesh("cat_lowres.obj"), dev_mesh("armadillo_29k.obj"))
    else {
        return;
    };
    let source = mesh_io::load_path(&cat, None).unwrap();
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    let contracted = contract::run(graph, &Default::default()).unwrap();
    let (mut restarted, mut quadrupeds) = (0, 0);
    for seed in 1..=10 {
        let c = moved(&contracted, seed, 1e-4);
        let given = c.positions.clone();
        let s = skeletonize::run(c, &Options::default()).unwrap();
        let body = s.report.body.as_ref().unwrap();
        eprintln!(
            "cat moved, seed {seed}: {:?}, {} restarts",
            body.kind, s.report.collapse_restarts
        );
        assert!(s.contracted.positions == given, "seed {seed}: the frame's positions moved");
        restarted += s.report.collapse_restarts;
        if body.kind == rig_ir::BodyKind::Quadruped {
            quadrupeds += 1;
        }
    }
    assert!(quadrupeds >= 6 && restarted > 0, "{quadrupeds} quadrupeds, {restarted} restarts");

    let s = skeleton_of(&armadillo, &Options::default());
    let body = s.report.body.as_ref().unwrap();
    assert_eq!(body.kind, rig_ir::BodyKind::Biped);
    assert!(s.report.collapse_restarts > 0);
    let at = |name: &str| {
        s.joints.iter().find(|j| j.name == name).unwrap_or_else(|| panic!("no {name}")).position
    };
    let (hips, left, right) = (at("Hips"), at("LeftUpLeg"), at("RightUpLeg"));
    let x = |p: [Real; 3]| rig_geom::dot(p, rig_geom::cross(body.up, body.forward));
    assert!((x(hips) - x(left)) * (x(hips) - x(right)) < 0.0, "the hips are not between the legs");
    at("LeftHand");
    at("RightHand");
}
