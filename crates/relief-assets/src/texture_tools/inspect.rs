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

use relief_core::Material;
use relief_core::colour::srgb_to_linear;
use relief_core::texture::Texture;

/// Texels whose channels differ by at most this (of 255) are grey.
const GREY_TOLERANCE: u8 = 8;
/// The share of grey texels above which an image is greyscale (a height, bump or mask map).
const GREYSCALE_SHARE: f64 = 0.98;
/// The share of texels pointing out of the surface (z strictly the largest component) a
/// tangent-space normal map needs.
const BLUE_DOMINANT_SHARE: f64 = 0.95;
/// A vector is "unit" when its length is within this of 1.
const UNIT_TOLERANCE: f32 = 0.1;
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
/// Slopes steeper than this (a normal within 11° of the surface) are left out of the curl: their
/// quantisation error is magnified by 1/nz.
const MAX_SLOPE: f32 = 5.0;
/// The convention is decided only when one sign's curl energy is at least this many times the
/// other's. A map made from a height field by a difference stencil has near zero curl under its
/// own sign; under the other the energy is (1 + ρ)/(1 − ρ) times larger for a correlation ρ of
/// the two mixed partials, so 2 asks for ρ ≥ 1/3.
const CONVENTION_RATIO: f64 = 2.0;
/// Fewer texels than this with usable slopes leave the convention undetermined.
const MIN_CURL_TEXELS: u64 = 64;
/// A coarser scale is judged only when it leaves at least this many blocks, so that the ratio of
/// two noise energies cannot stray past `CONVENTION_RATIO` by chance.
const MIN_SCALED_TEXELS: u64 = 4096;

/// The vote's tiles are this many texels on a side on maps of 512 texels and more (see
/// [`tile_side`]).
const TILE_SIDE: u32 = 128;
/// The smallest tile side: below it a tile holds too few texels for its curl ratio to mean much.
const MIN_TILE_SIDE: u32 = 32;
/// A tile is judged at the block sizes that leave it at least this many blocks (32×32, so a 128
/// tile is judged at 1, 2 and 4): fewer, and two noise energies could differ by
/// `CONVENTION_RATIO` by chance in one of the many tiles.
const MIN_TILE_BLOCKS: u64 = 1024;
/// A tile votes only when its RMS slope is at least this: about four steps of an 8-bit channel
/// (2/255 each), above the quantisation and JPEG noise of a flat tile, whose curl ratio is
/// noise.
const MIN_TILE_RELIEF: f64 = 0.03;
/// A decisive tile's evidence is its clarity |ln(curl ratio)|, capped here (ln 100) so that a
/// few noise-free tiles cannot outvote many ordinary ones.
const MAX_TILE_EVIDENCE: f64 = 4.605;
/// The rule: a map is OpenGL (or DirectX) when the tiles reading that sign carry at least this
/// share of the decisive tiles' evidence; anything less is undetermined. Why 90 %: a map made in
/// one convention has every decisive tile on its side, give or take a tile whose curl is noise
/// (the corpus maps, their flipped and sRGB-encoded copies: not one of their 313 decisive tiles
/// each reads the other sign), so 90 % still forgives a stray tile in ten. A map assembled from
/// parts made in both conventions has tiles that clearly read each sign: DamagedHelmet's rivet
/// rings read OpenGL (curl ratios 9 to 23), its triangle decals and most of its panels DirectX,
/// and OpenGL carries 16 % of the evidence. No single answer lights that map right, so it is
/// undetermined; an 80 % rule would have called it DirectX.
const VOTE_SHARE: f64 = 0.9;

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

/// Which way a tangent-space map's green channel points, as its integrability says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Convention {
    /// Green up the image (OpenGL, glTF, Relief).
    OpenGl,
    /// Green down the image (DirectX).
    DirectX,
    /// The two signs' curl energies are too close to tell (never guessed).
    Undetermined,
}

impl Convention {
    /// The name `--json` uses.
    pub fn name(self) -> &'static str {
        match self {
            Self::OpenGl => "opengl",
            Self::DirectX => "directx",
            Self::Undetermined => "undetermined",
        }
    }
}

/// The curl energies under both green signs, per texel that had usable slopes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Curl {
    /// Mean (∂p/∂row − ∂q/∂x)² with green up (OpenGL).
    pub green_up: f64,
    /// Mean with green down (DirectX).
    pub green_down: f64,
    /// Texels (of `scale` × `scale` blocks) that entered the sums.
    pub texels: u64,
    /// The block size the slopes were averaged over first.
    pub scale: u32,
}

/// Vector length statistics under one decode.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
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

/// Colour-space tags a PNG carries (JPEG and WebP carry none that are read here).
#[derive(Clone, Debug, Default, PartialEq)]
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
        let Some(mut rest) = bytes.strip_prefix(&[0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a][..]) else {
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
            || self.gamma.is_some_and(|g| (g - 1.0 / 2.2).abs() < 0.01)
            || self.icc_profile.as_deref().is_some_and(|name| name.to_ascii_lowercase().contains("srgb"))
    }
}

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

/// The two decodes of a byte: as stored, and sRGB-decoded first.
struct Decode {
    linear: [f32; 256],
    srgb: [f32; 256],
}

