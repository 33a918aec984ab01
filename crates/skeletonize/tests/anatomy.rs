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
            if rule == RootRule::Centre {
                assert!(inside, "{name}: the root is outside the body");
                assert!(e <= 0.65, "{name}: the root is off-centre (eccentricity {e:.3})");
                assert!(t >= 0.5, "{name}: the root is in a thin part (thickness {t:.3})");
            }
        }
    }
}

/// Small separate pieces get no joint: no joint's region is made of them alone (SMPL-X's
/// eyeballs, wuson's 48 tuft strands and two horns), and the report lists them. (Before,
/// smplx had four joints in its eyes and wuson 113 joints, a fan of them in the tuft.)
#[test]
fn small_separate_pieces_get_no_joints() {
    if test_data::shared_data().is_none() {
        return;
    }
    for (name, pieces) in [("smplx_neutral.obj", 2), ("wuson.obj", 50)] {
        let path = dev_mesh(name).unwrap();
        let s = skeleton_of(&path, &Options::default());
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
            assert!(k < j.vertices.len(), "{name}: {} stands for small pieces only", j.name);
        }
        eprintln!("{name}: {} joints, {} nodes absorbed", s.joints.len(), s.report.pieces_absorbed);
    }
}
