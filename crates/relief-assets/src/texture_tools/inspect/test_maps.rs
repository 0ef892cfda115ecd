//! Normal maps made from height fields, shared by the inspection's unit tests.

use relief_core::heightmap::{
    HeightField, NormalConvention, NormalFilter, NormalMapOptions, WrapMode, normal_map_rgba8_with,
};

use super::{ColourTags, Inspection, inspect_rgba8};

pub(super) const SIZE: u32 = 128;

/// Bumps with mixed curvature everywhere: a sum of products of sines.
pub(super) fn bumps() -> HeightField {
    HeightField::new(SIZE, SIZE, |x, y| {
        let (x, y) = (x as f32 * std::f32::consts::TAU / SIZE as f32, y as f32 * std::f32::consts::TAU / SIZE as f32);
        3.0 * (2.0 * x).sin() * (3.0 * y).sin() + 2.0 * (5.0 * x + 1.0).cos() * (4.0 * y).sin()
    })
}

pub(super) fn map(field: &HeightField, convention: NormalConvention) -> Vec<u8> {
    let options = NormalMapOptions { strength: 0.5, filter: NormalFilter::Sobel, wrap: WrapMode::Repeat, convention };
    normal_map_rgba8_with(field, &options)
}

pub(super) fn inspect(rgba8: &[u8]) -> Inspection {
    inspect_rgba8(SIZE, SIZE, rgba8, ColourTags::default())
}

pub(super) fn srgb_encoded(rgba8: &[u8]) -> Vec<u8> {
    let e = |c: u8| (relief_core::colour::linear_to_srgb(f32::from(c) / 255.0) * 255.0).round() as u8;
    rgba8.chunks_exact(4).flat_map(|t| [e(t[0]), e(t[1]), e(t[2]), t[3]]).collect()
}
