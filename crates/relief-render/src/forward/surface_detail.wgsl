// Height-map surface detail (issue 13): bump mapping in Mikkelsen's surface-gradient form and the
// parallax family (offset mapping with offset limiting, parallax occlusion, relief mapping), for
// every draw pass and both normal-mapping paths. SURFACE_DETAIL (a variant constant) is
// DETAIL_NONE for materials without a height map, which then compute and sample nothing here.
//
// Everything works from screen-space derivatives of the UVs and the world position rather than
// the vertex tangent frame: the derivatives give the exact UV-to-surface mapping of each triangle
// (whatever its UV scale, rotation or mirroring), so the height's world-space slope and the
// parallax ray's UV offset need no tangents and no assumption that one UV unit is one scene unit.
// All derivatives are taken once, at the top of the fragment stage, in uniform control flow (WGSL
// requires it); afterwards only textureSampleLevel and textureSampleGrad are used, which are
// allowed anywhere, including inside the parallax march with its per-pixel trip count.
//
// This file has the derivatives, the sampling, the height's slope and what the found point does to
// the normal and the depth; the marches themselves (the view ray's and the shadow rays') are in
// forward/parallax.wgsl, which follows it in the module.

const TEX_HEIGHT: u32 = 5u;

struct Derivatives {
    // Screen-space derivatives (per pixel right, per pixel down) of the first and second UV sets
    // and of the world position.
    uv0_dx: vec2<f32>,
    uv0_dy: vec2<f32>,
    uv1_dx: vec2<f32>,
    uv1_dy: vec2<f32>,
    p_dx: vec3<f32>,
    p_dy: vec3<f32>,
};

// What the height map decided for this pixel.
struct Detail {
    // Added to the first UV set before any texture is sampled (parallax; zero otherwise).
    shift: vec2<f32>,
    // The height texture's coordinate after the shift, and the mip level chosen for it.
    height_uv: vec2<f32>,
    lod: f32,
    // The march left the texture on a clamped material (PARALLAX_CLIP): nothing is there.
    clipped: bool,
    // How far along the view ray, from the fragment into the surface, the found point lies, in
    // world units (PARALLAX_DEPTH writes its depth).
    ray_length: f32,
};

fn surface_derivatives(uv0: vec2<f32>, uv1: vec2<f32>, position_world: vec3<f32>) -> Derivatives {
    var d: Derivatives;
    if SURFACE_DETAIL != DETAIL_NONE {
        d.uv0_dx = dpdx(uv0);
        d.uv0_dy = dpdy(uv0);
        d.uv1_dx = dpdx(uv1);
        d.uv1_dy = dpdy(uv1);
        d.p_dx = dpdx(position_world);
        d.p_dy = dpdy(position_world);
    }
    return d;
}

// The change of texture `slot`'s coordinate for a change (d0, d1) of the UV sets: the linear part
// of tex_uv.
fn tex_duv(slot: u32, d0: vec2<f32>, d1: vec2<f32>) -> vec2<f32> {
    if !UV_TRANSFORMS {
        return d0;
    }
    let r0 = material.uv[slot * 2u];
    let r1 = material.uv[slot * 2u + 1u];
    let d = select(d0, d1, r0.w > 0.5);
    return vec2<f32>(dot(r0.xy, d), dot(r1.xy, d));
}

// Samples texture `slot` at the (possibly parallax-shifted) UVs. Without parallax this is the plain
// textureSample it always was; with it, the gradients are the unshifted UVs', because the shift
// jumps at relief edges and its own derivatives would pick a far too coarse mip there.
fn sample_slot(t: texture_2d<f32>, s: sampler, slot: u32, uv0: vec2<f32>, uv1: vec2<f32>, shift: vec2<f32>, d: Derivatives) -> vec4<f32> {
    if SURFACE_DETAIL < DETAIL_PARALLAX_OFFSET {
        return textureSample(t, s, tex_uv(slot, uv0, uv1));
    }
    let dx = tex_duv(slot, d.uv0_dx, d.uv1_dx);
    let dy = tex_duv(slot, d.uv0_dy, d.uv1_dy);
    return textureSampleGrad(t, s, tex_uv(slot, uv0 + shift, uv1), dx, dy);
}

// The height texture's mip level for this pixel, as the hardware would choose it from the same
// gradients (the longer footprint axis, in texels of level 0), chosen once so that every tap of
// the march reads the same level: no mip 0 at a distance (Bevy's shimmer), no level jumps inside
// the loop.
fn height_lod(d: Derivatives) -> f32 {
    let size = vec2<f32>(textureDimensions(height_texture));
    let dx = tex_duv(TEX_HEIGHT, d.uv0_dx, d.uv1_dx) * size;
    let dy = tex_duv(TEX_HEIGHT, d.uv0_dy, d.uv1_dy) * size;
    let rho2 = max(dot(dx, dx), dot(dy, dy));
    let top = f32(textureNumLevels(height_texture) - 1u);
    return clamp(0.5 * log2(max(rho2, 1e-8)), 0.0, top);
}

