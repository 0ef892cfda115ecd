// Relief's conventions, written once (the Rust twin is relief-core's lib.rs docs and gpu_types.rs):
// right-handed world, +Y up; view space looks down -Z; clip depth 0..1. UV (0,0) is the image's top-left.
// Tangents are vec4: xyz along +u, w = ±1; bitangent = cross(n, t) * w points up the image.
// Matrices are named dst_from_src. Normals use the inverse transpose (normal_from_local), tangents the
// upper 3x3 of world_from_local. Lighting is linear; the sRGB target encodes once.

struct Frame {
    clip_from_world: mat4x4<f32>,
    // xyz: camera position in world space.
    camera_position: vec4<f32>,
    // x: light count, y: view mode, z: shading override (0 per material, 1 Blinn-Phong, 2 Phong).
    params: vec4<u32>,
};

struct Light {
    // xyz: position (w = 1) or the direction the light travels (w = 0).
    position: vec4<f32>,
    // rgb: linear colour; a: ambient coefficient.
    color: vec4<f32>,
    // x, y, z: constant, linear, quadratic attenuation; w: range (0 = unlimited).
    attenuation: vec4<f32>,
    // xyz: spot direction (unit, away from the light); w: cos(inner half-angle).
    spot: vec4<f32>,
    // x: cos(outer half-angle); y: 1 for a spot light.
    params: vec4<f32>,
};

struct Material {
    // rgb: diffuse colour; a: opacity.
    diffuse: vec4<f32>,
    // rgb: ambient colour; a: alpha cut-off.
    ambient: vec4<f32>,
    // rgb: specular colour; a: shininess.
    specular: vec4<f32>,
    // rgb: emissive colour; a: normal scale.
    emissive: vec4<f32>,
    // x: normal mode (0 none, 1 tangent space, 2 object space); y: green points down (DirectX);
    // z: shading model (0 Blinn-Phong, 1 Phong); w: alpha mode (0 opaque, 1 mask, 2 blend).
    flags: vec4<u32>,
};

struct Object {
    world_from_local: mat4x4<f32>,
    normal_from_local: mat3x3<f32>,
    // x: -1 when world_from_local mirrors (flips tangent handedness), else 1.
    params: vec4<f32>,
};

const VIEW_SHADED: u32 = 0u;
const VIEW_NORMALS: u32 = 1u;
const VIEW_TANGENTS: u32 = 2u;
const VIEW_UV: u32 = 3u;
const VIEW_ALBEDO: u32 = 4u;
const VIEW_DIFFUSE: u32 = 5u;
const VIEW_SPECULAR: u32 = 6u;

const NORMAL_NONE: u32 = 0u;
const NORMAL_TANGENT: u32 = 1u;
const NORMAL_OBJECT: u32 = 2u;

const ALPHA_OPAQUE: u32 = 0u;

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
