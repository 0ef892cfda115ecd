//! Where frames go. The renderer draws into anything that implements [`RenderTarget`]; the offscreen
//! target here is the PNG path and the test harness, and a window's surface implements the same
//! trait (its colour view changes every frame, the depth and MSAA buffers do not).

use crate::GpuContext;

/// The colour format of every target: 8-bit sRGB, so shaders write linear light and the hardware
/// encodes it once (the thesis's gamma step done right).
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// The depth format of every target and pipeline: 32-bit float, cleared to 1.0 (far), compared with
/// `Less`.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The views a render pass writes this frame.
#[derive(Debug)]
pub struct Attachments<'a> {
    /// The multisampled buffer when MSAA is on, else the final colour view.
    pub color: &'a wgpu::TextureView,
    /// The final colour view when MSAA is on.
    pub resolve: Option<&'a wgpu::TextureView>,
    /// The depth buffer, [`DEPTH_FORMAT`], with the colour's sample count.
    pub depth: &'a wgpu::TextureView,
}

/// Something a [`Renderer`](crate::Renderer) draws into: a colour view (with MSAA buffer and
/// resolve target where multisampled) and a depth buffer of one size.
pub trait RenderTarget {
    /// Width and height in pixels.
    fn size(&self) -> (u32, u32);
    /// The colour format the final view has; a renderer is built for one format.
    fn format(&self) -> wgpu::TextureFormat;
    /// MSAA samples per pixel: 1 or 4.
    fn sample_count(&self) -> u32;
    /// The views to draw into this frame.
    fn attachments(&self) -> Attachments<'_>;
    /// Width over height, for the camera's projection.
    fn aspect(&self) -> f32 {
        let (w, h) = self.size();
        w as f32 / h as f32
    }
}

/// Why a target could not be created or read back.
#[derive(Debug, thiserror::Error)]
pub enum TargetError {
    /// A side is zero or larger than the adapter's largest 2D texture.
    #[error("target size {width}×{height} is invalid: both sides must be between 1 and {max} on this adapter")]
    Size {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
        /// The adapter's largest texture side in pixels.
        max: u32,
    },
    /// A sample count other than 1 or 4 (the counts every adapter supports).
    #[error("MSAA sample count {0} is not supported; use 1 or 4")]
    SampleCount(u32),
    /// The copy to the CPU failed (a lost device, a failed map); the message is wgpu's.
    #[error("reading the frame back failed: {0}")]
    Readback(String),
    /// A window surface cannot be drawn to: no format or present mode in common with the adapter,
    /// or the surface was lost.
    #[error("the window surface {0}")]
    Surface(String),
}

/// Depth and (optionally) multisampled colour buffers, shared by offscreen and surface targets.
#[derive(Debug)]
pub struct FrameBuffers {
    /// The depth buffer, [`DEPTH_FORMAT`], `sample_count` samples.
    pub depth: wgpu::TextureView,
    /// The multisampled colour buffer in the target's format; `None` when `sample_count` is 1.
    pub msaa: Option<wgpu::TextureView>,
    /// MSAA samples per pixel.
    pub sample_count: u32,
}

impl FrameBuffers {
    /// Buffers for a target of `width` × `height` pixels in colour `format`. Does not check the
    /// size or sample count: see [`check_size`] and [`check_samples`].
    pub fn new(ctx: &GpuContext, width: u32, height: u32, format: wgpu::TextureFormat, sample_count: u32) -> Self {
        let size = wgpu::Extent3d { width, height, depth_or_array_layers: 1 };
        let make = |label, format, usage| {
            ctx.device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size,
                    mip_level_count: 1,
                    sample_count,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage,
                    view_formats: &[],
                })
                .create_view(&wgpu::TextureViewDescriptor::default())
        };
        let depth = make("relief depth", DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT);
        let msaa =
            (sample_count > 1).then(|| make("relief msaa colour", format, wgpu::TextureUsages::RENDER_ATTACHMENT));
        Self { depth, msaa, sample_count }
    }
}

/// Checks a requested size against the adapter's limit, so a bad `--width` is an error, not a panic
/// inside wgpu.
pub fn check_size(ctx: &GpuContext, width: u32, height: u32) -> Result<(), TargetError> {
    let max = ctx.device.limits().max_texture_dimension_2d;
    if width == 0 || height == 0 || width > max || height > max {
        return Err(TargetError::Size { width, height, max });
    }
    Ok(())
}

