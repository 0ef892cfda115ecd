//! The convention test: which way a tangent-space map's green channel points, from the curl of the
//! slopes it implies (see the module doc of `inspect`), judged per tile and decided by a vote of
//! the tiles' evidence.

use super::decode::{Decode, Encoding, vector};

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
/// Both signs' curl energies under this: no mixed curvature at all (a flat map), where the ratio of
/// two noise floors means nothing.
const FLAT_CURL_ENERGY: f64 = 1e-9;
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
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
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
struct Rect {
    /// First column.
    pub x: u32,
    /// First row.
    pub y: u32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

/// The mean curl energies under both green signs over the interior texels of `rect` (no wrap
/// assumed) of an image `width` texels wide, with the slopes first averaged over `scale` × `scale`
/// blocks. Averaging is a convolution, which
/// commutes with differentiation, so a gradient field stays curl-free at every scale while texel
/// noise (JPEG blocks, chroma subsampling, quantisation) averages away.
fn curl_energies_in(rgba8: &[u8], width: u32, rect: Rect, encoding: Encoding, two_channel: bool, scale: u32) -> Curl {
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

/// The convention one scale's energies decide, or undetermined when they are within
/// `CONVENTION_RATIO` of each other (or there is nothing to judge by).
fn decide_convention(curl: &Curl) -> Convention {
    if curl.texels < MIN_CURL_TEXELS {
        return Convention::Undetermined;
    }
    let (up, down) = (curl.green_up, curl.green_down);
    if up.max(down) < FLAT_CURL_ENERGY {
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
fn whole_map_convention(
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
fn tile_side(width: u32, height: u32) -> u32 {
    (width.min(height) / 4).clamp(MIN_TILE_SIDE, TILE_SIDE)
}

/// The tiles of the vote: a grid of `side` × `side` texels, the last column and row taking the
/// remainder (so tiles are `side` to `2·side − 1` texels across, or the whole map when smaller).
fn tiles(width: u32, height: u32, side: u32) -> Vec<Rect> {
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
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct TileVote {
    /// The tiles' side in texels: a quarter of the map's shorter side, within 32 to 128.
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
    /// The whole map's own verdict, from all its texels at once (information: a map made in both
    /// conventions can sum to either sign).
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
pub(super) fn convention_of(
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

#[cfg(test)]
mod tests {
    use relief_core::heightmap::{HeightField, NormalConvention};

    use super::super::test_maps::{SIZE, bumps, inspect, map};
    use super::super::{ColourTags, TextureKind, inspect_rgba8};
    use super::*;

    #[test]
    fn directx_output_and_a_flipped_green_read_as_directx() {
        let r = inspect(&map(&bumps(), NormalConvention::DirectX));
        assert_eq!(r.convention, Some(Convention::DirectX), "{:?}", r.curl);
        assert!(r.problems.iter().any(|p| p.contains("DirectX")), "{:?}", r.problems);
        let mut flipped = map(&bumps(), NormalConvention::OpenGl);
        relief_core::heightmap::flip_green_rgba8(&mut flipped);
        assert_eq!(inspect(&flipped).convention, Some(Convention::DirectX));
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
}
