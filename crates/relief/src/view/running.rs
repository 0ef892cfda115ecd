//! What exists once the window does: the window, the device and its swap chain, the renderers
//! and their uploads of the scene, and the panel's egui; and drawing a frame with them.

use std::sync::Arc;

use anyhow::Context;
use relief_core::scene::Scene;
use relief_render::{FrameOptions, GpuContext, GpuScene, Renderer, SurfaceFrame, SurfaceTarget};
use winit::event_loop::ActiveEventLoop;
use winit::window::Window;

use super::gui::Gui;
use crate::cli::ViewArgs;

pub struct Running {
    pub window: Arc<Window>,
    pub ctx: GpuContext,
    pub target: SurfaceTarget,
    pub gui: Gui,
    pub renderers: Renderers,
}

/// The renderers and their uploads of the scene.
pub struct Renderers {
    pub renderer: Renderer,
    pub gpu: Option<GpuScene>,
    /// For screenshots when the surface's format is not the PNG path's.
    pub shot: Option<(Renderer, Option<GpuScene>)>,
    /// `--dev`: a renderer built from the saved engine shaders, used once it has drawn a frame.
    rebuilt: Option<Renderer>,
}

/// A frame drawn, or not: what [`Renderers::draw`] did.
pub struct Drawn<'t> {
    /// The window's texture with the scene in it; `None` when the surface had none this frame.
    pub frame: anyhow::Result<Option<SurfaceFrame<'t>>>,
    /// The rebuilt engine shaders were used from this frame on.
    pub rebuilt: bool,
    /// The rebuilt engine shaders failed (the last good ones drew).
    pub rebuild_failed: Option<anyhow::Error>,
}

impl Running {
    /// Opens the window at `size` and the GPU on it, `samples` per pixel.
    pub fn open(
        event_loop: &ActiveEventLoop,
        args: &ViewArgs,
        title: &str,
        size: winit::dpi::PhysicalSize<u32>,
        samples: u32,
    ) -> anyhow::Result<Self> {
        let attributes = Window::default_attributes().with_title(title).with_inner_size(size);
        let window = Arc::new(event_loop.create_window(attributes).context("creating the window")?);
        let (ctx, target) = super::window::open(event_loop, &window, args.gpu.backend.into(), samples, !args.no_vsync)?;
        if !target.format().is_srgb() {
            eprintln!("relief: warning: the window offers no sRGB format ({:?}); colours look darker", target.format());
        }
        let renderer = window_renderer(&ctx, target.format(), target.sample_count());
        println!("relief view: {} ({:?}, {:?})", ctx.describe(), target.format(), target.present_mode());
        let gui = Gui::new(&window, &ctx, target.format());
        let renderers = Renderers { renderer, gpu: None, shot: None, rebuilt: None };
        Ok(Self { window, ctx, target, gui, renderers })
    }

    /// `samples` per pixel from the next frame, with a renderer to match.
    pub fn set_sample_count(&mut self, samples: u32) -> anyhow::Result<()> {
        if samples != self.target.sample_count() {
            self.target.set_sample_count(&self.ctx, samples)?;
            let r = &mut self.renderers;
            r.renderer = window_renderer(&self.ctx, self.target.format(), samples);
            r.gpu = None;
            r.shot = None;
        }
        Ok(())
    }
}

impl Renderers {
    /// The scene changed: its meshes and materials are uploaded afresh.
    pub fn forget_scene(&mut self) {
        self.gpu = None;
        if let Some((_, gpu)) = &mut self.shot {
            *gpu = None;
        }
    }

    /// The engine's shaders changed: a renderer is built from them, to be tried next frame.
    pub fn rebuild(&mut self, ctx: &GpuContext, target: &SurfaceTarget) {
        self.rebuilt = Some(window_renderer(ctx, target.format(), target.sample_count()));
    }

    /// Renders `scene` into the window's next texture: with the rebuilt renderer if there is
    /// one (which replaces the running one once it has drawn), else with the running one.
    pub fn draw<'t>(
        &mut self,
        ctx: &GpuContext,
        target: &'t SurfaceTarget,
        scene: &Scene,
        options: &FrameOptions,
    ) -> Drawn<'t> {
        let mut outcome = Drawn { frame: Ok(None), rebuilt: false, rebuild_failed: None };
        if let Some(mut rebuilt) = self.rebuilt.take() {
            let mut gpu = None;
            match draw(ctx, target, &mut rebuilt, &mut gpu, scene, options) {
                Ok(frame) => {
                    self.renderer = rebuilt;
                    self.gpu = gpu;
                    self.shot = None;
                    outcome.rebuilt = true;
                    outcome.frame = Ok(frame);
                    return outcome;
                }
                Err(e) => outcome.rebuild_failed = Some(e),
            }
        }
        outcome.frame = draw(ctx, target, &mut self.renderer, &mut self.gpu, scene, options);
        outcome
    }
}

/// Acquires the window's next texture and renders `scene` into it (uploading the scene first
/// when it is new); `None` when the surface has no texture this frame.
fn draw<'t>(
    ctx: &GpuContext,
    target: &'t SurfaceTarget,
    renderer: &mut Renderer,
    gpu: &mut Option<GpuScene>,
    scene: &Scene,
    options: &FrameOptions,
) -> anyhow::Result<Option<SurfaceFrame<'t>>> {
    let Some(frame) = target.acquire(ctx)? else { return Ok(None) };
    renderer.render_uploading(ctx, gpu, scene, &frame, options)?;
    Ok(Some(frame))
}

/// The window's renderer: a displacement refined for the camera is refined again in the
/// background as the camera moves, so moving does not stall frames (screenshots made apart from
/// the window keep refining in the frame, so they show exactly their view).
fn window_renderer(ctx: &GpuContext, format: wgpu::TextureFormat, samples: u32) -> Renderer {
    let mut renderer = Renderer::new(ctx, format, samples);
    renderer.set_background_refinement(true);
    renderer
}
