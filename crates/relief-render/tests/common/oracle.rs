//! Oracles for a shaded frame that do not share the code path under test, so that an image of the
//! engine's own making can be accepted only when something independent agrees with it:
//!
//! - the **unculled render**: every light applied to every pixel, no cluster lists, no lookup;
//! - the **CPU mirror** of the equations (`relief_core::shading::shade`) on sampled pixels, with the
//!   surface point found by casting the pixel's ray at the scene's triangles on the CPU. Albedo and
//!   mapped normal come from the engine's `albedo` and `normals` views, which involve no light, no
//!   culling and no lighting code, so a light that is lost, misplaced or mis-attenuated shows.

#![allow(dead_code)]

use glam::{Mat3, Vec2, Vec3};
use image::RgbaImage;
use relief_core::colour;
use relief_core::scene::Scene;
use relief_core::shading::{self, Surface};
use relief_render::{FrameOptions, GpuContext, OffscreenTarget, RenderTarget, Renderer, ViewMode};

/// Levels the CPU mirror may differ by on a sampled pixel: the albedo and normal it is given were
/// rounded to 8 bits by their views (about 0.2° of normal), which moves a Blinn-Phong highlight by up
/// to a few levels.
pub const MIRROR_TOLERANCE: u8 = 4;

#[derive(Debug)]
pub struct OracleReport {
    /// Largest difference from the unculled render, in levels.
    pub unculled_max_diff: u8,
    pub mirror_samples: usize,
    pub mirror_max_diff: u8,
    pub mirror_worst: (u32, u32),
    /// Samples where the image is brighter than ambient light alone (so the light is tested).
    pub lit_samples: usize,
}

pub fn render(ctx: &GpuContext, scene: &Scene, size: (u32, u32), msaa: u32, options: &FrameOptions) -> RgbaImage {
    let target = OffscreenTarget::new(ctx, size.0, size.1, msaa).unwrap();
    let mut renderer = Renderer::new(ctx, target.format(), msaa);
    let mut gpu = renderer.upload(ctx, scene).unwrap();
    renderer.render(ctx, &mut gpu, scene, &target, options).unwrap();
    target.read_rgba8(ctx).unwrap()
}

/// The nearest hit of pixel centre `pixel`'s ray: object index, world position, and the hit
/// triangle's index within its mesh.
fn cast(scene: &Scene, size: (u32, u32), pixel: Vec2) -> Option<(usize, Vec3, usize)> {
    let aspect = size.0 as f32 / size.1 as f32;
    let world_from_clip = scene.camera.clip_from_world(aspect).inverse();
    let ndc = Vec2::new(pixel.x / size.0 as f32 * 2.0 - 1.0, 1.0 - pixel.y / size.1 as f32 * 2.0);
    let origin = world_from_clip.project_point3(ndc.extend(0.0));
    let dir = world_from_clip.project_point3(ndc.extend(1.0)) - origin;
    let mut best: Option<(f32, usize, usize)> = None;
    for (o, object) in scene.objects.iter().enumerate() {
        let mesh = &scene.meshes[object.mesh];
        for (t, tri) in mesh.indices.chunks_exact(3).enumerate() {
            let [a, b, c] =
                [0, 1, 2].map(|k| object.world_from_local.transform_point3(mesh.positions[tri[k] as usize]));
            // Möller–Trumbore.
            let (e1, e2) = (b - a, c - a);
            let p = dir.cross(e2);
            let det = e1.dot(p);
            if det.abs() < 1e-12 {
                continue;
            }
            let s = origin - a;
            let u = s.dot(p) / det;
            let q = s.cross(e1);
            let v = dir.dot(q) / det;
            let d = e2.dot(q) / det;
            if u < 0.0 || v < 0.0 || u + v > 1.0 || d <= 0.0 {
                continue;
            }
            if best.is_none_or(|(bd, _, _)| d < bd) {
                best = Some((d, o, t));
            }
        }
    }
    best.map(|(d, o, t)| (o, origin + dir * d, t))
}

/// The face (object, geometric normal) a triangle belongs to, to tell face interiors from edges.
fn face(scene: &Scene, object: usize, triangle: usize) -> (usize, [i32; 3]) {
    let o = &scene.objects[object];
    let mesh = &scene.meshes[o.mesh];
    let n = mesh.normals[mesh.indices[triangle * 3] as usize];
    let n = (Mat3::from_mat4(o.world_from_local).inverse().transpose() * n).normalize();
    (object, (n * 100.0).round().as_ivec3().to_array())
}

