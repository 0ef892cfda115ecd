//! Displacement mapping, the third row of the thesis's Table 2: the mesh is refined, every vertex
//! moves along its normal by the height map, and the shading normals come from the moved surface.
//!
//! wgpu has no tessellation stage, so the refinement happens here, on the CPU, once per mesh and
//! height map. The result is an ordinary mesh, drawn by every pass that draws geometry (forward,
//! G-buffer, and the depth and shadow passes that come later) without any of them knowing, so the
//! depth and the shadows agree with the displaced surface by construction.
//!
//! The height convention is the parallax methods' ([`crate::SurfaceDetail`]): the texture's red
//! channel, linear, white on the mesh's surface and black `scale` below it, so a vertex moves by
//! `(h − 1) · scale` along its normal and a white map changes nothing.

use std::collections::HashMap;

use glam::{Mat4, Vec2, Vec3};

use crate::camera::{Camera, Projection};
use crate::mesh::{Mesh, MeshError};
use crate::normals::smooth_normals;
use crate::tangents::{TangentMethod, generate_tangents};
use crate::texture::{Texture, Wrap};

/// The most triangles a refined mesh may have: 8 Mi triangles at 72 bytes a vertex is about
/// 300 MiB on the CPU, the same again on the GPU; anything finer is better done with parallax.
pub const MAX_TRIANGLES: usize = 8 << 20;

/// Why a mesh could not be displaced.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DisplacementError {
    /// The refinement would make more than [`MAX_TRIANGLES`] triangles.
    #[error(
        "refining {triangles} triangles {levels} times makes at least {result} triangles, more than the {limit} \
         allowed; lower the refinement level"
    )]
    TooManyTriangles {
        /// Triangles of the mesh before refinement.
        triangles: usize,
        /// The refinement level asked for.
        levels: u32,
        /// Triangles it would make (saturating); refining by edge length, those made when the
        /// count passed the limit.
        result: usize,
        /// [`MAX_TRIANGLES`].
        limit: usize,
    },
    /// The height scale is NaN or infinite.
    #[error("the displacement scale must be finite, not {0}")]
    Scale(f32),
    /// The screen-space edge length to refine to is not a positive number.
    #[error("the displacement edge length must be a positive number of pixels, not {0}")]
    EdgePixels(f32),
    /// The mesh itself is malformed.
    #[error(transparent)]
    Mesh(#[from] MeshError),
}

/// Splits every triangle into four at its edge midpoints, `levels` times (4^levels triangles per
/// triangle). Midpoints are shared by the two triangles of an edge, so the result stays indexed
/// and watertight where the input was; every attribute is interpolated (normals and tangent
/// directions renormalised, the tangent's w kept from the edge's first end).
pub fn subdivide(mesh: &Mesh, levels: u32) -> Result<Mesh, DisplacementError> {
    mesh.validate()?;
    check_size(mesh.indices.len() / 3, levels)?;
    let mut out = mesh.clone();
    for _ in 0..levels {
        out = subdivide_once(&out);
    }
    Ok(out)
}

fn check_size(triangles: usize, levels: u32) -> Result<(), DisplacementError> {
    let result = 4usize.checked_pow(levels).and_then(|f| f.checked_mul(triangles)).unwrap_or(usize::MAX);
    if result > MAX_TRIANGLES {
        return Err(DisplacementError::TooManyTriangles { triangles, levels, result, limit: MAX_TRIANGLES });
    }
    Ok(())
}

/// The vertices added at edge midpoints during one refinement step, one per edge however many
/// triangles share it, with every attribute interpolated.
struct Midpoints {
    made: HashMap<(u32, u32), u32>,
    /// Normals, UVs, tangents.
    has: (bool, bool, bool),
}

impl Midpoints {
    fn new(mesh: &Mesh) -> Self {
        Midpoints {
            made: HashMap::new(),
            has: (!mesh.normals.is_empty(), !mesh.uvs.is_empty(), !mesh.tangents.is_empty()),
        }
    }