/// Accepts the sample counts the renderer supports, 1 and 4.
pub fn check_samples(sample_count: u32) -> Result<(), TargetError> {
    match sample_count {
        1 | 4 => Ok(()),
        n => Err(TargetError::SampleCount(n)),
    }
}

/// An sRGB texture that can be read back to the CPU.
#[derive(Debug)]
pub struct OffscreenTarget {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    buffers: FrameBuffers,
    width: u32,
    height: u32,
}

impl OffscreenTarget {
    /// A [`COLOR_FORMAT`] target of `width` × `height` pixels with `sample_count` samples (1 or 4),
    /// checked against the adapter's limits.
    pub fn new(ctx: &GpuContext, width: u32, height: u32, sample_count: u32) -> Result<Self, TargetError> {
        check_size(ctx, width, height)?;
        check_samples(sample_count)?;
        let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("relief offscreen colour"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: COLOR_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let buffers = FrameBuffers::new(ctx, width, height, COLOR_FORMAT, sample_count);
        Ok(Self { texture, view, buffers, width, height })
    }

    /// The single-sample colour texture a frame ends in (after any resolve), for drawing over the
    /// rendered frame (an overlay) before it is read back.
    pub fn output_view(&self) -> &wgpu::TextureView {
        &self.view
    }

    /// Copies the frame to the CPU, waiting for all GPU work before it. Rows are copied at wgpu's
    /// 256-byte alignment and repacked tightly.
    pub fn read_rgba8(&self, ctx: &GpuContext) -> Result<image::RgbaImage, TargetError> {
        let unpadded = self.width * 4;
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let padded = unpadded.div_ceil(align) * align;
        let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("relief readback"),
            size: padded as u64 * self.height as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder =
            ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("relief readback") });
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d { width: self.width, height: self.height, depth_or_array_layers: 1 },
        );
        ctx.queue.submit([encoder.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        buffer.map_async(wgpu::MapMode::Read, .., move |result| {
            let _ = tx.send(result);
        });
        ctx.wait().map_err(|e| TargetError::Readback(e.to_string()))?;
        rx.recv()
            .map_err(|e| TargetError::Readback(e.to_string()))?
            .map_err(|e| TargetError::Readback(e.to_string()))?;
        let mut pixels = Vec::with_capacity(unpadded as usize * self.height as usize);
        {
            let mapped = buffer.get_mapped_range(..).map_err(|e| TargetError::Readback(e.to_string()))?;
            for row in mapped.chunks_exact(padded as usize) {
                pixels.extend_from_slice(&row[..unpadded as usize]);
            }
        }
        buffer.unmap();
        image::RgbaImage::from_raw(self.width, self.height, pixels)
            .ok_or_else(|| TargetError::Readback("readback size mismatch".into()))
    }
}

impl RenderTarget for OffscreenTarget {
    fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    fn format(&self) -> wgpu::TextureFormat {
        COLOR_FORMAT
    }

    fn sample_count(&self) -> u32 {
        self.buffers.sample_count
    }

    fn attachments(&self) -> Attachments<'_> {
        match &self.buffers.msaa {
            Some(msaa) => Attachments { color: msaa, resolve: Some(&self.view), depth: &self.buffers.depth },
            None => Attachments { color: &self.view, resolve: None, depth: &self.buffers.depth },
        }
    }
}

/// The surface format a window target picks from what the surface offers: [`COLOR_FORMAT`] first
/// (so the window shows what the PNG path writes, and one renderer serves both), then any other
/// sRGB format, then the first offered (colours then look too dark, which the caller may warn of).
pub fn surface_format(offered: &[wgpu::TextureFormat]) -> Option<wgpu::TextureFormat> {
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

    /// The surface's colour format (see [`surface_format`]); build the renderer for it.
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
        let buffers = &self.target.buffers;
        match &buffers.msaa {
            Some(msaa) => Attachments { color: msaa, resolve: Some(&self.view), depth: &buffers.depth },
            None => Attachments { color: &self.view, resolve: None, depth: &buffers.depth },
        }
    }
}
