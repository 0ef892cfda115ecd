//! WGSL sources, embedded in the binary and composed by concatenation (WGSL has no imports): the
//! shared conventions and lighting modules come first, then each pass's own file. The tangent-space
//! path is specialised by the number of light vectors it interpolates (see [`TANGENT_LIGHT_VARIANTS`]).

pub const CONVENTIONS: &str = include_str!("shaders/conventions.wgsl");
pub const FRAME_BINDINGS: &str = include_str!("shaders/frame_bindings.wgsl");
pub const LIGHTING: &str = include_str!("shaders/lighting.wgsl");
pub const FORWARD: &str = include_str!("shaders/forward.wgsl");
pub const DEFERRED: &str = include_str!("shaders/deferred.wgsl");

/// How many lights the tangent-space path moves into tangent space per vertex. A scene uses the
/// smallest variant that covers its lights (up to 8; the rest are moved per fragment), so the
/// thesis's one-light case interpolates one vector, and 8 keeps the varyings within WebGPU's 16.
pub const TANGENT_LIGHT_VARIANTS: [u32; 4] = [1, 2, 4, 8];

/// The variant for a scene with `light_count` lights.
pub fn tangent_light_variant(light_count: usize) -> u32 {
    TANGENT_LIGHT_VARIANTS.into_iter().find(|&k| k as usize >= light_count).unwrap_or(8)
}

/// Every composed module the renderer compiles, by name, so tests can validate each with naga.
pub fn modules() -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> =
        TANGENT_LIGHT_VARIANTS.iter().map(|&k| (format!("forward (tangent lights {k})"), forward_source(k))).collect();
    out.push(("deferred".into(), deferred_source()));
    out.push(("cluster_cull".into(), crate::cull::cull_source()));
    out
}

/// The deferred lighting module.
pub fn deferred_source() -> String {
    [CONVENTIONS, FRAME_BINDINGS, LIGHTING, DEFERRED].join("\n")
}

/// The forward pass's `custom_shade` when a material has no custom shader: the lit colour as is.
pub const DEFAULT_CUSTOM_SHADE: &str =
    "fn custom_shade(color: vec4<f32>, c: CustomInput) -> vec4<f32> {\n    return color;\n}\n";

/// The forward module with `tangent_lights` interpolated light vectors on the tangent-space path
/// and the built-in (identity) `custom_shade`.
pub fn forward_source(tangent_lights: u32) -> String {
    forward_source_with(tangent_lights, DEFAULT_CUSTOM_SHADE)
}

/// The forward module with a material's own `custom_shade` (WGSL that defines that function).
pub fn forward_source_with(tangent_lights: u32, custom_shade: &str) -> String {
    let varyings: String =
        (0..tangent_lights).map(|i| format!("    @location({}) l{i}: vec3<f32>,\n", 7 + i)).collect();
    let vertex: String = (0..tangent_lights)
        .map(|i| format!("    out.l{i} = tangent_from_world * to_light_world({i}u, b.position_world);\n"))
        .collect();
    let fragment: String = (0..tangent_lights).map(|i| format!("        in.l{i},\n")).collect();
    let forward = FORWARD
        .replace("    // @tangent-lights-varyings\n", &varyings)
        .replace("    // @tangent-lights-vertex\n", &vertex)
        .replace("        // @tangent-lights-fragment\n", &fragment)
        .replace("// @custom-shade\n", custom_shade);
    [CONVENTIONS, FRAME_BINDINGS, LIGHTING, &format!("const TANGENT_LIGHTS: u32 = {tangent_lights}u;\n"), &forward]
        .join("\n")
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
        for (name, source) in modules() {
            assert!(
                !source.contains("@tangent-lights") && !source.contains("@custom-shade"),
                "{name} still has a marker"
            );
        }
        assert!(forward_source(2).contains("@location(8) l1: vec3<f32>,"));
        assert!(!forward_source(2).contains(" l2:"));
    }
}
