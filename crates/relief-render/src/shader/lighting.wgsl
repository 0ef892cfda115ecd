// One light at one surface point: Blinn-Phong and Phong (thesis equations 17-21, corrected),
// Cook-Torrance, attenuation, the spot cone and the light vector. Mirrored on the CPU by
// relief_core::shading; change both together. Needs only types.wgsl: no bindings.

struct Terms {
    diffuse: vec3<f32>,
    specular: vec3<f32>,
};

// The MODEL_* codes are in types.wgsl.
const PI: f32 = 3.14159265;

// What the chosen reflection model needs at a pixel (relief_core::shading::SurfaceParams).
struct SurfaceParams {
    // Diffuse colour (Blinn-Phong, Phong) or base colour (PBR), linear.
    albedo: vec3<f32>,
    specular: vec3<f32>,
    shininess: f32,
    metallic: f32,
    roughness: f32,
};

fn roughness_to_shininess(roughness: f32) -> f32 {
    let a = max(roughness * roughness, 1e-3);
    return clamp(2.0 / (a * a) - 2.0, 1.0, 4096.0);
}

fn shininess_to_roughness(shininess: f32) -> f32 {
    return clamp(sqrt(sqrt(2.0 / (max(shininess, 0.0) + 2.0))), 0.03, 1.0);
}

// Converts a material authored for one model into the parameters of `model`
// (relief_core::shading::surface_params).
fn convert_surface(authored: u32, model: u32, albedo: vec3<f32>, specular: vec3<f32>, shininess: f32, metallic: f32, roughness: f32) -> SurfaceParams {
    var p: SurfaceParams;
    let authored_pbr = authored == MODEL_PBR;
    if model == MODEL_PBR {
        p.albedo = albedo;
        p.metallic = select(0.0, metallic, authored_pbr);
        p.roughness = select(shininess_to_roughness(shininess), roughness, authored_pbr);
    } else if authored_pbr {
        p.albedo = albedo * (1.0 - metallic);
        p.specular = mix(vec3<f32>(0.04), albedo, metallic);
        p.shininess = roughness_to_shininess(roughness);
        p.metallic = metallic;
        p.roughness = roughness;
    } else {
        p.albedo = albedo;
        p.specular = specular;
        p.shininess = shininess;
    }
    return p;
}

// The colour the ambient term lights. Under PBR, ambient stands for a uniform environment, which
// a surface reflects as its diffuse colour plus its specular F0 (so metals are not black where no
// light reaches) — relief_core::shading::ambient_albedo.
fn ambient_albedo(model: u32, p: SurfaceParams) -> vec3<f32> {
    let pbr = p.albedo * (1.0 - p.metallic) + mix(vec3<f32>(0.04), p.albedo, p.metallic);
    return select(p.albedo, pbr, model == MODEL_PBR);
}

// Cook-Torrance (glTF appendix B): GGX, height-correlated Smith, Schlick. Light colours are
// scaled by pi so a white Lambertian surface lit head-on reflects the light's colour, as under
// Blinn-Phong (relief_core::shading::pbr_terms).
fn pbr_terms(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, p: SurfaceParams, light_color: vec3<f32>) -> Terms {
    var out: Terms;
    let n_dot_l = dot(n, l);
    if n_dot_l <= 0.0 {
        return out;
    }
    let n_dot_v = max(abs(dot(n, v)), 1e-4);
    let h_sum = v + l;
    let h_len = length(h_sum);
    let h = select(vec3<f32>(0.0), h_sum / h_len, h_len > 0.0);
    let alpha = max(p.roughness * p.roughness, 1e-3);
    let a2 = alpha * alpha;
    let f0 = mix(vec3<f32>(0.04), p.albedo, p.metallic);
    let f = f0 + (vec3<f32>(1.0) - f0) * pow(1.0 - clamp(dot(v, h), 0.0, 1.0), 5.0);
    let n_dot_h = max(dot(n, h), 0.0);
    let dd = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
    let d = a2 / (PI * dd * dd);
    let gv = n_dot_l * sqrt(n_dot_v * n_dot_v * (1.0 - a2) + a2);
    let gl = n_dot_v * sqrt(n_dot_l * n_dot_l * (1.0 - a2) + a2);
    let vis = select(0.0, 0.5 / (gv + gl), gv + gl > 0.0);
    out.diffuse = (vec3<f32>(1.0) - f) * p.albedo * (1.0 - p.metallic) * light_color * n_dot_l;
    out.specular = PI * f * d * vis * light_color * n_dot_l;
    return out;
}

