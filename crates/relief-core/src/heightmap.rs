//! Height fields and their conversion to tangent-space normal maps in the OpenGL convention
//! (+Y = green = up the image), including the RGBA8 encoding of the thesis's equation 22.

use glam::Vec3;

/// A tiling grid of heights, row-major with row 0 the top row of the image.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightField {
    /// Texels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// `width · height` heights, row-major from the top row; units are arbitrary (the normal
    /// conversion's `strength` scales them).
    pub data: Vec<f32>,
}

impl HeightField {
    /// Samples `f(x, row)` at every texel.
    pub fn new(width: u32, height: u32, f: impl Fn(u32, u32) -> f32) -> Self {
        let data = (0..height).flat_map(|row| (0..width).map(move |x| (x, row))).map(|(x, row)| f(x, row)).collect();
        Self { width, height, data }
    }

    /// The height at (`x`, `y` = row), wrapping around every edge as a tiling texture does.
    ///
    /// An empty field (or one whose `data` is shorter than `width · height`) reads as 0 where
    /// data is missing, rather than panicking.
    pub fn get_wrapped(&self, x: i64, y: i64) -> f32 {
        if self.width == 0 || self.height == 0 {
            return 0.0;
        }
        let x = x.rem_euclid(i64::from(self.width)) as usize;
        let y = y.rem_euclid(i64::from(self.height)) as usize;
        self.data.get(y * self.width as usize + x).copied().unwrap_or(0.0)
    }
}

/// The finite-difference stencil [`height_to_normals`] estimates the gradient with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NormalFilter {
    /// (h[x+1] − h[x−1]) / 2: sharpest, but sensitive to texel noise.
    #[default]
    CentralDifference,
    /// The 3 × 3 Sobel kernels divided by 8: smooths across the perpendicular axis.
    Sobel,
}

/// The height gradient (dh/dx with x right, dh/drow with rows down) at a texel.
fn gradient(h: &HeightField, x: i64, y: i64, filter: NormalFilter) -> (f32, f32) {
    let at = |dx: i64, dy: i64| h.get_wrapped(x + dx, y + dy);
    match filter {
        NormalFilter::CentralDifference => ((at(1, 0) - at(-1, 0)) * 0.5, (at(0, 1) - at(0, -1)) * 0.5),
        NormalFilter::Sobel => {
            let dx = (at(1, -1) + 2.0 * at(1, 0) + at(1, 1)) - (at(-1, -1) + 2.0 * at(-1, 0) + at(-1, 1));
            let dy = (at(-1, 1) + 2.0 * at(0, 1) + at(1, 1)) - (at(-1, -1) + 2.0 * at(0, -1) + at(1, -1));
            (dx / 8.0, dy / 8.0)
        }
    }
}

/// Unit tangent-space normals, one per texel in row-major order (row 0 at the top).
///
/// `strength` scales the slopes (height units per texel). The normal is ∝ (−s·dh/dx, +s·dh/drow, 1):
/// y has the opposite sign of x's pattern because up the image is −row. Edges wrap. A non-finite
/// result (from a non-finite height or strength) becomes (0, 0, 1).
pub fn height_to_normals(h: &HeightField, strength: f32, filter: NormalFilter) -> Vec<Vec3> {
    let mut normals = Vec::with_capacity(h.width as usize * h.height as usize);
    for y in 0..i64::from(h.height) {
        for x in 0..i64::from(h.width) {
            let (dx, dy) = gradient(h, x, y, filter);
            let n = Vec3::new(-strength * dx, strength * dy, 1.0);
            normals.push(if n.is_finite() { n.normalize_or(Vec3::Z) } else { Vec3::Z });
        }
    }
    normals
}

/// Equation 22: rgb = round((n · 0.5 + 0.5) · 255), a = 255. Components outside −1..1 saturate.
pub fn encode_normal_rgba8(n: Vec3) -> [u8; 4] {
    let channel = |c: f32| ((c * 0.5 + 0.5) * 255.0).round().clamp(0.0, 255.0) as u8;
    [channel(n.x), channel(n.y), channel(n.z), 255]
}

/// The inverse of [`encode_normal_rgba8`]: normalize(rgb / 255 · 2 − 1); alpha is ignored.
pub fn decode_normal_rgba8(c: [u8; 4]) -> Vec3 {
    let channel = |c: u8| f32::from(c) / 255.0 * 2.0 - 1.0;
    // 255 is odd, so no byte decodes to exactly 0 and the vector is never zero; the fallback is
    // only belt and braces.
    Vec3::new(channel(c[0]), channel(c[1]), channel(c[2])).normalize_or(Vec3::Z)
}

