//! glTF 2.0 reader (`.glb`, and `.gltf` with data: URIs or `.bin` files beside it).
//!
//! Every triangle primitive (triangles, strips, fans) of the default scene's meshes, with
//! the node transforms applied; positions, normals and the first UV set, one position per
//! glTF vertex in the file's order (vertices glTF split at seams are welded again by
//! `mesh-graph`, as for any format; bitwise-equal normals and UVs are shared). Skins,
//! morph targets, materials and images are ignored (the skeleton of a skinned file can be
//! given to `skinweights --skeleton`).
//!
//! Nothing in the file is trusted: chunk, buffer, view and accessor ranges are checked
//! against the bytes present before anything is allocated; external buffers are read only
//! from the input's own folder (no absolute paths, no `..`, no URL schemes, no symlink
//! out of it), never from standard input's.

use std::path::Path;

use gltf_json as json;
use json::validation::Checked;
use rig_ir::{PolygonCounts, SourceMesh};

use crate::LoadError;

fn err(m: impl Into<String>) -> LoadError {
    LoadError::Gltf(m.into())
}

/// Whether the bytes start like a glTF file: the GLB magic, or a JSON object.
pub(crate) fn looks_like_gltf(bytes: &[u8]) -> bool {
    let b = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    b.starts_with(b"glTF") || b.iter().find(|c| !c.is_ascii_whitespace()) == Some(&b'{')
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

/// The JSON chunk and the BIN chunk (if any) of a `.glb`.
fn glb_chunks(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), LoadError> {
    if bytes.len() < 20 {
        return Err(err(format!("GLB file is truncated: {} bytes, no JSON chunk", bytes.len())));
    }
    let version = u32_at(bytes, 4);
    if version != 2 {
        return Err(err(format!("GLB version {version}: only glTF 2.0 is read")));
    }
    let length = u32_at(bytes, 8) as usize;
    if length > bytes.len() {
        return Err(err(format!(
            "GLB file is truncated: its header says {length} bytes, the file has {}",
            bytes.len()
        )));
    }
    let bytes = &bytes[..length];
    let mut at = 12;
    let mut chunks = Vec::new();
    while at + 8 <= bytes.len() {
        let len = u32_at(bytes, at) as usize;
        let kind = &bytes[at + 4..at + 8];
        let end = (at + 8).checked_add(len).filter(|&e| e <= bytes.len()).ok_or_else(|| {
            err(format!("GLB chunk at byte {at} claims {len} bytes, past the end of the file"))
        })?;
        chunks.push((kind, &bytes[at + 8..end]));
        at = end;
    }
    match chunks.as_slice() {
        [(b"JSON", json), rest @ ..] => {
            let bin = rest.iter().find(|(k, _)| *k == b"BIN\0").map(|(_, d)| *d);
            Ok((json, bin))
        }
        _ => Err(err("GLB file does not start with a JSON chunk")),
    }
}

/// Decodes standard base64 (with or without padding); `None` on any other character.
fn base64(text: &str) -> Option<Vec<u8>> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => Some(c - b'A'),
        b'a'..=b'z' => Some(c - b'a' + 26),
        b'0'..=b'9' => Some(c - b'0' + 52),
        b'+' | b'-' => Some(62),
        b'/' | b'_' => Some(63),
        _ => None,
    };
    let t = text.trim_end_matches('=').as_bytes();
    let mut out = Vec::with_capacity(t.len() / 4 * 3 + 3);
    for chunk in t.chunks(4) {
        let v: Vec<u8> = chunk.iter().map(|&c| value(c)).collect::<Option<_>>()?;
        let n = v.iter().fold(0u32, |a, &x| (a << 6) | u32::from(x)) << (6 * (4 - v.len()));
        let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        match v.len() {
            4 => out.extend_from_slice(&bytes),
            3 => out.extend_from_slice(&bytes[..2]),
            2 => out.push(bytes[0]),
            _ => return None,
        }
    }
    Some(out)
}

