// Colour: sRGB decoding (the target encodes once, so shaders decode only data they must show
// exactly) and the colours of the debug views.

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let low = c / 12.92;
    let high = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return select(high, low, c <= vec3<f32>(0.04045));
}

// Colour for data views (normals, tangents, UVs): chosen so the stored 8-bit value is v * 0.5 + 0.5
// exactly, undoing the target's sRGB encode.
fn data_color(encoded: vec3<f32>) -> vec4<f32> {
    return vec4<f32>(srgb_to_linear(clamp(encoded, vec3<f32>(0.0), vec3<f32>(1.0))), 1.0);
}

// Light-count heat map: black at zero, then blue, green, yellow, red at 64 lights or more.
fn heat(count: u32) -> vec3<f32> {
    if count == 0u {
        return vec3<f32>(0.0);
    }
    let t = clamp(log2(f32(count)) / 6.0, 0.0, 1.0);
    let c = vec3<f32>(smoothstep(0.4, 0.8, t), smoothstep(0.0, 0.4, t) - smoothstep(0.8, 1.0, t), 1.0 - smoothstep(0.2, 0.5, t));
    return srgb_to_linear(c);
}
