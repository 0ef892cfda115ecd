//! Image decoding for both importers (PNG, JPEG and WebP, with allocation limits) and the fallback
//! texture that stands in for one that cannot be read. Colour space, filter and wrap are decided by
//! the caller from how the texture is used.

use std::io::Cursor;
use std::path::Path;

use relief_core::texture::{ColorSpace, Filter, Texture};

/// Larger than any texture a GPU here accepts; refused before decoding allocates the texels.
const MAX_DIMENSION: u32 = 16384;
/// Decoder working memory on top of the output, bounded so a hostile header cannot exhaust RAM.
const MAX_ALLOC: u64 = 1 << 30;

/// An 8×8 magenta/black checker: unmistakable in any render, so a missing texture is noticed.
pub fn fallback_texture(color_space: ColorSpace) -> Texture {
    let mut rgba = Vec::with_capacity(8 * 8 * 4);
    for y in 0..8u32 {
        for x in 0..8u32 {
            rgba.extend_from_slice(if (x + y) % 2 == 0 { &[255, 0, 255, 255] } else { &[0, 0, 0, 255] });
        }
    }
    Texture {
        width: 8,
        height: 8,
        rgba8: rgba,
        color_space,
        filter: Filter::Nearest,
        wrap_u: Default::default(),
        wrap_v: Default::default(),
        mipmaps: false,
        mips: Vec::new(),
    }
}

/// Decoded RGBA8 texels, row 0 at the top.
#[derive(Debug)]
pub struct Decoded {
    pub width: u32,
    pub height: u32,
    pub rgba8: Vec<u8>,
}

impl Decoded {
    pub fn to_texture(&self, color_space: ColorSpace) -> Texture {
        Texture {
            width: self.width,
            height: self.height,
            rgba8: self.rgba8.clone(),
            color_space,
            filter: Filter::Linear,
            wrap_u: Default::default(),
            wrap_v: Default::default(),
            mipmaps: true,
            mips: Vec::new(),
        }
    }

    /// True when nearly every texel is grey: a height (bump) map rather than a normal map, whose
    /// blue channel sits near 1 wherever red and green sit near ½.
    pub fn is_greyscale(&self) -> bool {
        let texels = self.rgba8.chunks_exact(4);
        let total = texels.len().max(1);
        let grey = texels.filter(|t| t[0].abs_diff(t[1]) <= 8 && t[1].abs_diff(t[2]) <= 8).count();
        grey * 100 >= total * 98
    }
}

/// A height image (0..1 from black to white, red channel) to a tangent-space normal map, OpenGL
/// convention, with the importers' shared slope (`geometry::BUMP_STRENGTH` × the file's bump
/// multiplier): OBJ's `map_Bump` and Assimp's height slot.
pub fn height_to_normal_texture(decoded: &Decoded, multiplier: f32) -> Texture {
    use relief_core::heightmap::{HeightField, NormalFilter, normal_map_rgba8};
    let w = decoded.width;
    let field = HeightField::new(w, decoded.height, |x, y| {
        f32::from(decoded.rgba8[(y as usize * w as usize + x as usize) * 4]) / 255.0
    });
    let rgba8 = normal_map_rgba8(&field, crate::geometry::BUMP_STRENGTH * multiplier, NormalFilter::Sobel);
    Decoded { width: w, height: decoded.height, rgba8 }.to_texture(ColorSpace::Linear)
}

/// Decodes PNG, JPEG or WebP bytes (format sniffed from the content, not trusted from a name or MIME type).
pub fn decode(bytes: &[u8]) -> Result<Decoded, String> {
    let mut reader =
        image::ImageReader::new(Cursor::new(bytes)).with_guessed_format().map_err(|e| format!("cannot read: {e}"))?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_DIMENSION);
    limits.max_image_height = Some(MAX_DIMENSION);
    limits.max_alloc = Some(MAX_ALLOC);
    reader.limits(limits);
    if reader.format().is_none() {
        return Err("not a PNG, JPEG or WebP image".into());
    }
    let image = reader.decode().map_err(|e| e.to_string())?;
    let rgba = image.into_rgba8();
    let (width, height) = rgba.dimensions();
    if width == 0 || height == 0 {
        return Err(format!("image has a zero dimension ({width}×{height})"));
    }
    Ok(Decoded { width, height, rgba8: rgba.into_raw() })
}

/// Reads and decodes an image file.
pub fn decode_file(path: &Path) -> Result<Decoded, String> {
    let bytes = crate::uri::read_bounded(path).map_err(|e| format!("{}: {e}", path.display()))?;
    decode(&bytes).map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fallback_is_a_valid_checker() {
        let t = fallback_texture(ColorSpace::Srgb);
        assert!(Texture::new(t.width, t.height, t.rgba8.clone(), t.color_space).is_ok());
        assert_eq!(t.texel(0, 0), [255, 0, 255, 255]);
        assert_eq!(t.texel(1, 0), [0, 0, 0, 255]);
    }

    #[test]
    fn garbage_and_truncated_images_are_errors() {
        assert!(decode(b"not an image at all").is_err());
        // A PNG signature and nothing else.
        assert!(decode(&[0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a]).is_err());
    }
}
