//! A `.glb` read back independently (serde_json + byte slicing) holds the rig it was
//! written from: the user's mesh, the joints and their tree, the bind pose and the weights.

mod common;

use gltf_write::Options;
use rig_geom::UpAxis;
use test_data::fixture;

fn diag(ps: &[[f64; 3]]) -> f64 {
    rig_geom::Aabb::of_points(ps).diagonal()
}

/// Compares everything the file holds with `rig`, the file's coordinates being
/// `to_file(user coordinates)`.
fn assert_holds(rig: &rig_ir::Rig, glb: &[u8], to_file: impl Fn([f64; 3]) -> [f64; 3], what: &str) {
    let back = common::read_back(glb);
    let src = &rig.skeleton.contracted.graph.source;
    let tol = 1e-5 * diag(&src.positions).max(1e-9);
    // Mesh: every triangle of the source, corner by corner, at the source's positions.
    assert_eq!(back.triangles.len(), src.triangles.len(), "{what}");
    let mut position_of = vec![u32::MAX; back.positions.len()];
    for (f, (t, b)) in src.triangles.iter().zip(&back.triangles).enumerate() {
        for c in 0..3 {
            let want = to_file(src.positions[t[c] as usize]);
            let got = back.positions[b[c] as usize];
            assert!(rig_geom::dist(want, got) <= tol, "{what}: triangle {f} corner {c}");
            let p = &mut position_of[b[c] as usize];
            assert!(*p == u32::MAX || *p == t[c], "{what}: a vertex stands for two positions");
            *p = t[c];
            if !src.uv_corners.is_empty() {
                let uv = src.uvs[src.uv_corners[f][c] as usize];
                let got = back.uvs[b[c] as usize];
                assert!((got[0] - uv[0]).abs() < 1e-6 && (got[1] - (1.0 - uv[1])).abs() < 1e-6);
            }
        }
    }
    assert!(position_of.iter().all(|&p| p != u32::MAX), "{what}: an unused vertex");
    // Vertices are split only at seams: no more than the distinct corners.
    let mut distinct: Vec<(u32, u32, u32)> = (0..src.triangles.len())
        .flat_map(|f| {
            (0..3).map(move |c| {
                (
                    src.triangles[f][c],
                    src.normal_corners.get(f).map_or(0, |n| n[c]),
                    src.uv_corners.get(f).map_or(0, |n| n[c]),
                )
            })
        })
        .collect();
    distinct.sort_unstable();
    distinct.dedup();
    assert_eq!(back.positions.len(), distinct.len(), "{what}");
    for n in &back.normals {
        let l = rig_geom::norm(*n);
        assert!((l - 1.0).abs() < 1e-5, "{what}: normal of length {l}");
    }

    // Joints, tree, bind pose = default pose, at the joints' positions.
    let joints = &rig.skeleton.joints;
    let names: Vec<&str> = joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(back.joint_names, names, "{what}");
    let parents: Vec<Option<usize>> = joints.iter().map(|j| j.parent.map(|p| p as usize)).collect();
    assert_eq!(back.parents, parents, "{what}");
    for (k, j) in joints.iter().enumerate() {
        let (s, b) = (&back.scene_frames[k], &back.bind_frames[k]);
        for r in 0..3 {
            for c in 0..4 {
                let t = if c == 3 { tol } else { 1e-5 };
                assert!((s[r][c] - b[r][c]).abs() <= t, "{what}: joint {k} bind != scene");
            }
        }
        let at = [s[0][3], s[1][3], s[2][3]];
        assert!(rig_geom::dist(at, to_file(j.position)) <= tol, "{what}: joint {k} position");
    }

    // Weights: the welded vertex's influences (four strongest, renormalised), sum 1.
    let of_source = &rig.skeleton.contracted.graph.welded.vertex_of_source;
    for (v, got) in back.weights.iter().enumerate() {
        let inf = rig.influences_of(of_source[position_of[v] as usize] as usize);
        let kept = &inf[..inf.len().min(4)];
        let total: f64 = kept.iter().map(|x| x.weight).sum();
        assert_eq!(got.len(), kept.len(), "{what}: vertex {v}");
        for (g, x) in got.iter().zip(kept) {
            assert_eq!(g.0, x.joint as usize, "{what}: vertex {v}");
            assert!((g.1 - x.weight / total).abs() < 1e-6, "{what}: vertex {v}");
        }
        let sum: f64 = got.iter().map(|g| g.1).sum();
        assert!((sum - 1.0).abs() < 1e-6, "{what}: vertex {v} sums to {sum}");
    }
}

