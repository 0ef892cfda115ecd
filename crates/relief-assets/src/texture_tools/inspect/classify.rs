//! The classifier: what kind of texture the texels say this is (tangent- or object-space normal
//! map, greyscale data, anything else), how its vectors are stored, whether they are unit length,
//! and whether it is a two-channel map. The convention is not decided here (see `convention`).

use super::decode::{Decode, Encoding};

/// Texels whose channels differ by at most this (of 255) are grey.
const GREY_TOLERANCE: u8 = 8;
/// The share of grey texels above which an image is greyscale (a height, bump or mask map).
const GREYSCALE_SHARE: f64 = 0.98;
/// The share of texels pointing out of the surface (z strictly the largest component) a
/// tangent-space normal map needs.
const BLUE_DOMINANT_SHARE: f64 = 0.95;
/// A vector is "unit" when its length is within this of 1.
pub(super) const UNIT_TOLERANCE: f32 = 0.1;
/// The share of unit vectors an object-space normal map (vectors in every direction) needs.
const UNIT_SHARE: f64 = 0.9;
/// The mean |length − 1| a tangent-space map's vectors stay within, however badly normalised (a
/// bright grey map with its green flipped is blue-dominant too, with lengths off by 0.3 or more).
const PLAUSIBLE_LENGTH_ERROR: f64 = 0.25;
/// Normalised: mean |length − 1| at most this (8-bit quantisation gives at most √3/255 ≈ 0.007 a
/// texel; JPEG noise adds a little) and at most [`OFF_SHARE`] of texels off by more than
/// [`UNIT_TOLERANCE`].
const NORMALISED_MEAN_ERROR: f64 = 0.03;
/// See [`NORMALISED_MEAN_ERROR`].
const OFF_SHARE: f64 = 0.02;
/// sRGB-encoded: the mean |length − 1| as stored is at least this, and an sRGB decode at least
/// halves it (a flat vector stored sRGB-encoded, (188, 188, 255), has length 1.20 as stored).
const SRGB_MIN_ERROR: f64 = 0.04;
/// Blue varies by at most this (of 255) in a two-channel map, whose blue is empty or constant.
const CONSTANT_BLUE_RANGE: u8 = 2;
/// Red or green must vary by more than this (of 255) for a constant-blue image to be a two-channel
/// map, so that a flat map (one colour everywhere) is not one.
const XY_MIN_RANGE: u8 = 8;
/// Blue at least this everywhere is saturated: the z of a three-channel map of gentle relief (or of
/// a flat one), near 1, rather than a two-channel map's empty blue.
const SATURATED_BLUE: u8 = 250;
/// The range red and green stay in on a flat normal map, (128, 128, 255) give or take 8 levels of
/// noise, which is no grey image however grey its texels look.
const FLAT_XY: std::ops::RangeInclusive<u8> = 120..=136;
/// The share of texels whose (x, y) must lie inside the unit disk (within [`UNIT_TOLERANCE`]) for a
/// constant-blue image to be a two-channel normal map.
const TWO_CHANNEL_INSIDE_SHARE: f64 = 0.99;
/// A two-channel map's mean x and mean y are each within this of 0: its vectors lean every way
/// about the flat normal. Stored sRGB-encoded, (0, 0) sits at 188, a mean of 0.47 as stored.
const TWO_CHANNEL_MAX_MEAN: f64 = 0.25;

/// What kind of texture the texels say this is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TextureKind {
    /// Blue-dominant vectors: z out of the surface (or a two-channel map whose x and y lie inside
    /// the unit disk).
    TangentSpaceNormalMap,
    /// Unit vectors pointing every way: an object- or world-space normal map.
    ObjectSpaceNormalMap,
    /// Grey texels: a height, bump, roughness, occlusion or mask map.
    Greyscale,
    /// Anything else: colour, or data that is no normal map.
    Other,
}

impl TextureKind {
    /// The name `--json` uses.
    pub fn name(self) -> &'static str {
        match self {
            Self::TangentSpaceNormalMap => "tangent-space-normal-map",
            Self::ObjectSpaceNormalMap => "object-space-normal-map",
            Self::Greyscale => "greyscale",
            Self::Other => "other",
        }
    }
}

