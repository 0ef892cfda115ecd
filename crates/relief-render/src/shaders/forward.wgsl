// Forward pass and the deferred G-buffer pass: one draw per object. Two normal-mapping paths:
// - world space (vs_world/fs_world): the TBN is interpolated and the map's normal is turned into
//   world space per fragment;
// - tangent space (vs_tangent/fs_tangent), the thesis's appendices corrected: the vertex shader moves
//   the camera and the first TANGENT_LIGHTS light vectors into tangent space, the fragment shader lights
//   in tangent space with the map's normal as read. With light culling on (forward+), or past
//   TANGENT_LIGHTS lights, lights are moved into tangent space per fragment instead.
// fs_gbuffer writes the deferred G-buffer from the world-space path's varyings.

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
@group(2) @binding(0) var<uniform> object: Object;

// What a material's custom shader sees (see relief_core::Material::custom_shader).
struct CustomInput {
    uv: vec2<f32>,
    position_world: vec3<f32>,
    // The shading normal in world space, after normal mapping.
    n_world: vec3<f32>,
    time: f32,
    user: array<vec4<f32>, 8>,
};

// @custom-shade

fn apply_custom(color: vec4<f32>, uv: vec2<f32>, position_world: vec3<f32>, n_world: vec3<f32>) -> vec4<f32> {
    if frame.view_mode != VIEW_SHADED {
        return color;
    }
    var c: CustomInput;
    c.uv = uv;
    c.position_world = position_world;
    c.n_world = n_world;
    c.time = frame.viewport.z;
    c.user = object.user;
    return custom_shade(color, c);
}

// TANGENT_LIGHTS (1, 2, 4 or 8) is defined by the Rust side per pipeline variant, with the
// tangent-lights markers below expanded to match, so a scene with one light interpolates one vector.

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec4<f32>,
    @location(4) uv1: vec2<f32>,
    @location(5) color: vec4<f32>,
};

// The world-space frame at a vertex: orthonormal, with handedness.
struct Basis {
    position_world: vec3<f32>,
    t_world: vec3<f32>,
    n_world: vec3<f32>,
    w: f32,
};

fn vertex_basis(v: VertexIn) -> Basis {
    var b: Basis;
    b.position_world = (object.world_from_local * vec4<f32>(v.position, 1.0)).xyz;
    b.n_world = normalize(object.normal_from_local * v.normal);
    let linear = mat3x3<f32>(
        object.world_from_local[0].xyz,
        object.world_from_local[1].xyz,
        object.world_from_local[2].xyz,
    );
    b.t_world = orthogonal_tangent(b.n_world, linear * v.tangent.xyz);
    b.w = select(1.0, -1.0, v.tangent.w < 0.0) * object.mirror_sign;
    return b;
}

fn shading_model() -> u32 {
    if frame.shading_override != MODEL_FROM_MATERIAL {
        return frame.shading_override;
    }
    return material.shading_model;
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
    let r0 = material.uv[slot * 2u];
    let r1 = material.uv[slot * 2u + 1u];
    let uv = select(uv0, uv1, r0.w > 0.5);
    return vec2<f32>(dot(r0.xy, uv) + r0.z, dot(r1.xy, uv) + r1.z);
}

// Every texture is sampled before any branch or discard, as uniform control flow requires.
// `color` is the vertex colour, which multiplies the base colour as glTF's COLOR_0 does.
fn sample_material(uv0: vec2<f32>, uv1: vec2<f32>, color: vec4<f32>) -> Sampled {
    var s: Sampled;
    let texel = textureSample(diffuse_texture, diffuse_sampler, tex_uv(TEX_DIFFUSE, uv0, uv1)) * color;
    s.albedo = vec4<f32>(texel.rgb * material.diffuse, texel.a * material.opacity);
    s.normal_texel = textureSample(normal_texture, normal_sampler, tex_uv(TEX_NORMAL, uv0, uv1)).rgb;
    s.emissive = material.emissive
        * textureSample(emissive_texture, emissive_sampler, tex_uv(TEX_EMISSIVE, uv0, uv1)).rgb;
    let mr = textureSample(metallic_roughness_texture, metallic_roughness_sampler, tex_uv(TEX_METALLIC_ROUGHNESS, uv0, uv1));
    s.metallic = material.metallic * mr.b;
    s.roughness = material.roughness * mr.g;
    let ao = textureSample(occlusion_texture, occlusion_sampler, tex_uv(TEX_OCCLUSION, uv0, uv1)).r;
    s.occlusion = 1.0 + material.occlusion_strength * (ao - 1.0);
    return s;
}