// The per-light functions below avoid branching on pixel values where a select gives the same
// result: a software rasteriser runs a branch that differs between the pixels of one SIMD group
// both ways, with masks, and the light loop is where the time goes.

fn pow_positive(x: f32, e: f32) -> f32 {
    return select(0.0, pow(max(x, 1e-30), e), x > 0.0);
}

fn attenuation_factor(a: vec3<f32>, range: f32, d: f32) -> f32 {
    let denominator = a.x + a.y * d + a.z * d * d;
    let f = select(1.0, 1.0 / denominator, denominator > 1.1920929e-7);
    // The range window (relief_core::light::range_window); a range of 0 means none.
    let x = d / max(range, 1e-30);
    let t = clamp(1.0 - x * x * x * x, 0.0, 1.0);
    return select(f, f * t * t, range > 0.0);
}

// Whether `light` is of `kind` (a LIGHT_* code). LIGHT_KINDS, a variant constant, has a bit per
// kind the frame's lights use, so with one kind in the frame (the common case: all point lights)
// the test is a constant and the branches on it fold away.
fn light_is(light: Light, kind: u32) -> bool {
    let bit = 1u << kind;
    if (LIGHT_KINDS & bit) == 0u {
        return false;
    }
    if LIGHT_KINDS == bit {
        return true;
    }
    return light.light_kind == kind;
}

fn spot_smoothstep(edge0: f32, edge1: f32, x: f32) -> f32 {
    if edge1 <= edge0 {
        return select(0.0, 1.0, x >= edge0);
    }
    let t = clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

fn safe_normalize(x: vec3<f32>) -> vec3<f32> {
    let len = length(x);
    return select(vec3<f32>(0.0), x / len, len > 1e-12);
}

// Surface-to-light in world space, not normalised, so that the tangent-space path can interpolate
// it linearly across a triangle; unit length for directional lights. The one place a light's
// position or direction is read.
fn light_vector_world(light: Light, position_world: vec3<f32>) -> vec3<f32> {
    if light_is(light, LIGHT_DIRECTIONAL) {
        return -normalize(light.position.xyz);
    }
    return light.position.xyz - position_world;
}

// Attenuation (equation 21) with the range window, times the spot cone; 1 for directional lights.
// `to_light` is light_vector_world's result, computed once per light and pixel by the caller.
fn light_factor(light: Light, to_light: vec3<f32>) -> f32 {
    if light_is(light, LIGHT_DIRECTIONAL) {
        return 1.0;
    }
    var factor = attenuation_factor(light.attenuation, light.range, length(to_light));
    if light_is(light, LIGHT_SPOT) {
        let l = safe_normalize(to_light);
        factor = factor * spot_smoothstep(light.spot_cos_outer, light.spot_cos_inner, dot(-l, light.spot_direction));
    }
    return factor;
}

// One light's diffuse and specular terms (equations 17-19, or Cook-Torrance). n, l, v share one
// space and are unit length; factor is light_factor's result.
fn light_terms(light: Light, model: u32, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, factor: f32, p: SurfaceParams) -> Terms {
    var out: Terms;
    if model == MODEL_PBR {
        let t = pbr_terms(n, l, v, p, light.color.rgb);
        out.diffuse = factor * t.diffuse;
        out.specular = factor * t.specular;
        return out;
    }
    let n_dot_l = dot(n, l);
    out.diffuse = factor * max(0.0, n_dot_l) * light.color.rgb * p.albedo;
    var cos_angle: f32;
    if model == MODEL_PHONG {
        cos_angle = dot(v, reflect(-l, n));
    } else {
        let h_sum = v + l;
        let h_len = length(h_sum);
        let h = select(vec3<f32>(0.0), h_sum / h_len, h_len > 0.0);
        cos_angle = dot(n, h);
    }
    // No highlight where the light is behind the surface.
    let s = select(0.0, pow_positive(cos_angle, p.shininess), n_dot_l > 0.0);
    out.specular = factor * s * p.specular * light.color.rgb;
    return out;
}

