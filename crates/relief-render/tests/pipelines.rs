//! Forward, forward+ (clustered) and deferred agree; culling is conservative; the light-count view
//! shows culling at work.

#![allow(clippy::unwrap_used)]

mod common;

use glam::{Mat4, Vec3};
use image::{DynamicImage, RgbaImage};
use relief_core::demo::{self, DemoOptions, LightsOptions};
use relief_core::scene::{Object, Scene};
use relief_core::{AlphaMode, Material, primitives};
use relief_render::{
    FrameOptions, GpuContext, NormalPath, OffscreenTarget, Pipeline, RenderTarget, Renderer, ViewMode,
};

const W: u32 = 320;
const H: u32 = 180;

fn render(ctx: &GpuContext, scene: &Scene, options: FrameOptions) -> RgbaImage {
    let target = OffscreenTarget::new(ctx, W, H, 1).unwrap();
    let mut renderer = Renderer::new(ctx, target.format(), 1);
    let mut gpu = renderer.upload(ctx, scene).unwrap();
    renderer.render(ctx, &mut gpu, scene, &target, &options).unwrap();
    target.read_rgba8(ctx).unwrap()
}

fn flip_mean(a: &RgbaImage, b: &RgbaImage) -> f32 {
    let rgb = |i: &RgbaImage| DynamicImage::ImageRgba8(i.clone()).into_rgb8();
    let (a, b) = (rgb(a), rgb(b));
    let fa = nv_flip::FlipImageRgb8::with_data(a.width(), a.height(), a.as_raw());
    let fb = nv_flip::FlipImageRgb8::with_data(b.width(), b.height(), b.as_raw());
    let map = nv_flip::flip(fa, fb, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    nv_flip::FlipPool::from_image(&map).mean()
}

fn max_diff(a: &RgbaImage, b: &RgbaImage) -> (u8, usize) {
    let mut max = 0;
    let mut over = 0;
    for (p, q) in a.pixels().zip(b.pixels()) {
        let d = (0..3).map(|i| p[i].abs_diff(q[i])).max().unwrap();
        max = max.max(d);
        over += usize::from(d > 2);
    }
    (max, over)
}

fn transparency_scene() -> Scene {
    let mut scene = demo::demo_scene(&DemoOptions::default());
    let glass = Material {
        diffuse: Vec3::new(0.3, 0.6, 1.0),
        specular: Vec3::splat(0.8),
        shininess: 64.0,
        opacity: 0.45,
        alpha_mode: AlphaMode::Blend,
        ..Material::default()
    };
    scene.materials.push(glass);
    scene.meshes.push(primitives::quad(1.6, 1.0).into());
    let (mesh, material) = (scene.meshes.len() - 1, scene.materials.len() - 1);
    for x in [-0.6, 0.7] {
        scene.objects.push(Object::new(mesh, material, Mat4::from_translation(Vec3::new(x, 0.1, 1.6))));
    }
    scene
}

fn scenes() -> Vec<(&'static str, Scene)> {
    vec![
        ("demo", demo::demo_scene(&DemoOptions::default())),
        ("64 lights", demo::lights_scene(&LightsOptions { lights: 64, time: 0.7, ..Default::default() })),
        ("transparency", transparency_scene()),
    ]
}

#[test]
fn forward_and_deferred_agree_on_every_backend() {
    for (backend, ctx) in common::contexts() {
        for (name, scene) in scenes() {
            let forward = render(&ctx, &scene, FrameOptions { culling: false, ..FrameOptions::default() });
            let forward_plus = render(&ctx, &scene, FrameOptions::default());
            let deferred =
                render(&ctx, &scene, FrameOptions { pipeline: Pipeline::Deferred, ..FrameOptions::default() });
            let (fd, fp) = (flip_mean(&forward, &deferred), flip_mean(&forward, &forward_plus));
            eprintln!("{backend} {name}: FLIP forward/deferred {fd:.5}, forward/forward+ {fp:.5}");
            assert!(fd <= 0.01, "{backend} {name}: forward and deferred differ (mean FLIP {fd})");
            assert!(fp <= 0.01, "{backend} {name}: forward and forward+ differ (mean FLIP {fp})");
        }
    }
}

#[test]
fn culling_is_conservative() {
    // With culling off every light is applied to every pixel; with it on, only listed ones. The
    // range window makes lights contribute exactly nothing past their range, so the two images may
    // differ only by rounding — a light missing from a cluster would show as a dark tile.
    for (backend, ctx) in common::contexts() {
        let scene = demo::lights_scene(&LightsOptions { lights: 256, time: 1.3, ..Default::default() });
        for pipeline in [Pipeline::Forward, Pipeline::Deferred] {
            let base = FrameOptions { pipeline, normal_path: NormalPath::WorldSpace, ..FrameOptions::default() };
            let all = render(&ctx, &scene, FrameOptions { culling: false, ..base });
            let culled = render(&ctx, &scene, base);
            let (max, over) = max_diff(&all, &culled);
            eprintln!("{backend} {pipeline:?}: culled vs all lights, max diff {max}, {over} pixels over 2 levels");
            assert!(max <= 2, "{backend} {pipeline:?}: culling changed a pixel by {max} levels");
        }
    }
}

#[test]
fn light_count_view_shows_culling() {
    let scene = demo::lights_scene(&LightsOptions { lights: 512, time: 0.0, ..Default::default() });
    let (_, ctx) = common::contexts().swap_remove(0);
    for pipeline in [Pipeline::Forward, Pipeline::Deferred] {
        let view = |culling| {
            render(
                &ctx,
                &scene,
                FrameOptions { pipeline, culling, view: ViewMode::LightCount, ..FrameOptions::default() },
            )
        };
        let distinct = |img: &RgbaImage| {
            let mut colors: Vec<[u8; 3]> = img.pixels().map(|p| [p[0], p[1], p[2]]).collect();
            colors.sort_unstable();
            colors.dedup();
            colors.len()
        };
        let unculled = view(false);
        let culled = view(true);
        // Unculled: every lit pixel has all 512 lights (one colour, plus the clear colour).
        assert!(distinct(&unculled) <= 2, "{pipeline:?}: {} colours without culling", distinct(&unculled));
        assert!(distinct(&culled) >= 4, "{pipeline:?}: culled counts vary by cluster ({} colours)", distinct(&culled));
        let red = |img: &RgbaImage| img.pixels().filter(|p| p[0] > 200 && p[2] < 50).count();
        assert!(red(&culled) < red(&unculled), "culling lowers counts below the 512-light maximum");
    }
}

#[test]
fn deferred_normals_match_forward_normals() {
    // The G-buffer's octahedral encoding at half precision must not move normals visibly.
    let scene = demo::demo_scene(&DemoOptions::default());
    for (backend, ctx) in common::contexts() {
        let options =
            FrameOptions { view: ViewMode::Normals, normal_path: NormalPath::WorldSpace, ..FrameOptions::default() };
        let forward = render(&ctx, &scene, options);
        let deferred = render(&ctx, &scene, FrameOptions { pipeline: Pipeline::Deferred, ..options });
        let (max, _) = max_diff(&forward, &deferred);
        assert!(max <= 1, "{backend}: normal views differ by {max}");
    }
}

#[test]
fn deferred_refuses_msaa_targets() {
    let (_, ctx) = common::contexts().swap_remove(0);
    let target = OffscreenTarget::new(&ctx, 64, 64, 4).unwrap();
    let mut renderer = Renderer::new(&ctx, target.format(), 4);
    let scene = demo::demo_scene(&DemoOptions::default());
    let mut gpu = renderer.upload(&ctx, &scene).unwrap();
    let err = renderer
        .render(
            &ctx,
            &mut gpu,
            &scene,
            &target,
            &FrameOptions { pipeline: Pipeline::Deferred, ..FrameOptions::default() },
        )
        .unwrap_err();
    assert!(err.to_string().contains("--msaa 1"), "{err}");
}

#[test]
fn compute_culling_matches_the_cpu_reference() {
    let scene = demo::lights_scene(&LightsOptions { lights: 1024, time: 0.25, ..Default::default() });
    for (backend, ctx) in common::contexts() {
        let target = OffscreenTarget::new(&ctx, W, H, 1).unwrap();
        let mut renderer = Renderer::new(&ctx, target.format(), 1);
        assert!(renderer.culls_on_gpu(&ctx), "{backend}: llvmpipe and lavapipe both have compute");
        let mut gpu = renderer.upload(&ctx, &scene).unwrap();
        renderer.render(&ctx, &mut gpu, &scene, &target, &FrameOptions::default()).unwrap();
        let relief_core::Projection::Perspective { near, far, .. } = scene.camera.projection else { unreachable!() };
        let grid = relief_core::clusters::ClusterGrid::new(W, H, near, far);
        let reference = grid.assign(
            &scene.lights,
            scene.camera.view_from_world(),
            scene.camera.clip_from_view(W as f32 / H as f32),
        );
        let gpu_lists = renderer.read_cluster_lists(&ctx, grid.count());
        assert_eq!(gpu_lists.headers.len(), grid.count());
        let (mut differing, mut entries) = (0, 0);
        for c in 0..grid.count() {
            let list = |l: &relief_core::clusters::ClusterLists| {
                let [o, n] = l.headers[c];
                let mut v = l.indices[o as usize..(o + n) as usize].to_vec();
                v.sort_unstable();
                v
            };
            let (a, b) = (list(&reference), list(&gpu_lists));
            entries += a.len();
            differing += usize::from(a != b);
        }
        eprintln!("{backend}: {entries} list entries, {differing} of {} clusters differ", grid.count());
        assert!(entries > 1000, "the scene fills the lists ({entries})");
        assert_eq!(differing, 0, "{backend}: compute and CPU culling disagree in {differing} clusters");
    }
}

#[test]
fn cpu_fallback_culling_draws_the_same_image() {
    let scene = demo::lights_scene(&LightsOptions { lights: 300, time: 2.0, ..Default::default() });
    for (backend, ctx) in common::contexts() {
        let target = OffscreenTarget::new(&ctx, W, H, 1).unwrap();
        let mut images = Vec::new();
        for cpu in [false, true] {
            let mut renderer = Renderer::new(&ctx, target.format(), 1);
            renderer.set_cpu_culling(cpu);
            let mut gpu = renderer.upload(&ctx, &scene).unwrap();
            renderer.render(&ctx, &mut gpu, &scene, &target, &FrameOptions::default()).unwrap();
            images.push(target.read_rgba8(&ctx).unwrap());
        }
        let (max, _) = max_diff(&images[0], &images[1]);
        assert!(max <= 1, "{backend}: compute and CPU culling images differ by {max}");
    }
}

#[test]
fn sixty_five_thousand_lights_render_in_both_pipelines() {
    // The cap is memory, not a shader constant: 65,536 lights in one scene.
    let scene = demo::lights_scene(&LightsOptions { lights: 65_536, time: 0.0, ..Default::default() });
    assert_eq!(scene.lights.len(), 65_536);
    let (backend, ctx) = common::contexts().swap_remove(0);
    let mut images = Vec::new();
    for pipeline in [Pipeline::Forward, Pipeline::Deferred] {
        let image = render(&ctx, &scene, FrameOptions { pipeline, ..FrameOptions::default() });
        // 65,536 lights of range 0.12 are small bright spots on the walls and floor.
        let lit = image.pixels().filter(|p| p[0].max(p[1]).max(p[2]) > 30).count();
        eprintln!("{backend} {pipeline:?}: {lit} lit pixels at 65,536 lights");
        assert!(lit > (W * H / 4) as usize, "{backend} {pipeline:?}: the lights show ({lit} lit pixels)");
        images.push(image);
    }
    let fd = flip_mean(&images[0], &images[1]);
    assert!(fd <= 0.01, "{backend}: forward+ and deferred agree at 65,536 lights (FLIP {fd})");
}

/// The renderer's own report of a frame: one draw per object in each pass that draws it (deferred
/// adds the lighting pass's full-screen triangle), the pipeline that ran and why, and the
/// triangles; `render_uploading` uploads once, and `save_png` writes what `read_rgba8` reads.
#[test]
fn the_renderer_reports_what_each_frame_drew() {
    let scene = transparency_scene();
    let blended = scene.objects.iter().filter(|o| scene.materials[o.material].alpha_mode == AlphaMode::Blend).count();
    let opaque = scene.objects.len() - blended;
    assert!(opaque > 0 && blended == 2);
    let triangles: u64 = scene.objects.iter().map(|o| (scene.meshes[o.mesh].indices.len() / 3) as u64).sum();
    let dir = std::env::temp_dir().join(format!("relief-stats-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (backend, ctx) in common::contexts() {
        let target = OffscreenTarget::new(&ctx, W, H, 1).unwrap();
        let mut renderer = Renderer::new(&ctx, target.format(), 1);
        assert_eq!(renderer.last_frame_stats(), None, "{backend}: nothing drawn yet");
        let mut gpu = None;
        let cases = [
            (Pipeline::Forward, ViewMode::Shaded, Pipeline::Forward, opaque + blended),
            (Pipeline::Deferred, ViewMode::Shaded, Pipeline::Deferred, opaque + 1 + blended),
            // The G-buffer holds no tangents: the frame runs forward and says why.
            (Pipeline::Deferred, ViewMode::Tangents, Pipeline::Forward, opaque + blended),
        ];
        for (asked, view, ran, draws) in cases {
            let options = FrameOptions { pipeline: asked, view, ..FrameOptions::default() };
            renderer.render_uploading(&ctx, &mut gpu, &scene, &target, &options).unwrap();
            assert!(gpu.is_some(), "{backend}: the first frame uploads the scene");
            let stats = renderer.last_frame_stats().unwrap();
            assert_eq!(stats.pipeline, ran, "{backend} {asked:?} {view:?}");
            assert_eq!(stats.fallback.is_some(), asked != ran, "{backend} {asked:?} {view:?}: {stats:?}");
            assert_eq!(stats.draw_calls as usize, draws, "{backend} {asked:?} {view:?}");
            assert_eq!(stats.triangles, triangles, "{backend} {asked:?} {view:?}");
        }
        let path = dir.join(format!("{backend}.png"));
        target.save_png(&ctx, &path).unwrap();
        assert_eq!(image::open(&path).unwrap().into_rgba8(), target.read_rgba8(&ctx).unwrap(), "{backend}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
