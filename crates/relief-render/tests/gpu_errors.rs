//! wgpu errors are errors: a refused call inside a frame, an upload or `GpuContext::scoped`
//! comes back as a `GpuError` naming what was being done, and one outside any scope is kept for
//! `take_uncaptured_error` instead of panicking the process (wgpu's default handler).

#![allow(clippy::unwrap_used)]

mod common;

use relief_core::demo::{self, DemoOptions};
use relief_render::{FrameOptions, GpuContext, OffscreenTarget, RenderTarget, Renderer};

/// A buffer that may be mapped for reading and writing at once, which WebGPU forbids.
fn bad_buffer(ctx: &GpuContext) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("relief test: read-and-write mapped"),
        size: 16,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::MAP_WRITE,
        mapped_at_creation: false,
    })
}

#[test]
fn a_refused_call_is_an_error_naming_what_was_done() {
    for (backend, ctx) in common::contexts() {
        let err = ctx.scoped("the test's buffer", || bad_buffer(&ctx)).unwrap_err();
        assert_eq!(err.what, "the test's buffer", "{backend}");
        assert!(err.to_string().starts_with("the GPU refused the test's buffer: "), "{backend}: {err}");
        assert!(ctx.take_uncaptured_error().is_none(), "{backend}: the scope caught it");
        // A good call in a scope is its value.
        let ok = ctx.scoped("a good buffer", || {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: None,
                size: 16,
                usage: wgpu::BufferUsages::UNIFORM,
                mapped_at_creation: false,
            })
        });
        assert!(ok.is_ok(), "{backend}: {ok:?}");
    }
}

#[test]
fn an_uncaught_error_is_kept_not_a_panic_and_the_next_frame_reports_it() {
    for (backend, ctx) in common::contexts() {
        drop(bad_buffer(&ctx));
        let first = ctx.take_uncaptured_error().unwrap_or_else(|| panic!("{backend}: the error was kept"));
        assert!(!first.message.is_empty(), "{backend}");
        assert!(ctx.take_uncaptured_error().is_none(), "{backend}: taken once");

        // An error left by other work is reported by the frame after it, then frames go on.
        let scene = demo::demo_scene(&DemoOptions::default());
        let target = OffscreenTarget::new(&ctx, 64, 36, 1).unwrap();
        let mut renderer = Renderer::new(&ctx, target.format(), target.sample_count());
        let mut gpu = renderer.upload(&ctx, &scene).unwrap();
        drop(bad_buffer(&ctx));
        let options = FrameOptions::default();
        let err = renderer.render(&ctx, &mut gpu, &scene, &target, &options).unwrap_err();
        assert!(matches!(err, relief_render::RenderError::Gpu(_)), "{backend}: {err}");
        renderer.render(&ctx, &mut gpu, &scene, &target, &options).unwrap();
    }
}

#[test]
fn a_bad_mesh_is_refused_by_index_when_it_first_reaches_the_gpu() {
    use relief_core::scene::SceneError;
    // Meshes are validated once, when uploaded, not every frame; a mesh swapped in later is still
    // validated before it is drawn.
    let (_, ctx) = common::contexts().swap_remove(0);
    let mut scene = demo::demo_scene(&DemoOptions::default());
    let target = OffscreenTarget::new(&ctx, 64, 36, 1).unwrap();
    let mut renderer = Renderer::new(&ctx, target.format(), target.sample_count());
    let mut gpu = renderer.upload(&ctx, &scene).unwrap();
    let options = FrameOptions::default();
    renderer.render(&ctx, &mut gpu, &scene, &target, &options).unwrap();

    let mut broken = (*scene.meshes[0]).clone();
    broken.indices[0] = broken.positions.len() as u32;
    scene.meshes.push(broken.into());
    let err = renderer.render(&ctx, &mut gpu, &scene, &target, &options).unwrap_err();
    assert!(
        matches!(err, relief_render::RenderError::Scene(SceneError::Mesh { mesh, .. }) if mesh == scene.meshes.len() - 1),
        "{err}"
    );
    assert!(renderer.upload(&ctx, &scene).is_err(), "a fresh upload refuses it too");
    scene.meshes.pop();
    renderer.render(&ctx, &mut gpu, &scene, &target, &options).unwrap();
}
