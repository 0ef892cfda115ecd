//! The parallax family's optional per-material features on the GPU (issue 13): self-shadowing
//! against the height field, checked against the shadow a ridge casts by plain geometry, and the
//! depth offset, checked against the same relief as displaced geometry cut by a plane. Every
//! comparison runs in every frame kind (forward, forward+ and deferred, both normal-mapping
//! paths) on each backend present, and each has a counterpart that must fail.

#![allow(clippy::unwrap_used)]

mod common;

use glam::{Mat4, Vec2, Vec3};
use relief_core::heightmap::HeightField;
use relief_core::light::{Attenuation, LightKind};
use relief_core::scene::{Object, Scene};
use relief_core::texture::{ColorSpace, Filter, Texture};
use relief_core::{Camera, Light, Material, Projection, SurfaceDetail, primitives};
use relief_render::{FrameOptions, GpuContext, NormalPath, OffscreenTarget, Pipeline, RenderTarget, Renderer};

const SIZE: u32 = 128;
const TEXELS: u32 = 128;

/// Every frame kind: (pipeline, normal path, light culling).
const FRAMES: [(Pipeline, NormalPath, bool); 6] = [
    (Pipeline::Forward, NormalPath::TangentSpace, false),
    (Pipeline::Forward, NormalPath::WorldSpace, false),
    (Pipeline::Forward, NormalPath::TangentSpace, true),
    (Pipeline::Forward, NormalPath::WorldSpace, true),
    (Pipeline::Deferred, NormalPath::WorldSpace, false),
    (Pipeline::Deferred, NormalPath::WorldSpace, true),
];

fn height_texture(h: &HeightField) -> Texture {
    let rgba = h.data.iter().flat_map(|&v| [(v.clamp(0.0, 1.0) * 255.0).round() as u8, 0, 0, 255]).collect();
    let mut t = Texture::new(h.width, h.height, rgba, ColorSpace::Linear).unwrap();
    t.filter = Filter::Linear;
    t.mipmaps = false;
    t
}

fn render(
    ctx: &GpuContext,
    scene: &Scene,
    (pipeline, normal_path, culling): (Pipeline, NormalPath, bool),
) -> image::RgbaImage {
    let target = OffscreenTarget::new(ctx, SIZE, SIZE, 1).unwrap();
    let mut renderer = Renderer::new(ctx, target.format(), 1);
    let mut gpu = renderer.upload(ctx, scene).unwrap();
    let options = FrameOptions { pipeline, normal_path, culling, clear_color: Vec3::ZERO, ..FrameOptions::default() };
    renderer.render(ctx, &mut gpu, scene, &target, &options).unwrap();
    target.read_rgba8(ctx).unwrap()
}

fn save(name: &str, images: &[&image::RgbaImage]) {
    for (i, image) in images.iter().enumerate() {
        let _ = image.save(common::artifact_dir().join(format!("{name}-{i}.png")));
    }
}

// ---------------------------------------------------------------------------------------------
// Self-shadowing

/// Texel columns at full height; every other texel is at the bottom. Bilinear filtering ramps
/// down over the next texel, so the ridge's top ends at the centre of the last full column.
const RIDGE: std::ops::Range<u32> = 40..52;
const RIDGE_DEPTH: f32 = 0.15;
/// The light's elevation above the quad, radians: grazing, so the shadow is 26 texels long.
const ELEVATION: f32 = 0.35;
/// The camera's distance above the quad: far, so rays are within 7° of the normal, and with the
/// field of view that puts the quad's top exactly on the 128 × 128 pixels.
const CAMERA_HEIGHT: f32 = 6.0;

fn ridge() -> HeightField {
    HeightField::new(TEXELS, TEXELS, |x, _| if RIDGE.contains(&x) { 1.0 } else { 0.0 })
}

fn overhead_camera() -> Camera {
    Camera {
        position: Vec3::new(0.0, 0.0, CAMERA_HEIGHT),
        target: Vec3::ZERO,
        up: Vec3::Y,
        projection: Projection::Perspective { fov_y: 2.0 * (1.0 / CAMERA_HEIGHT).atan(), near: 0.5, far: 20.0 },
    }
}

