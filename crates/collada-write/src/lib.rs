//! Stage 5 of meshrig: a skinned COLLADA document from a rig frame.
//!
//! The document follows the writer rules of `../shared/collada/README.md`, each found by
//! loading files in real importers (Assimp, three.js, Blender, OpenCOLLADA, pycollada,
//! OpenSceneGraph): elements in XSD order, the user's original geometry (positions,
//! normals and UVs as separate indexed inputs, so seams stay seams), an identity bind
//! shape matrix, joints as `type="JOINT"` nodes with id = sid = name under a plain
//! armature node, a `Name_array` of joint sids, row-major inverse bind matrices, the scene
//! pose equal to the bind pose, and `vertex_weights` per source position.
//!
//! Each joint's bind frame ([`bind_frames`]) has its local +y along its bone, with a roll
//! from the up axis (mirror-symmetric on a symmetric skeleton): a joint's `<matrix>` is
//! that frame relative to its parent's, and its inverse bind matrix the frame's inverse.
//! The demo animation bends each joint about its own +x.

use std::io::Write;

use rig_geom::{cross, mat4_rigid_inverse, norm, scale, Mat4, Real, Vec3, MAT4_IDENTITY};
use rig_ir::Rig;
use xml::writer::{EmitterConfig, EventWriter, XmlEvent};

/// Which COLLADA version to write; the bodies are identical.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Version {
    V1_5_0,
    V1_4_1,
}

impl Version {
    pub fn namespace(self) -> &'static str {
        match self {
            Version::V1_5_0 => "http://www.collada.org/2008/03/COLLADASchema",
            Version::V1_4_1 => "http://www.collada.org/2005/11/COLLADASchema",
        }
    }

    pub fn attribute(self) -> &'static str {
        match self {
            Version::V1_5_0 => "1.5.0",
            Version::V1_4_1 => "1.4.1",
        }
    }
}

pub use rig_geom::UpAxis;

/// The `<up_axis>` value of an axis.
pub fn up_axis_name(up: UpAxis) -> &'static str {
    match up {
        UpAxis::X => "X_UP",
        UpAxis::Y => "Y_UP",
        UpAxis::Z => "Z_UP",
    }
}

/// For every joint, its bone's tail relative to its head (armature space) and its roll
/// (radians), as Blender's COLLADA profile gives them: the tail at the child its frame's +y
/// points to, or, for a leaf, half its parent's bone on along +y; the roll turns Blender's
/// default orientation of the bone (the shortest rotation from +y) onto the frame's +x.
fn bone_tips(positions: &[Vec3], children: &[Vec<usize>], world: &[Mat4]) -> Vec<(Vec3, Real)> {
    let axis = |k: usize, c: usize| [world[k][0][c], world[k][1][c], world[k][2][c]];
    let mut length = vec![0.0; positions.len()];
    let mut out = Vec::with_capacity(positions.len());
    for k in 0..positions.len() {
        let y = axis(k, 1);
        let along = children[k]
            .iter()
            .map(|&c| rig_geom::sub(positions[c], positions[k]))
            .filter(|d| norm(*d) > 0.0)
            .max_by(|a, b| {
                (rig_geom::dot(*a, y) / norm(*a)).total_cmp(&(rig_geom::dot(*b, y) / norm(*b)))
            });
        // Parents come first, so a leaf's parent length is known.
        let parent_len =
            (0..k).rev().find(|&p| children[p].contains(&k)).map_or(0.0, |p| length[p]);
        length[k] = match along {
            Some(d) => norm(d),
            None if parent_len > 0.0 => 0.5 * parent_len,
            None => 1.0,
        };
        let tip = scale(y, length[k]);
        // Blender's default x for a bone along y: the shortest rotation from +y applied to
        // +x (a half turn about z for a bone along −y).
        let default_x = if y[1] > -1.0 + 1e-9 {
            let (vx, vz) = (y[0], y[2]);
            let k = 1.0 / (1.0 + y[1]);
            [1.0 - vx * vx * k, -vx, -vx * vz * k]
        } else {
            [-1.0, 0.0, 0.0]
        };
        let x = axis(k, 0);
        let roll = rig_geom::dot(cross(default_x, x), y).atan2(rig_geom::dot(default_x, x));
        out.push((tip, roll));
    }
    out
}

