//! Mesh readers: OBJ (via tobj), OFF, PLY (ascii, binary little/big endian, face lists of
//! any size, tristrips), STL (ascii, binary), glTF 2.0 (`.glb`, `.gltf` with its buffers),
//! COLLADA (`.dae` geometry), FBX (binary, ASCII; via ufbx), each optionally
//! gzip-compressed (detected by magic bytes). All produce one [`SourceMesh`]: positions in the file's order and units,
//! polygons triangulated ([`polygon_triangles`](crate::polygon_triangles)), normals and UVs
//! with their own corner indices.
//!
//! Readers never trust a size in a file: element counts are checked against the bytes
//! actually present before anything is allocated.

mod dae;
mod error;
mod fbx;
mod gltf;
mod obj;
mod off;
mod ply;
pub mod skeleton_file;
mod stl;

use std::io::Read;
use std::path::Path;

pub use dae::{parse_xml, MAX_ATTRIBUTES, MAX_DEPTH as MAX_XML_DEPTH};
pub use error::LoadError;
use rig_ir::{PolygonCounts, SourceMesh};

/// Supported input formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Obj,
    Off,
    Ply,
    Stl,
    Gltf,
    Dae,
    Fbx,
}

impl Format {
    pub fn name(self) -> &'static str {
        match self {
            Format::Obj => "obj",
            Format::Off => "off",
            Format::Ply => "ply",
            Format::Stl => "stl",
            Format::Gltf => "gltf",
            Format::Dae => "dae",
            Format::Fbx => "fbx",
        }
    }

    pub fn from_name(s: &str) -> Option<Format> {
        match s.to_ascii_lowercase().as_str() {
            "obj" => Some(Format::Obj),
            "off" => Some(Format::Off),
            "ply" => Some(Format::Ply),
            "stl" => Some(Format::Stl),
            "gltf" | "glb" => Some(Format::Gltf),
            "dae" => Some(Format::Dae),
            "fbx" => Some(Format::Fbx),
            _ => None,
        }
    }

    /// From a file name, looking through a trailing `.gz`.
    pub fn from_path(path: &Path) -> Option<Format> {
        let name = path.file_name()?.to_str()?.to_ascii_lowercase();
        let name = name.strip_suffix(".gz").unwrap_or(&name);
        Format::from_name(Path::new(name).extension()?.to_str()?)
    }
}

/// Decompressed input is capped at this by default; a gzip stream that inflates beyond
/// the cap is refused (`mesh-graph --max-input-gib` raises it).
pub const MAX_DECOMPRESSED_BYTES: u64 = 4 << 30;

static DECOMPRESSED_LIMIT: std::sync::atomic::AtomicU64 =
    std::sync::atomic::AtomicU64::new(MAX_DECOMPRESSED_BYTES);

/// Sets the cap on decompressed input for this process.
pub fn set_max_decompressed_bytes(bytes: u64) {
    DECOMPRESSED_LIMIT.store(bytes, std::sync::atomic::Ordering::Relaxed);
}

/// Reads a mesh from bytes. `name` names the mesh (file stem); `hint` is the format
/// the file name suggests, used only when the content does not say; `force` overrides.
pub fn load_bytes(
    bytes: &[u8],
    name: &str,
    hint: Option<Format>,
    force: Option<Format>,
) -> Result<SourceMesh, LoadError> {
    load_bytes_in(bytes, name, hint, force, None)
}

/// [`load_bytes`] for a file in folder `dir`, where a `.gltf` may keep its buffers (only
/// files in that folder are ever opened; without `dir`, external buffers are refused).
pub fn load_bytes_in(
    bytes: &[u8],
    name: &str,
    hint: Option<Format>,
    force: Option<Format>,
    dir: Option<&Path>,
) -> Result<SourceMesh, LoadError> {
    load_scene(bytes, name, hint, force, dir).map(|s| s.mesh)
}