#[test]
fn a_glb_holds_the_rig_it_was_written_from() {
    // Quads, n-gons and UV seams; normals from the file; no normals or UVs at all.
    for mesh in ["spot_control_mesh.obj", "blub_lowres.obj", "hand_lowres.obj", "bob_small.ply"] {
        let rig = common::rig_of(&fixture(mesh));
        let glb = common::glb_of(&rig, &Options::default());
        assert_holds(&rig, &glb, |p| p, mesh);
        // Deterministic bytes.
        assert_eq!(glb, common::glb_of(&rig, &Options::default()), "{mesh}");
    }
}

#[test]
fn a_z_up_mesh_in_centimetres_is_turned_to_y_up_metres() {
    let rig = common::rig_of(&fixture("hand_lowres.obj"));
    let options = Options { up_axis: UpAxis::Z, unit_meter: 0.01, ..Default::default() };
    let glb = common::glb_of(&rig, &options);
    assert_holds(&rig, &glb, |[x, y, z]| [0.01 * x, 0.01 * z, -0.01 * y], "z up, cm");
    let options = Options { up_axis: UpAxis::X, ..Default::default() };
    let glb = common::glb_of(&rig, &options);
    assert_holds(&rig, &glb, |[x, y, z]| [-y, x, z], "x up");
}

#[test]
fn the_demo_clip_bends_every_joint_with_a_parent_and_a_child() {
    let rig = common::rig_of(&fixture("cat_lowres.obj"));
    let glb = common::glb_of(
        &rig,
        &Options { demo: Some(rig_geom::clip::Demo::Bend), ..Default::default() },
    );
    let back = common::read_back(&glb);
    let children = rig_ir::children_of(&rig.skeleton.joints);
    let inner = (0..children.len())
        .filter(|&k| rig.skeleton.joints[k].parent.is_some() && !children[k].is_empty())
        .count();
    assert!(inner >= 5, "{inner}");
    assert_eq!(back.animation_channels, inner);
    // Each channel's last key is the bind rotation turned by 30° about the joint's x.
    let json = &back.json;
    let anim = &json["animations"][0];
    let (_, bin) = common::chunks(&glb);
    for ch in anim["channels"].as_array().unwrap() {
        assert_eq!(ch["target"]["path"], "rotation");
        let node = &json["nodes"][ch["target"]["node"].as_u64().unwrap() as usize];
        let q0: Vec<f64> = node.get("rotation").map_or(vec![0.0, 0.0, 0.0, 1.0], |r| {
            r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
        });
        let sampler = &anim["samplers"][ch["sampler"].as_u64().unwrap() as usize];
        let keys = common::accessor(json, bin, sampler["output"].as_u64().unwrap() as usize);
        assert_eq!(keys.len(), 3);
        let dot = |a: &[f64], b: &[f64]| (0..4).map(|i| a[i] * b[i]).sum::<f64>();
        assert!((dot(&keys[0], &q0).abs() - 1.0).abs() < 1e-6, "first key is the bind pose");
        let angle = 2.0 * dot(&keys[2], &q0).abs().min(1.0).acos();
        assert!((angle.to_degrees() - 30.0).abs() < 1e-3, "{}", angle.to_degrees());
    }
}

/// Influences beyond glTF's four are cut to the four strongest and renormalised.
#[test]
fn more_than_four_influences_are_cut_to_the_strongest_four() {
    let path = fixture("hand_lowres.obj");
    let source = mesh_io::load_path(&path, None).unwrap();
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    let contracted = contract::run(graph, &Default::default()).unwrap();
    let skeleton = skeletonize::run(contracted, &Default::default()).unwrap();
    let options = skinweights::Options { max_influences: 6, ..Default::default() };
    let rig = skinweights::run(skeleton, &options).unwrap();
    let doc = gltf_write::build(&rig, &Options::default()).unwrap();
    let wide = (0..rig.offsets.len() - 1).filter(|&i| rig.influences_of(i).len() > 4).count();
    assert!(wide > 0, "the hand has vertices with more than four influences");
    assert!(doc.summary.truncated_vertices >= wide);
    assert_holds(&rig, &doc.glb().unwrap(), |p| p, "6 influences");
}

