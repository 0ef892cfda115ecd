// Clustered light culling on the GPU: the compute twin of relief_core::clusters::ClusterGrid::assign.
// Per light: its screen/depth cluster range, then a sphere-vs-box test per cluster in it. Passes:
// count (atomic per cluster), scan (prefix sums into offsets, one workgroup), fill (atomic cursors),
// finish (counts into the headers the shading passes read).
//
// Count and fill run one invocation per (light, depth slice): x is the light, y the slice. Mesa's
// llvmpipe and lavapipe stop every loop of an invocation, silently, after 65,535 iterations in
// total, so no invocation may walk more than one slice's tiles (at most MAX_TILES_PER_SLICE, which
// ClusterGrid::new keeps by growing the tiles). One invocation per light walking all its clusters
// lost every cluster after the 65,535th at 1920×1080.

struct Cull {
    view_from_world: mat4x4<f32>,
    clip_from_view: mat4x4<f32>,
    // x, y: tiles; z: slices; w: tile side in pixels.
    grid: vec4<u32>,
    near: f32,
    far: f32,
    // slices / ln(far / near).
    slice_scale: f32,
    _pad0: f32,
    // Target size in pixels.
    viewport: vec2<f32>,
    _pad1: vec2<f32>,
    light_count: u32,
    cluster_count: u32,
    // Entries cluster_indices holds.
    capacity: u32,
    _pad2: u32,
};

@group(0) @binding(0) var<uniform> cull: Cull;
@group(0) @binding(1) var<storage, read> lights: array<Light>;
// Two vec4s per cluster: view-space box min, max.
@group(0) @binding(2) var<storage, read> cluster_boxes: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> cluster_counts: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> cluster_headers: array<vec2<u32>>;
@group(0) @binding(5) var<storage, read_write> cluster_indices: array<u32>;

struct Range {
    valid: bool,
    lo: vec3<u32>,
    hi: vec3<u32>,
    center: vec3<f32>,
    // Squared, padded radius; negative for lights that reach everywhere.
    radius2: f32,
};

fn slice_of(depth: f32) -> u32 {
    if depth <= cull.near {
        return 0u;
    }
    return min(u32(max(floor(log(depth / cull.near) * cull.slice_scale), 0.0)), cull.grid.z - 1u);
}

fn tile_of(v: f32, n: u32) -> u32 {
    return min(u32(max(floor(v / f32(cull.grid.w)), 0.0)), n - 1u);
}

fn light_range(light: Light) -> Range {
    var r: Range;
    r.valid = true;
    r.lo = vec3<u32>(0u);
    r.hi = cull.grid.xyz - 1u;
    r.radius2 = -1.0;
    let range = light.range;
    if light.light_kind == LIGHT_DIRECTIONAL || range <= 0.0 {
        return r;
    }
    let c = (cull.view_from_world * vec4<f32>(light.position.xyz, 1.0)).xyz;
    r.center = c;
    r.radius2 = range * 1.01 * range * 1.01;
    let depth = -c.z;
    let d_min = (depth - range) * 0.99;
    let d_max = (depth + range) * 1.01;
    if d_max < cull.near || d_min > cull.far {
        r.valid = false;
        return r;
    }
    r.lo.z = slice_of(d_min);
    r.hi.z = slice_of(d_max);
    if d_min > cull.near {
        var lo = vec2<f32>(3.4e38);
        var hi = vec2<f32>(-3.4e38);
        for (var k = 0u; k < 8u; k++) {
            let offset = vec3<f32>(
                select(-range, range, (k & 1u) != 0u),
                select(-range, range, (k & 2u) != 0u),
                select(-range, range, (k & 4u) != 0u),
            );
            let clip = cull.clip_from_view * vec4<f32>(c + offset, 1.0);
            let ndc = clip.xy / clip.w;
            let pixel = vec2<f32>((ndc.x * 0.5 + 0.5) * cull.viewport.x, (0.5 - ndc.y * 0.5) * cull.viewport.y);
            lo = min(lo, pixel);
            hi = max(hi, pixel);
        }
        lo -= vec2<f32>(1.0);
        hi += vec2<f32>(1.0);
        if hi.x < 0.0 || hi.y < 0.0 || lo.x > cull.viewport.x || lo.y > cull.viewport.y {
            r.valid = false;
            return r;
        }
        r.lo.x = tile_of(lo.x, cull.grid.x);
        r.hi.x = tile_of(hi.x, cull.grid.x);
        r.lo.y = tile_of(lo.y, cull.grid.y);
        r.hi.y = tile_of(hi.y, cull.grid.y);
    }
    return r;
}

