//! Wavefront OBJ through tobj, after a pre-scan of our own.
//!
//! The pre-scan checks every `v`/`vt`/`vn` line for numbers and every `f` index against
//! the elements defined (1-based; negative = relative to the elements so far; 0 is
//! invalid), so a bad file gets a message with its line number and tobj only ever sees
//! indices that are in range. tobj then parses with separate position/normal/uv indices,
//! and we triangulate its polygons ourselves (`polygon_triangles`: fans up to quads, strips beyond) to count quads and n-gons.

use rig_ir::{PolygonCounts, SourceMesh};

use crate::{count_polygon, triangulate, LoadError};

const FMT: &str = "OBJ";

/// Does this look like OBJ text: a `v ` or `f ` line near the top?
pub(crate) fn looks_like_obj(bytes: &[u8]) -> bool {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    bytes.split(|&b| b == b'\n' || b == b'\r').take(2000).any(|l| {
        let l = trim_ascii(l);
        l.starts_with(b"v ") || l.starts_with(b"f ") || l.starts_with(b"v\t")
    })
}

fn trim_ascii(l: &[u8]) -> &[u8] {
    let start = l.iter().position(|b| !b.is_ascii_whitespace()).unwrap_or(l.len());
    let end = l.iter().rposition(|b| !b.is_ascii_whitespace()).map_or(start, |e| e + 1);
    &l[start..end]
}

fn syntax(line: usize, message: impl Into<String>) -> LoadError {
    LoadError::Syntax { format: FMT, line, message: message.into() }
}

