//! Reading a skeleton the user brings: meshrig/RigNet-style JSON, COLLADA or glTF.
//!
//! Joint positions are taken in the file's own coordinates, which must be the mesh's
//! (the same units and axes as the mesh file given to `mesh-graph`).

use std::collections::VecDeque;
use std::path::Path;

use rig_geom::{
    mat4_mul as mul, mat4_rotation, mat4_scaling as scaling, mat4_translation as translation, Mat4,
    Real, Vec3, MAT4_IDENTITY as IDENTITY,
};

/// One joint as read from a file, before reordering.
#[derive(Debug, Clone, PartialEq)]
pub struct FileJoint {
    pub name: String,
    pub parent: Option<usize>,
    pub position: Vec3,
}

/// Why a skeleton file could not be used. The caller prefixes the file name.
#[derive(Debug, thiserror::Error)]
pub enum SkeletonFileError {
    #[error("cannot read it: {0}")]
    Io(#[from] std::io::Error),
    #[error("unknown skeleton format (expected .json, .dae, .gltf or .glb)")]
    UnknownFormat,
    #[error("not valid JSON: {0}")]
    Json(#[from] serde_json::Error),
    #[error("{0}")]
    Content(String),
}

fn content(msg: impl Into<String>) -> SkeletonFileError {
    SkeletonFileError::Content(msg.into())
}

/// The most joints a skeleton file may declare (animation rigs have tens to hundreds).
pub const MAX_FILE_JOINTS: usize = 10_000;

/// Reads the joints of a skeleton file, ordered parents first with the root at 0.
pub fn read(path: &Path) -> Result<Vec<FileJoint>, SkeletonFileError> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    read_bytes(&std::fs::read(path)?, ext)
}

/// [`read`] of a file's bytes, its format named by its extension (`json`, `dae`, `gltf`,
/// `glb`, any case).
pub fn read_bytes(bytes: &[u8], ext: &str) -> Result<Vec<FileJoint>, SkeletonFileError> {
    let joints = match ext.to_ascii_lowercase().as_str() {
        "json" => from_json(&serde_json::from_slice(bytes)?)?,
        "dae" => from_collada(std::str::from_utf8(bytes).map_err(|_| content("not UTF-8 text"))?)?,
        "gltf" => from_gltf(&serde_json::from_slice(bytes)?)?,
        "glb" => from_gltf(&serde_json::from_slice(glb_json(bytes)?)?)?,
        _ => return Err(SkeletonFileError::UnknownFormat),
    };
    // Transforms that overflow (nested scales of 1e308) give NaN or infinite positions.
    if let Some(j) =
        joints.iter().find(|j| !j.position.iter().all(|c| c.abs() <= rig_ir::USER_LIMIT))
    {
        return Err(content(format!(
            "joint {} is at ({}, {}, {}): its transforms do not give a usable position",
            j.name, j.position[0], j.position[1], j.position[2]
        )));
    }
    order(joints)
}

/// `{"joints": [{"name": .., "parent": index or -1/null, "position": [x, y, z]}, ..]}`
/// (the `*_gt.json` form of `../shared/data/rigged`).
pub fn from_json(doc: &serde_json::Value) -> Result<Vec<FileJoint>, SkeletonFileError> {
    let list = doc
        .get("joints")
        .and_then(|j| j.as_array())
        .ok_or_else(|| content("no \"joints\" array"))?;
    if list.len() > MAX_FILE_JOINTS {
        return Err(content(format!("{} joints (at most {MAX_FILE_JOINTS})", list.len())));
    }
    let mut out = Vec::with_capacity(list.len());
    for (i, j) in list.iter().enumerate() {
        let name = j.get("name").and_then(|n| n.as_str()).map(str::to_string);
        let name = name.unwrap_or_else(|| format!("joint_{i}"));
        let parent = match j.get("parent") {
            None | Some(serde_json::Value::Null) => None,
            Some(p) => match p.as_i64() {
                Some(p) if p < 0 => None,
                Some(p) => Some(p as usize),
                None => return Err(content(format!("joint {i} ({name}): parent is not an index"))),
            },
        };
        let pos = j.get("position").and_then(|p| p.as_array());
        let position = match pos.map(|p| p.iter().map(|c| c.as_f64()).collect::<Vec<_>>()) {
            Some(c) if c.len() == 3 && c.iter().all(|x| x.is_some_and(Real::is_finite)) => {
                [c[0].unwrap(), c[1].unwrap(), c[2].unwrap()]
            }
            _ => {
                return Err(content(format!(
                    "joint {i} ({name}): \"position\" is not three finite numbers"
                )))
            }
        };
        out.push(FileJoint { name, parent, position });
    }
    Ok(out)
}

/// Rotation by `deg` degrees about `axis` (COLLADA `<rotate>`).
fn axis_angle(axis: [Real; 3], deg: Real) -> Mat4 {
    let len = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    if len == 0.0 {
        return IDENTITY;
    }
    mat4_rotation([axis[0] / len, axis[1] / len, axis[2] / len], deg.to_radians())
}

/// Rotation by a unit quaternion `[x, y, z, w]` (glTF).
fn quaternion(q: [Real; 4]) -> Mat4 {
    let n = (q.iter().map(|c| c * c).sum::<Real>()).sqrt();
    if n == 0.0 {
        return IDENTITY;
    }
    let [x, y, z, w] = [q[0] / n, q[1] / n, q[2] / n, q[3] / n];
    [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w), 0.0],
        [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w), 0.0],
        [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y), 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]
}