/// `%XX` escapes decoded; `None` if an escape is malformed or the result is not UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// The bytes of buffer `i`.
fn load_buffer(
    i: usize,
    buffer: &json::Buffer,
    bin: Option<&[u8]>,
    dir: Option<&Path>,
) -> Result<Vec<u8>, LoadError> {
    let want = buffer.byte_length.0;
    let data = match buffer.uri.as_deref() {
        None if i == 0 => {
            bin.ok_or_else(|| err("buffer 0 has no uri and the file has no BIN chunk"))?.to_vec()
        }
        None => return Err(err(format!("buffer {i} has no uri"))),
        Some(uri) if uri.starts_with("data:") => {
            let (head, payload) = uri
                .split_once(',')
                .ok_or_else(|| err(format!("buffer {i}: data URI without a comma")))?;
            if !head.ends_with(";base64") {
                return Err(err(format!("buffer {i}: data URI is not base64")));
            }
            base64(payload)
                .ok_or_else(|| err(format!("buffer {i}: data URI is not valid base64")))?
        }
        Some(uri) => {
            let path = percent_decode(uri)
                .ok_or_else(|| err(format!("buffer {i}: uri {uri:?} is not a valid URI")))?;
            let rel = Path::new(&path);
            let scheme = path.split('/').next().is_some_and(|first| first.contains(':'));
            let escapes = rel.components().any(|c| !matches!(c, std::path::Component::Normal(_)));
            if scheme || escapes || path.contains('\\') {
                return Err(err(format!(
                    "buffer {i}: uri {uri:?} is not a plain file name beside the input (no URLs, absolute paths or ..)"
                )));
            }
            let dir = dir.ok_or_else(|| {
                err(format!(
                    "buffer {i} is in the file {path:?}, which is only read beside an input file, not standard input"
                ))
            })?;
            let full = dir.join(rel);
            let shown = full.display();
            let inside = match (dir.canonicalize(), full.canonicalize()) {
                (Ok(d), Ok(f)) => f.starts_with(d),
                (_, Err(e)) => return Err(err(format!("buffer {i}: {shown}: {e}"))),
                (Err(e), _) => return Err(err(format!("buffer {i}: {}: {e}", dir.display()))),
            };
            if !inside {
                return Err(err(format!("buffer {i}: {shown} leads outside the input's folder")));
            }
            let size = std::fs::metadata(&full).map_err(|e| err(format!("{shown}: {e}")))?.len();
            if size < want {
                return Err(err(format!(
                    "buffer {i}: {shown} holds {size} bytes, the file says {want}"
                )));
            }
            let mut data = Vec::new();
            use std::io::Read;
            std::fs::File::open(&full)
                .and_then(|f| f.take(want).read_to_end(&mut data))
                .map_err(|e| err(format!("{shown}: {e}")))?;
            data
        }
    };
    if (data.len() as u64) < want {
        return Err(err(format!(
            "buffer {i} holds {} bytes, but its byteLength is {want}",
            data.len()
        )));
    }
    Ok(data)
}

/// A column-major glTF matrix as row-major.
fn rows_of(m: &[f32; 16]) -> [[f64; 4]; 4] {
    std::array::from_fn(|r| std::array::from_fn(|c| f64::from(m[c * 4 + r])))
}

fn local_matrix(node: &json::Node) -> [[f64; 4]; 4] {
    if let Some(m) = &node.matrix {
        return rows_of(m);
    }
    let t = node.translation.unwrap_or([0.0; 3]);
    let q = node.rotation.as_ref().map_or([0.0, 0.0, 0.0, 1.0], |q| q.0);
    let s = node.scale.unwrap_or([1.0; 3]);
    let mut q = q.map(f64::from);
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    if n > 0.0 {
        q = q.map(|x| x / n);
    } else {
        q = [0.0, 0.0, 0.0, 1.0];
    }
    let [x, y, z, w] = q;
    let r = [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
        [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
        [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)],
    ];
    let mut m = [[0.0; 4]; 4];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = r[i][j] * f64::from(s[j]);
        }
        m[i][3] = f64::from(t[i]);
    }
    m[3][3] = 1.0;
    m
}

