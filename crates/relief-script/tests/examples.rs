//! Every `examples/*.lua` loads, animates and renders: small frames on GL (llvmpipe wherever Mesa
//! is), checked to show something besides the clear colour.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use relief_core::world::World;
use relief_render::{BackendChoice, FrameOptions, GpuContext, OffscreenTarget, RenderTarget, Renderer};
use relief_script::{Script, ScriptOptions};

fn examples_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn gl_context() -> Option<GpuContext> {
    match GpuContext::new(BackendChoice::Gl) {
        Ok(ctx) => Some(ctx),
        Err(e) => {
            let required = std::env::var("RELIEF_REQUIRE_BACKENDS").unwrap_or_default();
            assert!(!required.split(',').any(|b| b.trim() == "gl"), "GL is required but unavailable: {e}");
            relief_core::test_support::skipped("example renders", &format!("GL unavailable: {e}"));
            None
        }
    }
}

/// Loads an example, runs three frames of updates and renders the last one at 160×90.
fn render_example(ctx: &GpuContext, name: &str) -> (World, image::RgbaImage) {
    let path = examples_dir().join(name);
    let world = World::new();
    let mut script = Script::load(&path, world.clone(), ScriptOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    for frame in 0..3 {
        script.update(1.0 / 12.0, frame as f32 / 12.0).unwrap_or_else(|e| panic!("{e}"));
    }
    assert!(script.settle(std::time::Duration::from_secs(10)));
    script.check_threads().unwrap_or_else(|e| panic!("{e}"));
    let target = OffscreenTarget::new(ctx, 160, 90, 1).unwrap();
    let mut renderer = Renderer::new(ctx, target.format(), target.sample_count());
    let scene = world.snapshot();
    let mut gpu = renderer.upload(ctx, &scene).unwrap();
    renderer.render(ctx, &mut gpu, &scene, &target, &FrameOptions::default()).unwrap();
    (world, target.read_rgba8(ctx).unwrap())
}

/// Pixels that are not the clear colour (corner pixel taken as the background).
fn covered(image: &image::RgbaImage) -> usize {
    let bg = *image.get_pixel(0, 0);
    image.pixels().filter(|p| p.0.iter().zip(bg.0).any(|(&a, b)| a.abs_diff(b) > 6)).count()
}

#[test]
fn every_example_renders() {
    let Some(ctx) = gl_context() else { return };
    let mut names: Vec<String> = std::fs::read_dir(examples_dir())
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".lua"))
        .collect();
    names.sort();
    for required in
        ["demo.lua", "orbit_light.lua", "fifty_lights.lua", "hierarchy.lua", "walk_room.lua", "surface_detail.lua"]
    {
        assert!(names.iter().any(|n| n == required), "examples/{required} is missing");
    }
    for name in &names {
        let (world, image) = render_example(&ctx, name);
        let n = covered(&image);
        assert!(n > 160 * 90 / 20, "{name}: only {n} pixels differ from the background");
        let scene = world.snapshot();
        assert!(!scene.objects.is_empty() && !scene.lights.is_empty(), "{name}: no models or no lights");
        if name == "demo.lua" {
            assert_eq!(scene.objects.len(), 2, "demo: two cubes");
            assert_eq!(scene.lights.len(), 1, "demo: one light");
            let mapped: Vec<bool> =
                scene.objects.iter().map(|o| scene.materials[o.material].normal_texture.is_some()).collect();
            assert_eq!(mapped, vec![false, true], "demo: the left cube diffuse only, the right normal-mapped");
        }
        if name == "fifty_lights.lua" {
            assert_eq!(scene.lights.len(), 50);
        }
        if name == "surface_detail.lua" {
            use relief_core::SurfaceDetail;
            let methods: Vec<SurfaceDetail> =
                scene.objects.iter().map(|o| scene.materials[o.material].effective_surface_detail()).collect();
            let expected = [
                SurfaceDetail::None,
                SurfaceDetail::Bump,
                SurfaceDetail::ParallaxOcclusion,
                SurfaceDetail::Displacement,
            ];
            assert_eq!(methods, expected, "surface_detail: the four tiles");
            assert_eq!(scene.materials[scene.objects[3].material].displacement_edge_pixels, 3.0);
        }
    }
}

