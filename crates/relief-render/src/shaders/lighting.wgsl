// Blinn-Phong and Phong per light (thesis equations 16-21, corrected). Mirrored on the CPU by
// relief_core::shading; change both together.

struct Terms {
    ambient: vec3<f32>,
    diffuse: vec3<f32>,
    specular: vec3<f32>,
};

fn pow_positive(x: f32, e: f32) -> f32 {
    if x <= 0.0 {
        return 0.0;
    }
    return pow(x, e);
}

fn attenuation_factor(a: vec4<f32>, d: f32) -> f32 {
    let denominator = a.x + a.y * d + a.z * d * d;
    if denominator > 1.1920929e-7 {
        return 1.0 / denominator;
    }
    return 1.0;
}

fn spot_smoothstep(edge0: f32, edge1: f32, x: f32) -> f32 {
    if edge1 <= edge0 {
        return select(0.0, 1.0, x >= edge0);
    }
    let t = clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

// Unit direction from the surface to the light, in world space.
fn light_direction_world(light: Light, position_world: vec3<f32>) -> vec3<f32> {
    if light.position.w == 0.0 {
        return -normalize(light.position.xyz);
    }
    let to_light = light.position.xyz - position_world;
    let len = length(to_light);
    if len < 1e-12 {
        return vec3<f32>(0.0);
    }
    return to_light / len;
}

// Attenuation (equation 21) times the spot cone; 1 for directional lights.
fn light_factor(light: Light, position_world: vec3<f32>) -> f32 {
    if light.position.w == 0.0 {
        return 1.0;
    }
    let to_light = light.position.xyz - position_world;
    var factor = attenuation_factor(light.attenuation, length(to_light));
    if light.params.y > 0.5 {
        let l = light_direction_world(light, position_world);
        factor = factor * spot_smoothstep(light.params.x, light.spot.w, dot(-l, light.spot.xyz));
    }
    return factor;
}

// One light's ambient, diffuse and specular terms. n, l, v share one space and are unit length;
// factor is light_factor's result.
fn light_terms(
    light: Light,
    material: Material,
    model: u32,
    n: vec3<f32>,
    l: vec3<f32>,
    v: vec3<f32>,
    factor: f32,
    albedo: vec3<f32>,
) -> Terms {
    var out: Terms;
    out.ambient = light.color.a * light.color.rgb * albedo * material.ambient.rgb;
    let n_dot_l = dot(n, l);
    out.diffuse = factor * max(0.0, n_dot_l) * light.color.rgb * albedo;
    var s = 0.0;
    if n_dot_l > 0.0 {
        if model == 1u {
            s = pow_positive(dot(v, reflect(-l, n)), material.specular.a);
        } else {
            let h_sum = v + l;
            let h_len = length(h_sum);
            let h = select(vec3<f32>(0.0), h_sum / h_len, h_len > 0.0);
            s = pow_positive(dot(n, h), material.specular.a);
        }
    }
    out.specular = factor * s * material.specular.rgb * light.color.rgb;
    return out;
}
