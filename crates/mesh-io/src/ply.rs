//! Stanford PLY: ascii, binary_little_endian and binary_big_endian 1.0.
//!
//! `vertex` gives positions (x, y, z), and, when present, normals (nx, ny, nz) and UVs
//! (u/v, s/t or texture_u/texture_v), which are per vertex, so their corner indices are
//! the triangle's own. `face` lists (`vertex_indices` or `vertex_index`) of any length are
//! triangulated (`polygon_triangles`); `tristrips` (`-1` restarts strips) are unrolled. Other elements and
//! properties are skipped. Counts in the header are checked against the bytes present
//! before anything is allocated.

use rig_ir::{PolygonCounts, SourceMesh};

use crate::{count_polygon, triangulate, LoadError};

const FMT: &str = "PLY";

#[derive(Debug, Clone, Copy, PartialEq)]
enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Ty {
    fn parse(s: &str) -> Option<Ty> {
        Some(match s {
            "char" | "int8" => Ty::I8,
            "uchar" | "uint8" => Ty::U8,
            "short" | "int16" => Ty::I16,
            "ushort" | "uint16" => Ty::U16,
            "int" | "int32" => Ty::I32,
            "uint" | "uint32" => Ty::U32,
            "float" | "float32" => Ty::F32,
            "double" | "float64" => Ty::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Ty::I8 | Ty::U8 => 1,
            Ty::I16 | Ty::U16 => 2,
            Ty::I32 | Ty::U32 | Ty::F32 => 4,
            Ty::F64 => 8,
        }
    }
}

#[derive(Debug, Clone)]
enum PropKind {
    Scalar(Ty),
    List(Ty, Ty),
}

#[derive(Debug, Clone)]
struct Prop {
    name: String,
    kind: PropKind,
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: u64,
    props: Vec<Prop>,
}

impl Element {
    /// Fewest bytes one record can take in a binary file.
    fn min_binary_size(&self) -> usize {
        self.props
            .iter()
            .map(|p| match p.kind {
                PropKind::Scalar(t) => t.size(),
                PropKind::List(c, _) => c.size(),
            })
            .sum()
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

fn header_err(message: impl Into<String>) -> LoadError {
    LoadError::Header { format: FMT, message: message.into() }
}

fn parse_header(bytes: &[u8]) -> Result<(Encoding, Vec<Element>, usize), LoadError> {
    // The header is ascii and ends with "end_header\n" (or "\r\n").
    let limit = bytes.len().min(1 << 20);
    let mut pos = 0;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut first = true;
    loop {
        let Some(nl) = bytes[pos..limit].iter().position(|&b| b == b'\n') else {
            return Err(header_err("no end_header line"));
        };
        let raw = &bytes[pos..pos + nl];
        pos += nl + 1;
        let line = std::str::from_utf8(raw).map_err(|_| header_err("header is not ascii"))?.trim();
        if first {
            if line != "ply" {
                return Err(header_err("first line is not `ply`"));
            }
            first = false;
            continue;
        }
        let mut w = line.split_whitespace();
        match w.next() {
            Some("format") => {
                encoding = Some(match w.next() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary_little_endian") => Encoding::Little,
                    Some("binary_big_endian") => Encoding::Big,
                    other => return Err(header_err(format!("unknown format {other:?}"))),
                });
            }
            Some("element") => {
                let name = w.next().ok_or_else(|| header_err("element without a name"))?;
                let count: u64 = w
                    .next()
                    .and_then(|c| c.parse().ok())
                    .ok_or_else(|| header_err(format!("element `{name}` has no valid count")))?;
                elements.push(Element { name: name.to_string(), count, props: Vec::new() });
            }
            Some("property") => {
                let el =
                    elements.last_mut().ok_or_else(|| header_err("property before any element"))?;
                let t = w.next().unwrap_or("");
                let kind = if t == "list" {
                    let (c, i) = (w.next().unwrap_or(""), w.next().unwrap_or(""));
                    let (Some(c), Some(i)) = (Ty::parse(c), Ty::parse(i)) else {
                        return Err(header_err(format!("bad list property types `{c} {i}`")));
                    };
                    if matches!(c, Ty::F32 | Ty::F64) {
                        return Err(header_err("list count type must be an integer"));
                    }
                    PropKind::List(c, i)
                } else {
                    PropKind::Scalar(
                        Ty::parse(t).ok_or_else(|| header_err(format!("unknown type `{t}`")))?,
                    )
                };
                let name = w.next().ok_or_else(|| header_err("property without a name"))?;
                el.props.push(Prop { name: name.to_string(), kind });
            }
            Some("end_header") => break,
            Some("comment") | Some("obj_info") | None => {}
            Some(other) => return Err(header_err(format!("unknown header line `{other}`"))),
        }
    }
    let encoding = encoding.ok_or_else(|| header_err("no format line"))?;
    Ok((encoding, elements, pos))
}

/// Reads values from the body, ascii tokens or binary.
struct Body<'a> {
    bytes: &'a [u8],
    pos: usize,
    encoding: Encoding,
}

impl Body<'_> {
    fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }

    fn truncated(&self, el: &str, k: u64) -> LoadError {
        LoadError::Truncated { format: FMT, message: format!("file ends inside {el} {k}") }
    }

    fn read(&mut self, ty: Ty, el: &str, k: u64) -> Result<f64, LoadError> {
        match self.encoding {
            Encoding::Ascii => {
                let b = self.bytes;
                while self.pos < b.len() && b[self.pos].is_ascii_whitespace() {
                    self.pos += 1;
                }
                let start = self.pos;
                while self.pos < b.len() && !b[self.pos].is_ascii_whitespace() {
                    self.pos += 1;
                }
                if start == self.pos {
                    return Err(self.truncated(el, k));
                }
                let tok = std::str::from_utf8(&b[start..self.pos]).unwrap_or("?");
                let v: f64 = tok.parse().map_err(|_| LoadError::Syntax {
                    format: FMT,
                    line: 1 + b[..start].iter().filter(|&&c| c == b'\n').count(),
                    message: format!("`{tok}` in {el} {k} is not a number"),
                })?;
                if !matches!(ty, Ty::F32 | Ty::F64) && v.fract() != 0.0 {
                    return Err(LoadError::Syntax {
                        format: FMT,
                        line: 1 + b[..start].iter().filter(|&&c| c == b'\n').count(),
                        message: format!("`{tok}` in {el} {k} should be an integer"),
                    });
                }
                Ok(v)
            }
            enc => {
                let n = ty.size();
                if self.remaining() < n {
                    return Err(self.truncated(el, k));
                }
                let mut buf = [0u8; 8];
                buf[..n].copy_from_slice(&self.bytes[self.pos..self.pos + n]);
                self.pos += n;
                if enc == Encoding::Big {
                    buf[..n].reverse();
                }
                let b = buf;
                Ok(match ty {
                    Ty::I8 => b[0] as i8 as f64,
                    Ty::U8 => b[0] as f64,
                    Ty::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
                    Ty::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
                    Ty::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                    Ty::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                    Ty::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                    Ty::F64 => f64::from_le_bytes(b),
                })
            }
        }
    }
}

