//! Texture upload: formats chosen by colour space (sRGB colour, linear data), mip chains built on the
//! CPU (in linear light for sRGB images, so mips do not darken), and samplers from the texture's
//! filter and wrap modes.

use relief_core::texture::{ColorSpace, Filter, MipLevel, Texture, Wrap};

use crate::GpuContext;

/// An uploaded texture with its default view and its sampler.
#[derive(Debug)]
pub struct GpuTexture {
    /// `Rgba8UnormSrgb` for sRGB textures, `Rgba8Unorm` for linear data, with every mip level.
    /// Drawing needs only the view; the texture is kept as what was uploaded.
    #[allow(dead_code)]
    pub texture: wgpu::Texture,
    /// A view of every mip level.
    pub view: wgpu::TextureView,
    /// Filtering and wrapping from the texture's own settings.
    pub sampler: wgpu::Sampler,
}

/// A texture with a side larger than the adapter's largest 2D texture.
#[derive(Debug, thiserror::Error)]
#[error("texture {index} is {width}×{height}, larger than this adapter's limit of {max}")]
pub struct TextureTooLarge {
    /// The texture's index in `scene.textures`.
    pub index: usize,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The adapter's largest texture side in pixels.
    pub max: u32,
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

/// Uploads a texture with its mip chain: the one it carries ([`Texture::has_mips`]), else one
/// built here.
pub fn upload(ctx: &GpuContext, index: usize, texture: &Texture, label: &str) -> Result<GpuTexture, TextureTooLarge> {
    let built;
    let levels = if texture.has_mips() {
        texture.mips.as_slice()
    } else {
        built = texture.mip_chain();
        built.as_slice()
    };
    upload_with_mips(ctx, index, texture, levels, label)
}

/// [`upload`] with the mip levels given (levels 1 and down; empty for none).
pub fn upload_with_mips(
    ctx: &GpuContext,
    index: usize,
    texture: &Texture,
    levels: &[MipLevel],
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
    let all = std::iter::once(level0).chain(levels.iter().map(|l| (l.width, l.height, l.rgba8.as_slice())));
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
