//! Clustered light culling (Olsson, Billeter and Assarsson, HPG 2012): the view frustum is cut into
//! screen tiles × exponential depth slices, and each cluster lists the lights whose range reaches
//! into it. Shaders then loop over a cluster's list instead of every light, so the cost of a pixel
//! grows with the lights that touch it. Assignment is conservative: a light is listed in every
//! cluster that any point within its range projects into (bounds are padded so that rounding in the
//! shader's cluster lookup cannot fall outside them). Lights without a range (directional, or no
//! distance terms) are listed everywhere.
//!
//! This module is the reference assignment, used by the renderer and by tests as the oracle; its
//! shader twins are relief-render's `cull/cluster_cull.wgsl` (the compute assignment) and
//! `shader/light_list.wgsl` (the lookup).

use glam::{Mat4, UVec3, Vec3, Vec4Swizzles};

use crate::{Light, LightKind};

/// Screen-tile side in pixels for targets up to about 2048×2048; larger targets double it (see
/// [`MAX_TILES_PER_SLICE`]).
pub const TILE_PX: u32 = 16;
/// Depth slices between the near and far planes.
pub const SLICES: u32 = 32;
/// The most tiles one depth slice may have. The compute culling runs one invocation per (light,
/// slice) and loops over the slice's tiles that the light covers, so this bounds the iterations of
/// any one invocation. Mesa's software rasterisers (llvmpipe for GL, lavapipe for Vulkan) end every
/// loop of an invocation after [`SHADER_LOOP_BUDGET`] iterations in total, silently: before this
/// bound, one invocation per light walked every cluster of a 1920×1080 grid (261,120) and the lists
/// stopped after the first 65,535, so a light covering the view vanished from all deeper clusters.
/// A larger target gets larger tiles instead of more of them.
pub const MAX_TILES_PER_SLICE: u32 = 16_384;
/// Loop iterations, all loops of one shader invocation together, after which Mesa's gallivm
/// (llvmpipe, lavapipe) stops looping without an error (`LP_MAX_TGSI_LOOP_ITERATIONS`).
pub const SHADER_LOOP_BUDGET: u32 = 65_535;

/// The cluster grid of one render target and depth range: `tiles_x × tiles_y` screen tiles of
/// `tile_px` pixels (tile (0, 0) at the top-left), times `slices` depth slices spaced
/// exponentially from `near` to `far`. Cluster coordinates are `UVec3(tile x, tile y, slice)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClusterGrid {
    /// Tile columns: `width / tile_px`, rounded up.
    pub tiles_x: u32,
    /// Tile rows: `height / tile_px`, rounded up.
    pub tiles_y: u32,
    /// Depth slices between `near` and `far`, [`SLICES`].
    pub slices: u32,
    /// Tile side in pixels: [`TILE_PX`], doubled until one slice has at most
    /// [`MAX_TILES_PER_SLICE`] tiles.
    pub tile_px: u32,
    /// View depth (distance along −Z) where slice 0 begins, in scene units; at least 1e-4.
    pub near: f32,
    /// View depth where the last slice ends, in scene units; always beyond `near`.
    pub far: f32,
    /// Target width in pixels.
    pub width: u32,
    /// Target height in pixels.
    pub height: u32,
}

/// Inclusive cluster ranges on each axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ClusterBounds {
    /// First cluster on each axis (tile x, tile y, slice).
    pub min: UVec3,
    /// Last cluster on each axis, included.
    pub max: UVec3,
}

impl ClusterBounds {
    /// How many clusters the box covers.
    pub fn cluster_count(&self) -> usize {
        let d = self.max - self.min + UVec3::ONE;
        (d.x * d.y * d.z) as usize
    }
}

/// For each cluster `(offset, count)` into `indices`, which holds light indices.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClusterLists {
    /// One `[offset, count]` per cluster, in [`ClusterGrid::index`] order.
    pub headers: Vec<[u32; 2]>,
    /// Indices into the light slice given to [`ClusterGrid::assign`], the lists back to back.
    pub indices: Vec<u32>,
}

