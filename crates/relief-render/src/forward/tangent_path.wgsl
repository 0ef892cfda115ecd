// The tangent-space normal-mapping path (vs_tangent/fs_tangent), the thesis's appendices corrected:
// the vertex shader moves the camera and the first TANGENT_LIGHTS light vectors into tangent space,
// the fragment shader lights in tangent space with the map's normal as read. With light culling on
// (forward+), or past TANGENT_LIGHTS lights, lights are moved into tangent space per fragment.
// TANGENT_LIGHTS (1, 2, 4 or 8) is defined per pipeline variant by forward/mod.rs, which expands
// the tangent-lights markers to match, so a scene with one light interpolates one vector.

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

// Light i's vector to interpolate; a placeholder for variants with more slots than lights.
fn interpolated_light(i: u32, position_world: vec3<f32>) -> vec3<f32> {
    if i >= frame.light_count {
        return vec3<f32>(0.0, 0.0, 1.0);
    }
    return light_vector_world(frame.first_lights[i], position_world);
}

// Light i's terms from its interpolated tangent-space vector; nothing past the frame's lights.
fn interpolated_light_terms(
    i: u32,
    interpolated: vec3<f32>,
    facing: vec3<f32>,
    position_world: vec3<f32>,
    n: vec3<f32>,
    v: vec3<f32>,
    p: SurfaceParams,
) -> Terms {
    var out: Terms;
    if i >= frame.light_count {
        return out;
    }
    let light = frame.first_lights[i];
    let l = safe_normalize(interpolated * facing);
    let to_light = light_vector_world(light, position_world);
    let shadow = detail_shadow(to_light, !light_is(light, LIGHT_DIRECTIONAL));
    let factor = light_factor(light, to_light) * shadow;
    return light_terms(light, shading_model(), n, l, v, factor, p);
}

@vertex
fn vs_tangent(v: VertexIn) -> TangentVarying {
    let b = vertex_basis(v);
    let to_tangent = tangent_from_world(b.frame);
    var out: TangentVarying;
    out.clip = frame.clip_from_world * vec4<f32>(b.position_world, 1.0);
    out.uv = v.uv;
    out.position_world = b.position_world;
    out.n_world = b.frame.n;
    out.t_world = vec4<f32>(b.frame.t, b.frame.w);
    out.v_tangent = to_tangent * to_eye(b.position_world);
    out.uv1 = v.uv1;
    out.color = v.color;
    // @tangent-lights-vertex
    return out;
}

fn shade_tangent(in: TangentVarying, front: bool) -> Shaded {
    let d = surface_derivatives(in.uv, in.uv1, in.position_world);
    // The thesis's fast case needs no per-fragment frame at all: a tangent-space map is used as read
    // and the light vectors arrive in tangent space. The frame is rebuilt only for object-space
    // maps, height maps (their slopes and rays are found in world space), culled or surplus
    // lights, and the debug views that show world-space vectors.
    let needs_frame = NORMAL_MODE == NORMAL_OBJECT || SURFACE_DETAIL != DETAIL_NONE || CULLED
        || frame.light_count > TANGENT_LIGHTS || VIEW == VIEW_NORMALS || VIEW == VIEW_TANGENTS || VIEW == VIEW_UV;
    var f: TangentFrame;
    f.t = vec3<f32>(1.0, 0.0, 0.0);
    f.b = vec3<f32>(0.0, 1.0, 0.0);
    f.n = vec3<f32>(0.0, 0.0, 1.0);
    f.w = 1.0;
    if needs_frame {
        f = fragment_frame(in.n_world, in.t_world, front);
    }
    let v_world = normalize(to_eye(in.position_world));
    let detail = parallax(in.uv, in.uv1, f.n, v_world, d);
    let s = sample_material(in.uv, in.uv1, in.color, detail.shift, d);
    if alpha_rejected(s.albedo.a) || detail.clipped {
        discard;
    }
    // Seen from behind (double-sided only), the frame turns around N; in its tangent coordinates a
    // vector's y and z change sign (B = cross(N, T) * w flips with N).
    let facing = select(vec3<f32>(1.0, -1.0, -1.0), vec3<f32>(1.0), front);
    let to_tangent = tangent_from_world(f);
    var n_tangent = vec3<f32>(0.0, 0.0, 1.0);
    if NORMAL_MODE == NORMAL_TANGENT {
        n_tangent = decode_tangent_normal(s.normal_texel, material.normal_scale, material.green_down != 0u, TWO_CHANNEL_NORMALS);
    } else if NORMAL_MODE == NORMAL_OBJECT {
        n_tangent = normalize(to_tangent * mapped_normal_world(s.normal_texel, f));
    }
    if height_tilts_normal() {
        let n_mapped = f.t * n_tangent.x + f.b * n_tangent.y + f.n * n_tangent.z;
        n_tangent = normalize(to_tangent * detail_normal_world(n_mapped, f.n, detail, d));
    }
    let v = normalize(in.v_tangent * facing);
    let model = shading_model();
    let p = surface_of(s, model);
    var acc: LightSum;
    if CULLED {
        acc = light_all(in.clip.xy, in.position_world, to_tangent, model, n_tangent, v, p);
    } else {
        acc.listed = frame.light_count;
        // The first TANGENT_LIGHTS lights, one statement each, from their interpolated vectors
        // (unrolled, so no local array is indexed per pixel).
        // @tangent-lights-fragment
        for (var i = TANGENT_LIGHTS; i < frame.light_count; i++) {
            let light = lights[i];
            let to_light = light_vector_world(light, in.position_world);
            let l = to_tangent * safe_normalize(to_light);
            let shadow = detail_shadow(to_light, !light_is(light, LIGHT_DIRECTIONAL));
            let factor = light_factor(light, to_light) * shadow;
            let terms = light_terms(light, model, n_tangent, l, v, factor, p);
            acc.diffuse += terms.diffuse;
            acc.specular += terms.specular;
        }
    }
    let n_world = f.t * n_tangent.x + f.b * n_tangent.y + f.n * n_tangent.z;
    let color = view_color(VIEW, view_inputs(acc, s, n_world, f, in.uv + detail.shift));
    var out: Shaded;
    out.color = apply_custom(color, in.uv, in.position_world, normalize(n_world));
    out.depth = detail_frag_depth(in.position_world, v_world, detail, in.clip.z);
    return out;
}

@fragment
fn fs_tangent(in: TangentVarying, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    return shade_tangent(in, front).color;
}

@fragment
fn fs_tangent_depth(in: TangentVarying, @builtin(front_facing) front: bool) -> ShadedWithDepth {
    let shaded = shade_tangent(in, front);
    return ShadedWithDepth(shaded.color, shaded.depth);
}
