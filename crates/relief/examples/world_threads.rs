//! Writes to a `World` from another thread while the main thread renders frames from it. The
//! world's properties are thread-safe; each frame renders a consistent snapshot of them.
//!
//! `cargo run --release -p relief --example world_threads -- frames/`

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::Context;
use glam::Vec3;
use relief_core::property::Value;
use relief_core::world::{World, props};
use relief_core::{Material, primitives};
use relief_render::{BackendChoice, FrameOptions, GpuContext, OffscreenTarget, RenderTarget, Renderer};

fn main() -> anyhow::Result<()> {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "frames".into()));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;

    let world = Arc::new(World::new());
    let mesh = world.add_mesh(primitives::uv_sphere(1.0, 48, 24));
    let material = world.add_material(Material { diffuse: Vec3::new(0.2, 0.5, 0.9), ..Material::default() });
    world.spawn_model(world.root(), "ball", mesh, material)?;
    let light = world.spawn_point_light(world.root(), "sun", Vec3::new(3.0, 2.0, 2.0), Vec3::ONE)?;
    let camera = world.spawn_camera(world.root(), "camera", Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 0.8)?;
    world.set_active_camera(camera)?;

    // The writer moves the light around the ball until the renderer is done.
    let done = Arc::new(AtomicBool::new(false));
    let writer = {
        let (world, done) = (Arc::clone(&world), Arc::clone(&done));
        std::thread::spawn(move || -> anyhow::Result<u32> {
            let mut steps = 0u32;
            while !done.load(Ordering::Relaxed) {
                let angle = steps as f32 * 0.05;
                let position = Vec3::new(3.0 * angle.cos(), 2.0, 3.0 * angle.sin());
                world.set(light, props::POSITION, Value::Vec3(position))?;
                steps += 1;
                std::thread::sleep(Duration::from_millis(2));
            }
            Ok(steps)
        })
    };

    let ctx = GpuContext::new(BackendChoice::Auto)?;
    let target = OffscreenTarget::new(&ctx, 640, 480, 4)?;
    let mut renderer = Renderer::new(&ctx, target.format(), target.sample_count());
    let mut gpu = None;
    for frame in 0..4 {
        let scene = world.snapshot();
        renderer.render_uploading(&ctx, &mut gpu, &scene, &target, &FrameOptions::default())?;
        let path = dir.join(format!("frame{frame}.png"));
        target.save_png(&ctx, &path)?;
        println!("{}: light at {:?}", path.display(), world.get(light, props::POSITION)?);
    }
    done.store(true, Ordering::Relaxed);
    let steps = writer.join().map_err(|_| anyhow::anyhow!("the writer thread panicked"))??;
    println!("the writer moved the light {steps} times while 4 frames rendered");
    Ok(())
}