impl ClusterGrid {
    /// The grid for a `width × height` pixel target whose view depths run from `near` to `far`
    /// (scene units). `near` is clamped to at least 1e-4 and `far` to just beyond `near`, so a
    /// degenerate range still gives a usable grid.
    pub fn new(width: u32, height: u32, near: f32, far: f32) -> Self {
        let near = near.max(1e-4);
        let tiles = |px: u32| (width.div_ceil(px).max(1), height.div_ceil(px).max(1));
        let mut tile_px = TILE_PX;
        // Ends by 2³¹ px at the latest, where even u32::MAX × u32::MAX is 2 × 2 tiles.
        while u64::from(tiles(tile_px).0) * u64::from(tiles(tile_px).1) > u64::from(MAX_TILES_PER_SLICE) {
            tile_px *= 2;
        }
        let (tiles_x, tiles_y) = tiles(tile_px);
        Self { tiles_x, tiles_y, slices: SLICES, tile_px, near, far: far.max(near * 1.001), width, height }
    }

    /// Clusters in the grid: `tiles_x × tiles_y × slices`.
    pub fn count(&self) -> usize {
        (self.tiles_x * self.tiles_y * self.slices) as usize
    }

    /// The linear index of cluster `c` (x fastest, then y, then slice), as the shader computes it.
    pub fn index(&self, c: UVec3) -> usize {
        ((c.z * self.tiles_y + c.y) * self.tiles_x + c.x) as usize
    }

    /// `slices / ln(far / near)`: the factor the shader multiplies `ln(depth / near)` by.
    pub fn slice_scale(&self) -> f32 {
        self.slices as f32 / (self.far / self.near).ln()
    }

    /// The slice of a view-space depth (distance along −Z), clamped to the grid.
    pub fn slice_of_depth(&self, depth: f32) -> u32 {
        if depth <= self.near {
            return 0;
        }
        let s = ((depth / self.near).ln() * self.slice_scale()).floor();
        (s.max(0.0) as u32).min(self.slices - 1)
    }

    /// The cluster a pixel centre at `pixel` (x right, y down, in pixels) and view depth falls in.
    pub fn cluster_of(&self, pixel: glam::Vec2, depth: f32) -> UVec3 {
        let x = ((pixel.x / self.tile_px as f32).floor().max(0.0) as u32).min(self.tiles_x - 1);
        let y = ((pixel.y / self.tile_px as f32).floor().max(0.0) as u32).min(self.tiles_y - 1);
        UVec3::new(x, y, self.slice_of_depth(depth))
    }

    fn full(&self) -> ClusterBounds {
        ClusterBounds { min: UVec3::ZERO, max: UVec3::new(self.tiles_x - 1, self.tiles_y - 1, self.slices - 1) }
    }