// The chosen model's parameters for this material at this pixel.
fn surface_of(s: Sampled, model: u32) -> SurfaceParams {
    return convert_surface(material.shading_model, model, s.albedo.rgb, material.specular, material.shininess, s.metallic, s.roughness);
}

// KHR_materials_unlit: the base colour is the whole result.
fn is_unlit() -> bool {
    return material.unlit > 0.5;
}

fn alpha_rejected(alpha: f32) -> bool {
    return material.alpha_mode != ALPHA_OPAQUE && alpha < material.alpha_cutoff;
}

// The map's normal in world space, given the interpolated world frame.
fn mapped_normal_world(texel: vec3<f32>, t: vec3<f32>, b: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    if material.normal_mode == NORMAL_TANGENT {
        let n_tangent = decode_tangent_normal(texel, material.normal_scale, material.green_down != 0u);
        return normalize(t * n_tangent.x + b * n_tangent.y + n * n_tangent.z);
    }
    if material.normal_mode == NORMAL_OBJECT {
        return normalize(object.normal_from_local * (texel * 2.0 - 1.0));
    }
    return n;
}

// Emission plus the frame's summed ambient light (equation 16 over all lights at once), darkened
// by the occlusion map.
fn unlit(s: Sampled) -> vec3<f32> {
    let model = shading_model();
    let albedo = ambient_albedo(model, surface_of(s, model));
    return s.emissive + frame.ambient.rgb * albedo * material.ambient * s.occlusion;
}

fn output(acc: Terms, light_count: u32, s: Sampled, n_world: vec3<f32>, t_world: vec3<f32>, w: f32, uv: vec2<f32>) -> vec4<f32> {
    let albedo = s.albedo;
    let alpha = select(albedo.a, 1.0, material.alpha_mode == ALPHA_OPAQUE);
    switch frame.view_mode {
        case VIEW_NORMALS: {
            return data_color(n_world * 0.5 + 0.5);
        }
        case VIEW_TANGENTS: {
            return data_color(t_world * 0.5 + 0.5);
        }
        case VIEW_UV: {
            return data_color(vec3<f32>(fract(uv), select(0.0, 1.0, w < 0.0)));
        }
        case VIEW_ALBEDO: {
            return vec4<f32>(albedo.rgb, alpha);
        }
        case VIEW_DIFFUSE: {
            return vec4<f32>(acc.diffuse, alpha);
        }
        case VIEW_SPECULAR: {
            return vec4<f32>(acc.specular, alpha);
        }
        case VIEW_LIGHT_COUNT: {
            return vec4<f32>(heat(light_count), 1.0);
        }
        default: {
            if is_unlit() {
                return vec4<f32>(albedo.rgb, alpha);
            }
            return vec4<f32>(unlit(s) + acc.diffuse + acc.specular, alpha);
        }
    }
}

// ---- world-space path ----

struct WorldVarying {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) position_world: vec3<f32>,
    @location(2) n_world: vec3<f32>,
    @location(3) t_world: vec4<f32>,
    @location(4) uv1: vec2<f32>,
    @location(5) color: vec4<f32>,
};

@vertex
fn vs_world(v: VertexIn) -> WorldVarying {
    let b = vertex_basis(v);
    var out: WorldVarying;
    out.clip = frame.clip_from_world * vec4<f32>(b.position_world, 1.0);
    out.uv = v.uv;
    out.uv1 = v.uv1;
    out.color = v.color;
    out.position_world = b.position_world;
    out.n_world = b.n_world;
    out.t_world = vec4<f32>(b.t_world, b.w);
    return out;
}

struct WorldSurface {
    n: vec3<f32>,
    t: vec3<f32>,
    w: f32,
};

