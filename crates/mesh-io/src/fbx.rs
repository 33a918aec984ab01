//! FBX reader (binary and ASCII, versions 6100–7700), through ufbx.
//!
//! Every mesh the scene's nodes instance, with each node's geometry-to-world transform
//! applied (so a Blender export's 100× unit scale and axis turn are undone the way the
//! file says); positions per mesh in the file's order, polygons triangulated
//! (`polygon_triangles`) as every other reader does, normals and the first UV set with their own indices. The file's up
//! axis and unit (`GlobalSettings`) are declared in the mesh. Skins, blend shapes,
//! materials and animation are ignored; external files (textures, caches) are never
//! opened.
//!
//! Hostile files: ufbx checks every count against the data present, and its allocations
//! are capped here by [`memory_limit`].

use rig_ir::{PolygonCounts, SourceMesh};

use crate::LoadError;

fn err(m: impl Into<String>) -> LoadError {
    LoadError::Fbx(m.into())
}

/// Whether the bytes start like an FBX file: the binary magic, or an ASCII FBX's comment
/// header / first top-level section.
pub(crate) fn looks_like_fbx(bytes: &[u8]) -> bool {
    if bytes.starts_with(b"Kaydara FBX Binary  \0") {
        return true;
    }
    let head = String::from_utf8_lossy(&bytes[..bytes.len().min(1024)]);
    let t = head.trim_start_matches('\u{feff}').trim_start();
    t.starts_with("; FBX") || t.starts_with("FBXHeaderExtension:")
}

/// Bytes ufbx may allocate for a file of `len` bytes (its result and its scratch each):
/// generous for real scenes (a mesh's data takes a small multiple of its file size),
/// bounded for hostile ones.
pub fn memory_limit(len: usize) -> usize {
    len.saturating_mul(64).clamp(256 << 20, 16 << 30)
}

/// The mesh, and where each mesh node's triangles start (named by the node).
pub(crate) fn read(bytes: &[u8]) -> Result<(SourceMesh, Vec<(String, usize)>), LoadError> {
    let limit = memory_limit(bytes.len());
    let opts = ufbx::LoadOpts {
        file_format: ufbx::FileFormat::Fbx,
        load_external_files: false,
        ignore_animation: true,
        ignore_embedded: true,
        temp_allocator: ufbx::AllocatorOpts { memory_limit: limit, ..Default::default() },
        result_allocator: ufbx::AllocatorOpts { memory_limit: limit, ..Default::default() },
        ..Default::default()
    };
    let scene = ufbx::load_memory(bytes, opts).map_err(|e| {
        let what = e.description.to_string();
        let info = e.info().to_string();
        if info.is_empty() {
            err(what)
        } else {
            err(format!("{what} ({info})"))
        }
    })?;

    let mut mesh = SourceMesh::default();
    let mut counts = PolygonCounts::default();
    let (mut all_normals, mut all_uvs) = (true, true);
    let mut normal_corners = Vec::new();
    let mut uv_corners = Vec::new();
    let mut poly: Vec<usize> = Vec::new();
    let mut objects = Vec::new();
    for node in scene.nodes.iter() {
        let Some(m) = node.mesh.as_ref() else { continue };
        if m.faces.is_empty() {
            continue;
        }
        objects.push((node.element.name.to_string(), mesh.triangles.len()));
        let g = &node.geometry_to_world;
        let place = crate::Placement::new([
            [g.m00, g.m01, g.m02, g.m03],
            [g.m10, g.m11, g.m12, g.m13],
            [g.m20, g.m21, g.m22, g.m23],
        ]);
        let pbase = mesh.positions.len();
        if pbase + m.vertices.len() > u32::MAX as usize / 2 {
            return Err(err("more than 2^31 positions"));
        }
        mesh.positions.extend(m.vertices.iter().map(|v| place.point([v.x, v.y, v.z])));
        let nbase = mesh.normals.len();
        let normals = &m.vertex_normal;
        if normals.exists {
            mesh.normals.extend(normals.values.iter().map(|n| place.normal([n.x, n.y, n.z])));
        }
        let ubase = mesh.uvs.len();
        let uvs = &m.vertex_uv;
        if uvs.exists {
            mesh.uvs.extend(uvs.values.iter().map(|t| [t.x, t.y]));
        }
        all_normals &= normals.exists;
        all_uvs &= uvs.exists;
        let n_idx = m.vertex_indices.len();
        let index = |list: &ufbx::List<u32>, i: usize, len: usize, what: &str| {
            let v = list.get(i).copied().map_or(usize::MAX, |v| v as usize);
            if v < len {
                Ok(v)
            } else {
                Err(err(format!("mesh {:?}: {what} index {v} out of range", &*m.element.name)))
            }
        };
        for f in m.faces.iter() {
            let (a, n) = (f.index_begin as usize, f.num_indices as usize);
            if a + n > n_idx {
                return Err(err(format!(
                    "mesh {:?}: a face runs past its indices",
                    &*m.element.name
                )));
            }
            crate::count_polygon(&mut counts, n);
            if n < 3 {
                continue;
            }
            poly.clear();
            poly.extend(a..a + n);
            if place.mirrors() {
                poly.reverse();
            }
            for t in crate::polygon_triangles(n) {
                let c = t.map(|k| poly[k]);
                let mut t = [0u32; 3];
                for (j, &i) in c.iter().enumerate() {
                    t[j] =
                        (pbase + index(&m.vertex_indices, i, m.vertices.len(), "vertex")?) as u32;
                }
                mesh.triangles.push(t);
                if normals.exists {
                    let mut t = [0u32; 3];
                    for (j, &i) in c.iter().enumerate() {
                        t[j] = (nbase + index(&normals.indices, i, normals.values.len(), "normal")?)
                            as u32;
                    }
                    normal_corners.push(t);
                }
                if uvs.exists {
                    let mut t = [0u32; 3];
                    for (j, &i) in c.iter().enumerate() {
                        t[j] = (ubase + index(&uvs.indices, i, uvs.values.len(), "uv")?) as u32;
                    }
                    uv_corners.push(t);
                }
            }
        }
    }
    if all_normals {
        mesh.normal_corners = normal_corners;
    } else {
        mesh.normals.clear();
    }
    if all_uvs {
        mesh.uv_corners = uv_corners;
    } else {
        mesh.uvs.clear();
    }
    // Corner lists of meshes that lacked an attribute were not filled: keep all or none.
    crate::drop_partial_corners(&mut mesh);
    mesh.polygons = counts;
    let s = &scene.settings;
    mesh.up_axis = match s.axes.up {
        ufbx::CoordinateAxis::PositiveX => Some(0),
        ufbx::CoordinateAxis::PositiveY => Some(1),
        ufbx::CoordinateAxis::PositiveZ => Some(2),
        _ => None,
    };
    mesh.meters_per_unit = Some(s.unit_meters).filter(|m| m.is_finite() && *m > 0.0);
    Ok((mesh, objects))
}