fn numbers(text: &str, want: usize, what: &str) -> Result<Vec<Real>, SkeletonFileError> {
    let v: Result<Vec<Real>, _> = text.split_ascii_whitespace().map(str::parse::<Real>).collect();
    match v {
        Ok(v) if v.len() == want && v.iter().all(|x| x.is_finite()) => Ok(v),
        _ => Err(content(format!("<{what}> does not hold {want} finite numbers"))),
    }
}

/// COLLADA: the `type="JOINT"` nodes of the first visual scene; a joint's parent is its
/// nearest JOINT ancestor; positions from the scene's node transforms (which a skinned
/// document sets to the bind pose).
pub fn from_collada(text: &str) -> Result<Vec<FileJoint>, SkeletonFileError> {
    let doc = crate::parse_xml(text).map_err(|e| content(format!("not usable XML: {e}")))?;
    let scene = doc
        .descendants()
        .find(|n| n.has_tag_name("visual_scene"))
        .ok_or_else(|| content("no <visual_scene>"))?;
    let mut out = Vec::new();
    let mut stack: Vec<(roxmltree::Node, Mat4, Option<usize>)> =
        scene.children().filter(|n| n.has_tag_name("node")).map(|n| (n, IDENTITY, None)).collect();
    stack.reverse();
    while let Some((node, parent_world, parent_joint)) = stack.pop() {
        let mut world = parent_world;
        for t in node.children().filter(|c| c.is_element()) {
            let text = t.text().unwrap_or("");
            let local = match t.tag_name().name() {
                "matrix" => {
                    let v = numbers(text, 16, "matrix")?;
                    let mut m = IDENTITY;
                    for i in 0..16 {
                        m[i / 4][i % 4] = v[i];
                    }
                    m
                }
                "translate" => {
                    let v = numbers(text, 3, "translate")?;
                    translation([v[0], v[1], v[2]])
                }
                "scale" => {
                    let v = numbers(text, 3, "scale")?;
                    scaling([v[0], v[1], v[2]])
                }
                "rotate" => {
                    let v = numbers(text, 4, "rotate")?;
                    axis_angle([v[0], v[1], v[2]], v[3])
                }
                _ => continue,
            };
            world = mul(&world, &local);
        }
        let mut here = parent_joint;
        if node.attribute("type") == Some("JOINT") {
            if out.len() >= MAX_FILE_JOINTS {
                return Err(content(format!("more than {MAX_FILE_JOINTS} joints")));
            }
            let name = node
                .attribute("sid")
                .or(node.attribute("name"))
                .or(node.attribute("id"))
                .map(str::to_string)
                .unwrap_or_else(|| format!("joint_{}", out.len()));
            out.push(FileJoint {
                name,
                parent: parent_joint,
                position: [world[0][3], world[1][3], world[2][3]],
            });
            here = Some(out.len() - 1);
        }
        let children: Vec<_> = node.children().filter(|n| n.has_tag_name("node")).collect();
        for c in children.into_iter().rev() {
            stack.push((c, world, here));
        }
    }
    if out.is_empty() {
        return Err(content("no node of type=\"JOINT\" in the visual scene"));
    }
    Ok(out)
}