/// Every joint's bind frame in the user's coordinates ([`rig_geom::bind_frames`], the
/// forward direction the named body faces, or from the skeleton's mirror plane where it
/// was made symmetric: [`rig_ir::SkeletonReport::lateral`]).
pub fn bind_frames(rig: &Rig, up: Vec3) -> Vec<Mat4> {
    let s = &rig.skeleton;
    let positions: Vec<Vec3> = s.joints.iter().map(|j| j.position).collect();
    let parents: Vec<Option<u32>> = s.joints.iter().map(|j| j.parent).collect();
    rig_geom::bind_frames(&positions, &parents, up, s.report.lateral(up))
}

/// Options of `collada-write`; see `collada-write --help`.
#[derive(Debug, Clone)]
pub struct Options {
    pub version: Version,
    /// Add a one-second demo clip: every inner joint bending, or (for a named biped) a walk.
    pub demo: Option<rig_geom::clip::Demo>,
    /// Bend of the demo clip at its end, degrees.
    pub demo_degrees: Real,
    /// `xs:dateTime` for `<created>` and `<modified>`.
    pub created: String,
    pub unit_name: String,
    /// Metres per unit of the user's coordinates.
    pub unit_meter: Real,
    pub up_axis: UpAxis,
    /// Where the writer reports how far it is (sections of the document written), for a
    /// caller watching from another thread.
    pub progress: Option<std::sync::Arc<rig_ir::Progress>>,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            version: Version::V1_5_0,
            demo: None,
            demo_degrees: 30.0,
            created: DEFAULT_CREATED.to_string(),
            unit_name: "meter".to_string(),
            unit_meter: 1.0,
            up_axis: UpAxis::Y,
            progress: None,
        }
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
        let unit_meter = src.meters_per_unit.unwrap_or(1.0);
        Options {
            up_axis: src.up_axis.and_then(UpAxis::from_index).unwrap_or(UpAxis::Y),
            unit_meter,
            unit_name: unit_name_for(unit_meter).to_string(),
            ..Default::default()
        }
    }
}

/// The `<unit name>` of a unit of `meters`: meter, centimeter, millimeter, inch, foot,
/// else unit.
pub fn unit_name_for(meters: Real) -> &'static str {
    let names = [
        (1.0, "meter"),
        (0.01, "centimeter"),
        (0.001, "millimeter"),
        (0.0254, "inch"),
        (0.3048, "foot"),
    ];
    names.iter().find(|(m, _)| (meters / m - 1.0).abs() < 1e-9).map_or("unit", |(_, n)| n)
}

/// Timestamp written unless one is asked for, so the same input gives the same bytes.
pub const DEFAULT_CREATED: &str = "1970-01-01T00:00:00Z";

/// Why a document could not be written.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{0} is not finite; refusing to write NaN or infinity")]
    NonFinite(String),
    #[error("option {0}")]
    BadOption(String),
    #[error("{0}")]
    Xml(#[from] xml::writer::Error),
}

/// `[A-Za-z_][A-Za-z0-9_.-]*` (an NCName that every importer accepts).
pub fn sanitize(raw: &str) -> String {
    let mut s: String = raw
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '-') { c } else { '_' })
        .collect();
    if !s.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_') {
        s.insert(0, '_');
    }
    s
}

/// A joint's `name` attribute: its name as given (`mixamorig:Hips`, `upper_arm.L`) —
/// importers show it as the bone's name — with white space collapsed (an `xs:token`) and
/// control characters replaced by `_`; `id` when nothing is left. Its `id` and `sid` are
/// [`sanitize`]d.
pub fn display_name(raw: &str, id: &str) -> String {
    let spaced = raw.split_whitespace().collect::<Vec<_>>().join(" ");
    let token: String = spaced.chars().map(|c| if c.is_control() { '_' } else { c }).collect();
    if token.is_empty() {
        id.to_string()
    } else {
        token
    }
}

/// Unique ids: sanitised, then suffixed `_2`, `_3`, ... until unused.
#[derive(Debug, Default)]
struct Ids(std::collections::HashSet<String>);

impl Ids {
    fn take(&mut self, raw: &str) -> String {
        let base = sanitize(raw);
        let mut id = base.clone();
        let mut k = 2;
        while !self.0.insert(id.clone()) {
            id = format!("{base}_{k}");
            k += 1;
        }
        id
    }
}

