//! Relief's GPU side: the wgpu context, render targets (offscreen now, window surfaces through the
//! same trait), the forward and deferred renderer (Blinn-Phong, Phong and PBR shading) with both
//! normal-mapping paths and clustered light culling, and readback.
//!
//! This crate owns everything that touches wgpu; scene data comes from `relief-core` and is turned
//! into GPU structs (`gpu_types`) here, never elsewhere.

#![warn(missing_docs)]

pub mod context;
pub mod cull;
pub mod deferred;
pub mod forward;
pub mod gpu_types;
pub mod renderer;
pub mod shader;
pub(crate) mod storage;
pub mod target;
pub mod texture;

pub use context::{BackendChoice, ContextError, GpuContext};
pub use gpu_types::ViewMode;
pub use renderer::{FrameOptions, GpuScene, NormalPath, Pipeline, RenderError, Renderer};
pub use target::{OffscreenTarget, RenderTarget, TargetError};

/// Every composed WGSL module the renderer compiles, by name, so tests can validate each with naga
/// without an adapter.
pub fn shader_modules() -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = forward::TANGENT_LIGHT_VARIANTS
        .iter()
        .map(|&k| (format!("forward (tangent lights {k})"), forward::forward_source(k)))
        .collect();
    out.push(("deferred".into(), deferred::deferred_source()));
    out.push(("cluster_cull".into(), cull::cull_source()));
    out
}
