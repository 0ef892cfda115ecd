//! What a texture is and what is wrong with it, decided from its texels alone (plus, for PNG, the
//! colour-space chunks it carries): a tangent-space normal map or not, which way its green channel
//! points, whether it was saved sRGB-encoded, whether its vectors are unit length, whether it is a
//! two-channel map. These are the mistakes users fight in every engine's tracker; none is
//! guessed: a convention the map cannot decide is reported as undetermined.
//!
//! The convention comes from integrability. A tangent-space normal n ∝ (−∂h/∂x, +∂h/∂row, 1)
//! (OpenGL: green up the image; DirectX negates the middle term) is the normal of some height
//! field h, so its slopes p = −nx/nz and q = ±ny/nz form a gradient, and the mixed partials agree:
//! ∂p/∂row = ∂q/∂x. Under the wrong sign of q they disagree wherever h has any mixed curvature. So
//! the curl energy Σ(∂p/∂row − ∂q/∂x)² is computed for both signs, and the sign whose energy is
//! clearly the smaller wins; maps whose heights have no mixed curvature (flat, or ridges along one
//! axis only) leave the two equal, and are undetermined.
//!
//! One module each: `png` reads a PNG's colour-space chunks, `decode` turns bytes into vectors,
//! `classify` decides the kind, encoding, length and channels, `convention` the green sign (curl
//! energies and the tile vote), `problems` says what is wrong, `report` writes the text and JSON
//! reports, and `warnings` the lines `relief render` prints for a model's normal maps. This module
//! runs them in that order, on texels ([`inspect_rgba8`]) or on a file ([`inspect_file`]).

mod classify;
mod convention;
mod decode;
mod png;
mod problems;
mod report;
#[cfg(test)]
mod test_maps;
mod warnings;

pub use classify::{Lengths, TextureKind, is_two_channel_rgba8};
pub use convention::{Convention, Curl, TileVote};
pub use decode::Encoding;
pub use png::ColourTags;
pub use warnings::normal_map_warnings;

/// Everything [`inspect_rgba8`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct Inspection {
    /// Texels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// What the texels say this is.
    pub kind: TextureKind,
    /// Share of grey texels.
    pub grey_share: f64,
    /// Blue constant (empty): x and y only, z to be rebuilt as sqrt(1 − x² − y²).
    pub two_channel: bool,
    /// How the vectors are stored (for normal maps; `None` for other kinds).
    pub encoding: Option<Encoding>,
    /// Lengths as stored, `c / 255 · 2 − 1`.
    pub lengths_linear: Lengths,
    /// Lengths after an sRGB decode of each channel first.
    pub lengths_srgb: Lengths,
    /// Unit length under the encoding found (for three-channel normal maps).
    pub normalised: Option<bool>,
    /// Green up or down (for tangent-space maps).
    pub convention: Option<Convention>,
    /// The whole map's curl energies (information: the convention is decided by `tiles`).
    pub curl: Option<Curl>,
    /// How the map's tiles voted on the convention (for tangent-space maps).
    pub tiles: Option<TileVote>,
    /// The file's colour-space tags.
    pub tags: ColourTags,
    /// What is wrong, one sentence each, saying what to do.
    pub problems: Vec<String>,
}

/// Inspects tightly packed RGBA8 texels (row 0 at the top) with the file's `tags`.
pub fn inspect_rgba8(width: u32, height: u32, rgba8: &[u8], tags: ColourTags) -> Inspection {
    let class = classify::classify(rgba8);
    let mut report = Inspection {
        width,
        height,
        kind: class.kind,
        grey_share: class.grey_share,
        two_channel: class.two_channel,
        encoding: class.encoding,
        lengths_linear: class.lengths_linear,
        lengths_srgb: class.lengths_srgb,
        normalised: class.normalised,
        convention: None,
        curl: None,
        tiles: None,
        tags,
        problems: Vec::new(),
    };
    if report.kind == TextureKind::TangentSpaceNormalMap
        && let Some(encoding) = report.encoding
    {
        let (convention, curl, vote) = convention::convention_of(rgba8, width, height, encoding, report.two_channel);
        report.convention = Some(convention);
        report.curl = Some(curl);
        report.tiles = Some(vote);
    }
    report.problems = problems::problems(&report, class.blue_min);
    report
}

/// Inspects an image file (bounded read, texel budget) with its PNG tags.
pub fn inspect_file(
    path: &std::path::Path,
    budget: &crate::ImportBudget,
) -> Result<Inspection, super::TextureToolError> {
    let source = super::SourceImage::read(path, budget)?;
    let (width, height) = source.size();
    let tags = ColourTags::of_png(source.bytes());
    let rgba8 = source.decode_rgba8()?;
    Ok(inspect_rgba8(width, height, &rgba8, tags))
}
