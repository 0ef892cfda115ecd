//! The entity layer under the renderer: 8 threads × 100,000 property writes while GPU frames are
//! rendered from snapshots, and the pool table drawn from the hierarchy.

#![allow(clippy::unwrap_used)]

mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use std::thread;

use glam::Vec3;
use relief_core::property::Value;
use relief_core::world::{World, props};
use relief_core::{Material, primitives};
use relief_render::{FrameOptions, OffscreenTarget, RenderTarget, Renderer};

#[test]
fn writers_on_eight_threads_while_frames_render() {
    const THREADS: usize = 8;
    const UPDATES: i64 = 100_000;
    let world = World::new();
    let mesh = world.add_mesh(primitives::cube(0.3));
    let material = world.add_material(Material::default());
    world.spawn_camera(world.root(), "camera", Vec3::new(0.0, 0.0, 6.0), Vec3::ZERO, 0.9).unwrap();
    world.spawn_point_light(world.root(), "lamp", Vec3::new(0.0, 2.0, 4.0), Vec3::ONE).unwrap();
    let cubes: Vec<_> = (0..THREADS)
        .map(|t| {
            let id = world.spawn_model(world.root(), &format!("cube {t}"), mesh, material).unwrap();
            world.set(id, props::POSITION, Value::Vec3(Vec3::new(t as f32 * 0.5 - 1.75, 0.0, 0.0))).unwrap();
            id
        })
        .collect();
    // The GPU is ready (and one frame drawn) before the writers start, so frames and writes overlap.
    let (_, ctx) = common::contexts().swap_remove(0);
    let target = OffscreenTarget::new(&ctx, 64, 48, 1).unwrap();
    let mut renderer = Renderer::new(&ctx, target.format(), 1);
    let mut gpu = renderer.upload(&ctx, &world.snapshot()).unwrap();
    renderer.render(&ctx, &mut gpu, &world.snapshot(), &target, &FrameOptions::default()).unwrap();
    let writing = Arc::new(AtomicBool::new(true));
    let writers: Vec<_> = cubes
        .iter()
        .enumerate()
        .map(|(t, &id)| {
            let world = world.clone();
            thread::spawn(move || {
                for i in 0..UPDATES {
                    let y = (i % 100) as f32 / 100.0 - 0.5;
                    world
                        .with_properties(id, |p| {
                            p.set(props::POSITION, Value::Vec3(Vec3::new(t as f32 * 0.5 - 1.75, y, 0.0))).unwrap();
                            p.set(props::SCALE, Value::Vec3(Vec3::splat(1.0 + y))).unwrap();
                        })
                        .unwrap();
                    world.set(id, "counter", Value::Int(i)).unwrap();
                }
            })
        })
        .collect();

    let (mut frames, mut frames_during_writes) = (0, 0);
    while !writers.iter().all(|w| w.is_finished()) || frames < 3 {
        let during = !writers.iter().all(|w| w.is_finished());
        let scene = world.snapshot();
        for object in &scene.objects {
            let (scale, _, translation) = object.world_from_local.to_scale_rotation_translation();
            assert!((scale.x - (1.0 + translation.y)).abs() < 1e-4, "half-applied transform in a frame");
        }
        renderer.render(&ctx, &mut gpu, &scene, &target, &FrameOptions::default()).unwrap();
        target.read_rgba8(&ctx).unwrap();
        frames += 1;
        frames_during_writes += usize::from(during);
    }
    writing.store(false, Ordering::Release);
    for w in writers {
        w.join().expect("a writer panicked");
    }
    for &id in &cubes {
        assert_eq!(world.get_as::<i64>(id, "counter"), Ok(UPDATES - 1));
    }
    eprintln!("{} writes while {frames_during_writes} of {frames} frames rendered", THREADS as i64 * UPDATES);
    assert!(frames_during_writes >= 1, "at least one frame overlapped the writes");
    assert!(!writing.load(Ordering::Acquire));
}