/// The shortest digits that read back as `x` (zmij), `.` as the decimal point, an
/// exponent (`1.5e-7`) only for very small or large magnitudes, no `.0` on whole numbers,
/// `-0` as `0`. (Rust's `Display` writes the same digits, never an exponent, in about
/// four times the time: a fifth of collada-write on koala_1600k.)
fn push_num(s: &mut String, x: Real) {
    let mut b = zmij::Buffer::new();
    let t = b.format(if x == 0.0 { 0.0 } else { x });
    s.push_str(t.strip_suffix(".0").unwrap_or(t));
}

fn push_int(s: &mut String, x: impl itoa::Integer) {
    s.push_str(itoa::Buffer::new().format(x));
}

/// The numbers separated by single spaces.
fn numbers(values: impl IntoIterator<Item = Real>) -> String {
    let mut s = String::new();
    for (i, x) in values.into_iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        push_num(&mut s, x);
    }
    s
}

/// The matrices' numbers, row-major, one after the other.
/// Row-major matrices; entries that are rounding noise against the matrix's largest (a
/// rotation's 1e-21 off an axis) are written as 0.
fn matrices(ms: impl IntoIterator<Item = Mat4>) -> String {
    numbers(ms.into_iter().flat_map(|m| {
        let big = m.iter().flatten().fold(1.0, |a: Real, x| a.max(x.abs()));
        m.into_iter().flatten().map(move |x| if x.abs() < 1e-15 * big { 0.0 } else { x })
    }))
}

fn finite(what: &str, values: &[Real]) -> Result<(), Error> {
    match values.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(Error::NonFinite(format!("{what} value {i}"))),
        None => Ok(()),
    }
}

struct Doc<W: Write> {
    w: EventWriter<W>,
}

impl<W: Write> Doc<W> {
    fn open(&mut self, name: &str, attrs: &[(&str, &str)]) -> Result<(), Error> {
        let mut e = XmlEvent::start_element(name);
        for &(k, v) in attrs {
            e = e.attr(k, v);
        }
        self.w.write(e)?;
        Ok(())
    }

    fn close(&mut self) -> Result<(), Error> {
        self.w.write(XmlEvent::end_element())?;
        Ok(())
    }

    fn leaf(&mut self, name: &str, attrs: &[(&str, &str)], text: &str) -> Result<(), Error> {
        self.open(name, attrs)?;
        if !text.is_empty() {
            self.w.write(XmlEvent::characters(text))?;
        }
        self.close()
    }

    /// An element whose text is numbers (digits, signs, points, exponents, spaces), written
    /// as it is: escaping it is a no-op that cost a tenth of koala_1600k's document.
    fn numeric_leaf(
        &mut self,
        name: &str,
        attrs: &[(&str, &str)],
        text: &str,
    ) -> Result<(), Error> {
        debug_assert!(text.bytes().all(|b| b.is_ascii_digit() || b" -+.eE".contains(&b)));
        self.open(name, attrs)?;
        if !text.is_empty() {
            // An empty text event closes the start tag; the text goes straight after it.
            self.w.write(XmlEvent::characters(""))?;
            self.w.inner_mut().write_all(text.as_bytes()).map_err(xml::writer::Error::Io)?;
        }
        self.close()
    }

    /// `<source>` with a float or Name array and its accessor.
    fn source(
        &mut self,
        id: &str,
        array: &str,
        count: usize,
        text: &str,
        stride: usize,
        params: &[(&str, &str)],
    ) -> Result<(), Error> {
        self.open("source", &[("id", id)])?;
        let array_id = format!("{id}-array");
        let attrs = [("id", array_id.as_str()), ("count", &count.to_string())];
        if array == "float_array" {
            self.numeric_leaf(array, &attrs, text)?;
        } else {
            self.leaf(array, &attrs, text)?;
        }
        self.open("technique_common", &[])?;
        let url = format!("#{array_id}");
        let acount = (count / stride.max(1)).to_string();
        let stride = stride.to_string();
        self.open("accessor", &[("source", &url), ("count", &acount), ("stride", &stride)])?;
        for &(name, ty) in params {
            self.leaf("param", &[("name", name), ("type", ty)], "")?;
        }
        self.close()?;
        self.close()?;
        self.close()
    }
}

