//! Why a frame, an upload or a sync is refused: every error the renderer returns, each naming what
//! failed.

use relief_core::scene::SceneError;

use crate::context::GpuError;
use crate::texture::TextureTooLarge;

/// Why a frame, an upload or a sync was refused.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The scene failed [`Scene::validate`](relief_core::scene::Scene::validate).
    #[error("invalid scene: {0}")]
    Scene(#[from] SceneError),
    /// wgpu refused something the frame or the upload asked of it (caught, not a panic).
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// A mesh's vertex or index buffer would be larger than the adapter's largest buffer.
    #[error("mesh {mesh}: its {buffer} buffer would take {bytes} bytes; this adapter's buffers hold at most {max}")]
    MeshTooLarge {
        /// Index into `scene.meshes`.
        mesh: usize,
        /// "vertex" or "index".
        buffer: &'static str,
        /// The buffer's size.
        bytes: u64,
        /// The adapter's `max_buffer_size`.
        max: u64,
    },
    /// A texture is larger than the adapter allows.
    #[error(transparent)]
    Texture(#[from] TextureTooLarge),
    /// More lights than one storage binding holds (or, culled on the GPU, than one dispatch
    /// covers).
    #[error("the scene has {lights} lights; {limit} holds at most {max} on this adapter")]
    TooManyLights {
        /// The scene's lights.
        lights: usize,
        /// The most lights `limit` takes.
        max: usize,
        /// Which limit: the light storage buffer, or one culling dispatch.
        limit: &'static str,
    },
    /// The cluster lists (or the cluster boxes) would need more entries than one storage binding
    /// holds.
    #[error(
        "with {lights} lights the {what} could need {entries} 32-bit entries; this adapter's storage \
         buffers hold at most {max}: use fewer or shorter-range lights, or --culling off"
    )]
    ClusterListsTooLarge {
        /// The scene's lights.
        lights: usize,
        /// What is too large: the cluster lists, or the cluster boxes (a grid too fine).
        what: &'static str,
        /// The 32-bit words needed (an upper bound when culling on the GPU).
        entries: usize,
        /// The 32-bit words one storage binding holds on this adapter.
        max: usize,
    },
    /// An unculled frame with more lights than a software adapter's shader loops reach.
    #[error(
        "{lights} lights with culling off: on this software adapter a pixel can loop over at most {max} \
         lights (Mesa ends longer shader loops early); use --culling on"
    )]
    TooManyUnculledLights {
        /// The scene's lights.
        lights: usize,
        /// [`MAX_UNCULLED_LIGHTS_SOFTWARE`](super::MAX_UNCULLED_LIGHTS_SOFTWARE).
        max: usize,
    },
    /// The target's colour format or sample count is not the one the renderer was built for.
    #[error("target format {format:?} or sample count {samples} differs from the renderer's; create a renderer for it")]
    TargetMismatch {
        /// The target's colour format.
        format: wgpu::TextureFormat,
        /// The target's samples per pixel.
        samples: u32,
    },
    /// A deferred frame was asked of a multisampled target.
    #[error("the deferred pipeline renders without MSAA: use a target with one sample (--msaa 1)")]
    DeferredMsaa,
    /// A material's displacement could not be made (the refinement would be too large, or the
    /// mesh is malformed).
    #[error("material {material}: its displacement cannot be made: {message}")]
    Displacement {
        /// The material's index.
        material: usize,
        /// What was wrong.
        message: String,
    },
    /// A material's custom shader failed to parse or validate.
    #[error("material {material}: its custom shader does not compile: {message}")]
    Shader {
        /// Index into `scene.materials`.
        material: usize,
        /// naga's diagnostic, rendered against the composed module's source.
        message: String,
    },
    /// A material's custom shader declares a resource binding or an entry point of its own.
    #[error(
        "material {material}: its custom shader declares {declaration}; a custom shader may only define \
         `custom_shade` and helpers, using the values the engine passes it (CustomInput)"
    )]
    CustomShaderResource {
        /// Index into `scene.materials`.
        material: usize,
        /// What it declares, by name.
        declaration: String,
    },
}
