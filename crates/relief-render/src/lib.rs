//! Relief's GPU side: the wgpu context, render targets (offscreen now, window surfaces through the
//! same trait), the forward Blinn-Phong renderer with both normal-mapping paths, and readback.
//!
//! This crate owns everything that touches wgpu; scene data comes from `relief-core` and is turned
//! into GPU structs (`gpu_types`) here, never elsewhere.

pub mod context;
pub mod cull;
pub mod deferred;
pub mod gpu_types;
pub mod renderer;
pub mod shader;
pub mod storage;
pub mod target;
pub mod texture;

pub use context::{BackendChoice, ContextError, GpuContext};
pub use gpu_types::ViewMode;
pub use renderer::{FrameOptions, GpuScene, NormalPath, Pipeline, RenderError, Renderer};
pub use target::{OffscreenTarget, RenderTarget, TargetError};
