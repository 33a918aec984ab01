//! Shared by the gltf-write tests: the whole pipeline in-process, and reading a `.glb`
//! back with serde_json and byte slicing only (independently of the writer's types).

#![allow(dead_code)]

use std::path::Path;

use rig_ir::Rig;
use serde_json::Value;

pub fn rig_of(path: &Path) -> Rig {
    let source = mesh_io::load_path(path, None).unwrap();
    let graph = mesh_graph::run(source, &Default::default()).unwrap();
    let contracted = contract::run(graph, &Default::default()).unwrap();
    let skeleton = skeletonize::run(contracted, &Default::default()).unwrap();
    skinweights::run(skeleton, &Default::default()).unwrap()
}

pub fn glb_of(rig: &Rig, options: &gltf_write::Options) -> Vec<u8> {
    gltf_write::build(rig, options).unwrap().glb().unwrap()
}

/// What a skinned `.glb` holds.
#[derive(Debug)]
pub struct ReadBack {
    pub json: Value,
    pub positions: Vec<[f64; 3]>,
    pub normals: Vec<[f64; 3]>,
    pub uvs: Vec<[f64; 2]>,
    pub triangles: Vec<[u32; 3]>,
    /// Per vertex: (joint index into the skin, weight) for the non-zero weights.
    pub weights: Vec<Vec<(usize, f64)>>,
    pub joint_names: Vec<String>,
    /// Parent (index into the skin's joints) from the node tree.
    pub parents: Vec<Option<usize>>,
    /// Each joint's world matrix (row-major) from the node transforms, and the inverse of
    /// its inverse bind matrix.
    pub scene_frames: Vec<[[f64; 4]; 4]>,
    pub bind_frames: Vec<[[f64; 4]; 4]>,
    pub animation_channels: usize,
}

fn u32_at(b: &[u8], at: usize) -> usize {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap()) as usize
}

/// The JSON and BIN chunks of a `.glb`, its header checked.
pub fn chunks(glb: &[u8]) -> (Value, &[u8]) {
    assert_eq!(&glb[0..4], b"glTF");
    assert_eq!(u32_at(glb, 4), 2);
    assert_eq!(u32_at(glb, 8), glb.len());
    let json_len = u32_at(glb, 12);
    assert_eq!(&glb[16..20], b"JSON");
    assert_eq!(json_len % 4, 0);
    let json: Value = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
    let at = 20 + json_len;
    let bin_len = u32_at(glb, at);
    assert_eq!(&glb[at + 4..at + 8], b"BIN\0");
    assert_eq!(at + 8 + bin_len, glb.len());
    (json, &glb[at + 8..])
}

fn n(v: &Value) -> usize {
    v.as_u64().unwrap() as usize
}

/// Accessor `i` as rows of f64 (normalised integers are not used by the writer).
pub fn accessor(json: &Value, bin: &[u8], i: usize) -> Vec<Vec<f64>> {
    let a = &json["accessors"][i];
    let view = &json["bufferViews"][n(&a["bufferView"])];
    assert!(view.get("byteStride").is_none());
    let start = view.get("byteOffset").map_or(0, n) + a.get("byteOffset").map_or(0, n);
    let width = match a["type"].as_str().unwrap() {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" => 4,
        "MAT4" => 16,
        t => panic!("type {t}"),
    };
    let (size, read): (usize, fn(&[u8]) -> f64) = match n(&a["componentType"]) {
        5121 => (1, |b| f64::from(b[0])),
        5123 => (2, |b| f64::from(u16::from_le_bytes([b[0], b[1]]))),
        5125 => (4, |b| f64::from(u32::from_le_bytes(b.try_into().unwrap()))),
        5126 => (4, |b| f64::from(f32::from_le_bytes(b.try_into().unwrap()))),
        c => panic!("component type {c}"),
    };
    let count = n(&a["count"]);
    assert!(
        start + count * width * size
            <= view.get("byteOffset").map_or(0, n) + n(&view["byteLength"])
    );
    (0..count)
        .map(|r| {
            (0..width)
                .map(|c| {
                    let at = start + (r * width + c) * size;
                    read(&bin[at..at + size])
                })
                .collect()
        })
        .collect()
}

fn mat_mul(a: &[[f64; 4]; 4], b: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..4).map(|k| a[i][k] * b[k][j]).sum()))
}

/// A node's local matrix (row-major) from its translation/rotation/scale.
fn local_of(node: &Value) -> [[f64; 4]; 4] {
    let get = |key: &str, default: &[f64]| -> Vec<f64> {
        node.get(key).map_or(default.to_vec(), |v| {
            v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
        })
    };
    assert!(node.get("matrix").is_none());
    let t = get("translation", &[0.0, 0.0, 0.0]);
    let q = get("rotation", &[0.0, 0.0, 0.0, 1.0]);
    let s = get("scale", &[1.0, 1.0, 1.0]);
    let r = rig_geom::rotation_of_quaternion([q[0], q[1], q[2], q[3]]);
    let mut m = [[0.0; 4]; 4];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = r[i][j] * s[j];
        }
        m[i][3] = t[i];
    }
    m[3][3] = 1.0;
    m
}

