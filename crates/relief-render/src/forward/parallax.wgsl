// The parallax family's marches (issue 13): the view ray into the height field (offset mapping with
// offset limiting, parallax occlusion, relief mapping) and the shadow rays from the point it found
// toward each light. Built on forward/surface_detail.wgsl's derivatives, height taps and screen
// basis; every function returns at once for a variant without parallax.

// Parallax marches at most this many layers; the view angle lowers the cap, the texels the ray
// crosses at the chosen mip level set what is needed below it.
const PARALLAX_MAX_LAYERS: f32 = 64.0;
const PARALLAX_MIN_LAYERS: f32 = 8.0;
// Relief mapping's bisection steps after the linear search: each halves the error, 6 leave 1/64
// of a layer.
const RELIEF_REFINE_STEPS: i32 = 6;
// Self-shadowing (PARALLAX_SHADOWS): the light is blocked where the height field rises above the
// ray toward it. Penetrations under SHADOW_BIAS of the relief's depth are bilinear filtering and
// 8-bit rounding, not blockers; past it the light fades out over SHADOW_SOFTNESS of the depth, a
// narrow penumbra (about a pixel at a grazing light in the tests) that keeps the relief's texel
// steps from aliasing the shadow edge while leaving the shadow where the geometry puts it.
const SHADOW_BIAS: f32 = 0.01;
const SHADOW_SOFTNESS: f32 = 0.05;
// Height taps a pixel may spend on shadow marches over all its lights; lights past the budget are
// unshadowed. Mesa's software rasterisers stop an invocation's loops after 65,535 iterations in
// all, and a silently cut light loop would be worse than an unshadowed light.
const SHADOW_TAP_BUDGET: i32 = 16384;

// Where the shadow marches toward each light start (PARALLAX_SHADOWS): set by parallax() for the
// pixel, read by detail_shadow() for each light. A private variable rather than arguments because
// the light loop (shader/light_list.wgsl) is shared with the deferred lighting pass, which has no
// height texture and supplies its own detail_shadow.
struct ShadowStart {
    // The height texture's coordinate of the found point, and its depth below the top (0..1).
    uv: vec2<f32>,
    depth: f32,
    lod: f32,
    fade: f32,
    // The interpolated normal (world space), the screen basis and the height texture's UV
    // derivatives: the triangle's exact mapping from world directions to UV.
    n: vec3<f32>,
    basis: ScreenBasis,
    duv_dx: vec2<f32>,
    duv_dy: vec2<f32>,
    // Height taps left in SHADOW_TAP_BUDGET.
    taps_left: i32,
    // From the found point up the view ray to the pixel's surface point, world space: a point or
    // spot light is seen from the found point, which for a light near the relief is in another
    // direction than from the surface.
    below: vec3<f32>,
};

var<private> shadow_start: ShadowStart;

