//! Relief's GPU side: the wgpu context, render targets (offscreen now, window surfaces through the
//! same trait), the forward and deferred renderer (Blinn-Phong, Phong and PBR shading) with both
//! normal-mapping paths and clustered light culling, and readback.
//!
//! This crate owns everything that touches wgpu; scene data comes from `relief-core` and is turned
//! into GPU structs here, never elsewhere. The public face is what a caller drives: a [`GpuContext`],
//! a [`Renderer`] with its [`FrameOptions`], the [`target`]s it draws into, the errors, and the
//! [`shader`] source folder of `relief view --dev`; the passes, GPU structs and culling stay inside.

#![warn(missing_docs)]

mod context;
mod cull;
mod deferred;
mod forward;
mod gpu_types;
mod renderer;
pub mod shader;
mod storage;
pub mod target;
#[cfg(feature = "testing")]
#[doc(hidden)]
pub mod testing;
mod texture;

pub use context::{BackendChoice, ContextError, GpuContext, GpuError};
pub use gpu_types::ViewMode;
pub use renderer::{
    DeferredFallback, FrameOptions, FrameStats, GpuScene, MAX_UNCULLED_LIGHTS_SOFTWARE, NormalPath, Pipeline,
    RenderError, Renderer,
};
pub use target::{OffscreenTarget, RenderTarget, SurfaceFrame, SurfaceTarget, TargetError};
pub use texture::TextureTooLarge;
