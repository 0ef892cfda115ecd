// Deferred lighting: one full-screen triangle reads the G-buffer written by fs_gbuffer, rebuilds the
// world position from depth, and lights every pixel in world space from its cluster's light list
// (or every light, with culling off), with the same functions as the forward pass.

@group(1) @binding(0) var gbuffer_albedo: texture_2d<f32>;
@group(1) @binding(1) var gbuffer_normal: texture_2d<f32>;
@group(1) @binding(2) var gbuffer_specular: texture_2d<f32>;
@group(1) @binding(3) var gbuffer_unlit: texture_2d<f32>;
@group(1) @binding(4) var gbuffer_depth: texture_2d<u32>;

// The light loop's surface-detail hook: parallax self-shadowing needs the material's height
// texture, so materials with it are drawn forward in deferred frames and nothing here is shadowed.
fn detail_shadow(to_light_world: vec3<f32>, positional: bool) -> f32 {
    return 1.0;
}

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // One triangle that covers the screen: (-1,-1), (3,-1), (-1,3).
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_deferred(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let pixel = vec2<i32>(frag.xy);
    let depth = bitcast<f32>(textureLoad(gbuffer_depth, pixel, 0).r);
    if depth >= 1.0 {
        // Nothing drawn here: keep the clear colour.
        discard;
    }
    let albedo = textureLoad(gbuffer_albedo, pixel, 0).rgb;
    let packed = textureLoad(gbuffer_normal, pixel, 0);
    let specular = textureLoad(gbuffer_specular, pixel, 0).rgb;
    let unlit_color = textureLoad(gbuffer_unlit, pixel, 0).rgb;
    let n = oct_decode(packed.xy);
    // Clip space has y up while pixels count down.
    let ndc = vec2<f32>(frag.x / frame.target_size.x * 2.0 - 1.0, 1.0 - frag.y / frame.target_size.y * 2.0);
    let world = frame.world_from_clip * vec4<f32>(ndc, depth, 1.0);
    let position_world = world.xyz / world.w;
    let v = normalize(to_eye(position_world));
    let identity = mat3x3<f32>(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0, 0.0, 1.0));
    let model = u32(packed.w + 0.5);
    var p: SurfaceParams;
    p.albedo = albedo;
    if model == MODEL_PBR {
        p.metallic = specular.x;
        p.roughness = packed.z;
    } else {
        p.specular = specular;
        p.shininess = packed.z;
    }
    var acc: LightSum;
    if model != MODEL_UNLIT {
        acc = light_all(frag.xy, position_world, identity, model, n, v, p);
    } else {
        acc.listed = light_span(frag.xy, position_world).y;
    }
    var view: ViewInputs;
    view.shaded = vec4<f32>(unlit_color + acc.diffuse + acc.specular, 1.0);
    view.albedo = albedo;
    view.diffuse = acc.diffuse;
    view.specular = acc.specular;
    view.alpha = 1.0;
    view.n_world = n;
    view.light_count = acc.listed;
    return view_color(VIEW, view);
}
