//! Baking a high-polygon mesh's detail into maps for a low-polygon one: a tangent-space normal map
//! in exactly the tangent frame the renderer builds for the low mesh (so it renders without
//! seams), an object-space normal map, and a height map, by casting a ray from each texel's point
//! on the low surface along its normal into the high mesh.
//!
//! The frame is the renderer's (`relief-render/src/shader/normals.wgsl`): per vertex, the unit
//! normal and the tangent made perpendicular to it; per texel, their barycentric interpolation
//! (what the rasteriser interpolates), the normal renormalised, the tangent made perpendicular to
//! it again, and the bitangent `cross(n, t) · sign(w)`. The frame is orthonormal, so a normal is
//! encoded by its dot products with it and decodes exactly.

use bvh::aabb::{Aabb, Bounded};
use bvh::bounding_hierarchy::BHShape;
use bvh::bvh::Bvh;
use bvh::ray::Ray;
use glam::{Mat3, Vec2, Vec3};
use nalgebra::{Point3, Vector3};
use relief_core::heightmap::encode_normal_rgba8;
use relief_core::mesh::{Mesh, MeshError};
use relief_core::shading::tbn;
use relief_core::tangents::{TangentMethod, generate_tangents};
use relief_core::texture::{ColorSpace, Texture};

/// What to bake and how.
#[derive(Clone, Debug, PartialEq)]
pub struct BakeOptions {
    /// Size of the maps, in texels.
    pub width: u32,
    /// Size of the maps, in texels.
    pub height: u32,
    /// How far from the low surface, along its normal either way, the high surface is looked
    /// for; `None`: 5 % of the low mesh's bounding-box diagonal.
    pub max_distance: Option<f32>,
    /// Texels around each UV island filled from its edge, so filtering and mip levels do not
    /// bleed the background in.
    pub padding: u32,
    /// Threads to use; 0 means every core.
    pub threads: usize,
}

impl Default for BakeOptions {
    fn default() -> Self {
        Self { width: 1024, height: 1024, max_distance: None, padding: 4, threads: 0 }
    }
}

/// The baked maps. Texels outside every UV triangle and its padding hold a flat normal and the
/// surface height.
#[derive(Clone, Debug)]
pub struct Baked {
    /// Tangent-space normals, OpenGL convention (green up the image), linear RGBA8.
    pub tangent_normals: Texture,
    /// Object-space normals, linear RGBA8.
    pub object_normals: Texture,
    /// Heights, linear greyscale: black is `height_min` from the low surface along its normal,
    /// white `height_min + height_scale` (negative is inside).
    pub heights: Texture,
    /// Distance from black to white, in the meshes' units.
    pub height_scale: f32,
    /// Signed distance of black from the low surface.
    pub height_min: f32,
    /// Texels covered by the low mesh's UV triangles.
    pub covered: usize,
    /// Covered texels whose ray found no high surface within the distance (given a flat normal).
    pub missed: usize,
}

/// Why a bake could not be done.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BakeError {
    /// One of the meshes is malformed.
    #[error("{which} mesh: {source}")]
    Mesh {
        /// `high` or `low`.
        which: &'static str,
        /// What is wrong with it.
        source: MeshError,
    },
    /// The low mesh has no UVs, so there is nowhere to put the maps.
    #[error("the low mesh has no texture coordinates to bake into")]
    NoUvs,
    /// The high mesh has no triangles.
    #[error("the high mesh has no triangles")]
    EmptyHigh,
    /// A map size of zero or beyond 16,384.
    #[error("map size {width}×{height}: each side must be 1 to 16384")]
    Size {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
    },
}

struct Triangle {
    corners: [Vec3; 3],
    index: usize,
    node: usize,
}

impl Bounded<f32, 3> for Triangle {
    fn aabb(&self) -> Aabb<f32, 3> {
        let min = self.corners[0].min(self.corners[1]).min(self.corners[2]);
        let max = self.corners[0].max(self.corners[1]).max(self.corners[2]);
        Aabb::with_bounds(Point3::new(min.x, min.y, min.z), Point3::new(max.x, max.y, max.z))
    }
}

