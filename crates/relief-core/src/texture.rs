//! Texture images as plain data: 8-bit RGBA texels plus how they are meant to be read.

/// Index of a texture in a [`crate::scene::Scene`].
pub type TextureId = usize;

/// Whether texels are sRGB-encoded colour (decoded to linear by the sampler) or linear data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorSpace {
    Srgb,
    Linear,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Filter {
    Nearest,
    #[default]
    Linear,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Wrap {
    #[default]
    Repeat,
    ClampToEdge,
    MirroredRepeat,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub width: u32,
    pub height: u32,
    /// Row-major RGBA8, row 0 at the top; `width · height · 4` bytes.
    pub rgba8: Vec<u8>,
    pub color_space: ColorSpace,
    pub filter: Filter,
    /// How texture coordinates outside 0..1 are read, across (U) and down (V) the image; glTF
    /// samplers set the two independently.
    pub wrap_u: Wrap,
    pub wrap_v: Wrap,
    /// Build a full mip chain at upload.
    pub mipmaps: bool,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TextureError {
    #[error("texture is {width}×{height} but has {len} bytes; expected {expected}")]
    Size { width: u32, height: u32, len: usize, expected: usize },
    #[error("texture has a zero dimension ({width}×{height})")]
    Empty { width: u32, height: u32 },
}

impl Texture {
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
        })
    }

    pub fn texel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = (y as usize * self.width as usize + x as usize) * 4;
        [self.rgba8[i], self.rgba8[i + 1], self.rgba8[i + 2], self.rgba8[i + 3]]
    }
}