    /// The vertex halfway along the edge `a`–`b` of `out`, made on first use.
    fn of(&mut self, out: &mut Mesh, a: u32, b: u32) -> u32 {
        let key = (a.min(b), a.max(b));
        let has = self.has;
        *self.made.entry(key).or_insert_with(|| {
            let (i, j) = (key.0 as usize, key.1 as usize);
            out.positions.push((out.positions[i] + out.positions[j]) * 0.5);
            if has.0 {
                let n = (out.normals[i] + out.normals[j]).normalize_or(out.normals[i]);
                out.normals.push(n);
            }
            if has.1 {
                out.uvs.push((out.uvs[i] + out.uvs[j]) * 0.5);
            }
            if has.2 {
                let (ti, tj) = (out.tangents[i], out.tangents[j]);
                let t = (ti.truncate() + tj.truncate()).normalize_or(ti.truncate());
                out.tangents.push(t.extend(ti.w));
            }
            // Every optional attribute named here, so a new one cannot be forgotten.
            let crate::mesh::OptionalAttributes { uv1, colors } = &mut out.optional;
            if let Some(uv1) = uv1 {
                uv1.push((uv1[i] + uv1[j]) * 0.5);
            }
            if let Some(colors) = colors {
                colors.push((colors[i] + colors[j]) * 0.5);
            }
            (out.positions.len() - 1) as u32
        })
    }
}

fn subdivide_once(mesh: &Mesh) -> Mesh {
    let mut out = mesh.clone();
    let mut midpoints = Midpoints::new(mesh);
    let mut indices = Vec::with_capacity(mesh.indices.len() * 4);
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]];
        let ab = midpoints.of(&mut out, a, b);
        let bc = midpoints.of(&mut out, b, c);
        let ca = midpoints.of(&mut out, c, a);
        indices.extend_from_slice(&[a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca]);
    }
    out.indices = indices;
    out
}

/// How long an edge looks from a camera, for refinement by screen-space edge length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScreenMeasure {
    world_from_local: Mat4,
    eye: Vec3,
    /// The view direction, which every ray of an orthographic camera has.
    forward: Vec3,
    /// Pixels a unit of length covers at distance 1 (perspective) or anywhere (orthographic).
    pixels_per_unit: f32,
    perspective: bool,
    near: f32,
}

impl ScreenMeasure {
    /// Edges of a mesh placed by `world_from_local`, seen by `camera` on a target
    /// `viewport_height` pixels high.
    pub fn new(camera: &Camera, world_from_local: Mat4, viewport_height: f32) -> Self {
        let (pixels_per_unit, perspective, near) = match camera.projection {
            Projection::Perspective { fov_y, near, .. } => (viewport_height / (2.0 * (fov_y * 0.5).tan()), true, near),
            Projection::Orthographic { height, near, .. } => (viewport_height / height, false, near),
        };
        let forward = (camera.target - camera.position).normalize_or(Vec3::NEG_Z);
        ScreenMeasure { world_from_local, eye: camera.position, forward, pixels_per_unit, perspective, near }
    }

    /// How many pixels the local-space edge `a`–`b` spans: the part of its world length across
    /// the ray to its midpoint (an edge along the ray is foreshortened to a point), over the
    /// midpoint's distance from the eye (no nearer than the near plane). The distance rather than
    /// the depth along the view, and no frustum test, so an edge measures the same however the
    /// camera turns about the eye, and behind it; and the same from either end, so the two
    /// triangles of an edge always agree on splitting it.
    pub fn pixels(&self, a: Vec3, b: Vec3) -> f32 {
        let (a, b) = (self.world_from_local.transform_point3(a), self.world_from_local.transform_point3(b));
        let (edge, middle) = (a - b, (a + b) * 0.5);
        let ray = if self.perspective { (middle - self.eye).normalize_or_zero() } else { self.forward };
        let across = (edge - ray * edge.dot(ray)).length() * self.pixels_per_unit;
        if self.perspective { across / middle.distance(self.eye).max(self.near) } else { across }
    }

