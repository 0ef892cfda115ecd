//! Height fields and their conversion to tangent-space normal maps, in the OpenGL convention
//! (+Y = green = up the image) unless a [`NormalConvention`] says otherwise, including the RGBA8
//! encoding of the thesis's equation 22 and the green flip between the two conventions.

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

    /// The height at (`x`, `y` = row) under `wrap`: [`WrapMode::Repeat`] as
    /// [`HeightField::get_wrapped`]; [`WrapMode::Clamp`] continues the surface past each edge along
    /// the slope between the edge texel and its inner neighbour, so a difference stencil reaching
    /// past the border reads the edge's own one-sided slope instead of a halved one (what reading
    /// the clamped edge texel again would give) or the opposite edge's heights.
    pub fn get(&self, x: i64, y: i64, wrap: WrapMode) -> f32 {
        match wrap {
            WrapMode::Repeat => self.get_wrapped(x, y),
            WrapMode::Clamp => self.get_extended(x, y),
        }
    }

    fn get_extended(&self, x: i64, y: i64) -> f32 {
        let (w, h) = (i64::from(self.width), i64::from(self.height));
        if w == 0 || h == 0 {
            return 0.0;
        }
        if x < 0 || x >= w {
            let (edge, inner, distance) = if x < 0 { (0, 1, -x) } else { (w - 1, w - 2, x - (w - 1)) };
            let at_edge = self.get_extended(edge, y);
            if w < 2 {
                return at_edge;
            }
            return at_edge + (at_edge - self.get_extended(inner, y)) * distance as f32;
        }
        if y < 0 || y >= h {
            let (edge, inner, distance) = if y < 0 { (0, 1, -y) } else { (h - 1, h - 2, y - (h - 1)) };
            let at_edge = self.get_extended(x, edge);
            if h < 2 {
                return at_edge;
            }
            return at_edge + (at_edge - self.get_extended(x, inner)) * distance as f32;
        }
        self.get_wrapped(x, y)
    }
}

/// How a height field continues past its edges when a difference stencil reaches over them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum WrapMode {
    /// The field tiles: the texel past the right edge is the left column (seamless textures).
    #[default]
    Repeat,
    /// The field does not tile: past an edge it continues along the edge's own slope.
    Clamp,
}

/// Which way a tangent-space normal map's green channel points.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NormalConvention {
    /// +Y (green) points up the image, towards decreasing v: OpenGL, glTF, Blender, Relief.
    #[default]
    OpenGl,
    /// +Y (green) points down the image: DirectX, Unreal, 3ds Max.
    DirectX,
}

/// Everything [`height_to_normals_with`] needs besides the heights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalMapOptions {
    /// Scales the slopes: heights are multiplied by it, in height units per texel.
    pub strength: f32,
    /// The difference stencil.
    pub filter: NormalFilter,
    /// How the field continues past its edges.
    pub wrap: WrapMode,
    /// The convention the normals are written in.
    pub convention: NormalConvention,
}

