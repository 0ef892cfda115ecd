// Normals and tangent frames: the one TBN construction every pass uses, tangent-space normal-map
// decoding, and the G-buffer's normal encoding.

// A unit vector perpendicular to n, for tangents that degenerate (parallel to n or zero).
fn any_orthonormal(n: vec3<f32>) -> vec3<f32> {
    let axis = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), abs(n.x) > 0.9);
    return normalize(cross(n, axis));
}

// Gram-Schmidt: t made perpendicular to the unit normal n.
fn orthogonal_tangent(n: vec3<f32>, t: vec3<f32>) -> vec3<f32> {
    let projected = t - n * dot(n, t);
    let len = length(projected);
    if len < 1e-6 {
        return any_orthonormal(n);
    }
    return projected / len;
}

// Equation 22 inverted, with the material's scale and convention. A two-channel map (RG, as BC5
// stores it) rebuilds z from the decoded x and y: the rebuild must follow the [−1, 1] decode, and
// the clamp keeps texels whose x² + y² passes 1 (filtering, quantisation) from making a NaN.
fn decode_tangent_normal(texel: vec3<f32>, scale: f32, green_down: bool, two_channel: bool) -> vec3<f32> {
    var n = texel * 2.0 - 1.0;
    if two_channel {
        n.z = sqrt(saturate(1.0 - dot(n.xy, n.xy)));
    }
    if green_down {
        n.y = -n.y;
    }
    n = vec3<f32>(n.xy * scale, n.z);
    let len = length(n);
    if len < 1e-6 {
        return vec3<f32>(0.0, 0.0, 1.0);
    }
    return n / len;
}

// Octahedral normal encoding (Cigolle et al. 2014) for the G-buffer: a unit vector in two numbers,
// error under 1e-3 at 16-bit float. Mirrored by relief_core::shading::{oct_encode, oct_decode}.
fn oct_wrap(v: vec2<f32>) -> vec2<f32> {
    let s = select(vec2<f32>(-1.0), vec2<f32>(1.0), v >= vec2<f32>(0.0));
    return (1.0 - abs(v.yx)) * s;
}

fn oct_encode(n: vec3<f32>) -> vec2<f32> {
    let p = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    return select(oct_wrap(p), p, n.z >= 0.0);
}

fn oct_decode(e: vec2<f32>) -> vec3<f32> {
    var n = vec3<f32>(e, 1.0 - abs(e.x) - abs(e.y));
    let t = max(-n.z, 0.0);
    n.x += select(t, -t, n.x >= 0.0);
    n.y += select(t, -t, n.y >= 0.0);
    return normalize(n);
}


// An orthonormal tangent frame with its handedness: T along +u, B = cross(N, T) * w up the image.
struct TangentFrame {
    t: vec3<f32>,
    b: vec3<f32>,
    n: vec3<f32>,
    w: f32,
};

// The one TBN construction, used per vertex and per fragment: `n` is the unit normal, `t` any
// tangent (made perpendicular here), and a negative `handedness` mirrors the bitangent.
fn tangent_frame(n: vec3<f32>, t: vec3<f32>, handedness: f32) -> TangentFrame {
    var f: TangentFrame;
    f.n = n;
    f.t = orthogonal_tangent(n, t);
    f.w = select(1.0, -1.0, handedness < 0.0);
    f.b = cross(n, f.t) * f.w;
    return f;
}

// World to tangent coordinates. The frame is orthonormal, so its transpose is its inverse (thesis
// equation 25, corrected: the thesis inverts a matrix that need not be orthogonal).
fn tangent_from_world(f: TangentFrame) -> mat3x3<f32> {
    return transpose(mat3x3<f32>(f.t, f.b, f.n));
}
