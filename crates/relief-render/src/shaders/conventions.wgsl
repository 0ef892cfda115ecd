// Relief's conventions, written once (the Rust twin is relief-core's lib.rs docs and gpu_types.rs):
// right-handed world, +Y up; view space looks down -Z; clip depth 0..1. UV (0,0) is the image's top-left.
// Tangents are vec4: xyz along +u, w = ±1; bitangent = cross(n, t) * w points up the image.
// Matrices are named dst_from_src. Normals use the inverse transpose (normal_from_local), tangents the
// upper 3x3 of world_from_local. Lighting is linear; the sRGB target encodes once.

struct Frame {
    clip_from_world: mat4x4<f32>,
    view_from_world: mat4x4<f32>,
    // Inverse of clip_from_world: reconstructs world positions from depth in the deferred pass.
    world_from_clip: mat4x4<f32>,
    // xyz: camera position in world space.
    camera_position: vec4<f32>,
    // rgb: sum over all lights of ambient coefficient x colour. Ambient is not attenuated (thesis
    // equation 16), so it is summed once on the CPU rather than per light, and culling cannot drop it.
    ambient: vec4<f32>,
    light_count: u32,
    // A VIEW_* code.
    view_mode: u32,
    // A MODEL_* code forced on every material, or MODEL_FROM_MATERIAL.
    shading_override: u32,
    // 1 when lights come from the cluster lists, 0 when every light is applied to every pixel.
    culled: u32,
    // x, y: tiles across and down; z: depth slices; w: tile side in pixels.
    cluster_grid: vec4<u32>,
    // x: near, y: far, z: slices / ln(far / near).
    cluster_depth: vec4<f32>,
    // x, y: target size in pixels; z: time in seconds (for custom shaders).
    viewport: vec4<f32>,
};

struct Light {
    // xyz: position (w = 1) or the direction the light travels (w = 0).
    position: vec4<f32>,
    // rgb: linear colour; a: ambient coefficient.
    color: vec4<f32>,
    // Constant, linear, quadratic.
    attenuation: vec3<f32>,
    // Where the light is cut off (1/256 of full intensity, with a smooth window); 0 = unlimited.
    range: f32,
    // Unit, away from the light.
    spot_direction: vec3<f32>,
    spot_cos_inner: f32,
    spot_cos_outer: f32,
    // A LIGHT_* code.
    light_kind: u32,
    _pad0: u32,
    _pad1: u32,
};

struct Material {
    diffuse: vec3<f32>,
    opacity: f32,
    ambient: vec3<f32>,
    alpha_cutoff: f32,
    specular: vec3<f32>,
    shininess: f32,
    emissive: vec3<f32>,
    normal_scale: f32,
    // A NORMAL_* code.
    normal_mode: u32,
    // 1: green points down (DirectX convention).
    green_down: u32,
    // The MODEL_* code the material was made for.
    shading_model: u32,
    // An ALPHA_* code.
    alpha_mode: u32,
    metallic: f32,
    // Perceptual roughness.
    roughness: f32,
    occlusion_strength: f32,
    // 1 for an unlit material.
    unlit: f32,
    // Two rows per texture (diffuse, normal, emissive, metallic-roughness, occlusion) of its UV
    // transform: (a, b, tx, set) and (c, d, ty, 0).
    uv: array<vec4<f32>, 10>,
};

struct Object {
    world_from_local: mat4x4<f32>,
    normal_from_local: mat3x3<f32>,
    // -1 when world_from_local mirrors (flips tangent handedness), else 1.
    mirror_sign: f32,
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
    // The object's forward-masked properties in name order (relief_core::scene::Scene::user_uniforms).
    user: array<vec4<f32>, 8>,
};

const VIEW_SHADED: u32 = 0u;
const VIEW_NORMALS: u32 = 1u;
const VIEW_TANGENTS: u32 = 2u;
const VIEW_UV: u32 = 3u;
const VIEW_ALBEDO: u32 = 4u;
const VIEW_DIFFUSE: u32 = 5u;
const VIEW_SPECULAR: u32 = 6u;
const VIEW_LIGHT_COUNT: u32 = 7u;

