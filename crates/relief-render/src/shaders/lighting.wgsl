// Blinn-Phong and Phong per light (thesis equations 17-21, corrected), and the light loop over the
// frame's lights or a cluster's list. Mirrored on the CPU by relief_core::shading; change both
// together. Needs the frame bindings (frame, lights, cluster_headers, cluster_indices) declared first.

struct Terms {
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
    var f = 1.0;
    if denominator > 1.1920929e-7 {
        f = 1.0 / denominator;
    }
    // The range window (relief_core::light::range_window).
    if a.w > 0.0 {
        let x = d / a.w;
        let t = clamp(1.0 - x * x * x * x, 0.0, 1.0);
        f = f * t * t;
    }
    return f;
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

// Attenuation (equation 21) with the range window, times the spot cone; 1 for directional lights.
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

// One light's diffuse and specular terms (equations 17-19). n, l, v share one space and are unit
// length; factor is light_factor's result.
fn light_terms(
    light: Light,
    model: u32,
    n: vec3<f32>,
    l: vec3<f32>,
    v: vec3<f32>,
    factor: f32,
    albedo: vec3<f32>,
    specular: vec3<f32>,
    shininess: f32,
) -> Terms {
    var out: Terms;
    let n_dot_l = dot(n, l);
    out.diffuse = factor * max(0.0, n_dot_l) * light.color.rgb * albedo;
    var s = 0.0;
    if n_dot_l > 0.0 {
        if model == 1u {
            s = pow_positive(dot(v, reflect(-l, n)), shininess);
        } else {
            let h_sum = v + l;
            let h_len = length(h_sum);
            let h = select(vec3<f32>(0.0), h_sum / h_len, h_len > 0.0);
            s = pow_positive(dot(n, h), shininess);
        }
    }
    out.specular = factor * s * specular * light.color.rgb;
    return out;
}

// The cluster a fragment falls in, from its pixel position and world position.
fn cluster_index(frag_xy: vec2<f32>, position_world: vec3<f32>) -> u32 {
    let grid = frame.cluster_grid;
    let tile = min(vec2<u32>(max(floor(frag_xy / f32(grid.w)), vec2<f32>(0.0))), grid.xy - 1u);
    let depth = -(frame.view_from_world * vec4<f32>(position_world, 1.0)).z;
    var slice = 0u;
    if depth > frame.cluster_depth.x {
        slice = min(u32(max(floor(log(depth / frame.cluster_depth.x) * frame.cluster_depth.z), 0.0)), grid.z - 1u);
    }
    return (slice * grid.y + tile.y) * grid.x + tile.x;
}

// (first, count): where this fragment's lights are, in cluster_indices or (unculled) in lights.
fn light_span(frag_xy: vec2<f32>, position_world: vec3<f32>) -> vec2<u32> {
    if frame.params.w == 0u {
        return vec2<u32>(0u, frame.params.x);
    }
    return cluster_headers[cluster_index(frag_xy, position_world)];
}

fn light_at(span: vec2<u32>, i: u32) -> u32 {
    if frame.params.w == 0u {
        return i;
    }
    return cluster_indices[span.x + i];
}

// Sum of every reaching light's terms for a surface point, lit in the space `space_from_world`
// maps to (identity for world-space lighting, the TBN transpose for tangent space).
fn light_all(
    frag_xy: vec2<f32>,
    position_world: vec3<f32>,
    space_from_world: mat3x3<f32>,
    model: u32,
    n: vec3<f32>,
    v: vec3<f32>,
    albedo: vec3<f32>,
    specular: vec3<f32>,
    shininess: f32,
) -> Terms {
    var acc: Terms;
    let span = light_span(frag_xy, position_world);
    for (var i = 0u; i < span.y; i++) {
        let light = lights[light_at(span, i)];
        let factor = light_factor(light, position_world);
        // Listed lights whose range ends short of this pixel (clusters are boxes, ranges spheres)
        // add nothing; skip their shading.
        if factor <= 0.0 {
            continue;
        }
        let l = space_from_world * light_direction_world(light, position_world);
        let t = light_terms(light, model, n, l, v, factor, albedo, specular, shininess);
        acc.diffuse += t.diffuse;
        acc.specular += t.specular;
    }
    return acc;
}