impl BHShape<f32, 3> for Triangle {
    fn set_bh_node_index(&mut self, index: usize) {
        self.node = index;
    }
    fn bh_node_index(&self) -> usize {
        self.node
    }
}

/// Möller–Trumbore: distance along `dir` and the barycentrics of the hit, both faces counted.
fn intersect(origin: Vec3, dir: Vec3, [a, b, c]: [Vec3; 3]) -> Option<(f32, Vec3)> {
    let (e1, e2) = (b - a, c - a);
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let inv = 1.0 / det;
    let s = origin - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = dir.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some((e2.dot(q) * inv, Vec3::new(1.0 - u - v, u, v)))
}

/// The renderer's per-vertex frame of vertex `i`: unit normal, tangent perpendicular to it, and
/// handedness (`relief_core::shading::tbn`, the CPU mirror of the shader's `tangent_frame`).
fn vertex_frame(mesh: &Mesh, i: usize) -> (Vec3, Vec3, f32) {
    let m = tbn(mesh.normals[i], mesh.tangents[i]);
    (m.z_axis, m.x_axis, if mesh.tangents[i].w < 0.0 { -1.0 } else { 1.0 })
}

/// The per-fragment frame at barycentrics `b` of a triangle with vertex frames `f`: the
/// interpolated normal and tangent rebuilt orthonormal, as the fragment stage does. Columns
/// (T, B, N).
fn texel_frame(f: [(Vec3, Vec3, f32); 3], b: Vec3) -> Mat3 {
    let n = f[0].0 * b.x + f[1].0 * b.y + f[2].0 * b.z;
    let t = f[0].1 * b.x + f[1].1 * b.y + f[2].1 * b.z;
    let w = f[0].2 * b.x + f[1].2 * b.y + f[2].2 * b.z;
    tbn(n, t.extend(w))
}

