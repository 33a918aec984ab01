//! COLLADA (`.dae`, 1.4 and 1.5) geometry reader.
//!
//! Every `<triangles>`, `<polylist>`, `<polygons>`, `<trifans>` and `<tristrips>` of the
//! geometries the scene instances (directly, through a skin controller with its bind
//! shape matrix, or through `<instance_node>`), with the node transforms (`<matrix>`,
//! `<translate>`, `<rotate>`, `<scale>`) applied; without a scene, every geometry as it
//! is. Positions come in the order of their source; normals and the lowest UV set keep
//! their own indices, so seams stay seams. Lines, skins' weights, materials and
//! animations are ignored (`skinweights --skeleton` reads a document's joints).
//!
//! Hostile documents: a DTD is refused (roxmltree never expands entities), nesting is
//! bounded before parsing, every index is checked against its source, and sizes come
//! from the text present, never from a `count` attribute.

use std::collections::HashMap;

use rig_ir::{PolygonCounts, SourceMesh};
use roxmltree::Node;

use crate::LoadError;

/// Elements nested deeper than this are refused before parsing (roxmltree recurses).
pub const MAX_DEPTH: usize = 256;
/// Instances (geometry, controller and node) a scene may expand to.
const MAX_INSTANCES: usize = 100_000;

fn err(m: impl Into<String>) -> LoadError {
    LoadError::Collada(m.into())
}

/// Whether the text looks like a COLLADA document (its root element within the first
/// kilobytes).
pub(crate) fn looks_like_collada(bytes: &[u8]) -> bool {
    let head = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]);
    head.trim_start_matches('\u{feff}').trim_start().starts_with('<') && head.contains("<COLLADA")
}

/// Attributes one element may have (COLLADA elements have at most a handful).
pub const MAX_ATTRIBUTES: usize = 256;

/// Why an XML text was refused before parsing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Shape {
    TooDeep,
    TooManyAttributes,
}

/// Scans an XML text (skipping comments, CDATA, processing instructions, declarations
/// and quoted attribute values) for an element nested deeper than `max_depth` or one with
/// more than `max_attributes` attributes: roxmltree recurses per level and checks
/// duplicate attributes pairwise, so both must be bounded before it runs.
pub(crate) fn check_shape(
    text: &str,
    max_depth: usize,
    max_attributes: usize,
) -> Result<(), Shape> {
    let b = text.as_bytes();
    let mut depth = 0usize;
    let mut i = 0;
    let skip_to = |i: usize, end: &[u8]| -> usize {
        b[i.min(b.len())..]
            .windows(end.len())
            .position(|w| w == end)
            .map_or(b.len(), |k| i + k + end.len())
    };
    while i < b.len() {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &b[i..];
        if rest.starts_with(b"<!--") {
            i = skip_to(i + 4, b"-->");
        } else if rest.starts_with(b"<![CDATA[") {
            i = skip_to(i + 9, b"]]>");
        } else if rest.starts_with(b"<?") {
            i = skip_to(i + 2, b"?>");
        } else if rest.starts_with(b"<!") {
            i = skip_to(i + 2, b">");
        } else if rest.starts_with(b"</") {
            depth = depth.saturating_sub(1);
            i = skip_to(i + 2, b">");
        } else {
            // A start tag: to its end, past quoted values; `/>` closes it at once.
            let mut j = i + 1;
            let mut quote = None;
            let mut attributes = 0;
            while j < b.len() {
                match (quote, b[j]) {
                    (None, q @ (b'"' | b'\'')) => quote = Some(q),
                    (Some(q), c) if c == q => quote = None,
                    (None, b'=') => {
                        attributes += 1;
                        if attributes > max_attributes {
                            return Err(Shape::TooManyAttributes);
                        }
                    }
                    (None, b'>') => break,
                    _ => {}
                }
                j += 1;
            }
            if !(j > 0 && j < b.len() && b[j - 1] == b'/') {
                depth += 1;
                if depth > max_depth {
                    return Err(Shape::TooDeep);
                }
            }
            i = j + 1;
        }
    }
    Ok(())
}

