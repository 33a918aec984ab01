//! STL, ascii (`solid … facet … vertex x y z …`) and binary (80-byte header, `u32`
//! count, 50 bytes a triangle). STL is a triangle soup: corners at bit-identical
//! coordinates become one position here (nothing moves; STL has no normals or UVs whose
//! seams that could lose), so the exported model is a connected mesh rather than loose
//! triangles. Facet normals are not kept (they are per face).

use rig_ir::{PolygonCounts, SourceMesh};

use crate::LoadError;

const FMT: &str = "STL";

/// Binary STL: the size is exactly `84 + 50 n` for the count stored at byte 80.
pub(crate) fn looks_binary(bytes: &[u8]) -> bool {
    if bytes.len() < 84 {
        return false;
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
    84 + 50 * n == bytes.len() as u64
}

pub(crate) fn read(bytes: &[u8]) -> Result<SourceMesh, LoadError> {
    let mut mesh = if looks_binary(bytes) || !bytes.starts_with(b"solid") {
        read_binary(bytes)?
    } else {
        read_ascii(bytes)?
    };
    weld_identical(&mut mesh);
    Ok(mesh)
}

/// Merges positions with bit-identical coordinates (0.0 and -0.0 alike), keeping the first
/// occurrence's order.
fn weld_identical(mesh: &mut SourceMesh) {
    let mut id: std::collections::HashMap<[u64; 3], u32> =
        std::collections::HashMap::with_capacity(mesh.positions.len() / 4);
    let mut kept = Vec::with_capacity(mesh.positions.len() / 4);
    let remap: Vec<u32> = mesh
        .positions
        .iter()
        .map(|p| {
            let key = p.map(|x| if x == 0.0 { 0 } else { x.to_bits() });
            *id.entry(key).or_insert_with(|| {
                kept.push(*p);
                kept.len() as u32 - 1
            })
        })
        .collect();
    for t in &mut mesh.triangles {
        *t = t.map(|v| remap[v as usize]);
    }
    mesh.positions = kept;
}

fn read_binary(bytes: &[u8]) -> Result<SourceMesh, LoadError> {
    if bytes.len() < 84 {
        return Err(LoadError::Truncated {
            format: FMT,
            message: format!("{} bytes, shorter than the 84-byte binary header", bytes.len()),
        });
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
    let body = bytes.len() - 84;
    if n.saturating_mul(50) > body as u64 {
        return Err(LoadError::HostileCount {
            format: FMT,
            what: "triangles",
            count: n,
            bytes: body,
        });
    }
    let mut mesh = SourceMesh::default();
    let n = n as usize;
    mesh.positions.reserve(3 * n);
    mesh.triangles.reserve(n);
    for rec in bytes[84..84 + 50 * n].chunks_exact(50) {
        let f = |o: usize| f32::from_le_bytes([rec[o], rec[o + 1], rec[o + 2], rec[o + 3]]) as f64;
        let base = mesh.positions.len() as u32;
        for c in 0..3 {
            let o = 12 + 12 * c;
            mesh.positions.push([f(o), f(o + 4), f(o + 8)]);
        }
        mesh.triangles.push([base, base + 1, base + 2]);
    }
    mesh.polygons = PolygonCounts { triangles: n as u64, ..Default::default() };
    Ok(mesh)
}

fn read_ascii(bytes: &[u8]) -> Result<SourceMesh, LoadError> {
    let text = std::str::from_utf8(bytes).map_err(|e| LoadError::Syntax {
        format: FMT,
        line: 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count(),
        message: "not ascii text".into(),
    })?;
    let mut mesh = SourceMesh::default();
    let mut corner = 0;
    let mut last_line = 0;
    for (n, l) in text.lines().enumerate() {
        let mut it = l.split_whitespace();
        match it.next() {
            Some("vertex") => {
                let mut p = [0.0; 3];
                for c in &mut p {
                    let w = it.next().ok_or_else(|| LoadError::Syntax {
                        format: FMT,
                        line: n + 1,
                        message: "vertex needs 3 coordinates".into(),
                    })?;
                    *c = w.parse().map_err(|_| LoadError::Syntax {
                        format: FMT,
                        line: n + 1,
                        message: format!("`{w}` is not a number"),
                    })?;
                }
                mesh.positions.push(p);
                corner += 1;
                if corner == 3 {
                    let b = mesh.positions.len() as u32 - 3;
                    mesh.triangles.push([b, b + 1, b + 2]);
                    corner = 0;
                }
            }
            Some("endloop") if corner != 0 => {
                return Err(LoadError::Syntax {
                    format: FMT,
                    line: n + 1,
                    message: "facet loop does not have 3 vertices".into(),
                })
            }
            _ => {}
        }
        last_line = n + 1;
    }
    if corner != 0 {
        return Err(LoadError::Truncated {
            format: FMT,
            message: format!("ends inside a facet at line {last_line}"),
        });
    }
    mesh.polygons = PolygonCounts { triangles: mesh.triangles.len() as u64, ..Default::default() };
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ascii_and_binary_agree() {
        let ascii = b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
        let a = read(ascii).unwrap();
        let mut bin = vec![0u8; 80];
        bin.extend_from_slice(&1u32.to_le_bytes());
        bin.extend_from_slice(&[0u8; 12]);
        for p in [[0f32, 0., 0.], [1., 0., 0.], [0., 1., 0.]] {
            for c in p {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        bin.extend_from_slice(&[0, 0]);
        let b = read(&bin).unwrap();
        assert_eq!(a.positions, b.positions);
        assert_eq!(a.triangles, b.triangles);
    }

    #[test]
    fn corners_at_the_same_point_are_one_position() {
        // Two triangles of a square, sharing an edge; one corner written as -0.
        let ascii = b"solid t
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 1 0 0
vertex 1 1 0
endloop
endfacet
facet normal 0 0 1
outer loop
vertex -0 0 0
vertex 1 1 0
vertex 0 1 0
endloop
endfacet
endsolid t
";
        let m = read(ascii).unwrap();
        assert_eq!(
            m.positions,
            [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]]
        );
        assert_eq!(m.triangles, [[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn binary_count_beyond_file_is_refused() {
        let mut bin = vec![0u8; 80];
        bin.extend_from_slice(&u32::MAX.to_le_bytes());
        bin.extend_from_slice(&[0u8; 50]);
        let e = read(&bin).unwrap_err().to_string();
        assert!(e.contains("promises 4294967295 triangles"), "{e}");
    }
}
