// The deferred G-buffer pass: the world-space path's vertex stage and material, writing the
// surface instead of lighting it (deferred/lighting.wgsl reads it back).

struct GBuffer {
    // rgb: diffuse colour (Blinn-Phong, Phong) or base colour (PBR), sRGB target; a: 1 where drawn.
    @location(0) albedo: vec4<f32>,
    // xy: octahedral world normal after normal mapping; z: shininess (roughness under PBR);
    // w: shading model.
    @location(1) normal: vec4<f32>,
    // rgb: specular colour (Blinn-Phong, Phong) or (metallic, 0, 0) (PBR).
    @location(2) specular: vec4<f32>,
    // rgb: emission plus the frame's ambient light on this surface, already final.
    @location(3) unlit: vec4<f32>,
    // Bits of the clip-space depth (0 near, 1 far), for position reconstruction.
    @location(4) depth: u32,
};

// fs_gbuffer's targets and the depth the PARALLAX_DEPTH variants write.
struct GBufferWithDepth {
    @location(0) albedo: vec4<f32>,
    @location(1) normal: vec4<f32>,
    @location(2) specular: vec4<f32>,
    @location(3) unlit: vec4<f32>,
    // The fragment's own depth still: the lighting pass lights the surface point the forward
    // pass lights, and only the depth test sees the marched one.
    @location(4) depth: u32,
    @builtin(frag_depth) frag_depth: f32,
};

@fragment
fn fs_gbuffer(in: WorldVarying, @builtin(front_facing) front: bool) -> GBuffer {
    return gbuffer_surface(in, front);
}

@fragment
fn fs_gbuffer_depth(in: WorldVarying, @builtin(front_facing) front: bool) -> GBufferWithDepth {
    let g = gbuffer_surface(in, front);
    return GBufferWithDepth(g.albedo, g.normal, g.specular, g.unlit, g.depth, gbuffer_frag_depth);
}

// The depth the last gbuffer_surface call found for its fragment (a private variable: GBuffer is
// entry-point output and cannot carry a member without a location).
var<private> gbuffer_frag_depth: f32;

fn gbuffer_surface(in: WorldVarying, front: bool) -> GBuffer {
    let d = surface_derivatives(in.uv, in.uv1, in.position_world);
    let f = fragment_frame(in.n_world, in.t_world, front);
    let v = normalize(to_eye(in.position_world));
    let detail = parallax(in.uv, in.uv1, f.n, v, d);
    let s = sample_material(in.uv, in.uv1, in.color, detail.shift, d);
    if alpha_rejected(s.albedo.a) || detail.clipped {
        discard;
    }
    let n = detail_normal_world(mapped_normal_world(s.normal_texel, f), f.n, detail, d);
    var out: GBuffer;
    let model = shading_model();
    let p = surface_of(s, model);
    out.albedo = vec4<f32>(p.albedo, 1.0);
    // Roughness shapes highlights sharply, so under PBR it takes the 16-bit slot of shininess.
    let pbr = model == MODEL_PBR;
    out.normal = vec4<f32>(oct_encode(n), select(p.shininess, p.roughness, pbr), f32(model));
    out.specular = vec4<f32>(select(p.specular, vec3<f32>(p.metallic, 0.0, 0.0), pbr), 1.0);
    out.unlit = vec4<f32>(unlit(s), 1.0);
    if is_unlit() {
        out.normal.w = f32(MODEL_UNLIT);
        out.unlit = vec4<f32>(s.albedo.rgb, 1.0);
    }
    out.depth = bitcast<u32>(in.clip.z);
    gbuffer_frag_depth = detail_frag_depth(in.position_world, v, detail, in.clip.z);
    return out;
}