/// The JSON chunk of a binary glTF.
fn glb_json(bytes: &[u8]) -> Result<&[u8], SkeletonFileError> {
    let u32_at = |i: usize| -> Option<usize> {
        bytes.get(i..i + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    };
    if bytes.get(0..4) != Some(b"glTF") {
        return Err(content("not a binary glTF (no glTF magic)"));
    }
    let len = u32_at(12).ok_or_else(|| content("binary glTF is truncated"))?;
    if bytes.get(16..20) != Some(b"JSON") {
        return Err(content("binary glTF does not start with a JSON chunk"));
    }
    bytes.get(20..20 + len).ok_or_else(|| content("binary glTF JSON chunk is truncated"))
}

/// glTF 2.0: the joints of the first skin; a joint's parent is its nearest ancestor that
/// is also a joint; positions from the node transforms (the scene's rest pose).
pub fn from_gltf(doc: &serde_json::Value) -> Result<Vec<FileJoint>, SkeletonFileError> {
    let nodes = doc.get("nodes").and_then(|n| n.as_array()).map(Vec::as_slice).unwrap_or(&[]);
    let skin_joints: Vec<usize> = doc
        .get("skins")
        .and_then(|s| s.get(0))
        .and_then(|s| s.get("joints"))
        .and_then(|j| j.as_array())
        .ok_or_else(|| content("no skin with joints"))?
        .iter()
        .map(|j| j.as_u64().map(|j| j as usize).filter(|&j| j < nodes.len()))
        .collect::<Option<_>>()
        .ok_or_else(|| content("a skin joint is not a node index"))?;
    if skin_joints.len() > MAX_FILE_JOINTS {
        return Err(content(format!("more than {MAX_FILE_JOINTS} joints")));
    }
    let mut parent_node = vec![None; nodes.len()];
    for (i, n) in nodes.iter().enumerate() {
        for c in n.get("children").and_then(|c| c.as_array()).map(Vec::as_slice).unwrap_or(&[]) {
            match c.as_u64().map(|c| c as usize) {
                Some(c) if c < nodes.len() && parent_node[c].is_none() && c != i => {
                    parent_node[c] = Some(i)
                }
                _ => return Err(content(format!("node {i} has a bad child {c}"))),
            }
        }
    }
    let arr = |n: &serde_json::Value, key: &str, len: usize| -> Option<Vec<Real>> {
        let a = n.get(key)?.as_array()?;
        let v: Option<Vec<Real>> = a.iter().map(|x| x.as_f64()).collect();
        v.filter(|v| v.len() == len && v.iter().all(|x| x.is_finite()))
    };
    let local = |i: usize| -> Mat4 {
        let n = &nodes[i];
        if let Some(m) = arr(n, "matrix", 16) {
            // glTF matrices are column-major.
            let mut out = IDENTITY;
            for c in 0..4 {
                for r in 0..4 {
                    out[r][c] = m[c * 4 + r];
                }
            }
            return out;
        }
        let t = arr(n, "translation", 3).map_or(IDENTITY, |t| translation([t[0], t[1], t[2]]));
        let r = arr(n, "rotation", 4).map_or(IDENTITY, |q| quaternion([q[0], q[1], q[2], q[3]]));
        let s = arr(n, "scale", 3).map_or(IDENTITY, |s| scaling([s[0], s[1], s[2]]));
        mul(&mul(&t, &r), &s)
    };
    // World matrices and each node's nearest joint above it, parents before children
    // (breadth first from the roots): linear in the nodes, whatever the depth.
    let mut joint_of_node = vec![None; nodes.len()];
    for (k, &node) in skin_joints.iter().enumerate() {
        joint_of_node[node].get_or_insert(k);
    }
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); nodes.len()];
    for (c, p) in parent_node.iter().enumerate() {
        if let Some(p) = p {
            children[*p].push(c);
        }
    }
    let mut world: Vec<Option<Mat4>> = vec![None; nodes.len()];
    let mut joint_above: Vec<Option<usize>> = vec![None; nodes.len()];
    let mut queue: VecDeque<usize> =
        (0..nodes.len()).filter(|&i| parent_node[i].is_none()).collect();
    for &r in &queue {
        world[r] = Some(local(r));
    }
    while let Some(p) = queue.pop_front() {
        let wp = world[p].unwrap_or(IDENTITY);
        let above = joint_of_node[p].or(joint_above[p]);
        for &c in &children[p] {
            world[c] = Some(mul(&wp, &local(c)));
            joint_above[c] = above;
            queue.push_back(c);
        }
    }
    let mut out = Vec::with_capacity(skin_joints.len());
    for (k, &node) in skin_joints.iter().enumerate() {
        let w = world[node].ok_or_else(|| content("the node hierarchy has a cycle"))?;
        let parent = joint_above[node];
        let name = nodes[node].get("name").and_then(|n| n.as_str()).map(str::to_string);
        out.push(FileJoint {
            name: name.unwrap_or_else(|| format!("joint_{k}")),
            parent,
            position: [w[0][3], w[1][3], w[2][3]],
        });
    }
    Ok(out)
}

