//! Image regression of the built-in demo against a committed reference, scored with NVIDIA's FLIP
//! (a perceptual difference, so the few levels by which GL and Vulkan rasterisers disagree do not
//! count, while a moved light or a broken normal map does).
//!
//! A reference made from the engine's own output can only say that nothing changed, so it is
//! accepted only when two oracles that do not share the code path under test agree with it (see
//! `common::oracle`): the unculled render, and the CPU mirror of the equations on sampled pixels.
//! Every run checks the committed reference that way before comparing with it, and blessing a new one
//! refuses to write it unless the check passes.
//!
//! To (re)create the reference: delete it and run
//! `RELIEF_BLESS=1 cargo test -p relief-render --test regression`; it is taken from the GL backend.

#![allow(clippy::unwrap_used)]

mod common;

use std::path::PathBuf;
use std::sync::Mutex;

use image::{DynamicImage, RgbImage};
use relief_core::demo::{self, DemoOptions};
use relief_render::{BackendChoice, FrameOptions, GpuContext, OffscreenTarget, RenderTarget, Renderer};

const WIDTH: u32 = 480;
const HEIGHT: u32 = 270;
const MSAA: u32 = 4;
/// Mean FLIP allowed between a render and the reference. Measured on Mesa 22.3 llvmpipe
/// (2026-12-21): GL against the GL reference 0.000009, Vulkan (lavapipe) 0.000011;
/// the bound is about twice the larger. A driver that rasterises MSAA edges differently (a real
/// GPU) may need a measured bound of its own; the light moved by 0.01 s of its 8 s orbit gives
/// 0.0039, which the old bound of 0.01 let through (0.05 s: 0.012).
const MAX_MEAN_FLIP: f32 = 0.000_025;
/// Mean FLIP the moved-light render (t = 2 s) must exceed. It measures 0.1399 on both llvmpipe
/// backends; this floor leaves a margin of almost 3× below that and 5× above [`MAX_MEAN_FLIP`], so
/// the two tests together show the metric separates "same image" from "different image".
const MIN_MOVED_LIGHT_FLIP: f32 = 0.05;

/// Serialises blessing, so two tests that both find the reference missing do not both write it.
static REFERENCE_LOCK: Mutex<()> = Mutex::new(());

fn reference_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/reference/demo-480x270.png")
}

fn render_demo(ctx: &GpuContext, options: &DemoOptions) -> RgbImage {
    let target = OffscreenTarget::new(ctx, WIDTH, HEIGHT, MSAA).unwrap();
    let mut renderer = Renderer::new(ctx, target.format(), target.sample_count());
    let scene = demo::demo_scene(options);
    let mut gpu = renderer.upload(ctx, &scene).unwrap();
    renderer.render(ctx, &mut gpu, &scene, &target, &FrameOptions::default()).unwrap();
    // FLIP ignores alpha, and the target is opaque anyway.
    DynamicImage::ImageRgba8(target.read_rgba8(ctx).unwrap()).into_rgb8()
}

/// Loads the reference, or writes it from the GL render when it is missing and `RELIEF_BLESS=1`.
fn reference(contexts: &[(BackendChoice, GpuContext)]) -> RgbImage {
    let _guard = REFERENCE_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let path = reference_path();
    if !path.exists() {
        assert!(
            std::env::var("RELIEF_BLESS").is_ok_and(|v| v == "1"),
            "reference image {} is missing; create it from the GL backend with \
             `RELIEF_BLESS=1 cargo test -p relief-render --test regression`, look at it, and commit it",
            path.display()
        );
        let (_, gl) = contexts
            .iter()
            .find(|(choice, _)| *choice == BackendChoice::Gl)
            .expect("RELIEF_BLESS takes the reference from the GL backend, which is unavailable here");
        let image = render_demo(gl, &DemoOptions::default());
        check_against_oracles("candidate reference (GL)", gl, &image);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        image.save(&path).unwrap();
        eprintln!(
            "\n*** NOTICE: RELIEF_BLESS=1: wrote a new reference {} from the GL backend; look at it before committing\n",
            path.display()
        );
        return image;
    }
    let image = image::open(&path).unwrap_or_else(|e| panic!("reading reference {}: {e}", path.display())).into_rgb8();
    assert_eq!(image.dimensions(), (WIDTH, HEIGHT), "reference {} has the wrong size; re-bless it", path.display());
    // The reference came from GL; on another backend the unculled render may differ from it by the
    // few levels rasterisers disagree by, so the exact check runs where GL is.
    let (choice, ctx) = contexts.iter().find(|(c, _)| *c == BackendChoice::Gl).unwrap_or(&contexts[0]);
    check_against_oracles(&format!("committed reference, checked on {choice}"), ctx, &image);
    image
}