// Whether a light can reach depth slice z: the cheap part of light_range, so that the invocations of
// the slices a light misses (most of them, for small lights) stop before the screen bounds.
fn reaches_slice(light: Light, z: u32) -> bool {
    let range = light.range;
    if light.light_kind == LIGHT_DIRECTIONAL || range <= 0.0 {
        return true;
    }
    let depth = -(cull.view_from_world * vec4<f32>(light.position.xyz, 1.0)).z;
    let d_min = (depth - range) * 0.99;
    let d_max = (depth + range) * 1.01;
    if d_max < cull.near || d_min > cull.far {
        return false;
    }
    return z >= slice_of(d_min) && z <= slice_of(d_max);
}

// The clusters light id.x can reach in slice id.y; invalid when this invocation has none.
fn invocation_range(id: vec3<u32>) -> Range {
    var r: Range;
    r.valid = false;
    if id.x >= cull.light_count || id.y >= cull.grid.z {
        return r;
    }
    let light = lights[id.x];
    if !reaches_slice(light, id.y) {
        return r;
    }
    r = light_range(light);
    r.valid = r.valid && id.y >= r.lo.z && id.y <= r.hi.z;
    return r;
}

fn reaches(r: Range, cluster: u32) -> bool {
    if r.radius2 < 0.0 {
        return true;
    }
    let lo = cluster_boxes[cluster * 2u].xyz;
    let hi = cluster_boxes[cluster * 2u + 1u].xyz;
    let d = clamp(r.center, lo, hi) - r.center;
    return dot(d, d) <= r.radius2;
}

fn cluster_at(x: u32, y: u32, z: u32) -> u32 {
    return (z * cull.grid.y + y) * cull.grid.x + x;
}

@compute @workgroup_size(64)
fn cs_count(@builtin(global_invocation_id) id: vec3<u32>) {
    let r = invocation_range(id);
    if !r.valid {
        return;
    }
    let z = id.y;
    for (var y = r.lo.y; y <= r.hi.y; y++) {
        for (var x = r.lo.x; x <= r.hi.x; x++) {
            let c = cluster_at(x, y, z);
            if reaches(r, c) {
                atomicAdd(&cluster_counts[c], 1u);
            }
        }
    }
}

const SCAN_THREADS: u32 = 256u;
var<workgroup> partial: array<u32, 256>;

// Exclusive prefix sum of the counts into header offsets; counts are reset to serve as cursors.
@compute @workgroup_size(256)
fn cs_scan(@builtin(local_invocation_id) lid: vec3<u32>) {
    let n = cull.cluster_count;
    let chunk = (n + SCAN_THREADS - 1u) / SCAN_THREADS;
    let first = lid.x * chunk;
    let last = min(first + chunk, n);
    var sum = 0u;
    for (var c = first; c < last; c++) {
        sum += atomicLoad(&cluster_counts[c]);
    }
    partial[lid.x] = sum;
    workgroupBarrier();
    // Hillis-Steele inclusive scan over the 256 chunk sums.
    for (var step = 1u; step < SCAN_THREADS; step = step << 1u) {
        var add = 0u;
        if lid.x >= step {
            add = partial[lid.x - step];
        }
        workgroupBarrier();
        partial[lid.x] += add;
        workgroupBarrier();
    }
    var offset = partial[lid.x] - sum;
    for (var c = first; c < last; c++) {
        let count = atomicLoad(&cluster_counts[c]);
        cluster_headers[c] = vec2<u32>(offset, 0u);
        atomicStore(&cluster_counts[c], 0u);
        offset += count;
    }
}

@compute @workgroup_size(64)
fn cs_fill(@builtin(global_invocation_id) id: vec3<u32>) {
    let r = invocation_range(id);
    if !r.valid {
        return;
    }
    let z = id.y;
    for (var y = r.lo.y; y <= r.hi.y; y++) {
        for (var x = r.lo.x; x <= r.hi.x; x++) {
            let c = cluster_at(x, y, z);
            if reaches(r, c) {
                let at = cluster_headers[c].x + atomicAdd(&cluster_counts[c], 1u);
                if at < cull.capacity {
                    cluster_indices[at] = id.x;
                }
            }
        }
    }
}

@compute @workgroup_size(64)
fn cs_finish(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= cull.cluster_count {
        return;
    }
    let h = cluster_headers[id.x];
    // Never let a list run past the index buffer, even if the capacity estimate were short.
    let count = min(atomicLoad(&cluster_counts[id.x]), cull.capacity - min(h.x, cull.capacity));
    cluster_headers[id.x] = vec2<u32>(h.x, count);
}