    /// The eye and scale it measures from, for deciding when a refinement is out of date.
    pub fn viewpoint(&self) -> (Vec3, f32) {
        (self.eye, self.pixels_per_unit)
    }
}

/// Refines `mesh` where it looks coarse: in each of up to `max_levels` steps, every edge that
/// `measure` finds longer than `edge_pixels` is split at its midpoint and each triangle is cut
/// along its split edges (into two, three or four). The decision is the edge's alone, made from
/// its two end positions in either order, so the triangles on both sides of an edge split it
/// alike and the result is as watertight as the input. Triangles stop at `max_levels` splits
/// ([`subdivide`]'s finest); the result is capped at [`MAX_TRIANGLES`] like it.
pub fn subdivide_to_screen(
    mesh: &Mesh,
    max_levels: u32,
    edge_pixels: f32,
    measure: &ScreenMeasure,
) -> Result<Mesh, DisplacementError> {
    if !(edge_pixels.is_finite() && edge_pixels > 0.0) {
        return Err(DisplacementError::EdgePixels(edge_pixels));
    }
    subdivide_where(mesh, max_levels, |a, b| measure.pixels(a, b) > edge_pixels)
}

/// [`subdivide_to_screen`] with any edge test `split(a, b)`, which must not depend on the order of
/// its ends.
pub fn subdivide_where(
    mesh: &Mesh,
    max_levels: u32,
    split: impl Fn(Vec3, Vec3) -> bool,
) -> Result<Mesh, DisplacementError> {
    mesh.validate()?;
    let mut out = mesh.clone();
    for _ in 0..max_levels {
        match refine_once(&out, &split) {
            Ok(Some(refined)) => out = refined,
            Ok(None) => break,
            Err(result) => {
                return Err(DisplacementError::TooManyTriangles {
                    triangles: mesh.indices.len() / 3,
                    levels: max_levels,
                    result,
                    limit: MAX_TRIANGLES,
                });
            }
        }
    }
    Ok(out)
}

/// One step of [`subdivide_where`], or `None` where no edge splits; `Err` with the triangles made
/// so far as soon as they pass [`MAX_TRIANGLES`], so a refinement too fine to keep is not first
/// made in full.
fn refine_once(mesh: &Mesh, split: &impl Fn(Vec3, Vec3) -> bool) -> Result<Option<Mesh>, usize> {
    let mut out = mesh.clone();
    let mut midpoints = Midpoints::new(mesh);
    let mut indices = Vec::with_capacity(mesh.indices.len() * 2);
    let mut any = false;
    for t in mesh.indices.chunks_exact(3) {
        let v = [t[0], t[1], t[2]];
        let cut = [0, 1, 2].map(|k| {
            // By index order too, so an edge both triangles share asks the same question.
            let (a, b) = (v[k].min(v[(k + 1) % 3]), v[k].max(v[(k + 1) % 3]));
            a != b && split(mesh.positions[a as usize], mesh.positions[b as usize])
        });
        let at = |k: usize| v[k % 3];
        match cut {
            [false, false, false] => indices.extend_from_slice(&v),
            [true, true, true] => {
                let (ab, bc, ca) = (
                    midpoints.of(&mut out, v[0], v[1]),
                    midpoints.of(&mut out, v[1], v[2]),
                    midpoints.of(&mut out, v[2], v[0]),
                );
                indices.extend_from_slice(&[v[0], ab, ca, ab, v[1], bc, ca, bc, v[2], ab, bc, ca]);
            }
            _ if cut.iter().filter(|&&c| c).count() == 1 => {
                // Edge k from corner k to k + 1: its midpoint joins the opposite corner.
                let k = cut.iter().position(|&c| c).unwrap_or(0);
                let m = midpoints.of(&mut out, at(k), at(k + 1));
                indices.extend_from_slice(&[at(k), m, at(k + 2), m, at(k + 1), at(k + 2)]);
            }
            _ => {
                // Edges k and k + 1 split, k + 2 not: the corner between them is cut off and the
                // rest, a quad, takes its shorter diagonal.
                let k = (0..3).find(|&k| cut[k] && cut[(k + 1) % 3]).unwrap_or(0);
                let m0 = midpoints.of(&mut out, at(k), at(k + 1));
                let m1 = midpoints.of(&mut out, at(k + 1), at(k + 2));
                indices.extend_from_slice(&[m0, at(k + 1), m1]);
                let p = |i: u32| out.positions[i as usize];
                if p(at(k)).distance_squared(p(m1)) <= p(m0).distance_squared(p(at(k + 2))) {
                    indices.extend_from_slice(&[at(k), m0, m1, at(k), m1, at(k + 2)]);
                } else {
                    indices.extend_from_slice(&[m0, m1, at(k + 2), m0, at(k + 2), at(k)]);
                }
            }
        }
        any |= cut.contains(&true);
        if indices.len() / 3 > MAX_TRIANGLES {
            return Err(indices.len() / 3);
        }
    }
    Ok(any.then(|| {
        out.indices = indices;
        out
    }))
}

