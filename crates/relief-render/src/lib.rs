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

pub use context::{BackendChoice, ContextError, GpuContext, GpuError};
pub use gpu_types::ViewMode;
pub use renderer::{FrameOptions, GpuScene, NormalPath, Pipeline, RenderError, Renderer};
pub use target::{OffscreenTarget, RenderTarget, SurfaceFrame, SurfaceTarget, TargetError};

/// The composed WGSL modules the renderer compiles, by name, so tests can validate each with naga
/// without an adapter: every tangent-light variant, every material variant
/// ([`forward::MaterialVariant::all`]), and every view with culling on and off for both the draw
/// and the deferred lighting modules.
pub fn shader_modules() -> Vec<(String, String)> {
    use forward::{FrameVariant, MaterialVariant, ShaderVariant};
    let mut out: Vec<(String, String)> = forward::TANGENT_LIGHT_VARIANTS
        .iter()
        .map(|&k| (format!("forward (tangent lights {k})"), forward::forward_source(k, &ShaderVariant::default())))
        .collect();
    for material in MaterialVariant::all() {
        let variant = ShaderVariant { material, ..ShaderVariant::default() };
        out.push((format!("forward ({material:?})"), forward::forward_source(4, &variant)));
    }
    let point = relief_core::Light::point(glam::Vec3::ZERO, glam::Vec3::ONE);
    let sun = relief_core::Light::directional(glam::Vec3::NEG_Y, glam::Vec3::ONE);
    let mixed: Vec<_> = [point, sun].into_iter().cycle().take(8).collect();
    for (name, view) in ViewMode::ALL {
        for (culled, lights) in [(false, &[point][..]), (false, &mixed[..]), (true, &mixed[..])] {
            let lights_count = lights.len();
            let frame = FrameVariant::new(view, culled, lights);
            let variant = ShaderVariant { frame, ..ShaderVariant::default() };
            let label = format!("view {name}, culled {culled}, {lights_count} lights");
            out.push((format!("forward ({label})"), forward::forward_source(2, &variant)));
            out.push((format!("deferred ({label})"), deferred::deferred_source(&frame)));
        }
    }
    out.push(("cluster_cull".into(), cull::cull_source()));
    out
}