/// A named part of a file: an OBJ `o`/`g` group, a glTF/FBX mesh node, a COLLADA
/// instance; its triangles are `mesh.triangles[triangles]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Object {
    pub name: String,
    pub triangles: std::ops::Range<usize>,
}

/// A whole file: every object as one mesh, and where each object is in it.
#[derive(Debug, Clone)]
pub struct Scene {
    pub mesh: SourceMesh,
    pub objects: Vec<Object>,
}

impl Scene {
    /// Only the objects called `name` (all of them if several share it): their triangles,
    /// and the positions, normals and UVs those use, each kept in the file's order.
    pub fn only(self, name: &str) -> Result<SourceMesh, LoadError> {
        let picked: Vec<&Object> = self.objects.iter().filter(|o| o.name == name).collect();
        if picked.is_empty() {
            let mut names: Vec<&str> = self.objects.iter().map(|o| o.name.as_str()).collect();
            names.dedup();
            let more = if names.len() > 12 {
                format!(" and {} more", names.len() - 12)
            } else {
                String::new()
            };
            names.truncate(12);
            return Err(LoadError::NoSuchObject {
                name: name.to_string(),
                names: format!("{}{more}", names.join(", ")),
            });
        }
        let m = self.mesh;
        let keep: Vec<usize> = picked.iter().flat_map(|o| o.triangles.clone()).collect();
        // Old index → new, for the entries the kept triangles use, in the file's order.
        fn compact<T: Copy>(values: &[T], used: impl Iterator<Item = u32>) -> (Vec<T>, Vec<u32>) {
            let mut map = vec![u32::MAX; values.len()];
            for i in used {
                map[i as usize] = 0;
            }
            let mut out = Vec::new();
            for (i, m) in map.iter_mut().enumerate() {
                if *m == 0 {
                    *m = out.len() as u32;
                    out.push(values[i]);
                }
            }
            (out, map)
        }
        let pick =
            |corners: &[[u32; 3]]| -> Vec<[u32; 3]> { keep.iter().map(|&f| corners[f]).collect() };
        let triangles = pick(&m.triangles);
        let (positions, pmap) = compact(&m.positions, triangles.iter().flatten().copied());
        let normal_corners =
            if m.normal_corners.is_empty() { Vec::new() } else { pick(&m.normal_corners) };
        let (normals, nmap) = compact(&m.normals, normal_corners.iter().flatten().copied());
        let uv_corners = if m.uv_corners.is_empty() { Vec::new() } else { pick(&m.uv_corners) };
        let (uvs, umap) = compact(&m.uvs, uv_corners.iter().flatten().copied());
        let remap = |c: Vec<[u32; 3]>, map: &[u32]| -> Vec<[u32; 3]> {
            c.into_iter().map(|t| t.map(|i| map[i as usize])).collect()
        };
        let mut polygons = PolygonCounts { triangles: triangles.len() as u64, quads: 0, ngons: 0 };
        if keep.len() == m.triangles.len() {
            polygons = m.polygons;
        }
        Ok(SourceMesh {
            name: format!("{}-{}", m.name, name),
            format: m.format,
            positions,
            normals,
            uvs,
            triangles: remap(triangles, &pmap),
            normal_corners: remap(normal_corners, &nmap),
            uv_corners: remap(uv_corners, &umap),
            polygons,
            up_axis: m.up_axis,
            meters_per_unit: m.meters_per_unit,
        })
    }
}