impl Decode {
    fn new() -> Self {
        let mut linear = [0.0; 256];
        let mut srgb = [0.0; 256];
        for c in 0..256 {
            let v = c as f32 / 255.0;
            linear[c] = v * 2.0 - 1.0;
            srgb[c] = srgb_to_linear(v) * 2.0 - 1.0;
        }
        Self { linear, srgb }
    }

    fn table(&self, encoding: Encoding) -> &[f32; 256] {
        match encoding {
            Encoding::Linear => &self.linear,
            Encoding::Srgb => &self.srgb,
        }
    }
}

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

/// The decoded vector of texel (x, y): three channels, or x and y with z rebuilt.
fn vector(rgba8: &[u8], width: u32, x: u32, y: u32, table: &[f32; 256], two_channel: bool) -> [f32; 3] {
    let i = (y as usize * width as usize + x as usize) * 4;
    let (vx, vy) = (table[rgba8[i] as usize], table[rgba8[i + 1] as usize]);
    let vz = if two_channel { (1.0 - vx * vx - vy * vy).max(0.0).sqrt() } else { table[rgba8[i + 2] as usize] };
    [vx, vy, vz]
}

/// The slopes (p = −nx/nz = ∂h/∂x, q = ny/nz = ∂h/∂row under green up) of a texel, or `None` where
/// the normal is too steep for its slopes to be trusted.
fn slopes(v: [f32; 3]) -> Option<(f32, f32)> {
    if v[2] <= 0.0 {
        return None;
    }
    let (p, q) = (-v[0] / v[2], v[1] / v[2]);
    (p.abs() <= MAX_SLOPE && q.abs() <= MAX_SLOPE).then_some((p, q))
}

/// A rectangle of texels: its top-left corner and size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    /// First column.
    pub x: u32,
    /// First row.
    pub y: u32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

/// The mean curl energies under both green signs over the interior texels (no wrap assumed), with
/// the slopes first averaged over `scale` × `scale` blocks. Averaging is a convolution, which
/// commutes with differentiation, so a gradient field stays curl-free at every scale while texel
/// noise (JPEG blocks, chroma subsampling, quantisation) averages away.
pub fn curl_energies_at(
    rgba8: &[u8],
    width: u32,
    height: u32,
    encoding: Encoding,
    two_channel: bool,
    scale: u32,
) -> Curl {
    curl_energies_in(rgba8, width, Rect { x: 0, y: 0, width, height }, encoding, two_channel, scale)
}

/// [`curl_energies_at`] over the texels of `rect` only, of an image `width` texels wide.
pub fn curl_energies_in(
    rgba8: &[u8],
    width: u32,
    rect: Rect,
    encoding: Encoding,
    two_channel: bool,
    scale: u32,
) -> Curl {
    let decode = Decode::new();
    let table = decode.table(encoding);
    let scale = scale.max(1);
    let (cw, ch) = ((rect.width / scale) as usize, (rect.height / scale) as usize);
    let (mut up, mut down, mut n) = (0.0f64, 0.0f64, 0u64);
    let inside = rect.x.saturating_add(rect.width) <= width
        && rgba8.len() >= width as usize * (rect.y as usize + rect.height as usize) * 4;
    if cw >= 3 && ch >= 3 && inside {
        // Block means of (p, q); a block with any unusable texel is left out.
        let mut blocks: Vec<Option<(f32, f32)>> = vec![Some((0.0, 0.0)); cw * ch];
        for y in 0..ch * scale as usize {
            for x in 0..cw * scale as usize {
                let b = (y / scale as usize) * cw + x / scale as usize;
                let (tx, ty) = (rect.x + x as u32, rect.y + y as u32);
                let s = slopes(vector(rgba8, width, tx, ty, table, two_channel));
                blocks[b] = match (blocks[b], s) {
                    (Some((p0, q0)), Some((p, q))) => Some((p0 + p, q0 + q)),
                    _ => None,
                };
            }
        }
        let area = (scale * scale) as f32;
        let at = |x: usize, y: usize| blocks[y * cw + x].map(|(p, q)| (p / area, q / area));
        for y in 1..ch - 1 {
            for x in 1..cw - 1 {
                let (Some((p_above, _)), Some((p_below, _)), Some((_, q_left)), Some((_, q_right))) =
                    (at(x, y - 1), at(x, y + 1), at(x - 1, y), at(x + 1, y))
                else {
                    continue;
                };
                let dp_drow = f64::from(p_below - p_above) * 0.5;
                let dq_dx = f64::from(q_right - q_left) * 0.5;
                up += (dp_drow - dq_dx).powi(2);
                down += (dp_drow + dq_dx).powi(2);
                n += 1;
            }
        }
    }
    let mean = |e: f64| if n == 0 { 0.0 } else { e / n as f64 };
    Curl { green_up: mean(up), green_down: mean(down), texels: n, scale }
}

/// [`curl_energies_at`] at full resolution.
pub fn curl_energies(rgba8: &[u8], width: u32, height: u32, encoding: Encoding, two_channel: bool) -> Curl {
    curl_energies_at(rgba8, width, height, encoding, two_channel, 1)
}

