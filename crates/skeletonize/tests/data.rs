//! `skeletonize` on every dev mesh of `../shared/data` and on the fixtures, after the real
//! `mesh-graph` and `contract`.

use std::path::Path;

use rig_geom::InsideTester;
use rig_ir::Skeleton;

fn skeleton_of(path: &Path) -> Skeleton {
    let source = mesh_io::load_path(path, None).unwrap();
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    let contracted = contract::run(graph, &Default::default()).unwrap();
    skeletonize::run(contracted, &Default::default()).unwrap()
}

/// Bones of length zero (a child at its parent's position).
fn zero_length_bones(s: &Skeleton) -> usize {
    s.joints
        .iter()
        .filter(|j| {
            j.parent
                .is_some_and(|p| rig_geom::dist(j.position, s.joints[p as usize].position) == 0.0)
        })
        .count()
}

/// Every dev mesh gives one valid tree (the frame's validation: one root, parents before
/// children, every welded vertex in exactly one joint) without zero-length bones. Leaves and
/// the fraction of joints inside closed meshes are printed; on closed (or nearly closed:
/// horse_v1987, smplx) meshes at least 95 % of joints are inside (the issue's
/// `frac_joints_outside_mesh` ≤ 0.05) and none sits on the surface.
#[test]
fn every_dev_mesh_gives_a_valid_tree() {
    if test_data::shared_data().is_none() {
        return;
    }
    let mut rows = Vec::new();
    for path in test_data::dev_meshes() {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let s = skeleton_of(&path);
        rig_ir::encode_frame(&s).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(zero_length_bones(&s), 0, "{name}");
        assert!(s.joints.len() >= 2, "{name}: {} joints", s.joints.len());
        let g = &s.contracted.graph;
        let mut children = vec![0usize; s.joints.len()];
        for j in &s.joints {
            if let Some(p) = j.parent {
                children[p as usize] += 1;
            }
        }
        let leaves = children.iter().filter(|&&c| c == 0).count();
        let (inside, on_surface) = if skeletonize::encloses(&s.contracted) {
            let t = InsideTester::new(&g.welded.positions, &g.welded.triangles);
            let at = |j: &rig_ir::Joint| g.normalization.to_normalized(j.position);
            let k = s.joints.iter().filter(|j| t.contains(at(j))).count();
            // A joint standing for up to three surface vertices, left at their centroid, is
            // on the surface: the inside test cannot tell, the scorer's calls it outside.
            let on = s
                .joints
                .iter()
                .filter(|j| {
                    let ps = || j.vertices.iter().map(|&v| g.welded.positions[v as usize]);
                    let c = ps().fold([0.0; 3], rig_geom::add);
                    let c = rig_geom::scale(c, 1.0 / j.vertices.len() as f64);
                    j.vertices.len() < 4 && rig_geom::dist(c, at(j)) < 1e-9
                })
                .count();
            (k as f64 / s.joints.len() as f64, on)
        } else {
            (f64::NAN, 0)
        };
        rows.push(format!(
            "{name:<28} {:>3} joints, {:>2} leaves, {} loops cut, joints inside {inside:.3}",
            s.joints.len(),
            leaves,
            s.report.loops_cut.len()
        ));
        assert!(inside.is_nan() || inside >= 0.95, "{name}: only {inside:.3} of joints inside");
        assert_eq!(on_surface, 0, "{name}: joints on the surface");
        // One triangle short of closed after repair, or a mouth slit: still checked.
        if name == "horse_v1987.off" || name == "smplx_neutral.obj" {
            assert!(!inside.is_nan(), "{name} counts as enclosing");
        }
    }
    eprintln!("{}", rows.join("\n"));
    assert!(rows.len() >= 16);
}

/// Every joint sits at the centre of the region it represents — after chain merging and
/// spur pruning too, which hand a merged joint's vertices to the joints that stay: at the
/// centroid of its vertices' original positions or, where that is not inside a closed
/// mesh (or is on it: three vertices or fewer), at the centroid of their contracted
/// positions or at one of them. The root is placed by its own rule (the middle of the
/// junction, see `anatomy.rs`), symmetry moves joints onto the mirror plane or to the
/// mirror image of their pair, and a limb's socket joint sits at the centre of the limb's
/// cross-section where it leaves the body: both are off here, and so is naming (which
/// merges joints along a named chain into the chain's nearest joint, leaving the knee at
/// the knee).
#[test]
fn joints_sit_at_the_centre_of_their_regions() {
    let mut paths =
        vec![test_data::fixture("cat_lowres.obj"), test_data::fixture("hand_lowres.obj")];
    paths.extend(test_data::shared_mesh("smpl_man.obj"));
    for path in paths {
        let source = mesh_io::load_path(&path, None).unwrap();
        let graph = mesh_graph::run(source, &Default::default()).unwrap();
        let contracted = contract::run(graph, &Default::default()).unwrap();
        let options = skeletonize::Options {
            symmetry: 0.0,
            sockets: false,
            kind: skeletonize::KindChoice::None,
            ..Default::default()
        };
        let s = skeletonize::run(contracted, &options).unwrap();
        let g = &s.contracted.graph;
        let (orig, cpos) = (&g.welded.positions, &s.contracted.positions);
        let centroid = |p: &[[f64; 3]], vs: &[u32]| {
            let sum = vs.iter().fold([0.0; 3], |acc, &v| rig_geom::add(acc, p[v as usize]));
            rig_geom::scale(sum, 1.0 / vs.len() as f64)
        };
        let tester = skeletonize::encloses(&s.contracted)
            .then(|| InsideTester::new(&g.welded.positions, &g.welded.triangles));
        let off: Vec<&str> = s
            .joints
            .iter()
            .filter(|j| {
                let at = g.normalization.to_normalized(j.position);
                let near = |q: [f64; 3]| rig_geom::dist(q, at) < 1e-9;
                let c = centroid(orig, &j.vertices);
                let fallback =
                    tester.as_ref().is_some_and(|t| j.vertices.len() < 4 || !t.contains(c))
                        && (near(centroid(cpos, &j.vertices))
                            || j.vertices.iter().any(|&v| near(cpos[v as usize])));
                !(near(c) || fallback || j.parent.is_none())
            })
            .map(|j| j.name.as_str())
            .collect();
        let name = path.file_name().unwrap().to_string_lossy();
        assert!(off.is_empty(), "{name}: joints away from their region's centre: {off:?}");
    }
}