/// [`load_bytes_in`], keeping where each object of the file is.
pub fn load_scene(
    bytes: &[u8],
    name: &str,
    hint: Option<Format>,
    force: Option<Format>,
    dir: Option<&Path>,
) -> Result<Scene, LoadError> {
    if bytes.is_empty() {
        return Err(LoadError::Empty);
    }
    let inflated;
    let bytes = if bytes.starts_with(&[0x1f, 0x8b]) {
        inflated = gunzip(bytes)?;
        if inflated.is_empty() {
            return Err(LoadError::Empty);
        }
        &inflated[..]
    } else {
        bytes
    };
    let format = match force {
        Some(f) => f,
        None => detect(bytes, hint)?,
    };
    let single = |m: SourceMesh| (m, vec![(name.to_string(), 0)]);
    let (mut mesh, starts) = match format {
        Format::Obj => obj::read_objects(bytes)?,
        Format::Off => single(off::read(bytes)?),
        Format::Ply => single(ply::read(bytes)?),
        Format::Stl => single(stl::read(bytes)?),
        Format::Gltf => gltf::read(bytes, dir)?,
        Format::Dae => dae::read(bytes)?,
        Format::Fbx => fbx::read(bytes)?,
    };
    mesh.name = name.to_string();
    mesh.format = format.name().to_string();
    check(&mesh)?;
    let n = mesh.triangles.len();
    let objects = starts
        .iter()
        .enumerate()
        .map(|(k, (label, a))| Object {
            name: label.clone(),
            triangles: *a..starts.get(k + 1).map_or(n, |s| s.1),
        })
        .filter(|o| !o.triangles.is_empty())
        .collect();
    Ok(Scene { mesh, objects })
}

/// Reads a mesh file from disk.
pub fn load_path(path: &Path, force: Option<Format>) -> Result<SourceMesh, LoadError> {
    let bytes = std::fs::read(path).map_err(LoadError::Io)?;
    let name = mesh_name(path);
    load_bytes_in(&bytes, &name, Format::from_path(path), force, Some(folder_of(path)))
}

/// The folder a file is in (`.` for a bare file name).
pub fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// The file stem without `.gz` and the format extension.
pub fn mesh_name(path: &Path) -> String {
    let file = path.file_name().and_then(|s| s.to_str()).unwrap_or("mesh");
    let file = file.strip_suffix(".gz").unwrap_or(file);
    Path::new(file).file_stem().and_then(|s| s.to_str()).unwrap_or("mesh").to_string()
}

fn gunzip(bytes: &[u8]) -> Result<Vec<u8>, LoadError> {
    let limit = DECOMPRESSED_LIMIT.load(std::sync::atomic::Ordering::Relaxed);
    let too_big = || LoadError::Inflated { limit };
    let mut out = Vec::new();
    let mut dec = flate2::read::MultiGzDecoder::new(bytes).take(limit.saturating_add(1));
    // In steps, each reserved exactly, so that a bomb fails on the limit (with this
    // message), not on an allocation twice its size.
    let mut chunk = vec![0u8; 1 << 20];
    loop {
        let n = match dec.read(&mut chunk) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(LoadError::Gzip(e.to_string())),
        };
        if out.len() + n > out.capacity() {
            let want = (out.capacity().max(1 << 20)).min(limit as usize + 1);
            out.try_reserve_exact(want).map_err(|_| too_big())?;
        }
        out.extend_from_slice(&chunk[..n]);
        if out.len() as u64 > limit {
            return Err(too_big());
        }
    }
    Ok(out)
}

/// Picks a format from the content; the file name's hint decides only if content cannot.
fn detect(bytes: &[u8], hint: Option<Format>) -> Result<Format, LoadError> {
    let head = &bytes[..bytes.len().min(512)];
    let text = String::from_utf8_lossy(head);
    let trimmed = text.trim_start();
    if bytes.starts_with(b"ply") {
        return Ok(Format::Ply);
    }
    if fbx::looks_like_fbx(bytes) {
        return Ok(Format::Fbx);
    }
    if dae::looks_like_collada(bytes) {
        return Ok(Format::Dae);
    }
    if gltf::looks_like_gltf(bytes) {
        return Ok(Format::Gltf);
    }
    if off::is_off_keyword(trimmed.split_whitespace().next().unwrap_or("")) {
        return Ok(Format::Off);
    }
    if stl::looks_binary(bytes) {
        return Ok(Format::Stl);
    }
    if trimmed.starts_with("solid") {
        return Ok(Format::Stl);
    }
    // Content before the name: an OBJ saved as .ply or .stl is still an OBJ.
    let textual = std::str::from_utf8(head).is_ok()
        || std::str::from_utf8(&head[..head.len().saturating_sub(4)]).is_ok();
    if textual && obj::looks_like_obj(bytes) {
        return Ok(Format::Obj);
    }
    if let Some(h) = hint {
        return Ok(h);
    }
    Err(LoadError::UnknownFormat)
}

