//! Model import for Relief: glTF 2.0 (`.gltf` with `.bin` and images, `.glb`, data URIs) and
//! OBJ/MTL, turned into relief-core meshes, textures and materials plus a node tree that
//! [`Imported::instantiate`] builds as entities or [`Imported::to_scene`] renders directly.
//!
//! This crate owns reading files and converting their conventions into Relief's; it never touches
//! the GPU. Relief's conventions (right-handed, +Y up, UV (0, 0) at the image's top-left, tangent w
//! with bitangent = cross(n, t) · w up the image) are glTF's, so glTF data is used as stored; OBJ's
//! V-up texture coordinates (as Assimp's) are flipped once, at import (`v' = 1 − v`), by one
//! function that every importer needing it shares.
//!
//! Bad input is an [`ImportError`] naming the file and the fault, never a panic, and claimed sizes
//! are checked against the bytes actually present before anything is allocated. What a file
//! declares is bounded too: total vertices, indices, instances and texels are held to an
//! [`ImportBudget`] ([`ImportOptions::budget`], by default one a 4 GiB machine survives), checked
//! from accessor counts, instance counts and image headers before their memory is allocated, and
//! a file beyond it is an [`ImportError::OverBudget`]. What an import
//! survives (an unreadable texture, replaced by a magenta/black checker; an optional extension it
//! ignores; sanitised attributes; a normal map found to store x and y only, read as two-channel
//! ([`ImportOptions::detect_two_channel`])) is listed in [`Imported::warnings`] and logged with
//! `tracing`.

#![warn(missing_docs)]

#[cfg(feature = "assimp")]
mod assimp;
pub mod bake;
mod budget;
mod error;
mod geometry;
mod gltf_import;
mod images;
pub mod manager;
pub mod obj;
mod scene_build;
pub mod texture_tools;
mod uri;

use std::path::Path;

use glam::{Quat, Vec3};
use relief_core::texture::Texture;
use relief_core::{Material, Mesh, Projection};

pub use budget::{BudgetItem, ImportBudget};
pub use error::{ImportError, InstantiateError};
pub use gltf_import::SUPPORTED_EXTENSIONS;
pub use images::fallback_texture;
pub use manager::{AssetManager, AssetState, Handle, TextureUse};
pub use scene_build::{AUTO_FOV_Y, Framing, default_light_rig, framing, framing_camera, scene_bounds};
/// The bounded read policy every importer uses (regular files only, at most [`MAX_FILE_BYTES`]),
/// exposed so other loaders (script texture loading) read files the same way.
pub use uri::{MAX_FILE_BYTES, check_readable, read_bounded};

/// One primitive's geometry, named, with its optional attributes (`TEXCOORD_1`, `COLOR_0`) in
/// [`Mesh::optional`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ImportedMesh {
    /// The glTF mesh name (with `#primitive` when it has several) or the OBJ object name.
    pub name: String,
    /// The geometry in its node's local space and Relief's conventions, tangents included (read
    /// from the file or generated).
    pub mesh: Mesh,
    /// True when the file supplied the tangents (used unchanged) rather than Relief generating them.
    pub tangents_supplied: bool,
}

/// A camera as the file describes it; it looks down its node's local −Z with +Y up.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedCamera {
    /// The file's camera name, or its node's name when it has none.
    pub name: String,
    /// As the file gives it, converted to Relief's form (an orthographic height is the full
    /// extent, twice glTF's `ymag`; a glTF camera without `zfar` gets a distant far plane).
    pub projection: Projection,
    /// Width / height the camera was authored for, when the file says.
    pub aspect_ratio: Option<f32>,
}

/// The closed set of punctual light kinds (KHR_lights_punctual).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ImportedLightKind {
    /// Shines in all directions from its node's origin.
    Point,
    /// A cone around the node's local −Z.
    Spot {
        /// Half-angle of the fully lit core, radians.
        inner_angle: f32,
        /// Half-angle beyond which nothing is lit, radians.
        outer_angle: f32,
    },
    /// Parallel light along the node's local −Z.
    Directional,
}