#[test]
fn genus_one_loop_is_cut_and_reported() {
    let s = skeleton_of(&test_data::fixture("bob_small.ply"));
    assert!(!s.report.loops_cut.is_empty(), "bob's handle should close a loop");
    rig_ir::encode_frame(&s).unwrap();
}

#[test]
fn skeletons_are_deterministic() {
    let path = test_data::fixture("hand_lowres.obj");
    let a = rig_ir::encode_frame(&skeleton_of(&path)).unwrap();
    let b = rig_ir::encode_frame(&skeleton_of(&path)).unwrap();
    assert!(a == b);
}

#[test]
fn wrong_frame_kind_is_refused() {
    let source = mesh_io::load_path(&test_data::fixture("bob_small.ply"), None).unwrap();
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    let bytes = rig_ir::encode_frame(&graph).unwrap();
    let d = std::env::temp_dir().join(format!("skeletonize-kind-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let (input, out) = (d.join("g.bin"), d.join("s.bin"));
    std::fs::write(&input, bytes).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_skeletonize"))
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        err.contains("expected a contracted frame, got a mesh-graph frame from `mesh-graph`"),
        "{err}"
    );
    assert!(!out.exists());
    std::fs::remove_dir_all(&d).unwrap();
}

/// `--joints N` gives exactly N joints, a valid tree without zero-length bones, for every N
/// from 1 to twice the size of the curve skeleton (beyond it, the longest bones are split);
/// 0 and more joints than vertices are refused with the possible range.
#[test]
fn joints_n_gives_exactly_n_joints() {
    let source = mesh_io::load_path(&test_data::fixture("hand_lowres.obj"), None).unwrap();
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    let contracted = contract::run(graph, &Default::default()).unwrap();
    let full = skeletonize::run(
        contracted.clone(),
        &skeletonize::Options { keep_curve_skeleton: true, ..Default::default() },
    )
    .unwrap();
    let nodes = full.report.curve_nodes as usize;
    assert!(nodes >= 5, "{nodes} curve nodes");
    for n in 1..=2 * nodes {
        let o = skeletonize::Options { joints: Some(n), ..Default::default() };
        let s = skeletonize::run(contracted.clone(), &o).unwrap();
        assert_eq!(s.joints.len(), n, "--joints {n}");
        assert_eq!(zero_length_bones(&s), 0, "--joints {n}");
        rig_ir::encode_frame(&s).unwrap_or_else(|e| panic!("--joints {n}: {e}"));
        if n > nodes {
            // Splitting keeps the leaves (fingertips) and only adds joints along bones.
            let leaves = |s: &Skeleton| {
                (0..s.joints.len())
                    .filter(|&j| !s.joints.iter().any(|x| x.parent == Some(j as u32)))
                    .count()
            };
            let curve = skeletonize::run(
                contracted.clone(),
                &skeletonize::Options { joints: Some(nodes), ..Default::default() },
            )
            .unwrap();
            assert_eq!(leaves(&s), leaves(&curve), "--joints {n}");
        }
    }
    let vertices = contracted.graph.welded.positions.len();
    let o = skeletonize::Options { joints: Some(vertices + 1), ..Default::default() };
    let e = skeletonize::run(contracted.clone(), &o).unwrap_err().to_string();
    assert!(e.contains(&format!("1 to {vertices} joints are possible")), "{e}");
    let o = skeletonize::Options { joints: Some(0), ..Default::default() };
    let e = skeletonize::run(contracted.clone(), &o).unwrap_err().to_string();
    assert_eq!(e, "--joints 0: must be at least 1");
}

/// `--ring-embedding` (Au et al.'s refinement) moves inner joints to the centre of their
/// boundary rings and keeps a valid tree, inside the closed cat.
#[test]
fn ring_embedding_moves_inner_joints_and_stays_inside() {
    let source = mesh_io::load_path(&test_data::fixture("cat_lowres.obj"), None).unwrap();
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    let contracted = contract::run(graph, &Default::default()).unwrap();
    let plain = skeletonize::run(contracted.clone(), &Default::default()).unwrap();
    let o = skeletonize::Options { ring_embedding: true, ..Default::default() };
    let ring = skeletonize::run(contracted, &o).unwrap();
    rig_ir::encode_frame(&ring).unwrap();
    assert_eq!(plain.joints.len(), ring.joints.len());
    let moved = plain.joints.iter().zip(&ring.joints).filter(|(a, b)| a.position != b.position);
    let moved = moved.count();
    assert!(moved > 0, "no joint moved");
    let g = &ring.contracted.graph;
    let t = InsideTester::new(&g.welded.positions, &g.welded.triangles);
    for j in &ring.joints {
        assert!(t.contains(g.normalization.to_normalized(j.position)), "{} outside", j.name);
    }
    // Leaves keep their centroid.
    for (k, (a, b)) in plain.joints.iter().zip(&ring.joints).enumerate() {
        if !plain.joints.iter().any(|c| c.parent == Some(k as u32)) {
            assert_eq!(a.position, b.position, "leaf {k} moved");
        }
    }
}
