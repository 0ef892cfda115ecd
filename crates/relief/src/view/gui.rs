//! egui on top of the rendered frame: winit events in, one egui pass per displayed frame, its
//! triangles drawn over the frame's final (resolved) colour texture in a pass of their own, so the
//! renderer's passes and MSAA never see the panel.
//!
//! Two egui renderers are kept from the start, one for the window's format and one for the PNG
//! path's: egui sends its font atlas once, and a renderer made later would never receive it.

use egui_wgpu::ScreenDescriptor;
use relief_render::GpuContext;
use relief_render::target::COLOR_FORMAT;
use winit::window::Window;

/// One egui pass's output, ready to be painted (on the window, and again on a screenshot).
pub struct Painted {
    primitives: Vec<egui::ClippedPrimitive>,
    pixels_per_point: f32,
}

pub struct Gui {
    pub ctx: egui::Context,
    state: egui_winit::State,
    /// One per output format; texture updates go to all of them.
    renderers: Vec<(wgpu::TextureFormat, egui_wgpu::Renderer)>,
    free_after_paint: Vec<egui::TextureId>,
}

impl std::fmt::Debug for Gui {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Gui").field("formats", &self.renderers.iter().map(|(f, _)| f).collect::<Vec<_>>()).finish()
    }
}

impl Gui {
    pub fn new(window: &Window, gpu: &GpuContext, window_format: wgpu::TextureFormat) -> Self {
        let ctx = egui::Context::default();
        let max_texture = gpu.device.limits().max_texture_dimension_2d as usize;
        let state = egui_winit::State::new(
            ctx.clone(),
            egui::ViewportId::ROOT,
            window,
            Some(window.scale_factor() as f32),
            None,
            Some(max_texture),
        );
        let mut formats = vec![window_format];
        if window_format != COLOR_FORMAT {
            formats.push(COLOR_FORMAT);
        }
        let renderers = formats
            .into_iter()
            .map(|format| {
                // Dithering adds noise meant to hide banding; screenshots compared in tests must be
                // reproducible, and the panel has no gradients to band.
                let options = egui_wgpu::RendererOptions { dithering: false, ..Default::default() };
                (format, egui_wgpu::Renderer::new(&gpu.device, format, options))
            })
            .collect();
        Self { ctx, state, renderers, free_after_paint: Vec::new() }
    }

    /// Gives egui a window event; true when egui used it (a click on the panel, typing in a
    /// field), so the camera and the script should not also act on it.
    pub fn on_event(&mut self, window: &Window, event: &winit::event::WindowEvent) -> bool {
        self.state.on_window_event(window, event).consumed
    }

    /// Whether a text field has the keyboard.
    pub fn wants_keyboard(&self) -> bool {
        self.ctx.egui_wants_keyboard_input()
    }

    /// Runs one egui pass with `ui` and uploads the textures it changed.
    pub fn run(&mut self, window: &Window, gpu: &GpuContext, ui: impl FnMut(&egui::Context)) -> Painted {
        // The last pass's frees, now that its frame (and any screenshot of it) has been painted.
        for id in std::mem::take(&mut self.free_after_paint) {
            for (_, renderer) in &mut self.renderers {
                renderer.free_texture(&id);
            }
        }
        let input = self.state.take_egui_input(window);
        let mut output = self.ctx.run_pass(input, ui);
        self.state.handle_platform_output(window, std::mem::take(&mut output.platform_output));
        let mut deltas = std::mem::take(&mut output.textures_delta);
        for (_, renderer) in &mut self.renderers {
            for (id, image) in &deltas.set {
                for delta in image {
                    renderer.update_texture(&gpu.device, &gpu.queue, *id, delta);
                }
            }
        }
        deltas.set.clear();
        self.free_after_paint = deltas.free.drain().collect();
        let primitives = self.ctx.tessellate(std::mem::take(&mut output.shapes), output.pixels_per_point);
        Painted { primitives, pixels_per_point: output.pixels_per_point }
    }

    /// Instead of [`run`](Self::run) when nothing is shown: egui's pending input is dropped (it
    /// would pile up) and nothing is painted.
    pub fn skip(&mut self, window: &Window) -> Painted {
        let _ = self.state.take_egui_input(window);
        Painted { primitives: Vec::new(), pixels_per_point: window.scale_factor() as f32 }
    }

    /// Draws `painted` over `view` (of `format`, `size` pixels), keeping what is there.
    pub fn paint(
        &mut self,
        gpu: &GpuContext,
        format: wgpu::TextureFormat,
        view: &wgpu::TextureView,
        size: (u32, u32),
        painted: &Painted,
    ) -> anyhow::Result<()> {
        if painted.primitives.is_empty() {
            // Nothing shown (panel hidden, no error): no pass at all, so the window's frame costs
            // what the renderer's does.
            return Ok(());
        }
        let Some((_, renderer)) = self.renderers.iter_mut().find(|(f, _)| *f == format) else {
            anyhow::bail!("the panel has no renderer for {format:?}");
        };
        let screen = ScreenDescriptor { size_in_pixels: [size.0, size.1], pixels_per_point: painted.pixels_per_point };
        let mut encoder =
            gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("relief view panel") });
        let uploads = renderer.update_buffers(&gpu.device, &gpu.queue, &mut encoder, &painted.primitives, &screen);
        {
            let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("relief view panel"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            renderer.render(&mut pass.forget_lifetime(), &painted.primitives, &screen);
        }
        gpu.queue.submit(uploads.into_iter().chain([encoder.finish()]));
        Ok(())
    }
}
