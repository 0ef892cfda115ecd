//! Texture upload: formats chosen by colour space (sRGB colour, linear data), mip chains built on the
//! CPU (in linear light for sRGB images, so mips do not darken), and samplers from the texture's
//! filter and wrap modes.

use relief_core::shading::{linear_to_srgb, srgb_to_linear};
use relief_core::texture::{ColorSpace, Filter, Texture, Wrap};

use crate::GpuContext;

#[derive(Debug)]
pub struct GpuTexture {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    pub sampler: wgpu::Sampler,
}

#[derive(Debug, thiserror::Error)]
#[error("texture {index} is {width}×{height}, larger than this adapter's limit of {max}")]
pub struct TextureTooLarge {
    pub index: usize,
    pub width: u32,
    pub height: u32,
    pub max: u32,
}

/// Halves an RGBA8 image (box filter, odd edges clamped), averaging colour in linear light when
/// `srgb`; alpha is always linear.
pub fn downsample(width: u32, height: u32, data: &[u8], srgb: bool) -> (u32, u32, Vec<u8>) {
    let (w2, h2) = ((width / 2).max(1), (height / 2).max(1));
    // One table lookup per texel channel instead of a power function: the inputs are only 256 codes.
    static DECODE: std::sync::OnceLock<[[f32; 256]; 2]> = std::sync::OnceLock::new();
    let tables = DECODE.get_or_init(|| {
        let linear: [f32; 256] = std::array::from_fn(|c| c as f32 / 255.0);
        [linear, linear.map(srgb_to_linear)]
    });
    let table = &tables[usize::from(srgb)];
    let decode = |c: u8| table[c as usize];
    let encode = |c: f32| ((if srgb { linear_to_srgb(c) } else { c.clamp(0.0, 1.0) }) * 255.0).round() as u8;
    let mut out = Vec::with_capacity(w2 as usize * h2 as usize * 4);
    for y in 0..h2 {
        for x in 0..w2 {
            let mut sum = [0.0f32; 4];
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let sx = (x * 2 + dx).min(width - 1) as usize;
                let sy = (y * 2 + dy).min(height - 1) as usize;
                let i = (sy * width as usize + sx) * 4;
                for c in 0..3 {
                    sum[c] += decode(data[i + c]);
                }
                sum[3] += data[i + 3] as f32 / 255.0;
            }
            for (c, s) in sum.iter().enumerate() {
                let avg = s / 4.0;
                out.push(if c == 3 { (avg * 255.0).round() as u8 } else { encode(avg) });
            }
        }
    }
    (w2, h2, out)
}

fn address_mode(wrap: Wrap) -> wgpu::AddressMode {
    match wrap {
        Wrap::Repeat => wgpu::AddressMode::Repeat,
        Wrap::ClampToEdge => wgpu::AddressMode::ClampToEdge,
        Wrap::MirroredRepeat => wgpu::AddressMode::MirrorRepeat,
    }
}

fn filter_mode(filter: Filter) -> wgpu::FilterMode {
    match filter {
        Filter::Nearest => wgpu::FilterMode::Nearest,
        Filter::Linear => wgpu::FilterMode::Linear,
    }
}

/// Mip levels 1 and up of a texture that wants mipmaps (none otherwise): CPU work only, so
/// [`crate::Renderer::upload`] builds the chains of many textures in parallel.
pub fn mip_levels(texture: &Texture) -> Vec<(u32, u32, Vec<u8>)> {
    if !texture.mipmaps {
        return Vec::new();
    }
    let srgb = texture.color_space == ColorSpace::Srgb;
    let count = texture.width.max(texture.height).ilog2();
    let mut levels: Vec<(u32, u32, Vec<u8>)> = Vec::with_capacity(count as usize);
    for _ in 0..count {
        let (w, h, data) =
            levels.last().map_or((texture.width, texture.height, &texture.rgba8), |(w, h, d)| (*w, *h, d));
        levels.push(downsample(w, h, data, srgb));
    }
    levels
}

