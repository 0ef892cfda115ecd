//! Opening the GPU on a window: an instance that knows the display (the GL backend creates its
//! EGL display from it), a surface, and an adapter that can present to it, tried per backend in
//! the order `--backend` gives.

use std::sync::Arc;

use anyhow::{Context, bail};
use relief_render::{BackendChoice, GpuContext, SurfaceTarget};
use winit::event_loop::ActiveEventLoop;
use winit::window::Window;

fn candidates(choice: BackendChoice) -> &'static [wgpu::Backends] {
    match choice {
        BackendChoice::Auto => &[wgpu::Backends::VULKAN, wgpu::Backends::GL],
        BackendChoice::Gl => &[wgpu::Backends::GL],
        BackendChoice::Vulkan => &[wgpu::Backends::VULKAN],
    }
}

/// The device and the window's target.
pub fn open(
    event_loop: &ActiveEventLoop,
    window: &Arc<Window>,
    choice: BackendChoice,
    samples: u32,
    vsync: bool,
) -> anyhow::Result<(GpuContext, SurfaceTarget)> {
    let mut tried = Vec::new();
    for &backends in candidates(choice) {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends,
            display: Some(Box::new(event_loop.owned_display_handle())),
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let surface = match instance.create_surface(Arc::clone(window)) {
            Ok(s) => s,
            Err(e) => {
                tried.push(format!("{backends:?}: no surface: {e}"));
                continue;
            }
        };
        let options = wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: Some(&surface),
            apply_limit_buckets: false,
        };
        let adapter = match pollster::block_on(instance.request_adapter(&options)) {
            Ok(a) => a,
            Err(e) => {
                tried.push(format!("{backends:?}: {e}"));
                continue;
            }
        };
        let ctx = GpuContext::from_adapter(instance, adapter)?;
        let size = window.inner_size();
        let target = SurfaceTarget::new(&ctx, surface, size.width, size.height, samples, vsync)
            .with_context(|| format!("--msaa {samples} on a {}×{} window", size.width, size.height))?;
        return Ok((ctx, target));
    }
    bail!("no GPU adapter can draw to this window ({}); try --backend gl or --backend vulkan", tried.join("; "))
}
