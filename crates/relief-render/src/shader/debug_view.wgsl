// The one debug-view switch, shared by the forward and deferred lighting passes. Each pass fills
// what it has; the render list sends views a pass cannot serve (tangents and UVs under deferred)
// to the forward pass instead.

struct ViewInputs {
    // The finished colour, shown by VIEW_SHADED.
    shaded: vec4<f32>,
    albedo: vec3<f32>,
    diffuse: vec3<f32>,
    specular: vec3<f32>,
    // Alpha for the colour views (1 where the surface is opaque).
    alpha: f32,
    n_world: vec3<f32>,
    t_world: vec3<f32>,
    uv: vec2<f32>,
    // The tangent frame is mirrored (its handedness is negative).
    mirrored: bool,
    light_count: u32,
};

fn view_color(view: u32, v: ViewInputs) -> vec4<f32> {
    switch view {
        case VIEW_NORMALS: {
            return data_color(v.n_world * 0.5 + 0.5);
        }
        case VIEW_TANGENTS: {
            return data_color(v.t_world * 0.5 + 0.5);
        }
        case VIEW_UV: {
            return data_color(vec3<f32>(fract(v.uv), select(0.0, 1.0, v.mirrored)));
        }
        case VIEW_ALBEDO: {
            return vec4<f32>(v.albedo, v.alpha);
        }
        case VIEW_DIFFUSE: {
            return vec4<f32>(v.diffuse, v.alpha);
        }
        case VIEW_SPECULAR: {
            return vec4<f32>(v.specular, v.alpha);
        }
        case VIEW_LIGHT_COUNT: {
            return vec4<f32>(heat(v.light_count), 1.0);
        }
        default: {
            return v.shaded;
        }
    }
}