/// The whole normal map as tightly packed RGBA8 rows, top row first: `width · height · 4` bytes.
pub fn normal_map_rgba8(h: &HeightField, strength: f32, filter: NormalFilter) -> Vec<u8> {
    height_to_normals(h, strength, filter).into_iter().flat_map(encode_normal_rgba8).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILTERS: [NormalFilter; 2] = [NormalFilter::CentralDifference, NormalFilter::Sobel];

    #[test]
    fn new_is_row_major_and_get_wraps() {
        let h = HeightField::new(3, 2, |x, row| (row * 10 + x) as f32);
        assert_eq!(h.data, vec![0.0, 1.0, 2.0, 10.0, 11.0, 12.0]);
        assert_eq!(h.get_wrapped(1, 1), 11.0);
        assert_eq!(h.get_wrapped(-1, 0), 2.0);
        assert_eq!(h.get_wrapped(3, -1), 10.0);
        assert_eq!(h.get_wrapped(-7, 5), 12.0);
        assert_eq!(HeightField::new(0, 0, |_, _| 1.0).get_wrapped(4, 4), 0.0);
    }

    #[test]
    fn constant_field_and_zero_strength_give_straight_up() {
        let flat = HeightField::new(4, 3, |_, _| 7.0);
        let bumpy = HeightField::new(4, 3, |x, row| ((x * 5 + row * 3) % 4) as f32);
        for filter in FILTERS {
            assert!(height_to_normals(&flat, 3.0, filter).iter().all(|&n| n == Vec3::Z));
            assert!(height_to_normals(&bumpy, 0.0, filter).iter().all(|&n| n == Vec3::Z));
        }
    }

    #[test]
    fn ramp_rising_right_tilts_normals_left() {
        let h = HeightField::new(8, 8, |x, _| x as f32);
        for filter in FILTERS {
            let normals = height_to_normals(&h, 1.0, filter);
            for row in 0..8 {
                for x in 1..7 {
                    let n = normals[row * 8 + x];
                    assert!(n.abs_diff_eq(Vec3::new(-1.0, 0.0, 1.0).normalize(), 1e-6), "{n}");
                    assert_eq!(n.y, 0.0);
                }
            }
        }
    }

    #[test]
    fn ramp_rising_up_the_image_tilts_normals_down() {
        let h = HeightField::new(8, 8, |_, row| -(row as f32));
        for filter in FILTERS {
            let normals = height_to_normals(&h, 2.0, filter);
            for row in 1..7 {
                for x in 0..8 {
                    let n = normals[row * 8 + x];
                    assert!(n.abs_diff_eq(Vec3::new(0.0, -2.0, 1.0).normalize(), 1e-6), "{n}");
                    assert_eq!(n.x, 0.0);
                }
            }
        }
    }

    #[test]
    fn sobel_and_central_difference_agree_on_a_linear_ramp() {
        let h = HeightField::new(9, 7, |x, row| 0.3 * x as f32 - 0.7 * row as f32);
        let central = height_to_normals(&h, 1.5, NormalFilter::CentralDifference);
        let sobel = height_to_normals(&h, 1.5, NormalFilter::Sobel);
        for row in 1..6 {
            for x in 1..8 {
                let i = row * 9 + x;
                assert!(central[i].abs_diff_eq(sobel[i], 1e-6), "{} vs {}", central[i], sobel[i]);
            }
        }
    }

    #[test]
    fn encoding_round_trips_and_matches_equation_22() {
        assert_eq!(encode_normal_rgba8(Vec3::Z), [128, 128, 255, 255]);
        assert_eq!(encode_normal_rgba8(Vec3::NEG_X), [0, 128, 128, 255]);
        for n in [
            Vec3::Z,
            Vec3::new(-1.0, 0.0, 1.0).normalize(),
            Vec3::new(0.3, -0.8, 0.2).normalize(),
            Vec3::new(0.01, 0.02, 1.0).normalize(),
        ] {
            let back = decode_normal_rgba8(encode_normal_rgba8(n));
            assert!((back - n).abs().max_element() <= 1.0 / 127.0, "{n} -> {back}");
            assert!((back.length() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn normal_map_is_width_by_height_rgba() {
        let h = HeightField::new(5, 3, |x, _| x as f32);
        let bytes = normal_map_rgba8(&h, 1.0, NormalFilter::Sobel);
        assert_eq!(bytes.len(), 5 * 3 * 4);
        let normals = height_to_normals(&h, 1.0, NormalFilter::Sobel);
        for (texel, n) in bytes.chunks_exact(4).zip(normals) {
            assert_eq!(texel, encode_normal_rgba8(n));
        }
    }
}