/// Parses XML with the bounds every reader of ours keeps: no DTD (so no entity
/// expansion), at most [`MAX_DEPTH`] levels and [`MAX_ATTRIBUTES`] attributes per element,
/// checked before parsing. The error is one line.
pub fn parse_xml(text: &str) -> Result<roxmltree::Document<'_>, String> {
    check_shape(text, MAX_DEPTH, MAX_ATTRIBUTES).map_err(|s| match s {
        Shape::TooDeep => format!("elements nested deeper than {MAX_DEPTH} levels"),
        Shape::TooManyAttributes => {
            format!("an element with more than {MAX_ATTRIBUTES} attributes")
        }
    })?;
    let options = roxmltree::ParsingOptions { allow_dtd: false, ..Default::default() };
    roxmltree::Document::parse_with_options(text, options).map_err(|e| format!("XML: {e}"))
}

type Mat = [[f64; 4]; 4];

const IDENTITY: Mat =
    [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];

fn mul(a: &Mat, b: &Mat) -> Mat {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..4).map(|k| a[i][k] * b[k][j]).sum()))
}

fn floats(n: Node, what: &str) -> Result<Vec<f64>, LoadError> {
    n.text()
        .unwrap_or("")
        .split_ascii_whitespace()
        .map(|x| x.parse::<f64>().map_err(|_| err(format!("{what}: `{x}` is not a number"))))
        .collect()
}

fn ints(n: Node, what: &str) -> Result<Vec<usize>, LoadError> {
    n.text()
        .unwrap_or("")
        .split_ascii_whitespace()
        .map(|x| x.parse::<usize>().map_err(|_| err(format!("{what}: `{x}` is not an index"))))
        .collect()
}

/// A node's own transform: its transform elements, in order.
fn node_transform(node: Node) -> Result<Mat, LoadError> {
    let mut m = IDENTITY;
    for c in node.children().filter(Node::is_element) {
        let name = c.tag_name().name();
        let t = match name {
            "matrix" | "translate" | "rotate" | "scale" => {
                floats(c, &format!("<{name}> of node {:?}", node.attribute("id").unwrap_or("")))?
            }
            _ => continue,
        };
        let need = match name {
            "matrix" => 16,
            "rotate" => 4,
            _ => 3,
        };
        if t.len() != need {
            return Err(err(format!("<{name}> has {} numbers, not {need}", t.len())));
        }
        let step: Mat = match name {
            "matrix" => std::array::from_fn(|i| std::array::from_fn(|j| t[4 * i + j])),
            "translate" => {
                let mut s = IDENTITY;
                for i in 0..3 {
                    s[i][3] = t[i];
                }
                s
            }
            "scale" => {
                let mut s = IDENTITY;
                for i in 0..3 {
                    s[i][i] = t[i];
                }
                s
            }
            _ => {
                let l = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
                if !(l > 0.0) {
                    continue;
                }
                let (x, y, z) = (t[0] / l, t[1] / l, t[2] / l);
                let (s, c) = t[3].to_radians().sin_cos();
                let k = 1.0 - c;
                [
                    [c + x * x * k, x * y * k - z * s, x * z * k + y * s, 0.0],
                    [y * x * k + z * s, c + y * y * k, y * z * k - x * s, 0.0],
                    [z * x * k - y * s, z * y * k + x * s, c + z * z * k, 0.0],
                    [0.0, 0.0, 0.0, 1.0],
                ]
            }
        };
        m = mul(&m, &step);
    }
    Ok(m)
}

/// One `<source>`: its numbers and how to step through them.
struct Source {
    values: Vec<f64>,
    stride: usize,
    offset: usize,
    count: usize,
}

impl Source {
    /// Element `k`'s first `width` components.
    fn get<const N: usize>(&self, k: usize) -> [f64; N] {
        let at = self.offset + k * self.stride;
        std::array::from_fn(|c| self.values[at + c])
    }
}

/// What a geometry holds, in its own coordinates.
#[derive(Default)]
struct Geometry {
    positions: Vec<[f64; 3]>,
    normals: Vec<[f64; 3]>,
    uvs: Vec<[f64; 2]>,
    /// Per polygon: its corners (position, normal, uv) — `u32::MAX` where absent.
    polygons: Vec<Vec<[u32; 3]>>,
    has_normals: bool,
    has_uvs: bool,
}

struct Reader<'a, 'i> {
    by_id: HashMap<&'a str, Node<'a, 'i>>,
}

impl<'a, 'i> Reader<'a, 'i> {
    fn target(&self, url: &str, what: &str) -> Result<Node<'a, 'i>, LoadError> {
        let id = url.strip_prefix('#').ok_or_else(|| {
            err(format!("{what} {url:?}: only references inside the document are read"))
        })?;
        self.by_id.get(id).copied().ok_or_else(|| err(format!("{what} {url:?} does not exist")))
    }

