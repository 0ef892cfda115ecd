//! Texture images as plain data: 8-bit RGBA texels plus how they are meant to be read.

/// Index of a texture in a [`crate::scene::Scene`].
pub type TextureId = usize;

/// Whether texels are sRGB-encoded colour (decoded to linear by the sampler) or linear data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorSpace {
    /// RGB holds sRGB-encoded colour (diffuse and emissive maps); alpha is linear.
    Srgb,
    /// The bytes are used as stored: normal, occlusion and metallic-roughness maps, data.
    Linear,
}

/// How texels are interpolated, for magnification, minification and between mip levels alike.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Filter {
    /// The closest texel (and the closest mip level): blocky, for pixel art and lookup tables.
    Nearest,
    /// Bilinear, and trilinear between mip levels.
    #[default]
    Linear,
}

/// How a texture coordinate outside 0..1 is read along one axis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Wrap {
    /// The image tiles: only the fractional part counts.
    #[default]
    Repeat,
    /// Coordinates are clamped to the edge texels.
    ClampToEdge,
    /// The image tiles with every other copy mirrored, so edges meet seamlessly.
    MirroredRepeat,
}

/// An RGBA8 image with its sampling settings. [`Texture::new`] checks the size; code that fills
/// the fields directly must keep `rgba8.len() == width · height · 4`.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Width in texels, at least 1.
    pub width: u32,
    /// Height in texels, at least 1.
    pub height: u32,
    /// Row-major RGBA8, row 0 at the top; `width · height · 4` bytes.
    pub rgba8: Vec<u8>,
    /// Whether the RGB bytes are sRGB-encoded colour or linear data.
    pub color_space: ColorSpace,
    /// Interpolation between texels and mip levels.
    pub filter: Filter,
    /// How texture coordinates outside 0..1 are read across the image (U); glTF samplers set U
    /// and V independently.
    pub wrap_u: Wrap,
    /// How texture coordinates outside 0..1 are read down the image (V).
    pub wrap_v: Wrap,
    /// Sample through a full mip chain.
    pub mipmaps: bool,
    /// Levels 1 and down of that chain, when built ahead of upload ([`Texture::build_mips`]; the
    /// importers do it on their loader threads, so an upload on the frame's thread only copies).
    /// Empty, or not matching the image, means the renderer builds them at upload.
    pub mips: Vec<MipLevel>,
}

/// One level of a mip chain below the image itself.
#[derive(Clone, Debug, PartialEq)]
pub struct MipLevel {
    /// Width in texels: the level above's halved, at least 1.
    pub width: u32,
    /// Height in texels: the level above's halved, at least 1.
    pub height: u32,
    /// Row-major RGBA8, as [`Texture::rgba8`].
    pub rgba8: Vec<u8>,
}

/// Texel data that does not make an image; from [`Texture::new`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TextureError {
    /// The byte count is not `width · height · 4`.
    #[error("texture is {width}×{height} but has {len} bytes; expected {expected}")]
    Size {
        /// Claimed width in texels.
        width: u32,
        /// Claimed height in texels.
        height: u32,
        /// Bytes given.
        len: usize,
        /// Bytes needed: `width · height · 4`.
        expected: usize,
    },
    /// Width or height is 0.
    #[error("texture has a zero dimension ({width}×{height})")]
    Empty {
        /// Claimed width in texels.
        width: u32,
        /// Claimed height in texels.
        height: u32,
    },
}

impl Texture {
    /// A `width × height` texture from row-major RGBA8 bytes (top row first), filtered linearly,
    /// repeating in both directions and mipmapped (the chain built at upload unless
    /// [`build_mips`](Self::build_mips) runs first). Errors when a side is 0 or the byte count
    /// is not `width · height · 4`.
    pub fn new(width: u32, height: u32, rgba8: Vec<u8>, color_space: ColorSpace) -> Result<Self, TextureError> {
        if width == 0 || height == 0 {
            return Err(TextureError::Empty { width, height });
        }
        let expected = width as usize * height as usize * 4;
        if rgba8.len() != expected {
            return Err(TextureError::Size { width, height, len: rgba8.len(), expected });
        }
        Ok(Self {
            width,
            height,
            rgba8,
            color_space,
            filter: Filter::Linear,
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
            mipmaps: true,
            mips: Vec::new(),
        })
    }

    /// Levels 1 and down of the mip chain to 1×1 (none without `mipmaps`), each a box filter of
    /// the one above, averaged in linear light for sRGB textures so that mips do not darken.
    pub fn mip_chain(&self) -> Vec<MipLevel> {
        if !self.mipmaps {
            return Vec::new();
        }
        let srgb = self.color_space == ColorSpace::Srgb;
        let count = self.width.max(self.height).ilog2();
        let mut levels: Vec<MipLevel> = Vec::with_capacity(count as usize);
        for _ in 0..count {
            let (w, h, data) =
                levels.last().map_or((self.width, self.height, &self.rgba8), |l| (l.width, l.height, &l.rgba8));
            let (width, height, rgba8) = downsample(w, h, data, srgb);
            levels.push(MipLevel { width, height, rgba8 });
        }
        levels
    }

