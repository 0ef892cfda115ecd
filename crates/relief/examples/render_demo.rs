//! Renders the built-in demo scene (two brick cubes, the right one normal-mapped, one orbiting
//! point light) to a PNG, using only the library crates' public API.
//!
//! `cargo run --release -p relief --example render_demo -- demo.png 1920 1080`

use anyhow::Context;
use relief_core::demo::{DemoOptions, demo_scene};
use relief_render::{BackendChoice, FrameOptions, GpuContext, OffscreenTarget, RenderTarget, Renderer};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let out = args.next().unwrap_or_else(|| "demo.png".into());
    let width = size_arg(args.next(), 1920, "width")?;
    let height = size_arg(args.next(), 1080, "height")?;

    // Auto tries Vulkan, then GL, so the example runs on whatever the machine has.
    let ctx = GpuContext::new(BackendChoice::Auto)?;
    let target = OffscreenTarget::new(&ctx, width, height, 4)?;
    let mut renderer = Renderer::new(&ctx, target.format(), target.sample_count());

    let scene = demo_scene(&DemoOptions { time: 1.0, ..DemoOptions::default() });
    let mut gpu = renderer.upload(&ctx, &scene)?;
    renderer.render(&ctx, &mut gpu, &scene, &target, &FrameOptions::default())?;
    let image = target.read_rgba8(&ctx)?;
    image.save(&out).with_context(|| format!("writing {out}"))?;
    println!("{out}: {width}×{height} on {}", ctx.describe());
    Ok(())
}

fn size_arg(arg: Option<String>, default: u32, what: &str) -> anyhow::Result<u32> {
    match arg {
        None => Ok(default),
        Some(s) => s.parse().with_context(|| format!("the {what} `{s}` is not a whole number of pixels")),
    }
}
