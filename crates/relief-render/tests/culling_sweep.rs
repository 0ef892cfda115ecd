//! Clustered culling at the sizes and settings people render at: culled frames equal unculled ones
//! (within 1 level) and the compute-built cluster lists equal the CPU-built ones, over target sizes
//! from 1200×675 to 3840×2160 (odd ones too), near planes from 0.01 to 1, 1 to 4,096 lights whose
//! ranges go from a fraction of a cluster to the whole view, lights in front of the near plane,
//! behind the camera and straddling it, on forward+ and deferred, on every backend present.
//!
//! The unculled frame applies every light to every pixel, so it shares neither the cluster lists nor
//! the lookup with the path under test: a light dropped from a cluster shows as a difference.

#![allow(clippy::unwrap_used)]

mod common;

use glam::{Mat4, Vec3};
use image::RgbaImage;
use relief_core::clusters::{ClusterGrid, ClusterLists, MAX_TILES_PER_SLICE};
use relief_core::scene::{Object, Scene};
use relief_core::{Attenuation, Camera, Light, LightKind, Material, Projection, primitives};
use relief_render::{FrameOptions, GpuContext, OffscreenTarget, Pipeline, RenderTarget, Renderer};

/// The sizes issue 9 found wrong, the default, 4K and two odd sizes, and one below the old failure.
const SIZES: [(u32, u32); 10] = [
    (1200, 675),
    (1200, 720),
    (1280, 680),
    (1280, 720),
    (1920, 700),
    (1920, 1080),
    (3840, 2160),
    (1366, 768),
    (1917, 1079),
    (640, 360),
];

const FAR: f32 = 50.0;

/// A wall 6 units in front of the camera filling the view, a floor, and a box to give depth
/// variety (so fragments fall in many depth slices).
fn scene(near: f32, lights: Vec<Light>) -> Scene {
    let wall = Material { diffuse: Vec3::new(0.8, 0.75, 0.7), specular: Vec3::splat(0.3), ..Material::default() };
    Scene {
        meshes: vec![
            primitives::quad(40.0, 24.0).into(),
            primitives::plane(40.0, 40.0).into(),
            primitives::cube(1.5).into(),
        ],
        textures: Vec::new(),
        materials: vec![wall],
        objects: vec![
            Object::new(0, 0, Mat4::from_translation(Vec3::new(0.0, 0.0, -6.0))),
            Object::new(1, 0, Mat4::from_translation(Vec3::new(0.0, -1.5, 0.0))),
            Object::new(2, 0, Mat4::from_rotation_y(0.6) * Mat4::from_translation(Vec3::new(1.0, -0.75, -3.0))),
        ],
        lights,
        camera: Camera {
            position: Vec3::ZERO,
            target: Vec3::new(0.0, -0.1, -1.0),
            up: Vec3::Y,
            projection: Projection::Perspective { fov_y: 60f32.to_radians(), near, far: FAR },
        },
    }
}

fn point(position: Vec3, color: Vec3, range: f32) -> Light {
    Light {
        range: Some(range),
        ..Light::point(position, color).with_attenuation(Attenuation { constant: 1.0, linear: 0.1, quadratic: 0.05 })
    }
}