/// The convention one scale's energies decide, or undetermined when they are within
/// `CONVENTION_RATIO` of each other (or there is nothing to judge by).
pub fn decide_convention(curl: &Curl) -> Convention {
    if curl.texels < MIN_CURL_TEXELS {
        return Convention::Undetermined;
    }
    let (up, down) = (curl.green_up, curl.green_down);
    // Both tiny: no mixed curvature at all (a flat map); the ratio of two noise floors means nothing.
    if up.max(down) < 1e-9 {
        return Convention::Undetermined;
    }
    if down >= up * CONVENTION_RATIO {
        Convention::OpenGl
    } else if up >= down * CONVENTION_RATIO {
        Convention::DirectX
    } else {
        Convention::Undetermined
    }
}

/// How clearly one scale's energies speak: |ln(green down / green up)|.
fn clarity(curl: &Curl) -> f64 {
    let ratio = curl.green_down / curl.green_up;
    if ratio.is_finite() && ratio > 0.0 { ratio.ln().abs() } else { 0.0 }
}

/// The convention of `rect`, judged at block sizes 1, 2, 4, 8 and 16 (those that leave at least
/// `min_blocks` blocks, or full resolution alone): at fine scales texel noise adds the same energy
/// to both signs and hides a real difference, at coarse ones the relief itself averages away. The
/// answer is the sign every decisive scale agrees on, reported with the scale that decides it most
/// clearly; no decisive scale, or two that disagree, is undetermined.
fn convention_in(
    rgba8: &[u8],
    width: u32,
    rect: Rect,
    encoding: Encoding,
    two_channel: bool,
    min_blocks: u64,
) -> (Convention, Curl) {
    let mut verdict: Option<(Convention, Curl)> = None;
    let mut disagree = false;
    let mut finest = None;
    for scale in [1u32, 2, 4, 8, 16] {
        let blocks = u64::from(rect.width / scale) * u64::from(rect.height / scale);
        if scale > 1 && blocks < min_blocks {
            break;
        }
        let curl = curl_energies_in(rgba8, width, rect, encoding, two_channel, scale);
        finest.get_or_insert(curl);
        let convention = decide_convention(&curl);
        if convention == Convention::Undetermined {
            continue;
        }
        match verdict {
            Some((seen, _)) if seen != convention => disagree = true,
            Some((_, best)) if clarity(&best) >= clarity(&curl) => {}
            _ => verdict = Some((convention, curl)),
        }
    }
    let fallback = finest.unwrap_or(Curl { green_up: 0.0, green_down: 0.0, texels: 0, scale: 1 });
    match verdict {
        Some(found) if !disagree => found,
        Some((_, curl)) => (Convention::Undetermined, curl),
        None => (Convention::Undetermined, fallback),
    }
}

/// The whole map's convention by `convention_in` over every texel, at the scales that leave at
/// least `MIN_SCALED_TEXELS` blocks. This is information only: a map whose parts were made in
/// different conventions (a baked model's map with decals pasted in from elsewhere) can sum to
/// either sign, so [`convention_of`] decides by a vote of tiles instead.
pub fn whole_map_convention(
    rgba8: &[u8],
    width: u32,
    height: u32,
    encoding: Encoding,
    two_channel: bool,
) -> (Convention, Curl) {
    convention_in(rgba8, width, Rect { x: 0, y: 0, width, height }, encoding, two_channel, MIN_SCALED_TEXELS)
}

/// The side of the vote's tiles for a map: a quarter of its shorter side, within
/// `MIN_TILE_SIDE..=TILE_SIDE` (128 for maps of 512 texels and more: small enough that one
/// decal or rivet ring fills a tile, large enough that a tile holds 32×32 blocks of 4×4 texels).
pub fn tile_side(width: u32, height: u32) -> u32 {
    (width.min(height) / 4).clamp(MIN_TILE_SIDE, TILE_SIDE)
}

/// The tiles of the vote: a grid of `side` × `side` texels, the last column and row taking the
/// remainder (so tiles are `side` to `2·side − 1` texels across, or the whole map when smaller).
pub fn tiles(width: u32, height: u32, side: u32) -> Vec<Rect> {
    let side = side.max(1);
    let span = |extent: u32| -> Vec<(u32, u32)> {
        let count = (extent / side).max(1);
        (0..count).map(|i| (i * side, if i + 1 == count { extent - i * side } else { side })).collect()
    };
    let mut out = Vec::new();
    for &(y, h) in &span(height) {
        for &(x, w) in &span(width) {
            out.push(Rect { x, y, width: w, height: h });
        }
    }
    out
}

/// The root-mean-square slope (√ mean(p² + q²)) over the usable texels of `rect`: how much relief
/// the tile has.
fn rms_slope(rgba8: &[u8], width: u32, rect: Rect, encoding: Encoding, two_channel: bool) -> f64 {
    let decode = Decode::new();
    let table = decode.table(encoding);
    let (mut sum, mut n) = (0.0f64, 0u64);
    for y in rect.y..rect.y + rect.height {
        for x in rect.x..rect.x + rect.width {
            if let Some((p, q)) = slopes(vector(rgba8, width, x, y, table, two_channel)) {
                sum += f64::from(p * p + q * q);
                n += 1;
            }
        }
    }
    if n == 0 { 0.0 } else { (sum / n as f64).sqrt() }
}

