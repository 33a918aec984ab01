//! Stage 5 of meshrig, glTF flavour: a skinned glTF 2.0 model from a rig frame.
//!
//! The file follows the writer rules of `../shared/gltf/README.md`, each of which some
//! importer needs (the Khronos validator, three.js, Assimp, Blender 3.4 and 5.0):
//!
//! - one mesh primitive of the user's triangles, a vertex per distinct (position, normal,
//!   UV) corner, so vertices are split only where the source has a seam; POSITION with
//!   its min/max, unit NORMALs (the source's, or area-weighted ones where it has none),
//!   TEXCOORD_0 with v flipped (glTF's origin is the image's top left);
//! - JOINTS_0 (unsigned byte, or short above 256 joints) and float WEIGHTS_0: the four
//!   strongest influences of the vertex's welded position, normalised in f64 and written
//!   so that their f32 sum is 1; empty slots are joint 0 with weight 0;
//! - the joints as a node tree under a plain `Armature` node, each joint's translation and
//!   rotation its bind frame relative to its parent's (the frames of `collada-write`:
//!   local +y along the bone, mirrored on symmetric skeletons), so the default pose is the
//!   bind pose; one float MAT4 inverse bind matrix per joint; the skinned mesh node at the
//!   scene root with an identity transform;
//! - glTF is y-up and in metres: a mesh said to be z- or x-up is turned (a proper rotation,
//!   `--up-axis`) and scaled by `--unit-meter`, so it stands up in every importer;
//! - names kept as they are (glTF allows any string) but for control characters, and made
//!   unique with `_2`, `_3`, ...;
//! - deterministic bytes: the same rig and options give the same file.

use std::collections::{BTreeMap, HashSet};

use gltf_json as json;
use json::validation::{Checked::Valid, USize64};
use rig_geom::{mat4_rigid_inverse, quaternion_of, FastMap, Mat4, Real, UpAxis, Vec3};
use rig_ir::Rig;

/// Influences per vertex that every importer skins (JOINTS_0/WEIGHTS_0 only).
pub const MAX_INFLUENCES: usize = 4;

/// Options of `gltf-write`; see `gltf-write --help`.
#[derive(Debug, Clone)]
pub struct Options {
    /// Add a one-second demo clip: every inner joint bending, or (for a named biped) a walk.
    pub demo: Option<rig_geom::clip::Demo>,
    /// Bend of the demo clip at its end, degrees.
    pub demo_degrees: Real,
    /// The up axis of the rig's coordinates; the file is turned to glTF's +y.
    pub up_axis: UpAxis,
    /// Metres per unit of the rig's coordinates; the file is in metres.
    pub unit_meter: Real,
}

impl Default for Options {
    fn default() -> Options {
        Options { demo: None, demo_degrees: 30.0, up_axis: UpAxis::Y, unit_meter: 1.0 }
    }
}

impl Options {
    /// The defaults for a rig: the up axis and unit its mesh file declared (glTF,
    /// COLLADA, FBX) or, where it declared no up axis, the one `skeletonize` found the
    /// named body standing along (a z-up OBJ horse).
    pub fn for_rig(rig: &Rig) -> Options {
        let up_axis = rig.up_axis().and_then(UpAxis::from_index).unwrap_or(UpAxis::Y);
        Options { up_axis, ..Options::for_mesh(&rig.skeleton.contracted.graph.source) }
    }

    /// The defaults, with the up axis and unit the mesh file declared (glTF, COLLADA).
    pub fn for_mesh(src: &rig_ir::SourceMesh) -> Options {
        Options {
            up_axis: src.up_axis.and_then(UpAxis::from_index).unwrap_or(UpAxis::Y),
            unit_meter: src.meters_per_unit.unwrap_or(1.0),
            ..Default::default()
        }
    }
}

/// Why a file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{0} is not finite; refusing to write NaN or infinity")]
    NonFinite(String),
    #[error("option {0}")]
    BadOption(String),
    #[error("{0}")]
    TooLarge(String),
    #[error("cannot encode the glTF JSON: {0}")]
    Json(#[from] json::Error),
}