    fn source(&self, url: &str, width: usize) -> Result<Source, LoadError> {
        let s = self.target(url, "source")?;
        let array = s
            .children()
            .find(|c| c.has_tag_name("float_array"))
            .ok_or_else(|| err(format!("source {url:?} has no <float_array>")))?;
        let values = floats(array, &format!("source {url:?}"))?;
        let accessor = s.descendants().find(|c| c.has_tag_name("accessor"));
        let attr = |name: &str, default: usize| -> Result<usize, LoadError> {
            match accessor.and_then(|a| a.attribute(name)) {
                None => Ok(default),
                Some(v) => v.parse().map_err(|_| err(format!("source {url:?}: {name}={v:?}"))),
            }
        };
        let stride = attr("stride", width)?.max(1);
        let offset = attr("offset", 0)?;
        let fits = values.len().saturating_sub(offset);
        let count = attr("count", fits / stride)?;
        if stride < width {
            return Err(err(format!("source {url:?}: stride {stride} is less than {width}")));
        }
        let most = if fits >= width { (fits - width) / stride + 1 } else { 0 };
        if count > most {
            return Err(err(format!(
                "source {url:?}: accessor count {count} needs more than the {} numbers present",
                values.len()
            )));
        }
        Ok(Source { values, stride, offset, count })
    }

