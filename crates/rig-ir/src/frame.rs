//! The frame format: header, bincode payload, validation. Nothing else reads or writes it.

use serde::{de::DeserializeOwned, Serialize};

use crate::{Contracted, MeshGraph, Rig, Skeleton, SourceMesh, Validate, ValidationError};

/// First four bytes of every frame.
pub const MAGIC: [u8; 4] = *b"MRIG";
/// Bumped whenever a payload type changes shape.
pub const FORMAT_VERSION: u16 = 20;
/// The decoder refuses to claim more than this many bytes, whatever sizes a file states.
pub const MAX_FRAME_BYTES: usize = 8 << 30;
const HEADER_LEN: usize = 7;

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_limit::<MAX_FRAME_BYTES>()
}

/// What a frame holds; the byte after the version in the header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PayloadKind {
    SourceMesh = 1,
    MeshGraph = 2,
    Contracted = 3,
    Skeleton = 4,
    Rig = 5,
}

impl PayloadKind {
    pub const ALL: [PayloadKind; 5] = [
        PayloadKind::SourceMesh,
        PayloadKind::MeshGraph,
        PayloadKind::Contracted,
        PayloadKind::Skeleton,
        PayloadKind::Rig,
    ];

    pub fn from_byte(b: u8) -> Option<PayloadKind> {
        PayloadKind::ALL.into_iter().find(|k| *k as u8 == b)
    }

    /// The name used in messages, e.g. "mesh-graph".
    pub fn name(self) -> &'static str {
        match self {
            PayloadKind::SourceMesh => "source-mesh",
            PayloadKind::MeshGraph => "mesh-graph",
            PayloadKind::Contracted => "contracted",
            PayloadKind::Skeleton => "skeleton",
            PayloadKind::Rig => "rig",
        }
    }

    /// The stage binary that writes this kind.
    pub fn producer(self) -> &'static str {
        match self {
            PayloadKind::SourceMesh => "mesh-io",
            PayloadKind::MeshGraph => "mesh-graph",
            PayloadKind::Contracted => "contract",
            PayloadKind::Skeleton => "skeletonize",
            PayloadKind::Rig => "skinweights",
        }
    }
}

/// A decoded header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    pub version: u16,
    pub kind: PayloadKind,
}

/// Why a frame could not be read. Messages are for the person who fed the file in.
#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    #[error("input is empty (expected a meshrig frame)")]
    Empty,
    #[error("not a meshrig frame (it does not start with MRIG){hint}")]
    BadMagic { hint: &'static str },
    #[error("frame is truncated: {len} bytes, shorter than the {HEADER_LEN}-byte header")]
    TruncatedHeader { len: usize },
    #[error(
        "frame has format version {found}, but this build reads version {FORMAT_VERSION}{}",
        if *found > FORMAT_VERSION { " (written by a newer meshrig; upgrade)" } else { " (written by an older meshrig; re-run the pipeline)" }
    )]
    Version { found: u16 },
    #[error("frame has unknown payload kind {0}")]
    UnknownKind(u8),
    #[error("expected a {} frame, got a {} frame from `{}`", expected.name(), got.name(), got.producer())]
    WrongKind { expected: PayloadKind, got: PayloadKind },
    #[error("{} frame is truncated or corrupt: {detail}", kind.name())]
    Corrupt { kind: PayloadKind, detail: String },
    #[error("{} frame has {extra} unexpected bytes after its payload", kind.name())]
    TrailingBytes { kind: PayloadKind, extra: usize },
    #[error("{} frame is invalid: {source}", kind.name())]
    Invalid {
        kind: PayloadKind,
        #[source]
        source: ValidationError,
    },
    #[error("could not encode frame: {0}")]
    Encode(String),
}

/// A payload type that has its own frame kind.
pub trait Payload: Serialize + DeserializeOwned + Validate {
    const KIND: PayloadKind;
}

impl Payload for SourceMesh {
    const KIND: PayloadKind = PayloadKind::SourceMesh;
}
impl Payload for MeshGraph {
    const KIND: PayloadKind = PayloadKind::MeshGraph;
}
impl Payload for Contracted {
    const KIND: PayloadKind = PayloadKind::Contracted;
}
impl Payload for Skeleton {
    const KIND: PayloadKind = PayloadKind::Skeleton;
}
impl Payload for Rig {
    const KIND: PayloadKind = PayloadKind::Rig;
}