/// Moves every vertex along its normal by `(height(uv) − 1) · scale` and gives the mesh the
/// normals of the moved surface (and MikkTSpace tangents, if it had tangents). Vertices that share
/// a position and a normal — the two sides of a UV seam — share their new normal, so seams stay
/// invisible; a hard edge (different normals at one position) stays hard.
pub fn displace(mesh: &Mesh, scale: f32, height: impl Fn(Vec2) -> f32) -> Result<Mesh, DisplacementError> {
    if !scale.is_finite() {
        return Err(DisplacementError::Scale(scale));
    }
    mesh.validate()?;
    let mut out = mesh.clone();
    if mesh.normals.is_empty() {
        out.normals = smooth_normals(&mesh.positions, &mesh.indices);
    }
    // The moved surface's normals are welded by the normals before the move.
    let before = out.normals.clone();
    for i in 0..out.positions.len() {
        let uv = out.uvs.get(i).copied().unwrap_or(Vec2::ZERO);
        let h = height(uv);
        let h = if h.is_finite() { h } else { 1.0 };
        out.positions[i] += out.normals[i] * ((h - 1.0) * scale);
    }
    out.normals = welded_normals(&out.positions, &before, &out.indices);
    if !mesh.tangents.is_empty() {
        generate_tangents(&mut out, TangentMethod::MikkTSpace)?;
    }
    Ok(out)
}

/// Smooth normals of the surface where vertices with the same position and the same original
/// normal count as one vertex. "The same" is to within a millionth of the mesh's size and a
/// thousandth in the normal: generated meshes close their seams with positions that differ in
/// the last bits (sin 2π is not 0), and an unwelded seam would get one-sided, tilted normals.
fn welded_normals(positions: &[Vec3], original_normals: &[Vec3], indices: &[u32]) -> Vec<Vec3> {
    let extent = positions.iter().fold(0.0f32, |m, p| m.max(p.abs().max_element())).max(f32::MIN_POSITIVE);
    let cell = extent * 1e-6;
    let key = |i: usize| {
        let p = (positions[i] / cell).round();
        let n = (original_normals[i] * 1000.0).round();
        [p.x, p.y, p.z, n.x, n.y, n.z].map(|v| v as i64)
    };
    let mut canonical: HashMap<[i64; 6], u32> = HashMap::new();
    let mut representative = Vec::new();
    let remap: Vec<u32> = (0..positions.len())
        .map(|i| {
            *canonical.entry(key(i)).or_insert_with(|| {
                representative.push(positions[i]);
                (representative.len() - 1) as u32
            })
        })
        .collect();
    let welded: Vec<u32> = indices.iter().map(|&i| remap[i as usize]).collect();
    let normals = smooth_normals(&representative, &welded);
    remap.iter().map(|&c| normals[c as usize]).collect()
}