    /// Fills [`Texture::mips`] unless it already holds this texture's chain.
    pub fn build_mips(&mut self) {
        if !self.has_mips() {
            self.mips = self.mip_chain();
        }
    }

    /// Whether [`Texture::mips`] is a whole chain of the right sizes for this image.
    pub fn has_mips(&self) -> bool {
        if !self.mipmaps {
            return false;
        }
        let count = self.width.max(self.height).ilog2() as usize;
        let (mut w, mut h) = (self.width, self.height);
        self.mips.len() == count
            && count > 0
            && self.mips.iter().all(|l| {
                (w, h) = ((w / 2).max(1), (h / 2).max(1));
                l.width == w && l.height == h && l.rgba8.len() == w as usize * h as usize * 4
            })
    }

    /// The RGBA8 bytes at column `x`, row `y` (row 0 at the top), as stored (no sRGB decoding).
    /// `x < width` and `y < height` are the caller's to keep: a row past the end panics, a column
    /// past the width reads into the next row.
    pub fn texel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = (y as usize * self.width as usize + x as usize) * 4;
        [self.rgba8[i], self.rgba8[i + 1], self.rgba8[i + 2], self.rgba8[i + 3]]
    }
}

/// Halves an RGBA8 image (box filter, odd edges clamped), averaging colour in linear light when
/// `srgb`; alpha is always linear.
pub fn downsample(width: u32, height: u32, data: &[u8], srgb: bool) -> (u32, u32, Vec<u8>) {
    use crate::colour::{linear_to_srgb, srgb_to_linear};
    let (w2, h2) = ((width / 2).max(1), (height / 2).max(1));
    // One table lookup per texel channel instead of a power function: the inputs are only 256 codes.
    static DECODE: std::sync::OnceLock<[[f32; 256]; 2]> = std::sync::OnceLock::new();
    let tables = DECODE.get_or_init(|| {
        let linear: [f32; 256] = std::array::from_fn(|c| c as f32 / 255.0);
        [linear, linear.map(srgb_to_linear)]
    });
    let table = &tables[usize::from(srgb)];
    let decode = |c: u8| table[c as usize];
    let encode = |c: f32| ((if srgb { linear_to_srgb(c) } else { c.clamp(0.0, 1.0) }) * 255.0).round() as u8;
    let mut out = Vec::with_capacity(w2 as usize * h2 as usize * 4);
    for y in 0..h2 {
        for x in 0..w2 {
            let mut sum = [0.0f32; 4];
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let sx = (x * 2 + dx).min(width - 1) as usize;
                let sy = (y * 2 + dy).min(height - 1) as usize;
                let i = (sy * width as usize + sx) * 4;
                for c in 0..3 {
                    sum[c] += decode(data[i + c]);
                }
                sum[3] += data[i + 3] as f32 / 255.0;
            }
            for (c, s) in sum.iter().enumerate() {
                let avg = s / 4.0;
                out.push(if c == 3 { (avg * 255.0).round() as u8 } else { encode(avg) });
            }
        }
    }
    (w2, h2, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_downsampling_averages_light_not_codes() {
        // Black and white average to 50 % light, which sRGB stores as 188, not 128.
        let data = [0, 0, 0, 255, 255, 255, 255, 255, 0, 0, 0, 255, 255, 255, 255, 255];
        let (w, h, out) = downsample(2, 2, &data, true);
        assert_eq!((w, h), (1, 1));
        assert_eq!(out, vec![188, 188, 188, 255]);
        let (_, _, linear) = downsample(2, 2, &data, false);
        assert_eq!(linear, vec![128, 128, 128, 255]);
    }

    #[test]
    fn mip_chains_run_down_to_one_texel_and_are_built_once() {
        let rgba8: Vec<u8> = (0..8 * 2 * 4).map(|i| (i * 7 % 256) as u8).collect();
        let mut t = Texture::new(8, 2, rgba8, ColorSpace::Srgb).unwrap();
        assert!(!t.has_mips());
        let levels = t.mip_chain();
        let sizes: Vec<(u32, u32)> = levels.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, vec![(4, 1), (2, 1), (1, 1)]);
        assert_eq!(levels[0].rgba8, downsample(8, 2, &t.rgba8, true).2);
        assert_eq!(levels[2].rgba8, downsample(2, 1, &levels[1].rgba8, true).2);
        t.build_mips();
        assert!(t.has_mips());
        assert_eq!(t.mips, levels);
        // A chain of the wrong sizes is not taken for this texture's.
        t.mips.pop();
        assert!(!t.has_mips());
        t.mipmaps = false;
        assert!(t.mip_chain().is_empty() && !t.has_mips());
    }

    #[test]
    fn odd_sizes_clamp_at_the_edge() {
        let data: Vec<u8> = (0..3 * 4).map(|i| if i % 4 == 3 { 255 } else { (i / 4 * 100) as u8 }).collect();
        let (w, h, out) = downsample(3, 1, &data, false);
        assert_eq!((w, h), (1, 1));
        assert_eq!(out[0], 50);
    }
}