/// A KHR_lights_punctual light; it shines along its node's local −Z.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedLight {
    /// The file's light name, or its node's name when it has none.
    pub name: String,
    /// Point, spot (with its cone) or directional.
    pub kind: ImportedLightKind,
    /// Linear RGB.
    pub color: Vec3,
    /// As the file gives it: candela for point and spot lights, lux for directional ones.
    pub intensity: f32,
    /// Distance where a point or spot light's influence ends; `None` is unlimited.
    pub range: Option<f32>,
    /// The file's own fall-off `1 / (constant + linear·d + quadratic·d²)` (Assimp formats), drawn
    /// as given; `None` is glTF's inverse-square law.
    pub attenuation: Option<relief_core::Attenuation>,
}

/// One node of the imported hierarchy.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedNode {
    /// The file's node name, `node<index>` when it has none, with `#i` appended for the instances
    /// of `EXT_mesh_gpu_instancing`.
    pub name: String,
    /// Index into [`Imported::nodes`]; always earlier than this node.
    pub parent: Option<usize>,
    /// Relative to the parent node, in the file's units (glTF: metres).
    pub translation: Vec3,
    /// Relative to the parent node; unit length.
    pub rotation: Quat,
    /// Relative to the parent node, applied first.
    pub scale: Vec3,
    /// `(mesh, material)` pairs drawn at this node: indices into [`Imported::meshes`] and
    /// [`Imported::materials`].
    pub instances: Vec<(usize, usize)>,
    /// The camera at this node, looking down its local −Z.
    pub camera: Option<ImportedCamera>,
    /// The light at this node, shining along its local −Z.
    pub light: Option<ImportedLight>,
}

impl ImportedNode {
    fn new(name: String, parent: Option<usize>) -> Self {
        Self {
            name,
            parent,
            translation: Vec3::ZERO,
            rotation: Quat::IDENTITY,
            scale: Vec3::ONE,
            instances: Vec::new(),
            camera: None,
            light: None,
        }
    }

    /// Scale, then rotation, then translation, as glTF and `relief_core::world` compose them.
    pub fn local_from_node(&self) -> glam::Mat4 {
        glam::Mat4::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
}

/// Everything a model file held, in Relief's types and conventions.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Imported {
    /// One per glTF primitive, Assimp mesh, or run of OBJ faces (a new run at every `o`, `g` and
    /// material change); nodes' `instances` index it.
    pub meshes: Vec<ImportedMesh>,
    /// Each texture once per colour space it is used in (a glTF image used both as base colour and
    /// as data appears twice).
    pub textures: Vec<Texture>,
    /// Texture references index [`Imported::textures`].
    pub materials: Vec<Material>,
    /// Parents before children.
    pub nodes: Vec<ImportedNode>,
    /// What the import survived (missing textures, ignored extensions, sanitised values).
    pub warnings: Vec<String>,
    /// The other files the model names (buffers, images, MTL libraries), whether or not they could be
    /// read, so that hot reload notices when one changes or a missing one appears.
    pub dependencies: Vec<std::path::PathBuf>,
}

impl Imported {
    fn warn(&mut self, message: String) {
        tracing::warn!("{message}");
        self.warnings.push(message);
    }

    /// `world_from_node` for every node, in [`Imported::nodes`] order.
    pub fn world_from_nodes(&self) -> Vec<glam::Mat4> {
        let mut out: Vec<glam::Mat4> = Vec::with_capacity(self.nodes.len());
        for node in &self.nodes {
            let parent = node.parent.and_then(|p| out.get(p).copied()).unwrap_or(glam::Mat4::IDENTITY);
            out.push(parent * node.local_from_node());
        }
        out
    }
}

/// File extensions [`import`] understands without the `assimp` feature (lower case, without the dot);
/// [`model_extensions`] lists those of this build.
pub const MODEL_EXTENSIONS: &[&str] = &["gltf", "glb", "obj"];

/// File extensions read through Assimp when the `assimp` feature is on (an error saying how to get
/// it when it is off).
pub const ASSIMP_EXTENSIONS: &[&str] = &[
    "fbx", "dae", "3ds", "blend", "ply", "stl", "x", "ms3d", "lwo", "lws", "ase", "off", "ac", "b3d", "md2", "md3",
    "smd",
];