/// Any frame, for tools (like `rig-inspect`) that accept every kind.
#[derive(Debug, Clone, PartialEq)]
pub enum Frame {
    SourceMesh(Box<SourceMesh>),
    MeshGraph(Box<MeshGraph>),
    Contracted(Box<Contracted>),
    Skeleton(Box<Skeleton>),
    Rig(Box<Rig>),
}

impl Frame {
    pub fn kind(&self) -> PayloadKind {
        match self {
            Frame::SourceMesh(_) => PayloadKind::SourceMesh,
            Frame::MeshGraph(_) => PayloadKind::MeshGraph,
            Frame::Contracted(_) => PayloadKind::Contracted,
            Frame::Skeleton(_) => PayloadKind::Skeleton,
            Frame::Rig(_) => PayloadKind::Rig,
        }
    }
}

/// Reads and checks the 7-byte header.
pub fn peek_header(bytes: &[u8]) -> Result<Header, FrameError> {
    if bytes.is_empty() {
        return Err(FrameError::Empty);
    }
    if !bytes.starts_with(&MAGIC[..bytes.len().min(4)]) || bytes.len() < 4 {
        if bytes.len() < 4 && MAGIC.starts_with(bytes) {
            return Err(FrameError::TruncatedHeader { len: bytes.len() });
        }
        return Err(FrameError::BadMagic { hint: magic_hint(bytes) });
    }
    if bytes.len() < HEADER_LEN {
        return Err(FrameError::TruncatedHeader { len: bytes.len() });
    }
    let version = u16::from_le_bytes([bytes[4], bytes[5]]);
    if version != FORMAT_VERSION {
        return Err(FrameError::Version { found: version });
    }
    let kind = PayloadKind::from_byte(bytes[6]).ok_or(FrameError::UnknownKind(bytes[6]))?;
    Ok(Header { version, kind })
}

fn magic_hint(bytes: &[u8]) -> &'static str {
    let head = &bytes[..bytes.len().min(64)];
    let text = String::from_utf8_lossy(head);
    let t = text.trim_start();
    if t.starts_with("ply") || t.starts_with("OFF") || t.starts_with("solid") {
        "; it looks like a mesh file: run `mesh-graph` on it first"
    } else if t.starts_with("v ")
        || t.starts_with('#')
        || t.starts_with("mtllib")
        || t.starts_with("o ")
    {
        "; it looks like an OBJ mesh: run `mesh-graph` on it first"
    } else if t.starts_with("<?xml") || t.starts_with("<COLLADA") {
        "; it looks like an XML/COLLADA document"
    } else {
        ""
    }
}

fn decode_body<T: Payload>(bytes: &[u8]) -> Result<T, FrameError> {
    let body = &bytes[HEADER_LEN..];
    let (value, used): (T, usize) = bincode::serde::decode_from_slice(body, config())
        .map_err(|e| FrameError::Corrupt { kind: T::KIND, detail: decode_detail(&e) })?;
    if used != body.len() {
        return Err(FrameError::TrailingBytes { kind: T::KIND, extra: body.len() - used });
    }
    value.validate().map_err(|source| FrameError::Invalid { kind: T::KIND, source })?;
    Ok(value)
}

fn decode_detail(e: &bincode::error::DecodeError) -> String {
    use bincode::error::DecodeError as D;
    match e {
        D::UnexpectedEnd { .. } => "it ends early".to_string(),
        D::LimitExceeded => format!("it claims more than {MAX_FRAME_BYTES} bytes"),
        other => other.to_string(),
    }
}

/// Decodes and validates a frame of the kind `T`.
pub fn decode_payload<T: Payload>(bytes: &[u8]) -> Result<T, FrameError> {
    let header = peek_header(bytes)?;
    if header.kind != T::KIND {
        return Err(FrameError::WrongKind { expected: T::KIND, got: header.kind });
    }
    decode_body(bytes)
}

/// Decodes and validates a frame of any kind this build knows.
pub fn decode_frame(bytes: &[u8]) -> Result<Frame, FrameError> {
    let header = peek_header(bytes)?;
    Ok(match header.kind {
        PayloadKind::SourceMesh => Frame::SourceMesh(Box::new(decode_body(bytes)?)),
        PayloadKind::MeshGraph => Frame::MeshGraph(Box::new(decode_body(bytes)?)),
        PayloadKind::Contracted => Frame::Contracted(Box::new(decode_body(bytes)?)),
        PayloadKind::Skeleton => Frame::Skeleton(Box::new(decode_body(bytes)?)),
        PayloadKind::Rig => Frame::Rig(Box::new(decode_body(bytes)?)),
    })
}