fn mul(a: &[[f64; 4]; 4], b: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..4).map(|k| a[i][k] * b[k][j]).sum()))
}

/// One glTF file being read: its JSON and its buffers.
struct Doc {
    root: json::Root,
    buffers: Vec<Vec<u8>>,
    /// All buffer bytes: the bound on accessors that have no bytes of their own.
    total_bytes: u64,
}

impl Doc {
    /// Accessor `index` as `count × width` numbers (normalised integers scaled to [0, 1] or
    /// [-1, 1]), checked against its view and buffer before anything is allocated.
    fn read(
        &self,
        index: json::Index<json::Accessor>,
        what: &str,
    ) -> Result<(Vec<f64>, usize), LoadError> {
        let i = index.value();
        let a = self
            .root
            .accessors
            .get(i)
            .ok_or_else(|| err(format!("{what}: accessor {i} does not exist")))?;
        let Checked::Valid(ty) = a.type_ else {
            return Err(err(format!("accessor {i} ({what}) has an unknown type")));
        };
        let Checked::Valid(json::accessor::GenericComponentType(ct)) = a.component_type else {
            return Err(err(format!("accessor {i} ({what}) has an unknown component type")));
        };
        let width = ty.multiplicity();
        let size = ct.size();
        let count = a.count.0;
        if !matches!(
            ty,
            json::accessor::Type::Scalar
                | json::accessor::Type::Vec2
                | json::accessor::Type::Vec3
                | json::accessor::Type::Vec4
        ) {
            return Err(err(format!("accessor {i} ({what}) is a matrix")));
        }
        let elem = (width * size) as u64;
        let mut out: Vec<f64>;
        match a.buffer_view {
            Some(v) => {
                let (bytes, stride) = self.view(
                    v.value(),
                    a.byte_offset.map_or(0, |o| o.0),
                    count,
                    elem,
                    &format!("accessor {i} ({what})"),
                )?;
                out = Vec::with_capacity(count as usize * width);
                for e in 0..count as usize {
                    let at = e * stride;
                    for c in 0..width {
                        out.push(component(&bytes[at + c * size..], ct, a.normalized));
                    }
                }
            }
            None => {
                if count > self.total_bytes.max(1 << 10) {
                    return Err(err(format!(
                        "accessor {i} ({what}) claims {count} elements without any bytes"
                    )));
                }
                out = vec![0.0; count as usize * width];
            }
        }
        if let Some(sp) = &a.sparse {
            let n = sp.count.0;
            if n > count {
                return Err(err(format!("accessor {i}: {n} sparse values for {count} elements")));
            }
            let Checked::Valid(json::accessor::IndexComponentType(ict)) = sp.indices.component_type
            else {
                return Err(err(format!("accessor {i}: sparse indices of an unknown type")));
            };
            let (ib, istride) = self.view(
                sp.indices.buffer_view.value(),
                sp.indices.byte_offset.0,
                n,
                ict.size() as u64,
                &format!("accessor {i} sparse indices"),
            )?;
            let (vb, vstride) = self.view(
                sp.values.buffer_view.value(),
                sp.values.byte_offset.0,
                n,
                elem,
                &format!("accessor {i} sparse values"),
            )?;
            for k in 0..n as usize {
                let target = component(&ib[k * istride..], ict, false) as u64;
                if target >= count {
                    return Err(err(format!(
                        "accessor {i}: sparse index {target} past its {count} elements"
                    )));
                }
                for c in 0..width {
                    out[target as usize * width + c] =
                        component(&vb[k * vstride + c * size..], ct, a.normalized);
                }
            }
        }
        Ok((out, width))
    }