/// Checks `image` (rendered from `scene` at `size` with `msaa` samples and `options`) against both
/// oracles on `ctx`. Samples lie on a grid `step` pixels apart, on face interiors only.
pub fn check(
    ctx: &GpuContext,
    scene: &Scene,
    image: &RgbaImage,
    size: (u32, u32),
    msaa: u32,
    options: &FrameOptions,
    step: u32,
) -> OracleReport {
    assert_eq!(image.dimensions(), size, "the image under test has the size it claims");
    let unculled = render(ctx, scene, size, msaa, &FrameOptions { culling: false, ..*options });
    let unculled_max_diff = image
        .pixels()
        .zip(unculled.pixels())
        .map(|(p, q)| (0..3).map(|i| p[i].abs_diff(q[i])).max().unwrap_or(0))
        .max()
        .unwrap_or(0);

    let views = FrameOptions { culling: false, ..*options };
    let albedo = render(ctx, scene, size, 1, &FrameOptions { view: ViewMode::Albedo, ..views });
    let normals = render(ctx, scene, size, 1, &FrameOptions { view: ViewMode::Normals, ..views });
    let ambient_only: Vec<_> =
        scene.lights.iter().map(|l| relief_core::Light { color: l.color * l.ambient, ..*l }).collect();
    let mut report =
        OracleReport { unculled_max_diff, mirror_samples: 0, mirror_max_diff: 0, mirror_worst: (0, 0), lit_samples: 0 };
    for y in (step / 2..size.1).step_by(step as usize) {
        for x in (step / 2..size.0).step_by(step as usize) {
            let centre = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let Some((object, position, triangle)) = cast(scene, size, centre) else { continue };
            let here = face(scene, object, triangle);
            // Away from silhouettes and cube edges, where MSAA blends and the normal changes.
            let interior = [(-2.0, 0.0), (2.0, 0.0), (0.0, -2.0), (0.0, 2.0)].iter().all(|&(dx, dy)| {
                cast(scene, size, centre + Vec2::new(dx, dy)).is_some_and(|(o, _, t)| face(scene, o, t) == here)
            });
            if !interior {
                continue;
            }
            let decode = |p: &image::Rgba<u8>| Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) / 255.0;
            let n = (decode(normals.get_pixel(x, y)) * 2.0 - 1.0).normalize();
            let a = decode(albedo.get_pixel(x, y)).to_array().map(colour::srgb_to_linear);
            let material = &scene.materials[scene.objects[object].material];
            let model = options.shading_override.unwrap_or(material.shading);
            let surface = Surface { position, normal: n, albedo: Vec3::from(a) };
            let expect = colour::encode_srgb8(
                shading::shade(&surface, material, model, scene.camera.eye(), &scene.lights).color(),
            );
            let ambient = colour::encode_srgb8(
                shading::shade(&surface, material, model, scene.camera.eye(), &ambient_only).ambient,
            );
            let got = image.get_pixel(x, y);
            let d = (0..3).map(|i| got[i].abs_diff(expect[i])).max().unwrap_or(0);
            report.mirror_samples += 1;
            report.lit_samples += usize::from((0..3).any(|i| got[i] > ambient[i].saturating_add(20)));
            if d > report.mirror_max_diff {
                report.mirror_max_diff = d;
                report.mirror_worst = (x, y);
            }
        }
    }
    report
}

/// Asserts both oracles agree with `image`: the unculled render within `unculled_tolerance` levels
/// (1 on the backend that made it), the CPU mirror within [`MIRROR_TOLERANCE`] on at least
/// `min_samples` sampled pixels, most of them lit by more than ambient light.
pub fn assert_agrees(label: &str, report: &OracleReport, unculled_tolerance: u8, min_samples: usize) {
    eprintln!("{label}: oracles {report:?}");
    assert!(
        report.unculled_max_diff <= unculled_tolerance,
        "{label}: differs from the unculled render by {} levels",
        report.unculled_max_diff
    );
    assert!(report.mirror_samples >= min_samples, "{label}: only {} sampled pixels", report.mirror_samples);
    assert!(
        report.lit_samples * 2 >= report.mirror_samples,
        "{label}: only {} of {} samples are lit beyond ambient: the light is missing",
        report.lit_samples,
        report.mirror_samples
    );
    assert!(
        report.mirror_max_diff <= MIRROR_TOLERANCE,
        "{label}: the CPU mirror of the equations differs by {} levels at {:?}",
        report.mirror_max_diff,
        report.mirror_worst
    );
}