/// Where a vertex property goes.
#[derive(Clone, Copy)]
enum Slot {
    Pos(usize),
    Normal(usize),
    Uv(usize),
    Skip,
}

pub(crate) fn read(bytes: &[u8]) -> Result<SourceMesh, LoadError> {
    let (encoding, elements, body_start) = parse_header(bytes)?;
    let mut body = Body { bytes, pos: body_start, encoding };
    let mut mesh = SourceMesh::default();
    let mut polygons = PolygonCounts::default();
    let mut has_vertices = false;
    let mut normals_present = false;
    let mut uvs_present = false;
    let mut poly: Vec<u32> = Vec::new();
    let mut nv = 0u64;

    for el in &elements {
        if el.props.is_empty() || el.count == 0 {
            continue;
        }
        // Refuse counts the file cannot hold, before any allocation.
        let min = match encoding {
            Encoding::Ascii => 2 * el.props.len(),
            _ => el.min_binary_size().max(1),
        };
        let remaining = body.remaining();
        if el.count.saturating_mul(min as u64) > remaining as u64 {
            return Err(LoadError::HostileCount {
                format: FMT,
                what: if el.name == "vertex" { "vertices" } else { "records" },
                count: el.count,
                bytes: remaining,
            });
        }
        let name = el.name.as_str();
        match name {
            "vertex" => {
                has_vertices = true;
                nv = el.count;
                let slots: Vec<Slot> = el
                    .props
                    .iter()
                    .map(|p| match p.name.as_str() {
                        "x" => Slot::Pos(0),
                        "y" => Slot::Pos(1),
                        "z" => Slot::Pos(2),
                        "nx" => Slot::Normal(0),
                        "ny" => Slot::Normal(1),
                        "nz" => Slot::Normal(2),
                        "u" | "s" | "texture_u" | "texture_s" => Slot::Uv(0),
                        "v" | "t" | "texture_v" | "texture_t" => Slot::Uv(1),
                        _ => Slot::Skip,
                    })
                    .collect();
                let has = |f: fn(&Slot) -> bool| slots.iter().filter(|s| f(s)).count();
                if has(|s| matches!(s, Slot::Pos(_))) != 3 {
                    return Err(header_err("vertex element needs x, y and z properties"));
                }
                normals_present = has(|s| matches!(s, Slot::Normal(_))) == 3;
                uvs_present = has(|s| matches!(s, Slot::Uv(_))) == 2;
                let n = el.count as usize;
                mesh.positions.reserve(n);
                if normals_present {
                    mesh.normals.reserve(n);
                }
                if uvs_present {
                    mesh.uvs.reserve(n);
                }
                for k in 0..el.count {
                    let (mut p, mut nrm, mut uv) = ([0.0; 3], [0.0; 3], [0.0; 2]);
                    for (prop, slot) in el.props.iter().zip(&slots) {
                        match prop.kind {
                            PropKind::Scalar(t) => {
                                let v = body.read(t, "vertex", k)?;
                                match *slot {
                                    Slot::Pos(i) => p[i] = v,
                                    Slot::Normal(i) => nrm[i] = v,
                                    Slot::Uv(i) => uv[i] = v,
                                    Slot::Skip => {}
                                }
                            }
                            PropKind::List(c, t) => skip_list(&mut body, c, t, "vertex", k)?,
                        }
                    }
                    mesh.positions.push(p);
                    if normals_present {
                        mesh.normals.push(nrm);
                    }
                    if uvs_present {
                        mesh.uvs.push(uv);
                    }
                }
            }
            "face" | "tristrips" => {
                if !has_vertices {
                    return Err(header_err(format!("`{name}` comes before `vertex`")));
                }
                let is_index = |p: &Prop| p.name == "vertex_indices" || p.name == "vertex_index";
                if !el.props.iter().any(|p| is_index(p) && matches!(p.kind, PropKind::List(..))) {
                    return Err(header_err(format!("`{name}` has no vertex_indices list")));
                }
                for k in 0..el.count {
                    for prop in &el.props {
                        match prop.kind {
                            PropKind::List(c, t) if is_index(prop) => {
                                let n = body.read(c, name, k)?;
                                if n < 0.0 || n > body.remaining() as f64 {
                                    return Err(LoadError::Truncated {
                                        format: FMT,
                                        message: format!("{name} {k} claims {n} indices"),
                                    });
                                }
                                poly.clear();
                                for _ in 0..n as usize {
                                    let i = body.read(t, name, k)?;
                                    if name == "tristrips" && i == -1.0 {
                                        poly.push(u32::MAX);
                                        continue;
                                    }
                                    if i < 0.0 || i >= nv as f64 {
                                        return Err(LoadError::IndexOutOfRange {
                                            line: None,
                                            face: k as usize,
                                            index: i as i64,
                                            count: nv as usize,
                                        });
                                    }
                                    poly.push(i as u32);
                                }
                                if name == "face" {
                                    count_polygon(&mut polygons, poly.len());
                                    triangulate(&poly, &mut mesh.triangles);
                                } else {
                                    unroll_strips(&poly, &mut mesh.triangles, &mut polygons);
                                }
                            }
                            PropKind::List(c, t) => skip_list(&mut body, c, t, name, k)?,
                            PropKind::Scalar(t) => {
                                body.read(t, name, k)?;
                            }
                        }
                    }
                }
            }
            _ => {
                for k in 0..el.count {
                    for prop in &el.props {
                        match prop.kind {
                            PropKind::List(c, t) => skip_list(&mut body, c, t, name, k)?,
                            PropKind::Scalar(t) => {
                                body.read(t, name, k)?;
                            }
                        }
                    }
                }
            }
        }
    }
    if !has_vertices {
        return Err(header_err("no vertex element"));
    }
    if normals_present {
        mesh.normal_corners = mesh.triangles.clone();
    }
    if uvs_present {
        mesh.uv_corners = mesh.triangles.clone();
    }
    mesh.polygons = polygons;
    Ok(mesh)
}