/// Counts and checks elements and indices; see the module docs.
fn prescan(text: &str) -> Result<(), LoadError> {
    let mut counts = [0i64; 3]; // v, vt, vn
                                // Largest positive index seen per kind, with the line and face it was on.
    let mut max_pos: [(i64, usize, usize); 3] = [(0, 0, 0); 3];
    let mut face = 0usize;
    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        let mut words = raw.split_whitespace();
        let Some(key) = words.next() else { continue };
        let (slot, need) = match key {
            "v" => (0, 3),
            "vt" => (1, 2),
            "vn" => (2, 3),
            "f" => {
                let mut corners = 0;
                for w in words {
                    corners += 1;
                    for (kind, part) in w.split('/').enumerate() {
                        if kind > 2 {
                            return Err(syntax(
                                line,
                                format!("face corner `{w}` has too many `/`"),
                            ));
                        }
                        if part.is_empty() {
                            if kind == 0 {
                                return Err(syntax(
                                    line,
                                    format!("face corner `{w}` has no vertex index"),
                                ));
                            }
                            continue;
                        }
                        let i: i64 = part.parse().map_err(|_| {
                            syntax(line, format!("face corner `{w}` is not made of integers"))
                        })?;
                        let what = ["vertex", "texture coordinate", "normal"][kind];
                        if i == 0 {
                            return Err(syntax(
                                line,
                                format!("face refers to {what} 0, but OBJ indices start at 1"),
                            ));
                        }
                        if i < 0 {
                            if -i > counts[kind] {
                                return Err(syntax(
                                    line,
                                    format!(
                                        "face refers to {what} {i}, but only {} are defined before it",
                                        counts[kind]
                                    ),
                                ));
                            }
                        } else if i > max_pos[kind].0 {
                            max_pos[kind] = (i, line, face);
                        }
                    }
                }
                if corners >= 3 {
                    face += 1;
                }
                continue;
            }
            _ => continue,
        };
        let mut got = 0;
        for w in words.take(need) {
            if w.parse::<f64>().is_err() {
                return Err(syntax(line, format!("`{key}` has `{w}`, which is not a number")));
            }
            got += 1;
        }
        if got < need {
            return Err(syntax(line, format!("`{key}` needs {need} numbers, found {got}")));
        }
        counts[slot] += 1;
    }
    for kind in 0..3 {
        let (i, line, face) = max_pos[kind];
        if i > counts[kind] {
            let what = ["vertices", "texture coordinates", "normals"][kind];
            if kind == 0 {
                return Err(LoadError::IndexOutOfRange {
                    line: Some(line),
                    face,
                    index: i,
                    count: counts[0] as usize,
                });
            }
            return Err(syntax(
                line,
                format!(
                    "face {face} refers to {} {i}, but the file has {} {what}",
                    &what[..what.len() - 1],
                    counts[kind]
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
pub(crate) fn read(bytes: &[u8]) -> Result<SourceMesh, LoadError> {
    read_objects(bytes).map(|(m, _)| m)
}

/// The mesh, and where each `o`/`g` object's triangles start.
pub(crate) fn read_objects(bytes: &[u8]) -> Result<(SourceMesh, Vec<(String, usize)>), LoadError> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        LoadError::Obj(format!("not UTF-8 text (invalid byte at offset {})", e.valid_up_to()))
    })?;
    // A byte-order mark would hide the first line's keyword; old Mac files end lines
    // with CR alone, which tobj does not split on.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let normalised;
    let text = if text.contains('\r') {
        normalised = text.replace("\r\n", "\n").replace('\r', "\n");
        normalised.as_str()
    } else {
        text
    };
    let bytes = text.as_bytes();
    prescan(text)?;
    let options = tobj::LoadOptions {
        triangulate: false,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let mut reader = std::io::Cursor::new(bytes);
    let (models, _materials) =
        tobj::load_obj_buf(&mut reader, &options, |_| Err(tobj::LoadError::OpenFileFailed))
            .map_err(|e| LoadError::Obj(e.to_string()))?;

    let mut mesh = SourceMesh::default();
    let mut polygons = PolygonCounts::default();
    // Normals/UVs are kept only if every model has them for every corner.
    let all_normals = models
        .iter()
        .all(|m| m.mesh.indices.is_empty() || m.mesh.normal_indices.len() == m.mesh.indices.len());
    let all_uvs = models.iter().all(|m| {
        m.mesh.indices.is_empty() || m.mesh.texcoord_indices.len() == m.mesh.indices.len()
    });
    let mut poly = Vec::new();
    let mut objects = Vec::with_capacity(models.len());
    for model in &models {
        objects.push((model.name.clone(), mesh.triangles.len()));
        let m = &model.mesh;
        let (p0, n0, t0) =
            (mesh.positions.len() as u32, mesh.normals.len() as u32, mesh.uvs.len() as u32);
        mesh.positions.extend(m.positions.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
        if all_normals {
            mesh.normals.extend(m.normals.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
        }
        if all_uvs {
            mesh.uvs.extend(m.texcoords.chunks_exact(2).map(|c| [c[0], c[1]]));
        }
        let arities: Vec<u32> = if m.face_arities.is_empty() {
            vec![3; m.indices.len() / 3]
        } else {
            m.face_arities.clone()
        };
        let mut at = 0usize;
        for &a in &arities {
            let a = a as usize;
            if at + a > m.indices.len() {
                return Err(LoadError::Obj("face list is inconsistent".into()));
            }
            count_polygon(&mut polygons, a);
            if a >= 3 {
                poly.clear();
                poly.extend(m.indices[at..at + a].iter().map(|&i| i + p0));
                triangulate(&poly, &mut mesh.triangles);
                if all_normals {
                    poly.clear();
                    poly.extend(m.normal_indices[at..at + a].iter().map(|&i| i + n0));
                    triangulate(&poly, &mut mesh.normal_corners);
                }
                if all_uvs {
                    poly.clear();
                    poly.extend(m.texcoord_indices[at..at + a].iter().map(|&i| i + t0));
                    triangulate(&poly, &mut mesh.uv_corners);
                }
            }
            at += a;
        }
    }
    crate::drop_partial_corners(&mut mesh);
    mesh.polygons = polygons;
    Ok((mesh, objects))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(s: &str) -> Result<SourceMesh, LoadError> {
        read(s.as_bytes())
    }

    #[test]
    fn quads_are_fan_triangulated_and_counted() {
        let m = load("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nf 1 2 3 4\nf 1 2 5\n").unwrap();
        assert_eq!(m.triangles.len(), 3);
        assert_eq!(m.polygons, PolygonCounts { triangles: 1, quads: 1, ngons: 0 });
    }

    #[test]
    fn negative_relative_indices_resolve() {
        let m = load("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n").unwrap();
        assert_eq!(m.triangles.len(), 1);
        let t = m.triangles[0];
        let p: Vec<_> = t.iter().map(|&i| m.positions[i as usize]).collect();
        assert_eq!(p, vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    }

    #[test]
    fn separate_uv_and_normal_corners_are_kept() {
        let m = load(
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nvn 0 0 1\nf 1/4/1 2/2/1 3/3/1\n",
        )
        .unwrap();
        assert_eq!(m.uv_corners.len(), 1);
        assert_eq!(m.uvs[m.uv_corners[0][0] as usize], [1.0, 1.0]);
        assert_eq!(m.normal_corners.len(), 1);
    }

    #[test]
    fn index_zero_is_a_line_numbered_error() {
        let e = load("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n").unwrap_err().to_string();
        assert!(e.contains("line 4") && e.contains("start at 1"), "{e}");
    }

    #[test]
    fn index_past_the_end_names_the_face_and_count() {
        let e = load("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n").unwrap_err().to_string();
        assert!(e.contains("vertex 9") && e.contains("3 vertices") && e.contains("line 5"), "{e}");
    }

    #[test]
    fn bad_uv_index_is_an_error_not_a_panic() {
        let e =
            load("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/-9 2/1 3/1\n").unwrap_err().to_string();
        assert!(e.contains("texture coordinate -9"), "{e}");
    }

    #[test]
    fn short_vertex_line_is_an_error() {
        let e = load("v 0 0\n").unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("3 numbers"), "{e}");
    }
}