/// The red channel of `texture` at `uv`, 0 for black and 1 for white, filtered bilinearly between
/// texel centres with the texture's wrap modes, as the GPU reads level 0.
pub fn sample_height(texture: &Texture, uv: Vec2) -> f32 {
    let (w, h) = (texture.width as i64, texture.height as i64);
    let x = uv.x * w as f32 - 0.5;
    let y = uv.y * h as f32 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let texel = |xi: i64, yi: i64| {
        let xi = wrap(xi, w, texture.wrap_u);
        let yi = wrap(yi, h, texture.wrap_v);
        f32::from(texture.rgba8[((yi * w + xi) * 4) as usize]) / 255.0
    };
    let (x0, y0) = (x0 as i64, y0 as i64);
    let top = texel(x0, y0) * (1.0 - fx) + texel(x0 + 1, y0) * fx;
    let bottom = texel(x0, y0 + 1) * (1.0 - fx) + texel(x0 + 1, y0 + 1) * fx;
    top * (1.0 - fy) + bottom * fy
}

fn wrap(i: i64, n: i64, mode: Wrap) -> i64 {
    match mode {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::ClampToEdge => i.clamp(0, n - 1),
        Wrap::MirroredRepeat => {
            let period = i.rem_euclid(2 * n);
            if period < n { period } else { 2 * n - 1 - period }
        }
    }
}

/// [`subdivide`] `levels` times, then [`displace`] by `texture`'s heights read at `uv_of(uv)`
/// (a material's UV transform) times `scale`: the mesh a displacement-mapped material draws.
pub fn displaced_mesh(
    mesh: &Mesh,
    texture: &Texture,
    uv_of: impl Fn(Vec2) -> Vec2,
    scale: f32,
    levels: u32,
) -> Result<Mesh, DisplacementError> {
    let refined = subdivide(mesh, levels)?;
    displace(&refined, scale, |uv| sample_height(texture, uv_of(uv)))
}