impl Default for NormalMapOptions {
    fn default() -> Self {
        Self {
            strength: 1.0,
            filter: NormalFilter::default(),
            wrap: WrapMode::default(),
            convention: NormalConvention::default(),
        }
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
fn gradient(h: &HeightField, x: i64, y: i64, filter: NormalFilter, wrap: WrapMode) -> (f32, f32) {
    let at = |dx: i64, dy: i64| h.get(x + dx, y + dy, wrap);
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
    height_to_normals_with(h, &NormalMapOptions { strength, filter, ..NormalMapOptions::default() })
}

/// [`height_to_normals`] with a choice of edge handling and output convention: in
/// [`NormalConvention::DirectX`] the y of every normal is negated.
pub fn height_to_normals_with(h: &HeightField, options: &NormalMapOptions) -> Vec<Vec3> {
    let strength = options.strength;
    let y_sign = match options.convention {
        NormalConvention::OpenGl => 1.0,
        NormalConvention::DirectX => -1.0,
    };
    let mut normals = Vec::with_capacity(h.width as usize * h.height as usize);
    for y in 0..i64::from(h.height) {
        for x in 0..i64::from(h.width) {
            let (dx, dy) = gradient(h, x, y, options.filter, options.wrap);
            let n = Vec3::new(-strength * dx, y_sign * strength * dy, 1.0);
            normals.push(if n.is_finite() { n.normalize_or(Vec3::Z) } else { Vec3::Z });
        }
    }
    normals
}

/// Turns an RGBA8 tangent-space normal map from one convention into the other, in place: green
/// becomes 255 − green, which is exactly −y under equation 22 (so twice is the identity). Red, blue
/// and alpha are untouched; a trailing partial texel is left alone.
pub fn flip_green_rgba8(rgba8: &mut [u8]) {
    for texel in rgba8.chunks_exact_mut(4) {
        texel[1] = 255 - texel[1];
    }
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

/// [`normal_map_rgba8`] with [`NormalMapOptions`].
pub fn normal_map_rgba8_with(h: &HeightField, options: &NormalMapOptions) -> Vec<u8> {
    height_to_normals_with(h, options).into_iter().flat_map(encode_normal_rgba8).collect()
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

    const WRAPS: [WrapMode; 2] = [WrapMode::Repeat, WrapMode::Clamp];

    fn options(strength: f32, filter: NormalFilter, wrap: WrapMode) -> NormalMapOptions {
        NormalMapOptions { strength, filter, wrap, convention: NormalConvention::OpenGl }
    }

    /// h = a·x + b·row: the normal is normalize(−s·a, +s·b, 1) at every texel when the field does
    /// not tile, and inside the border when it does (the wrap makes a cliff there).
    #[test]
    fn tilted_plane_gives_its_analytic_normal() {
        let (a, b, s) = (0.3f32, -0.45f32, 1.7f32);
        let (w, h) = (23u32, 17u32);
        let field = HeightField::new(w, h, |x, row| a * x as f32 + b * row as f32);
        let expected = Vec3::new(-s * a, s * b, 1.0).normalize();
        for filter in FILTERS {
            for wrap in WRAPS {
                let normals = height_to_normals_with(&field, &options(s, filter, wrap));
                for row in 0..h {
                    for x in 0..w {
                        let border = x == 0 || row == 0 || x == w - 1 || row == h - 1;
                        let n = normals[(row * w + x) as usize];
                        if wrap == WrapMode::Clamp || !border {
                            assert!(
                                n.abs_diff_eq(expected, 1e-5),
                                "{filter:?} {wrap:?} ({x}, {row}): {n} vs {expected}"
                            );
                        } else {
                            assert!(!n.abs_diff_eq(expected, 1e-2), "the tiled border sees the cliff at ({x}, {row})");
                        }
                    }
                }
            }
        }
    }

    /// h = c·((x − cx)² + (row − cy)²): ∂h/∂x = 2c(x − cx) and ∂h/∂row = 2c(row − cy), which the
    /// central difference of a quadratic gives exactly (and Sobel's cross-axis average too).
    #[test]
    fn paraboloid_gives_its_analytic_normals() {
        let (c, cx, cy, s) = (0.02f32, 12.5f32, 9.0f32, 2.0f32);
        let (w, h) = (26u32, 19u32);
        let field = HeightField::new(w, h, |x, row| c * ((x as f32 - cx).powi(2) + (row as f32 - cy).powi(2)));
        for filter in FILTERS {
            for wrap in WRAPS {
                let normals = height_to_normals_with(&field, &options(s, filter, wrap));
                let mut worst = 0.0f32;
                for row in 1..h - 1 {
                    for x in 1..w - 1 {
                        let (dx, dy) = (2.0 * c * (x as f32 - cx), 2.0 * c * (row as f32 - cy));
                        let expected = Vec3::new(-s * dx, s * dy, 1.0).normalize();
                        let n = normals[(row * w + x) as usize];
                        worst = worst.max((n - expected).abs().max_element());
                    }
                }
                assert!(worst < 1e-5, "{filter:?} {wrap:?}: off by {worst}");
                // A paraboloid's normals all lean away from its lowest point.
                let corner = normals[0];
                assert!(corner.x > 0.3 && corner.y < -0.2, "{filter:?} {wrap:?}: {corner}");
            }
        }
    }

    #[test]
    fn clamp_extends_edges_along_their_slope() {
        let h = HeightField::new(3, 2, |x, row| (x * x) as f32 + 10.0 * row as f32);
        assert_eq!(h.get(-1, 0, WrapMode::Clamp), -1.0);
        assert_eq!(h.get(3, 0, WrapMode::Clamp), 7.0);
        assert_eq!(h.get(0, -1, WrapMode::Clamp), -10.0);
        assert_eq!(h.get(-1, 2, WrapMode::Clamp), 19.0);
        assert_eq!(h.get(-1, 0, WrapMode::Repeat), 4.0);
        let single = HeightField::new(1, 1, |_, _| 5.0);
        assert_eq!(single.get(-3, 4, WrapMode::Clamp), 5.0);
        assert_eq!(HeightField::new(0, 0, |_, _| 1.0).get(-1, -1, WrapMode::Clamp), 0.0);
    }

    #[test]
    fn directx_output_negates_y_only() {
        let field = HeightField::new(9, 9, |x, row| ((x * 7 + row * 3) % 5) as f32 * 0.4);
        for filter in FILTERS {
            let gl = height_to_normals_with(&field, &options(1.3, filter, WrapMode::Repeat));
            let dx_options =
                NormalMapOptions { convention: NormalConvention::DirectX, ..options(1.3, filter, WrapMode::Repeat) };
            let dx = height_to_normals_with(&field, &dx_options);
            assert!(gl.iter().any(|n| n.y.abs() > 0.1));
            for (a, b) in gl.iter().zip(&dx) {
                assert_eq!(*b, Vec3::new(a.x, -a.y, a.z));
            }
            let mut bytes = normal_map_rgba8_with(&field, &options(1.3, filter, WrapMode::Repeat));
            flip_green_rgba8(&mut bytes);
            for (texel, n) in bytes.chunks_exact(4).zip(&dx) {
                let back = decode_normal_rgba8([texel[0], texel[1], texel[2], texel[3]]);
                assert!((back - *n).abs().max_element() <= 1.0 / 127.0, "{back} vs {n}");
            }
        }
    }

    #[test]
    fn flip_green_twice_is_the_identity_and_once_negates_y() {
        let original: Vec<u8> =
            (0..=255u8).flat_map(|g| [g.wrapping_mul(7), g, 255 - g, g / 2]).chain([9, 9]).collect();
        let mut flipped = original.clone();
        flip_green_rgba8(&mut flipped);
        assert_ne!(flipped, original);
        for (f, o) in flipped.chunks_exact(4).zip(original.chunks_exact(4)) {
            assert_eq!([f[0], f[2], f[3]], [o[0], o[2], o[3]]);
            let y = |g: u8| f32::from(g) / 255.0 * 2.0 - 1.0;
            assert!((y(f[1]) + y(o[1])).abs() < 1e-6);
        }
        assert_eq!(&flipped[1024..], &[9, 9]);
        flip_green_rgba8(&mut flipped);
        assert_eq!(flipped, original);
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