/// Lights of every kind of reach: from a fraction of a cluster to the whole view, a spot, a
/// directional light, in front of the near plane, straddling it, and behind the camera.
fn mixed_lights(near: f32) -> Vec<Light> {
    let mut out = vec![
        // Whole view: reaches every cluster, the case that vanished at 1080p.
        point(Vec3::new(0.0, 0.5, -2.5), Vec3::new(0.9, 0.85, 0.8), 100.0),
        // Straddling the near plane, and entirely between the camera and the near plane but
        // reaching the wall.
        point(Vec3::new(-0.5, 0.0, -near), Vec3::new(0.2, 0.1, 0.0), 7.0),
        point(Vec3::new(0.3, -0.2, -near * 0.5), Vec3::new(0.0, 0.1, 0.2), 8.0),
        // Behind the camera: one reaching the wall, one reaching nothing visible.
        point(Vec3::new(0.5, 0.5, 2.0), Vec3::new(0.15, 0.0, 0.15), 9.0),
        point(Vec3::new(0.0, 0.0, 3.0), Vec3::new(1.0, 1.0, 1.0), 1.0),
        // A light entirely in front of the near plane that reaches nothing.
        point(Vec3::new(0.0, 0.0, -near * 0.3), Vec3::ONE, near * 0.2),
        Light {
            kind: LightKind::Spot {
                position: Vec3::new(-2.0, 2.0, -3.0),
                direction: Vec3::new(0.3, -0.5, -1.0).normalize(),
                attenuation: Attenuation { constant: 1.0, linear: 0.2, quadratic: 0.1 },
                inner_angle: 0.3,
                outer_angle: 0.5,
            },
            color: Vec3::new(0.4, 0.6, 0.2),
            ambient: 0.0,
            range: Some(6.0),
        },
        Light::directional(Vec3::new(0.2, -1.0, -0.3), Vec3::splat(0.05)).with_ambient(0.05),
    ];
    // Ranges from a fraction of a cluster (0.01 units at 6 units' depth is under a pixel) to a
    // quarter of the view, spread across the wall, the floor and the box.
    for (i, range) in [0.01, 0.03, 0.1, 0.3, 0.6, 1.0, 1.7, 2.5, 4.0, 6.0, 0.05, 0.2, 0.8, 3.0].iter().enumerate() {
        let a = i as f32 * 2.39;
        let position = Vec3::new(4.0 * a.cos(), 1.5 * a.sin(), -5.95 + 0.4 * (i % 3) as f32 * range);
        let hue = Vec3::new(0.5 + 0.5 * a.cos(), 0.5 + 0.5 * (a + 2.1).cos(), 0.5 + 0.5 * (a + 4.2).cos());
        out.push(point(position, hue * 0.6, *range));
    }
    out
}

/// `n` lights with small ranges scattered over the wall and floor, plus one whole-view light.
fn many_lights(n: usize) -> Vec<Light> {
    let mut out = vec![point(Vec3::new(0.0, 0.5, -2.5), Vec3::splat(0.3), 100.0)];
    for i in 1..n {
        let t = i as f32 / n as f32;
        let a = i as f32 * 2.399_963;
        let r = 6.0 * t.sqrt();
        let on_floor = i % 3 == 0;
        let position = if on_floor {
            Vec3::new(r * a.cos(), -1.35, -0.5 - 5.0 * t)
        } else {
            Vec3::new(r * a.cos(), 3.0 * a.sin(), -5.8)
        };
        let hue = Vec3::new(0.5 + 0.5 * a.cos(), 0.5 + 0.5 * (a + 2.1).cos(), 0.5 + 0.5 * (a + 4.2).cos());
        out.push(point(position, hue * 0.5, 0.15 + 0.6 * ((i % 7) as f32 / 6.0)));
    }
    out
}

struct Frame {
    image: RgbaImage,
    lists: Option<ClusterLists>,
}

fn render(ctx: &GpuContext, scene: &Scene, (w, h): (u32, u32), pipeline: Pipeline, culling: bool) -> Frame {
    let target = OffscreenTarget::new(ctx, w, h, 1).unwrap();
    let mut renderer = Renderer::new(ctx, target.format(), 1);
    let mut gpu = renderer.upload(ctx, scene).unwrap();
    let options = FrameOptions { pipeline, culling, ..FrameOptions::default() };
    renderer.render(ctx, &mut gpu, scene, &target, &options).unwrap();
    let image = target.read_rgba8(ctx).unwrap();
    let lists = culling.then(|| renderer.read_cluster_lists(ctx, grid(scene, (w, h)).count()));
    Frame { image, lists }
}

fn grid(scene: &Scene, (w, h): (u32, u32)) -> ClusterGrid {
    let Projection::Perspective { near, far, .. } = scene.camera.projection else { unreachable!() };
    ClusterGrid::new(w, h, near, far)
}

/// Every cluster's list, sorted (the compute passes fill lists in no set order).
fn sorted_lists(lists: &ClusterLists) -> Vec<Vec<u32>> {
    lists
        .headers
        .iter()
        .map(|&[offset, count]| {
            let mut v = lists.indices[offset as usize..(offset + count) as usize].to_vec();
            v.sort_unstable();
            v
        })
        .collect()
}

/// The compute lists against `ClusterGrid::assign`: the number of clusters whose lists differ, and
/// the total number of entries.
fn compare_lists(scene: &Scene, size: (u32, u32), gpu_lists: &ClusterLists) -> (usize, usize) {
    let grid = grid(scene, size);
    let aspect = size.0 as f32 / size.1 as f32;
    let cpu = grid.assign(&scene.lights, scene.camera.view_from_world(), scene.camera.clip_from_view(aspect));
    assert_eq!(gpu_lists.headers.len(), grid.count(), "one header per cluster");
    let (a, b) = (sorted_lists(&cpu), sorted_lists(gpu_lists));
    let differing = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    (differing, cpu.indices.len())
}

