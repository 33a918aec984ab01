//! meshrig as a library: from a static mesh to a skinned, named rig in one call, and
//! every stage on its own.
//!
//! [`rig_file`] reads a mesh (OBJ, OFF, PLY, STL, glTF/GLB, COLLADA, FBX), and [`rig`]
//! runs the five stages on one already in memory — graph conversion ([`mesh_graph`]),
//! Laplacian contraction ([`contract`]), the joint tree ([`skeletonize`]), skin weights
//! ([`skinweights`]) — with the same defaults as the binaries; [`write_dae`] and
//! [`write_glb`] export it ([`collada_write`], [`gltf_write`]).
//!
//! ```
//! # fn main() -> Result<(), meshrig::Error> {
//! let mesh = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/cat_lowres.obj");
//! let rig = meshrig::rig_file(mesh.as_ref(), &meshrig::Options::default())?;
//! assert!(rig.skeleton.joints.len() > 5);
//! // Every vertex's weights sum to one.
//! for v in 0..rig.offsets.len() - 1 {
//!     let sum: f64 = rig.influences_of(v).iter().map(|i| i.weight).sum();
//!     assert!((sum - 1.0).abs() < 1e-6);
//! }
//! let glb = meshrig::write_glb(&rig, &Default::default())?;
//! assert_eq!(&glb[..4], b"glTF");
//! # Ok(())
//! # }
//! ```
//!
//! Stage options are plain structs; what the body was classified as, and a `.dae` with the
//! binary's defaults:
//!
//! ```
//! # fn main() -> Result<(), meshrig::Error> {
//! use meshrig::{skeletonize, Options};
//! let mesh = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/hand_lowres.obj");
//! let options = Options {
//!     skeleton: skeletonize::Options { scheme: skeletonize::Scheme::Blender, ..Default::default() },
//!     ..Default::default()
//! };
//! let rig = meshrig::rig_file(mesh.as_ref(), &options)?;
//! let body = rig.skeleton.report.body.as_ref().expect("the body is classified");
//! assert_eq!(body.kind, meshrig::rig_ir::BodyKind::Hand);
//! let mut dae = Vec::new();
//! meshrig::write_dae(&rig, &meshrig::collada_write::Options::for_rig(&rig), &mut dae)?;
//! assert!(String::from_utf8(dae).unwrap().contains("<library_controllers>"));
//! # Ok(())
//! # }
//! ```

use std::path::Path;

pub use collada_write;
pub use contract;
pub use gltf_write;
pub use mesh_graph;
pub use mesh_io;
pub use rig_geom;
pub use rig_ir;
pub use rig_ir::{Rig, SourceMesh};
pub use skeletonize;
pub use skinweights;

/// Every stage's options (each stage's `Default` is its binary's default).
#[derive(Debug, Clone, Default)]
pub struct Options {
    pub graph: mesh_graph::Options,
    pub contract: contract::Options,
    pub skeleton: skeletonize::Options,
    pub skin: skinweights::Options,
}

/// Why a mesh could not be rigged or written: the stage and its own error.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{0}")]
    Load(#[from] mesh_io::LoadError),
    #[error("mesh-graph: {0}")]
    Graph(#[from] mesh_graph::Error),
    #[error("contract: {0}")]
    Contract(#[from] contract::Error),
    #[error("skeletonize: {0}")]
    Skeletonize(#[from] skeletonize::Error),
    #[error("skinweights: {0}")]
    Skin(#[from] skinweights::Error),
    #[error("collada-write: {0}")]
    Collada(#[from] collada_write::Error),
    #[error("gltf-write: {0}")]
    Gltf(#[from] gltf_write::Error),
}

/// Rigs `mesh`: the four stages up to skin weights.
pub fn rig(mesh: SourceMesh, options: &Options) -> Result<Rig, Error> {
    let graph = mesh_graph::run(mesh, &options.graph)?;
    let contracted = contract::run(graph, &options.contract)?;
    let skeleton = skeletonize::run(contracted, &options.skeleton)?;
    Ok(skinweights::run(skeleton, &options.skin)?)
}

/// Reads the mesh at `path` (its format from its content and extension) and rigs it.
pub fn rig_file(path: &Path, options: &Options) -> Result<Rig, Error> {
    rig(mesh_io::load_path(path, None)?, options)
}

/// The rig as a COLLADA 1.5 document written to `out`
/// ([`collada_write::Options::for_rig`] gives the defaults the binary uses).
pub fn write_dae(
    rig: &Rig,
    options: &collada_write::Options,
    out: impl std::io::Write,
) -> Result<(), Error> {
    Ok(collada_write::write_document(rig, options, out)?)
}

/// The rig as a binary glTF (`.glb`) ([`gltf_write::Options::for_rig`] gives the defaults
/// the binary uses).
pub fn write_glb(rig: &Rig, options: &gltf_write::Options) -> Result<Vec<u8>, Error> {
    Ok(gltf_write::build(rig, options)?.glb()?)
}
