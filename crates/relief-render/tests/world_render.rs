//! The entity layer under the renderer: writer threads contend on shared entities while GPU frames
//! are rendered from snapshots, and every frame is read back and checked — each cube is drawn
//! where the snapshot it came from put it, whole — and the last frame shows the last writes.

#![allow(clippy::unwrap_used)]

mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread;
use std::time::{Duration, Instant};

use glam::{Vec2, Vec3};
use image::RgbaImage;
use relief_core::property::Value;
use relief_core::scene::Scene;
use relief_core::world::{EntityId, World, props};
use relief_core::{Material, primitives};
use relief_render::{FrameOptions, OffscreenTarget, RenderTarget, Renderer};

const SIZE: (u32, u32) = (160, 120);
/// Unlit, so a cube's pixels are exactly its colour whatever the light does.
const COLOURS: [Vec3; 4] = [Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE];
const COLUMNS: [f32; 4] = [-2.25, -0.75, 0.75, 2.25];

/// Which cube a pixel belongs to, by its colour; `None` for the background.
fn cube_of(p: [u8; 4]) -> Option<usize> {
    let [r, g, b] = [p[0] > 128, p[1] > 128, p[2] > 128];
    let dark = |c: u8| c < 64;
    match (r, g, b) {
        (true, true, true) => Some(3),
        (true, false, false) if dark(p[1]) && dark(p[2]) => Some(0),
        (false, true, false) if dark(p[0]) && dark(p[2]) => Some(1),
        (false, false, true) if dark(p[0]) && dark(p[1]) => Some(2),
        _ => None,
    }
}

/// Centroid and pixel count of each cube in the image.
fn measure(image: &RgbaImage) -> [(Vec2, u32); 4] {
    let mut sums = [(Vec2::ZERO, 0u32); 4];
    for (x, y, p) in image.enumerate_pixels() {
        if let Some(k) = cube_of(p.0) {
            sums[k].0 += Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            sums[k].1 += 1;
        }
    }
    sums.map(|(sum, n)| (if n > 0 { sum / n as f32 } else { Vec2::NAN }, n))
}

/// Where the centre of `object` lands on the target, in pixels from the top left.
fn projected_centre(scene: &Scene, object: usize) -> Vec2 {
    let aspect = SIZE.0 as f32 / SIZE.1 as f32;
    let centre = scene.objects[object].world_from_local.transform_point3(Vec3::ZERO);
    let ndc = scene.camera.clip_from_world(aspect).project_point3(centre);
    Vec2::new((ndc.x * 0.5 + 0.5) * SIZE.0 as f32, (0.5 - ndc.y * 0.5) * SIZE.1 as f32)
}

/// Checks that the frame drawn from `scene` shows every cube where `scene` put it. A cube is
/// symmetric, so its pixels' centroid is its centre's projection to within perspective's skew.
fn check_frame(scene: &Scene, image: &RgbaImage, label: &str) {
    let measured = measure(image);
    for (k, &(centroid, count)) in measured.iter().enumerate() {
        let expected = projected_centre(scene, k);
        assert!(count > 40, "{label}: cube {k} covers only {count} pixels");
        assert!(
            centroid.distance(expected) < 1.0,
            "{label}: cube {k} drawn at {centroid}, but its snapshot puts it at {expected}"
        );
    }
}

fn setup() -> (World, Vec<EntityId>) {
    let world = World::new();
    let mesh = world.add_mesh(primitives::cube(0.6));
    world.spawn_camera(world.root(), "camera", Vec3::new(0.0, 0.0, 8.0), Vec3::ZERO, 0.9).unwrap();
    world.spawn_point_light(world.root(), "lamp", Vec3::new(0.0, 2.0, 4.0), Vec3::ONE).unwrap();
    let cubes = COLOURS
        .iter()
        .zip(COLUMNS)
        .enumerate()
        .map(|(k, (&diffuse, x))| {
            let material = world.add_material(Material { diffuse, unlit: true, ..Material::default() });
            let id = world.spawn_model(world.root(), &format!("cube {k}"), mesh, material).unwrap();
            world.set(id, props::POSITION, Value::Vec3(Vec3::new(x, 0.0, 0.0))).unwrap();
            id
        })
        .collect();
    (world, cubes)
}