    fn geometry(&self, g: Node<'a, 'i>) -> Result<Geometry, LoadError> {
        let gid = g.attribute("id").unwrap_or("");
        let Some(mesh) = g.children().find(|c| c.has_tag_name("mesh")) else {
            return Ok(Geometry::default()); // splines, convex meshes: nothing to rig
        };
        let vertices = mesh
            .children()
            .find(|c| c.has_tag_name("vertices"))
            .ok_or_else(|| err(format!("geometry {gid:?} has no <vertices>")))?;
        let vinput = |semantic: &str| {
            vertices
                .children()
                .find(|c| c.has_tag_name("input") && c.attribute("semantic") == Some(semantic))
                .and_then(|c| c.attribute("source"))
        };
        let pos_url = vinput("POSITION")
            .ok_or_else(|| err(format!("geometry {gid:?}: <vertices> has no POSITION")))?;
        let pos = self.source(pos_url, 3)?;
        let mut geo = Geometry {
            positions: (0..pos.count).map(|k| pos.get::<3>(k)).collect(),
            has_normals: true,
            has_uvs: true,
            ..Default::default()
        };
        // Where each normal / UV source's elements start, and how many there are.
        let mut normal_sources: HashMap<String, (u32, usize)> = HashMap::new();
        let mut uv_sources: HashMap<String, (u32, usize)> = HashMap::new();
        let mut any = false;
        for prim in mesh.children().filter(Node::is_element) {
            let kind = prim.tag_name().name();
            if !matches!(kind, "triangles" | "polylist" | "polygons" | "trifans" | "tristrips") {
                continue;
            }
            any = true;
            let what = format!("geometry {gid:?} <{kind}>");
            let inputs: Vec<Node> = prim.children().filter(|c| c.has_tag_name("input")).collect();
            let offset_of = |i: &Node| -> Result<usize, LoadError> {
                i.attribute("offset")
                    .unwrap_or("0")
                    .parse()
                    .map_err(|_| err(format!("{what}: bad input offset")))
            };
            let mut stride = 1;
            for i in &inputs {
                stride = stride.max(offset_of(i)? + 1);
            }
            if stride > 64 {
                return Err(err(format!("{what}: {stride} interleaved inputs")));
            }
            let find =
                |semantic: &str| inputs.iter().find(|i| i.attribute("semantic") == Some(semantic));
            let vtx = find("VERTEX").ok_or_else(|| err(format!("{what} has no VERTEX input")))?;
            let vtx_off = offset_of(vtx)?;
            // Normals: an input of the primitive, or of <vertices> (then indexed like positions).
            let (normal_at, normal_url) = match find("NORMAL") {
                Some(n) => (Some(offset_of(n)?), n.attribute("source")),
                None => (vinput("NORMAL").map(|_| vtx_off), vinput("NORMAL")),
            };
            let uv_input =
                inputs.iter().filter(|i| i.attribute("semantic") == Some("TEXCOORD")).min_by_key(
                    |i| i.attribute("set").and_then(|s| s.parse::<u32>().ok()).unwrap_or(0),
                );
            let (uv_at, uv_url) = match uv_input {
                Some(t) => (Some(offset_of(t)?), t.attribute("source")),
                None => (vinput("TEXCOORD").map(|_| vtx_off), vinput("TEXCOORD")),
            };
            // Each extra source's elements go in once, at the offset of its first use.
            let mut base_of = |url: Option<&str>,
                               width: usize,
                               geo: &mut Geometry,
                               normals: bool|
             -> Result<Option<(u32, usize)>, LoadError> {
                let Some(url) = url else { return Ok(None) };
                let map = if normals { &mut normal_sources } else { &mut uv_sources };
                if let Some(&known) = map.get(url) {
                    return Ok(Some(known));
                }
                let s = self.source(url, width)?;
                let b = if normals { geo.normals.len() } else { geo.uvs.len() } as u32;
                for k in 0..s.count {
                    if normals {
                        geo.normals.push(s.get::<3>(k));
                    } else {
                        geo.uvs.push(s.get::<2>(k));
                    }
                }
                map.insert(url.to_string(), (b, s.count));
                Ok(Some((b, s.count)))
            };
            let normal = match (normal_at, base_of(normal_url, 3, &mut geo, true)?) {
                (Some(o), Some((b, n))) => Some((o, b, n)),
                _ => None,
            };
            let uv = match (uv_at, base_of(uv_url, 2, &mut geo, false)?) {
                (Some(o), Some((b, n))) => Some((o, b, n)),
                _ => None,
            };
            geo.has_normals &= normal.is_some();
            geo.has_uvs &= uv.is_some();
            let n_pos = geo.positions.len();
            let corner = |p: &[usize], k: usize| -> Result<[u32; 3], LoadError> {
                let at = |o: usize| p[k * stride + o];
                let v = at(vtx_off);
                if v >= n_pos {
                    return Err(err(format!(
                        "{what}: vertex index {v}, but the source has {n_pos}"
                    )));
                }
                let pick = |x: Option<(usize, u32, usize)>, name: &str| -> Result<u32, LoadError> {
                    match x {
                        None => Ok(u32::MAX),
                        Some((o, b, n)) => {
                            let i = at(o);
                            if i >= n {
                                Err(err(format!(
                                    "{what}: {name} index {i}, but the source has {n}"
                                )))
                            } else {
                                Ok(b + i as u32)
                            }
                        }
                    }
                };
                Ok([v as u32, pick(normal, "normal")?, pick(uv, "uv")?])
            };
            let groups: Vec<Node> = prim.children().filter(|c| c.has_tag_name("p")).collect();
            let mut lists: Vec<Vec<usize>> = Vec::new();
            for p in &groups {
                lists.push(ints(*p, &what)?);
            }
            // Polygons with holes: their outer <p> only.
            for ph in prim.children().filter(|c| c.has_tag_name("ph")) {
                if let Some(p) = ph.children().find(|c| c.has_tag_name("p")) {
                    lists.push(ints(p, &what)?);
                }
            }
            let corners_of = |list: &[usize]| -> Result<Vec<[u32; 3]>, LoadError> {
                if list.len() % stride != 0 {
                    return Err(err(format!(
                        "{what}: {} indices, not a multiple of {stride}",
                        list.len()
                    )));
                }
                (0..list.len() / stride).map(|k| corner(list, k)).collect()
            };
            match kind {
                "triangles" => {
                    for list in &lists {
                        let c = corners_of(list)?;
                        if c.len() % 3 != 0 {
                            return Err(err(format!(
                                "{what}: {} corners, not whole triangles",
                                c.len()
                            )));
                        }
                        geo.polygons.extend(c.chunks(3).map(<[_]>::to_vec));
                    }
                }
                "polylist" => {
                    let vc = prim
                        .children()
                        .find(|c| c.has_tag_name("vcount"))
                        .map(|v| ints(v, &what))
                        .transpose()?
                        .unwrap_or_default();
                    let list: Vec<usize> = lists.concat();
                    let c = corners_of(&list)?;
                    let total: usize = vc.iter().sum();
                    if total != c.len() {
                        return Err(err(format!(
                            "{what}: <vcount> adds up to {total}, <p> holds {} corners",
                            c.len()
                        )));
                    }
                    let mut at = 0;
                    for &n in &vc {
                        geo.polygons.push(c[at..at + n].to_vec());
                        at += n;
                    }
                }
                "polygons" => {
                    for list in &lists {
                        geo.polygons.push(corners_of(list)?);
                    }
                }
                "trifans" => {
                    for list in &lists {
                        let c = corners_of(list)?;
                        for k in 1..c.len().saturating_sub(1) {
                            geo.polygons.push(vec![c[0], c[k], c[k + 1]]);
                        }
                    }
                }
                _ => {
                    for list in &lists {
                        let c = corners_of(list)?;
                        for k in 0..c.len().saturating_sub(2) {
                            let t = if k % 2 == 0 {
                                [c[k], c[k + 1], c[k + 2]]
                            } else {
                                [c[k + 1], c[k], c[k + 2]]
                            };
                            geo.polygons.push(t.to_vec());
                        }
                    }
                }
            }
        }
        if !any {
            geo.has_normals = false;
            geo.has_uvs = false;
        }
        Ok(geo)
    }
}