/// The Debian packages the `assimp` feature builds against.
pub const ASSIMP_DEBIAN_PACKAGES: &str = "libassimp-dev libclang1-14 libclang-common-14-dev";

/// Every extension [`import`] reads in this build: [`MODEL_EXTENSIONS`], plus
/// [`ASSIMP_EXTENSIONS`] with the `assimp` feature.
pub fn model_extensions() -> Vec<&'static str> {
    let mut all = MODEL_EXTENSIONS.to_vec();
    if cfg!(feature = "assimp") {
        all.extend_from_slice(ASSIMP_EXTENSIONS);
    }
    all
}

/// Where an import's wall-clock time went, for `relief bench --suite models`. Only glTF imports
/// fill the phases; for OBJ and Assimp files everything is in `total`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImportTimings {
    /// Reading the file and its buffers, parsing, and reading the accessors.
    pub read_and_parse: std::time::Duration,
    /// Decoding the images (in parallel across images) and building the materials.
    pub decode: std::time::Duration,
    /// Validating geometry and generating normals and tangents (in parallel across primitives).
    pub geometry: std::time::Duration,
    /// Thread time inside tangent generation, summed over the threads that did it.
    pub tangents_thread_time: std::time::Duration,
    /// Checking the tangent-space normal maps for two-channel ones
    /// ([`ImportOptions::detect_two_channel`]).
    pub two_channel: std::time::Duration,
    /// Building every texture's mip chain (in parallel across textures), for every format.
    pub mips: std::time::Duration,
    /// The whole import, from opening the file to the last mip chain.
    pub total: std::time::Duration,
}

/// Imports a model file, choosing the importer by extension: `.gltf`, `.glb` or `.obj`, and with
/// the `assimp` feature FBX and the other [`ASSIMP_EXTENSIONS`] (ASCII case ignored).
pub fn import(path: impl AsRef<Path>) -> Result<Imported, ImportError> {
    import_timed(path).map(|(imported, _)| imported)
}

/// The other files a model file names, as far as its text tells without importing it: for a
/// glTF its buffers and images, for an OBJ its material libraries (empty for other formats and
/// unreadable files). The asset manager watches these when an import fails, so that the file
/// whose absence made it fail reloads the model when it appears.
pub fn named_files(path: impl AsRef<Path>) -> Vec<std::path::PathBuf> {
    let path = path.as_ref();
    match path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase().as_str() {
        "gltf" | "glb" => gltf_import::named_files(path),
        "obj" => obj::named_files(path),
        _ => Vec::new(),
    }
}

/// Decides whether an import may read a file other than the model itself (buffers, images,
/// material libraries): `Err` says why not, and the import treats the file as unreadable (a
/// buffer fails the import, a texture becomes the checker with a warning). The file is still
/// listed in [`Imported::dependencies`].
pub type ReadPolicy = std::sync::Arc<dyn Fn(&Path) -> Result<(), String> + Send + Sync>;

/// How [`import_with`] imports. [`import`], [`import_timed`] and the [`AssetManager`] (loads and
/// hot reloads alike) use `ImportOptions::default()`: no read policy, the default
/// [`ImportBudget`], two-channel normal maps detected.
#[derive(Clone)]
pub struct ImportOptions {
    /// `None` reads whatever the model names (regular files under 2 GiB); a sandbox sets one.
    pub read_policy: Option<ReadPolicy>,
    /// The most the import may bring into memory; a file beyond it is an
    /// [`ImportError::OverBudget`]. The default survives a 4 GiB machine (see [`ImportBudget`]).
    pub budget: ImportBudget,
    /// Each tangent-space normal map of a material not already marked
    /// [`Material::normal_two_channel`] is checked once (per texture) by
    /// [`texture_tools::is_two_channel_rgba8`]: one that stores x and y only (blue constant, red
    /// or green varying, as BC5 pipelines and tools that drop blue export) sets
    /// `normal_two_channel` on the material, with a warning in [`Imported::warnings`] naming the
    /// file, the material and the texture. A flat map (red and green constant too) is left as it is. On by
    /// default; `false` keeps the materials as the file says.
    pub detect_two_channel: bool,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self { read_policy: None, budget: ImportBudget::default(), detect_two_channel: true }
    }
}