    /// The clusters a light can reach, or `None` when its range lies entirely outside the view.
    pub fn light_bounds(&self, light: &Light, view_from_world: Mat4, clip_from_view: Mat4) -> Option<ClusterBounds> {
        let (position, range) = match (light.kind, light.range()) {
            (LightKind::Directional { .. }, _) | (_, None) => return Some(self.full()),
            (LightKind::Point { position, .. } | LightKind::Spot { position, .. }, Some(r)) => (position, r),
        };
        if range <= 0.0 {
            return None;
        }
        let c = view_from_world.transform_point3(position);
        let depth = -c.z;
        // A 1 % margin on depth and one pixel on screen absorb the shader's rounding.
        let (d_min, d_max) = ((depth - range) * 0.99, (depth + range) * 1.01);
        if d_max < self.near || d_min > self.far {
            return None;
        }
        let z0 = self.slice_of_depth(d_min);
        let z1 = self.slice_of_depth(d_max);
        let (x0, x1, y0, y1) = if d_min <= self.near {
            // The sphere crosses the near plane: its projection is unbounded; take the whole screen.
            (0, self.tiles_x - 1, 0, self.tiles_y - 1)
        } else {
            let (mut lo, mut hi) = (glam::Vec2::splat(f32::MAX), glam::Vec2::splat(f32::MIN));
            for corner in 0..8 {
                let offset = Vec3::new(
                    if corner & 1 == 0 { -range } else { range },
                    if corner & 2 == 0 { -range } else { range },
                    if corner & 4 == 0 { -range } else { range },
                );
                let clip = clip_from_view * (c + offset).extend(1.0);
                let ndc = clip.xy() / clip.w;
                let pixel =
                    glam::Vec2::new((ndc.x * 0.5 + 0.5) * self.width as f32, (0.5 - ndc.y * 0.5) * self.height as f32);
                lo = lo.min(pixel);
                hi = hi.max(pixel);
            }
            let (lo, hi) = (lo - 1.0, hi + 1.0);
            if hi.x < 0.0 || hi.y < 0.0 || lo.x > self.width as f32 || lo.y > self.height as f32 {
                return None;
            }
            let tile = |v: f32, n: u32| ((v / self.tile_px as f32).floor().max(0.0) as u32).min(n - 1);
            (tile(lo.x, self.tiles_x), tile(hi.x, self.tiles_x), tile(lo.y, self.tiles_y), tile(hi.y, self.tiles_y))
        };
        Some(ClusterBounds { min: UVec3::new(x0, y0, z0), max: UVec3::new(x1, y1, z1) })
    }

    /// View-space bounding box of every cluster, padded by 2 % of its size so a fragment the
    /// shader rounds into a neighbouring cluster is still inside.
    pub fn cluster_aabbs(&self, clip_from_view: Mat4) -> Vec<(Vec3, Vec3)> {
        let view_from_clip = clip_from_view.inverse();
        let ndc_z = |depth: f32| clip_from_view.project_point3(Vec3::new(0.0, 0.0, -depth)).z;
        let mut out = Vec::with_capacity(self.count());
        for z in 0..self.slices {
            let d0 = self.near * (self.far / self.near).powf(z as f32 / self.slices as f32);
            let d1 = self.near * (self.far / self.near).powf((z + 1) as f32 / self.slices as f32);
            let (z0, z1) = (ndc_z(d0), ndc_z(d1));
            for y in 0..self.tiles_y {
                for x in 0..self.tiles_x {
                    let px = |t: u32| (t * self.tile_px) as f32 / self.width as f32 * 2.0 - 1.0;
                    let py = |t: u32| 1.0 - (t * self.tile_px) as f32 / self.height as f32 * 2.0;
                    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
                    for (nx, ny, nz) in [
                        (px(x), py(y), z0),
                        (px(x + 1), py(y), z0),
                        (px(x), py(y + 1), z0),
                        (px(x + 1), py(y + 1), z0),
                        (px(x), py(y), z1),
                        (px(x + 1), py(y), z1),
                        (px(x), py(y + 1), z1),
                        (px(x + 1), py(y + 1), z1),
                    ] {
                        let p = view_from_clip.project_point3(Vec3::new(nx, ny, nz));
                        lo = lo.min(p);
                        hi = hi.max(p);
                    }
                    let pad = (hi - lo) * 0.02;
                    out.push((lo - pad, hi + pad));
                }
            }
        }
        out
    }

    /// Every cluster's light list, in light order. Each light is tested against the boxes of the
    /// clusters its screen and depth bounds cover, so a small light in a deep cluster is listed only
    /// where its sphere actually reaches. O(lights + clusters + tests).
    pub fn assign(&self, lights: &[Light], view_from_world: Mat4, clip_from_view: Mat4) -> ClusterLists {
        self.assign_with(&self.cluster_aabbs(clip_from_view), lights, view_from_world, clip_from_view)
    }