#[test]
fn the_demo_script_matches_the_built_in_demo() {
    let Some(ctx) = gl_context() else { return };
    let (world, from_script) = render_example(&ctx, "demo.lua");
    // Three updates ran; the last at t = 2/12 s.
    let t = 2.0 / 12.0;
    let scene = world.snapshot();
    let light = &scene.lights[0];
    let relief_core::LightKind::Point { position, .. } = light.kind else { panic!("demo light is a point light") };
    assert!((position - relief_core::demo::light_position(t)).length() < 1e-4, "{position}");

    let builtin = relief_core::demo::demo_scene(&relief_core::demo::DemoOptions { time: t, ..Default::default() });
    let target = OffscreenTarget::new(&ctx, 160, 90, 1).unwrap();
    let mut renderer = Renderer::new(&ctx, target.format(), target.sample_count());
    let mut gpu = renderer.upload(&ctx, &builtin).unwrap();
    renderer.render(&ctx, &mut gpu, &builtin, &target, &FrameOptions::default()).unwrap();
    let reference = target.read_rgba8(&ctx).unwrap();
    let differing = from_script
        .pixels()
        .zip(reference.pixels())
        .filter(|(a, b)| a.0.iter().zip(b.0).any(|(&x, y)| x.abs_diff(y) > 3))
        .count();
    assert!(differing < 160 * 90 / 100, "{differing} pixels differ between demo.lua and the built-in demo");
}

/// `walk_room.lua` is playable: held keys walk and turn the camera with the lamp in hand, walls
/// stop the player, and a key press switches the lamp, all through the input a viewer delivers.
#[test]
fn the_walk_room_example_walks_turns_and_switches_its_lamp_on_input() {
    use relief_core::world::props;
    use relief_script::{InputEvent, InputState};
    let world = World::new();
    let path = examples_dir().join("walk_room.lua");
    let mut script = Script::load(&path, world.clone(), ScriptOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let find = |name: &str| world.depth_first().into_iter().find(|&id| world.name(id).unwrap() == name).unwrap();
    let (eye, lamp) = (find("eye"), find("carried lamp"));
    let position = |id| world.get_as::<glam::Vec3>(id, props::POSITION).unwrap();
    let start = position(eye);

    let mut input = InputState::default();
    let frames = |input: &InputState, script: &mut Script, n: usize| {
        script.set_input(input);
        for _ in 0..n {
            script.update(0.1, 0.0).unwrap_or_else(|e| panic!("{e}"));
        }
    };
    // Nothing pressed (as under `relief render`): nobody moves.
    frames(&input, &mut script, 5);
    assert_eq!(position(eye), start);
    // W for one second at 2.2 units a second: 2.2 further down −Z, the lamp ahead of the eye.
    input.apply(&InputEvent::Key { key: "w".into(), pressed: true });
    frames(&input, &mut script, 10);
    let walked = position(eye) - start;
    assert!((walked.z + 2.2).abs() < 1e-3 && walked.x.abs() < 1e-4, "{walked}");
    assert!(position(lamp).z < position(eye).z, "the lamp is carried ahead");
    // Far longer than the room: the far wall stops the player at its margin.
    frames(&input, &mut script, 100);
    assert!((position(eye).z - (-8.0 + 0.35)).abs() < 1e-3, "{}", position(eye));
    input.apply(&InputEvent::Key { key: "w".into(), pressed: false });
    // Turning left a quarter turn: the camera then looks towards −X.
    input.apply(&InputEvent::Key { key: "left".into(), pressed: true });
    frames(&input, &mut script, 1);
    let turned = world.get_as::<glam::Quat>(eye, props::ROTATION).unwrap() * glam::Vec3::NEG_Z;
    assert!(turned.x < -0.1, "turning left looks left: {turned}");
    // L switches the lamp from warm to cool.
    let colour = || world.with_properties(lamp, |p| p.get_color(props::COLOR)).unwrap().unwrap();
    let warm = colour();
    assert!(script.input_event(&InputEvent::Key { key: "l".into(), pressed: true }).unwrap());
    let cool = colour();
    assert!(warm.x > warm.z && cool.z > cool.x, "{warm} then {cool}");
}
