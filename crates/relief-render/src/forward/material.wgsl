// The draw passes' material: its bindings (group 1) and the object's (group 2), the textures it
// has sampled once, the reflection model's parameters, alpha and normal mapping in world space.
// Each pipeline is compiled for one material feature set (the variant constants HAS_*_TEXTURE,
// NORMAL_MODE, AUTHORED_MODEL, SHADING_MODEL, UNLIT, ALPHA_TEST, written by forward/variant.rs), so
// a material pays only for what it uses: the branches on them fold away when the driver compiles.

@group(1) @binding(0) var<uniform> material: Material;
@group(1) @binding(1) var diffuse_texture: texture_2d<f32>;
@group(1) @binding(2) var diffuse_sampler: sampler;
@group(1) @binding(3) var normal_texture: texture_2d<f32>;
@group(1) @binding(4) var normal_sampler: sampler;
@group(1) @binding(5) var emissive_texture: texture_2d<f32>;
@group(1) @binding(6) var emissive_sampler: sampler;
@group(1) @binding(7) var metallic_roughness_texture: texture_2d<f32>;
@group(1) @binding(8) var metallic_roughness_sampler: sampler;
@group(1) @binding(9) var occlusion_texture: texture_2d<f32>;
@group(1) @binding(10) var occlusion_sampler: sampler;
@group(1) @binding(11) var height_texture: texture_2d<f32>;
@group(1) @binding(12) var height_sampler: sampler;
@group(2) @binding(0) var<uniform> object: Object;

// The reflection model lit with: the frame's override, else the material's own (decided on the CPU).
fn shading_model() -> u32 {
    return SHADING_MODEL;
}

struct Sampled {
    albedo: vec4<f32>,
    normal_texel: vec3<f32>,
    // Emissive colour × emissive texture (white when the material has none).
    emissive: vec3<f32>,
    // Metallic and roughness factors × the metallic-roughness texture (blue, green).
    metallic: f32,
    roughness: f32,
    // 1 where nothing occludes; blends the occlusion texture's red by the material's strength.
    occlusion: f32,
};

const TEX_DIFFUSE: u32 = 0u;
const TEX_NORMAL: u32 = 1u;
const TEX_EMISSIVE: u32 = 2u;
const TEX_METALLIC_ROUGHNESS: u32 = 3u;
const TEX_OCCLUSION: u32 = 4u;

// Texture `slot`'s coordinate: its UV set, through its transform (KHR_texture_transform).
fn tex_uv(slot: u32, uv0: vec2<f32>, uv1: vec2<f32>) -> vec2<f32> {
    // Most materials read the first set untransformed (UV_TRANSFORMS, a variant constant).
    if !UV_TRANSFORMS {
        return uv0;
    }
    let r0 = material.uv[slot * 2u];
    let r1 = material.uv[slot * 2u + 1u];
    let uv = select(uv0, uv1, r0.w > 0.5);
    return vec2<f32>(dot(r0.xy, uv) + r0.z, dot(r1.xy, uv) + r1.z);
}