    /// [`assign`](Self::assign) with the cluster boxes computed once by
    /// [`cluster_aabbs`](Self::cluster_aabbs) for this grid and projection (they only change when
    /// the target size or the projection does, so renderers keep them between frames).
    pub fn assign_with(
        &self,
        aabbs: &[(Vec3, Vec3)],
        lights: &[Light],
        view_from_world: Mat4,
        clip_from_view: Mat4,
    ) -> ClusterLists {
        debug_assert_eq!(aabbs.len(), self.count(), "cluster boxes belong to another grid");
        let spheres: Vec<Option<(Vec3, f32)>> = lights
            .iter()
            .map(|l| match (l.kind, l.range()) {
                (LightKind::Point { position, .. } | LightKind::Spot { position, .. }, Some(r)) => {
                    Some((view_from_world.transform_point3(position), r * 1.01))
                }
                _ => None,
            })
            .collect();
        let bounds: Vec<Option<ClusterBounds>> =
            lights.iter().map(|l| self.light_bounds(l, view_from_world, clip_from_view)).collect();
        let mut counts = vec![0u32; self.count()];
        let each = |i: usize, b: &ClusterBounds, f: &mut dyn FnMut(usize)| {
            for z in b.min.z..=b.max.z {
                for y in b.min.y..=b.max.y {
                    for x in b.min.x..=b.max.x {
                        let c = self.index(UVec3::new(x, y, z));
                        if let Some((center, radius)) = spheres[i] {
                            let (lo, hi) = aabbs[c];
                            if center.clamp(lo, hi).distance_squared(center) > radius * radius {
                                continue;
                            }
                        }
                        f(c);
                    }
                }
            }
        };
        for (i, b) in bounds.iter().enumerate() {
            if let Some(b) = b {
                each(i, b, &mut |c| counts[c] += 1);
            }
        }
        let mut headers = Vec::with_capacity(counts.len());
        let mut offset = 0u32;
        for &n in &counts {
            headers.push([offset, 0]);
            offset += n;
        }
        let mut indices = vec![0u32; offset as usize];
        for (i, b) in bounds.iter().enumerate() {
            if let Some(b) = b {
                each(i, b, &mut |c| {
                    let h = &mut headers[c];
                    indices[(h[0] + h[1]) as usize] = i as u32;
                    h[1] += 1;
                });
            }
        }
        ClusterLists { headers, indices }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Attenuation, Camera};

    fn camera() -> Camera {
        Camera { position: Vec3::new(0.0, 1.0, 6.0), target: Vec3::ZERO, ..Camera::default() }
    }

    #[test]
    fn slices_are_exponential_and_cover_near_to_far() {
        let grid = ClusterGrid::new(1920, 1080, 0.1, 100.0);
        assert_eq!((grid.tiles_x, grid.tiles_y, grid.slices), (120, 68, 32));
        assert_eq!(grid.slice_of_depth(0.05), 0);
        assert_eq!(grid.slice_of_depth(0.1001), 0);
        assert_eq!(grid.slice_of_depth(99.9), 31);
        assert_eq!(grid.slice_of_depth(1000.0), 31);
        // Slice boundaries at near·(far/near)^(k/slices): k = 16 is √(near·far) = √10.
        assert_eq!(grid.slice_of_depth(10f32.sqrt() * 1.001), 16);
        assert_eq!(grid.slice_of_depth(10f32.sqrt() * 0.999), 15);
    }

    #[test]
    fn tiles_grow_exactly_where_a_slice_would_pass_its_tile_budget() {
        // 2048² at 16 px is 128 × 128 = 16,384 tiles: at the budget, kept.
        let edge = ClusterGrid::new(2048, 2048, 0.1, 50.0);
        assert_eq!((edge.tile_px, edge.tiles_x * edge.tiles_y), (16, MAX_TILES_PER_SLICE));
        // One pixel more adds a row of tiles: over it, so the tiles double.
        let over = ClusterGrid::new(2048, 2049, 0.1, 50.0);
        assert_eq!((over.tile_px, over.tiles_x, over.tiles_y), (32, 64, 65));
        for (w, h) in [(1, 1), (16384, 16384), (u32::MAX, u32::MAX), (u32::MAX, 1)] {
            let g = ClusterGrid::new(w, h, 0.1, 50.0);
            assert!(g.tiles_x * g.tiles_y <= MAX_TILES_PER_SLICE, "{w}×{h}");
            assert!(u64::from(g.tiles_x) * u64::from(g.tile_px) >= u64::from(w), "{w}×{h}: tiles cover the width");
        }
    }