/// How the tiles of a map voted on its convention.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TileVote {
    /// The tiles' side in texels (see [`tile_side`]).
    pub side: u32,
    /// Tiles in all.
    pub tiles: u32,
    /// Tiles with too little relief to judge (RMS slope under `MIN_TILE_RELIEF`).
    pub flat: u32,
    /// Tiles with relief whose two green signs are too close to tell (or whose scales disagree).
    pub undecided: u32,
    /// Tiles that read OpenGL.
    pub opengl: u32,
    /// Tiles that read DirectX.
    pub directx: u32,
    /// The OpenGL tiles' summed evidence (each tile's clarity, capped at `MAX_TILE_EVIDENCE`).
    pub opengl_evidence: f64,
    /// The DirectX tiles' summed evidence.
    pub directx_evidence: f64,
    /// The whole map's own verdict (information; see [`whole_map_convention`]).
    pub whole_map: Convention,
}

impl TileVote {
    /// The OpenGL tiles' share of the decisive tiles' evidence, `None` when no tile is decisive.
    pub fn opengl_share(&self) -> Option<f64> {
        let total = self.opengl_evidence + self.directx_evidence;
        (total > 0.0).then(|| self.opengl_evidence / total)
    }

    /// The verdict of the vote, by the rule of `VOTE_SHARE`.
    pub fn verdict(&self) -> Convention {
        match self.opengl_share() {
            Some(share) if share >= VOTE_SHARE => Convention::OpenGl,
            Some(share) if 1.0 - share >= VOTE_SHARE => Convention::DirectX,
            _ => Convention::Undetermined,
        }
    }

    /// Why the vote says what it says, for the report.
    pub fn summary(&self) -> String {
        let counts = format!(
            "{} tiles of {}×{}: {} read OpenGL, {} DirectX, {} too close to tell, {} too flat",
            self.tiles, self.side, self.side, self.opengl, self.directx, self.undecided, self.flat
        );
        match (self.verdict(), self.opengl_share()) {
            (_, None) => format!("no tile has a clear sign ({counts})"),
            (Convention::Undetermined, Some(share)) => format!(
                "mixed: {counts}; OpenGL carries {:.0}% of the evidence, short of the {:.0}% either sign needs",
                share * 100.0,
                VOTE_SHARE * 100.0
            ),
            (_, Some(share)) => {
                format!("{counts}; {:.0}% of the evidence", share.max(1.0 - share) * 100.0)
            }
        }
    }
}

/// The convention of a tangent-space map, by a vote of its tiles (see `VOTE_SHARE` for the
/// rule), with the whole map's curl energies (information: the ratio the whole map gives) and the
/// vote. Each tile with relief (RMS slope at least `MIN_TILE_RELIEF`) is judged on its own at the
/// block sizes that leave it 32×32 blocks, as [`whole_map_convention`] judges the whole map.
pub fn convention_of(
    rgba8: &[u8],
    width: u32,
    height: u32,
    encoding: Encoding,
    two_channel: bool,
) -> (Convention, Curl, TileVote) {
    let (whole_map, curl) = whole_map_convention(rgba8, width, height, encoding, two_channel);
    let side = tile_side(width, height);
    let all = tiles(width, height, side);
    let mut vote = TileVote {
        side,
        tiles: all.len() as u32,
        flat: 0,
        undecided: 0,
        opengl: 0,
        directx: 0,
        opengl_evidence: 0.0,
        directx_evidence: 0.0,
        whole_map,
    };
    for rect in all {
        if rms_slope(rgba8, width, rect, encoding, two_channel) < MIN_TILE_RELIEF {
            vote.flat += 1;
            continue;
        }
        let (convention, tile_curl) = convention_in(rgba8, width, rect, encoding, two_channel, MIN_TILE_BLOCKS);
        let evidence = clarity(&tile_curl).min(MAX_TILE_EVIDENCE);
        match convention {
            Convention::OpenGl => {
                vote.opengl += 1;
                vote.opengl_evidence += evidence;
            }
            Convention::DirectX => {
                vote.directx += 1;
                vote.directx_evidence += evidence;
            }
            Convention::Undetermined => vote.undecided += 1,
        }
    }
    (vote.verdict(), curl, vote)
}

