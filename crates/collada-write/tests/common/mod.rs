//! Shared by the collada-write tests: the whole pipeline in-process, and reading a
//! document back with roxmltree.

#![allow(dead_code)]

use std::path::Path;

use rig_ir::Rig;

pub fn rig_of(path: &Path) -> Rig {
    let source = mesh_io::load_path(path, None).unwrap();
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    let contracted = contract::run(graph, &Default::default()).unwrap();
    let skeleton = skeletonize::run(contracted, &Default::default()).unwrap();
    skinweights::run(skeleton, &Default::default()).unwrap()
}

pub fn dae_of(rig: &Rig, options: &collada_write::Options) -> Vec<u8> {
    let mut out = Vec::new();
    collada_write::write_document(rig, options, &mut out).unwrap();
    out
}

/// What a skinned document holds, read back independently of the writer.
#[derive(Debug)]
pub struct ReadBack {
    pub positions: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
    pub joint_names: Vec<String>,
    /// World position of each joint (in `joint_names` order) from the inverse bind matrices.
    pub bind_positions: Vec<[f64; 3]>,
    /// World position of each joint from the scene's node transforms.
    pub scene_positions: Vec<[f64; 3]>,
    /// Each joint's bind frame (the inverse of its inverse bind matrix) and its frame in
    /// the scene (the node transforms composed).
    pub bind_frames: Vec<rig_geom::Mat4>,
    pub scene_frames: Vec<rig_geom::Mat4>,
    /// Each joint's bone tail relative to its head, from Blender's profile.
    pub tips: Vec<[f64; 3]>,
    /// Parent (index into `joint_names`) from the node tree.
    pub parents: Vec<Option<usize>>,
    /// Per position: (joint index, weight).
    pub weights: Vec<Vec<(usize, f64)>>,
    pub animations: usize,
}

fn floats(n: roxmltree::Node) -> Vec<f64> {
    n.text().unwrap_or("").split_ascii_whitespace().map(|x| x.parse().unwrap()).collect()
}

fn ints(n: roxmltree::Node) -> Vec<usize> {
    n.text().unwrap_or("").split_ascii_whitespace().map(|x| x.parse().unwrap()).collect()
}

fn child<'a, 'i>(n: roxmltree::Node<'a, 'i>, tag: &str) -> roxmltree::Node<'a, 'i> {
    n.children().find(|c| c.has_tag_name(tag)).unwrap_or_else(|| panic!("<{tag}>"))
}