/// Inverse of an affine 4×4 (row-major) by Gauss–Jordan.
fn inverse(m: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let mut a = *m;
    let mut inv = rig_geom::MAT4_IDENTITY;
    for c in 0..4 {
        let p = (c..4).max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs())).unwrap();
        a.swap(c, p);
        inv.swap(c, p);
        let d = a[c][c];
        for j in 0..4 {
            a[c][j] /= d;
            inv[c][j] /= d;
        }
        for r in 0..4 {
            if r != c {
                let f = a[r][c];
                for j in 0..4 {
                    a[r][j] -= f * a[c][j];
                    inv[r][j] -= f * inv[c][j];
                }
            }
        }
    }
    inv
}

pub fn read_back(glb: &[u8]) -> ReadBack {
    let (json, bin) = chunks(glb);
    assert!(json["buffers"][0].get("uri").is_none());
    let meshes = json["meshes"].as_array().unwrap();
    assert_eq!(meshes.len(), 1);
    let prims = meshes[0]["primitives"].as_array().unwrap();
    assert_eq!(prims.len(), 1);
    let attr = &prims[0]["attributes"];
    let rows = |key: &str| attr.get(key).map(|i| accessor(&json, bin, n(i)));
    let v3 = |r: Vec<Vec<f64>>| r.into_iter().map(|v| [v[0], v[1], v[2]]).collect::<Vec<_>>();
    let positions = v3(rows("POSITION").unwrap());
    let normals = v3(rows("NORMAL").unwrap());
    let uvs =
        rows("TEXCOORD_0").map_or(Vec::new(), |r| r.into_iter().map(|v| [v[0], v[1]]).collect());
    let idx: Vec<u32> =
        accessor(&json, bin, n(&prims[0]["indices"])).into_iter().map(|v| v[0] as u32).collect();
    let triangles = idx.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    let js = rows("JOINTS_0").unwrap();
    let ws = rows("WEIGHTS_0").unwrap();
    let weights = js
        .iter()
        .zip(&ws)
        .map(|(j, w)| (0..4).filter(|&k| w[k] > 0.0).map(|k| (j[k] as usize, w[k])).collect())
        .collect();

    let nodes = json["nodes"].as_array().unwrap();
    let skin = &json["skins"][0];
    let joint_nodes: Vec<usize> = skin["joints"].as_array().unwrap().iter().map(n).collect();
    let joint_names =
        joint_nodes.iter().map(|&k| nodes[k]["name"].as_str().unwrap().to_string()).collect();
    let mut parent_node = vec![None; nodes.len()];
    for (p, node) in nodes.iter().enumerate() {
        for c in node.get("children").and_then(Value::as_array).into_iter().flatten() {
            assert!(parent_node[n(c)].is_none(), "node {} has two parents", n(c));
            parent_node[n(c)] = Some(p);
        }
    }
    let parents = joint_nodes
        .iter()
        .map(|&k| parent_node[k].and_then(|p| joint_nodes.iter().position(|&j| j == p)))
        .collect();
    let world_of = |mut k: usize| {
        let mut m = local_of(&nodes[k]);
        while let Some(p) = parent_node[k] {
            m = mat_mul(&local_of(&nodes[p]), &m);
            k = p;
        }
        m
    };
    let scene_frames = joint_nodes.iter().map(|&k| world_of(k)).collect();
    let ibm = accessor(&json, bin, n(&skin["inverseBindMatrices"]));
    let bind_frames = ibm
        .iter()
        .map(|c| inverse(&std::array::from_fn(|i| std::array::from_fn(|j| c[j * 4 + i]))))
        .collect();
    let animation_channels = json
        .get("animations")
        .and_then(Value::as_array)
        .map_or(0, |a| a.iter().map(|x| x["channels"].as_array().unwrap().len()).sum());
    ReadBack {
        json: json.clone(),
        positions,
        normals,
        uvs,
        triangles,
        weights,
        joint_names,
        parents,
        scene_frames,
        bind_frames,
        animation_channels,
    }
}

/// The world matrix of every named node at key `key` of the file's first animation (its
/// rotation channels applied over the nodes' own transforms), by node name.
pub fn posed(glb: &[u8], key: usize) -> std::collections::BTreeMap<String, [[f64; 4]; 4]> {
    let (json, bin) = chunks(glb);
    let mut nodes: Vec<Value> = json["nodes"].as_array().unwrap().clone();
    let anim = &json["animations"][0];
    for ch in anim["channels"].as_array().unwrap() {
        assert_eq!(ch["target"]["path"], "rotation");
        let sampler = &anim["samplers"][n(&ch["sampler"])];
        let keys = accessor(&json, bin, n(&sampler["output"]));
        nodes[n(&ch["target"]["node"])]["rotation"] = serde_json::json!(keys[key]);
    }
    let mut parent = vec![None; nodes.len()];
    for (p, node) in nodes.iter().enumerate() {
        for c in node.get("children").and_then(Value::as_array).into_iter().flatten() {
            parent[n(c)] = Some(p);
        }
    }
    (0..nodes.len())
        .filter_map(|k| {
            let name = nodes[k].get("name")?.as_str()?.to_string();
            let mut m = local_of(&nodes[k]);
            let mut at = k;
            while let Some(p) = parent[at] {
                m = mat_mul(&local_of(&nodes[p]), &m);
                at = p;
            }
            Some((name, m))
        })
        .collect()
}

/// How many keys the first animation has.
pub fn key_count(glb: &[u8]) -> usize {
    let (json, bin) = chunks(glb);
    let anim = &json["animations"][0];
    accessor(&json, bin, n(&anim["samplers"][0]["input"])).len()
}