/// Inspects tightly packed RGBA8 texels (row 0 at the top) with the file's `tags`.
pub fn inspect_rgba8(width: u32, height: u32, rgba8: &[u8], tags: ColourTags) -> Inspection {
    let texels = rgba8.chunks_exact(4);
    let count = texels.len().max(1) as f64;
    let grey =
        texels.clone().filter(|t| t[0].abs_diff(t[1]) <= GREY_TOLERANCE && t[1].abs_diff(t[2]) <= GREY_TOLERANCE);
    let grey_share = grey.count() as f64 / count;
    let (mut min, mut max) = ([255u8; 3], [0u8; 3]);
    for t in texels.clone() {
        for c in 0..3 {
            min[c] = min[c].min(t[c]);
            max[c] = max[c].max(t[c]);
        }
    }
    let decode = Decode::new();
    let lengths_linear = lengths(rgba8, &decode.linear);
    let lengths_srgb = lengths(rgba8, &decode.srgb);
    let mut report = Inspection {
        width,
        height,
        kind: TextureKind::Other,
        grey_share,
        two_channel: false,
        encoding: None,
        lengths_linear,
        lengths_srgb,
        normalised: None,
        convention: None,
        curl: None,
        tiles: None,
        tags,
        problems: Vec::new(),
    };

    let unit_as_stored = || [lengths_linear, lengths_srgb].iter().any(|l| l.off_share <= OFF_SHARE);
    if let Some(encoding) = two_channel_of(rgba8, min, max, &decode, unit_as_stored) {
        report.kind = TextureKind::TangentSpaceNormalMap;
        report.two_channel = true;
        report.encoding = Some(encoding);
    } else if grey_share >= GREYSCALE_SHARE && !is_flat_normal(min, max) {
        report.kind = TextureKind::Greyscale;
    } else {
        let srgb_encoded = lengths_linear.mean_error >= SRGB_MIN_ERROR
            && lengths_srgb.mean_error * 2.0 <= lengths_linear.mean_error
            && lengths_srgb.off_share < lengths_linear.off_share;
        let encoding = if srgb_encoded { Encoding::Srgb } else { Encoding::Linear };
        let l = if srgb_encoded { lengths_srgb } else { lengths_linear };
        if l.blue_dominant_share >= BLUE_DOMINANT_SHARE && l.mean_error <= PLAUSIBLE_LENGTH_ERROR {
            report.kind = TextureKind::TangentSpaceNormalMap;
        } else if 1.0 - l.off_share >= UNIT_SHARE {
            report.kind = TextureKind::ObjectSpaceNormalMap;
        }
        if report.kind != TextureKind::Other {
            report.encoding = Some(encoding);
            report.normalised = Some(l.mean_error <= NORMALISED_MEAN_ERROR && l.off_share <= OFF_SHARE);
        }
    }

    if report.kind == TextureKind::TangentSpaceNormalMap
        && let Some(encoding) = report.encoding
    {
        let (convention, curl, vote) = convention_of(rgba8, width, height, encoding, report.two_channel);
        report.convention = Some(convention);
        report.curl = Some(curl);
        report.tiles = Some(vote);
    }
    report.problems = problems(&report, min[2]);
    report
}

/// The encoding under which texels whose channels span `min..=max` are a two-channel normal map:
/// blue constant (within 2 levels) while red or green varies (by more than 8 levels, so a flat map
/// is not one), x and y inside the unit disk and centred. A three-channel map of gentle relief has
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
    let xy_vary = max[0] - min[0] > 8 || max[1] - min[1] > 8;
    if !blue_constant || !xy_vary || (min[2] >= 250 && unit_as_stored()) {
        return None;
    }
    two_channel_encoding(rgba8, decode)
}

/// Whether tightly packed RGBA8 texels are a two-channel normal map, by the test
/// [`inspect_rgba8`]'s `two_channel` makes, without the rest of the inspection: one pass for the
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
    min[2] >= 250 && (120..=136).contains(&min[0]) && max[0] <= 136 && (120..=136).contains(&min[1]) && max[1] <= 136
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
        inside as f64 / n >= 0.99 && (sum_x / n).abs() < 0.25 && (sum_y / n).abs() < 0.25
    })
}

