// A material's custom shader: `custom_shade` (the material's WGSL, or the identity) sees the lit
// colour and the values below, in the shaded view only.

// What a material's custom shader sees (see relief_core::Material::custom_shader).
struct CustomInput {
    uv: vec2<f32>,
    position_world: vec3<f32>,
    // The shading normal in world space, after normal mapping.
    n_world: vec3<f32>,
    time: f32,
    user: array<vec4<f32>, 8>,
};

// @custom-shade

fn apply_custom(color: vec4<f32>, uv: vec2<f32>, position_world: vec3<f32>, n_world: vec3<f32>) -> vec4<f32> {
    if VIEW != VIEW_SHADED {
        return color;
    }
    var c: CustomInput;
    c.uv = uv;
    c.position_world = position_world;
    c.n_world = n_world;
    c.time = frame.time;
    c.user = object.user;
    return custom_shade(color, c);
}