// `front` is false only for double-sided materials seen from behind (single-sided back faces are
// culled): their geometric normal, and with it the tangent frame's bitangent, is turned around.
fn world_surface(in: WorldVarying, s: Sampled, front: bool) -> WorldSurface {
    let n_geo = select(-1.0, 1.0, front) * normalize(in.n_world);
    var out: WorldSurface;
    out.t = orthogonal_tangent(n_geo, in.t_world.xyz);
    out.w = select(1.0, -1.0, in.t_world.w < 0.0);
    let b = cross(n_geo, out.t) * out.w;
    out.n = mapped_normal_world(s.normal_texel, out.t, b, n_geo);
    return out;
}

@fragment
fn fs_world(in: WorldVarying, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let s = sample_material(in.uv, in.uv1, in.color);
    if alpha_rejected(s.albedo.a) {
        discard;
    }
    let surface = world_surface(in, s, front);
    let v = normalize(frame.camera_position.xyz - in.position_world);
    let identity = mat3x3<f32>(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0, 0.0, 1.0));
    let model = shading_model();
    let acc = light_all(in.clip.xy, in.position_world, identity, model, surface.n, v, surface_of(s, model));
    let count = light_span(in.clip.xy, in.position_world).y;
    let color = output(acc, count, s, surface.n, surface.t, surface.w, in.uv);
    return apply_custom(color, in.uv, in.position_world, surface.n);
}

// ---- deferred G-buffer ----

struct GBuffer {
    // rgb: diffuse colour (Blinn-Phong, Phong) or base colour (PBR), sRGB target; a: 1 where drawn.
    @location(0) albedo: vec4<f32>,
    // xy: octahedral world normal after normal mapping; z: shininess (roughness under PBR);
    // w: shading model.
    @location(1) normal: vec4<f32>,
    // rgb: specular colour (Blinn-Phong, Phong) or (metallic, 0, 0) (PBR).
    @location(2) specular: vec4<f32>,
    // rgb: emission plus the frame's ambient light on this surface, already final.
    @location(3) unlit: vec4<f32>,
    // Bits of the clip-space depth (0 near, 1 far), for position reconstruction.
    @location(4) depth: u32,
};

@fragment
fn fs_gbuffer(in: WorldVarying, @builtin(front_facing) front: bool) -> GBuffer {
    let s = sample_material(in.uv, in.uv1, in.color);
    if alpha_rejected(s.albedo.a) {
        discard;
    }
    let surface = world_surface(in, s, front);
    var out: GBuffer;
    let model = shading_model();
    let p = surface_of(s, model);
    out.albedo = vec4<f32>(p.albedo, 1.0);
    // Roughness shapes highlights sharply, so under PBR it takes the 16-bit slot of shininess.
    let pbr = model == MODEL_PBR;
    out.normal = vec4<f32>(oct_encode(surface.n), select(p.shininess, p.roughness, pbr), f32(model));
    out.specular = vec4<f32>(select(p.specular, vec3<f32>(p.metallic, 0.0, 0.0), pbr), 1.0);
    out.unlit = vec4<f32>(unlit(s), 1.0);
    if is_unlit() {
        out.normal.w = f32(MODEL_UNLIT);
        out.unlit = vec4<f32>(s.albedo.rgb, 1.0);
    }
    out.depth = bitcast<u32>(in.clip.z);
    return out;
}

// ---- tangent-space path ----

struct TangentVarying {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) position_world: vec3<f32>,
    @location(2) n_world: vec3<f32>,
    @location(3) t_world: vec4<f32>,
    // Surface-to-camera, tangent space, not normalised (so it interpolates linearly).
    @location(4) v_tangent: vec3<f32>,
    @location(5) uv1: vec2<f32>,
    @location(6) color: vec4<f32>,
    // Surface-to-light for the first TANGENT_LIGHTS lights, tangent space, not normalised.
    // @tangent-lights-varyings
};

fn to_light_world(i: u32, position_world: vec3<f32>) -> vec3<f32> {
    if i >= frame.light_count {
        return vec3<f32>(0.0, 0.0, 1.0);
    }
    let light = lights[i];
    if light.light_kind == LIGHT_DIRECTIONAL {
        return -normalize(light.position.xyz);
    }
    return light.position.xyz - position_world;
}

