//! Colour encoding: the sRGB transfer function, which textures, the demo's generated maps, mip
//! averaging and the CPU shading mirrors all share. Lighting is linear; sRGB is decoded when a
//! colour texture is read and encoded once, at the output.

use glam::Vec3;

/// The sRGB transfer function, decoding.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

/// The sRGB transfer function, encoding (applied once, at the output).
pub fn linear_to_srgb(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.0031308 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
}

/// What an `Rgba8UnormSrgb` target stores for a linear colour.
pub fn encode_srgb8(c: Vec3) -> [u8; 3] {
    let q = |x: f32| (linear_to_srgb(x) * 255.0).round() as u8;
    [q(c.x), q(c.y), q(c.z)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips_and_hits_known_points() {
        assert_eq!(encode_srgb8(Vec3::new(0.0, 1.0, 0.5)), [0, 255, 188]);
        for i in 0..=255 {
            let c = i as f32 / 255.0;
            assert!((linear_to_srgb(srgb_to_linear(c)) - c).abs() < 1e-5);
        }
    }
}