fn max_diff(a: &RgbaImage, b: &RgbaImage) -> (u8, (u32, u32)) {
    let mut worst = (0, (0, 0));
    for ((x, y, p), q) in a.enumerate_pixels().zip(b.pixels()) {
        let d = (0..3).map(|i| p[i].abs_diff(q[i])).max().unwrap();
        if d > worst.0 {
            worst = (d, (x, y));
        }
    }
    worst
}

/// Pixels brighter than ambient alone could make them: proof the lights reach the image.
fn lit_fraction(image: &RgbaImage) -> f32 {
    let lit = image.pixels().filter(|p| p[0].max(p[1]).max(p[2]) > 90).count();
    lit as f32 / (image.width() * image.height()) as f32
}

/// Renders `scene` culled and unculled and checks both claims; returns a line for the log.
fn check(ctx: &GpuContext, label: &str, scene: &Scene, size: (u32, u32), pipeline: Pipeline, min_lit: f32) -> String {
    let culled = render(ctx, scene, size, pipeline, true);
    let all = render(ctx, scene, size, pipeline, false);
    let lit = lit_fraction(&all.image);
    assert!(
        lit >= min_lit,
        "{label}: the unculled frame is lit ({:.1} % of pixels, want {:.1} %)",
        lit * 100.0,
        min_lit * 100.0
    );
    let (diff, at) = max_diff(&culled.image, &all.image);
    if diff > 1 {
        let dir = common::artifact_dir();
        let name = label.replace([' ', '/', ','], "_");
        culled.image.save(dir.join(format!("{name}-culled.png"))).unwrap();
        all.image.save(dir.join(format!("{name}-unculled.png"))).unwrap();
    }
    assert!(
        diff <= 1,
        "{label}: culled and unculled differ by {diff} levels at {at:?} (images in target/test-artifacts)"
    );
    let (differing, entries) = compare_lists(scene, size, culled.lists.as_ref().unwrap());
    assert_eq!(differing, 0, "{label}: the compute lists differ from the CPU lists in {differing} clusters");
    format!("{label}: max diff {diff}, lit {:.0} %, {entries} list entries, lists equal", lit * 100.0)
}

#[test]
fn grids_stay_within_the_shader_loop_budget_at_every_size() {
    for (w, h) in SIZES.into_iter().chain([(1, 1), (4096, 4096), (8192, 8192), (16384, 16384), (16384, 1), (1, 16384)])
    {
        let grid = ClusterGrid::new(w, h, 0.1, 50.0);
        assert!(
            grid.tiles_x * grid.tiles_y <= MAX_TILES_PER_SLICE,
            "{w}×{h}: {} tiles a slice",
            grid.tiles_x * grid.tiles_y
        );
        assert!(
            grid.tiles_x * grid.tile_px >= w && grid.tiles_y * grid.tile_px >= h,
            "{w}×{h}: the tiles cover the target"
        );
    }
    // 1080p keeps 16-pixel tiles; 4K gets 32-pixel tiles and the same grid as 1080p.
    assert_eq!(ClusterGrid::new(1920, 1080, 0.1, 50.0).tile_px, 16);
    let uhd = ClusterGrid::new(3840, 2160, 0.1, 50.0);
    assert_eq!((uhd.tile_px, uhd.tiles_x, uhd.tiles_y), (32, 120, 68));
}

#[test]
fn culled_equals_unculled_at_every_size() {
    let scene = scene(0.1, mixed_lights(0.1));
    for (backend, ctx) in common::contexts() {
        for size in SIZES {
            for pipeline in [Pipeline::Forward, Pipeline::Deferred] {
                let label = format!("{backend} {}×{} {pipeline:?} {} lights", size.0, size.1, scene.lights.len());
                eprintln!("{}", check(&ctx, &label, &scene, size, pipeline, 0.2));
            }
        }
    }
}

#[test]
fn culled_equals_unculled_for_near_planes_from_a_hundredth_to_one() {
    for near in [0.01, 0.03, 0.1, 0.3, 1.0] {
        let scene = scene(near, mixed_lights(near));
        for (backend, ctx) in common::contexts() {
            for pipeline in [Pipeline::Forward, Pipeline::Deferred] {
                let label = format!("{backend} 1920×1080 {pipeline:?} near {near}");
                eprintln!("{}", check(&ctx, &label, &scene, (1920, 1080), pipeline, 0.2));
            }
        }
    }
}

