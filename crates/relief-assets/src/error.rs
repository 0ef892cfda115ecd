//! The importers' one error type: every variant names the file and says what in it is wrong, so a
//! user can act on the message. Problems an import survives (a missing texture, an optional
//! extension) are not errors but [`crate::Imported::warnings`].

use std::path::PathBuf;

use relief_core::MeshError;
use relief_core::world::WorldError;

/// A model file that cannot be imported. Every variant's `path` is the model file as the caller
/// named it (not a buffer or image it refers to); indices are the file's own (glTF's zero-based
/// array indices).
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The model file cannot be read: missing, not a regular file, too large, or an I/O error.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The model file.
        path: PathBuf,
        /// The operating system's (or the size check's) error.
        source: std::io::Error,
    },
    /// The file's extension names no format this build reads.
    #[error("{}: unsupported model format `{extension}`; supported: {}", path.display(), supported_formats())]
    UnsupportedFormat {
        /// The model file.
        path: PathBuf,
        /// The extension with its dot (`.xyz`), or `(none)`.
        extension: String,
    },
    /// The `gltf` crate cannot parse or validate the document.
    #[error("{}: not a valid glTF 2.0 file: {source}", path.display())]
    Gltf {
        /// The model file.
        path: PathBuf,
        /// The parser's error.
        source: gltf::Error,
    },
    /// The file lists an extension in `extensionsRequired` that Relief does not implement.
    #[error(
        "{}: requires glTF extension `{extension}`, which Relief does not support (supported: {})",
        path.display(),
        crate::gltf_import::SUPPORTED_EXTENSIONS.join(", ")
    )]
    RequiredExtension {
        /// The model file.
        path: PathBuf,
        /// The extension's name, such as `KHR_draco_mesh_compression`.
        extension: String,
    },
    /// A glTF buffer cannot be had: its file or data URI is unreadable, refused by the read policy,
    /// or shorter than the file claims.
    #[error("{}: buffer {buffer}: {why}", path.display())]
    Buffer {
        /// The model file.
        path: PathBuf,
        /// Index into the glTF `buffers` array.
        buffer: usize,
        /// What is wrong with it.
        why: String,
    },
    /// A glTF accessor points outside its buffer view or has an unusable type.
    #[error("{}: accessor {accessor}: {why}", path.display())]
    Accessor {
        /// The model file.
        path: PathBuf,
        /// Index into the glTF `accessors` array.
        accessor: usize,
        /// What is wrong with it.
        why: String,
    },
    /// A glTF mesh primitive cannot be turned into a Relief mesh (a `POSITION` naming no
    /// accessor, indices out of range, a non-finite position, a bad attribute accessor).
    /// Primitives that are not triangles are skipped with a warning instead.
    #[error("{}: mesh {mesh} (`{name}`), primitive {primitive}: {why}", path.display())]
    Primitive {
        /// The model file.
        path: PathBuf,
        /// Index into the glTF `meshes` array.
        mesh: usize,
        /// The mesh's name, or `mesh<index>` when it has none.
        name: String,
        /// Index into the mesh's `primitives`.
        primitive: usize,
        /// What is wrong with it.
        why: String,
    },
    /// Geometry that reached Relief's mesh layout still breaks its contract ([`MeshError`]), in
    /// any format.
    #[error("{}: mesh `{name}`: {source}", path.display())]
    Mesh {
        /// The model file.
        path: PathBuf,
        /// The mesh's name as [`crate::ImportedMesh::name`] would give it.
        name: String,
        /// The broken contract.
        source: MeshError,
    },
    /// A glTF node is unusable: reached twice in the hierarchy, a non-finite transform, bad
    /// `EXT_mesh_gpu_instancing` data.
    #[error("{}: node {node}: {why}", path.display())]
    Node {
        /// The model file.
        path: PathBuf,
        /// Index into the glTF `nodes` array.
        node: usize,
        /// What is wrong with it.
        why: String,
    },
    /// An OBJ line that cannot be read (its number counts from 1, continuation lines included).
    #[error("{}: line {line}: object `{object}`: {why}", path.display())]
    ObjLine {
        /// The model file.
        path: PathBuf,
        /// The line's number, from 1.
        line: usize,
        /// The `o`/`g` object the line belongs to.
        object: String,
        /// What is wrong with it.
        why: String,
    },
    /// An OBJ object whose faces, once read, do not make a mesh.
    #[error("{}: object `{name}`: {why}", path.display())]
    ObjMesh {
        /// The model file.
        path: PathBuf,
        /// The `o`/`g` object's name.
        name: String,
        /// What is wrong with it.
        why: String,
    },
    /// Assimp refused the file (its message) or a mesh in it is unusable.
    #[error("{}: Assimp cannot import it: {message}", path.display())]
    Assimp {
        /// The model file.
        path: PathBuf,
        /// Assimp's message, or what is wrong with the mesh.
        message: String,
    },
    /// The file declares more than [`crate::ImportOptions::budget`] allows (vertices, indices,
    /// instances or texels in total), found out before the memory for them was allocated.
    #[error(
        "{}: over the import budget: at least {found} {what}, more than the {limit} allowed \
         (ImportOptions::budget)",
        path.display()
    )]
    OverBudget {
        /// The model file.
        path: PathBuf,
        /// Which of the budget's counts it is over.
        what: crate::BudgetItem,
        /// That count's limit in the budget.
        limit: u64,
        /// The total counted when the limit was passed: what the file holds is at least this.
        found: u64,
    },
    /// The extension is one of [`crate::ASSIMP_EXTENSIONS`], but this build has no `assimp`
    /// feature.
    #[error(
        "{}: `{extension}` files are read through Assimp, which this build leaves out: build with \
         `--features assimp` (relief-assets), which needs the Debian packages {}",
        path.display(),
        crate::ASSIMP_DEBIAN_PACKAGES
    )]
    AssimpNotBuilt {
        /// The model file.
        path: PathBuf,
        /// The extension, lower case, with its dot (`.fbx`).
        extension: String,
    },
}

/// [`crate::Imported::instantiate`] failed: the world refused an entity or property.
#[derive(Debug, thiserror::Error)]
pub enum InstantiateError {
    /// The world refused a spawn or a property write (a parent that was despawned meanwhile, say).
    #[error("cannot build the imported model in the world: {0}")]
    World(#[from] WorldError),
}

/// The formats [`ImportError::UnsupportedFormat`] lists: this build's, and without the `assimp`
/// feature the ones it would add.
fn supported_formats() -> String {
    let dotted = |list: &[&str]| list.iter().map(|e| format!(".{e}")).collect::<Vec<_>>().join(", ");
    if cfg!(feature = "assimp") {
        dotted(&crate::model_extensions())
    } else {
        format!(
            "{}; with the `assimp` feature also {}",
            dotted(crate::MODEL_EXTENSIONS),
            dotted(crate::ASSIMP_EXTENSIONS)
        )
    }
}