    /// Conservative: every sample point within a light's range lies in a cluster that lists it.
    #[test]
    fn assignment_is_conservative_for_points_within_range() {
        let cam = camera();
        let (w, h) = (640, 360);
        let grid = ClusterGrid::new(w, h, 0.1, 50.0);
        let view_from_world = cam.view_from_world();
        let clip_from_view = cam.clip_from_view(w as f32 / h as f32);
        let clip_from_world = clip_from_view * view_from_world;
        let lights: Vec<Light> = (0..40)
            .map(|i| {
                let a = i as f32 * 0.7;
                Light::point(Vec3::new(3.0 * a.cos(), 0.5 * (i % 5) as f32 - 0.5, 3.0 * a.sin()), Vec3::splat(0.05))
                    .with_attenuation(Attenuation { constant: 1.0, linear: 0.5, quadratic: 1.5 })
            })
            .collect();
        let lists = grid.assign(&lights, view_from_world, clip_from_view);
        let mut checked = 0;
        for (i, light) in lights.iter().enumerate() {
            let LightKind::Point { position, .. } = light.kind else { unreachable!() };
            let r = light.range().unwrap();
            for s in 0..400 {
                // Points on shells inside the range, in a fixed spiral.
                let t = s as f32 / 400.0;
                let (theta, phi) = (t * 37.0, (1.0 - 2.0 * t).acos());
                let dir = Vec3::new(phi.sin() * theta.cos(), phi.sin() * theta.sin(), phi.cos());
                let p = position + dir * r * (0.2 + 0.79 * ((s % 7) as f32 / 6.0));
                let clip = clip_from_world * p.extend(1.0);
                if clip.w <= 0.0 {
                    continue;
                }
                let ndc = clip.xyz() / clip.w;
                if ndc.x.abs() >= 1.0 || ndc.y.abs() >= 1.0 || ndc.z < 0.0 || ndc.z > 1.0 {
                    continue;
                }
                let pixel = glam::Vec2::new((ndc.x * 0.5 + 0.5) * w as f32, (0.5 - ndc.y * 0.5) * h as f32);
                let depth = -view_from_world.transform_point3(p).z;
                let c = grid.index(grid.cluster_of(pixel, depth));
                let [offset, count] = lists.headers[c];
                let listed = &lists.indices[offset as usize..(offset + count) as usize];
                assert!(listed.contains(&(i as u32)), "light {i} missing from cluster {c} for point {p}");
                checked += 1;
            }
        }
        assert!(checked > 2000, "enough points were visible to mean something ({checked})");
        // And culling culls: far fewer entries than lights × clusters.
        assert!(lists.indices.len() < lights.len() * grid.count() / 4, "{} entries", lists.indices.len());
    }

    #[test]
    fn lights_without_range_are_everywhere_and_offscreen_lights_nowhere() {
        let cam = camera();
        let grid = ClusterGrid::new(320, 180, 0.1, 50.0);
        let (v, p) = (cam.view_from_world(), cam.clip_from_view(16.0 / 9.0));
        let sun = Light::directional(Vec3::NEG_Y, Vec3::ONE);
        assert_eq!(grid.light_bounds(&sun, v, p).unwrap().cluster_count(), grid.count());
        let behind = Light::point(Vec3::new(0.0, 1.0, 30.0), Vec3::splat(0.1)).with_attenuation(Attenuation {
            constant: 1.0,
            linear: 1.0,
            quadratic: 1.0,
        });
        assert_eq!(grid.light_bounds(&behind, v, p), None);
        let lists = grid.assign(&[sun, behind], v, p);
        assert!(lists.headers.iter().all(|h| h[1] == 1));
        assert!(lists.indices.iter().all(|&i| i == 0));
    }
}