/// Writes the COLLADA document of `rig` to `out`.
pub fn write_document(rig: &Rig, options: &Options, out: impl Write) -> Result<(), Error> {
    if !(options.unit_meter.is_finite() && options.unit_meter > 0.0) {
        return Err(Error::BadOption(format!(
            "--unit-meter {}: must be a positive number",
            options.unit_meter
        )));
    }
    if !options.demo_degrees.is_finite() {
        return Err(Error::BadOption("--demo-degrees must be finite".into()));
    }
    let skeleton = &rig.skeleton;
    let graph = &skeleton.contracted.graph;
    let src = &graph.source;
    let joints = &skeleton.joints;

    // Ids: joints first (their names are what artists see), then everything else.
    let mut ids = Ids::default();
    let joint_ids: Vec<String> = joints.iter().map(|j| ids.take(&j.name)).collect();
    let base = ids.take(if src.name.is_empty() { "mesh" } else { &src.name });
    let armature = ids.take("Armature");
    let scene = ids.take("Scene");
    let material = ids.take("Material");
    let effect = ids.take(&format!("{material}-effect"));
    let mesh_id = ids.take(&format!("{base}-mesh"));
    let skin_id = ids.take(&format!("{base}-skin"));
    let symbol = "material0";

    // Progress: the five big sections (positions and normals, triangles, joints, weights,
    // the scene), then done.
    let progress = options.progress.as_deref();
    if let Some(p) = progress {
        p.start(6);
    }
    let step = || {
        if let Some(p) = progress {
            p.add(1);
        }
    };
    let flat = |p: &[[Real; 3]]| -> Vec<Real> { p.iter().flatten().copied().collect() };
    let positions = flat(&src.positions);
    finite("position", &positions)?;
    let normals = flat(&src.normals);
    finite("normal", &normals)?;
    let uvs: Vec<Real> = src.uvs.iter().flatten().copied().collect();
    finite("uv", &uvs)?;
    let has_normals = !src.normal_corners.is_empty() && !src.normals.is_empty();
    let has_uvs = !src.uv_corners.is_empty() && !src.uvs.is_empty();
    let joint_pos: Vec<Vec3> = joints.iter().map(|j| j.position).collect();
    finite("joint position", &flat(&joint_pos))?;

    let mut w = Doc {
        w: EmitterConfig::new()
            .perform_indent(true)
            .write_document_declaration(true)
            .create_writer(out),
    };
    w.w.write(XmlEvent::StartDocument {
        version: xml::common::XmlVersion::Version10,
        encoding: Some("utf-8"),
        standalone: None,
    })?;
    w.w.write(
        XmlEvent::start_element("COLLADA")
            .default_ns(options.version.namespace())
            .attr("version", options.version.attribute()),
    )?;

    // asset
    w.open("asset", &[])?;
    w.open("contributor", &[])?;
    w.leaf("authoring_tool", &[], &format!("meshrig collada-write {}", env!("CARGO_PKG_VERSION")))?;
    w.leaf(
        "comments",
        &[],
        &format!(
            "rigged from {} ({}): {} joints, up to {} influences per vertex, {}",
            src.name,
            src.format,
            joints.len(),
            rig.params.max_influences,
            match rig.params.method {
                rig_ir::SkinMethod::Heat => "bone heat".to_string(),
                rig_ir::SkinMethod::Geodesic =>
                    format!("geodesic distance to {}", rig.params.distance_to.name()),
            }
        ),
    )?;
    w.close()?;
    w.leaf("created", &[], &options.created)?;
    w.leaf("modified", &[], &options.created)?;
    let mut meter = String::new();
    push_num(&mut meter, options.unit_meter);
    w.leaf("unit", &[("name", &sanitize(&options.unit_name)), ("meter", &meter)], "")?;
    w.leaf("up_axis", &[], up_axis_name(options.up_axis))?;
    w.close()?;

    // material
    w.open("library_effects", &[])?;
    w.open("effect", &[("id", &effect)])?;
    w.open("profile_COMMON", &[])?;
    w.open("technique", &[("sid", "common")])?;
    w.open("lambert", &[])?;
    w.open("diffuse", &[])?;
    w.leaf("color", &[("sid", "diffuse")], "0.8 0.8 0.8 1")?;
    w.close()?;
    w.open("index_of_refraction", &[])?;
    w.leaf("float", &[("sid", "ior")], "1.45")?;
    w.close()?;
    w.close()?;
    w.close()?;
    w.close()?;
    w.close()?;
    w.close()?;
    w.open("library_materials", &[])?;
    w.open("material", &[("id", &material), ("name", &material)])?;
    w.leaf("instance_effect", &[("url", &format!("#{effect}"))], "")?;
    w.close()?;
    w.close()?;

    // geometry
    step();
    w.open("library_geometries", &[])?;
    w.open("geometry", &[("id", &mesh_id), ("name", &base)])?;
    w.open("mesh", &[])?;
    let xyz = [("X", "float"), ("Y", "float"), ("Z", "float")];
    let pos_id = format!("{mesh_id}-positions");
    w.source(
        &pos_id,
        "float_array",
        positions.len(),
        &numbers(positions.iter().copied()),
        3,
        &xyz,
    )?;
    let nrm_id = format!("{mesh_id}-normals");
    if has_normals {
        w.source(
            &nrm_id,
            "float_array",
            normals.len(),
            &numbers(normals.iter().copied()),
            3,
            &xyz,
        )?;
    }
    let uv_id = format!("{mesh_id}-uvs");
    if has_uvs {
        let st = [("S", "float"), ("T", "float")];
        w.source(&uv_id, "float_array", uvs.len(), &numbers(uvs.iter().copied()), 2, &st)?;
    }
    let vtx_id = format!("{mesh_id}-vertices");
    w.open("vertices", &[("id", &vtx_id)])?;
    w.leaf("input", &[("semantic", "POSITION"), ("source", &format!("#{pos_id}"))], "")?;
    w.close()?;
    step();
    w.open("triangles", &[("material", symbol), ("count", &src.triangles.len().to_string())])?;
    let mut offset = 0;
    w.leaf(
        "input",
        &[("semantic", "VERTEX"), ("source", &format!("#{vtx_id}")), ("offset", "0")],
        "",
    )?;
    if has_normals {
        offset += 1;
        w.leaf(
            "input",
            &[
                ("semantic", "NORMAL"),
                ("source", &format!("#{nrm_id}")),
                ("offset", &offset.to_string()),
            ],
            "",
        )?;
    }
    if has_uvs {
        offset += 1;
        w.leaf(
            "input",
            &[
                ("semantic", "TEXCOORD"),
                ("source", &format!("#{uv_id}")),
                ("offset", &offset.to_string()),
                ("set", "0"),
            ],
            "",
        )?;
    }
    let mut p = String::with_capacity(src.triangles.len() * 3 * (offset + 1) * 7);
    for (f, t) in src.triangles.iter().enumerate() {
        for c in 0..3 {
            if f + c > 0 {
                p.push(' ');
            }
            push_int(&mut p, t[c]);
            if has_normals {
                p.push(' ');
                push_int(&mut p, src.normal_corners[f][c]);
            }
            if has_uvs {
                p.push(' ');
                push_int(&mut p, src.uv_corners[f][c]);
            }
        }
    }
    w.numeric_leaf("p", &[], &p)?;
    drop(p);
    w.close()?; // triangles
    w.close()?; // mesh
    w.close()?; // geometry
    w.close()?; // library_geometries

    // skin controller
    step();
    w.open("library_controllers", &[])?;
    w.open("controller", &[("id", &skin_id), ("name", &skin_id)])?;
    w.open("skin", &[("source", &format!("#{mesh_id}"))])?;
    let identity = matrices([MAT4_IDENTITY]);
    w.leaf("bind_shape_matrix", &[], &identity)?;
    let jn_id = format!("{skin_id}-joints");
    w.source(&jn_id, "Name_array", joints.len(), &joint_ids.join(" "), 1, &[("JOINT", "name")])?;
    let world = bind_frames(rig, options.up_axis.vector());
    let ibm = matrices(world.iter().map(mat4_rigid_inverse));
    let ibm_id = format!("{skin_id}-bind_poses");
    w.source(&ibm_id, "float_array", 16 * joints.len(), &ibm, 16, &[("TRANSFORM", "float4x4")])?;
    // One weight per (position, influence); weights are shared by welded duplicates.
    let of_source = &graph.welded.vertex_of_source;
    let mut weights = String::new();
    let mut vcount = String::new();
    let mut v = String::new();
    let mut wcount = 0usize;
    for (i, &welded) in of_source.iter().enumerate() {
        let inf = rig.influences_of(welded as usize);
        if i > 0 {
            vcount.push(' ');
        }
        push_int(&mut vcount, inf.len());
        for x in inf {
            if !(x.weight.is_finite() && x.weight > 0.0) {
                return Err(Error::NonFinite(format!("weight of position {i}")));
            }
            if wcount > 0 {
                weights.push(' ');
                v.push(' ');
            }
            push_num(&mut weights, x.weight);
            push_int(&mut v, x.joint);
            v.push(' ');
            push_int(&mut v, wcount);
            wcount += 1;
        }
    }
    let wt_id = format!("{skin_id}-weights");
    w.source(&wt_id, "float_array", wcount, &weights, 1, &[("WEIGHT", "float")])?;
    drop(weights);
    w.open("joints", &[])?;
    w.leaf("input", &[("semantic", "JOINT"), ("source", &format!("#{jn_id}"))], "")?;
    w.leaf("input", &[("semantic", "INV_BIND_MATRIX"), ("source", &format!("#{ibm_id}"))], "")?;
    w.close()?;
    step();
    w.open("vertex_weights", &[("count", &of_source.len().to_string())])?;
    w.leaf(
        "input",
        &[("semantic", "JOINT"), ("source", &format!("#{jn_id}")), ("offset", "0")],
        "",
    )?;
    w.leaf(
        "input",
        &[("semantic", "WEIGHT"), ("source", &format!("#{wt_id}")), ("offset", "1")],
        "",
    )?;
    w.numeric_leaf("vcount", &[], &vcount)?;
    w.numeric_leaf("v", &[], &v)?;
    w.close()?; // vertex_weights
    w.close()?; // skin
    w.close()?; // controller
    w.close()?; // library_controllers

    // local transforms: the frame relative to the parent's (the root: to the armature's)
    let parents: Vec<Option<u32>> = joints.iter().map(|j| j.parent).collect();
    let local = rig_geom::local_frames(&world, &parents);
    let children = rig_ir::children_of(joints);

    if let Some(demo) = options.demo {
        let names: Vec<&str> = joints.iter().map(|j| j.name.as_str()).collect();
        let up = options.up_axis.vector();
        let clip = rig_geom::clip::demo_clip(
            demo,
            &names,
            &world,
            &parents,
            up,
            skeleton.report.facing(up),
            options.demo_degrees,
        )
        .map_err(|e| Error::BadOption(format!("--demo-animation: {e}")))?;
        if !clip.tracks.is_empty() {
            let count = clip.times.len();
            let times = numbers(clip.times.iter().copied());
            let linear = vec!["LINEAR"; count].join(" ");
            w.open("library_animations", &[])?;
            for (k, keys) in &clip.tracks {
                let id = &joint_ids[*k];
                let anim = ids.take(&format!("{id}-anim"));
                w.open("animation", &[("id", &anim), ("name", id)])?;
                let input = format!("{anim}-input");
                w.source(&input, "float_array", count, &times, 1, &[("TIME", "float")])?;
                let output = format!("{anim}-output");
                let out = matrices(keys.iter().copied());
                w.source(
                    &output,
                    "float_array",
                    16 * count,
                    &out,
                    16,
                    &[("TRANSFORM", "float4x4")],
                )?;
                let interp = format!("{anim}-interpolation");
                w.source(&interp, "Name_array", count, &linear, 1, &[("INTERPOLATION", "name")])?;
                let sampler = format!("{anim}-sampler");
                w.open("sampler", &[("id", &sampler)])?;
                w.leaf("input", &[("semantic", "INPUT"), ("source", &format!("#{input}"))], "")?;
                w.leaf("input", &[("semantic", "OUTPUT"), ("source", &format!("#{output}"))], "")?;
                w.leaf(
                    "input",
                    &[("semantic", "INTERPOLATION"), ("source", &format!("#{interp}"))],
                    "",
                )?;
                w.close()?;
                w.leaf(
                    "channel",
                    &[("source", &format!("#{sampler}")), ("target", &format!("{id}/transform"))],
                    "",
                )?;
                w.close()?;
            }
            w.close()?;
        }
    }

    // scene: armature → joint tree; the mesh node beside it
    step();
    w.open("library_visual_scenes", &[])?;
    w.open("visual_scene", &[("id", &scene), ("name", &scene)])?;
    w.open("node", &[("id", &armature), ("name", &armature), ("type", "NODE")])?;
    w.leaf("matrix", &[("sid", "transform")], &identity)?;
    // Depth first with explicit closes.
    enum Step {
        Open(usize),
        Close(usize),
    }
    let tips = bone_tips(&joint_pos, &children, &world);
    let mut stack = vec![Step::Open(0)];
    while let Some(step) = stack.pop() {
        match step {
            Step::Close(k) => {
                // Blender's own profile: where the bone's tail is and its roll (its importer
                // otherwise points every bone along +y of the armature).
                let (tip, roll) = tips[k];
                w.open("extra", &[])?;
                w.open("technique", &[("profile", "blender")])?;
                for (i, axis) in ["tip_x", "tip_y", "tip_z"].into_iter().enumerate() {
                    w.leaf(axis, &[("sid", axis), ("type", "float")], &numbers([tip[i]]))?;
                }
                w.leaf("roll", &[("sid", "roll"), ("type", "float")], &numbers([roll]))?;
                w.close()?; // technique
                w.close()?; // extra
                w.close()?; // node
            }
            Step::Open(k) => {
                let id = &joint_ids[k];
                let name = display_name(&joints[k].name, id);
                w.open("node", &[("id", id), ("name", &name), ("sid", id), ("type", "JOINT")])?;
                w.leaf("matrix", &[("sid", "transform")], &matrices([local[k]]))?;
                stack.push(Step::Close(k));
                for &c in children[k].iter().rev() {
                    stack.push(Step::Open(c));
                }
            }
        }
    }
    w.close()?; // armature
    w.open("node", &[("id", &base), ("name", &base), ("type", "NODE")])?;
    w.leaf("matrix", &[("sid", "transform")], &identity)?;
    w.open("instance_controller", &[("url", &format!("#{skin_id}"))])?;
    w.leaf("skeleton", &[], &format!("#{}", joint_ids[0]))?;
    w.open("bind_material", &[])?;
    w.open("technique_common", &[])?;
    w.leaf("instance_material", &[("symbol", symbol), ("target", &format!("#{material}"))], "")?;
    w.close()?;
    w.close()?;
    w.close()?; // instance_controller
    w.close()?; // mesh node
    w.close()?; // visual_scene
    w.close()?; // library_visual_scenes
    w.open("scene", &[])?;
    w.leaf("instance_visual_scene", &[("url", &format!("#{scene}"))], "")?;
    w.close()?;
    w.close()?; // COLLADA
    w.w.into_inner().flush().map_err(|e| Error::Xml(e.into()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_become_ncnames_and_ids_stay_unique() {
        assert_eq!(sanitize("left hand:01"), "left_hand_01");
        assert_eq!(sanitize("3d"), "_3d");
        assert_eq!(sanitize("ok.name-2"), "ok.name-2");
        assert_eq!(display_name("mixamorig:Hips", "mixamorig_Hips"), "mixamorig:Hips");
        assert_eq!(display_name("a\tb\u{7}  c", "x"), "a b_ c");
        assert_eq!(display_name(" \n", "joint_3"), "joint_3");
        let mut ids = Ids::default();
        assert_eq!(ids.take("root"), "root");
        assert_eq!(ids.take("root"), "root_2");
        assert_eq!(ids.take("root"), "root_3");
    }

    /// Numbers are the shortest text that reads back as the same double (an exponent for
    /// tiny or huge magnitudes, which xs:double allows), without `-0` or a `.0` tail.
    #[test]
    fn numbers_read_back_exactly_without_negative_zero() {
        let values = [-0.0, 1e-7, 0.1 + 0.2, 1.0, -3.0, 123456.0, 2.5e-5, 1e21, -1.25e-300, 0.5];
        let mut s = String::new();
        for (i, &x) in values.iter().enumerate() {
            if i > 0 {
                s.push(' ');
            }
            push_num(&mut s, x);
        }
        let back: Vec<Real> = s.split(' ').map(|t| t.parse().unwrap()).collect();
        for (&a, b) in values.iter().zip(&back) {
            let want: Real = if a == 0.0 { 0.0 } else { a };
            assert_eq!(want.to_bits(), b.to_bits(), "{a}");
        }
        assert!(s.starts_with("0 1e-7 0.30000000000000004 1 -3 123456 "), "{s}");
        assert!(!s.contains(".0 ") && !s.contains("-0 "), "{s}");
    }
}