/// The mesh, and where each instance's triangles start (named by its node, else its
/// geometry).
pub(crate) fn read(bytes: &[u8]) -> Result<(SourceMesh, Vec<(String, usize)>), LoadError> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| err(format!("not UTF-8 text (byte {})", e.valid_up_to())))?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let doc = parse_xml(text).map_err(err)?;
    let root = doc.root_element();
    if !root.has_tag_name("COLLADA") {
        return Err(err(format!(
            "the root element is <{}>, not <COLLADA>",
            root.tag_name().name()
        )));
    }
    let mut by_id = HashMap::new();
    for n in doc.descendants().filter(Node::is_element) {
        if let Some(id) = n.attribute("id") {
            by_id.entry(id).or_insert(n);
        }
    }
    let reader = Reader { by_id };

    // What to draw: (geometry node, world matrix).
    let mut draws: Vec<(Node, Mat, Option<&str>)> = Vec::new();
    let scene = root
        .children()
        .find(|c| c.has_tag_name("scene"))
        .and_then(|s| s.children().find(|c| c.has_tag_name("instance_visual_scene")))
        .and_then(|i| i.attribute("url"));
    let visual = match scene {
        Some(url) => Some(reader.target(url, "visual scene")?),
        None => root.descendants().find(|c| c.has_tag_name("visual_scene")),
    };
    match visual {
        Some(vs) => {
            let mut stack: Vec<(Node, Mat, usize)> = vs
                .children()
                .filter(|c| c.has_tag_name("node"))
                .map(|c| (c, IDENTITY, 0))
                .collect();
            stack.reverse();
            let mut expanded = 0usize;
            while let Some((node, parent, depth)) = stack.pop() {
                expanded += 1;
                if expanded > MAX_INSTANCES || depth > MAX_DEPTH {
                    return Err(err(format!(
                        "the scene expands to more than {MAX_INSTANCES} nodes or {MAX_DEPTH} levels (an <instance_node> loop?)"
                    )));
                }
                let world = mul(&parent, &node_transform(node)?);
                let mut next = Vec::new();
                for c in node.children().filter(Node::is_element) {
                    match c.tag_name().name() {
                        "node" => next.push((c, world, depth + 1)),
                        "instance_node" => {
                            let url = c.attribute("url").unwrap_or("");
                            next.push((reader.target(url, "instance_node")?, world, depth + 1));
                        }
                        "instance_geometry" => {
                            let url = c.attribute("url").unwrap_or("");
                            let label = node.attribute("name").or(node.attribute("id"));
                            draws.push((reader.target(url, "geometry")?, world, label));
                        }
                        "instance_controller" => {
                            let url = c.attribute("url").unwrap_or("");
                            let ctrl = reader.target(url, "controller")?;
                            let Some(skin) = ctrl.children().find(|s| s.has_tag_name("skin"))
                            else {
                                continue; // morph controllers: their base mesh is not read
                            };
                            let geo = reader
                                .target(skin.attribute("source").unwrap_or(""), "skin source")?;
                            let bsm = match skin
                                .children()
                                .find(|b| b.has_tag_name("bind_shape_matrix"))
                            {
                                Some(b) => {
                                    let t = floats(b, "<bind_shape_matrix>")?;
                                    if t.len() != 16 {
                                        return Err(err(
                                            "<bind_shape_matrix> does not hold 16 numbers",
                                        ));
                                    }
                                    std::array::from_fn(|i| std::array::from_fn(|j| t[4 * i + j]))
                                }
                                None => IDENTITY,
                            };
                            let label = node.attribute("name").or(node.attribute("id"));
                            draws.push((geo, mul(&world, &bsm), label));
                        }
                        _ => {}
                    }
                }
                stack.extend(next.into_iter().rev());
            }
        }
        None => {
            for g in root.descendants().filter(|c| c.has_tag_name("geometry")) {
                draws.push((g, IDENTITY, None));
            }
        }
    }

    let mut mesh = SourceMesh::default();
    let mut cache: HashMap<roxmltree::NodeId, Geometry> = HashMap::new();
    let (mut all_normals, mut all_uvs) = (true, true);
    let mut normal_corners = Vec::new();
    let mut uv_corners = Vec::new();
    let mut counts = PolygonCounts::default();
    let mut objects = Vec::with_capacity(draws.len());
    for (g, world, label) in &draws {
        let gname = g.attribute("name").or(g.attribute("id")).unwrap_or("geometry");
        objects.push((label.unwrap_or(gname).to_string(), mesh.triangles.len()));
        if !g.has_tag_name("geometry") {
            return Err(err(format!("a geometry reference leads to <{}>", g.tag_name().name())));
        }
        let geo = match cache.entry(g.id()) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(e) => e.insert(reader.geometry(*g)?),
        };
        if geo.polygons.is_empty() {
            continue;
        }
        let place = crate::Placement::new([world[0], world[1], world[2]]);
        let pbase = mesh.positions.len() as u32;
        let nbase = mesh.normals.len() as u32;
        let ubase = mesh.uvs.len() as u32;
        if mesh.positions.len() + geo.positions.len() > u32::MAX as usize / 2 {
            return Err(err("more than 2^31 positions"));
        }
        mesh.positions.extend(geo.positions.iter().map(|p| place.point(*p)));
        mesh.normals.extend(geo.normals.iter().map(|n| place.normal(*n)));
        mesh.uvs.extend_from_slice(&geo.uvs);
        all_normals &= geo.has_normals;
        all_uvs &= geo.has_uvs;
        for poly in &geo.polygons {
            crate::count_polygon(&mut counts, poly.len());
            let mut order: Vec<usize> = (0..poly.len()).collect();
            if place.mirrors() {
                order.reverse();
            }
            for t in crate::polygon_triangles(order.len()) {
                let c = t.map(|k| poly[order[k]]);
                mesh.triangles.push(c.map(|x| pbase + x[0]));
                normal_corners.push(c.map(|x| nbase.wrapping_add(x[1])));
                uv_corners.push(c.map(|x| ubase.wrapping_add(x[2])));
            }
        }
    }
    if all_normals && !mesh.triangles.is_empty() {
        mesh.normal_corners = normal_corners;
    } else {
        mesh.normals.clear();
    }
    if all_uvs && !mesh.triangles.is_empty() {
        mesh.uv_corners = uv_corners;
    } else {
        mesh.uvs.clear();
    }
    mesh.polygons = counts;
    let asset = root.children().find(|c| c.has_tag_name("asset"));
    mesh.up_axis = match asset
        .and_then(|a| a.children().find(|c| c.has_tag_name("up_axis")))
        .and_then(|u| u.text())
        .map(str::trim)
    {
        Some("X_UP") => Some(0),
        Some("Z_UP") => Some(2),
        // COLLADA's default, stated or not.
        _ => Some(1),
    };
    mesh.meters_per_unit = Some(
        asset
            .and_then(|a| a.children().find(|c| c.has_tag_name("unit")))
            .and_then(|u| u.attribute("meter"))
            .and_then(|m| m.trim().parse::<f64>().ok())
            .filter(|m| m.is_finite() && *m > 0.0)
            .unwrap_or(1.0),
    );
    Ok((mesh, objects))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_scan_skips_comments_cdata_and_quoted_brackets() {
        let ok = r#"<?xml version="1.0"?><!-- <a><a><a> --><a x="<b>"><b/><![CDATA[<c><c>]]><c></c></a>"#;
        assert_eq!(check_shape(ok, 2, 1), Ok(()));
        assert_eq!(check_shape(ok, 1, 1), Err(Shape::TooDeep));
        let many = format!(
            "<a {}/>",
            (0..300).map(|k| format!("a{k}=\"<x>\"")).collect::<Vec<_>>().join(" ")
        );
        assert_eq!(check_shape(&many, 4, 256), Err(Shape::TooManyAttributes));
        assert_eq!(check_shape(&many, 4, 300), Ok(()));
        let deep = "<a>".repeat(300);
        assert_eq!(check_shape(&deep, 256, 256), Err(Shape::TooDeep));
    }
}
