//! How a texel's bytes become a vector: as stored (`c / 255 · 2 − 1`) or sRGB-decoded first.

use relief_core::colour::srgb_to_linear;

/// How the texels are encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// Stored as data, `v = c / 255 · 2 − 1` (correct for a normal map).
    Linear,
    /// Stored sRGB-encoded: the vectors come out right only after an sRGB decode.
    Srgb,
}

impl Encoding {
    /// The name `--json` uses.
    pub fn name(self) -> &'static str {
        match self {
            Self::Linear => "linear",
            Self::Srgb => "srgb",
        }
    }
}

/// The two decodes of a byte: as stored, and sRGB-decoded first.
pub(super) struct Decode {
    pub linear: [f32; 256],
    pub srgb: [f32; 256],
}

impl Decode {
    pub fn new() -> Self {
        let mut linear = [0.0; 256];
        let mut srgb = [0.0; 256];
        for c in 0..256 {
            let v = c as f32 / 255.0;
            linear[c] = v * 2.0 - 1.0;
            srgb[c] = srgb_to_linear(v) * 2.0 - 1.0;
        }
        Self { linear, srgb }
    }

    pub fn table(&self, encoding: Encoding) -> &[f32; 256] {
        match encoding {
            Encoding::Linear => &self.linear,
            Encoding::Srgb => &self.srgb,
        }
    }
}

/// The decoded vector of texel (x, y): three channels, or x and y with z rebuilt.
pub(super) fn vector(rgba8: &[u8], width: u32, x: u32, y: u32, table: &[f32; 256], two_channel: bool) -> [f32; 3] {
    let i = (y as usize * width as usize + x as usize) * 4;
    let (vx, vy) = (table[rgba8[i] as usize], table[rgba8[i + 1] as usize]);
    let vz = if two_channel { (1.0 - vx * vx - vy * vy).max(0.0).sqrt() } else { table[rgba8[i + 2] as usize] };
    [vx, vy, vz]
}