/// Invariants every reader's output must hold, with messages about the file.
fn check(mesh: &SourceMesh) -> Result<(), LoadError> {
    if let Some(v) = mesh.positions.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(LoadError::NonFinite { what: "vertex", index: v, value: mesh.positions[v] });
    }
    if let Some(v) =
        mesh.positions.iter().position(|p| p.iter().any(|c| !(c.abs() <= rig_ir::USER_LIMIT)))
    {
        return Err(LoadError::Huge { index: v, value: mesh.positions[v] });
    }
    if let Some(v) = mesh.normals.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(LoadError::NonFinite { what: "normal", index: v, value: mesh.normals[v] });
    }
    if mesh.triangles.is_empty() {
        return Err(LoadError::NoFaces { vertices: mesh.positions.len() });
    }
    let n = mesh.positions.len();
    for (f, t) in mesh.triangles.iter().enumerate() {
        if let Some(&v) = t.iter().find(|&&v| v as usize >= n) {
            return Err(LoadError::IndexOutOfRange {
                line: None,
                face: f,
                index: v.into(),
                count: n,
            });
        }
    }
    // Internal consistency of corner arrays (readers build them; a mismatch is our bug,
    // reported rather than passed on).
    use rig_ir::Validate;
    mesh.validate().map_err(|e| LoadError::Inconsistent(e.to_string()))
}

/// A node's placement of its geometry (an affine map, rows of a 3×4 matrix): points by the
/// matrix, normals by its inverse transpose (the cofactors, signed by the determinant;
/// normalised), and whether it mirrors (then faces turn round to keep facing out).
pub(crate) struct Placement {
    m: [[f64; 4]; 3],
    normal: [[f64; 3]; 3],
    det: f64,
}

impl Placement {
    pub(crate) fn new(m: [[f64; 4]; 3]) -> Placement {
        let cof = |i: usize, j: usize| {
            let (r0, r1, c0, c1) = ((i + 1) % 3, (i + 2) % 3, (j + 1) % 3, (j + 2) % 3);
            m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0]
        };
        let det = m[0][0] * cof(0, 0) + m[0][1] * cof(0, 1) + m[0][2] * cof(0, 2);
        let s = if det < 0.0 { -1.0 } else { 1.0 };
        Placement {
            m,
            normal: std::array::from_fn(|i| std::array::from_fn(|j| s * cof(i, j))),
            det,
        }
    }

    pub(crate) fn point(&self, p: [f64; 3]) -> [f64; 3] {
        let m = &self.m;
        std::array::from_fn(|i| m[i][0] * p[0] + m[i][1] * p[1] + m[i][2] * p[2] + m[i][3])
    }

    pub(crate) fn normal(&self, n: [f64; 3]) -> [f64; 3] {
        let c = &self.normal;
        let q: [f64; 3] = std::array::from_fn(|i| c[i][0] * n[0] + c[i][1] * n[1] + c[i][2] * n[2]);
        let l = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
        if l > 0.0 {
            q.map(|x| x / l)
        } else {
            q
        }
    }

    pub(crate) fn mirrors(&self) -> bool {
        self.det < 0.0
    }
}

/// Normals and UVs are kept only when every triangle has them: a corner list that does not
/// cover the triangles is dropped with its values.
pub(crate) fn drop_partial_corners(mesh: &mut SourceMesh) {
    if mesh.normal_corners.len() != mesh.triangles.len() {
        mesh.normal_corners.clear();
        mesh.normals.clear();
    }
    if mesh.uv_corners.len() != mesh.triangles.len() {
        mesh.uv_corners.clear();
        mesh.uvs.clear();
    }
}