fn problems(r: &Inspection, blue_min: u8) -> Vec<String> {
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

impl Inspection {
    /// Is a normal map of either space.
    pub fn is_normal_map(&self) -> bool {
        matches!(self.kind, TextureKind::TangentSpaceNormalMap | TextureKind::ObjectSpaceNormalMap)
    }

    /// The human report, one aspect a line, starting with `name` (the file as given).
    pub fn to_text(&self, name: &str) -> String {
        let mut s = format!("{name}: {}×{}\n", self.width, self.height);
        let l = if self.encoding == Some(Encoding::Srgb) { self.lengths_srgb } else { self.lengths_linear };
        let kind = match self.kind {
            TextureKind::TangentSpaceNormalMap if self.two_channel => {
                "tangent-space normal map, two-channel (x and y in red and green)".to_string()
            }
            TextureKind::TangentSpaceNormalMap => format!(
                "tangent-space normal map ({:.1}% of texels blue-dominant, pointing out of the surface)",
                l.blue_dominant_share * 100.0
            ),
            TextureKind::ObjectSpaceNormalMap => format!(
                "object- or world-space normal map (unit vectors, only {:.1}% blue-dominant)",
                l.blue_dominant_share * 100.0
            ),
            TextureKind::Greyscale => format!(
                "not a normal map: greyscale ({:.1}% grey texels), a height, bump, roughness or mask map",
                self.grey_share * 100.0
            ),
            TextureKind::Other => format!(
                "not a normal map: {:.1}% blue-dominant, {:.1}% unit-length vectors (colour or other data)",
                l.blue_dominant_share * 100.0,
                (1.0 - l.off_share) * 100.0
            ),
        };
        s += &format!("  kind:        {kind}\n");
        if let Some(encoding) = self.encoding {
            let what = match encoding {
                Encoding::Linear => "linear data, as a normal map must be",
                Encoding::Srgb => "sRGB-encoded",
            };
            s += &format!(
                "  encoding:    {what} (mean length {:.3} as stored, {:.3} after an sRGB decode)\n",
                self.lengths_linear.mean, self.lengths_srgb.mean
            );
        }
        if self.tags != ColourTags::default() {
            let mut tags = Vec::new();
            if self.tags.srgb_chunk {
                tags.push("sRGB chunk".to_string());
            }
            if let Some(g) = self.tags.gamma {
                tags.push(format!("gAMA {g:.5}"));
            }
            if let Some(icc) = &self.tags.icc_profile {
                tags.push(format!("ICC profile `{icc}`"));
            }
            s += &format!("  file tags:   {}\n", tags.join(", "));
        }
        if let Some(normalised) = self.normalised {
            s += &format!(
                "  normalised:  {} (mean |length − 1| {:.4}, {:.2}% of texels off by more than {UNIT_TOLERANCE})\n",
                if normalised { "yes" } else { "no" },
                l.mean_error,
                l.off_share * 100.0
            );
        }
        if self.is_normal_map() {
            s += &format!("  channels:    {}\n", if self.two_channel { "two (blue constant)" } else { "three" });
        }
        if let (Some(convention), Some(curl)) = (self.convention, self.curl) {
            let what = match convention {
                Convention::OpenGl => "OpenGL (green up the image)".to_string(),
                Convention::DirectX => "DirectX (green down the image)".to_string(),
                Convention::Undetermined => match self.tiles {
                    Some(vote) if vote.opengl_share().is_some() => format!("undetermined ({})", vote.summary()),
                    _ => "undetermined (the two green signs are too close to tell)".to_string(),
                },
            };
            s += &format!("  convention:  {what}\n");
            if let Some(vote) = self.tiles
                && convention != Convention::Undetermined
            {
                s += &format!("  tiles:       {}\n", vote.summary());
            }
            let whole = self.tiles.map_or("", |v| match v.whole_map {
                Convention::OpenGl => " (reads OpenGL)",
                Convention::DirectX => " (reads DirectX)",
                Convention::Undetermined => " (undetermined)",
            });
            s += &format!(
                "  whole map:   curl energy {:.3e} with green up, {:.3e} with green down, ratio {:.2}{whole} ({} \
                 blocks of {}×{} texels)\n",
                curl.green_up,
                curl.green_down,
                curl.green_down / curl.green_up,
                curl.texels,
                curl.scale,
                curl.scale
            );
        }
        if self.problems.is_empty() {
            s += "  problems:    none\n";
        } else {
            for p in &self.problems {
                s += &format!("  problem:     {p}\n");
            }
        }
        s
    }

    /// The report as one JSON object, `name` (the file as given) included.
    pub fn to_json(&self, name: &str) -> String {
        let opt = |v: Option<&str>| v.map_or("null".to_string(), json_string);
        let lengths = |l: &Lengths| {
            format!(
                "{{\"mean\":{},\"mean_error\":{},\"off_share\":{},\"blue_dominant_share\":{}}}",
                json_number(l.mean),
                json_number(l.mean_error),
                json_number(l.off_share),
                json_number(l.blue_dominant_share)
            )
        };
        let curl = self.curl.map_or("null".to_string(), |c| {
            format!(
                "{{\"green_up\":{},\"green_down\":{},\"blocks\":{},\"scale\":{}}}",
                json_number(c.green_up),
                json_number(c.green_down),
                c.texels,
                c.scale
            )
        });
        let tiles = self.tiles.map_or("null".to_string(), |v| {
            format!(
                "{{\"side\":{},\"tiles\":{},\"flat\":{},\"undecided\":{},\"opengl\":{},\"directx\":{},\
                 \"opengl_evidence\":{},\"directx_evidence\":{},\"whole_map\":{}}}",
                v.side,
                v.tiles,
                v.flat,
                v.undecided,
                v.opengl,
                v.directx,
                json_number(v.opengl_evidence),
                json_number(v.directx_evidence),
                json_string(v.whole_map.name())
            )
        });
        let tags = format!(
            "{{\"srgb_chunk\":{},\"gamma\":{},\"icc_profile\":{}}}",
            self.tags.srgb_chunk,
            self.tags.gamma.map_or("null".to_string(), json_number),
            opt(self.tags.icc_profile.as_deref())
        );
        let problems: Vec<String> = self.problems.iter().map(|p| json_string(p)).collect();
        format!(
            "{{\"file\":{},\"width\":{},\"height\":{},\"kind\":{},\"two_channel\":{},\"encoding\":{},\
             \"normalised\":{},\"convention\":{},\"curl\":{curl},\"tiles\":{tiles},\"lengths_linear\":{},\"lengths_srgb\":{},\
             \"grey_share\":{},\"tags\":{tags},\"problems\":[{}]}}",
            json_string(name),
            self.width,
            self.height,
            json_string(self.kind.name()),
            self.two_channel,
            opt(self.encoding.map(Encoding::name)),
            self.normalised.map_or("null".to_string(), |b| b.to_string()),
            opt(self.convention.map(Convention::name)),
            lengths(&self.lengths_linear),
            lengths(&self.lengths_srgb),
            json_number(self.grey_share),
            problems.join(",")
        )
    }
}

fn json_number(v: f64) -> String {
    if v.is_finite() { format!("{v}") } else { "null".into() }
}

fn json_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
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

/// Warnings for the tangent-space normal maps of `materials` that look DirectX while the material
/// reads them as OpenGL (or the reverse), or that look sRGB-encoded, one line each naming the
/// material (by index) and the texture, for `relief render` to print. Each texture is inspected
/// once. A convention warning needs the tile vote's verdict: an undetermined map (too flat, or
/// made in both conventions, as DamagedHelmet's is) gives none, since flipping it would light
/// some of its parts inside out whichever way it went.
pub fn normal_map_warnings(materials: &[Material], textures: &[Texture]) -> Vec<String> {
    let mut seen = std::collections::HashMap::new();
    let mut out = Vec::new();
    for (index, material) in materials.iter().enumerate() {
        let Some(texture_id) = material.normal_texture else { continue };
        if material.normal_mode != relief_core::NormalMapMode::TangentSpace {
            continue;
        }
        let Some(texture) = textures.get(texture_id) else { continue };
        let report = seen
            .entry(texture_id)
            .or_insert_with(|| inspect_rgba8(texture.width, texture.height, &texture.rgba8, ColourTags::default()));
        if report.kind != TextureKind::TangentSpaceNormalMap {
            continue;
        }
        let what = format!("material {index}'s normal map (texture {texture_id})");
        match (report.convention, material.normal_green_down) {
            (Some(Convention::DirectX), false) => out.push(format!(
                "{what} looks DirectX (green down the image) but is read as OpenGL: its relief will light inside out; \
                 flip it with `relief texture flip-green`"
            )),
            (Some(Convention::OpenGl), true) => {
                out.push(format!("{what} looks OpenGL (green up the image) but the material reads it as DirectX"))
            }
            _ => {}
        }
        if report.encoding == Some(Encoding::Srgb) {
            out.push(format!(
                "{what} looks sRGB-encoded (vector lengths {:.3} as stored, {:.3} after an sRGB decode): normal maps \
                 are data; save it linear",
                report.lengths_linear.mean, report.lengths_srgb.mean
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use relief_core::heightmap::{
        HeightField, NormalConvention, NormalFilter, NormalMapOptions, WrapMode, encode_normal_rgba8,
        height_to_normals_with, normal_map_rgba8_with,
    };

    use super::*;

    const SIZE: u32 = 128;

    /// Bumps with mixed curvature everywhere: a sum of products of sines.
    fn bumps() -> HeightField {
        HeightField::new(SIZE, SIZE, |x, y| {
            let (x, y) =
                (x as f32 * std::f32::consts::TAU / SIZE as f32, y as f32 * std::f32::consts::TAU / SIZE as f32);
            3.0 * (2.0 * x).sin() * (3.0 * y).sin() + 2.0 * (5.0 * x + 1.0).cos() * (4.0 * y).sin()
        })
    }

    fn map(field: &HeightField, convention: NormalConvention) -> Vec<u8> {
        let options =
            NormalMapOptions { strength: 0.5, filter: NormalFilter::Sobel, wrap: WrapMode::Repeat, convention };
        normal_map_rgba8_with(field, &options)
    }

    fn inspect(rgba8: &[u8]) -> Inspection {
        inspect_rgba8(SIZE, SIZE, rgba8, ColourTags::default())
    }

    fn srgb_encoded(rgba8: &[u8]) -> Vec<u8> {
        let e = |c: u8| (relief_core::colour::linear_to_srgb(f32::from(c) / 255.0) * 255.0).round() as u8;
        rgba8.chunks_exact(4).flat_map(|t| [e(t[0]), e(t[1]), e(t[2]), t[3]]).collect()
    }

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
    fn directx_output_and_a_flipped_green_read_as_directx() {
        let r = inspect(&map(&bumps(), NormalConvention::DirectX));
        assert_eq!(r.convention, Some(Convention::DirectX), "{:?}", r.curl);
        assert!(r.problems.iter().any(|p| p.contains("DirectX")), "{:?}", r.problems);
        let mut flipped = map(&bumps(), NormalConvention::OpenGl);
        relief_core::heightmap::flip_green_rgba8(&mut flipped);
        assert_eq!(inspect(&flipped).convention, Some(Convention::DirectX));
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

    /// Flat maps and heights without mixed curvature (h = f(x) + g(row): ridges along the axes)
    /// are curl-free under both green signs: nothing to decide by.
    #[test]
    fn maps_without_mixed_curvature_are_undetermined() {
        let flat: Vec<u8> = (0..SIZE * SIZE).flat_map(|_| [128, 128, 255, 255]).collect();
        let r = inspect(&flat);
        assert_eq!((r.kind, r.convention), (TextureKind::TangentSpaceNormalMap, Some(Convention::Undetermined)));
        let ridges = HeightField::new(SIZE, SIZE, |x, y| {
            ((x as f32) * 0.3).sin() * 2.0 + ((y as f32) * 0.17).cos() * 3.0 + (x % 7) as f32 * 0.2
        });
        for convention in [NormalConvention::OpenGl, NormalConvention::DirectX] {
            let r = inspect(&map(&ridges, convention));
            assert_eq!(r.kind, TextureKind::TangentSpaceNormalMap);
            assert_eq!(r.convention, Some(Convention::Undetermined), "{convention:?}: {:?}", r.curl);
        }
    }

    /// A map whose left half was encoded OpenGL and right half DirectX (one height field, green
    /// flipped on the right) is undetermined, with half its decisive tiles on each side; each half
    /// alone reads as what it is.
    #[test]
    fn a_map_made_in_both_conventions_is_undetermined_and_its_halves_are_not() {
        let (width, height) = (2 * SIZE, SIZE);
        let field = HeightField::new(width, height, |x, y| {
            let (x, y) =
                (x as f32 * std::f32::consts::TAU / SIZE as f32, y as f32 * std::f32::consts::TAU / SIZE as f32);
            3.0 * (2.0 * x).sin() * (3.0 * y).sin() + 2.0 * (5.0 * x + 1.0).cos() * (4.0 * y).sin()
        });
        let mut mixed = map(&field, NormalConvention::OpenGl);
        for (i, t) in mixed.chunks_exact_mut(4).enumerate() {
            if i as u32 % width >= SIZE {
                t[1] = 255 - t[1];
            }
        }
        let r = inspect_rgba8(width, height, &mixed, ColourTags::default());
        assert_eq!(r.kind, TextureKind::TangentSpaceNormalMap);
        assert_eq!(r.convention, Some(Convention::Undetermined), "{}", r.to_text("mixed"));
        let vote = r.tiles.unwrap_or_else(|| panic!("no vote"));
        assert_eq!((vote.side, vote.tiles), (32, 32), "{vote:?}");
        assert!(vote.opengl >= 12 && vote.directx >= 12, "{vote:?}");
        assert!(r.to_text("mixed").contains("undetermined (mixed:"), "{}", r.to_text("mixed"));
        assert!(!r.problems.iter().any(|p| p.contains("DirectX")), "{:?}", r.problems);
        let half = |from: u32| -> Vec<u8> {
            mixed
                .chunks_exact(4 * width as usize)
                .flat_map(|row| row[4 * from as usize..4 * (from + SIZE) as usize].to_vec())
                .collect()
        };
        let left = inspect(&half(0));
        assert_eq!(left.convention, Some(Convention::OpenGl), "{}", left.to_text("left"));
        let right = inspect(&half(SIZE));
        assert_eq!(right.convention, Some(Convention::DirectX), "{}", right.to_text("right"));
        assert_eq!(right.tiles.map(|v| (v.opengl, v.directx)), Some((0, 16)), "{:?}", right.tiles);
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

    #[test]
    fn reports_name_the_file_and_json_is_one_object() {
        let r = inspect(&map(&bumps(), NormalConvention::DirectX));
        let text = r.to_text("bumps.png");
        assert!(text.starts_with("bumps.png: 128×128\n"), "{text}");
        assert!(text.contains("DirectX (green down the image)"), "{text}");
        let json = r.to_json("a \"quoted\"\nname");
        assert!(json.starts_with("{\"file\":\"a \\\"quoted\\\"\\nname\""), "{json}");
        assert!(json.contains("\"kind\":\"tangent-space-normal-map\""), "{json}");
        assert!(json.contains("\"convention\":\"directx\""), "{json}");
        assert_eq!(json.matches('{').count(), json.matches('}').count());
        assert!(json.ends_with("]}"), "{json}");
    }

    #[test]
    fn render_warnings_follow_the_materials_convention_flag() {
        let texture = |rgba8: Vec<u8>| {
            Texture::new(SIZE, SIZE, rgba8, relief_core::texture::ColorSpace::Linear).unwrap_or_else(|e| panic!("{e}"))
        };
        // Left half OpenGL, right half DirectX: undetermined, so no convention warning either way.
        let mut mixed = map(&bumps(), NormalConvention::OpenGl);
        for (i, t) in mixed.chunks_exact_mut(4).enumerate() {
            if i as u32 % SIZE >= SIZE / 2 {
                t[1] = 255 - t[1];
            }
        }
        let textures = vec![
            texture(map(&bumps(), NormalConvention::DirectX)),
            texture(srgb_encoded(&map(&bumps(), NormalConvention::OpenGl))),
            texture(map(&bumps(), NormalConvention::OpenGl)),
            texture(mixed),
        ];
        let material = |id: usize, green_down: bool| Material {
            normal_texture: Some(id),
            normal_mode: relief_core::NormalMapMode::TangentSpace,
            normal_green_down: green_down,
            ..Material::default()
        };
        let warnings = normal_map_warnings(
            &[
                material(0, false),
                material(1, false),
                material(2, false),
                material(0, true),
                material(3, false),
                material(3, true),
            ],
            &textures,
        );
        assert_eq!(warnings.len(), 2, "{warnings:?}");
        assert!(warnings[0].starts_with("material 0's normal map (texture 0) looks DirectX"), "{warnings:?}");
        assert!(warnings[1].starts_with("material 1's normal map (texture 1) looks sRGB-encoded"), "{warnings:?}");
    }
}