/// Bakes `high` onto `low`'s UV layout. `progress(done, total)` is called as rows finish, from
/// the worker threads.
pub fn bake(
    high: &Mesh,
    low: &Mesh,
    options: &BakeOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Baked, BakeError> {
    let (w, h) = (options.width, options.height);
    if w == 0 || h == 0 || w > 16_384 || h > 16_384 {
        return Err(BakeError::Size { width: w, height: h });
    }
    if low.uvs.is_empty() {
        return Err(BakeError::NoUvs);
    }
    high.validate().map_err(|source| BakeError::Mesh { which: "high", source })?;
    low.validate().map_err(|source| BakeError::Mesh { which: "low", source })?;
    if high.indices.is_empty() {
        return Err(BakeError::EmptyHigh);
    }
    let mut low = low.clone();
    if low.normals.is_empty() {
        low.normals = relief_core::normals::smooth_normals(&low.positions, &low.indices);
    }
    if low.tangents.is_empty() {
        generate_tangents(&mut low, TangentMethod::MikkTSpace)
            .map_err(|source| BakeError::Mesh { which: "low", source })?;
    }
    let high_normals = if high.normals.is_empty() {
        relief_core::normals::smooth_normals(&high.positions, &high.indices)
    } else {
        high.normals.clone()
    };
    let (lo, hi) =
        low.positions.iter().fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(a, b), p| (a.min(*p), b.max(*p)));
    let reach = options.max_distance.unwrap_or_else(|| 0.05 * (hi - lo).length()).max(1e-6);

    let mut triangles: Vec<Triangle> = high
        .indices
        .chunks_exact(3)
        .enumerate()
        .map(|(index, t)| Triangle { corners: [0, 1, 2].map(|k| high.positions[t[k] as usize]), index, node: 0 })
        .collect();
    let bvh = Bvh::build(&mut triangles);

    // Per vertex of the low mesh, the renderer's vertex-stage frame.
    let frames: Vec<(Vec3, Vec3, f32)> = (0..low.positions.len()).map(|i| vertex_frame(&low, i)).collect();

    // Which low triangle covers each texel centre (the last one wins where UV triangles overlap).
    let mut owner = vec![(u32::MAX, Vec3::ZERO); (w * h) as usize];
    for (ti, t) in low.indices.chunks_exact(3).enumerate() {
        let uv = [0, 1, 2].map(|k| low.uvs[t[k] as usize] * Vec2::new(w as f32, h as f32));
        let min = uv[0].min(uv[1]).min(uv[2]).floor().max(Vec2::ZERO);
        let max = uv[0].max(uv[1]).max(uv[2]).ceil().min(Vec2::new(w as f32, h as f32));
        let area = (uv[1] - uv[0]).perp_dot(uv[2] - uv[0]);
        if area.abs() < 1e-12 {
            continue;
        }
        for y in min.y as u32..max.y as u32 {
            for x in min.x as u32..max.x as u32 {
                let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let b = Vec3::new(
                    (uv[1] - p).perp_dot(uv[2] - p) / area,
                    (uv[2] - p).perp_dot(uv[0] - p) / area,
                    (uv[0] - p).perp_dot(uv[1] - p) / area,
                );
                if b.min_element() >= -1e-6 {
                    owner[(y * w + x) as usize] = (ti as u32, b);
                }
            }
        }
    }

    struct Texel {
        tangent: Vec3,
        object: Vec3,
        distance: Option<f32>,
    }
    let rows_done = std::sync::atomic::AtomicUsize::new(0);
    let threads = if options.threads == 0 { relief_core::parallel::available_threads() } else { options.threads };
    let chunk_rows = (h as usize).div_ceil(threads.max(1));
    let bake_row = |y: u32| -> Vec<Option<Texel>> {
        (0..w)
            .map(|x| {
                let (ti, b) = owner[(y * w + x) as usize];
                if ti == u32::MAX {
                    return None;
                }
                let idx = &low.indices[ti as usize * 3..ti as usize * 3 + 3];
                let frame = texel_frame([0, 1, 2].map(|k| frames[idx[k] as usize]), b);
                let (t, bitangent, n) = (frame.x_axis, frame.y_axis, frame.z_axis);
                let point = low.positions[idx[0] as usize] * b.x
                    + low.positions[idx[1] as usize] * b.y
                    + low.positions[idx[2] as usize] * b.z;
                // From the outside of the search shell inwards: the first surface met is the one
                // a viewer outside sees.
                let origin = point + n * reach;
                let dir = -n;
                // The BVH's slab test multiplies by 1/direction: an exactly-zero component gives
                // 0 · ∞ = NaN, and a miss, whenever the origin lies on a box's face (a texel
                // centre on a grid line of the high mesh). A tiny component of the same sign
                // keeps the test exact in every other case; the hit itself uses `dir` as it is.
                let nudge = |c: f32| if c == 0.0 { 1e-30f32.copysign(c) } else { c };
                let ray = Ray::new(
                    Point3::new(origin.x, origin.y, origin.z),
                    Vector3::new(nudge(dir.x), nudge(dir.y), nudge(dir.z)),
                );
                let mut best: Option<(f32, usize, Vec3)> = None;
                for tri in bvh.traverse(&ray, &triangles) {
                    if let Some((d, bary)) = intersect(origin, dir, tri.corners)
                        && (0.0..=2.0 * reach).contains(&d)
                        && best.is_none_or(|(bd, _, _)| d < bd)
                    {
                        best = Some((d, tri.index, bary));
                    }
                }
                let Some((d, hit, bary)) = best else {
                    return Some(Texel { tangent: Vec3::Z, object: n, distance: None });
                };
                let hidx = &high.indices[hit * 3..hit * 3 + 3];
                let hn = (high_normals[hidx[0] as usize] * bary.x
                    + high_normals[hidx[1] as usize] * bary.y
                    + high_normals[hidx[2] as usize] * bary.z)
                    .normalize_or(n);
                let tangent = Vec3::new(hn.dot(t), hn.dot(bitangent), hn.dot(n));
                Some(Texel { tangent, object: hn, distance: Some(reach - d) })
            })
            .collect()
    };
    let chunks = relief_core::parallel::run_chunks(threads.max(1), |c| {
        let start = (c * chunk_rows) as u32;
        let end = ((c + 1) * chunk_rows).min(h as usize) as u32;
        (start..end.max(start))
            .map(|y| {
                let row = bake_row(y);
                let done = rows_done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                progress(done, h as usize);
                row
            })
            .collect::<Vec<_>>()
    });
    let texels: Vec<Option<Texel>> = chunks.into_iter().flatten().flatten().collect();

    let covered = texels.iter().filter(|t| t.is_some()).count();
    let missed = texels.iter().filter(|t| t.as_ref().is_some_and(|t| t.distance.is_none())).count();
    let (dmin, dmax) = texels
        .iter()
        .filter_map(|t| t.as_ref().and_then(|t| t.distance))
        .fold((f32::MAX, f32::MIN), |(a, b), d| (a.min(d), b.max(d)));
    let (dmin, dmax) = if dmin <= dmax { (dmin, dmax) } else { (0.0, 0.0) };
    let scale = (dmax - dmin).max(1e-9);

    let mut filled: Vec<Option<(Vec3, Vec3, f32)>> = texels
        .iter()
        .map(|t| t.as_ref().map(|t| (t.tangent, t.object, t.distance.map_or(0.0, |d| (d - dmin) / scale))))
        .collect();
    pad(&mut filled, w, h, options.padding);

    let mut tangent_rgba = Vec::with_capacity(filled.len() * 4);
    let mut object_rgba = Vec::with_capacity(filled.len() * 4);
    let mut height_rgba = Vec::with_capacity(filled.len() * 4);
    let surface = ((0.0 - dmin) / scale).clamp(0.0, 1.0);
    for t in &filled {
        let (tn, on, hv) = t.unwrap_or((Vec3::Z, Vec3::Z, surface));
        tangent_rgba.extend_from_slice(&encode_normal_rgba8(tn.normalize_or(Vec3::Z)));
        object_rgba.extend_from_slice(&encode_normal_rgba8(on.normalize_or(Vec3::Z)));
        let g = (hv.clamp(0.0, 1.0) * 255.0).round() as u8;
        height_rgba.extend_from_slice(&[g, g, g, 255]);
    }
    let texture =
        |rgba8| Texture::new(w, h, rgba8, ColorSpace::Linear).map_err(|_| BakeError::Size { width: w, height: h });
    Ok(Baked {
        tangent_normals: texture(tangent_rgba)?,
        object_normals: texture(object_rgba)?,
        heights: texture(height_rgba)?,
        height_scale: dmax - dmin,
        height_min: dmin,
        covered,
        missed,
    })
}

