// The frame's bindings (group 0, shared by every drawing pass) and the light loop: every light, or
// with culling on, the list of the cluster a pixel falls in.

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> lights: array<Light>;
// Per cluster: (offset into cluster_indices, count).
@group(0) @binding(2) var<storage, read> cluster_headers: array<vec2<u32>>;
@group(0) @binding(3) var<storage, read> cluster_indices: array<u32>;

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
    if frame.culled == 0u {
        return vec2<u32>(0u, frame.light_count);
    }
    return cluster_headers[cluster_index(frag_xy, position_world)];
}

fn light_at(span: vec2<u32>, i: u32) -> u32 {
    if frame.culled == 0u {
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

// Sum of every reaching light's terms for a surface point, lit in the space `space_from_world`
// maps to (identity for world-space lighting, the TBN transpose for tangent space).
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
    for (var i = 0u; i < span.y; i++) {
        let light = lights[light_at(span, i)];
        let factor = light_factor(light, position_world);
        // Listed lights whose range ends short of this pixel (clusters are boxes, ranges spheres)
        // add nothing; skip their shading.
        if factor <= 0.0 {
            continue;
        }
        let l = space_from_world * light_direction_world(light, position_world);
        let t = light_terms(light, model, n, l, v, factor, p);
        acc.diffuse += t.diffuse;
        acc.specular += t.specular;
    }
    return acc;
}
