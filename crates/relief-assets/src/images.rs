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

/// An image's bytes and the size its header declares, read before any texel is decoded, so that
/// an import can count the texels against its budget first (a 1 MB PNG can declare 16384² texels).
#[derive(Debug)]
pub struct Encoded<'b> {
    bytes: std::borrow::Cow<'b, [u8]>,
    pub width: u32,
    pub height: u32,
}

impl<'b> Encoded<'b> {
    /// Reads PNG, JPEG or WebP bytes' header (format sniffed from the content, not trusted from a
    /// name or MIME type); a zero or larger-than-any-GPU size is refused here.
    pub fn new(bytes: impl Into<std::borrow::Cow<'b, [u8]>>) -> Result<Self, String> {
        let bytes = bytes.into();
        let reader = image::ImageReader::new(Cursor::new(&bytes[..]))
            .with_guessed_format()
            .map_err(|e| format!("cannot read: {e}"))?;
        if reader.format().is_none() {
            return Err("not a PNG, JPEG or WebP image".into());
        }
        let (width, height) = reader.into_dimensions().map_err(|e| e.to_string())?;
        if width == 0 || height == 0 {
            return Err(format!("image has a zero dimension ({width}×{height})"));
        }
        if width > MAX_DIMENSION || height > MAX_DIMENSION {
            return Err(format!("{width}×{height} is larger than {MAX_DIMENSION} on a side"));
        }
        Ok(Self { bytes, width, height })
    }

    /// Width × height as declared.
    pub fn texels(&self) -> u64 {
        u64::from(self.width) * u64::from(self.height)
    }

    /// Decodes to RGBA8, refusing anything larger than the header declared (the decoder's own
    /// limits are set to it), so what was counted is what is allocated.
    pub fn decode(&self) -> Result<Decoded, String> {
        let rgba = self.decode_image()?.into_rgba8();
        let (width, height) = rgba.dimensions();
        Ok(Decoded { width, height, rgba8: rgba.into_raw() })
    }

    /// Decodes at the file's own depth and channels (16-bit heights stay 16-bit), under the same
    /// limits as [`Encoded::decode`].
    pub fn decode_image(&self) -> Result<image::DynamicImage, String> {
        let mut reader = image::ImageReader::new(Cursor::new(&self.bytes[..]))
            .with_guessed_format()
            .map_err(|e| format!("cannot read: {e}"))?;
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(self.width);
        limits.max_image_height = Some(self.height);
        limits.max_alloc = Some(MAX_ALLOC);
        reader.limits(limits);
        let image = reader.decode().map_err(|e| e.to_string())?;
        let (width, height) = (image.width(), image.height());
        if (width, height) != (self.width, self.height) {
            return Err(format!("decoded {width}×{height}, but the header says {}×{}", self.width, self.height));
        }
        Ok(image)
    }

    /// The bytes as read, for callers that look at the container itself (PNG colour-space chunks).
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }
}

/// Reads an image file (under the bounded read policy) and its header, without decoding it.
pub fn read_header(path: &Path) -> Result<Encoded<'static>, String> {
    let bytes = crate::uri::read_bounded(path).map_err(|e| format!("{}: {e}", path.display()))?;
    Encoded::new(bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// Reads and decodes an image file.
pub fn decode_file(path: &Path) -> Result<Decoded, String> {
    read_header(path)?.decode().map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use relief_core::test_support::png_header_only as png_header;

    #[test]
    fn fallback_is_a_valid_checker() {
        let t = fallback_texture(ColorSpace::Srgb);
        assert!(Texture::new(t.width, t.height, t.rgba8.clone(), t.color_space).is_ok());
        assert_eq!(t.texel(0, 0), [255, 0, 255, 255]);
        assert_eq!(t.texel(1, 0), [0, 0, 0, 255]);
    }

    #[test]
    fn headers_are_read_without_decoding_and_bound_the_decode() {
        let header = Encoded::new(png_header(16384, 12288)).expect("a readable header");
        assert_eq!((header.width, header.height, header.texels()), (16384, 12288, 201_326_592));
        assert!(header.decode().is_err(), "no texel data follows");
        let e = Encoded::new(png_header(16385, 1)).expect_err("wider than any GPU");
        assert!(e.contains("16385×1"), "{e}");
        assert!(Encoded::new(png_header(0, 4)).is_err());
    }

    #[test]
    fn garbage_and_truncated_images_are_errors() {
        assert!(Encoded::new(&b"not an image at all"[..]).is_err());
        // A PNG signature and nothing else.
        assert!(Encoded::new(&[0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a][..]).is_err());
    }
}