fn skip_list(body: &mut Body<'_>, c: Ty, t: Ty, el: &str, k: u64) -> Result<(), LoadError> {
    let n = body.read(c, el, k)?;
    if n < 0.0 || n > body.remaining() as f64 {
        return Err(body.truncated(el, k));
    }
    for _ in 0..n as usize {
        body.read(t, el, k)?;
    }
    Ok(())
}

/// Triangles of strips separated by `u32::MAX`; orientation alternates within a strip.
fn unroll_strips(strip: &[u32], out: &mut Vec<[u32; 3]>, polygons: &mut PolygonCounts) {
    for run in strip.split(|&i| i == u32::MAX) {
        for k in 2..run.len() {
            let t = if k % 2 == 0 {
                [run[k - 2], run[k - 1], run[k]]
            } else {
                [run[k - 1], run[k - 2], run[k]]
            };
            out.push(t);
            polygons.triangles += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn binary(big: bool) -> Vec<u8> {
        let fmt = if big { "binary_big_endian" } else { "binary_little_endian" };
        let mut b = format!(
            "ply\nformat {fmt} 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty uchar red\nproperty list uchar int vertex_indices\nend_header\n"
        )
        .into_bytes();
        for p in [[0f32, 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]] {
            for c in p {
                b.extend_from_slice(&if big { c.to_be_bytes() } else { c.to_le_bytes() });
            }
        }
        b.push(7);
        b.push(4);
        for i in [0i32, 1, 2, 3] {
            b.extend_from_slice(&if big { i.to_be_bytes() } else { i.to_le_bytes() });
        }
        b
    }

    #[test]
    fn both_endiannesses_give_the_same_quad() {
        let (l, b) = (read(&binary(false)).unwrap(), read(&binary(true)).unwrap());
        assert_eq!(l.positions, b.positions);
        assert_eq!(l.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(l.triangles, b.triangles);
        assert_eq!(l.polygons.quads, 1);
    }

    #[test]
    fn ascii_with_uvs_and_tristrips() {
        let text = "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\nproperty float s\nproperty float t\nelement tristrips 1\nproperty list int int vertex_indices\nend_header\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n1 1 0 1 1\n5 0 1 2 -1 3\n";
        let m = read(text.as_bytes()).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
        assert_eq!(m.uvs.len(), 4);
        assert_eq!(m.uv_corners, m.triangles);
    }

    #[test]
    fn hostile_vertex_count_fails_fast() {
        let text = "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
        let e = read(text.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("1000000000000 vertices"), "{e}");
    }

    #[test]
    fn truncated_binary_is_an_error() {
        let b = binary(false);
        let e = read(&b[..b.len() - 3]).unwrap_err().to_string();
        assert!(e.contains("truncated") && e.contains("face 0"), "{e}");
    }
}
