//! Why a mesh could not be read.

/// A load failure; messages are for the person who fed the file in.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error("{0}")]
    Io(#[source] std::io::Error),
    #[error("file is empty")]
    Empty,
    #[error("not a mesh file this tool reads (OBJ, OFF, PLY, STL, glTF/GLB, COLLADA, FBX, optionally gzipped); use --format to force one")]
    UnknownFormat,
    #[error("gzip stream inflates to more than {} MiB (the input limit; raise it with --max-input-gib)", limit >> 20)]
    Inflated { limit: u64 },
    #[error("gzip stream is corrupt: {0}")]
    Gzip(String),
    #[error("{format} line {line}: {message}")]
    Syntax { format: &'static str, line: usize, message: String },
    #[error("{format} header: {message}")]
    Header { format: &'static str, message: String },
    #[error("{format} file is truncated: {message}")]
    Truncated { format: &'static str, message: String },
    #[error("{format} header promises {count} {what}, but the file holds only {bytes} more bytes")]
    HostileCount { format: &'static str, what: &'static str, count: u64, bytes: usize },
    #[error("{}face {face} refers to vertex {index}, but the file has {count} vertices", line.map(|l| format!("line {l}: ")).unwrap_or_default())]
    IndexOutOfRange { line: Option<usize>, face: usize, index: i64, count: usize },
    #[error("{what} {index} has a non-finite coordinate ({:?})", value)]
    NonFinite { what: &'static str, index: usize, value: [f64; 3] },
    #[error(
        "vertex {index} is at {:?}, beyond ±1e15 in every unit: no real model is that large",
        value
    )]
    Huge { index: usize, value: [f64; 3] },
    #[error("mesh has no faces ({vertices} vertices): meshrig rigs surfaces, not point clouds")]
    NoFaces { vertices: usize },
    #[error("no object called {name:?} (the file has: {names})")]
    NoSuchObject { name: String, names: String },
    #[error("FBX: {0}")]
    Fbx(String),
    #[error("COLLADA: {0}")]
    Collada(String),
    #[error("glTF: {0}")]
    Gltf(String),
    #[error("OBJ: {0}")]
    Obj(String),
    #[error("reader produced an inconsistent mesh: {0}")]
    Inconsistent(String),
}