pub fn upload(ctx: &GpuContext, index: usize, texture: &Texture, label: &str) -> Result<GpuTexture, TextureTooLarge> {
    upload_with_mips(ctx, index, texture, &mip_levels(texture), label)
}

/// [`upload`] with the mip levels already built by [`mip_levels`].
pub fn upload_with_mips(
    ctx: &GpuContext,
    index: usize,
    texture: &Texture,
    levels: &[(u32, u32, Vec<u8>)],
    label: &str,
) -> Result<GpuTexture, TextureTooLarge> {
    let max = ctx.device.limits().max_texture_dimension_2d;
    if texture.width > max || texture.height > max {
        return Err(TextureTooLarge { index, width: texture.width, height: texture.height, max });
    }
    let srgb = texture.color_space == ColorSpace::Srgb;
    let format = if srgb { wgpu::TextureFormat::Rgba8UnormSrgb } else { wgpu::TextureFormat::Rgba8Unorm };
    let mip_count = levels.len() as u32 + 1;
    let gpu = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: texture.width, height: texture.height, depth_or_array_layers: 1 },
        mip_level_count: mip_count,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let level0 = (texture.width, texture.height, texture.rgba8.as_slice());
    let all = std::iter::once(level0).chain(levels.iter().map(|(w, h, d)| (*w, *h, d.as_slice())));
    for (mip, (w, h, data)) in all.enumerate() {
        ctx.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &gpu,
                mip_level: mip as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            data,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(w * 4), rows_per_image: Some(h) },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
    }
    let view = gpu.create_view(&wgpu::TextureViewDescriptor::default());
    let filter = filter_mode(texture.filter);
    let sampler = ctx.device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some(label),
        address_mode_u: address_mode(texture.wrap_u),
        address_mode_v: address_mode(texture.wrap_v),
        address_mode_w: wgpu::AddressMode::ClampToEdge,
        mag_filter: filter,
        min_filter: filter,
        mipmap_filter: if texture.mipmaps && filter == wgpu::FilterMode::Linear {
            wgpu::MipmapFilterMode::Linear
        } else {
            wgpu::MipmapFilterMode::Nearest
        },
        ..Default::default()
    });
    Ok(GpuTexture { texture: gpu, view, sampler })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mip_chains_run_down_to_one_texel() {
        let rgba8: Vec<u8> = (0..8 * 2 * 4).map(|i| (i * 7 % 256) as u8).collect();
        let mut t = Texture::new(8, 2, rgba8, ColorSpace::Srgb).unwrap();
        let levels = mip_levels(&t);
        let sizes: Vec<(u32, u32)> = levels.iter().map(|(w, h, _)| (*w, *h)).collect();
        assert_eq!(sizes, vec![(4, 1), (2, 1), (1, 1)]);
        assert_eq!(levels[0].2, downsample(8, 2, &t.rgba8, true).2);
        assert_eq!(levels[2].2, downsample(2, 1, &levels[1].2, true).2);
        t.mipmaps = false;
        assert!(mip_levels(&t).is_empty());
    }

    #[test]
    fn srgb_downsampling_averages_light_not_codes() {
        // Black and white average to 50 % light, which sRGB stores as 188, not 128.
        let data = [0, 0, 0, 255, 255, 255, 255, 255, 0, 0, 0, 255, 255, 255, 255, 255];
        let (w, h, out) = downsample(2, 2, &data, true);
        assert_eq!((w, h), (1, 1));
        assert_eq!(out, vec![188, 188, 188, 255]);
        let (_, _, linear) = downsample(2, 2, &data, false);
        assert_eq!(linear, vec![128, 128, 128, 255]);
    }

    #[test]
    fn odd_sizes_clamp_at_the_edge() {
        let data: Vec<u8> = (0..3 * 4).map(|i| if i % 4 == 3 { 255 } else { (i / 4 * 100) as u8 }).collect();
        let (w, h, out) = downsample(3, 1, &data, false);
        assert_eq!((w, h), (1, 1));
        assert_eq!(out[0], 50);
    }
}
