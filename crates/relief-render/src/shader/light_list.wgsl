// The frame's bindings (group 0, shared by every drawing pass) and the light loop: every light, or
// with culling on, the list of the cluster a pixel falls in.
//
// The one thing the loop asks of the pass that includes it: `fn detail_shadow(to_light_world:
// vec3<f32>, positional: bool) -> f32`, how much of a light reaches the pixel past its own surface
// detail (the draw passes' parallax self-shadowing, forward/parallax.wgsl; 1 in deferred
// lighting); `positional` for point and spot lights, whose direction depends on the point.

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> lights: array<Light>;
// Per cluster: (offset into cluster_indices, count).
@group(0) @binding(2) var<storage, read> cluster_headers: array<vec2<u32>>;
@group(0) @binding(3) var<storage, read> cluster_indices: array<u32>;

// From a world position towards the eye, unnormalised: towards the camera's position in
// perspective, along the one view direction in orthographic projection (w = 0), where every ray
// is parallel and the specular highlight and parallax must not converge on a point.
fn to_eye(p: vec3<f32>) -> vec3<f32> {
    return frame.camera_position.xyz - p * frame.camera_position.w;
}

// The cluster a fragment falls in, from its pixel position and world position.
fn cluster_index(frag_xy: vec2<f32>, position_world: vec3<f32>) -> u32 {
    let tiles = frame.cluster_tiles;
    let tile = min(vec2<u32>(max(floor(frag_xy / f32(frame.tile_px)), vec2<f32>(0.0))), tiles - 1u);
    let depth = -(frame.view_from_world * vec4<f32>(position_world, 1.0)).z;
    var slice = 0u;
    if depth > frame.cluster_near {
        let s = floor(log(depth / frame.cluster_near) * frame.slice_scale);
        slice = min(u32(max(s, 0.0)), frame.cluster_slices - 1u);
    }
    return (slice * tiles.y + tile.y) * tiles.x + tile.x;
}

// (first, count): where this fragment's lights are, in cluster_indices or (unculled) in lights.
fn light_span(frag_xy: vec2<f32>, position_world: vec3<f32>) -> vec2<u32> {
    if !CULLED {
        return vec2<u32>(0u, frame.light_count);
    }
    return cluster_headers[cluster_index(frag_xy, position_world)];
}

fn light_at(span: vec2<u32>, i: u32) -> u32 {
    if !CULLED {
        return i;
    }
    return cluster_indices[span.x + i];
}

// The lights that reached a surface point, summed.
struct LightSum {
    diffuse: vec3<f32>,
    specular: vec3<f32>,
    // Lights listed for this pixel (all of them, unculled), for VIEW_LIGHT_COUNT.
    listed: u32,
};

// One light's terms added to `acc`, for a surface point lit in the space `space_from_world` maps
// to (identity for world-space lighting, the TBN transpose for tangent space).
fn add_light(
    acc: ptr<function, LightSum>,
    light: Light,
    position_world: vec3<f32>,
    space_from_world: mat3x3<f32>,
    model: u32,
    n: vec3<f32>,
    v: vec3<f32>,
    p: SurfaceParams,
) {
    let to_light = light_vector_world(light, position_world);
    let factor = light_factor(light, to_light);
    // Listed lights whose range ends short of this pixel (clusters are boxes, ranges spheres) add
    // nothing; skip their shading.
    if factor <= 0.0 {
        return;
    }
    let l = space_from_world * safe_normalize(to_light);
    let shadow = detail_shadow(to_light, !light_is(light, LIGHT_DIRECTIONAL));
    let t = light_terms(light, model, n, l, v, factor * shadow, p);
    (*acc).diffuse += t.diffuse;
    (*acc).specular += t.specular;
}

// Sum of every reaching light's terms for a surface point (see add_light). Unculled, the first
// UNROLLED_LIGHTS lights (a variant constant: 0, 1, 2, 4 or 8) are one statement each with a
// constant index, which software rasterisers run far faster than a loop over the light buffer;
// the loop takes the rest, and every light of a culled frame.
fn light_all(
    frag_xy: vec2<f32>,
    position_world: vec3<f32>,
    space_from_world: mat3x3<f32>,
    model: u32,
    n: vec3<f32>,
    v: vec3<f32>,
    p: SurfaceParams,
) -> LightSum {
    var acc: LightSum;
    let span = light_span(frag_xy, position_world);
    acc.listed = span.y;
    var first = 0u;
    if !CULLED {
        if UNROLLED_LIGHTS > 0u && span.y > 0u {
            add_light(&acc, frame.first_lights[0u], position_world, space_from_world, model, n, v, p);
        }
        if UNROLLED_LIGHTS > 1u && span.y > 1u {
            add_light(&acc, frame.first_lights[1u], position_world, space_from_world, model, n, v, p);
        }
        if UNROLLED_LIGHTS > 2u && span.y > 2u {
            add_light(&acc, frame.first_lights[2u], position_world, space_from_world, model, n, v, p);
        }
        if UNROLLED_LIGHTS > 3u && span.y > 3u {
            add_light(&acc, frame.first_lights[3u], position_world, space_from_world, model, n, v, p);
        }
        if UNROLLED_LIGHTS > 4u && span.y > 4u {
            add_light(&acc, frame.first_lights[4u], position_world, space_from_world, model, n, v, p);
        }
        if UNROLLED_LIGHTS > 5u && span.y > 5u {
            add_light(&acc, frame.first_lights[5u], position_world, space_from_world, model, n, v, p);
        }
        if UNROLLED_LIGHTS > 6u && span.y > 6u {
            add_light(&acc, frame.first_lights[6u], position_world, space_from_world, model, n, v, p);
        }
        if UNROLLED_LIGHTS > 7u && span.y > 7u {
            add_light(&acc, frame.first_lights[7u], position_world, space_from_world, model, n, v, p);
        }
        first = min(UNROLLED_LIGHTS, span.y);
    }
    for (var i = first; i < span.y; i++) {
        add_light(&acc, lights[light_at(span, i)], position_world, space_from_world, model, n, v, p);
    }
    return acc;
}