// Where the view ray meets the height field. The surface is the relief's top (white); black lies
// height_world_scale() below it. `n` is the interpolated surface normal, `v` the unit vector to
// the camera, both world space.
fn parallax(uv0: vec2<f32>, uv1: vec2<f32>, n: vec3<f32>, v: vec3<f32>, d: Derivatives) -> Detail {
    var out: Detail;
    out.height_uv = tex_uv(TEX_HEIGHT, uv0, uv1);
    if SURFACE_DETAIL == DETAIL_NONE {
        return out;
    }
    out.lod = height_lod(d);
    if SURFACE_DETAIL == DETAIL_BUMP {
        return out;
    }
    let b = screen_basis(n, d);
    let n_dot_v = dot(n, v);
    if abs(b.det) < 1e-30 || n_dot_v <= 1e-3 {
        return out;
    }
    // The ray's sideways travel down to the full depth, world space, then in pixel steps, then
    // in each UV: the exact mapping of this triangle, whatever its UV layout.
    let w = -(v - n * n_dot_v) / n_dot_v * height_world_scale();
    let s = vec2<f32>(dot(w, b.r1), dot(w, b.r2)) / b.det;
    var to_bottom0 = d.uv0_dx * s.x + d.uv0_dy * s.y;
    var to_bottom = tex_duv(TEX_HEIGHT, d.uv0_dx, d.uv1_dx) * s.x + tex_duv(TEX_HEIGHT, d.uv0_dy, d.uv1_dy) * s.y;
    // Fade out with distance: once the whole relief is under about a pixel deep on screen, the
    // parallax is invisible and only costs (and aliases); the depth in pixels is the scale over
    // the pixel's footprint on the surface.
    let footprint = sqrt(length(cross(d.p_dx, d.p_dy)));
    let depth_px = height_world_scale() / max(footprint, 1e-12);
    let fade = smoothstep(0.5, 1.5, depth_px);
    to_bottom0 *= fade;
    to_bottom *= fade;
    if fade <= 0.0 {
        return out;
    }
    var depth = 0.0;
    if SURFACE_DETAIL == DETAIL_PARALLAX_OFFSET {
        // Offset limiting (Welsh 2004): the 1/n·v is dropped, so the shift never passes the depth
        // itself and grazing views do not tear.
        depth = (1.0 - height_at(out.height_uv, out.lod)) * n_dot_v;
    } else {
        // Steps of at most one texel of the chosen level, capped by a budget that grows towards
        // grazing views.
        let size = vec2<f32>(textureDimensions(height_texture));
        let texels = length(to_bottom * size) / exp2(out.lod);
        let cap = mix(PARALLAX_MAX_LAYERS, PARALLAX_MIN_LAYERS, n_dot_v);
        let layers = clamp(ceil(texels) + 1.0, 2.0, cap);
        let step = 1.0 / layers;
        // `gap` is how far the height field lies below the ray at depth k: positive above it.
        var k = 0.0;
        var gap = 1.0 - height_at(out.height_uv, out.lod);
        var k_prev = 0.0;
        var gap_prev = gap;
        for (var i = 0; i < i32(layers) && gap > 0.0; i++) {
            k_prev = k;
            gap_prev = gap;
            k += step;
            gap = 1.0 - height_at(out.height_uv + to_bottom * k, out.lod) - k;
        }
        depth = k;
        if gap < 0.0 {
            if SURFACE_DETAIL == DETAIL_RELIEF {
                var lo = k_prev;
                var hi = k;
                for (var j = 0; j < RELIEF_REFINE_STEPS; j++) {
                    let mid = 0.5 * (lo + hi);
                    let g = 1.0 - height_at(out.height_uv + to_bottom * mid, out.lod) - mid;
                    if g > 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                depth = 0.5 * (lo + hi);
            } else {
                // Parallax occlusion: where the straight line between the last two samples
                // crosses the ray.
                depth = mix(k_prev, k, gap_prev / (gap_prev - gap));
            }
        }
    }
    out.shift = to_bottom0 * depth;
    out.height_uv += to_bottom * depth;
    // The point whose texels are shown lies `depth` of the relief down the view ray (offset
    // mapping's limited depth included, so the written depth matches the shift).
    out.ray_length = depth * fade * height_world_scale() / n_dot_v;
    if PARALLAX_CLIP {
        out.clipped = any(out.height_uv < vec2<f32>(0.0)) || any(out.height_uv > vec2<f32>(1.0));
    }
    if PARALLAX_SHADOWS {
        shadow_start.uv = out.height_uv;
        // From the height actually there rather than the march's estimate (offset mapping's is
        // no point on the field, the occlusion march's is off by its interpolation), so the
        // march never starts under the field and shadows itself.
        shadow_start.depth = 1.0 - height_at(out.height_uv, out.lod);
        shadow_start.lod = out.lod;
        shadow_start.fade = fade;
        shadow_start.n = n;
        shadow_start.basis = b;
        shadow_start.duv_dx = tex_duv(TEX_HEIGHT, d.uv0_dx, d.uv1_dx);
        shadow_start.duv_dy = tex_duv(TEX_HEIGHT, d.uv0_dy, d.uv1_dy);
        shadow_start.taps_left = SHADOW_TAP_BUDGET;
        shadow_start.below = v * out.ray_length;
    }
    return out;
}

// How much of the light toward `to_light` (world space, surface to light, any length) reaches the
// point the parallax march found: 1 unblocked, 0 behind the relief. A `positional` light (point,
// spot) is looked for from that point, `below` the surface, not from the surface point. The ray climbs from the point
// to the relief's top in steps of at most one texel of the view march's level, as many as the
// view march would take for the same slant, and the light fades by how deep the deepest step lies
// under the field (see SHADOW_SOFTNESS). A soft-edged hard shadow rather than Tatarchuk's
// penumbra estimate: her weights darken in proportion to the blocker's height, so the shadow's
// extent would depend on tuning, where this one ends where the geometry says.
fn detail_shadow(to_light: vec3<f32>, positional: bool) -> f32 {
    if !PARALLAX_SHADOWS {
        return 1.0;
    }
    let st = shadow_start;
    if st.fade <= 0.0 || st.depth <= 0.0 || abs(st.basis.det) < 1e-30 || st.taps_left <= 0 {
        return 1.0;
    }
    let l = safe_normalize(select(to_light, to_light + st.below, positional));
    let n_dot_l = dot(st.n, l);
    if n_dot_l <= 1e-3 {
        // Below the relief's top plane the light never gets out from under it.
        return 1.0 - st.fade;
    }
    // The sideways travel while the ray climbs the point's depth, in world units, then in UV.
    let w = (l - st.n * n_dot_l) / n_dot_l * height_world_scale() * st.depth * st.fade;
    let s = vec2<f32>(dot(w, st.basis.r1), dot(w, st.basis.r2)) / st.basis.det;
    let to_top = st.duv_dx * s.x + st.duv_dy * s.y;
    let size = vec2<f32>(textureDimensions(height_texture));
    let texels = length(to_top * size) / exp2(st.lod);
    let cap = mix(PARALLAX_MAX_LAYERS, PARALLAX_MIN_LAYERS, n_dot_l);
    let steps = i32(min(clamp(ceil(texels) + 1.0, 2.0, cap), f32(st.taps_left)));
    shadow_start.taps_left -= steps;
    let step = 1.0 / f32(steps);
    var deepest = 0.0;
    for (var i = 1; i <= steps; i++) {
        let t = f32(i) * step;
        let ray_height = 1.0 - st.depth * (1.0 - t);
        deepest = max(deepest, height_at(st.uv + to_top * t, st.lod) - ray_height);
    }
    let shadow = 1.0 - smoothstep(SHADOW_BIAS, SHADOW_BIAS + SHADOW_SOFTNESS, deepest);
    return mix(1.0, shadow, st.fade);
}