/// Checks a payload as every frame writer does before writing it.
pub fn validate_frame<T: Payload>(value: &T) -> Result<(), FrameError> {
    value.validate().map_err(|source| FrameError::Invalid { kind: T::KIND, source })
}

/// Encodes a payload with its header. Validates first: a writer only emits valid frames.
pub fn encode_frame<T: Payload>(value: &T) -> Result<Vec<u8>, FrameError> {
    validate_frame(value)?;
    encode_unvalidated(value)
}

/// Writes a payload with its header to `out` as [`encode_frame`] encodes it, streaming: no
/// buffer of the frame's size (koala_1600k's frames are 140 MB; building one in a growing
/// buffer cost more in copies and fresh pages than the encoding). Does not validate: call
/// [`validate_frame`] first. Returns the bytes written.
pub fn write_unvalidated<T: Payload>(
    value: &T,
    out: &mut impl std::io::Write,
) -> Result<usize, FrameError> {
    let io = |e: std::io::Error| FrameError::Encode(e.to_string());
    out.write_all(&MAGIC).map_err(io)?;
    out.write_all(&FORMAT_VERSION.to_le_bytes()).map_err(io)?;
    out.write_all(&[T::KIND as u8]).map_err(io)?;
    let body = bincode::serde::encode_into_std_write(value, out, config())
        .map_err(|e| FrameError::Encode(e.to_string()))?;
    Ok(HEADER_LEN + body)
}

