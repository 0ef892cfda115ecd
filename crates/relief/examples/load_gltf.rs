//! Loads a model file (glTF, GLB or OBJ) and renders it, framed by a camera that fits its bounds
//! and lit by the default light rig, to a PNG.
//!
//! `cargo run --release -p relief --example load_gltf -- assets/corpus/gltf/<model>.gltf model.png`

use anyhow::Context;
use relief_render::{BackendChoice, FrameOptions, GpuContext, OffscreenTarget, RenderTarget, Renderer};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let Some(model) = args.next() else {
        anyhow::bail!("usage: load_gltf MODEL [OUT.png] (MODEL: a .gltf, .glb or .obj file)");
    };
    let out = args.next().unwrap_or_else(|| "model.png".into());

    // Import errors name the file and what is wrong in it; nothing here can panic on a bad file.
    let imported = relief_assets::import(&model).with_context(|| format!("loading {model}"))?;
    let mut scene = imported.to_scene();
    if scene.lights.is_empty() {
        scene.lights = relief_assets::default_light_rig();
    }

    let ctx = GpuContext::new(BackendChoice::Auto)?;
    let target = OffscreenTarget::new(&ctx, 1280, 720, 4)?;
    let mut renderer = Renderer::new(&ctx, target.format(), target.sample_count());
    let mut gpu = renderer.upload(&ctx, &scene)?;
    renderer.render(&ctx, &mut gpu, &scene, &target, &FrameOptions::default())?;
    target.read_rgba8(&ctx)?.save(&out).with_context(|| format!("writing {out}"))?;
    println!("{out}: {} objects, {} lights", scene.objects.len(), scene.lights.len());
    Ok(())
}