/// Refuses a reference that the unculled render or the CPU mirror of the equations disagrees with.
fn check_against_oracles(label: &str, ctx: &GpuContext, image: &RgbImage) {
    let scene = demo::demo_scene(&DemoOptions::default());
    let rgba = DynamicImage::ImageRgb8(image.clone()).into_rgba8();
    let report = common::oracle::check(ctx, &scene, &rgba, (WIDTH, HEIGHT), MSAA, &FrameOptions::default(), 6);
    let tolerance = if ctx.backend() == wgpu::Backend::Gl { 1 } else { 3 };
    common::oracle::assert_agrees(label, &report, tolerance, 200);
}

/// The README's first command renders the demo at 1920×1080 with 4× MSAA and every default; that
/// frame, at that size, is held to the same two oracles on every backend.
#[test]
fn the_readme_demo_at_the_default_size_agrees_with_both_oracles() {
    let size = (1920, 1080);
    let scene = demo::demo_scene(&DemoOptions::default());
    for (choice, ctx) in common::contexts() {
        let image = common::oracle::render(&ctx, &scene, size, MSAA, &FrameOptions::default());
        let report = common::oracle::check(&ctx, &scene, &image, size, MSAA, &FrameOptions::default(), 24);
        common::oracle::assert_agrees(&format!("demo at 1920×1080 on {choice}"), &report, 1, 600);
    }
}

fn flip_image(image: &RgbImage) -> nv_flip::FlipImageRgb8 {
    nv_flip::FlipImageRgb8::with_data(image.width(), image.height(), image.as_raw())
}

/// The FLIP error map of `test` against `reference`, and its mean.
fn flip(reference: &RgbImage, test: &RgbImage) -> (nv_flip::FlipImageFloat, f32) {
    let error_map = nv_flip::flip(flip_image(reference), flip_image(test), nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mean = nv_flip::FlipPool::from_image(&error_map).mean();
    (error_map, mean)
}

#[test]
fn demo_matches_reference_on_every_backend() {
    let contexts = common::contexts();
    let reference = reference(&contexts);
    let mut failures = Vec::new();
    for (choice, ctx) in &contexts {
        let actual = render_demo(ctx, &DemoOptions::default());
        let (error_map, mean) = flip(&reference, &actual);
        eprintln!("demo on {choice} ({}): mean FLIP {mean:.6} against the reference", ctx.describe());
        if mean.is_nan() || mean > MAX_MEAN_FLIP {
            let dir = common::artifact_dir();
            let actual_path = dir.join(format!("demo-{choice}-actual.png"));
            let difference_path = dir.join(format!("demo-{choice}-difference.png"));
            actual.save(&actual_path).unwrap();
            let lut = error_map.apply_color_lut(&nv_flip::magma_lut());
            RgbImage::from_raw(lut.width(), lut.height(), lut.to_vec()).unwrap().save(&difference_path).unwrap();
            failures.push(format!(
                "{choice}: mean FLIP {mean:.6} > {MAX_MEAN_FLIP}; actual {}, difference {}",
                actual_path.display(),
                difference_path.display()
            ));
        }
    }
    assert!(failures.is_empty(), "demo differs from {}:\n{}", reference_path().display(), failures.join("\n"));
}

#[test]
fn moved_light_is_detected() {
    let contexts = common::contexts();
    let reference = reference(&contexts);
    // Guards the premise: the light really is elsewhere at t = 2 s (a quarter orbit).
    assert!(demo::light_position(2.0).distance(demo::light_position(0.0)) > 1.0);
    for (choice, ctx) in &contexts {
        let moved = render_demo(ctx, &DemoOptions { time: 2.0, ..DemoOptions::default() });
        let (_, mean) = flip(&reference, &moved);
        eprintln!("demo with the light moved on {choice}: mean FLIP {mean:.6}");
        assert!(
            mean > MIN_MOVED_LIGHT_FLIP,
            "{choice}: moving the light changed mean FLIP by only {mean:.6}; the comparison is blind"
        );
    }
}