/// Encodes without validating: only for tests that hand-craft broken frames to check that
/// readers refuse them.
#[doc(hidden)]
pub fn encode_unvalidated<T: Payload>(value: &T) -> Result<Vec<u8>, FrameError> {
    let mut out = Vec::with_capacity(1 << 16);
    write_unvalidated(value, &mut out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        BodyKind, BodyReport, ContractParams, EdgeKind, GraphEdge, GraphReport, Joint,
        Normalization, SkeletonReport, StopReason, WeldedMesh,
    };

    fn tetra_source() -> SourceMesh {
        SourceMesh {
            name: "tetra".into(),
            format: "obj".into(),
            positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]],
            ..Default::default()
        }
    }

    fn tetra_graph() -> MeshGraph {
        let source = tetra_source();
        let mut edges = Vec::new();
        for a in 0..4u32 {
            for b in a + 1..4 {
                edges.push(GraphEdge { a, b, kind: EdgeKind::Mesh });
            }
        }
        MeshGraph {
            welded: WeldedMesh {
                positions: source.positions.clone(),
                triangles: source.triangles.clone(),
                vertex_of_source: vec![0, 1, 2, 3],
            },
            source,
            normalization: Normalization::IDENTITY,
            edges,
            removed_edges: vec![],
            report: GraphReport::default(),
        }
    }

    /// A skeleton frame whose body report claims a 7 GB naming-scheme string is refused
    /// ("ends early") before anything of that size is allocated (found by the frame
    /// fuzzer: the string was decoded without the bound the other strings have).
    #[test]
    fn a_huge_scheme_length_in_the_body_report_is_refused() {
        let g = tetra_graph();
        let contracted = Contracted {
            positions: g.welded.positions.clone(),
            graph: g,
            params: ContractParams {
                w_l0: 1.0,
                w_h0: 1.0,
                s_l: 2.0,
                max_w_l: 2048.0,
                max_w_h: 10000.0,
                target_ratio: 0.01,
                max_iterations: 1,
                medial_weight: 0.0,
                min_step: 0.0,
                proxy_vertices: 0,
                by_volume: true,
            },
            iterations: vec![],
            stop: StopReason::Converged,
            kept_iterations: vec![],
            proxy: None,
        };
        let marker = "SCHEMEMARKER";
        let skeleton = Skeleton {
            contracted,
            joints: vec![Joint {
                name: "root".into(),
                position: [0.2, 0.2, 0.2],
                parent: None,
                vertices: vec![0, 1, 2, 3],
                volume: 0.0,
            }],
            joint_of_vertex: vec![0; 4],
            report: SkeletonReport {
                body: Some(BodyReport {
                    kind: BodyKind::Other,
                    confidence: 0.0,
                    up: [0.0, 1.0, 0.0],
                    forward: [0.0, 0.0, 1.0],
                    scheme: marker.into(),
                    merged: 0,
                    added: 0,
                    split: 0,
                    hubs_split: 0,
                }),
                ..Default::default()
            },
        };
        let good = encode_frame(&skeleton).unwrap();
        assert_eq!(decode_payload::<Skeleton>(&good).unwrap(), skeleton);
        let at = good.windows(marker.len()).position(|w| w == marker.as_bytes()).unwrap();
        assert_eq!(good[at - 1] as usize, marker.len(), "a one-byte varint length");
        let mut bad = good[..at - 1].to_vec();
        bad.push(0xfd);
        bad.extend_from_slice(&7_000_000_000u64.to_le_bytes());
        bad.extend_from_slice(&good[at..]);
        let vm_peak_kib = || -> Option<u64> {
            let s = std::fs::read_to_string("/proc/self/status").ok()?;
            s.lines().find(|l| l.starts_with("VmPeak:"))?.split_whitespace().nth(1)?.parse().ok()
        };
        let before = vm_peak_kib();
        let e = decode_frame(&bad).unwrap_err().to_string();
        assert!(e.contains("ends early"), "{e}");
        if let (Some(a), Some(b)) = (before, vm_peak_kib()) {
            // Unbounded, the 7 GB shows here even where the allocation succeeds lazily.
            assert!(b - a < 1 << 20, "peak virtual memory grew by {} MiB", (b - a) >> 10);
        }
    }

    #[test]
    fn round_trip_is_exact_and_deterministic() {
        let g = tetra_graph();
        let a = encode_frame(&g).unwrap();
        assert_eq!(a, encode_frame(&g).unwrap());
        assert_eq!(&a[..4], b"MRIG");
        assert_eq!(decode_payload::<MeshGraph>(&a).unwrap(), g);
        assert_eq!(decode_frame(&a).unwrap().kind(), PayloadKind::MeshGraph);
    }

    #[test]
    fn wrong_kind_names_both_kinds_and_the_producer() {
        let bytes = encode_frame(&tetra_source()).unwrap();
        let e = decode_payload::<MeshGraph>(&bytes).unwrap_err().to_string();
        assert_eq!(e, "expected a mesh-graph frame, got a source-mesh frame from `mesh-io`");
    }

    #[test]
    fn future_version_and_bad_magic_and_truncation() {
        let mut bytes = encode_frame(&tetra_graph()).unwrap();
        let full = bytes.clone();
        bytes[4] = (FORMAT_VERSION + 1) as u8;
        let e = decode_payload::<MeshGraph>(&bytes).unwrap_err().to_string();
        let newer = format!("version {}", FORMAT_VERSION + 1);
        assert!(e.contains(&newer) && e.contains("newer"), "{e}");
        let e = decode_payload::<MeshGraph>(b"v 0 0 0\n").unwrap_err().to_string();
        assert!(e.contains("not a meshrig frame") && e.contains("OBJ"), "{e}");
        for cut in [3, 6, 7, 20, full.len() - 1] {
            let e = decode_payload::<MeshGraph>(&full[..cut]).unwrap_err().to_string();
            assert!(e.contains("truncated"), "cut {cut}: {e}");
        }
        assert!(matches!(decode_payload::<MeshGraph>(&[]), Err(FrameError::Empty)));
        let mut extra = full.clone();
        extra.push(0);
        assert!(matches!(
            decode_payload::<MeshGraph>(&extra),
            Err(FrameError::TrailingBytes { .. })
        ));
    }

    #[test]
    fn hostile_length_prefix_does_not_allocate_or_panic() {
        // Header, then a name whose varint length claims u64::MAX bytes.
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        bytes.push(PayloadKind::SourceMesh as u8);
        bytes.push(0xFD); // bincode varint marker for a u64
        bytes.extend_from_slice(&u64::MAX.to_le_bytes());
        assert!(decode_payload::<SourceMesh>(&bytes).is_err());
    }

    #[test]
    fn invalid_payload_is_refused_after_decoding() {
        let mut g = tetra_graph();
        g.welded.triangles[1] = [0, 1, 99];
        // Encoding validates too, so craft the bytes by hand.
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        bytes.push(PayloadKind::MeshGraph as u8);
        bincode::serde::encode_into_std_write(&g, &mut bytes, config()).unwrap();
        let e = decode_payload::<MeshGraph>(&bytes).unwrap_err().to_string();
        assert_eq!(
            e,
            "mesh-graph frame is invalid: welded triangle 1 refers to vertex 99, but there are only 4"
        );
        assert!(encode_frame(&g).is_err());
    }
}
