//! The draw passes' shaders (forward, forward+ and the deferred G-buffer share one module per
//! variant): the vertex stage, the material, both normal-mapping paths and custom shading. The
//! pipelines that bind them are in `renderer::pipelines`.
//!
//! The tangent-space path is specialised by the number of light vectors it interpolates (see
//! [`TANGENT_LIGHT_VARIANTS`]).

mod variant;

#[cfg(any(test, feature = "testing"))]
pub use variant::VARIANT_CONSTANTS;
pub use variant::{FrameVariant, MaterialVariant, ShaderVariant};

use crate::shader;

/// How many lights the tangent-space path moves into tangent space per vertex. A scene uses the
/// smallest variant that covers its lights (up to 8; the rest are moved per fragment), so the
/// thesis's one-light case interpolates one vector, and 8 keeps the varyings within WebGPU's 16.
pub const TANGENT_LIGHT_VARIANTS: [u32; 4] = [1, 2, 4, 8];

/// The variant for a scene with `light_count` lights.
pub fn tangent_light_variant(light_count: usize) -> u32 {
    TANGENT_LIGHT_VARIANTS.into_iter().find(|&k| k as usize >= light_count).unwrap_or(8)
}

/// The forward pass's `custom_shade` when a material has no custom shader: the lit colour as is.
pub const DEFAULT_CUSTOM_SHADE: &str =
    "fn custom_shade(color: vec4<f32>, c: CustomInput) -> vec4<f32> {\n    return color;\n}\n";

/// The draw module with `tangent_lights` interpolated light vectors on the tangent-space path,
/// the built-in (identity) `custom_shade`, for `variant`.
pub fn forward_source(tangent_lights: u32, variant: &ShaderVariant) -> String {
    forward_source_with(tangent_lights, DEFAULT_CUSTOM_SHADE, variant)
}

/// The draw module with a material's own `custom_shade` (WGSL that defines that function).
pub fn forward_source_with(tangent_lights: u32, custom_shade: &str, variant: &ShaderVariant) -> String {
    let varyings: String =
        (0..tangent_lights).map(|i| format!("    @location({}) l{i}: vec3<f32>,\n", 7 + i)).collect();
    let vertex: String = (0..tangent_lights)
        .map(|i| format!("    out.l{i} = to_tangent * interpolated_light({i}u, b.position_world);\n"))
        .collect();
    let fragment: String = (0..tangent_lights)
        .map(|i| {
            format!(
                "        let t{i} = interpolated_light_terms({i}u, in.l{i}, facing, in.position_world, n_tangent, v, p);\n        \
                 acc.diffuse += t{i}.diffuse;\n        acc.specular += t{i}.specular;\n"
            )
        })
        .collect();
    let tangent_path = shader::file("forward/tangent_path.wgsl")
        .replace("    // @tangent-lights-varyings\n", &varyings)
        .replace("    // @tangent-lights-vertex\n", &vertex)
        .replace("        // @tangent-lights-fragment\n", &fragment);
    let custom = shader::file("forward/custom.wgsl").replace("// @custom-shade\n", custom_shade);
    let constants =
        format!("const TANGENT_LIGHTS: u32 = {tangent_lights}u;\n{}{}", variant.frame.wgsl(), variant.material.wgsl());
    shader::compose(
        &[&constants],
        &[
            &shader::lit_pass_library(),
            &shader::file("forward/material.wgsl"),
            &shader::file("forward/surface_detail.wgsl"),
            &shader::file("forward/parallax.wgsl"),
            &custom,
            &shader::file("forward/vertex.wgsl"),
            &shader::file("forward/world_path.wgsl"),
            &shader::file("forward/gbuffer.wgsl"),
            &tangent_path,
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variants_cover_every_light_count() {
        assert_eq!(tangent_light_variant(0), 1);
        assert_eq!(tangent_light_variant(1), 1);
        assert_eq!(tangent_light_variant(3), 4);
        assert_eq!(tangent_light_variant(8), 8);
        assert_eq!(tangent_light_variant(5000), 8);
    }

    #[test]
    fn every_marker_is_expanded() {
        for k in TANGENT_LIGHT_VARIANTS {
            let source = forward_source(k, &ShaderVariant::default());
            assert!(!source.contains("@tangent-lights") && !source.contains("@custom-shade"), "variant {k}");
        }
        let two = forward_source(2, &ShaderVariant::default());
        assert!(two.contains("@location(8) l1: vec3<f32>,"));
        assert!(two.contains("interpolated_light_terms(1u, in.l1,"));
        assert!(!two.contains(" l2:") && !two.contains("(2u, in.l2"));
    }
}