/// What was written, for the log line and the tests.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Summary {
    /// Source positions, and glTF vertices after splitting at seams.
    pub positions: usize,
    pub vertices: usize,
    pub triangles: usize,
    pub joints: usize,
    /// Vertices whose weights were cut to the four strongest (then renormalised).
    pub truncated_vertices: usize,
    /// Whether the normals were computed (the source had none).
    pub computed_normals: bool,
    /// Joints whose name had to change (original, written).
    pub renamed: Vec<(String, String)>,
    /// Joints the demo clip animates.
    pub animated_joints: usize,
}

/// A built glTF model: its JSON and its binary buffer.
#[derive(Debug)]
pub struct Document {
    root: json::Root,
    bin: Vec<u8>,
    pub summary: Summary,
}

impl Document {
    /// The binary buffer (the BIN chunk of a `.glb`, or the `.bin` beside a `.gltf`).
    pub fn bin(&self) -> &[u8] {
        &self.bin
    }

    /// The whole `.glb` file.
    pub fn glb(&self) -> Result<Vec<u8>, Error> {
        let mut root = self.root.clone();
        root.buffers[0].uri = None;
        let mut text = json::serialize::to_vec(&root)?;
        while text.len() % 4 != 0 {
            text.push(b' ');
        }
        let total = 12 + 8 + text.len() + 8 + self.bin.len();
        let total = u32::try_from(total).map_err(|_| {
            Error::TooLarge(format!(
                "the model needs {total} bytes, more than a .glb can hold (4 GiB): write a .gltf"
            ))
        })?;
        let mut out = Vec::with_capacity(total as usize);
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&total.to_le_bytes());
        out.extend_from_slice(&(text.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&text);
        out.extend_from_slice(&(self.bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&self.bin);
        Ok(out)
    }

    /// The `.gltf` JSON (indented), its buffer at `bin_uri` (a relative URI reference, see
    /// [`uri_of_file_name`]).
    pub fn gltf(&self, bin_uri: &str) -> Result<Vec<u8>, Error> {
        let mut root = self.root.clone();
        root.buffers[0].uri = Some(bin_uri.to_string());
        let mut text = json::serialize::to_vec_pretty(&root)?;
        text.push(b'\n');
        Ok(text)
    }
}

/// A file name as a relative URI reference: every byte outside RFC 3986's unreserved
/// set percent-encoded (so spaces, `#` and `%` in a name survive).
pub fn uri_of_file_name(name: &str) -> String {
    let mut s = String::with_capacity(name.len());
    for b in name.bytes() {
        if b.is_ascii_alphanumeric() || matches!(b, b'-' | b'.' | b'_' | b'~') {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    s
}

/// A name glTF importers take: control characters become `_`, an empty name `fallback`.
fn clean_name(raw: &str, fallback: &str) -> String {
    let s: String = raw.chars().map(|c| if c.is_control() { '_' } else { c }).collect();
    if s.trim().is_empty() {
        fallback.to_string()
    } else {
        s
    }
}

/// Unique names: cleaned, then suffixed `_2`, `_3`, ... until unused.
#[derive(Debug, Default)]
struct Names(HashSet<String>);

impl Names {
    fn take(&mut self, raw: &str, fallback: &str) -> String {
        let base = clean_name(raw, fallback);
        let mut name = base.clone();
        let mut k = 2;
        while !self.0.insert(name.clone()) {
            name = format!("{base}_{k}");
            k += 1;
        }
        name
    }
}

/// The binary buffer being filled, and the views and accessors into it.
struct Buffer<'a> {
    root: &'a mut json::Root,
    data: Vec<u8>,
}

impl Buffer<'_> {
    /// A buffer view of `bytes` (4-byte aligned).
    fn view(
        &mut self,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::buffer::View> {
        while self.data.len() % 4 != 0 {
            self.data.push(0);
        }
        let offset = self.data.len();
        self.data.extend_from_slice(bytes);
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64(bytes.len() as u64),
            byte_offset: Some(USize64(offset as u64)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: Default::default(),
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn accessor(
        &mut self,
        view: json::Index<json::buffer::View>,
        byte_offset: usize,
        count: usize,
        component: json::accessor::ComponentType,
        type_: json::accessor::Type,
        bounds: Option<(Vec<f32>, Vec<f32>)>,
    ) -> json::Index<json::Accessor> {
        let value = |v: Vec<f32>| json::Value::from(v);
        let (min, max) = match bounds {
            Some((lo, hi)) => (Some(value(lo)), Some(value(hi))),
            None => (None, None),
        };
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: (byte_offset > 0).then_some(USize64(byte_offset as u64)),
            count: USize64(count as u64),
            component_type: Valid(json::accessor::GenericComponentType(component)),
            type_: Valid(type_),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
            extensions: None,
            extras: Default::default(),
        })
    }
}

fn f32_bytes<const N: usize>(values: &[[f32; N]]) -> Vec<u8> {
    values.iter().flatten().flat_map(|x| x.to_le_bytes()).collect()
}

/// Per-component min and max of `values`.
fn bounds<const N: usize>(values: &[[f32; N]]) -> (Vec<f32>, Vec<f32>) {
    let mut lo = vec![f32::INFINITY; N];
    let mut hi = vec![f32::NEG_INFINITY; N];
    for v in values {
        for k in 0..N {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    (lo, hi)
}

fn apply3(r: &[[Real; 3]; 3], v: Vec3) -> Vec3 {
    std::array::from_fn(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
}

fn finite(what: &str, i: usize, v: &[Real]) -> Result<(), Error> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::NonFinite(format!("{what} {i}")))
    }
}

/// Up to [`MAX_INFLUENCES`] (joint, weight) pairs, strongest first, whose f32 weights sum
/// to 1 (the strongest takes the rounding); `true` when influences were cut.
fn vertex_weights(inf: &[rig_ir::Influence]) -> ([u16; 4], [f32; 4], bool) {
    let kept = &inf[..inf.len().min(MAX_INFLUENCES)];
    let total: Real = kept.iter().map(|x| x.weight).sum();
    let mut joints = [0u16; 4];
    let mut weights = [0f32; 4];
    for (k, x) in kept.iter().enumerate() {
        joints[k] = x.joint as u16;
        weights[k] = (x.weight / total) as f32;
    }
    let rest: Real = weights[1..].iter().map(|&w| Real::from(w)).sum();
    weights[0] = (1.0 - rest) as f32;
    (joints, weights, inf.len() > MAX_INFLUENCES)
}

/// Builds the glTF model of `rig`.
pub fn build(rig: &Rig, options: &Options) -> Result<Document, Error> {
    let unit = options.unit_meter;
    if !(unit.is_finite() && unit > 0.0) {
        return Err(Error::BadOption(format!("--unit-meter {unit}: must be a positive number")));
    }
    if !options.demo_degrees.is_finite() {
        return Err(Error::BadOption("--demo-degrees must be finite".into()));
    }
    let skeleton = &rig.skeleton;
    let graph = &skeleton.contracted.graph;
    let src = &graph.source;
    let joints = &skeleton.joints;
    if joints.len() > usize::from(u16::MAX) + 1 {
        return Err(Error::TooLarge(format!(
            "{} joints: glTF joint indices are at most 16 bits",
            joints.len()
        )));
    }
    let turn = options.up_axis.to_y_up();
    let to_file = |p: Vec3| rig_geom::scale(apply3(&turn, p), unit);

    // Vertices: one per distinct (position, normal, uv) corner, in order of first use.
    let has_normals = !src.normal_corners.is_empty() && !src.normals.is_empty();
    let has_uvs = !src.uv_corners.is_empty() && !src.uvs.is_empty();
    const NONE: u32 = u32::MAX;
    let mut corner_of: FastMap<(u32, u32, u32), u32> = FastMap::default();
    let mut corners: Vec<(u32, u32, u32)> = Vec::new();
    let mut indices: Vec<u32> = Vec::with_capacity(3 * src.triangles.len());
    for (f, t) in src.triangles.iter().enumerate() {
        for c in 0..3 {
            let key = (
                t[c],
                if has_normals { src.normal_corners[f][c] } else { NONE },
                if has_uvs { src.uv_corners[f][c] } else { NONE },
            );
            let next = corners.len() as u32;
            let v = *corner_of.entry(key).or_insert(next);
            if v == next {
                corners.push(key);
            }
            indices.push(v);
        }
    }
    drop(corner_of);
    if corners.len() > u32::MAX as usize {
        return Err(Error::TooLarge(format!("{} vertices", corners.len())));
    }

    let computed = (!has_normals).then(|| rig_geom::vertex_normals(&src.positions, &src.triangles));
    let mut positions = Vec::with_capacity(corners.len());
    let mut normals = Vec::with_capacity(corners.len());
    let mut uvs = Vec::with_capacity(if has_uvs { corners.len() } else { 0 });
    let mut joint_ids = Vec::with_capacity(corners.len());
    let mut weights = Vec::with_capacity(corners.len());
    let mut truncated = 0;
    let mut fallback_normals: Option<Vec<Vec3>> = None;
    for &(p, n, uv) in &corners {
        let pos = src.positions[p as usize];
        finite("position", p as usize, &pos)?;
        positions.push(to_file(pos).map(|x| x as f32));
        let mut normal = match &computed {
            Some(c) => c[p as usize],
            None => {
                let v = src.normals[n as usize];
                finite("normal", n as usize, &v)?;
                v
            }
        };
        if !(rig_geom::norm(normal) > 1e-12) {
            // A zero normal in the file (or a vertex of zero-area triangles only): the
            // area-weighted one, else up.
            let f = fallback_normals
                .get_or_insert_with(|| rig_geom::vertex_normals(&src.positions, &src.triangles));
            normal = f[p as usize];
            if !(rig_geom::norm(normal) > 1e-12) {
                normal = options.up_axis.vector();
            }
        }
        let normal = apply3(&turn, normal);
        let l = rig_geom::norm(normal);
        normals.push(normal.map(|x| (x / l) as f32));
        if has_uvs {
            let t = src.uvs[uv as usize];
            finite("uv", uv as usize, &t)?;
            uvs.push([t[0] as f32, (1.0 - t[1]) as f32]);
        }
        let welded = graph.welded.vertex_of_source[p as usize] as usize;
        let inf = rig.influences_of(welded);
        if let Some(bad) = inf.iter().find(|x| !(x.weight.is_finite() && x.weight > 0.0)) {
            return Err(Error::NonFinite(format!("weight {} of position {p}", bad.weight)));
        }
        let (j, w, cut) = vertex_weights(inf);
        truncated += usize::from(cut);
        joint_ids.push(j);
        weights.push(w);
    }

    // Joint frames in the file's coordinates, and each relative to its parent's.
    let up = options.up_axis.vector();
    let joint_pos: Vec<Vec3> = joints.iter().map(|j| j.position).collect();
    for (k, p) in joint_pos.iter().enumerate() {
        finite("joint position", k, p)?;
    }
    let parents: Vec<Option<u32>> = joints.iter().map(|j| j.parent).collect();
    let lateral = skeleton.report.lateral(up);
    // In the user's coordinates (the demo clip is keyed there), then turned to the file's.
    let world_user = rig_geom::bind_frames(&joint_pos, &parents, up, lateral);
    let world: Vec<Mat4> = world_user
        .iter()
        .map(|m| {
            let r = [
                [m[0][0], m[0][1], m[0][2]],
                [m[1][0], m[1][1], m[1][2]],
                [m[2][0], m[2][1], m[2][2]],
            ];
            let cols: [Vec3; 3] =
                std::array::from_fn(|c| apply3(&turn, [r[0][c], r[1][c], r[2][c]]));
            let t = to_file([m[0][3], m[1][3], m[2][3]]);
            let mut out = rig_geom::MAT4_IDENTITY;
            for i in 0..3 {
                for c in 0..3 {
                    out[i][c] = cols[c][i];
                }
                out[i][3] = t[i];
            }
            out
        })
        .collect();
    let local = rig_geom::local_frames(&world, &parents);
    let rotation = |m: &Mat4| {
        quaternion_of(&[
            [m[0][0], m[0][1], m[0][2]],
            [m[1][0], m[1][1], m[1][2]],
            [m[2][0], m[2][1], m[2][2]],
        ])
    };
    let children = rig_ir::children_of(joints);

    // Names: joints first (what artists see), then the armature and the mesh.
    let mut names = Names::default();
    let mut renamed = Vec::new();
    let joint_names: Vec<String> = joints
        .iter()
        .enumerate()
        .map(|(k, j)| {
            let n = names.take(&j.name, &format!("joint_{k}"));
            if n != j.name {
                renamed.push((j.name.clone(), n.clone()));
            }
            n
        })
        .collect();
    let armature_name = names.take("Armature", "Armature");
    let mesh_name = names.take(&src.name, "mesh");

    let mut root = json::Root {
        asset: json::Asset {
            generator: Some(format!("meshrig gltf-write {}", env!("CARGO_PKG_VERSION"))),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut buf = Buffer { root: &mut root, data: Vec::new() };
    use json::accessor::{ComponentType as C, Type as T};
    use json::buffer::Target;

    let mut attributes = BTreeMap::new();
    let n_vertices = positions.len();
    let v = buf.view(&f32_bytes(&positions), Some(Target::ArrayBuffer));
    let a = buf.accessor(v, 0, n_vertices, C::F32, T::Vec3, Some(bounds(&positions)));
    attributes.insert(Valid(json::mesh::Semantic::Positions), a);
    let v = buf.view(&f32_bytes(&normals), Some(Target::ArrayBuffer));
    let a = buf.accessor(v, 0, n_vertices, C::F32, T::Vec3, None);
    attributes.insert(Valid(json::mesh::Semantic::Normals), a);
    if has_uvs {
        let v = buf.view(&f32_bytes(&uvs), Some(Target::ArrayBuffer));
        let a = buf.accessor(v, 0, n_vertices, C::F32, T::Vec2, None);
        attributes.insert(Valid(json::mesh::Semantic::TexCoords(0)), a);
    }
    let (joint_bytes, joint_type): (Vec<u8>, _) = if joints.len() <= 256 {
        (joint_ids.iter().flatten().map(|&j| j as u8).collect(), C::U8)
    } else {
        (joint_ids.iter().flatten().flat_map(|j| j.to_le_bytes()).collect(), C::U16)
    };
    let v = buf.view(&joint_bytes, Some(Target::ArrayBuffer));
    let a = buf.accessor(v, 0, n_vertices, joint_type, T::Vec4, None);
    attributes.insert(Valid(json::mesh::Semantic::Joints(0)), a);
    let v = buf.view(&f32_bytes(&weights), Some(Target::ArrayBuffer));
    let a = buf.accessor(v, 0, n_vertices, C::F32, T::Vec4, None);
    attributes.insert(Valid(json::mesh::Semantic::Weights(0)), a);
    drop((positions, normals, uvs, joint_ids, weights, joint_bytes));
    let (index_bytes, index_type): (Vec<u8>, _) = if n_vertices <= usize::from(u16::MAX) {
        (indices.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(), C::U16)
    } else {
        (indices.iter().flat_map(|i| i.to_le_bytes()).collect(), C::U32)
    };
    let v = buf.view(&index_bytes, Some(Target::ElementArrayBuffer));
    let index_accessor = buf.accessor(v, 0, indices.len(), index_type, T::Scalar, None);
    drop((index_bytes, indices));

    // Inverse bind matrices, column-major.
    let ibm: Vec<[f32; 16]> = world
        .iter()
        .map(|m| {
            let inv = mat4_rigid_inverse(m);
            std::array::from_fn(|i| inv[i % 4][i / 4] as f32)
        })
        .collect();
    let v = buf.view(&f32_bytes(&ibm), None);
    let ibm_accessor = buf.accessor(v, 0, joints.len(), C::F32, T::Mat4, None);

    // The demo clip: rotation keys of the animated joints.
    let clip = match options.demo {
        None => None,
        Some(demo) => {
            let names: Vec<&str> = joints.iter().map(|j| j.name.as_str()).collect();
            Some(
                rig_geom::clip::demo_clip(
                    demo,
                    &names,
                    &world_user,
                    &parents,
                    up,
                    skeleton.report.facing(up),
                    options.demo_degrees,
                )
                .map_err(|e| Error::BadOption(format!("--demo-animation: {e}")))?,
            )
        }
    };
    let mut animation = None;
    let animated = clip.as_ref().map_or(0, |c| c.tracks.len());
    if let Some(clip) = clip.filter(|c| !c.tracks.is_empty()) {
        let count = clip.times.len();
        let times: Vec<[f32; 1]> = clip.times.iter().map(|&t| [t as f32]).collect();
        let v = buf.view(&f32_bytes(&times), None);
        let input = buf.accessor(v, 0, count, C::F32, T::Scalar, Some(bounds(&times)));
        // Keys are local transforms in the user's axes; a local rotation is the same after
        // the turn to +y (Rp⁻¹ Rk = (T Rp)⁻¹ (T Rk)), and translations stay the bind's.
        let keys: Vec<[f32; 4]> = clip
            .tracks
            .iter()
            .flat_map(|(_, keys)| keys.iter().map(|m| rotation(m).map(|x| x as f32)))
            .collect();
        let v = buf.view(&f32_bytes(&keys), None);
        let mut samplers = Vec::new();
        let mut channels = Vec::new();
        for (i, &(k, _)) in clip.tracks.iter().enumerate() {
            let output = buf.accessor(v, 16 * count * i, count, C::F32, T::Vec4, None);
            let sampler = json::Index::push(
                &mut samplers,
                json::animation::Sampler {
                    input,
                    interpolation: Valid(json::animation::Interpolation::Linear),
                    output,
                    extensions: None,
                    extras: Default::default(),
                },
            );
            channels.push(json::animation::Channel {
                sampler,
                target: json::animation::Target {
                    node: json::Index::new(1 + k as u32),
                    path: Valid(json::animation::Property::Rotation),
                    extensions: None,
                    extras: Default::default(),
                },
                extensions: None,
                extras: Default::default(),
            });
        }
        animation = Some(json::Animation {
            name: Some(clip.name.to_string()),
            channels,
            samplers,
            extensions: None,
            extras: Default::default(),
        });
    }
    let mut data = std::mem::take(&mut buf.data);
    while data.len() % 4 != 0 {
        data.push(0);
    }
    drop(buf);
    root.buffers.push(json::Buffer {
        byte_length: USize64(data.len() as u64),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    if let Some(a) = animation {
        root.animations.push(a);
    }

    // Material, mesh, nodes (0 the armature, 1.. the joints, then the mesh), skin, scene.
    let material = root.push(json::Material {
        name: Some("Material".to_string()),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor([0.8, 0.8, 0.8, 1.0]),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(0.5),
            ..Default::default()
        },
        ..Default::default()
    });
    let mesh = root.push(json::Mesh {
        name: Some(mesh_name.clone()),
        primitives: vec![json::mesh::Primitive {
            attributes,
            indices: Some(index_accessor),
            material: Some(material),
            mode: Valid(json::mesh::Mode::Triangles),
            targets: None,
            extensions: None,
            extras: Default::default(),
        }],
        weights: None,
        extensions: None,
        extras: Default::default(),
    });
    let roots: Vec<usize> = (0..joints.len()).filter(|&k| joints[k].parent.is_none()).collect();
    let joint_node = |k: usize| json::Index::<json::Node>::new(1 + k as u32);
    let armature = root.push(json::Node {
        name: Some(armature_name),
        children: Some(roots.iter().map(|&k| joint_node(k)).collect()),
        ..Default::default()
    });
    for (k, j) in joints.iter().enumerate() {
        let _ = j;
        let m = &local[k];
        let q = rotation(m).map(|x| x as f32);
        root.push(json::Node {
            name: Some(joint_names[k].clone()),
            translation: Some([m[0][3] as f32, m[1][3] as f32, m[2][3] as f32]),
            rotation: (q != [0.0, 0.0, 0.0, 1.0]).then_some(json::scene::UnitQuaternion(q)),
            children: (!children[k].is_empty())
                .then(|| children[k].iter().map(|&c| joint_node(c)).collect()),
            ..Default::default()
        });
    }
    let skin = root.push(json::Skin {
        name: Some(format!("{mesh_name}-skin")),
        inverse_bind_matrices: Some(ibm_accessor),
        joints: (0..joints.len()).map(joint_node).collect(),
        skeleton: (roots.len() == 1).then(|| joint_node(roots[0])),
        extensions: None,
        extras: Default::default(),
    });
    let mesh_node = root.push(json::Node {
        name: Some(mesh_name),
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });
    let scene = root.push(json::Scene {
        name: Some("Scene".to_string()),
        nodes: vec![armature, mesh_node],
        extensions: None,
        extras: Default::default(),
    });
    root.scene = Some(scene);

    let summary = Summary {
        positions: src.positions.len(),
        vertices: n_vertices,
        triangles: src.triangles.len(),
        joints: joints.len(),
        truncated_vertices: truncated,
        computed_normals: !has_normals,
        renamed,
        animated_joints: animated,
    };
    Ok(Document { root, bin: data, summary })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_keep_what_gltf_allows_and_stay_unique() {
        let mut n = Names::default();
        assert_eq!(n.take("mixamorig:Hips", "j"), "mixamorig:Hips");
        assert_eq!(n.take("upper_arm.L", "j"), "upper_arm.L");
        assert_eq!(n.take("bad\nname", "j"), "bad_name");
        assert_eq!(n.take("", "joint_3"), "joint_3");
        assert_eq!(n.take("root", "j"), "root");
        assert_eq!(n.take("root", "j"), "root_2");
    }

    #[test]
    fn file_names_become_uri_references() {
        assert_eq!(uri_of_file_name("cat lowres#1.bin"), "cat%20lowres%231.bin");
        assert_eq!(uri_of_file_name("koala_100k.bin"), "koala_100k.bin");
        assert_eq!(uri_of_file_name("é.bin"), "%C3%A9.bin");
    }

    #[test]
    fn weights_keep_the_four_strongest_and_sum_to_one_in_f32() {
        let inf: Vec<rig_ir::Influence> = [0.3, 0.25, 0.2, 0.15, 0.1]
            .iter()
            .enumerate()
            .map(|(k, &w)| rig_ir::Influence { joint: 7 - k as u32, weight: w })
            .collect();
        let (j, w, cut) = vertex_weights(&inf);
        assert!(cut);
        assert_eq!(j, [7, 6, 5, 4]);
        let sum: f64 = w.iter().map(|&x| f64::from(x)).sum();
        assert!((sum - 1.0).abs() < 1e-7, "{sum}");
        assert!((f64::from(w[3]) - 0.15 / 0.9).abs() < 1e-7);
        let (j, w, cut) = vertex_weights(&inf[..1]);
        assert!(!cut);
        assert_eq!((j, w), ([7, 0, 0, 0], [1.0, 0.0, 0.0, 0.0]));
    }
}
