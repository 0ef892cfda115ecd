//! The deferred pipeline's own resources: the G-buffer (albedo, octahedral normal with shininess
//! and shading model, specular colour, the already-final emission + ambient term, and depth), the
//! G-buffer pipeline, and the full-screen lighting pipeline, which rebuilds world positions from the
//! stored depth.

use crate::GpuContext;
use crate::gpu_types::VertexRaw;
use crate::target::DEPTH_FORMAT;

/// The G-buffer's colour targets, in binding order (location `i` of `fs_gbuffer`, binding `i` of
/// the lighting pass's G-buffer group): albedo, normal, specular, emission + ambient, depth.
pub const GBUFFER_FORMATS: [wgpu::TextureFormat; 5] = [
    wgpu::TextureFormat::Rgba8UnormSrgb,
    // Octahedral normal at 16-bit float: under 1e-3 error (tests/normal_encoding).
    wgpu::TextureFormat::Rgba16Float,
    wgpu::TextureFormat::Rgba8Unorm,
    // Emission and ambient are HDR-capable.
    wgpu::TextureFormat::Rgba16Float,
    // Clip-space depth again, as a colour: naga's GLSL output cannot textureLoad a depth texture,
    // and downlevel GL cannot render to R32Float, so the float's bits are stored as an integer.
    wgpu::TextureFormat::R32Uint,
];

/// What each G-buffer target is cleared to: nothing drawn, depth at the far plane.
pub const GBUFFER_CLEAR: [wgpu::Color; 5] = [
    wgpu::Color::TRANSPARENT,
    wgpu::Color::TRANSPARENT,
    wgpu::Color::TRANSPARENT,
    wgpu::Color::TRANSPARENT,
    // The bits of 1.0f32 (0x3f80_0000), the far plane.
    wgpu::Color { r: 1_065_353_216.0, g: 0.0, b: 0.0, a: 0.0 },
];

/// The G-buffer's textures for one target size.
#[derive(Debug)]
pub(crate) struct GBuffer {
    /// Width and height in pixels.
    pub size: (u32, u32),
    /// One view per [`GBUFFER_FORMATS`] entry, in that order.
    pub views: Vec<wgpu::TextureView>,
}

impl GBuffer {
    /// Textures of `width` × `height` pixels, one sample each (the deferred path has no MSAA).
    pub fn new(ctx: &GpuContext, width: u32, height: u32) -> Self {
        let views = GBUFFER_FORMATS
            .iter()
            .map(|&format| {
                ctx.device
                    .create_texture(&wgpu::TextureDescriptor {
                        label: Some("relief g-buffer"),
                        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                        mip_level_count: 1,
                        sample_count: 1,
                        dimension: wgpu::TextureDimension::D2,
                        format,
                        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
                        view_formats: &[],
                    })
                    .create_view(&wgpu::TextureViewDescriptor::default())
            })
            .collect();
        Self { size: (width, height), views }
    }
}

/// The lighting pass's G-buffer bind group layout: binding `i` is G-buffer target `i`, read with
/// `textureLoad` (unfilterable float, and `u32` for the depth bits).
pub(crate) fn gbuffer_layout(ctx: &GpuContext) -> wgpu::BindGroupLayout {
    let color = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: false },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    };
    ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("relief g-buffer"),
        entries: &[
            color(0),
            color(1),
            color(2),
            color(3),
            wgpu::BindGroupLayoutEntry {
                binding: 4,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Uint,
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
        ],
    })
}

/// The bind group for [`gbuffer_layout`] over `gbuffer`'s views.
pub(crate) fn gbuffer_bind_group(
    ctx: &GpuContext,
    layout: &wgpu::BindGroupLayout,
    gbuffer: &GBuffer,
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = gbuffer
        .views
        .iter()
        .enumerate()
        .map(|(i, v)| wgpu::BindGroupEntry { binding: i as u32, resource: wgpu::BindingResource::TextureView(v) })
        .collect();
    ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("relief g-buffer"),
        layout,
        entries: &entries,
    })
}

/// How a pipeline that draws scene meshes differs from the others; everything else (vertex layout,
/// back-face culling, depth test) is shared by [`mesh_pipeline`].
#[derive(Debug)]
pub struct MeshPipeline<'a> {
    /// The pipeline's debug label.
    pub label: &'a str,
    /// The vertex entry point in the module (`vs_world` or `vs_tangent`).
    pub vertex_entry: &'a str,
    /// The fragment entry point in the module.
    pub fragment_entry: &'a str,
    /// The colour targets, with their blend states.
    pub targets: &'a [Option<wgpu::ColorTargetState>],
    /// Write depth (opaque passes) or only test against it (blended).
    pub depth_write: bool,
    /// MSAA samples of the target: 1 or 4.
    pub sample_count: u32,
    /// Draw back faces too (double-sided materials).
    pub double_sided: bool,
}

/// The one builder for every pipeline that draws meshes: forward (opaque and blended, both
/// normal-mapping paths) and the G-buffer pass.
pub fn mesh_pipeline(
    ctx: &GpuContext,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    p: &MeshPipeline<'_>,
) -> wgpu::RenderPipeline {
    ctx.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(p.label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(p.vertex_entry),
            compilation_options: Default::default(),
            buffers: &[Some(VertexRaw::layout())],
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            front_face: wgpu::FrontFace::Ccw,
            cull_mode: if p.double_sided { None } else { Some(wgpu::Face::Back) },
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(p.depth_write),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState { count: p.sample_count, ..Default::default() },
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(p.fragment_entry),
            compilation_options: Default::default(),
            targets: p.targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// The pipeline that fills the G-buffer from the forward module's world-space vertex stage;
/// with `depth_offset` (a parallax depth-offset variant), its fragments write their marched depth.
pub fn gbuffer_pipeline(
    ctx: &GpuContext,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    double_sided: bool,
    depth_offset: bool,
) -> wgpu::RenderPipeline {
    let targets: Vec<Option<wgpu::ColorTargetState>> = GBUFFER_FORMATS
        .iter()
        .map(|&format| Some(wgpu::ColorTargetState { format, blend: None, write_mask: wgpu::ColorWrites::ALL }))
        .collect();
    mesh_pipeline(
        ctx,
        layout,
        module,
        &MeshPipeline {
            label: "relief g-buffer",
            vertex_entry: "vs_world",
            fragment_entry: if depth_offset { "fs_gbuffer_depth" } else { "fs_gbuffer" },
            targets: &targets,
            depth_write: true,
            sample_count: 1,
            double_sided,
        },
    )
}

/// The full-screen lighting pipeline for `frame`'s view and culling, writing the target's colour.
pub fn lighting_pipeline(
    ctx: &GpuContext,
    layout: &wgpu::PipelineLayout,
    format: wgpu::TextureFormat,
    frame: &crate::forward::FrameVariant,
) -> wgpu::RenderPipeline {
    let module = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("relief deferred lighting"),
        source: wgpu::ShaderSource::Wgsl(deferred_source(frame).into()),
    });
    ctx.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("relief deferred lighting"),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_fullscreen"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_deferred"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState { format, blend: None, write_mask: wgpu::ColorWrites::ALL })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// The deferred lighting module for `frame`'s view and culling: the shared library, then the
/// full-screen pass (`lighting.wgsl`). The G-buffer is written by the draw module's `fs_gbuffer`
/// (see [`crate::forward`]).
pub fn deferred_source(frame: &crate::forward::FrameVariant) -> String {
    crate::shader::compose(
        &[&frame.wgsl()],
        &[&crate::shader::lit_pass_library(), &crate::shader::file("deferred/lighting.wgsl")],
    )
}
