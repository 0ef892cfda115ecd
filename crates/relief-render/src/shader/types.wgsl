// The GPU data types and codes: the WGSL twin of gpu_types.rs (the wgsl test checks every layout and
// code against it). Relief's conventions, written once (also in relief-core's lib.rs docs):
// right-handed world, +Y up; view space looks down -Z; clip depth 0..1. UV (0,0) is the image's top-left.
// Tangents are vec4: xyz along +u, w = ±1; bitangent = cross(n, t) * w points up the image.
// Matrices are named dst_from_src. Normals use the inverse transpose (normal_from_local), tangents the
// upper 3x3 of world_from_local. Lighting is linear; the sRGB target encodes once.

struct Frame {
    clip_from_world: mat4x4<f32>,
    view_from_world: mat4x4<f32>,
    // Inverse of clip_from_world: reconstructs world positions from depth in the deferred pass.
    world_from_clip: mat4x4<f32>,
    // The eye as a homogeneous point: (position, 1) for a perspective camera, (direction towards
    // the camera, 0) for an orthographic one, whose eye is at infinity; read through to_eye.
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
    // The cluster grid: tiles across and down, depth slices, tile side in pixels.
    cluster_tiles: vec2<u32>,
    cluster_slices: u32,
    tile_px: u32,
    // View depths where the slices begin and end, and slices / ln(far / near).
    cluster_near: f32,
    cluster_far: f32,
    slice_scale: f32,
    // Seconds, for custom shaders.
    time: f32,
    // Target size in pixels.
    target_size: vec2<f32>,
    _pad0: vec2<f32>,
    // The first 8 lights again (zero past light_count): the unrolled lights read them here, as a
    // uniform at a constant index, rather than from the storage buffer.
    first_lights: array<Light, 8>,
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
    // Two rows per texture (diffuse, normal, emissive, metallic-roughness, occlusion, height) of its
    // UV transform: (a, b, tx, set) and (c, d, ty, 0).
    uv: array<vec4<f32>, 12>,
    // Conversions that depend on no texel, done once on the CPU (MaterialRaw): the roughness of a
    // Blinn-Phong/Phong material lit as PBR, the exponent of a PBR material lit as Blinn-Phong.
    converted_roughness: f32,
    converted_shininess: f32,
    // White above black in the mesh's local units (Object::scale turns it into world units).
    height_scale: f32,
    _pad0: f32,
};

struct Object {
    world_from_local: mat4x4<f32>,
    normal_from_local: mat3x3<f32>,
    // -1 when world_from_local mirrors (flips tangent handedness), else 1.
    mirror_sign: f32,
    // |det|^(1/3) of world_from_local's upper 3x3: local lengths to world lengths.
    scale: f32,
    _pad1: f32,
    _pad2: f32,
    // The object's forward-masked properties in name order (relief_core::scene::Object::user_uniforms).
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

// Height methods (relief_core::SurfaceDetail).
const DETAIL_NONE: u32 = 0u;
const DETAIL_BUMP: u32 = 1u;
const DETAIL_PARALLAX_OFFSET: u32 = 2u;
const DETAIL_PARALLAX_OCCLUSION: u32 = 3u;
const DETAIL_RELIEF: u32 = 4u;
// Displacement moves the mesh before it is drawn, so the fragment stage runs nothing for it.
const DETAIL_DISPLACEMENT: u32 = 0u;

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

