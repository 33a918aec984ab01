//! Checks run on every payload after decoding and before encoding.

use crate::{Contracted, MeshGraph, Real, Rig, Skeleton, SourceMesh, WeldedMesh};

/// A payload that breaks an invariant downstream code relies on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ValidationError {
    #[error("{what} {index} is not finite")]
    NonFinite { what: &'static str, index: usize },
    #[error("{what} {index} has a coordinate beyond ±{limit:e}")]
    Huge { what: &'static str, index: usize, limit: Real },
    #[error("{what} {index} refers to {target} {value}, but there are only {len}")]
    IndexOutOfRange {
        what: &'static str,
        index: usize,
        target: &'static str,
        value: u64,
        len: usize,
    },
    #[error("{what} has {got} entries, expected {expected}")]
    LengthMismatch { what: &'static str, got: usize, expected: usize },
    #[error("edge {index} ({a}, {b}) is not ordered a < b, or not sorted and unique")]
    BadEdge { index: usize, a: u32, b: u32 },
    #[error("the mirror plane's normal is not a unit vector or its residual is not finite")]
    BadMirror,
    #[error("up axis {0} is not 0, 1 or 2")]
    BadAxis(u8),
    #[error("scale {0} is not a positive finite number")]
    BadScale(Real),
    #[error("mesh has no triangles")]
    NoTriangles,
    #[error("joint {joint}: {why}")]
    BadJoint { joint: usize, why: String },
    #[error("vertex {vertex}: {why}")]
    BadWeights { vertex: usize, why: String },
}

/// Validation after decoding; see the crate docs.
pub trait Validate {
    fn validate(&self) -> Result<(), ValidationError>;
}

/// The largest coordinate a point in the user's units may have: far beyond any real
/// model in any unit, and far enough from `f64::MAX` that distances and products of such
/// coordinates stay finite.
pub const USER_LIMIT: Real = 1e15;
/// The same for normalised coordinates (the mesh's bounding box has unit diagonal).
pub const NORMALIZED_LIMIT: Real = 1e3;

fn finite<const N: usize>(what: &'static str, pts: &[[Real; N]]) -> Result<(), ValidationError> {
    match pts.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        Some(index) => Err(ValidationError::NonFinite { what, index }),
        None => Ok(()),
    }
}

/// Finite and within ±`limit`.
fn within<const N: usize>(
    what: &'static str,
    pts: &[[Real; N]],
    limit: Real,
) -> Result<(), ValidationError> {
    finite(what, pts)?;
    match pts.iter().position(|p| p.iter().any(|c| !(c.abs() <= limit))) {
        Some(index) => Err(ValidationError::Huge { what, index, limit }),
        None => Ok(()),
    }
}

fn in_range(
    what: &'static str,
    tris: &[[u32; 3]],
    target: &'static str,
    len: usize,
) -> Result<(), ValidationError> {
    for (index, t) in tris.iter().enumerate() {
        if let Some(&v) = t.iter().find(|&&v| v as usize >= len) {
            return Err(ValidationError::IndexOutOfRange {
                what,
                index,
                target,
                value: v.into(),
                len,
            });
        }
    }
    Ok(())
}

/// Every entry of `ids` (one per `what`) is below `len`.
fn ids_in_range(
    what: &'static str,
    ids: &[u32],
    target: &'static str,
    len: usize,
) -> Result<(), ValidationError> {
    match ids.iter().position(|&v| v as usize >= len) {
        Some(index) => Err(ValidationError::IndexOutOfRange {
            what,
            index,
            target,
            value: ids[index].into(),
            len,
        }),
        None => Ok(()),
    }
}

fn corners(
    what: &'static str,
    corners: &[[u32; 3]],
    triangles: usize,
    target: &'static str,
    len: usize,
) -> Result<(), ValidationError> {
    if !corners.is_empty() && corners.len() != triangles {
        return Err(ValidationError::LengthMismatch {
            what,
            got: corners.len(),
            expected: triangles,
        });
    }
    in_range(what, corners, target, len)
}

impl Validate for SourceMesh {
    fn validate(&self) -> Result<(), ValidationError> {
        within("source position", &self.positions, USER_LIMIT)?;
        finite("source normal", &self.normals)?;
        finite("source uv", &self.uvs)?;
        in_range("source triangle", &self.triangles, "position", self.positions.len())?;
        let n = self.triangles.len();
        corners("source normal corners", &self.normal_corners, n, "normal", self.normals.len())?;
        corners("source uv corners", &self.uv_corners, n, "uv", self.uvs.len())?;
        if self.up_axis.is_some_and(|a| a > 2) {
            return Err(ValidationError::BadAxis(self.up_axis.unwrap_or(0)));
        }
        if let Some(m) = self.meters_per_unit.filter(|m| !(m.is_finite() && *m > 0.0)) {
            return Err(ValidationError::BadScale(m));
        }
        Ok(())
    }
}

impl Validate for WeldedMesh {
    fn validate(&self) -> Result<(), ValidationError> {
        within("welded position", &self.positions, NORMALIZED_LIMIT)?;
        in_range("welded triangle", &self.triangles, "vertex", self.positions.len())?;
        let len = self.positions.len();
        ids_in_range("source vertex", &self.vertex_of_source, "welded vertex", len)?;
        Ok(())
    }
}

impl Validate for MeshGraph {
    fn validate(&self) -> Result<(), ValidationError> {
        self.source.validate()?;
        self.welded.validate()?;
        if self.welded.vertex_of_source.len() != self.source.positions.len() {
            return Err(ValidationError::LengthMismatch {
                what: "welded vertex_of_source",
                got: self.welded.vertex_of_source.len(),
                expected: self.source.positions.len(),
            });
        }
        if self.welded.triangles.is_empty() {
            return Err(ValidationError::NoTriangles);
        }
        let n = self.normalization;
        if !(n.scale.is_finite() && n.scale > 0.0) {
            return Err(ValidationError::BadScale(n.scale));
        }
        within("normalisation centre", &[n.center], USER_LIMIT)?;
        let len = self.welded.positions.len();
        let mut prev: Option<(u32, u32)> = None;
        for (index, e) in self.edges.iter().enumerate() {
            if e.b as usize >= len {
                return Err(ValidationError::IndexOutOfRange {
                    what: "edge",
                    index,
                    target: "welded vertex",
                    value: e.b.into(),
                    len,
                });
            }
            if e.a >= e.b || prev.is_some_and(|p| p >= (e.a, e.b)) {
                return Err(ValidationError::BadEdge { index, a: e.a, b: e.b });
            }
            prev = Some((e.a, e.b));
        }
        for (index, e) in self.removed_edges.iter().enumerate() {
            if e[0] >= e[1] || e[1] as usize >= len {
                return Err(ValidationError::BadEdge { index, a: e[0], b: e[1] });
            }
        }
        Ok(())
    }
}

impl Validate for Contracted {
    fn validate(&self) -> Result<(), ValidationError> {
        self.graph.validate()?;
        let n = self.graph.welded.positions.len();
        if self.positions.len() != n {
            return Err(ValidationError::LengthMismatch {
                what: "contracted positions",
                got: self.positions.len(),
                expected: n,
            });
        }
        within("contracted position", &self.positions, NORMALIZED_LIMIT)?;
        for it in &self.kept_iterations {
            if it.len() != n {
                return Err(ValidationError::LengthMismatch {
                    what: "kept iteration",
                    got: it.len(),
                    expected: n,
                });
            }
            within("kept iteration position", it, NORMALIZED_LIMIT)?;
        }
        if let Some(px) = &self.proxy {
            let m = px.contracted.len();
            within("proxy contracted position", &px.contracted, NORMALIZED_LIMIT)?;
            within("proxy rest position", &px.rest, NORMALIZED_LIMIT)?;
            if px.rest.len() != m {
                return Err(ValidationError::LengthMismatch {
                    what: "proxy rest positions",
                    got: px.rest.len(),
                    expected: m,
                });
            }
            if let Some(pg) = &px.graph {
                pg.validate()?;
                if pg.welded.positions.len() != m {
                    return Err(ValidationError::LengthMismatch {
                        what: "proxy graph vertices",
                        got: pg.welded.positions.len(),
                        expected: m,
                    });
                }
            }
            if px.vertex_of.len() != n {
                return Err(ValidationError::LengthMismatch {
                    what: "proxy vertex_of",
                    got: px.vertex_of.len(),
                    expected: n,
                });
            }
            ids_in_range("welded vertex", &px.vertex_of, "proxy vertex", m)?;
            in_range("proxy triangle", &px.triangles, "proxy vertex", m)?;
            for (index, e) in px.edges.iter().enumerate() {
                if e[0] >= e[1] || e[1] as usize >= m {
                    return Err(ValidationError::BadEdge { index, a: e[0], b: e[1] });
                }
            }
        }
        Ok(())
    }
}

impl Validate for Skeleton {
    fn validate(&self) -> Result<(), ValidationError> {
        self.contracted.validate()?;
        let n = self.contracted.graph.welded.positions.len();
        let bad = |joint: usize, why: String| Err(ValidationError::BadJoint { joint, why });
        if self.joints.is_empty() {
            return bad(0, "the skeleton has no joints".into());
        }
        // The writers orient bind frames by the mirror plane: it must be a plane.
        if let Some(m) = &self.report.mirror {
            let unit = (m.normal.iter().map(|c| c * c).sum::<Real>().sqrt() - 1.0).abs() < 1e-6;
            if !(unit && m.residual.is_finite()) {
                return Err(ValidationError::BadMirror);
            }
            within("mirror plane point", &[m.point], NORMALIZED_LIMIT.max(USER_LIMIT))?;
        }
        if self.joint_of_vertex.len() != n {
            return Err(ValidationError::LengthMismatch {
                what: "joint_of_vertex",
                got: self.joint_of_vertex.len(),
                expected: n,
            });
        }
        let mut seen = vec![false; n];
        for (j, joint) in self.joints.iter().enumerate() {
            if !joint.position.iter().all(|c| c.abs() <= USER_LIMIT) || !joint.volume.is_finite() {
                return bad(j, format!("position or volume not finite or beyond ±{USER_LIMIT:e}"));
            }
            match joint.parent {
                None if j != 0 => {
                    return bad(j, "only joint 0 (the root) may lack a parent".into())
                }
                Some(_) if j == 0 => return bad(j, "the root has a parent".into()),
                Some(p) if p as usize >= j => {
                    return bad(j, format!("parent {p} does not come before its child"))
                }
                _ => {}
            }
            for &v in &joint.vertices {
                if v as usize >= n || seen[v as usize] {
                    return bad(j, format!("vertex {v} is out of range or in two joints"));
                }
                seen[v as usize] = true;
                if self.joint_of_vertex[v as usize] as usize != j {
                    return bad(j, format!("vertex {v} is listed here but mapped elsewhere"));
                }
            }
        }
        if let Some(v) = seen.iter().position(|s| !s) {
            return Err(ValidationError::BadJoint {
                joint: 0,
                why: format!("vertex {v} belongs to no joint"),
            });
        }
        Ok(())
    }
}

impl Validate for Rig {
    fn validate(&self) -> Result<(), ValidationError> {
        self.skeleton.validate()?;
        let n = self.skeleton.contracted.graph.welded.positions.len();
        let joints = self.skeleton.joints.len();
        let max = self.params.max_influences as usize;
        if max == 0 {
            return Err(ValidationError::BadWeights {
                vertex: 0,
                why: "max_influences is 0".into(),
            });
        }
        if !(self.params.falloff.is_finite() && self.params.falloff > 0.0) {
            return Err(ValidationError::BadWeights {
                vertex: 0,
                why: format!("falloff {} is not a positive number", self.params.falloff),
            });
        }
        if self.offsets.len() != n + 1 {
            return Err(ValidationError::LengthMismatch {
                what: "weight offsets",
                got: self.offsets.len(),
                expected: n + 1,
            });
        }
        if self.offsets[0] != 0 || self.offsets[n] as usize != self.influences.len() {
            return Err(ValidationError::BadWeights {
                vertex: 0,
                why: "weight offsets do not span the influence list".into(),
            });
        }
        if self.report.dominant_vertices.len() != joints {
            return Err(ValidationError::LengthMismatch {
                what: "dominant_vertices",
                got: self.report.dominant_vertices.len(),
                expected: joints,
            });
        }
        for i in 0..n {
            let bad = |why: String| Err(ValidationError::BadWeights { vertex: i, why });
            let (a, b) = (self.offsets[i] as usize, self.offsets[i + 1] as usize);
            if b < a {
                return bad("weight offsets decrease".into());
            }
            if b > self.influences.len() {
                return bad("weight offsets run past the influence list".into());
            }
            let inf = &self.influences[a..b];
            if inf.is_empty() || inf.len() > max {
                return bad(format!("{} influences (allowed 1 to {max})", inf.len()));
            }
            let mut sum = 0.0;
            for (k, x) in inf.iter().enumerate() {
                if x.joint as usize >= joints {
                    return bad(format!("joint {} out of range ({joints} joints)", x.joint));
                }
                if !(x.weight > 0.0 && x.weight <= 1.0) {
                    return bad(format!("weight {} is not in (0, 1]", x.weight));
                }
                if inf[..k].iter().any(|y| y.joint == x.joint) {
                    return bad(format!("joint {} listed twice", x.joint));
                }
                sum += x.weight;
            }
            if (sum - 1.0).abs() > 1e-6 {
                return bad(format!("weights sum to {sum}, not 1"));
            }
        }
        Ok(())
    }
}
