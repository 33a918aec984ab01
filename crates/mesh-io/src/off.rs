//! Object File Format (ascii): `[ST][C][N]OFF`, counts, vertices, faces `n i0 … in-1`.
//! Colours and other per-element extras after the required numbers are ignored.

use rig_ir::{PolygonCounts, SourceMesh};

use crate::{count_polygon, triangulate, LoadError};

const FMT: &str = "OFF";

pub(crate) fn is_off_keyword(w: &str) -> bool {
    let w = w.strip_prefix("ST").unwrap_or(w);
    let w = w.strip_prefix('C').unwrap_or(w);
    let w = w.strip_prefix('N').unwrap_or(w);
    w == "OFF"
}

fn syntax(line: usize, message: impl Into<String>) -> LoadError {
    LoadError::Syntax { format: FMT, line, message: message.into() }
}

/// Lines with content, comments stripped, with 1-based line numbers.
fn content_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines().enumerate().filter_map(|(n, l)| {
        let l = l.split('#').next().unwrap_or("").trim();
        (!l.is_empty()).then_some((n + 1, l))
    })
}

pub(crate) fn read(bytes: &[u8]) -> Result<SourceMesh, LoadError> {
    let text = std::str::from_utf8(bytes).map_err(|e| LoadError::Header {
        format: FMT,
        message: format!(
            "not ascii text at byte {} (binary OFF is not supported)",
            e.valid_up_to()
        ),
    })?;
    let mut lines = content_lines(text);
    let (line, first) =
        lines.next().ok_or(LoadError::Header { format: FMT, message: "no OFF keyword".into() })?;
    let mut words = first.split_whitespace();
    let key = words.next().unwrap_or("");
    if !is_off_keyword(key) {
        return Err(LoadError::Header {
            format: FMT,
            message: format!("expected OFF, found `{key}`"),
        });
    }
    // Counts may follow the keyword on the same line.
    let mut rest: Vec<&str> = words.collect();
    let mut count_line = line;
    if rest.is_empty() {
        let (l, c) = lines.next().ok_or(LoadError::Header {
            format: FMT,
            message: "missing vertex/face counts".into(),
        })?;
        rest = c.split_whitespace().collect();
        count_line = l;
    }
    let parse_count = |w: Option<&&str>, what: &str| -> Result<u64, LoadError> {
        w.and_then(|w| w.parse::<u64>().ok())
            .ok_or_else(|| syntax(count_line, format!("expected the {what} count")))
    };
    let nv = parse_count(rest.first(), "vertex")?;
    let nf = parse_count(rest.get(1), "face")?;
    // Each vertex needs at least "0 0 0\n" (6 bytes), each face "3 0 0 0\n" (8 bytes).
    let remaining = bytes.len();
    if nv.saturating_mul(6) > remaining as u64 {
        return Err(LoadError::HostileCount {
            format: FMT,
            what: "vertices",
            count: nv,
            bytes: remaining,
        });
    }
    if nf.saturating_mul(8) > remaining as u64 {
        return Err(LoadError::HostileCount {
            format: FMT,
            what: "faces",
            count: nf,
            bytes: remaining,
        });
    }
    let mut mesh = SourceMesh::default();
    mesh.positions.reserve(nv as usize);
    for k in 0..nv {
        let (line, l) = lines.next().ok_or_else(|| LoadError::Truncated {
            format: FMT,
            message: format!("header promises {nv} vertices, file ends after {k}"),
        })?;
        let mut p = [0.0; 3];
        let mut it = l.split_whitespace();
        for c in &mut p {
            let w = it.next().ok_or_else(|| syntax(line, "vertex needs 3 coordinates"))?;
            *c = w.parse().map_err(|_| syntax(line, format!("`{w}` is not a number")))?;
        }
        mesh.positions.push(p);
    }
    let mut polygons = PolygonCounts::default();
    let mut poly = Vec::new();
    mesh.triangles.reserve(nf as usize);
    for k in 0..nf {
        let (line, l) = lines.next().ok_or_else(|| LoadError::Truncated {
            format: FMT,
            message: format!("header promises {nf} faces, file ends after {k}"),
        })?;
        let mut it = l.split_whitespace();
        let n: usize = it
            .next()
            .and_then(|w| w.parse().ok())
            .ok_or_else(|| syntax(line, "face must start with its vertex count"))?;
        if n > l.len() {
            return Err(syntax(line, format!("face claims {n} vertices")));
        }
        poly.clear();
        for _ in 0..n {
            let w = it.next().ok_or_else(|| syntax(line, format!("face needs {n} indices")))?;
            let i: i64 = w.parse().map_err(|_| syntax(line, format!("`{w}` is not an index")))?;
            if i < 0 || i as u64 >= nv {
                return Err(LoadError::IndexOutOfRange {
                    line: Some(line),
                    face: k as usize,
                    index: i,
                    count: nv as usize,
                });
            }
            poly.push(i as u32);
        }
        count_polygon(&mut polygons, n);
        triangulate(&poly, &mut mesh.triangles);
    }
    mesh.polygons = polygons;
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_counts_on_keyword_line_and_comments() {
        let m = read(b"OFF 4 2 0\n# c\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3 255 0 0\n3 0 1 2\n")
            .unwrap();
        assert_eq!(m.positions.len(), 4);
        assert_eq!(m.triangles.len(), 3);
        assert_eq!(m.polygons.quads, 1);
    }

    #[test]
    fn huge_counts_fail_before_allocating() {
        let e = read(b"OFF\n1000000000000 1 0\n0 0 0\n").unwrap_err().to_string();
        assert!(e.contains("promises 1000000000000 vertices"), "{e}");
    }

    #[test]
    fn out_of_range_index_names_line() {
        let e = read(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n").unwrap_err().to_string();
        assert!(e.contains("line 6") && e.contains("vertex 3"), "{e}");
    }
}
