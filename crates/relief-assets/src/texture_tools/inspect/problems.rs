//! What is wrong with an inspected texture, one sentence each, saying what to do about it.

use super::classify::UNIT_TOLERANCE;
use super::{Convention, Encoding, Inspection, TextureKind};

/// The problems of `r`, whose blue channel's smallest value is `blue_min` (a two-channel map's
/// constant blue).
pub(super) fn problems(r: &Inspection, blue_min: u8) -> Vec<String> {
    let mut out = Vec::new();
    let is_normal_map = matches!(r.kind, TextureKind::TangentSpaceNormalMap | TextureKind::ObjectSpaceNormalMap);
    if r.encoding == Some(Encoding::Srgb) {
        out.push(format!(
            "saved sRGB-encoded: vector lengths are {:.3} as stored but {:.3} after an sRGB decode; normal maps are \
             data: decode it to linear and save it again",
            r.lengths_linear.mean, r.lengths_srgb.mean
        ));
    }
    if is_normal_map && r.tags.says_srgb() {
        out.push(
            "the file is tagged sRGB (PNG sRGB, gAMA or ICC chunk): loaders that honour the tag decode it as colour; \
             save it without colour-space chunks"
                .into(),
        );
    }
    if r.normalised == Some(false) {
        let l = if r.encoding == Some(Encoding::Srgb) { r.lengths_srgb } else { r.lengths_linear };
        out.push(format!(
            "not normalised: mean vector length {:.3}, {:.1}% of texels more than {UNIT_TOLERANCE} from unit length; \
             renormalise it",
            l.mean,
            l.off_share * 100.0
        ));
    }
    if r.two_channel {
        out.push(format!(
            "two-channel (blue is constant at {blue_min}): z must be rebuilt as sqrt(1 − x² − y²); a three-channel \
             decode reads the constant blue as z"
        ));
    }
    if r.convention == Some(Convention::DirectX) {
        out.push(
            "DirectX convention (green points down the image): Relief and glTF expect OpenGL; run `relief texture \
             flip-green`, or mark the material's map green-down"
                .into(),
        );
    }
    out
}