pub fn read_back(text: &str) -> ReadBack {
    let doc = roxmltree::Document::parse(text).unwrap();
    let by_id = |id: &str| {
        let id = id.trim_start_matches('#');
        doc.descendants().find(|n| n.attribute("id") == Some(id)).unwrap_or_else(|| panic!("#{id}"))
    };
    let array_of = |source_id: &str| {
        let s = by_id(source_id);
        s.children()
            .find(|c| c.has_tag_name("float_array") || c.has_tag_name("Name_array"))
            .unwrap()
    };
    let mesh = doc.descendants().find(|n| n.has_tag_name("mesh")).unwrap();
    let tris = child(mesh, "triangles");
    let inputs: Vec<_> = tris.children().filter(|c| c.has_tag_name("input")).collect();
    let stride = inputs
        .iter()
        .map(|i| i.attribute("offset").unwrap().parse::<usize>().unwrap())
        .max()
        .unwrap()
        + 1;
    let vertices = by_id(inputs[0].attribute("source").unwrap());
    let pos_src = child(vertices, "input").attribute("source").unwrap();
    let p = floats(array_of(pos_src));
    let positions = p.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    let idx = ints(child(tris, "p"));
    let triangles = idx
        .chunks(3 * stride)
        .map(|c| [c[0] as u32, c[stride] as u32, c[2 * stride] as u32])
        .collect();

    let skin = doc.descendants().find(|n| n.has_tag_name("skin")).unwrap();
    let joints_el = child(skin, "joints");
    let src_of = |parent: roxmltree::Node, sem: &str| {
        parent
            .children()
            .find(|c| c.has_tag_name("input") && c.attribute("semantic") == Some(sem))
            .unwrap()
            .attribute("source")
            .unwrap()
            .to_string()
    };
    let names_el = array_of(&src_of(joints_el, "JOINT"));
    let joint_names: Vec<String> =
        names_el.text().unwrap().split_ascii_whitespace().map(str::to_string).collect();
    let ibm = floats(array_of(&src_of(joints_el, "INV_BIND_MATRIX")));
    let bind_frames: Vec<rig_geom::Mat4> = ibm
        .chunks(16)
        .map(|m| {
            // Our IBMs are rigid (row-major): invert them to the joint's bind frame.
            let m: rig_geom::Mat4 = std::array::from_fn(|i| std::array::from_fn(|j| m[4 * i + j]));
            assert_eq!(m[3], [0.0, 0.0, 0.0, 1.0]);
            rig_geom::mat4_rigid_inverse(&m)
        })
        .collect();
    let bind_positions = bind_frames.iter().map(|m| [m[0][3], m[1][3], m[2][3]]).collect();

    let vw = child(skin, "vertex_weights");
    let wsrc = vw
        .children()
        .find(|c| c.has_tag_name("input") && c.attribute("semantic") == Some("WEIGHT"))
        .unwrap();
    let w = floats(array_of(wsrc.attribute("source").unwrap()));
    let vcount = ints(child(vw, "vcount"));
    let v = ints(child(vw, "v"));
    let mut k = 0;
    let weights = vcount
        .iter()
        .map(|&c| {
            let out = (0..c).map(|q| (v[2 * (k + q)], w[v[2 * (k + q) + 1]])).collect();
            k += c;
            out
        })
        .collect();

    let mut scene_positions = vec![[f64::NAN; 3]; joint_names.len()];
    let mut scene_frames = vec![rig_geom::MAT4_IDENTITY; joint_names.len()];
    let mut tips = vec![[f64::NAN; 3]; joint_names.len()];
    let mut parents = vec![None; joint_names.len()];
    let scene = doc.descendants().find(|n| n.has_tag_name("visual_scene")).unwrap();
    let mut stack: Vec<(roxmltree::Node, rig_geom::Mat4, Option<usize>)> = scene
        .children()
        .filter(|n| n.has_tag_name("node"))
        .map(|n| (n, rig_geom::MAT4_IDENTITY, None))
        .collect();
    while let Some((node, origin, parent)) = stack.pop() {
        let m = floats(child(node, "matrix"));
        let m: rig_geom::Mat4 = std::array::from_fn(|i| std::array::from_fn(|j| m[4 * i + j]));
        let here = rig_geom::mat4_mul(&origin, &m);
        let mut me = parent;
        if node.attribute("type") == Some("JOINT") {
            let sid = node.attribute("sid").unwrap();
            assert_eq!(node.attribute("id"), Some(sid));
            // The name is the joint's own (it may not be an NCName); the sid sanitised.
            assert!(node.attribute("name").is_some_and(|n| !n.is_empty()));
            let j = joint_names.iter().position(|n| n == sid).unwrap();
            scene_positions[j] = [here[0][3], here[1][3], here[2][3]];
            scene_frames[j] = here;
            let blender = node
                .children()
                .filter(|n| n.has_tag_name("extra"))
                .flat_map(|e| e.children())
                .find(|t| t.has_tag_name("technique") && t.attribute("profile") == Some("blender"))
                .expect("every joint has Blender's profile");
            let value = |tag: &str| {
                let n = blender.children().find(|n| n.has_tag_name(tag)).unwrap();
                n.text().unwrap().trim().parse::<f64>().unwrap()
            };
            tips[j] = [value("tip_x"), value("tip_y"), value("tip_z")];
            parents[j] = parent;
            me = Some(j);
        }
        for c in node.children().filter(|n| n.has_tag_name("node")) {
            stack.push((c, here, me));
        }
    }
    let animations = doc.descendants().filter(|n| n.has_tag_name("animation")).count();
    ReadBack {
        positions,
        triangles,
        joint_names,
        bind_positions,
        bind_frames,
        scene_positions,
        scene_frames,
        tips,
        parents,
        weights,
        animations,
    }
}
