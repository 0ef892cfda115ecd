// The world-space normal-mapping path (vs_world/fs_world): the TBN is interpolated and the map's
// normal is turned into world space per fragment. The G-buffer pass shares its vertex stage.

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
    out.n_world = b.frame.n;
    out.t_world = vec4<f32>(b.frame.t, b.frame.w);
    return out;
}

// The interpolated frame, rebuilt orthonormal. `front` is false only for double-sided materials
// seen from behind (single-sided back faces are culled): their geometric normal, and with it the
// frame's bitangent, is turned around.
fn fragment_frame(n_world: vec3<f32>, t_world: vec4<f32>, front: bool) -> TangentFrame {
    let n_geo = select(-1.0, 1.0, front) * normalize(n_world);
    return tangent_frame(n_geo, t_world.xyz, t_world.w);
}

// A shaded fragment and the depth it is to have (detail_frag_depth).
struct Shaded {
    color: vec4<f32>,
    depth: f32,
};

// A fragment that writes its depth: the PARALLAX_DEPTH variants' entry points (frag_depth turns
// early depth testing off, so only they have it).
struct ShadedWithDepth {
    @location(0) color: vec4<f32>,
    @builtin(frag_depth) depth: f32,
};

fn shade_world(in: WorldVarying, front: bool) -> Shaded {
    let d = surface_derivatives(in.uv, in.uv1, in.position_world);
    let f = fragment_frame(in.n_world, in.t_world, front);
    let v = normalize(to_eye(in.position_world));
    let detail = parallax(in.uv, in.uv1, f.n, v, d);
    let s = sample_material(in.uv, in.uv1, in.color, detail.shift, d);
    if alpha_rejected(s.albedo.a) || detail.clipped {
        discard;
    }
    let n = detail_normal_world(mapped_normal_world(s.normal_texel, f), f.n, detail, d);
    let identity = mat3x3<f32>(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0, 0.0, 1.0));
    let model = shading_model();
    let acc = light_all(in.clip.xy, in.position_world, identity, model, n, v, surface_of(s, model));
    let color = view_color(VIEW, view_inputs(acc, s, n, f, in.uv + detail.shift));
    var out: Shaded;
    out.color = apply_custom(color, in.uv, in.position_world, n);
    out.depth = detail_frag_depth(in.position_world, v, detail, in.clip.z);
    return out;
}

@fragment
fn fs_world(in: WorldVarying, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    return shade_world(in, front).color;
}

@fragment
fn fs_world_depth(in: WorldVarying, @builtin(front_facing) front: bool) -> ShadedWithDepth {
    let shaded = shade_world(in, front);
    return ShadedWithDepth(shaded.color, shaded.depth);
}