impl std::fmt::Debug for ImportOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImportOptions")
            .field("read_policy", &self.read_policy.as_ref().map(|_| ".."))
            .field("budget", &self.budget)
            .field("detect_two_channel", &self.detect_two_channel)
            .finish()
    }
}

impl ImportOptions {
    /// `Ok` when the policy lets the import read `path`.
    pub(crate) fn may_read(&self, path: &Path) -> Result<(), String> {
        self.read_policy.as_ref().map_or(Ok(()), |policy| policy(path))
    }
}

/// [`import`], also saying where the time went.
pub fn import_timed(path: impl AsRef<Path>) -> Result<(Imported, ImportTimings), ImportError> {
    import_with(path, &ImportOptions::default())
}

/// [`import_timed`] under `options` (a read policy for sandboxed callers, an import budget).
pub fn import_with(path: impl AsRef<Path>, options: &ImportOptions) -> Result<(Imported, ImportTimings), ImportError> {
    let path = path.as_ref();
    let started = std::time::Instant::now();
    let mut timings = ImportTimings::default();
    let extension = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let imported = match extension.as_str() {
        "gltf" | "glb" => gltf_import::import(path, &mut timings, options),
        "obj" => obj::import(path, options),
        e if ASSIMP_EXTENSIONS.contains(&e) => import_assimp(path, e, options),
        _ => Err(ImportError::UnsupportedFormat {
            path: path.to_path_buf(),
            extension: if extension.is_empty() { "(none)".into() } else { format!(".{extension}") },
        }),
    }?;
    let mut imported = imported;
    if options.detect_two_channel {
        let checking = std::time::Instant::now();
        detect_two_channel_normals(path, &mut imported);
        timings.two_channel = checking.elapsed();
    }
    // Here rather than at upload, so that the chains are built on the caller's (loader) thread
    // and an upload on the frame's thread only copies them.
    let building = std::time::Instant::now();
    let textures = std::mem::take(&mut imported.textures);
    imported.textures = relief_core::parallel::run_jobs(
        textures,
        relief_core::parallel::available_threads(),
        usize::MAX,
        |t| t.rgba8.len(),
        |mut t, _| {
            t.build_mips();
            t
        },
    );
    timings.mips = building.elapsed();
    timings.total = started.elapsed();
    Ok((imported, timings))
}

/// [`ImportOptions::detect_two_channel`]: marks the materials whose tangent-space normal map
/// stores x and y only, checking each texture once.
fn detect_two_channel_normals(path: &Path, imported: &mut Imported) {
    let mut verdicts: Vec<Option<bool>> = vec![None; imported.textures.len()];
    let mut found = Vec::new();
    for (index, material) in imported.materials.iter_mut().enumerate() {
        if material.normal_mode != relief_core::NormalMapMode::TangentSpace || material.normal_two_channel {
            continue;
        }
        let Some(t) = material.normal_texture else { continue };
        let (Some(texture), Some(verdict)) = (imported.textures.get(t), verdicts.get_mut(t)) else { continue };
        if *verdict.get_or_insert_with(|| texture_tools::is_two_channel_rgba8(&texture.rgba8)) {
            material.normal_two_channel = true;
            found.push(format!(
                "{}: material {index}'s normal map (texture {t}) stores x and y only (blue is constant): read as \
                 two-channel (z rebuilt from red and green)",
                path.display()
            ));
        }
    }
    for message in found {
        imported.warn(message);
    }
}

#[cfg(feature = "assimp")]
fn import_assimp(path: &Path, _extension: &str, options: &ImportOptions) -> Result<Imported, ImportError> {
    assimp::import(path, options)
}

#[cfg(not(feature = "assimp"))]
fn import_assimp(path: &Path, extension: &str, _options: &ImportOptions) -> Result<Imported, ImportError> {
    Err(ImportError::AssimpNotBuilt { path: path.to_path_buf(), extension: format!(".{extension}") })
}