    /// The bytes of `count` elements of `elem` bytes in buffer view `v` from `offset`,
    /// and the stride between them.
    fn view(
        &self,
        v: usize,
        offset: u64,
        count: u64,
        elem: u64,
        what: &str,
    ) -> Result<(&[u8], usize), LoadError> {
        let view = self
            .root
            .buffer_views
            .get(v)
            .ok_or_else(|| err(format!("{what}: buffer view {v} does not exist")))?;
        let b = view.buffer.value();
        let data = self
            .buffers
            .get(b)
            .ok_or_else(|| err(format!("buffer view {v}: buffer {b} does not exist")))?;
        let start = view.byte_offset.map_or(0, |o| o.0);
        let len = view.byte_length.0;
        if start.checked_add(len).is_none_or(|e| e > data.len() as u64) {
            return Err(err(format!(
                "buffer view {v} ({start} + {len} bytes) runs past buffer {b} ({} bytes)",
                data.len()
            )));
        }
        let stride = view.byte_stride.map_or(elem, |s| s.0 as u64);
        if stride < elem {
            return Err(err(format!("buffer view {v}: stride {stride} is shorter than an element of {what} ({elem} bytes)")));
        }
        let need = if count == 0 {
            Some(offset)
        } else {
            (count - 1)
                .checked_mul(stride)
                .and_then(|x| x.checked_add(elem))
                .and_then(|x| x.checked_add(offset))
        };
        match need {
            Some(n) if n <= len => {}
            _ => return Err(err(format!("{what}: {count} elements from byte {offset} run past buffer view {v} ({len} bytes)"))),
        }
        let s = (start + offset) as usize;
        Ok((&data[s..(start + len) as usize], stride as usize))
    }
}

fn component(b: &[u8], ct: json::accessor::ComponentType, normalized: bool) -> f64 {
    use json::accessor::ComponentType as C;
    match ct {
        C::I8 => {
            let x = f64::from(b[0] as i8);
            if normalized {
                (x / 127.0).max(-1.0)
            } else {
                x
            }
        }
        C::U8 => {
            let x = f64::from(b[0]);
            if normalized {
                x / 255.0
            } else {
                x
            }
        }
        C::I16 => {
            let x = f64::from(i16::from_le_bytes([b[0], b[1]]));
            if normalized {
                (x / 32767.0).max(-1.0)
            } else {
                x
            }
        }
        C::U16 => {
            let x = f64::from(u16::from_le_bytes([b[0], b[1]]));
            if normalized {
                x / 65535.0
            } else {
                x
            }
        }
        C::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        C::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
    }
}

/// Dense ids for bitwise-equal keys, in order of first appearance.
#[derive(Default)]
struct Dedup<const N: usize> {
    ids: std::collections::HashMap<[u64; N], u32>,
    values: Vec<[f64; N]>,
}

impl<const N: usize> Dedup<N> {
    fn id(&mut self, v: [f64; N]) -> u32 {
        // -0.0 and 0.0 are the same point.
        let key = v.map(|x| if x == 0.0 { 0u64 } else { x.to_bits() });
        let next = self.values.len() as u32;
        *self.ids.entry(key).or_insert_with(|| {
            self.values.push(v);
            next
        })
    }
}

/// Compressions whose data this reader cannot decode.
const UNSUPPORTED: [&str; 2] = ["KHR_draco_mesh_compression", "EXT_meshopt_compression"];

