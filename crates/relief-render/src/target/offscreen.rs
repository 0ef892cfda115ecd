//! The offscreen target: an sRGB texture the PNG path and the tests draw into and read back.

use super::{Attachments, COLOR_FORMAT, FrameBuffers, RenderTarget, TargetError, check_samples, check_size};
use crate::GpuContext;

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

    /// Reads the frame back ([`read_rgba8`](Self::read_rgba8)) and writes it to `path` as a PNG.
    pub fn save_png(&self, ctx: &GpuContext, path: impl AsRef<std::path::Path>) -> Result<(), TargetError> {
        let path = path.as_ref();
        self.read_rgba8(ctx)?
            .save_with_format(path, image::ImageFormat::Png)
            .map_err(|source| TargetError::Write { path: path.to_path_buf(), source })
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
        self.buffers.attachments(&self.view)
    }
}
