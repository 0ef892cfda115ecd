//! Builds a scene from Rust — a torus with a material whose custom WGSL shader stripes the lit
//! colour, a point light and a camera — without the entity layer, and renders it to a PNG.
//!
//! `cargo run --release -p relief --example custom_material -- custom.png`

use anyhow::Context;
use glam::{Mat4, Vec3};
use relief_core::scene::{Object, Scene};
use relief_core::{Camera, Light, Material, primitives};
use relief_render::{BackendChoice, FrameOptions, GpuContext, OffscreenTarget, RenderTarget, Renderer};

/// A material's custom shader defines `custom_shade`, which receives the lit colour and the
/// surface's UV, position, normal, time and user values (see `Material::custom_shader`).
const STRIPES: &str = "
fn custom_shade(color: vec4<f32>, c: CustomInput) -> vec4<f32> {
    let stripe = step(0.5, fract(c.uv.x * 12.0));
    return vec4<f32>(color.rgb * mix(0.35, 1.0, stripe), color.a);
}
";

fn main() -> anyhow::Result<()> {
    let out = std::env::args().nth(1).unwrap_or_else(|| "custom.png".into());

    let material = Material {
        diffuse: Vec3::new(0.8, 0.35, 0.1),
        specular: Vec3::splat(0.5),
        shininess: 48.0,
        custom_shader: Some(STRIPES.into()),
        ..Material::default()
    };
    let scene = Scene {
        meshes: vec![primitives::torus(1.0, 0.4, 64, 32).into()],
        materials: vec![material],
        objects: vec![Object::new(0, 0, Mat4::from_rotation_x(0.9))],
        lights: vec![Light::point(Vec3::new(2.0, 3.0, 3.0), Vec3::ONE)],
        camera: Camera { position: Vec3::new(0.0, 0.5, 4.0), ..Camera::default() },
        ..Scene::default()
    };

    let ctx = GpuContext::new(BackendChoice::Auto)?;
    let target = OffscreenTarget::new(&ctx, 800, 600, 4)?;
    let mut renderer = Renderer::new(&ctx, target.format(), target.sample_count());
    // A custom shader that does not compile is an error naming the material, here.
    let mut gpu = renderer.upload(&ctx, &scene)?;
    renderer.render(&ctx, &mut gpu, &scene, &target, &FrameOptions::default())?;
    target.read_rgba8(&ctx)?.save(&out).with_context(|| format!("writing {out}"))?;
    println!("{out}");
    Ok(())
}