/// The mesh, and where each mesh node's triangles start (named by the node, else its
/// mesh, else `node K`).
pub(crate) fn read(
    bytes: &[u8],
    dir: Option<&Path>,
) -> Result<(SourceMesh, Vec<(String, usize)>), LoadError> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let (text, bin) = if bytes.starts_with(b"glTF") { glb_chunks(bytes)? } else { (bytes, None) };
    let root: json::Root = serde_json::from_slice(text).map_err(|e| err(format!("JSON: {e}")))?;
    if !root.asset.version.starts_with("2.") {
        return Err(err(format!("asset version {:?}: only glTF 2.0 is read", root.asset.version)));
    }
    for e in &root.extensions_required {
        if UNSUPPORTED.contains(&e.as_str()) {
            return Err(err(format!(
                "the file needs {e}, which this tool does not decode: export it without mesh compression"
            )));
        }
    }
    let mut buffers = Vec::with_capacity(root.buffers.len().min(1024));
    for (i, b) in root.buffers.iter().enumerate() {
        buffers.push(load_buffer(i, b, bin, dir)?);
    }
    let total_bytes = buffers.iter().map(|b| b.len() as u64).sum();
    let doc = Doc { root, buffers, total_bytes };
    let root = &doc.root;

    // The nodes to draw: the default scene's (scene 0 without a default), or every node
    // without a parent when the file has no scene.
    let n_nodes = root.nodes.len();
    let mut has_parent = vec![false; n_nodes];
    for (p, node) in root.nodes.iter().enumerate() {
        for c in node.children.iter().flatten() {
            let c = c.value();
            if c >= n_nodes {
                return Err(err(format!("node {p} has child {c}, which does not exist")));
            }
            if std::mem::replace(&mut has_parent[c], true) {
                return Err(err(format!("node {c} has two parents")));
            }
        }
    }
    let starts: Vec<usize> =
        match root.scene.map(|s| s.value()).or((!root.scenes.is_empty()).then_some(0)) {
            Some(s) => {
                let scene =
                    root.scenes.get(s).ok_or_else(|| err(format!("scene {s} does not exist")))?;
                scene.nodes.iter().map(|n| n.value()).collect()
            }
            None => (0..n_nodes).filter(|&k| !has_parent[k]).collect(),
        };

    let mut positions: Vec<[f64; 3]> = Vec::new();
    let mut normals = Dedup::<3>::default();
    let mut uvs = Dedup::<2>::default();
    let mut triangles = Vec::new();
    let mut normal_corners = Vec::new();
    let mut uv_corners = Vec::new();
    let (mut all_normals, mut all_uvs) = (true, true);
    let mut skipped = 0usize;
    let mut visited = vec![false; n_nodes];
    let mut objects: Vec<(String, usize)> = Vec::new();
    let identity =
        [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    let mut stack: Vec<(usize, [[f64; 4]; 4])> =
        starts.iter().rev().map(|&k| (k, identity)).collect();
    while let Some((k, parent)) = stack.pop() {
        let node =
            root.nodes.get(k).ok_or_else(|| err(format!("scene node {k} does not exist")))?;
        if std::mem::replace(&mut visited[k], true) {
            return Err(err(format!(
                "node {k} is reached twice (a cycle, or listed twice in the scene)"
            )));
        }
        let world = mul(&parent, &local_matrix(node));
        for c in node.children.iter().flatten().rev() {
            stack.push((c.value(), world));
        }
        let Some(m) = node.mesh else { continue };
        let label = node
            .name
            .clone()
            .or_else(|| root.meshes.get(m.value()).and_then(|x| x.name.clone()))
            .unwrap_or_else(|| format!("node {k}"));
        objects.push((label, triangles.len()));
        let mesh = root
            .meshes
            .get(m.value())
            .ok_or_else(|| err(format!("node {k}: mesh {} does not exist", m.value())))?;
        let place = crate::Placement::new([world[0], world[1], world[2]]);
        for (pi, prim) in mesh.primitives.iter().enumerate() {
            let what = |s: &str| format!("mesh {} primitive {pi} {s}", m.value());
            use json::mesh::Mode;
            let mode = match prim.mode {
                Checked::Valid(m @ (Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan)) => {
                    m
                }
                _ => {
                    skipped += 1;
                    continue;
                }
            };
            let get = |s: json::mesh::Semantic| prim.attributes.get(&Checked::Valid(s)).copied();
            let pos_acc =
                get(json::mesh::Semantic::Positions).ok_or_else(|| err(what("has no POSITION")))?;
            let (pos, w) = doc.read(pos_acc, &what("POSITION"))?;
            if w != 3 {
                return Err(err(what("POSITION is not VEC3")));
            }
            let count = pos.len() / 3;
            let ids: Vec<u32> = pos
                .chunks(3)
                .map(|p| {
                    let q = place.point([p[0], p[1], p[2]]);
                    if positions.len() >= u32::MAX as usize {
                        return Err(err("more than 2^32 vertices"));
                    }
                    positions.push(q);
                    Ok(positions.len() as u32 - 1)
                })
                .collect::<Result<_, LoadError>>()?;
            let normal_ids = match get(json::mesh::Semantic::Normals) {
                Some(a) => {
                    let (n, w) = doc.read(a, &what("NORMAL"))?;
                    if w != 3 || n.len() != pos.len() {
                        return Err(err(what("NORMAL does not match POSITION")));
                    }
                    Some(
                        n.chunks(3)
                            .map(|v| normals.id(place.normal([v[0], v[1], v[2]])))
                            .collect::<Vec<u32>>(),
                    )
                }
                None => None,
            };
            let uv_ids = match get(json::mesh::Semantic::TexCoords(0)) {
                Some(a) => {
                    let (t, w) = doc.read(a, &what("TEXCOORD_0"))?;
                    if w != 2 || t.len() / 2 != count {
                        return Err(err(what("TEXCOORD_0 does not match POSITION")));
                    }
                    // glTF's v runs down the image; ours (OBJ's) up.
                    Some(t.chunks(2).map(|v| uvs.id([v[0], 1.0 - v[1]])).collect::<Vec<u32>>())
                }
                None => None,
            };
            all_normals &= normal_ids.is_some();
            all_uvs &= uv_ids.is_some();
            let index: Vec<u32> = match prim.indices {
                Some(a) => {
                    let (ix, w) = doc.read(a, &what("indices"))?;
                    if w != 1 {
                        return Err(err(what("indices are not SCALAR")));
                    }
                    ix.into_iter()
                        .map(|x| {
                            if x >= 0.0 && (x as usize) < count {
                                Ok(x as u32)
                            } else {
                                Err(err(format!(
                                    "{}: index {x} past its {count} vertices",
                                    what("indices")
                                )))
                            }
                        })
                        .collect::<Result<_, _>>()?
                }
                None => (0..count as u32).collect(),
            };
            let n = index.len();
            let corners: Vec<[u32; 3]> = match mode {
                Mode::Triangles => index.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
                Mode::TriangleStrip => (0..n.saturating_sub(2))
                    .map(|i| {
                        if i % 2 == 0 {
                            [index[i], index[i + 1], index[i + 2]]
                        } else {
                            [index[i], index[i + 2], index[i + 1]]
                        }
                    })
                    .collect(),
                _ => (1..n.saturating_sub(1)).map(|i| [index[i], index[i + 1], index[0]]).collect(),
            };
            for mut c in corners {
                if place.mirrors() {
                    c.swap(1, 2);
                }
                triangles.push(c.map(|v| ids[v as usize]));
                if let Some(nid) = &normal_ids {
                    normal_corners.push(c.map(|v| nid[v as usize]));
                }
                if let Some(uid) = &uv_ids {
                    uv_corners.push(c.map(|v| uid[v as usize]));
                }
            }
        }
    }
    if triangles.is_empty() && skipped > 0 {
        return Err(err(format!(
            "the scene has only points or lines ({skipped} primitives): meshrig rigs surfaces"
        )));
    }
    let n_tris = triangles.len() as u64;
    let mesh = SourceMesh {
        name: String::new(),
        format: String::new(),
        positions,
        normals: if all_normals { normals.values } else { Vec::new() },
        uvs: if all_uvs { uvs.values } else { Vec::new() },
        triangles,
        normal_corners: if all_normals { normal_corners } else { Vec::new() },
        uv_corners: if all_uvs { uv_corners } else { Vec::new() },
        polygons: PolygonCounts { triangles: n_tris, quads: 0, ngons: 0 },
        // glTF is y-up and in metres by definition.
        up_axis: Some(1),
        meters_per_unit: Some(1.0),
    };
    Ok((mesh, objects))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_decodes_with_and_without_padding() {
        assert_eq!(base64("TWFu").unwrap(), b"Man");
        assert_eq!(base64("TWE=").unwrap(), b"Ma");
        assert_eq!(base64("TQ==").unwrap(), b"M");
        assert_eq!(base64("TQ").unwrap(), b"M");
        assert!(base64("T").is_none());
        assert!(base64("TW!u").is_none());
    }

    #[test]
    fn percent_escapes_decode() {
        assert_eq!(percent_decode("my%20bob.bin").unwrap(), "my bob.bin");
        assert!(percent_decode("bad%2").is_none());
    }
}
