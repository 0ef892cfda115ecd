//! The importers' one error type: every variant names the file and says what in it is wrong, so a
//! user can act on the message. Problems an import survives (a missing texture, an optional
//! extension) are not errors but [`crate::Imported::warnings`].

use std::path::PathBuf;

use relief_core::MeshError;
use relief_core::world::WorldError;

#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    #[error("{}: cannot read: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{}: unsupported model format `{extension}`; supported: .gltf, .glb, .obj", path.display())]
    UnsupportedFormat { path: PathBuf, extension: String },
    #[error("{}: not a valid glTF 2.0 file: {source}", path.display())]
    Gltf { path: PathBuf, source: gltf::Error },
    #[error(
        "{}: requires glTF extension `{extension}`, which Relief does not support (supported: {})",
        path.display(),
        crate::gltf_import::SUPPORTED_EXTENSIONS.join(", ")
    )]
    RequiredExtension { path: PathBuf, extension: String },
    #[error("{}: buffer {buffer}: {why}", path.display())]
    Buffer { path: PathBuf, buffer: usize, why: String },
    #[error("{}: accessor {accessor}: {why}", path.display())]
    Accessor { path: PathBuf, accessor: usize, why: String },
    #[error("{}: mesh {mesh} (`{name}`), primitive {primitive}: {why}", path.display())]
    Primitive { path: PathBuf, mesh: usize, name: String, primitive: usize, why: String },
    #[error("{}: mesh `{name}`: {source}", path.display())]
    Mesh { path: PathBuf, name: String, source: MeshError },
    #[error("{}: node {node}: {why}", path.display())]
    Node { path: PathBuf, node: usize, why: String },
    /// An OBJ line that cannot be read (its number counts from 1, continuation lines included).
    #[error("{}: line {line}: object `{object}`: {why}", path.display())]
    ObjLine { path: PathBuf, line: usize, object: String, why: String },
    #[error("{}: object `{name}`: {why}", path.display())]
    ObjMesh { path: PathBuf, name: String, why: String },
    /// Assimp refused the file (its message) or a mesh in it is unusable.
    #[error("{}: Assimp cannot import it: {message}", path.display())]
    Assimp { path: PathBuf, message: String },
    #[error(
        "{}: `{extension}` files are read through Assimp, which this build leaves out: build with \
         `--features assimp` (relief-assets), which needs the Debian packages {}",
        path.display(),
        crate::ASSIMP_DEBIAN_PACKAGES
    )]
    AssimpNotBuilt { path: PathBuf, extension: String },
}

/// [`crate::Imported::instantiate`] failed: the world refused an entity or property.
#[derive(Debug, thiserror::Error)]
pub enum InstantiateError {
    #[error("cannot build the imported model in the world: {0}")]
    World(#[from] WorldError),
}