/// Eight writers, two per cube, move the cubes up and down (position and scale in one write) while
/// frames render from snapshots. Every frame is read back and checked against its snapshot; the
/// frames must have caught the cubes mid-way; after a last write from this thread, the frame shows
/// exactly that.
#[test]
fn frames_rendered_while_eight_threads_write_show_each_snapshot() {
    const WRITERS: usize = 8;
    const MIN_WRITES: i64 = 20_000;
    const MIN_FRAMES: usize = 20;
    let (world, cubes) = setup();
    let (_, ctx) = common::contexts().swap_remove(0);
    let target = OffscreenTarget::new(&ctx, SIZE.0, SIZE.1, 1).unwrap();
    let mut renderer = Renderer::new(&ctx, target.format(), 1);
    let mut gpu = renderer.upload(&ctx, &world.snapshot()).unwrap();
    let options = FrameOptions::default();

    // The resting frame, before any writer: the oracle is the projection, not an earlier render.
    let scene = world.snapshot();
    renderer.render(&ctx, &mut gpu, &scene, &target, &options).unwrap();
    check_frame(&scene, &target.read_rgba8(&ctx).unwrap(), "resting frame");

    let enough_frames = Arc::new(AtomicBool::new(false));
    let writers: Vec<_> = (0..WRITERS)
        .map(|w| {
            let (world, enough_frames) = (world.clone(), enough_frames.clone());
            let (id, x) = (cubes[w % cubes.len()], COLUMNS[w % cubes.len()]);
            thread::spawn(move || {
                let deadline = Instant::now() + Duration::from_secs(120);
                let mut i = 0i64;
                while (i < MIN_WRITES || !enough_frames.load(Ordering::Acquire)) && Instant::now() < deadline {
                    let y = ((i * 37 + w as i64 * 11) % 200) as f32 / 100.0 - 1.0;
                    world
                        .with_properties(id, |p| {
                            p.set(props::POSITION, Value::Vec3(Vec3::new(x, y, 0.0))).unwrap();
                            p.set(props::SCALE, Value::Vec3(Vec3::splat(1.0 + 0.2 * y))).unwrap();
                        })
                        .unwrap();
                    i += 1;
                }
                i
            })
        })
        .collect();

    let (mut frames, mut changed_frames) = (0usize, 0usize);
    let mut previous: Vec<f32> = Vec::new();
    let started = Instant::now();
    while !writers.iter().all(|w| w.is_finished()) {
        let scene = world.snapshot();
        for (k, object) in scene.objects.iter().enumerate() {
            let (scale, _, t) = object.world_from_local.to_scale_rotation_translation();
            assert!((scale.x - (1.0 + 0.2 * t.y)).abs() < 1e-4, "cube {k}: half-applied transform in a frame");
        }
        renderer.render(&ctx, &mut gpu, &scene, &target, &options).unwrap();
        check_frame(&scene, &target.read_rgba8(&ctx).unwrap(), &format!("frame {frames}"));
        frames += 1;
        let heights: Vec<f32> = scene.objects.iter().map(|o| o.world_from_local.w_axis.y).collect();
        changed_frames += usize::from(heights != previous);
        previous = heights;
        if frames >= MIN_FRAMES {
            enough_frames.store(true, Ordering::Release);
        }
        assert!(started.elapsed() < Duration::from_secs(180), "frames and writes did not finish (deadlock?)");
    }
    let writes: Vec<i64> = writers.into_iter().map(|w| w.join().expect("a writer panicked")).collect();
    eprintln!("{writes:?} writes while {frames} frames rendered and were checked");
    // Frames that differ from the one before show the writes and the frames overlapped.
    assert!(changed_frames >= MIN_FRAMES / 2, "only {changed_frames} of {frames} frames saw the cubes move");

    // The last write wins: set known places from here and the next frame shows them.
    let last = [0.9f32, -0.6, 0.3, -0.95];
    for ((&id, x), y) in cubes.iter().zip(COLUMNS).zip(last) {
        world.set(id, props::POSITION, Value::Vec3(Vec3::new(x, y, 0.0))).unwrap();
        world.set(id, props::SCALE, Value::Vec3(Vec3::ONE)).unwrap();
    }
    let scene = world.snapshot();
    renderer.render(&ctx, &mut gpu, &scene, &target, &options).unwrap();
    let image = target.read_rgba8(&ctx).unwrap();
    check_frame(&scene, &image, "frame after the last writes");
    // And independently of the snapshot: from the values written, through the camera's projection.
    let aspect = SIZE.0 as f32 / SIZE.1 as f32;
    for (k, ((x, y), (centroid, _))) in COLUMNS.iter().zip(last).zip(measure(&image)).enumerate() {
        let ndc = scene.camera.clip_from_world(aspect).project_point3(Vec3::new(*x, y, 0.0));
        let expected = Vec2::new((ndc.x * 0.5 + 0.5) * SIZE.0 as f32, (0.5 - ndc.y * 0.5) * SIZE.1 as f32);
        assert!(centroid.distance(expected) < 1.0, "cube {k} at {centroid}, written to land at {expected}");
    }
}