/// The three kinds of light, all low over the quad on its −x side, so the ridge (along y) shades
/// the floor on its +x side. The point and spot lights are 20 units off, so their direction
/// varies a few degrees across the quad; a fourth, a point light 2.5 units off, is near enough
/// that the floor (where the shadow falls) sees it 4° higher than the quad's top does, a shadow
/// 5 pixels shorter.
fn grazing_lights() -> [(&'static str, Light); 4] {
    let towards_light = Vec3::new(-ELEVATION.cos(), 0.0, ELEVATION.sin());
    let position = towards_light * 20.0;
    let point = Light {
        kind: LightKind::Point { position, attenuation: Attenuation::NONE },
        ..Light::point(position, Vec3::ONE)
    };
    let spot = Light {
        kind: LightKind::Spot {
            position,
            direction: -position,
            attenuation: Attenuation::NONE,
            inner_angle: 0.2,
            outer_angle: 0.3,
        },
        ..point
    };
    let near = towards_light * 2.5;
    let near = Light { kind: LightKind::Point { position: near, attenuation: Attenuation::NONE }, ..point };
    [
        ("directional", Light::directional(-towards_light, Vec3::ONE)),
        ("point", point),
        ("spot", spot),
        ("near point", near),
    ]
}

/// Where the view ray of pixel (px, py) meets the floor (the bottom of the relief), world space.
fn floor_point(px: u32, py: u32) -> Vec3 {
    let ndc = Vec2::new((px as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0, 1.0 - (py as f32 + 0.5) / SIZE as f32 * 2.0);
    // The ray passes the quad's plane at (ndc, 0) and keeps going, CAMERA_HEIGHT down per ndc.
    let top = ndc.extend(0.0);
    let along = (top - overhead_camera().position) / CAMERA_HEIGHT;
    top + along * RIDGE_DEPTH
}

/// x of the ridge top's far edge (+x side), world space: the centre of its last full column.
fn ridge_edge_x() -> f32 {
    (RIDGE.end as f32 - 0.5) / TEXELS as f32 * 2.0 - 1.0
}

/// How far past the ridge's edge, in world units along x, the ridge's shadow reaches on the floor
/// at `floor`: the ray toward the light climbs the ridge's height over that distance.
fn shadow_reach(light: &Light, floor: Vec3) -> f32 {
    let to_light = match light.kind {
        LightKind::Directional { direction } => -direction.normalize(),
        LightKind::Point { position, .. } | LightKind::Spot { position, .. } => (position - floor).normalize(),
    };
    // Only x matters: the ridge is the same along y.
    RIDGE_DEPTH * -to_light.x / to_light.z
}

/// Pixels whose floor point lies this far (world units) from an edge of the analytic shadow are
/// left out of both sets: the ramp of the bilinear ridge and the penumbra, about a texel each.
const MARGIN: f32 = 3.0 / 64.0;

fn shadow_scene(light: Light, shadows: bool, detail: SurfaceDetail) -> Scene {
    let material = Material {
        diffuse: Vec3::splat(0.7),
        specular: Vec3::splat(0.2),
        shininess: 16.0,
        height_texture: Some(0),
        height_scale: RIDGE_DEPTH,
        surface_detail: detail,
        parallax_shadows: shadows,
        ..Material::default()
    };
    Scene {
        meshes: vec![primitives::quad(2.0, 2.0).into()],
        textures: vec![height_texture(&ridge()).into()],
        materials: vec![material],
        objects: vec![Object::new(0, 0, Mat4::IDENTITY)],
        lights: vec![light.with_ambient(0.05)],
        camera: overhead_camera(),
    }
}

#[test]
fn parallax_self_shadowing_darkens_the_ridges_analytic_shadow_and_nothing_else() {
    let methods = [SurfaceDetail::ParallaxOcclusion, SurfaceDetail::Relief, SurfaceDetail::ParallaxOffset];
    for (backend, ctx) in common::contexts() {
        for frame in FRAMES {
            for (kind, light) in grazing_lights() {
                for detail in methods {
                    let off = render(&ctx, &shadow_scene(light, false, detail), frame);
                    let on = render(&ctx, &shadow_scene(light, true, detail), frame);
                    let (mut inside, mut outside) = (Vec::new(), Vec::new());
                    // Per row: the analytic and the measured far end of the shadow, in pixels.
                    let (mut edge_error, mut rows) = (0.0f32, 0u32);
                    let ridge_start = (RIDGE.start as f32 + 0.5) / TEXELS as f32 * 2.0 - 1.0;
                    for py in 0..SIZE {
                        let mut measured_end = None;
                        let mut analytic_end = None;
                        for px in 0..SIZE {
                            let floor = floor_point(px, py);
                            let past = floor.x - ridge_edge_x();
                            let reach = shadow_reach(&light, floor);
                            let (a, b) = (off.get_pixel(px, py)[1], on.get_pixel(px, py)[1]);
                            if past > 0.0 && b + 20 < a {
                                measured_end = Some(px + 1);
                            }
                            if past > reach && analytic_end.is_none() {
                                analytic_end = Some(px);
                            }
                            // The ridge's top, the floor on the lit side and past the reach: unchanged.
                            let on_top = floor.x > ridge_start + MARGIN && past < -MARGIN;
                            let lit_floor = floor.x < ridge_start - MARGIN || past > reach + MARGIN;
                            if past > MARGIN && past < reach - MARGIN {
                                inside.push((a, b));
                            } else if on_top || lit_floor {
                                outside.push((a, b));
                            }
                        }
                        if let (Some(m), Some(e)) = (measured_end, analytic_end) {
                            edge_error += (m as f32 - e as f32).abs();
                            rows += 1;
                        }
                    }
                    let not_darker = inside.iter().filter(|&&(a, b)| b + 20 >= a).count();
                    let changed = outside.iter().filter(|&&(a, b)| a.abs_diff(b) > 2).count();
                    let largest_change = outside.iter().map(|&(a, b)| a.abs_diff(b)).max().unwrap_or(0);
                    let mean = |f: fn(&(u8, u8)) -> u8| {
                        inside.iter().map(|p| f32::from(f(p))).sum::<f32>() / inside.len() as f32
                    };
                    let (mean_lit, mean_shadow) = (mean(|p| p.0), mean(|p| p.1));
                    let mean_edge_error = edge_error / rows.max(1) as f32;
                    let what = format!("{backend:?} {frame:?} {kind} {}", detail.name());
                    eprintln!(
                        "{what}: {} pixels in the analytic shadow, {not_darker} not darker (green {mean_lit:.0} → \
                         {mean_shadow:.0}); {} outside, {changed} changed (largest {largest_change}); shadow's far \
                         edge off by {mean_edge_error:.2} px over {rows} rows",
                        inside.len(),
                        outside.len()
                    );
                    // Measured on GL and Vulkan, every frame kind and method: 0.00 px for the
                    // directional light; exactly 1.00 px for the point and spot lights, whose
                    // shadow ends one pixel past the analytic end on every row. A quarter pixel
                    // above each: a shadow that moves by a pixel on a quarter of the rows fails.
                    let max_edge_error = if kind == "directional" { 0.25 } else { 1.25 };
                    let ok = inside.len() > 2000
                        && not_darker == 0
                        && changed == 0
                        && rows == SIZE
                        && mean_edge_error <= max_edge_error;
                    if !ok {
                        save(&format!("parallax-shadow-{backend:?}-{kind}-{}", detail.name()), &[&off, &on]);
                    }
                    assert!(ok, "{what}: see above");
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Depth offset

/// A smooth relief in 0.125..0.875: two crossed sine ridges and a dome (as surface_detail.rs's).
fn relief() -> HeightField {
    let tau = std::f32::consts::TAU;
    HeightField::new(TEXELS, TEXELS, |x, row| {
        let (u, v) = ((x as f32 + 0.5) / TEXELS as f32, (row as f32 + 0.5) / TEXELS as f32);
        let ridges = 0.25 * (tau * 2.0 * u).sin() * (tau * 1.5 * v).cos();
        let dome = 0.25 * (1.0 - ((u - 0.5).powi(2) + (v - 0.5).powi(2)) * 4.0).max(0.0);
        0.5 + ridges + dome - 0.125
    })
}

const RELIEF_DEPTH: f32 = 0.4;

/// The relief on a 4 × 4 quad (so the view shows no edge of it) and a flat, opaque plane that
/// cuts it: tilted about x from 0.3 below the quad's top at one end to 0.1 below at the other,
/// inside the relief's 0.05..0.35. Both unlit, so a pixel is the plane's red or the relief's green.
fn cut_scene(detail: SurfaceDetail, depth_offset: bool) -> Scene {
    let relief_material = Material {
        diffuse: Vec3::new(0.0, 1.0, 0.0),
        unlit: true,
        height_texture: Some(0),
        height_scale: RELIEF_DEPTH,
        surface_detail: detail,
        parallax_depth_offset: depth_offset,
        displacement_levels: 7,
        ..Material::default()
    };
    let plane_material = Material { diffuse: Vec3::new(1.0, 0.0, 0.0), unlit: true, ..Material::default() };
    let tilt = (0.2f32 / 4.0).atan();
    let plane = Mat4::from_translation(Vec3::new(0.0, 0.0, -0.2)) * Mat4::from_rotation_x(tilt);
    Scene {
        meshes: vec![primitives::quad(4.0, 4.0).into()],
        textures: vec![height_texture(&relief()).into()],
        materials: vec![relief_material, plane_material],
        objects: vec![Object::new(0, 0, Mat4::IDENTITY), Object::new(0, 1, plane)],
        lights: vec![Light::point(Vec3::new(0.0, 0.0, 3.0), Vec3::ONE)],
        camera: Camera {
            position: Vec3::new(0.5, -1.3, 1.6),
            target: Vec3::new(0.0, 0.1, -0.2),
            up: Vec3::Z,
            projection: Projection::Perspective { fov_y: 1.0, near: 0.1, far: 10.0 },
        },
    }
}

/// Which pixels show the plane (red over green).
fn plane_mask(image: &image::RgbaImage) -> Vec<bool> {
    image.pixels().map(|p| p[0] > p[1]).collect()
}

#[test]
fn parallax_depth_offset_cuts_the_relief_where_displaced_geometry_is_cut() {
    let pixels = (SIZE * SIZE) as usize;
    for (backend, ctx) in common::contexts() {
        for frame in FRAMES {
            let truth_image = render(&ctx, &cut_scene(SurfaceDetail::Displacement, false), frame);
            let truth = plane_mask(&truth_image);
            let shown = truth.iter().filter(|&&p| p).count();
            for detail in [SurfaceDetail::ParallaxOcclusion, SurfaceDetail::Relief] {
                let mut report = Vec::new();
                let mut counts = Vec::new();
                let mut images = vec![truth_image.clone()];
                for offset in [true, false] {
                    let image = render(&ctx, &cut_scene(detail, offset), frame);
                    let mismatched = plane_mask(&image).iter().zip(&truth).filter(|(a, b)| a != b).count();
                    report.push(format!("depth offset {offset}: {mismatched} mismatched"));
                    counts.push(mismatched);
                    images.push(image);
                }
                let what = format!("{backend:?} {frame:?} {}", detail.name());
                eprintln!(
                    "{what}: displaced geometry shows the plane at {shown} of {pixels} pixels; {}",
                    report.join(", ")
                );
                // The oracle's triangles interpolate the heights linearly where the sampler
                // interpolates bilinearly, and the march stops within a layer, so pixels along the
                // cut may flip: at most 1 % of the picture (measured: 23 for occlusion, 34–35 for
                // relief mapping, of 16,384, on llvmpipe and lavapipe). Without the offset the
                // plane is hidden wherever displaced geometry shows it (about 6,000 pixels).
                let ok = shown > pixels / 5
                    && shown < pixels * 4 / 5
                    && counts[0] <= pixels / 100
                    && counts[1] >= pixels / 5;
                if !ok {
                    save(&format!("parallax-depth-{backend:?}-{}", detail.name()), &images.iter().collect::<Vec<_>>());
                }
                assert!(ok, "{what}: plane at {shown} pixels; {}", report.join(", "));
            }
        }
    }
}