/// Vector length statistics under one decode.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Lengths {
    /// Mean length.
    pub mean: f64,
    /// Mean |length − 1|.
    pub mean_error: f64,
    /// Share of texels whose length is more than 0.1 from 1.
    pub off_share: f64,
    /// Share of texels pointing out of the surface: z larger than |x| and |y|.
    pub blue_dominant_share: f64,
}

/// The length statistics of tightly packed RGBA8 texels under the decode `table`.
fn lengths(rgba8: &[u8], table: &[f32; 256]) -> Lengths {
    let (mut sum, mut sum_error, mut off, mut dominant, mut n) = (0.0f64, 0.0f64, 0u64, 0u64, 0u64);
    for t in rgba8.chunks_exact(4) {
        let (x, y, z) = (table[t[0] as usize], table[t[1] as usize], table[t[2] as usize]);
        let length = (x * x + y * y + z * z).sqrt();
        sum += f64::from(length);
        sum_error += f64::from((length - 1.0).abs());
        off += u64::from((length - 1.0).abs() > UNIT_TOLERANCE);
        dominant += u64::from(z > x.abs() && z > y.abs());
        n += 1;
    }
    let n = n.max(1) as f64;
    Lengths {
        mean: sum / n,
        mean_error: sum_error / n,
        off_share: off as f64 / n,
        blue_dominant_share: dominant as f64 / n,
    }
}

/// What the classifier found, before the convention is judged.
#[derive(Clone, Copy, Debug)]
pub(super) struct Classification {
    pub kind: TextureKind,
    pub grey_share: f64,
    pub two_channel: bool,
    /// For normal maps; `None` for other kinds.
    pub encoding: Option<Encoding>,
    pub lengths_linear: Lengths,
    pub lengths_srgb: Lengths,
    /// For three-channel normal maps.
    pub normalised: Option<bool>,
    /// The blue channel's smallest value (a two-channel map's constant blue), for the report.
    pub blue_min: u8,
}

/// Classifies tightly packed RGBA8 texels (see [`super::inspect_rgba8`]).
pub(super) fn classify(rgba8: &[u8]) -> Classification {
    let texels = rgba8.chunks_exact(4);
    let count = texels.len().max(1) as f64;
    let grey =
        texels.clone().filter(|t| t[0].abs_diff(t[1]) <= GREY_TOLERANCE && t[1].abs_diff(t[2]) <= GREY_TOLERANCE);
    let grey_share = grey.count() as f64 / count;
    let (mut min, mut max) = ([255u8; 3], [0u8; 3]);
    for t in texels {
        for c in 0..3 {
            min[c] = min[c].min(t[c]);
            max[c] = max[c].max(t[c]);
        }
    }
    let decode = Decode::new();
    let lengths_linear = lengths(rgba8, &decode.linear);
    let lengths_srgb = lengths(rgba8, &decode.srgb);
    let mut out = Classification {
        kind: TextureKind::Other,
        grey_share,
        two_channel: false,
        encoding: None,
        lengths_linear,
        lengths_srgb,
        normalised: None,
        blue_min: min[2],
    };

    let unit_as_stored = || [lengths_linear, lengths_srgb].iter().any(|l| l.off_share <= OFF_SHARE);
    if let Some(encoding) = two_channel_of(rgba8, min, max, &decode, unit_as_stored) {
        out.kind = TextureKind::TangentSpaceNormalMap;
        out.two_channel = true;
        out.encoding = Some(encoding);
    } else if grey_share >= GREYSCALE_SHARE && !is_flat_normal(min, max) {
        out.kind = TextureKind::Greyscale;
    } else {
        let srgb_encoded = lengths_linear.mean_error >= SRGB_MIN_ERROR
            && lengths_srgb.mean_error * 2.0 <= lengths_linear.mean_error
            && lengths_srgb.off_share < lengths_linear.off_share;
        let encoding = if srgb_encoded { Encoding::Srgb } else { Encoding::Linear };
        let l = if srgb_encoded { lengths_srgb } else { lengths_linear };
        if l.blue_dominant_share >= BLUE_DOMINANT_SHARE && l.mean_error <= PLAUSIBLE_LENGTH_ERROR {
            out.kind = TextureKind::TangentSpaceNormalMap;
        } else if 1.0 - l.off_share >= UNIT_SHARE {
            out.kind = TextureKind::ObjectSpaceNormalMap;
        }
        if out.kind != TextureKind::Other {
            out.encoding = Some(encoding);
            out.normalised = Some(l.mean_error <= NORMALISED_MEAN_ERROR && l.off_share <= OFF_SHARE);
        }
    }
    out
}

