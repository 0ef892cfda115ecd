//! Where frames go. The renderer draws into anything that implements [`RenderTarget`]; the offscreen
//! target is the PNG path and the test harness, and a window's surface implements the same
//! trait (its colour view changes every frame, the depth and MSAA buffers do not). This module
//! keeps what both kinds share: the formats, the trait, the errors and the depth and MSAA buffers.

mod offscreen;
mod surface;

pub use offscreen::OffscreenTarget;
pub use surface::{SurfaceFrame, SurfaceTarget};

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
    /// The frame read back could not be written as a PNG.
    #[error("writing {}: {source}", path.display())]
    Write {
        /// The file asked for.
        path: std::path::PathBuf,
        /// Why the encoder or the file system refused.
        source: image::ImageError,
    },
    /// A window surface cannot be drawn to: no format or present mode in common with the adapter,
    /// or the surface was lost.
    #[error("the window surface {0}")]
    Surface(String),
}

/// Depth and (optionally) multisampled colour buffers, shared by offscreen and surface targets.
#[derive(Debug)]
pub(crate) struct FrameBuffers {
    /// The depth buffer, [`DEPTH_FORMAT`], `sample_count` samples.
    pub(crate) depth: wgpu::TextureView,
    /// The multisampled colour buffer in the target's format; `None` when `sample_count` is 1.
    pub(crate) msaa: Option<wgpu::TextureView>,
    /// MSAA samples per pixel.
    pub(crate) sample_count: u32,
}

impl FrameBuffers {
    /// Buffers for a target of `width` × `height` pixels in colour `format`. Does not check the
    /// size or sample count: see [`check_size`] and [`check_samples`].
    pub(crate) fn new(
        ctx: &GpuContext,
        width: u32,
        height: u32,
        format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Self {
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

    /// The views to draw into when `output` is the frame's single-sample colour view: the MSAA
    /// buffer resolving into it where multisampled, else `output` itself.
    pub(crate) fn attachments<'a>(&'a self, output: &'a wgpu::TextureView) -> Attachments<'a> {
        match &self.msaa {
            Some(msaa) => Attachments { color: msaa, resolve: Some(output), depth: &self.depth },
            None => Attachments { color: output, resolve: None, depth: &self.depth },
        }
    }
}

/// Checks a requested size against the adapter's limit, so a bad `--width` is an error, not a panic
/// inside wgpu.
pub(crate) fn check_size(ctx: &GpuContext, width: u32, height: u32) -> Result<(), TargetError> {
    let max = ctx.device.limits().max_texture_dimension_2d;
    if width == 0 || height == 0 || width > max || height > max {
        return Err(TargetError::Size { width, height, max });
    }
    Ok(())
}

/// Accepts the sample counts the renderer supports, 1 and 4.
pub(crate) fn check_samples(sample_count: u32) -> Result<(), TargetError> {
    match sample_count {
        1 | 4 => Ok(()),
        n => Err(TargetError::SampleCount(n)),
    }
}