@vertex
fn vs_tangent(v: VertexIn) -> TangentVarying {
    let b = vertex_basis(v);
    let bitangent = cross(b.n_world, b.t_world) * b.w;
    // Equation 25 (corrected): the basis is orthonormal, so its transpose is its inverse.
    let tangent_from_world = transpose(mat3x3<f32>(b.t_world, bitangent, b.n_world));
    var out: TangentVarying;
    out.clip = frame.clip_from_world * vec4<f32>(b.position_world, 1.0);
    out.uv = v.uv;
    out.position_world = b.position_world;
    out.n_world = b.n_world;
    out.t_world = vec4<f32>(b.t_world, b.w);
    out.v_tangent = tangent_from_world * (frame.camera_position.xyz - b.position_world);
    out.uv1 = v.uv1;
    out.color = v.color;
    // @tangent-lights-vertex
    return out;
}

fn safe_normalize(x: vec3<f32>) -> vec3<f32> {
    let len = length(x);
    return select(vec3<f32>(0.0), x / len, len > 1e-12);
}

@fragment
fn fs_tangent(in: TangentVarying, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let s = sample_material(in.uv, in.uv1, in.color);
    if alpha_rejected(s.albedo.a) {
        discard;
    }
    let culled = frame.culled != 0u;
    // The thesis's fast case needs no per-fragment frame at all: a tangent-space map is used as read
    // and the light vectors arrive in tangent space. The frame is rebuilt only for object-space
    // maps, culled or surplus lights, and the debug views that show world-space vectors.
    let needs_frame = material.normal_mode == NORMAL_OBJECT || culled || frame.light_count > TANGENT_LIGHTS
        || frame.view_mode == VIEW_NORMALS || frame.view_mode == VIEW_TANGENTS || frame.view_mode == VIEW_UV;
    var t = vec3<f32>(1.0, 0.0, 0.0);
    var b = vec3<f32>(0.0, 1.0, 0.0);
    var n_geo = vec3<f32>(0.0, 0.0, 1.0);
    var w = 1.0;
    // Seen from behind (double-sided only), the frame turns around N; in its tangent coordinates a
    // vector's y and z change sign (B = cross(N, T) * w flips with N).
    let facing = select(vec3<f32>(1.0, -1.0, -1.0), vec3<f32>(1.0), front);
    if needs_frame {
        n_geo = select(-1.0, 1.0, front) * normalize(in.n_world);
        t = orthogonal_tangent(n_geo, in.t_world.xyz);
        w = select(1.0, -1.0, in.t_world.w < 0.0);
        b = cross(n_geo, t) * w;
    }
    let tangent_from_world = transpose(mat3x3<f32>(t, b, n_geo));
    var n_tangent = vec3<f32>(0.0, 0.0, 1.0);
    if material.normal_mode == NORMAL_TANGENT {
        n_tangent = decode_tangent_normal(s.normal_texel, material.normal_scale, material.green_down != 0u);
    } else if material.normal_mode == NORMAL_OBJECT {
        n_tangent = normalize(tangent_from_world * mapped_normal_world(s.normal_texel, t, b, n_geo));
    }
    let v = normalize(in.v_tangent * facing);
    let model = shading_model();
    var acc: Terms;
    var count = frame.light_count;
    if culled {
        acc = light_all(in.clip.xy, in.position_world, tangent_from_world, model, n_tangent, v, surface_of(s, model));
        count = light_span(in.clip.xy, in.position_world).y;
    } else {
        var interpolated = array<vec3<f32>, TANGENT_LIGHTS>(
            // @tangent-lights-fragment
        );
        for (var i = 0u; i < frame.light_count; i++) {
            let light = lights[i];
            var l: vec3<f32>;
            if i < TANGENT_LIGHTS {
                l = safe_normalize(interpolated[i] * facing);
            } else {
                l = tangent_from_world * light_direction_world(light, in.position_world);
            }
            let factor = light_factor(light, in.position_world);
            let terms = light_terms(light, model, n_tangent, l, v, factor, surface_of(s, model));
            acc.diffuse += terms.diffuse;
            acc.specular += terms.specular;
        }
    }
    let n_world = t * n_tangent.x + b * n_tangent.y + n_geo * n_tangent.z;
    let color = output(acc, count, s, n_world, t, w, in.uv);
    return apply_custom(color, in.uv, in.position_world, normalize(n_world));
}
