//! Internals the crate's own integration tests reach: the composed WGSL and the GPU structs and
//! codes that `tests/wgsl.rs` checks with naga against the Rust side, and the forward pass's
//! default custom shading. Compiled only with the `testing` feature, which relief-render's
//! dev-dependency on itself turns on, so it is no part of the library a caller sees.

/// The draw module's source and the variants it is composed for.
pub mod forward {
    pub use crate::forward::{DEFAULT_CUSTOM_SHADE, ShaderVariant, VARIANT_CONSTANTS, forward_source};
}

/// The `#[repr(C)]` twins of the WGSL structs and the codes written into them.
pub mod gpu_types {
    pub use crate::gpu_types::{
        FrameRaw, LightRaw, MODEL_FROM_MATERIAL, MODEL_UNLIT, MaterialRaw, ObjectRaw, VertexRaw, alpha_mode_code,
        light_kind_code, normal_mode_code, shading_model_code, surface_detail_code,
    };
}

/// The light-culling compute pass's uniforms and source.
pub mod cull {
    pub use crate::cull::{CullRaw, cull_source};
}

pub use crate::renderer::MATERIAL_TEXTURES;

use crate::ViewMode;
use crate::forward::{FrameVariant, MaterialVariant, ShaderVariant};

/// The composed WGSL modules the renderer compiles, by name, so tests can validate each with naga
/// without an adapter: every tangent-light variant, every material variant
/// (`MaterialVariant::all`), and every view with culling on and off for both the draw and the
/// deferred lighting modules.
pub fn shader_modules() -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = crate::forward::TANGENT_LIGHT_VARIANTS
        .iter()
        .map(|&k| {
            (format!("forward (tangent lights {k})"), crate::forward::forward_source(k, &ShaderVariant::default()))
        })
        .collect();
    for material in MaterialVariant::all() {
        let variant = ShaderVariant { material, ..ShaderVariant::default() };
        out.push((format!("forward ({material:?})"), crate::forward::forward_source(4, &variant)));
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
            out.push((format!("forward ({label})"), crate::forward::forward_source(2, &variant)));
            out.push((format!("deferred ({label})"), crate::deferred::deferred_source(&frame)));
        }
    }
    out.push(("cluster_cull".into(), crate::cull::cull_source()));
    out
}