/// The unculled frame costs lights × pixels (on llvmpipe about 5·10⁷ light evaluations a second),
/// so 4,096 lights are compared as images at 480×270, and their lists at the large sizes below.
#[test]
fn culled_equals_unculled_from_one_light_to_4096() {
    // 2048×2048 is the largest grid of 16-pixel tiles (16,384 a slice), so its invocations walk
    // the most tiles any can.
    let cases = [
        (1, (1920, 1080)),
        (1, (3840, 2160)),
        (1, (2048, 2048)),
        (64, (1917, 1079)),
        (512, (1366, 768)),
        (4096, (480, 270)),
    ];
    for (n, size) in cases {
        let lights =
            if n == 1 { vec![point(Vec3::new(0.0, 0.5, -2.5), Vec3::splat(0.9), 100.0)] } else { many_lights(n) };
        let scene = scene(0.1, lights);
        for (backend, ctx) in common::contexts() {
            for pipeline in [Pipeline::Forward, Pipeline::Deferred] {
                let label = format!("{backend} {}×{} {pipeline:?} {n} lights", size.0, size.1);
                eprintln!("{}", check(&ctx, &label, &scene, size, pipeline, 0.2));
            }
        }
    }
}

#[test]
fn unculled_frames_refuse_more_lights_than_a_software_shader_loop_can_reach() {
    for (backend, ctx) in common::contexts() {
        if !ctx.loop_limited() {
            eprintln!("*** NOTICE: {backend} is not a software adapter; it has no loop budget to refuse");
            continue;
        }
        let max = relief_render::MAX_UNCULLED_LIGHTS_SOFTWARE;
        let lights = vec![point(Vec3::new(0.0, 0.0, -5.0), Vec3::splat(1e-4), 0.5); max + 1];
        let scene = scene(0.1, lights);
        let target = OffscreenTarget::new(&ctx, 64, 36, 1).unwrap();
        let mut renderer = Renderer::new(&ctx, target.format(), 1);
        let mut gpu = renderer.upload(&ctx, &scene).unwrap();
        let err = renderer
            .render(&ctx, &mut gpu, &scene, &target, &FrameOptions { culling: false, ..FrameOptions::default() })
            .unwrap_err();
        assert!(err.to_string().contains("--culling on"), "{backend}: {err}");
        // At the limit itself every light is still applied: only the last one is bright, so a loop
        // that stopped early would leave the frame dark.
        let mut at_limit = vec![point(Vec3::new(0.0, 0.0, -5.0), Vec3::ZERO, 0.5); max - 1];
        at_limit.push(point(Vec3::new(0.0, 0.5, -2.5), Vec3::splat(0.9), 100.0));
        let scene = crate::scene(0.1, at_limit);
        let mut gpu = renderer.upload(&ctx, &scene).unwrap();
        renderer
            .render(&ctx, &mut gpu, &scene, &target, &FrameOptions { culling: false, ..FrameOptions::default() })
            .unwrap();
        let image = target.read_rgba8(&ctx).unwrap();
        let lit = lit_fraction(&image);
        eprintln!("{backend}: {max} unculled lights, the last one lights {:.0} % of the frame", lit * 100.0);
        assert!(lit > 0.5, "{backend}: the {max}th light is missing from an unculled frame ({:.0} % lit)", lit * 100.0);
        // Culled, the same lights render: each cluster lists only the few that reach it.
        renderer.render(&ctx, &mut gpu, &scene, &target, &FrameOptions::default()).unwrap();
    }
}

#[test]
fn compute_lists_equal_cpu_lists_for_4096_lights_at_large_sizes() {
    let scene = scene(0.1, many_lights(4096));
    for (backend, ctx) in common::contexts() {
        for size in [(1920, 1080), (3840, 2160), (1917, 1079)] {
            let culled = render(&ctx, &scene, size, Pipeline::Forward, true);
            let (differing, entries) = compare_lists(&scene, size, culled.lists.as_ref().unwrap());
            eprintln!(
                "{backend} {}×{} 4096 lights: {entries} list entries, {differing} clusters differ",
                size.0, size.1
            );
            assert!(entries > 100_000, "the lights fill the lists ({entries} entries)");
            assert_eq!(
                differing, 0,
                "{backend} {}×{}: compute and CPU lists differ in {differing} clusters",
                size.0, size.1
            );
        }
    }
}