fn height_at(uv: vec2<f32>, lod: f32) -> f32 {
    return textureSampleLevel(height_texture, height_sampler, uv, lod).r;
}

// World units per unit of height texel: the material's scale in local units, times the object's.
fn height_world_scale() -> f32 {
    return material.height_scale * object.scale;
}

// Mikkelsen's screen-space basis of the surface at this pixel: for a vector w in the tangent
// plane, (dot(w, r1), dot(w, r2)) / det are its coordinates along (p_dx, p_dy), the pixel steps.
struct ScreenBasis {
    r1: vec3<f32>,
    r2: vec3<f32>,
    det: f32,
};

fn screen_basis(n: vec3<f32>, d: Derivatives) -> ScreenBasis {
    var b: ScreenBasis;
    b.r1 = cross(d.p_dy, n);
    b.r2 = cross(n, d.p_dx);
    b.det = dot(d.p_dx, b.r1);
    return b;
}

// The surface gradient of the height field at `height_uv` (Mikkelsen 2020, eq. 2 with the
// height's screen derivatives from the chain rule): the height's slope in texel space by central
// differences one texel of the chosen level apart, times the height texture's UV derivatives.
// Taking dpdx of the sampled height instead would be constant over each 2×2 pixel quad (blocky
// when magnified); the texel-space difference is smooth and is exactly what
// heightmap::height_to_normals computes for a normal map, so the two methods agree.
fn height_surface_gradient(n: vec3<f32>, height_uv: vec2<f32>, lod: f32, d: Derivatives) -> vec3<f32> {
    let b = screen_basis(n, d);
    if abs(b.det) < 1e-30 {
        return vec3<f32>(0.0);
    }
    let size = vec2<f32>(textureDimensions(height_texture));
    let step = exp2(lod) / size;
    let du = height_at(height_uv + vec2<f32>(step.x, 0.0), lod) - height_at(height_uv - vec2<f32>(step.x, 0.0), lod);
    let dv = height_at(height_uv + vec2<f32>(0.0, step.y), lod) - height_at(height_uv - vec2<f32>(0.0, step.y), lod);
    let dh_duv = vec2<f32>(du / (2.0 * step.x), dv / (2.0 * step.y)) * height_world_scale();
    let dh_dx = dot(dh_duv, tex_duv(TEX_HEIGHT, d.uv0_dx, d.uv1_dx));
    let dh_dy = dot(dh_duv, tex_duv(TEX_HEIGHT, d.uv0_dy, d.uv1_dy));
    return (dh_dx * b.r1 + dh_dy * b.r2) / b.det;
}

// The depth to write for this fragment (PARALLAX_DEPTH): that of the point the march found, so
// the relief intersects other geometry where its heights say; `clip_z` (the fragment's own) when
// the variant writes none.
fn detail_frag_depth(position_world: vec3<f32>, v: vec3<f32>, detail: Detail, clip_z: f32) -> f32 {
    if !PARALLAX_DEPTH {
        return clip_z;
    }
    let clip = frame.clip_from_world * vec4<f32>(position_world - v * detail.ray_length, 1.0);
    return clamp(clip.z / clip.w, 0.0, 1.0);
}

// The height field tilts the normal under bump mapping, and under parallax when no normal map
// gives the normal at the marched UV.
fn height_tilts_normal() -> bool {
    return SURFACE_DETAIL == DETAIL_BUMP || (SURFACE_DETAIL != DETAIL_NONE && NORMAL_MODE == NORMAL_NONE);
}

// The shading normal with the height field's slope applied to `n_mapped` (the normal-mapped
// normal; `n` the interpolated one). Gradients add in the surface-gradient framework, so a normal
// map and a bump map combine: the mapped normal's own gradient is n − n_mapped / (n · n_mapped).
fn detail_normal_world(n_mapped: vec3<f32>, n: vec3<f32>, detail: Detail, d: Derivatives) -> vec3<f32> {
    if !height_tilts_normal() {
        return n_mapped;
    }
    let sg = height_surface_gradient(n, detail.height_uv, detail.lod, d);
    var base = n;
    if NORMAL_MODE != NORMAL_NONE {
        base = n_mapped / max(dot(n, n_mapped), 1e-3);
    }
    return normalize(base - sg);
}