/// meshrig's own glTF reader gives back the user's mesh: every triangle's corners at the
/// same positions, with the same UVs (glTF's flipped v undone) and normals.
#[test]
fn mesh_io_reads_a_written_glb_back_as_the_users_mesh() {
    for mesh in ["spot_control_mesh.obj", "blub_lowres.obj"] {
        let rig = common::rig_of(&fixture(mesh));
        let glb = common::glb_of(&rig, &Options::default());
        let back = mesh_io::load_bytes(&glb, "back", None, None).unwrap();
        let src = &rig.skeleton.contracted.graph.source;
        let tol = 1e-6 * diag(&src.positions);
        assert_eq!(back.triangles.len(), src.triangles.len(), "{mesh}");
        assert_eq!(back.uv_corners.is_empty(), src.uv_corners.is_empty(), "{mesh}");
        assert_eq!(back.normal_corners.len(), back.triangles.len(), "{mesh}");
        for f in 0..src.triangles.len() {
            for c in 0..3 {
                let (a, b) = (src.triangles[f][c] as usize, back.triangles[f][c] as usize);
                assert!(rig_geom::dist(src.positions[a], back.positions[b]) <= tol, "{mesh}");
                if !src.uv_corners.is_empty() {
                    let u = src.uvs[src.uv_corners[f][c] as usize];
                    let v = back.uvs[back.uv_corners[f][c] as usize];
                    assert!((u[0] - v[0]).abs() < 1e-6 && (u[1] - v[1]).abs() < 1e-6, "{mesh}");
                }
                if !src.normal_corners.is_empty() {
                    let n = src.normals[src.normal_corners[f][c] as usize];
                    let n = rig_geom::scale(n, 1.0 / rig_geom::norm(n));
                    let m = back.normals[back.normal_corners[f][c] as usize];
                    assert!(rig_geom::dist(n, m) < 1e-5, "{mesh}: {n:?} vs {m:?}");
                }
            }
        }
    }
}

/// A mesh whose file says it is z-up (COLLADA's `<up_axis>`) rigs exactly like the same
/// mesh y-up: skeletonize finds the ground along z, and the writer turns the model to
/// glTF's +y, so both `.glb` files hold the same joints and vertices.
#[test]
fn a_z_up_file_rigs_like_its_y_up_original() {
    let rig_of_source = |s: rig_ir::SourceMesh| {
        let graph = mesh_graph::run(s, &Default::default()).unwrap();
        let contracted = contract::run(graph, &Default::default()).unwrap();
        let skeleton = skeletonize::run(contracted, &Default::default()).unwrap();
        skinweights::run(skeleton, &Default::default()).unwrap()
    };
    let y = mesh_io::load_path(&fixture("hand_lowres.obj"), None).unwrap();
    let mut z = y.clone();
    // glTF's turn for z up maps (x, y, z) to (x, z, −y); its inverse is (x, −z, y).
    z.positions = y.positions.iter().map(|&[a, b, c]| [a, -c, b]).collect();
    z.up_axis = Some(2);
    let (rig_y, rig_z) = (rig_of_source(y), rig_of_source(z));
    let glb = |rig: &rig_ir::Rig| {
        let src = &rig.skeleton.contracted.graph.source;
        common::glb_of(rig, &Options::for_mesh(src))
    };
    let (a, b) = (common::read_back(&glb(&rig_y)), common::read_back(&glb(&rig_z)));
    assert_eq!(a.joint_names, b.joint_names);
    assert_eq!(a.parents, b.parents);
    assert!(a.joint_names.len() >= 10);
    let close = |p: &[f64], q: &[f64]| p.iter().zip(q).all(|(x, y)| (x - y).abs() < 1e-6);
    for (p, q) in a.scene_frames.iter().zip(&b.scene_frames) {
        assert!((0..3).all(|r| close(&p[r], &q[r])), "{p:?} vs {q:?}");
    }
    for (p, q) in a.positions.iter().zip(&b.positions) {
        assert!(close(p, q), "{p:?} vs {q:?}");
    }
}