// Every texture is sampled before any branch on pixel values or discard, as uniform control flow
// requires (the variant constants are uniform). A texture the material lacks is not sampled: its
// factor stands alone, as a white 1×1 texture would leave it. `color` is the vertex colour, which
// multiplies the base colour as glTF's COLOR_0 does. `shift` moves the first UV set (parallax,
// forward/surface_detail.wgsl); `d` are the UV derivatives taken before it.
fn sample_material(uv0: vec2<f32>, uv1: vec2<f32>, color: vec4<f32>, shift: vec2<f32>, d: Derivatives) -> Sampled {
    var s: Sampled;
    // VERTEX_COLORS (a variant constant) is false for meshes without colours, whose vertices
    // carry white.
    var tint = vec4<f32>(1.0);
    if VERTEX_COLORS {
        tint = color;
    }
    var texel = tint;
    if HAS_DIFFUSE_TEXTURE {
        texel = sample_slot(diffuse_texture, diffuse_sampler, TEX_DIFFUSE, uv0, uv1, shift, d) * tint;
    }
    s.albedo = vec4<f32>(texel.rgb * material.diffuse, texel.a * material.opacity);
    s.normal_texel = vec3<f32>(0.5, 0.5, 1.0);
    if NORMAL_MODE != NORMAL_NONE {
        s.normal_texel = sample_slot(normal_texture, normal_sampler, TEX_NORMAL, uv0, uv1, shift, d).rgb;
    }
    s.emissive = material.emissive;
    if HAS_EMISSIVE_TEXTURE {
        s.emissive *= sample_slot(emissive_texture, emissive_sampler, TEX_EMISSIVE, uv0, uv1, shift, d).rgb;
    }
    s.metallic = material.metallic;
    s.roughness = material.roughness;
    if HAS_METALLIC_ROUGHNESS_TEXTURE {
        let mr = sample_slot(metallic_roughness_texture, metallic_roughness_sampler, TEX_METALLIC_ROUGHNESS, uv0, uv1, shift, d);
        s.metallic *= mr.b;
        s.roughness *= mr.g;
    }
    s.occlusion = 1.0;
    if HAS_OCCLUSION_TEXTURE {
        let ao = sample_slot(occlusion_texture, occlusion_sampler, TEX_OCCLUSION, uv0, uv1, shift, d).r;
        s.occlusion = 1.0 + material.occlusion_strength * (ao - 1.0);
    }
    return s;
}

// The chosen model's parameters for this material at this pixel. What depends on no texel was
// converted once on the CPU (Material::converted_*): only what a texture changes is converted here.
fn surface_of(s: Sampled, model: u32) -> SurfaceParams {
    var p = convert_surface(AUTHORED_MODEL, model, s.albedo.rgb, material.specular, material.shininess, s.metallic, s.roughness);
    if model == MODEL_PBR && AUTHORED_MODEL != MODEL_PBR {
        p.roughness = material.converted_roughness;
    }
    if model != MODEL_PBR && AUTHORED_MODEL == MODEL_PBR && !HAS_METALLIC_ROUGHNESS_TEXTURE {
        p.shininess = material.converted_shininess;
    }
    return p;
}

// KHR_materials_unlit: the base colour is the whole result.
fn is_unlit() -> bool {
    return UNLIT;
}

fn alpha_rejected(alpha: f32) -> bool {
    return ALPHA_TEST && alpha < material.alpha_cutoff;
}

// The map's normal in world space, given the interpolated world frame.
fn mapped_normal_world(texel: vec3<f32>, f: TangentFrame) -> vec3<f32> {
    if NORMAL_MODE == NORMAL_TANGENT {
        let n_tangent = decode_tangent_normal(texel, material.normal_scale, material.green_down != 0u, TWO_CHANNEL_NORMALS);
        return normalize(f.t * n_tangent.x + f.b * n_tangent.y + f.n * n_tangent.z);
    }
    if NORMAL_MODE == NORMAL_OBJECT {
        return normalize(object.normal_from_local * (texel * 2.0 - 1.0));
    }
    return f.n;
}

// Emission plus the frame's summed ambient light (equation 16 over all lights at once), darkened
// by the occlusion map.
fn unlit(s: Sampled) -> vec3<f32> {
    let model = shading_model();
    let albedo = ambient_albedo(model, surface_of(s, model));
    return s.emissive + frame.ambient.rgb * albedo * material.ambient * s.occlusion;
}

// The debug views' inputs for a lit pixel: `shaded` is the lit colour, unlit materials show their
// base colour.
fn view_inputs(acc: LightSum, s: Sampled, n_world: vec3<f32>, frame: TangentFrame, uv: vec2<f32>) -> ViewInputs {
    var v: ViewInputs;
    v.alpha = select(s.albedo.a, 1.0, !ALPHA_TEST);
    v.albedo = s.albedo.rgb;
    v.diffuse = acc.diffuse;
    v.specular = acc.specular;
    v.n_world = n_world;
    v.t_world = frame.t;
    v.uv = uv;
    v.mirrored = frame.w < 0.0;
    v.light_count = acc.listed;
    if is_unlit() {
        v.shaded = vec4<f32>(s.albedo.rgb, v.alpha);
    } else {
        v.shaded = vec4<f32>(unlit(s) + acc.diffuse + acc.specular, v.alpha);
    }
    return v;
}