/// The encoding under which texels whose channels span `min..=max` are a two-channel normal map:
/// blue constant (within [`CONSTANT_BLUE_RANGE`]) while red or green varies (by more than
/// [`XY_MIN_RANGE`], so a flat map is not one), x and y inside the unit disk and centred. A three-channel map of gentle relief has
/// blue saturated near 255 and unit vectors as stored (`unit_as_stored`, asked only then); any other
/// constant blue (empty, 0, or ½) is not a z a surface's normal could have everywhere.
fn two_channel_of(
    rgba8: &[u8],
    min: [u8; 3],
    max: [u8; 3],
    decode: &Decode,
    unit_as_stored: impl FnOnce() -> bool,
) -> Option<Encoding> {
    let blue_constant = max[2] - min[2] <= CONSTANT_BLUE_RANGE;
    let xy_vary = max[0] - min[0] > XY_MIN_RANGE || max[1] - min[1] > XY_MIN_RANGE;
    if !blue_constant || !xy_vary || (min[2] >= SATURATED_BLUE && unit_as_stored()) {
        return None;
    }
    two_channel_encoding(rgba8, decode)
}

/// Whether tightly packed RGBA8 texels are a two-channel normal map, by the test
/// [`super::inspect_rgba8`]'s `two_channel` makes, without the rest of the inspection: one pass for the
/// channels' ranges that stops as soon as blue varies (a three-channel map's blue varies within
/// its first rows), and the vector-length and centring passes only for a map whose blue is
/// constant. The importer runs it on every tangent-space normal map
/// ([`crate::ImportOptions::detect_two_channel`]).
pub fn is_two_channel_rgba8(rgba8: &[u8]) -> bool {
    let (mut min, mut max) = ([255u8; 3], [0u8; 3]);
    for t in rgba8.chunks_exact(4) {
        for c in 0..3 {
            min[c] = min[c].min(t[c]);
            max[c] = max[c].max(t[c]);
        }
        if max[2] - min[2] > CONSTANT_BLUE_RANGE {
            return false;
        }
    }
    let decode = Decode::new();
    let unit_as_stored =
        || [&decode.linear, &decode.srgb].iter().any(|table| lengths(rgba8, table).off_share <= OFF_SHARE);
    two_channel_of(rgba8, min, max, &decode, unit_as_stored).is_some()
}

/// (128, 128, 255) everywhere, give or take: a flat normal map, not a grey image.
fn is_flat_normal(min: [u8; 3], max: [u8; 3]) -> bool {
    let flat = |c: usize| FLAT_XY.contains(&min[c]) && max[c] <= *FLAT_XY.end();
    min[2] >= SATURATED_BLUE && flat(0) && flat(1)
}

/// The encoding under which a constant-blue image's x and y are a two-channel normal map's: inside
/// the unit disk (nearly) everywhere and centred near 0. A two-channel map saved sRGB-encoded sits
/// off centre as stored ((0, 0) is stored as 188) and centred after the decode.
fn two_channel_encoding(rgba8: &[u8], decode: &Decode) -> Option<Encoding> {
    [Encoding::Linear, Encoding::Srgb].into_iter().find(|&encoding| {
        let table = decode.table(encoding);
        let (mut inside, mut sum_x, mut sum_y, mut n) = (0u64, 0.0f64, 0.0f64, 0u64);
        for t in rgba8.chunks_exact(4) {
            let (x, y) = (table[t[0] as usize], table[t[1] as usize]);
            inside += u64::from(x * x + y * y <= 1.0 + UNIT_TOLERANCE);
            sum_x += f64::from(x);
            sum_y += f64::from(y);
            n += 1;
        }
        let n = n.max(1) as f64;
        inside as f64 / n >= TWO_CHANNEL_INSIDE_SHARE
            && (sum_x / n).abs() < TWO_CHANNEL_MAX_MEAN
            && (sum_y / n).abs() < TWO_CHANNEL_MAX_MEAN
    })
}

#[cfg(test)]
mod tests {
    use relief_core::heightmap::{
        NormalConvention, NormalMapOptions, encode_normal_rgba8, height_to_normals_with, normal_map_rgba8_with,
    };