/// The triangles of an `n`-gon as corner numbers `0..n`, in the polygon's orientation.
/// Polygons of up to [`MAX_FAN`] corners are fans from corner 0 (`0 1 2`, `0 2 3`, …);
/// larger ones are cut as a strip that zig-zags between the two ends (`0 1 n−1`,
/// `1 n−2 n−1`, `1 2 n−2`, …), so that no corner gets more than four triangles: a fan
/// would give one corner n − 2 of them, and a 30,000-gon a vertex whose neighbourhood is
/// the whole polygon.
pub fn polygon_triangles(n: usize) -> impl Iterator<Item = [usize; 3]> {
    let (mut made, mut l, mut r) = (0, 0, n.saturating_sub(1));
    std::iter::from_fn(move || {
        if n < 3 || made == n - 2 {
            return None;
        }
        made += 1;
        if n <= MAX_FAN {
            return Some([0, made, made + 1]);
        }
        Some(if made % 2 == 1 {
            l += 1;
            [l - 1, l, r]
        } else {
            r -= 1;
            [l, r, r + 1]
        })
    })
}

/// The largest polygon cut as a fan (its first corner gets at most six triangles): the
/// dev meshes' n-gons (spot's control mesh: 16 pentagons and hexagons) keep the
/// triangulation every reader used before.
pub const MAX_FAN: usize = 8;

/// Triangulates polygon `poly` (indices into the mesh) by [`polygon_triangles`],
/// appending triangles.
pub(crate) fn triangulate(poly: &[u32], out: &mut Vec<[u32; 3]>) {
    out.extend(polygon_triangles(poly.len()).map(|t| t.map(|k| poly[k])));
}

pub(crate) fn count_polygon(counts: &mut PolygonCounts, n: usize) {
    match n {
        3 => counts.triangles += 1,
        4 => counts.quads += 1,
        n if n > 4 => counts.ngons += 1,
        _ => {}
    }
}

#[cfg(test)]
mod polygon_tests {
    use super::polygon_triangles;

    #[test]
    fn polygons_are_cut_without_a_hub_and_keep_their_orientation() {
        assert_eq!(polygon_triangles(3).collect::<Vec<_>>(), [[0, 1, 2]]);
        assert_eq!(polygon_triangles(4).collect::<Vec<_>>(), [[0, 1, 2], [0, 2, 3]]);
        assert_eq!(polygon_triangles(5).collect::<Vec<_>>(), [[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
        assert_eq!(
            polygon_triangles(9).take(3).collect::<Vec<_>>(),
            [[0, 1, 8], [1, 7, 8], [1, 2, 7]]
        );
        assert_eq!(polygon_triangles(2).count(), 0);
        for n in [5, 6, 8, 9, 10, 30, 30_000] {
            let tris: Vec<[usize; 3]> = polygon_triangles(n).collect();
            assert_eq!(tris.len(), n - 2);
            let mut uses = vec![0; n];
            let mut edges = std::collections::HashMap::new();
            for t in &tris {
                assert!(t[0] < t[1] && t[1] < t[2], "{n}: {t:?} is not in the polygon's order");
                for k in 0..3 {
                    uses[t[k]] += 1;
                    *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
                }
            }
            let most = if n <= super::MAX_FAN { n - 2 } else { 4 };
            assert!(uses.iter().all(|&u| (1..=most).contains(&u)), "{n}: a hub");
            // A disc: every directed edge once, the boundary's in the polygon's direction.
            assert!(edges.values().all(|&c| c == 1), "{n}");
            for k in 0..n {
                assert!(edges.contains_key(&(k, (k + 1) % n)), "{n}: boundary edge {k}");
            }
        }
    }
}
