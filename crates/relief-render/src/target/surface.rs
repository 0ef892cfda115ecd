//! A window's surface as a target: the swap chain, its format choice and the frame acquired from it.

use super::{Attachments, COLOR_FORMAT, FrameBuffers, RenderTarget, TargetError, check_samples};
use crate::GpuContext;

/// The surface format a window target picks from what the surface offers: [`COLOR_FORMAT`] first
/// (so the window shows what the PNG path writes, and one renderer serves both), then any other
/// sRGB format, then the first offered (colours then look too dark, which the caller may warn of).
fn surface_format(offered: &[wgpu::TextureFormat]) -> Option<wgpu::TextureFormat> {
    offered
        .iter()
        .copied()
        .find(|&f| f == COLOR_FORMAT)
        .or_else(|| offered.iter().copied().find(wgpu::TextureFormat::is_srgb))
        .or_else(|| offered.first().copied())
}

/// A window's swap chain as a target: its depth and MSAA buffers live as long as the size does,
/// while the colour view is the surface texture of the frame being drawn ([`SurfaceFrame`]).
#[derive(Debug)]
pub struct SurfaceTarget {
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    buffers: FrameBuffers,
}

/// One acquired surface texture: draw into it (it is a [`RenderTarget`]), then
/// [`present`](Self::present) it.
#[derive(Debug)]
pub struct SurfaceFrame<'a> {
    texture: wgpu::SurfaceTexture,
    view: wgpu::TextureView,
    target: &'a SurfaceTarget,
}

impl SurfaceTarget {
    /// Configures `surface` for `ctx`'s device at `width` × `height` pixels (clamped to at least
    /// 1 and at most the adapter's limit, since a window may be any size) with `sample_count`
    /// samples. `vsync` waits for the display; without it frames are shown as soon as they are
    /// done where the surface allows.
    pub fn new(
        ctx: &GpuContext,
        surface: wgpu::Surface<'static>,
        width: u32,
        height: u32,
        sample_count: u32,
        vsync: bool,
    ) -> Result<Self, TargetError> {
        check_samples(sample_count)?;
        let caps = surface.get_capabilities(&ctx.adapter);
        let format = surface_format(&caps.formats)
            .ok_or_else(|| TargetError::Surface(format!("offers no format to the {} adapter", ctx.describe())))?;
        let alpha_mode = caps.alpha_modes.first().copied().unwrap_or(wgpu::CompositeAlphaMode::Auto);
        let (width, height) = clamp_size(ctx, width, height);
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            color_space: wgpu::SurfaceColorSpace::Auto,
            width,
            height,
            present_mode: if vsync { wgpu::PresentMode::AutoVsync } else { wgpu::PresentMode::AutoNoVsync },
            desired_maximum_frame_latency: 2,
            alpha_mode,
            view_formats: vec![],
        };
        surface.configure(&ctx.device, &config);
        let buffers = FrameBuffers::new(ctx, width, height, format, sample_count);
        Ok(Self { surface, config, buffers })
    }

    /// Follows the window to a new size (a side of 0, a minimised window, keeps the old size).
    pub fn resize(&mut self, ctx: &GpuContext, width: u32, height: u32) {
        if width == 0 || height == 0 {
            return;
        }
        let (width, height) = clamp_size(ctx, width, height);
        if (width, height) == (self.config.width, self.config.height) {
            return;
        }
        self.config.width = width;
        self.config.height = height;
        self.surface.configure(&ctx.device, &self.config);
        self.buffers = FrameBuffers::new(ctx, width, height, self.config.format, self.buffers.sample_count);
    }

    /// Width and height in pixels, as configured.
    pub fn size(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }

    /// Changes the samples per pixel (the deferred pipeline draws with 1); the renderer must be
    /// rebuilt for the new count.
    pub fn set_sample_count(&mut self, ctx: &GpuContext, sample_count: u32) -> Result<(), TargetError> {
        check_samples(sample_count)?;
        if sample_count != self.buffers.sample_count {
            let (width, height) = self.size();
            self.buffers = FrameBuffers::new(ctx, width, height, self.config.format, sample_count);
        }
        Ok(())
    }

    /// The surface's colour format: [`COLOR_FORMAT`] where the surface offers it, else another
    /// sRGB format, else its first; build the renderer for it.
    pub fn format(&self) -> wgpu::TextureFormat {
        self.config.format
    }

    /// MSAA samples per pixel.
    pub fn sample_count(&self) -> u32 {
        self.buffers.sample_count
    }

    /// The present mode asked for (wgpu resolves the `Auto` modes to what the surface has).
    pub fn present_mode(&self) -> wgpu::PresentMode {
        self.config.present_mode
    }

    /// The next texture to draw into; `Ok(None)` when this frame should be skipped (a timeout,
    /// an occluded window, a swap chain just reconfigured after it went out of date).
    pub fn acquire(&self, ctx: &GpuContext) -> Result<Option<SurfaceFrame<'_>>, TargetError> {
        let texture = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) => t,
            // Drawn anyway: a resize event follows and reconfigures.
            wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => return Ok(None),
            wgpu::CurrentSurfaceTexture::Outdated => {
                self.surface.configure(&ctx.device, &self.config);
                return Ok(None);
            }
            wgpu::CurrentSurfaceTexture::Lost => return Err(TargetError::Surface("was lost".into())),
            wgpu::CurrentSurfaceTexture::Validation => {
                return Err(TargetError::Surface("refused to give a texture (a validation error)".into()));
            }
        };
        let view = texture.texture.create_view(&wgpu::TextureViewDescriptor::default());
        Ok(Some(SurfaceFrame { texture, view, target: self }))
    }
}

fn clamp_size(ctx: &GpuContext, width: u32, height: u32) -> (u32, u32) {
    let max = ctx.device.limits().max_texture_dimension_2d;
    (width.clamp(1, max), height.clamp(1, max))
}

impl SurfaceFrame<'_> {
    /// The surface texture itself (single-sampled, after any resolve), for drawing an overlay over
    /// the rendered frame before it is shown.
    pub fn output_view(&self) -> &wgpu::TextureView {
        &self.view
    }

    /// Shows the frame; call after the renderer submitted its work.
    pub fn present(self, ctx: &GpuContext) {
        ctx.queue.present(self.texture);
    }
}

impl RenderTarget for SurfaceFrame<'_> {
    fn size(&self) -> (u32, u32) {
        self.target.size()
    }

    fn format(&self) -> wgpu::TextureFormat {
        self.target.format()
    }

    fn sample_count(&self) -> u32 {
        self.target.sample_count()
    }

    fn attachments(&self) -> Attachments<'_> {
        self.target.buffers.attachments(&self.view)
    }
}