    use super::super::test_maps::{SIZE, bumps, inspect, map, srgb_encoded};
    use super::super::{Convention, Encoding};
    use super::*;

    #[test]
    fn a_map_made_from_heights_is_a_linear_normalised_opengl_tangent_map() {
        let r = inspect(&map(&bumps(), NormalConvention::OpenGl));
        assert_eq!(r.kind, TextureKind::TangentSpaceNormalMap);
        assert_eq!((r.encoding, r.normalised, r.two_channel), (Some(Encoding::Linear), Some(true), false));
        assert_eq!(r.convention, Some(Convention::OpenGl), "{:?}", r.curl);
        let curl = r.curl.unwrap_or_else(|| panic!("no curl"));
        assert!(curl.green_down > 10.0 * curl.green_up, "{curl:?}");
        assert!(r.problems.is_empty(), "{:?}", r.problems);
    }

    #[test]
    fn srgb_encoded_maps_are_found_and_still_judged_after_the_decode() {
        let r = inspect(&srgb_encoded(&map(&bumps(), NormalConvention::OpenGl)));
        assert_eq!(r.kind, TextureKind::TangentSpaceNormalMap);
        assert_eq!(r.encoding, Some(Encoding::Srgb));
        assert!(r.lengths_linear.mean > 1.1 && (r.lengths_srgb.mean - 1.0).abs() < 0.01, "{r:?}");
        assert_eq!(r.convention, Some(Convention::OpenGl));
        assert!(r.problems.iter().any(|p| p.contains("sRGB-encoded")), "{:?}", r.problems);
    }

    #[test]
    fn short_vectors_are_not_normalised() {
        let options = NormalMapOptions { strength: 0.5, ..NormalMapOptions::default() };
        let short: Vec<u8> = height_to_normals_with(&bumps(), &options)
            .into_iter()
            .flat_map(|n| encode_normal_rgba8(n * 0.85))
            .collect();
        let r = inspect(&short);
        assert_eq!((r.kind, r.normalised), (TextureKind::TangentSpaceNormalMap, Some(false)));
        assert!((r.lengths_linear.mean - 0.85).abs() < 0.01, "{:?}", r.lengths_linear);
        assert!(r.problems.iter().any(|p| p.contains("not normalised")));
    }

    #[test]
    fn two_channel_maps_are_found_with_their_convention() {
        let mut rg = map(&bumps(), NormalConvention::OpenGl);
        for t in rg.chunks_exact_mut(4) {
            t[2] = 0;
        }
        let r = inspect(&rg);
        assert_eq!((r.kind, r.two_channel), (TextureKind::TangentSpaceNormalMap, true));
        assert_eq!(r.convention, Some(Convention::OpenGl), "{:?}", r.curl);
        assert!(r.problems.iter().any(|p| p.contains("two-channel")));
        // A gentle three-channel map saturates blue at 255 everywhere, and is not two-channel.
        let gentle = NormalMapOptions { strength: 0.05, ..NormalMapOptions::default() };
        let r = inspect(&normal_map_rgba8_with(&bumps(), &gentle));
        assert!(!r.two_channel, "{r:?}");
    }

    #[test]
    fn grey_colour_and_object_space_images_are_told_apart() {
        let grey: Vec<u8> =
            (0..SIZE * SIZE).flat_map(|i| [(i % 200) as u8, (i % 200) as u8, (i % 200) as u8, 255]).collect();
        assert_eq!(inspect(&grey).kind, TextureKind::Greyscale);
        let colour: Vec<u8> = (0..SIZE * SIZE).flat_map(|i| [250, (i % 100) as u8 + 50, 250, 255]).collect();
        assert_eq!(inspect(&colour).kind, TextureKind::Other);
        // Unit vectors all round the sphere.
        let object: Vec<u8> = (0..SIZE * SIZE)
            .flat_map(|i| {
                let (a, b) = (i as f32 * 0.37, i as f32 * 0.011);
                encode_normal_rgba8(glam::Vec3::new(a.cos() * b.sin(), a.sin() * b.sin(), b.cos()))
            })
            .collect();
        let r = inspect(&object);
        assert_eq!(r.kind, TextureKind::ObjectSpaceNormalMap, "{r:?}");
        assert_eq!(r.convention, None);
    }
}