/// Grows every island by `rings` texels, each new texel the average of its filled neighbours.
fn pad(texels: &mut [Option<(Vec3, Vec3, f32)>], w: u32, h: u32, rings: u32) {
    for _ in 0..rings {
        let before = texels.to_vec();
        for y in 0..h as i64 {
            for x in 0..w as i64 {
                if before[(y * w as i64 + x) as usize].is_some() {
                    continue;
                }
                let mut sum = (Vec3::ZERO, Vec3::ZERO, 0.0, 0u32);
                for (dx, dy) in [(-1, 0), (1, 0), (0, -1), (0, 1)] {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    if let Some((a, b, c)) = before[(ny * w as i64 + nx) as usize] {
                        sum = (sum.0 + a, sum.1 + b, sum.2 + c, sum.3 + 1);
                    }
                }
                if sum.3 > 0 {
                    let k = sum.3 as f32;
                    texels[(y * w as i64 + x) as usize] = Some((sum.0 / k, sum.1 / k, sum.2 / k));
                }
            }
        }
    }
}

/// Decodes a tangent-space texel (already mapped to −1..1) at barycentrics `bary` of `triangle`
/// of the low mesh back to object space with the renderer's frame: the inverse of what [`bake`]
/// wrote, for tests and tools. The mesh needs normals and tangents.
pub fn decode_at(low: &Mesh, triangle: usize, bary: Vec3, texel: Vec3) -> Vec3 {
    let idx = &low.indices[triangle * 3..triangle * 3 + 3];
    let frame = texel_frame([0, 1, 2].map(|k| vertex_frame(low, idx[k] as usize)), bary);
    (frame * texel).normalize_or(frame.z_axis)
}
