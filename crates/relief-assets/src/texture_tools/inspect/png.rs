//! The colour-space chunks of a PNG (`sRGB`, `gAMA`, `iCCP`): the one thing about a texture its
//! texels cannot say. Only the chunks before the first `IDAT` are read, and nothing is decoded.

/// The eight bytes every PNG starts with.
const SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
/// A `gAMA` within this of 1/2.2 says sRGB (PNG stores it rounded, as 0.45455).
const SRGB_GAMMA_TOLERANCE: f64 = 0.01;

/// Colour-space tags a PNG carries (JPEG and WebP carry none that are read here).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct ColourTags {
    /// An `sRGB` chunk.
    pub srgb_chunk: bool,
    /// A `gAMA` chunk's gamma (0.45455 is sRGB's approximation).
    pub gamma: Option<f64>,
    /// An `iCCP` chunk's profile name.
    pub icc_profile: Option<String>,
}

impl ColourTags {
    /// Reads the colour-space chunks before the first `IDAT` of a PNG; anything that is not a PNG,
    /// or a truncated one, gives no tags.
    pub fn of_png(bytes: &[u8]) -> Self {
        let mut tags = Self::default();
        let Some(mut rest) = bytes.strip_prefix(&SIGNATURE[..]) else {
            return tags;
        };
        while rest.len() >= 12 {
            let length = u32::from_be_bytes([rest[0], rest[1], rest[2], rest[3]]) as usize;
            let kind = &rest[4..8];
            let Some(data) = rest.get(8..8 + length) else { break };
            match kind {
                b"IDAT" | b"IEND" => break,
                b"sRGB" => tags.srgb_chunk = true,
                b"gAMA" if data.len() == 4 => {
                    tags.gamma = Some(f64::from(u32::from_be_bytes([data[0], data[1], data[2], data[3]])) / 100_000.0);
                }
                b"iCCP" => {
                    let name = data.split(|&b| b == 0).next().unwrap_or_default();
                    tags.icc_profile = Some(String::from_utf8_lossy(name).into_owned());
                }
                _ => {}
            }
            rest = rest.get(12 + length..).unwrap_or_default();
        }
        tags
    }

    /// True when the file says its texels are sRGB colour: an `sRGB` chunk, a `gAMA` near 1/2.2,
    /// or an ICC profile named sRGB.
    pub fn says_srgb(&self) -> bool {
        self.srgb_chunk
            || self.gamma.is_some_and(|g| (g - 1.0 / 2.2).abs() < SRGB_GAMMA_TOLERANCE)
            || self.icc_profile.as_deref().is_some_and(|name| name.to_ascii_lowercase().contains("srgb"))
    }
}

#[cfg(test)]
mod tests {
    use super::super::inspect_rgba8;
    use super::super::test_maps::{SIZE, bumps, map};
    use super::*;
    use relief_core::heightmap::NormalConvention;

    #[test]
    fn png_colour_chunks_are_read() {
        let chunk = |kind: &[u8], data: &[u8]| {
            let mut c = (data.len() as u32).to_be_bytes().to_vec();
            c.extend(kind);
            c.extend(data);
            c.extend([0; 4]);
            c
        };
        let mut png = vec![0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
        png.extend(chunk(b"IHDR", &[0; 13]));
        png.extend(chunk(b"gAMA", &45455u32.to_be_bytes()));
        png.extend(chunk(b"iCCP", b"sRGB IEC61966-2.1\0\0zz"));
        png.extend(chunk(b"IDAT", &[1, 2, 3]));
        png.extend(chunk(b"sRGB", &[0]));
        let tags = ColourTags::of_png(&png);
        assert!(!tags.srgb_chunk, "chunks after IDAT are not colour tags");
        assert_eq!(tags.gamma, Some(0.45455));
        assert_eq!(tags.icc_profile.as_deref(), Some("sRGB IEC61966-2.1"));
        assert!(tags.says_srgb());
        assert_eq!(ColourTags::of_png(b"\xff\xd8 a JPEG"), ColourTags::default());
        assert_eq!(ColourTags::of_png(&png[..20]), ColourTags::default());
        let r = inspect_rgba8(SIZE, SIZE, &map(&bumps(), NormalConvention::OpenGl), tags);
        assert!(r.problems.iter().any(|p| p.contains("tagged sRGB")), "{:?}", r.problems);
    }
}