/// [`displaced_mesh`] refined by [`subdivide_to_screen`] instead: up to `levels` times, where
/// edges look longer than `edge_pixels` from `measure`'s camera.
pub fn displaced_mesh_to_screen(
    mesh: &Mesh,
    texture: &Texture,
    uv_of: impl Fn(Vec2) -> Vec2,
    scale: f32,
    (levels, edge_pixels, measure): (u32, f32, &ScreenMeasure),
) -> Result<Mesh, DisplacementError> {
    let refined = subdivide_to_screen(mesh, levels, edge_pixels, measure)?;
    displace(&refined, scale, |uv| sample_height(texture, uv_of(uv)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives;
    use crate::texture::ColorSpace;

    fn area(mesh: &Mesh) -> f32 {
        mesh.indices
            .chunks_exact(3)
            .map(|t| {
                let [a, b, c] = [0, 1, 2].map(|k| mesh.positions[t[k] as usize]);
                (b - a).cross(c - a).length() * 0.5
            })
            .sum()
    }

    #[test]
    fn subdividing_a_quad_shares_midpoints_and_keeps_the_surface() {
        let quad = primitives::quad(2.0, 1.0);
        let once = subdivide(&quad, 1).unwrap();
        assert_eq!(once.indices.len() / 3, 8);
        // 4 corners, 5 edges (one diagonal): 9 vertices when the midpoints are shared.
        assert_eq!(once.positions.len(), 9);
        assert_eq!(once.validate(), Ok(()));
        let three = subdivide(&quad, 3).unwrap();
        assert_eq!(three.indices.len() / 3, 2 * 64);
        // A 9×9 grid of vertices: shared midpoints all the way down.
        assert_eq!(three.positions.len(), 81);
        assert!((area(&three) - 2.0).abs() < 1e-5, "{}", area(&three));
        for (p, uv) in three.positions.iter().zip(&three.uvs) {
            // The quad maps x ∈ [−1, 1] to u ∈ [0, 1] and y ∈ [−0.5, 0.5] to v ∈ [1, 0].
            assert!((uv.x - (p.x / 2.0 + 0.5)).abs() < 1e-6 && (uv.y - (0.5 - p.y)).abs() < 1e-6, "{p} {uv}");
            assert_eq!(p.z, 0.0);
        }
        assert!(three.normals.iter().all(|n| *n == Vec3::Z));
    }

    #[test]
    fn a_white_map_changes_nothing_and_a_constant_map_is_a_pure_offset() {
        let sphere = primitives::uv_sphere(1.0, 16, 8);
        let white = displace(&sphere, 0.3, |_| 1.0).unwrap();
        for (a, b) in white.positions.iter().zip(&sphere.positions) {
            assert!(a.distance(*b) < 1e-6);
        }
        // h = 0.5 everywhere: every vertex moves 0.15 inwards along its normal.
        let grey = displace(&sphere, 0.3, |_| 0.5).unwrap();
        for ((p, q), n) in grey.positions.iter().zip(&sphere.positions).zip(&sphere.normals) {
            assert!((*p - (*q - *n * 0.15)).length() < 1e-5, "{p} vs {q}");
            assert!((p.length() - 0.85).abs() < 1e-5);
        }
        // The moved sphere's normals are still the sphere's (radial), seams included.
        for (p, n) in grey.positions.iter().zip(&grey.normals) {
            assert!(n.dot(p.normalize()) > 0.99, "{n} at {p}");
        }
    }

    #[test]
    fn normals_of_a_displaced_wave_follow_its_slope() {
        // h(u) = 0.5 + 0.5 sin(2πu) on a 2×2 quad: z = (h − 1)·s, slope dz/dx = s·0.5·2π·cos(2πu)·du/dx.
        let quad = primitives::quad(2.0, 2.0);
        let s = 0.2;
        let wave = |uv: Vec2| 0.5 + 0.5 * (std::f32::consts::TAU * uv.x).sin();
        let mesh = displace(&subdivide(&quad, 6).unwrap(), s, wave).unwrap();
        let mut worst = 0.0f32;
        for ((p, n), uv) in mesh.positions.iter().zip(&mesh.normals).zip(&mesh.uvs) {
            // Skip the border, where the fan is one-sided.
            if p.x.abs() > 0.95 || p.y.abs() > 0.95 {
                continue;
            }
            let dzdx = s * 0.5 * std::f32::consts::TAU * (std::f32::consts::TAU * uv.x).cos() * 0.5;
            let expected = Vec3::new(-dzdx, 0.0, 1.0).normalize();
            worst = worst.max(n.angle_between(expected));
            let z = (wave(*uv) - 1.0) * s;
            assert!((p.z - z).abs() < 1e-5);
        }
        assert!(worst < 0.01, "worst normal error {worst} rad");
        assert_eq!(mesh.tangents.len(), mesh.positions.len(), "tangents regenerated");
    }

    #[test]
    fn heights_are_read_bilinearly_with_the_wrap_modes() {
        let mut rgba8 = vec![0u8; 8]; // 2×1 texels
        rgba8[4] = 255;
        let mut texture = Texture::new(2, 1, rgba8, ColorSpace::Linear).unwrap();
        texture.wrap_u = Wrap::Repeat;
        texture.wrap_v = Wrap::ClampToEdge;
        assert_eq!(sample_height(&texture, Vec2::new(0.25, 0.5)), 0.0);
        assert_eq!(sample_height(&texture, Vec2::new(0.75, 0.5)), 1.0);
        assert!((sample_height(&texture, Vec2::new(0.5, 0.5)) - 0.5).abs() < 1e-6);
        // Repeat: u = 0 is halfway between the last texel and the first.
        assert!((sample_height(&texture, Vec2::new(0.0, 0.5)) - 0.5).abs() < 1e-6);
        let clamped = Texture { wrap_u: Wrap::ClampToEdge, ..texture.clone() };
        assert_eq!(sample_height(&clamped, Vec2::new(0.0, 0.5)), 0.0);
    }

    fn camera_at(position: Vec3) -> Camera {
        Camera { position, target: Vec3::ZERO, ..Camera::default() }
    }

    /// Every edge of `mesh` by its ends' positions (bits, either order) with how many triangles
    /// have it: on a closed surface without cracks or T-junctions, exactly two.
    fn edge_counts(mesh: &Mesh) -> HashMap<[[u32; 3]; 2], usize> {
        let mut counts = HashMap::new();
        for t in mesh.indices.chunks_exact(3) {
            for k in 0..3 {
                let [a, b] = [t[k], t[(k + 1) % 3]].map(|i| mesh.positions[i as usize].to_array().map(f32::to_bits));
                *counts.entry([a.min(b), a.max(b)]).or_insert(0) += 1;
            }
        }
        counts
    }

    #[test]
    fn the_screen_measure_is_the_projected_length() {
        let perspective = Camera {
            projection: Projection::Perspective { fov_y: 90f32.to_radians(), near: 0.1, far: 100.0 },
            ..camera_at(Vec3::new(0.0, 0.0, 10.0))
        };
        // 1000 px over 2·tan 45° = 2 units at distance 1: 500 px a unit there, 50 at distance 10.
        let measure = ScreenMeasure::new(&perspective, Mat4::IDENTITY, 1000.0);
        let px = measure.pixels(Vec3::new(-0.5, 0.0, 0.0), Vec3::new(0.5, 0.0, 0.0));
        assert!((px - 50.0).abs() < 1e-3, "{px}");
        // The object's transform counts: scaled by 2, the same edge is twice as long.
        let scaled = ScreenMeasure::new(&perspective, Mat4::from_scale(Vec3::splat(2.0)), 1000.0);
        assert!((scaled.pixels(Vec3::new(-0.5, 0.0, 0.0), Vec3::new(0.5, 0.0, 0.0)) - 100.0).abs() < 1e-3);
        // An edge at the eye is measured at the near plane, not divided by zero.
        assert!((measure.pixels(Vec3::new(-0.05, 0.0, 10.0), Vec3::new(0.05, 0.0, 10.0)) - 500.0).abs() < 0.1);
        // Along the ray an edge is foreshortened to nothing; at 60° from it, to sin 60° of itself.
        assert!(measure.pixels(Vec3::new(0.0, 0.0, -0.5), Vec3::new(0.0, 0.0, 0.5)) < 1e-3);
        let (s, c) = 60f32.to_radians().sin_cos();
        let tilted = measure.pixels(Vec3::new(-0.5 * s, 0.0, -0.5 * c), Vec3::new(0.5 * s, 0.0, 0.5 * c));
        assert!((tilted - 50.0 * s).abs() < 1e-2, "{tilted}");
        let orthographic = Camera {
            projection: Projection::Orthographic { height: 4.0, near: 0.1, far: 100.0 },
            ..camera_at(Vec3::new(0.0, 0.0, 50.0))
        };
        let flat = ScreenMeasure::new(&orthographic, Mat4::IDENTITY, 800.0);
        assert!((flat.pixels(Vec3::ZERO, Vec3::X) - 200.0).abs() < 1e-3, "200 px a unit at any distance");
        assert!(flat.pixels(Vec3::ZERO, Vec3::Z) < 1e-3, "along the view");
    }

    #[test]
    fn screen_refinement_is_finer_near_the_camera_and_leaves_no_cracks() {
        let cube = primitives::cube(2.0);
        let eye = Vec3::new(1.6, 1.4, 1.8);
        let measure = ScreenMeasure::new(&camera_at(eye), Mat4::IDENTITY, 1080.0);
        let edge_pixels = 40.0;
        let refined = subdivide_to_screen(&cube, 12, edge_pixels, &measure).unwrap();
        assert_eq!(refined.validate(), Ok(()));
        let triangles = refined.indices.len() / 3;
        // It stopped because nothing was left to split, long before the 12th level.
        assert!(triangles > 12 * 16 && triangles < 12 * 4usize.pow(6), "{triangles} triangles");
        // The cube's faces meet at duplicated vertices; every edge, there too, still has both
        // of its triangles: no crack and no T-junction.
        let counts = edge_counts(&refined);
        let open = counts.values().filter(|&&c| c != 2).count();
        assert_eq!(open, 0, "edges without exactly two triangles");
        let mut near_longest = 0.0f32;
        let mut far_shortest = f32::MAX;
        for t in refined.indices.chunks_exact(3) {
            for k in 0..3 {
                let (a, b) = (refined.positions[t[k] as usize], refined.positions[t[(k + 1) % 3] as usize]);
                let px = measure.pixels(a, b);
                assert!(px <= edge_pixels, "an edge of {px} px was left");
                let middle = (a + b) * 0.5;
                if middle.distance(eye) < 1.0 {
                    near_longest = near_longest.max(a.distance(b));
                } else if middle.distance(eye) > 4.0 {
                    far_shortest = far_shortest.min(a.distance(b));
                }
            }
        }
        assert!(near_longest < far_shortest, "near edges {near_longest} vs far {far_shortest}");
    }

    #[test]
    fn screen_refinement_spans_no_change_to_the_uniform_levels() {
        let quad = primitives::quad(2.0, 1.0);
        let far = ScreenMeasure::new(&camera_at(Vec3::new(0.0, 0.0, 1000.0)), Mat4::IDENTITY, 1080.0);
        let unchanged = subdivide_to_screen(&quad, 5, 8.0, &far).unwrap();
        assert_eq!((unchanged.positions, unchanged.indices), (quad.positions.clone(), quad.indices.clone()));
        // With every edge too long, each step splits everything: exactly the uniform refinement.
        let near = ScreenMeasure::new(&camera_at(Vec3::new(0.0, 0.0, 1.0)), Mat4::IDENTITY, 1080.0);
        let all = subdivide_to_screen(&quad, 3, 1e-3, &near).unwrap();
        let uniform = subdivide(&quad, 3).unwrap();
        assert_eq!((all.positions, all.indices), (uniform.positions, uniform.indices));
        for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            assert!(matches!(subdivide_to_screen(&quad, 3, bad, &near), Err(DisplacementError::EdgePixels(_))));
        }
        // The cap holds however the refinement goes.
        let err = subdivide_to_screen(&primitives::cube(1.0), 13, 1e-3, &near).unwrap_err();
        // Given up as soon as the count passes the cap, not after making the whole step.
        let stopped = matches!(err, DisplacementError::TooManyTriangles { result, .. }
            if result > MAX_TRIANGLES && result <= MAX_TRIANGLES + 4);
        assert!(stopped, "{err:?}");
    }

    #[test]
    fn refinement_beyond_the_limit_and_bad_scales_are_refused() {
        let cube = primitives::cube(1.0);
        let err = subdivide(&cube, 12).unwrap_err();
        assert!(matches!(err, DisplacementError::TooManyTriangles { triangles: 12, levels: 12, .. }), "{err:?}");
        assert!(err.to_string().contains("lower the refinement level"));
        assert!(subdivide(&cube, 40).is_err(), "4^40 overflows and is still refused");
        assert!(matches!(displace(&cube, f32::NAN, |_| 1.0), Err(DisplacementError::Scale(s)) if s.is_nan()));
    }
}