/// Orders joints parents first (breadth first from the single root, children in file
/// order) and remaps parents; refuses no joints, bad parents, cycles and several roots.
pub fn order(joints: Vec<FileJoint>) -> Result<Vec<FileJoint>, SkeletonFileError> {
    if joints.is_empty() {
        return Err(content("the skeleton has no joints"));
    }
    let n = joints.len();
    let mut children = vec![Vec::new(); n];
    let mut roots = Vec::new();
    for (i, j) in joints.iter().enumerate() {
        match j.parent {
            None => roots.push(i),
            Some(p) if p >= n || p == i => {
                return Err(content(format!("joint {i} ({}) has parent {p}, not a joint", j.name)))
            }
            Some(p) => children[p].push(i),
        }
    }
    if roots.len() != 1 {
        let names: Vec<&str> = roots.iter().take(5).map(|&r| joints[r].name.as_str()).collect();
        return Err(content(format!(
            "the skeleton has {} roots ({}); a rig needs exactly one",
            roots.len(),
            if names.is_empty() {
                "every joint has a parent: a cycle".into()
            } else {
                names.join(", ")
            }
        )));
    }
    let mut new_index = vec![usize::MAX; n];
    let mut seq = Vec::with_capacity(n);
    let mut queue = VecDeque::from([roots[0]]);
    while let Some(j) = queue.pop_front() {
        new_index[j] = seq.len();
        seq.push(j);
        queue.extend(children[j].iter().copied());
    }
    if seq.len() != n {
        return Err(content(format!("{} joints are on a parent cycle", n - seq.len())));
    }
    Ok(seq
        .into_iter()
        .map(|old| FileJoint {
            name: joints[old].name.clone(),
            parent: joints[old].parent.map(|p| new_index[p]),
            position: joints[old].position,
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn j(name: &str, parent: Option<usize>, x: Real) -> FileJoint {
        FileJoint { name: name.into(), parent, position: [x, 0.0, 0.0] }
    }

    #[test]
    fn order_puts_parents_first_and_remaps() {
        let o = order(vec![j("tip", Some(1), 2.0), j("mid", Some(2), 1.0), j("root", None, 0.0)])
            .unwrap();
        let names: Vec<_> = o.iter().map(|j| j.name.as_str()).collect();
        assert_eq!(names, ["root", "mid", "tip"]);
        assert_eq!(o.iter().map(|j| j.parent).collect::<Vec<_>>(), [None, Some(0), Some(1)]);
    }

    #[test]
    fn order_refuses_two_roots_cycles_and_nothing() {
        assert!(order(vec![]).is_err());
        let two = order(vec![j("a", None, 0.0), j("b", None, 1.0)]).unwrap_err().to_string();
        assert!(two.contains("2 roots (a, b)"), "{two}");
        let cyc = order(vec![j("r", None, 0.0), j("a", Some(2), 1.0), j("b", Some(1), 2.0)]);
        assert!(cyc.unwrap_err().to_string().contains("cycle"));
        assert!(order(vec![j("r", None, 0.0), j("a", Some(7), 1.0)]).is_err());
    }

    #[test]
    fn collada_joints_compose_transforms_and_skip_plain_nodes() {
        let doc = r#"<COLLADA><library_visual_scenes><visual_scene id="s">
            <node id="arm" type="NODE"><translate>1 0 0</translate>
              <node id="a" sid="a" type="JOINT"><matrix>1 0 0 0 0 1 0 2 0 0 1 0 0 0 0 1</matrix>
                <node id="b" sid="b" type="JOINT"><rotate>0 0 1 90</rotate><translate>1 0 0</translate></node>
              </node>
            </node></visual_scene></library_visual_scenes></COLLADA>"#;
        let js = from_collada(doc).unwrap();
        assert_eq!(js.len(), 2);
        assert_eq!(js[0].parent, None);
        assert_eq!(js[1].parent, Some(0));
        assert!((js[0].position[0] - 1.0).abs() < 1e-12 && (js[0].position[1] - 2.0).abs() < 1e-12);
        // b: rotate 90° about z, then translate x by 1 → +y by 1 from a.
        assert!((js[1].position[0] - 1.0).abs() < 1e-12 && (js[1].position[1] - 3.0).abs() < 1e-12);
    }

    #[test]
    fn gltf_joints_follow_the_node_tree() {
        let doc: serde_json::Value = serde_json::from_str(
            r#"{"nodes": [{"children": [1], "translation": [0, 1, 0]},
                          {"children": [2], "rotation": [0, 0, 0.7071068, 0.7071068]},
                          {"translation": [1, 0, 0]}],
                "skins": [{"joints": [2, 0]}]}"#,
        )
        .unwrap();
        let js = from_gltf(&doc).unwrap();
        assert_eq!(js[0].parent, Some(1));
        assert_eq!(js[1].parent, None);
        let p = js[0].position;
        assert!(p[0].abs() < 1e-6 && (p[1] - 2.0).abs() < 1e-6, "{p:?}");
    }

    /// 999 chains of 10 joints under one root (over 20 s when every joint searched the
    /// skin for each ancestor; now one breadth-first pass): parents and world positions
    /// along each chain.
    #[test]
    fn a_wide_deep_gltf_skeleton_gets_every_parent_and_position() {
        let (chains, len) = (999usize, 10usize);
        let mut nodes = vec![
            serde_json::json!({"children": (0..chains).map(|c| 1 + c * len).collect::<Vec<_>>()}),
        ];
        for c in 0..chains {
            for k in 0..len {
                let id = 1 + c * len + k;
                let mut n =
                    serde_json::json!({"translation": [0, 1, 0], "name": format!("c{c}_{k}")});
                if k + 1 < len {
                    n["children"] = serde_json::json!([id + 1]);
                }
                nodes.push(n);
            }
        }
        let joints: Vec<usize> = (0..nodes.len()).rev().collect();
        let doc = serde_json::json!({"nodes": nodes, "skins": [{"joints": joints}]});
        let js = from_gltf(&doc).unwrap();
        assert_eq!(js.len(), 1 + chains * len);
        // Joints are listed leaf-first: joint k is node n - 1 - k.
        let n = js.len();
        let joint_of = |node: usize| n - 1 - node;
        for c in [0, 500, chains - 1] {
            let head = 1 + c * len;
            assert_eq!(js[joint_of(head)].parent, Some(joint_of(0)));
            let tip = head + len - 1;
            assert_eq!(js[joint_of(tip)].parent, Some(joint_of(tip - 1)));
            assert_eq!(js[joint_of(tip)].position, [0.0, len as f64, 0.0]);
        }
        assert_eq!(order(js).unwrap().len(), n);
    }
}
