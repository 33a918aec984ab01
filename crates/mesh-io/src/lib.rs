//! Mesh readers: OBJ (via tobj), OFF, PLY (ascii, binary little/big endian, face lists of
//! any size, tristrips), STL (ascii, binary), glTF 2.0 (`.glb`, `.gltf` with its buffers),
//! COLLADA (`.dae` geometry), each optionally gzip-compressed (detected by magic bytes). All produce one [`SourceMesh`]: positions in the file's order and units,
//! polygons fan-triangulated, normals and UVs with their own corner indices.
//!
//! Readers never trust a size in a file: element counts are checked against the bytes
//! actually present before anything is allocated.

mod dae;
mod error;
mod gltf;
mod obj;
mod off;
mod ply;
mod stl;

use std::io::Read;
use std::path::Path;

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

/// Decompressed input is capped here; a gzip stream that inflates beyond it is refused.
pub const MAX_DECOMPRESSED_BYTES: u64 = 8 << 30;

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
    let mut mesh = match format {
        Format::Obj => obj::read(bytes)?,
        Format::Off => off::read(bytes)?,
        Format::Ply => ply::read(bytes)?,
        Format::Stl => stl::read(bytes)?,
        Format::Gltf => gltf::read(bytes, dir)?,
        Format::Dae => dae::read(bytes)?,
    };
    mesh.name = name.to_string();
    mesh.format = format.name().to_string();
    check(&mesh)?;
    Ok(mesh)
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
    let mut out = Vec::new();
    let mut dec = flate2::read::MultiGzDecoder::new(bytes).take(MAX_DECOMPRESSED_BYTES + 1);
    dec.read_to_end(&mut out).map_err(|e| LoadError::Gzip(e.to_string()))?;
    if out.len() as u64 > MAX_DECOMPRESSED_BYTES {
        return Err(LoadError::Gzip(format!(
            "it inflates to more than {} GiB",
            MAX_DECOMPRESSED_BYTES >> 30
        )));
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
    if let Some(h) = hint {
        return Ok(h);
    }
    let textual = std::str::from_utf8(head).is_ok()
        || std::str::from_utf8(&head[..head.len().saturating_sub(4)]).is_ok();
    if textual && obj::looks_like_obj(bytes) {
        return Ok(Format::Obj);
    }
    Err(LoadError::UnknownFormat)
}

/// Invariants every reader's output must hold, with messages about the file.
fn check(mesh: &SourceMesh) -> Result<(), LoadError> {
    if let Some(v) = mesh.positions.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(LoadError::NonFinite { what: "vertex", index: v, value: mesh.positions[v] });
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

/// Fan-triangulates polygon `poly` (indices into the mesh), appending triangles.
pub(crate) fn fan(poly: &[u32], out: &mut Vec<[u32; 3]>) {
    for k in 1..poly.len().saturating_sub(1) {
        out.push([poly[0], poly[k], poly[k + 1]]);
    }
}

pub(crate) fn count_polygon(counts: &mut PolygonCounts, n: usize) {
    match n {
        3 => counts.triangles += 1,
        4 => counts.quads += 1,
        n if n > 4 => counts.ngons += 1,
        _ => {}
    }
}