const NORMAL_NONE: u32 = 0u;
const NORMAL_TANGENT: u32 = 1u;
const NORMAL_OBJECT: u32 = 2u;

const ALPHA_OPAQUE: u32 = 0u;
const ALPHA_MASK: u32 = 1u;
const ALPHA_BLEND: u32 = 2u;

const LIGHT_POINT: u32 = 0u;
const LIGHT_DIRECTIONAL: u32 = 1u;
const LIGHT_SPOT: u32 = 2u;

// Reflection models, shared by Frame::shading_override and Material::shading_model.
const MODEL_BLINN_PHONG: u32 = 0u;
const MODEL_PHONG: u32 = 1u;
const MODEL_PBR: u32 = 2u;
// Stored in the G-buffer for unlit materials.
const MODEL_UNLIT: u32 = 3u;
// Frame::shading_override when every material keeps its own model.
const MODEL_FROM_MATERIAL: u32 = 255u;

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let low = c / 12.92;
    let high = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return select(high, low, c <= vec3<f32>(0.04045));
}

// A unit vector perpendicular to n, for tangents that degenerate (parallel to n or zero).
fn any_orthonormal(n: vec3<f32>) -> vec3<f32> {
    let axis = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), abs(n.x) > 0.9);
    return normalize(cross(n, axis));
}

// Gram-Schmidt: t made perpendicular to the unit normal n.
fn orthogonal_tangent(n: vec3<f32>, t: vec3<f32>) -> vec3<f32> {
    let projected = t - n * dot(n, t);
    let len = length(projected);
    if len < 1e-6 {
        return any_orthonormal(n);
    }
    return projected / len;
}

// Equation 22 inverted, with the material's scale and convention.
fn decode_tangent_normal(texel: vec3<f32>, scale: f32, green_down: bool) -> vec3<f32> {
    var n = texel * 2.0 - 1.0;
    if green_down {
        n.y = -n.y;
    }
    n = vec3<f32>(n.xy * scale, n.z);
    let len = length(n);
    if len < 1e-6 {
        return vec3<f32>(0.0, 0.0, 1.0);
    }
    return n / len;
}

// Colour for data views (normals, tangents, UVs): chosen so the stored 8-bit value is v * 0.5 + 0.5
// exactly, undoing the target's sRGB encode.
fn data_color(encoded: vec3<f32>) -> vec4<f32> {
    return vec4<f32>(srgb_to_linear(clamp(encoded, vec3<f32>(0.0), vec3<f32>(1.0))), 1.0);
}

// Octahedral normal encoding (Cigolle et al. 2014) for the G-buffer: a unit vector in two numbers,
// error under 1e-3 at 16-bit float. Mirrored by relief_core::shading::{oct_encode, oct_decode}.
fn oct_wrap(v: vec2<f32>) -> vec2<f32> {
    let s = select(vec2<f32>(-1.0), vec2<f32>(1.0), v >= vec2<f32>(0.0));
    return (1.0 - abs(v.yx)) * s;
}

fn oct_encode(n: vec3<f32>) -> vec2<f32> {
    let p = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    return select(oct_wrap(p), p, n.z >= 0.0);
}

fn oct_decode(e: vec2<f32>) -> vec3<f32> {
    var n = vec3<f32>(e, 1.0 - abs(e.x) - abs(e.y));
    let t = max(-n.z, 0.0);
    n.x += select(t, -t, n.x >= 0.0);
    n.y += select(t, -t, n.y >= 0.0);
    return normalize(n);
}

// Light-count heat map: black at zero, then blue, green, yellow, red at 64 lights or more.
fn heat(count: u32) -> vec3<f32> {
    if count == 0u {
        return vec3<f32>(0.0);
    }
    let t = clamp(log2(f32(count)) / 6.0, 0.0, 1.0);
    let c = vec3<f32>(smoothstep(0.4, 0.8, t), smoothstep(0.0, 0.4, t) - smoothstep(0.8, 1.0, t), 1.0 - smoothstep(0.2, 0.5, t));
    return srgb_to_linear(c);
}
