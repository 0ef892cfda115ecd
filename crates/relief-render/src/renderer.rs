//! The forward renderer: pipelines for both normal-mapping paths, GPU copies of a scene's meshes,
//! textures and materials, and the per-frame pass (uniforms, lights, opaque then sorted blended draws).

use std::collections::HashMap;
use std::sync::Arc;

use glam::{Mat4, Vec3};
use relief_core::ShadingModel;
use relief_core::scene::{Scene, SceneError};
use relief_core::texture::{ColorSpace, Texture};
use wgpu::util::DeviceExt;

use relief_core::clusters::ClusterGrid;

use crate::cull::{self, GpuCuller};
use crate::deferred::{self, GBuffer};
use crate::gpu_types::{FrameRaw, FrameSettings, LightRaw, MaterialRaw, ObjectRaw, VertexRaw, ViewMode};
use crate::storage::GrowBuffer;
use crate::target::RenderTarget;
use crate::texture::{self, GpuTexture, TextureTooLarge};
use crate::{GpuContext, shader};

/// Which space normal mapping (and lighting) happens in. Both give the same image within tolerance;
/// the thesis claims the tangent-space path is cheaper, `relief bench` measures it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum NormalPath {
    /// Light and camera vectors moved into tangent space per vertex (thesis appendices, corrected).
    #[default]
    TangentSpace,
    /// The map's normal moved into world space per fragment.
    WorldSpace,
}

impl NormalPath {
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "tangent" | "tangent-space" => Some(Self::TangentSpace),
            "world" | "world-space" => Some(Self::WorldSpace),
            _ => None,
        }
    }
}

/// Forward (one pass, lights per fragment) or deferred (G-buffer, then lighting per pixel).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Pipeline {
    #[default]
    Forward,
    /// Opaque objects through the G-buffer; blended ones forward afterwards with the same lights.
    Deferred,
}

impl Pipeline {
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "forward" => Some(Self::Forward),
            "deferred" => Some(Self::Deferred),
            _ => None,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameOptions {
    pub pipeline: Pipeline,
    /// Clustered light culling (forward+ and tiled deferred); off applies every light everywhere.
    pub culling: bool,
    pub normal_path: NormalPath,
    pub view: ViewMode,
    /// Forces one reflection model on every material.
    pub shading_override: Option<ShadingModel>,
    /// Linear RGB.
    pub clear_color: Vec3,
    /// Seconds, for materials' custom shaders (`CustomInput::time`).
    pub time: f32,
}

impl Default for FrameOptions {
    fn default() -> Self {
        Self {
            pipeline: Pipeline::Forward,
            culling: true,
            normal_path: NormalPath::TangentSpace,
            view: ViewMode::Shaded,
            shading_override: None,
            clear_color: Vec3::splat(0.02),
            time: 0.0,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("invalid scene: {0}")]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Texture(#[from] TextureTooLarge),
    #[error("the scene has {lights} lights; this adapter's storage buffers hold at most {max}")]
    TooManyLights { lights: usize, max: usize },
    #[error(
        "the {lights} lights' cluster lists could need {entries} entries; this adapter's storage buffers hold \
         at most {max}: use fewer or shorter-range lights, or --culling off"
    )]
    ClusterListsTooLarge { lights: usize, entries: usize, max: usize },
    #[error(
        "{lights} lights with culling off: on this software adapter a pixel can loop over at most {max} \
         lights (Mesa ends longer shader loops early); use --culling on"
    )]
    TooManyUnculledLights { lights: usize, max: usize },
    #[error("target format {0:?} or sample count {1} differs from the renderer's; create a renderer for it")]
    TargetMismatch(wgpu::TextureFormat, u32),
    #[error("the deferred pipeline renders without MSAA: use a target with one sample (--msaa 1)")]
    DeferredMsaa,
    #[error("material {material}: its custom shader does not compile: {message}")]
    Shader { material: usize, message: String },
}

/// The most lights an unculled frame may have on an adapter with a shader loop budget
/// ([`GpuContext::loop_limited`]): [`relief_core::clusters::SHADER_LOOP_BUDGET`] less a margin for
/// the fragment shader's other loops.
pub const MAX_UNCULLED_LIGHTS_SOFTWARE: usize = relief_core::clusters::SHADER_LOOP_BUDGET as usize - 535;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct PipelineKey {
    path: NormalPath,
    blended: bool,
    tangent_lights: u32,
    /// Hash of the material's custom shader, 0 for the built-in shading.
    shader: u64,
    double_sided: bool,
}

/// The pipeline-key hash of a custom shader source.
fn shader_id(source: &str) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    source.hash(&mut h);
    h.finish().max(1)
}

#[derive(Debug)]
struct GpuMesh {
    source: Arc<relief_core::Mesh>,
    extras: Option<Arc<relief_core::scene::MeshExtras>>,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
    /// Centre of the bounding box, local space; the sort key for blended objects.
    center: Vec3,
}

#[derive(Debug)]
struct GpuMaterial {
    source: relief_core::Material,
    bind_group: wgpu::BindGroup,
    blended: bool,
}

#[derive(Debug)]
struct GpuObject {
    buffer: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

/// A scene's GPU resources, made once by [`Renderer::upload`]; per-frame data (camera, lights,
/// transforms) is written by [`Renderer::render`].
#[derive(Debug, Default)]
pub struct GpuScene {
    meshes: Vec<GpuMesh>,
    textures: Vec<(Arc<Texture>, GpuTexture)>,
    materials: Vec<GpuMaterial>,
    objects: Vec<GpuObject>,
}

/// Cluster boxes and the grid and projection they were computed for.
type ClusterBoxes = (ClusterGrid, Mat4, Vec<(Vec3, Vec3)>);

#[derive(Debug)]
struct DeferredState {
    gbuffer_layout: wgpu::BindGroupLayout,
    /// Single-sided, then double-sided.
    gbuffer_pipelines: [wgpu::RenderPipeline; 2],
    lighting_pipeline: wgpu::RenderPipeline,
    gbuffer: Option<GBuffer>,
    bind_group: Option<wgpu::BindGroup>,
}

#[derive(Debug)]
pub struct Renderer {
    format: wgpu::TextureFormat,
    sample_count: u32,
    frame_layout: wgpu::BindGroupLayout,
    material_layout: wgpu::BindGroupLayout,
    object_layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    /// One module per tangent-light variant (see `shader::TANGENT_LIGHT_VARIANTS`), compiled on
    /// first use.
    modules: HashMap<(u32, u64), wgpu::ShaderModule>,
    /// Custom shader sources by id, validated once.
    custom_shaders: HashMap<u64, Arc<str>>,
    pipelines: HashMap<PipelineKey, wgpu::RenderPipeline>,
    frame_buffer: wgpu::Buffer,
    lights: GrowBuffer,
    cluster_headers: GrowBuffer,
    cluster_indices: GrowBuffer,
    frame_bind_group: wgpu::BindGroup,
    deferred: Option<DeferredState>,
    /// Compute culling where the adapter has it (created on first culled frame).
    culler: Option<GpuCuller>,
    force_cpu_culling: bool,
    /// Cluster boxes for the last grid and projection, which rarely change between frames.
    cluster_aabbs: Option<ClusterBoxes>,
    white: GpuTexture,
    /// 1×1 white in linear space, for data maps (metallic-roughness, occlusion) that are absent.
    white_linear: GpuTexture,
    flat_normal: GpuTexture,
}

fn uniform_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn storage_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn texture_entries(binding: u32) -> [wgpu::BindGroupLayoutEntry; 2] {
    [
        wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        },
        wgpu::BindGroupLayoutEntry {
            binding: binding + 1,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        },
    ]
}

fn solid_texture(rgba: [u8; 4], color_space: ColorSpace) -> Texture {
    let mut t = Texture::new(1, 1, rgba.to_vec(), color_space).expect("a 1×1 texture with 4 bytes is valid");
    t.mipmaps = false;
    t
}

const LIGHT_SIZE: usize = std::mem::size_of::<LightRaw>();

impl Renderer {
    /// Builds pipelines for targets of `format` with `sample_count` samples.
    pub fn new(ctx: &GpuContext, format: wgpu::TextureFormat, sample_count: u32) -> Self {
        let device = &ctx.device;
        let vf = wgpu::ShaderStages::VERTEX_FRAGMENT;
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("relief frame"),
            entries: &[uniform_entry(0, vf), storage_entry(1, vf), storage_entry(2, vf), storage_entry(3, vf)],
        });
        let [d0, d1] = texture_entries(1);
        let [n0, n1] = texture_entries(3);
        let [e0, e1] = texture_entries(5);
        let [m0, m1] = texture_entries(7);
        let [o0, o1] = texture_entries(9);
        let material_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("relief material"),
            entries: &[uniform_entry(0, vf), d0, d1, n0, n1, e0, e1, m0, m1, o0, o1],
        });
        let object_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("relief object"),
            entries: &[uniform_entry(0, vf)],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("relief forward"),
            bind_group_layouts: &[Some(&frame_layout), Some(&material_layout), Some(&object_layout)],
            immediate_size: 0,
        });
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("relief frame uniforms"),
            size: std::mem::size_of::<FrameRaw>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let lights = GrowBuffer::new(ctx, "relief lights", 16 * LIGHT_SIZE as u64);
        let cluster_headers = GrowBuffer::new(ctx, "relief cluster headers", 4096);
        let cluster_indices = GrowBuffer::new(ctx, "relief cluster indices", 4096);
        let frame_bind_group =
            Self::frame_bind_group(ctx, &frame_layout, &frame_buffer, [&lights, &cluster_headers, &cluster_indices]);
        let white =
            texture::upload(ctx, usize::MAX, &solid_texture([255; 4], ColorSpace::Srgb), "relief default white")
                .expect("1×1 fits any adapter");
        let white_linear =
            texture::upload(ctx, usize::MAX, &solid_texture([255; 4], ColorSpace::Linear), "relief default white data")
                .expect("1×1 fits any adapter");
        let flat_normal = texture::upload(
            ctx,
            usize::MAX,
            &solid_texture([128, 128, 255, 255], ColorSpace::Linear),
            "relief default normal",
        )
        .expect("1×1 fits any adapter");
        Self {
            format,
            sample_count,
            frame_layout,
            material_layout,
            object_layout,
            pipeline_layout,
            modules: HashMap::new(),
            custom_shaders: HashMap::new(),
            pipelines: HashMap::new(),
            frame_buffer,
            lights,
            cluster_headers,
            cluster_indices,
            frame_bind_group,
            deferred: None,
            culler: None,
            force_cpu_culling: false,
            cluster_aabbs: None,
            white,
            white_linear,
            flat_normal,
        }
    }

    fn frame_bind_group(
        ctx: &GpuContext,
        layout: &wgpu::BindGroupLayout,
        frame: &wgpu::Buffer,
        storage: [&GrowBuffer; 3],
    ) -> wgpu::BindGroup {
        let mut entries = vec![wgpu::BindGroupEntry { binding: 0, resource: frame.as_entire_binding() }];
        for (i, b) in storage.iter().enumerate() {
            entries.push(wgpu::BindGroupEntry { binding: i as u32 + 1, resource: b.buffer.as_entire_binding() });
        }
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("relief frame"),
            layout,
            entries: &entries,
        })
    }

    fn module<'a>(
        modules: &'a mut HashMap<(u32, u64), wgpu::ShaderModule>,
        custom: &HashMap<u64, Arc<str>>,
        ctx: &GpuContext,
        tangent_lights: u32,
        shader: u64,
    ) -> &'a wgpu::ShaderModule {
        modules.entry((tangent_lights, shader)).or_insert_with(|| {
            let custom_shade = custom.get(&shader).map_or(shader::DEFAULT_CUSTOM_SHADE, |s| s);
            ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("relief forward.wgsl"),
                source: wgpu::ShaderSource::Wgsl(shader::forward_source_with(tangent_lights, custom_shade).into()),
            })
        })
    }

    /// Checks a material's custom shader with naga before wgpu sees it, so a script's typo is an
    /// error naming the material, not a panic in the device's error handler.
    fn register_custom_shader(&mut self, material: usize, source: &Arc<str>) -> Result<u64, RenderError> {
        let id = shader_id(source);
        if self.custom_shaders.contains_key(&id) {
            return Ok(id);
        }
        let full = shader::forward_source_with(8, source);
        let module = wgpu::naga::front::wgsl::parse_str(&full)
            .map_err(|e| RenderError::Shader { material, message: e.emit_to_string(&full) })?;
        wgpu::naga::valid::Validator::new(
            wgpu::naga::valid::ValidationFlags::all(),
            wgpu::naga::valid::Capabilities::default(),
        )
        .validate(&module)
        .map_err(|e| RenderError::Shader { material, message: e.emit_to_string(&full) })?;
        self.custom_shaders.insert(id, source.clone());
        Ok(id)
    }

    /// Compiles the pipeline for `key` unless it exists.
    fn ensure_pipeline(&mut self, ctx: &GpuContext, key: PipelineKey) {
        if self.pipelines.contains_key(&key) {
            return;
        }
        let module = Self::module(&mut self.modules, &self.custom_shaders, ctx, key.tangent_lights, key.shader);
        let (vs, fs) = match key.path {
            NormalPath::TangentSpace => ("vs_tangent", "fs_tangent"),
            NormalPath::WorldSpace => ("vs_world", "fs_world"),
        };
        let blended = key.blended;
        let targets = [Some(wgpu::ColorTargetState {
            format: self.format,
            blend: blended.then_some(wgpu::BlendState::ALPHA_BLENDING),
            write_mask: wgpu::ColorWrites::ALL,
        })];
        let pipeline = deferred::mesh_pipeline(
            ctx,
            &self.pipeline_layout,
            module,
            &deferred::MeshPipeline {
                label: if blended { "relief forward blended" } else { "relief forward opaque" },
                vertex_entry: vs,
                fragment_entry: fs,
                targets: &targets,
                depth_write: !blended,
                sample_count: self.sample_count,
                double_sided: key.double_sided,
            },
        );
        self.pipelines.insert(key, pipeline);
    }

    /// Copies a scene's meshes, textures and materials to the GPU. Validates the scene first, so
    /// bad indices are an error here, not a panic later.
    pub fn upload(&self, ctx: &GpuContext, scene: &Scene) -> Result<GpuScene, RenderError> {
        let mut gpu = GpuScene::default();
        self.sync(ctx, &mut gpu, scene)?;
        Ok(gpu)
    }

    /// Brings `gpu` up to date with `scene`: uploads meshes and textures it has not seen (or whose
    /// `Arc` changed, as after a reload), rebuilds materials that changed, and adds object slots.
    /// Unchanged assets cost one pointer comparison, so this runs every frame.
    pub fn sync(&self, ctx: &GpuContext, gpu: &mut GpuScene, scene: &Scene) -> Result<(), RenderError> {
        scene.validate()?;
        let device = &ctx.device;
        gpu.meshes.truncate(scene.meshes.len());
        for (i, mesh) in scene.meshes.iter().enumerate() {
            let extras = scene.mesh_extras.get(i).cloned().flatten();
            let same_extras = |g: &GpuMesh| match (&g.extras, &extras) {
                (None, None) => true,
                (Some(a), Some(b)) => Arc::ptr_eq(a, b),
                _ => false,
            };
            if gpu.meshes.get(i).is_some_and(|g| Arc::ptr_eq(&g.source, mesh) && same_extras(g)) {
                continue;
            }
            let label = format!("relief mesh {i}");
            let (min, max) = mesh.positions.iter().fold((Vec3::MAX, Vec3::MIN), |(lo, hi), &p| (lo.min(p), hi.max(p)));
            let uploaded = GpuMesh {
                source: mesh.clone(),
                extras: extras.clone(),
                vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(&label),
                    contents: bytemuck::cast_slice(&VertexRaw::from_mesh(mesh, extras.as_deref())),
                    usage: wgpu::BufferUsages::VERTEX,
                }),
                indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(&label),
                    contents: bytemuck::cast_slice(&mesh.indices),
                    usage: wgpu::BufferUsages::INDEX,
                }),
                index_count: mesh.indices.len() as u32,
                center: if mesh.positions.is_empty() { Vec3::ZERO } else { (min + max) * 0.5 },
            };
            if i < gpu.meshes.len() {
                gpu.meshes[i] = uploaded;
            } else {
                gpu.meshes.push(uploaded);
            }
        }
        gpu.textures.truncate(scene.textures.len());
        let mut textures_changed = false;
        let changed: Vec<usize> = (0..scene.textures.len())
            .filter(|&i| !gpu.textures.get(i).is_some_and(|(source, _)| Arc::ptr_eq(source, &scene.textures[i])))
            .collect();
        // Mip chains are the CPU-heavy part of an upload. Imported textures bring theirs (built on
        // the loader threads); the others' are built here, all at once.
        let mut chains = relief_core::parallel::run_jobs(
            changed.iter().map(|&i| &scene.textures[i]).filter(|t| !t.has_mips()).collect(),
            relief_core::parallel::available_threads(),
            usize::MAX,
            |t| t.rgba8.len(),
            |t, _| t.mip_chain(),
        )
        .into_iter();
        for &i in &changed {
            let texture = &scene.textures[i];
            let built;
            let levels = if texture.has_mips() {
                texture.mips.as_slice()
            } else {
                built = chains.next().unwrap_or_default();
                built.as_slice()
            };
            textures_changed = true;
            let uploaded =
                (texture.clone(), texture::upload_with_mips(ctx, i, texture, levels, &format!("relief texture {i}"))?);
            if i < gpu.textures.len() {
                gpu.textures[i] = uploaded;
            } else {
                gpu.textures.push(uploaded);
            }
        }
        gpu.materials.truncate(scene.materials.len());
        for (i, m) in scene.materials.iter().enumerate() {
            if !textures_changed && gpu.materials.get(i).is_some_and(|g| g.source == *m) {
                continue;
            }
            let diffuse = m.diffuse_texture.map_or(&self.white, |t| &gpu.textures[t].1);
            let normal = m.normal_texture.map_or(&self.flat_normal, |t| &gpu.textures[t].1);
            let emissive = m.emissive_texture.map_or(&self.white, |t| &gpu.textures[t].1);
            let metallic_roughness = m.metallic_roughness_texture.map_or(&self.white_linear, |t| &gpu.textures[t].1);
            let occlusion = m.occlusion_texture.map_or(&self.white_linear, |t| &gpu.textures[t].1);
            let raw = MaterialRaw::from_material(m, m.normal_texture.is_some());
            let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(&format!("relief material {i}")),
                contents: bytemuck::bytes_of(&raw),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(&format!("relief material {i}")),
                layout: &self.material_layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&diffuse.view) },
                    wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&diffuse.sampler) },
                    wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(&normal.view) },
                    wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::Sampler(&normal.sampler) },
                    wgpu::BindGroupEntry { binding: 5, resource: wgpu::BindingResource::TextureView(&emissive.view) },
                    wgpu::BindGroupEntry { binding: 6, resource: wgpu::BindingResource::Sampler(&emissive.sampler) },
                    wgpu::BindGroupEntry {
                        binding: 7,
                        resource: wgpu::BindingResource::TextureView(&metallic_roughness.view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 8,
                        resource: wgpu::BindingResource::Sampler(&metallic_roughness.sampler),
                    },
                    wgpu::BindGroupEntry { binding: 9, resource: wgpu::BindingResource::TextureView(&occlusion.view) },
                    wgpu::BindGroupEntry { binding: 10, resource: wgpu::BindingResource::Sampler(&occlusion.sampler) },
                ],
            });
            let uploaded = GpuMaterial { source: m.clone(), bind_group, blended: m.is_blended() };
            if i < gpu.materials.len() {
                gpu.materials[i] = uploaded;
            } else {
                gpu.materials.push(uploaded);
            }
        }
        for i in gpu.objects.len()..scene.objects.len() {
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(&format!("relief object {i}")),
                size: std::mem::size_of::<ObjectRaw>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(&format!("relief object {i}")),
                layout: &self.object_layout,
                entries: &[wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }],
            });
            gpu.objects.push(GpuObject { buffer, bind_group });
        }
        Ok(())
    }

    /// Draws one frame of `scene` (camera, lights and object transforms as they are now) into
    /// `target` and submits it, first syncing `gpu` with any assets the scene gained or changed.
    pub fn render(
        &mut self,
        ctx: &GpuContext,
        gpu: &mut GpuScene,
        scene: &Scene,
        target: &dyn RenderTarget,
        options: &FrameOptions,
    ) -> Result<wgpu::SubmissionIndex, RenderError> {
        if target.format() != self.format || target.sample_count() != self.sample_count {
            return Err(RenderError::TargetMismatch(target.format(), target.sample_count()));
        }
        // The G-buffer has no tangents or UVs; those debug views come from the forward pass.
        let deferred =
            options.pipeline == Pipeline::Deferred && !matches!(options.view, ViewMode::Tangents | ViewMode::Uv);
        if deferred && target.sample_count() != 1 {
            return Err(RenderError::DeferredMsaa);
        }
        self.sync(ctx, gpu, scene)?;
        let (width, height) = target.size();
        let (near, far) = match scene.camera.projection {
            relief_core::Projection::Perspective { near, far, .. }
            | relief_core::Projection::Orthographic { near, far, .. } => (near, far),
        };
        let grid = ClusterGrid::new(width, height, near, far);
        let mut encoder =
            ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("relief frame") });
        let gpu_culling = options.culling && self.culls_on_gpu(ctx);
        self.write_lights(ctx, scene, &grid, options.culling, gpu_culling.then_some(&mut encoder))?;
        let settings = FrameSettings {
            lights: &scene.lights,
            view: options.view,
            shading_override: options.shading_override,
            culled: options.culling,
            grid: &grid,
            time: options.time,
        };
        ctx.queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&FrameRaw::new(&scene.camera, &settings)));
        for (i, (object, g)) in scene.objects.iter().zip(&gpu.objects).enumerate() {
            let user = scene.user_uniforms.get(i).map_or(&[][..], |u| u.as_slice());
            ctx.queue.write_buffer(&g.buffer, 0, bytemuck::bytes_of(&ObjectRaw::new(object.world_from_local, user)));
        }
        // Each material's shader id (0: built-in), checked by naga on first sight.
        let mut material_shaders = Vec::with_capacity(scene.materials.len());
        for (i, m) in scene.materials.iter().enumerate() {
            material_shaders.push(match &m.custom_shader {
                Some(source) => self.register_custom_shader(i, source)?,
                None => 0,
            });
        }

        // Opaque first in scene order, then blended ones far to near, as blending needs.
        let view_from_world = scene.camera.view_from_world();
        let depth_of = |i: usize| {
            let o = &scene.objects[i];
            let center_world = o.world_from_local.transform_point3(gpu.meshes[o.mesh].center);
            view_from_world.transform_point3(center_world).z
        };
        let (mut blended, opaque): (Vec<usize>, Vec<usize>) =
            (0..scene.objects.len()).partition(|&i| gpu.materials[scene.objects[i].material].blended);
        blended.sort_by(|&a, &b| depth_of(a).total_cmp(&depth_of(b)));
        let shader_of = |i: usize| material_shaders[scene.objects[i].material];
        // The G-buffer has no place for a custom shader's result: in deferred mode such opaque
        // objects are drawn forward after the lighting pass, depth-tested against the G-buffer's.
        let (custom_opaque, plain_opaque): (Vec<usize>, Vec<usize>) = opaque.iter().partition(|&&i| shader_of(i) != 0);

        // Per-vertex light vectors only help without culling: culled lights vary per cluster.
        let tangent_lights = match (options.normal_path, options.culling) {
            (NormalPath::TangentSpace, false) => shader::tangent_light_variant(scene.lights.len()),
            _ => 1,
        };
        let two_sided = |i: usize| scene.materials[scene.objects[i].material].double_sided;
        let key = |blended, shader, double_sided| PipelineKey {
            path: options.normal_path,
            blended,
            tangent_lights,
            shader,
            double_sided,
        };
        for (&shader, m) in material_shaders.iter().zip(&scene.materials) {
            self.ensure_pipeline(ctx, key(false, shader, m.double_sided));
            self.ensure_pipeline(ctx, key(true, shader, m.double_sided));
        }
        if deferred {
            self.ensure_deferred(ctx, (width, height));
        }
        let pipelines = &self.pipelines;
        let pick = |blended: bool| move |i: usize| &pipelines[&key(blended, shader_of(i), two_sided(i))];

        let attachments = target.attachments();
        let c = options.clear_color;
        let clear = wgpu::Color { r: c.x as f64, g: c.y as f64, b: c.z as f64, a: 1.0 };
        if deferred {
            let state = self.deferred.as_ref().expect("ensure_deferred created it");
            let (Some(gbuffer), Some(gbuffer_group)) = (&state.gbuffer, &state.bind_group) else {
                unreachable!("ensure_deferred sized the g-buffer");
            };
            {
                let color_attachments: Vec<Option<wgpu::RenderPassColorAttachment>> = gbuffer
                    .views
                    .iter()
                    .zip(deferred::GBUFFER_CLEAR)
                    .map(|(view, clear)| {
                        Some(wgpu::RenderPassColorAttachment {
                            view,
                            depth_slice: None,
                            resolve_target: None,
                            ops: wgpu::Operations { load: wgpu::LoadOp::Clear(clear), store: wgpu::StoreOp::Store },
                        })
                    })
                    .collect();
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("relief g-buffer"),
                    color_attachments: &color_attachments,
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view: attachments.depth,
                        depth_ops: Some(wgpu::Operations {
                            load: wgpu::LoadOp::Clear(1.0),
                            store: wgpu::StoreOp::Store,
                        }),
                        stencil_ops: None,
                    }),
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_bind_group(0, &self.frame_bind_group, &[]);
                let gbuffer_pipelines = &state.gbuffer_pipelines;
                draw_objects(&mut pass, gpu, scene, &plain_opaque, |i| &gbuffer_pipelines[usize::from(two_sided(i))]);
            }
            {
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("relief deferred lighting"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: attachments.color,
                        depth_slice: None,
                        resolve_target: attachments.resolve,
                        ops: wgpu::Operations { load: wgpu::LoadOp::Clear(clear), store: wgpu::StoreOp::Store },
                    })],
                    depth_stencil_attachment: None,
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_pipeline(&state.lighting_pipeline);
                pass.set_bind_group(0, &self.frame_bind_group, &[]);
                pass.set_bind_group(1, gbuffer_group, &[]);
                pass.draw(0..3, 0..1);
            }
            if !blended.is_empty() || !custom_opaque.is_empty() {
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("relief deferred transparent"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: attachments.color,
                        depth_slice: None,
                        resolve_target: attachments.resolve,
                        ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store },
                    })],
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view: attachments.depth,
                        depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Discard }),
                        stencil_ops: None,
                    }),
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_bind_group(0, &self.frame_bind_group, &[]);
                draw_objects(&mut pass, gpu, scene, &custom_opaque, pick(false));
                draw_objects(&mut pass, gpu, scene, &blended, pick(true));
            }
        } else {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("relief forward"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: attachments.color,
                    depth_slice: None,
                    resolve_target: attachments.resolve,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Clear(clear), store: wgpu::StoreOp::Store },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: attachments.depth,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.frame_bind_group, &[]);
            draw_objects(&mut pass, gpu, scene, &opaque, pick(false));
            draw_objects(&mut pass, gpu, scene, &blended, pick(true));
        }
        Ok(ctx.queue.submit([encoder.finish()]))
    }

    /// Creates the deferred pipelines on first use and (re)sizes the G-buffer to the target.
    fn ensure_deferred(&mut self, ctx: &GpuContext, size: (u32, u32)) {
        if self.deferred.is_none() {
            let gbuffer_layout = deferred::gbuffer_layout(ctx);
            let lighting_layout = ctx.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("relief deferred lighting"),
                bind_group_layouts: &[Some(&self.frame_layout), Some(&gbuffer_layout)],
                immediate_size: 0,
            });
            let module = Self::module(&mut self.modules, &self.custom_shaders, ctx, 1, 0);
            self.deferred = Some(DeferredState {
                gbuffer_pipelines: [
                    deferred::gbuffer_pipeline(ctx, &self.pipeline_layout, module, false),
                    deferred::gbuffer_pipeline(ctx, &self.pipeline_layout, module, true),
                ],
                lighting_pipeline: deferred::lighting_pipeline(ctx, &lighting_layout, self.format),
                gbuffer_layout,
                gbuffer: None,
                bind_group: None,
            });
        }
        let Some(state) = self.deferred.as_mut() else { return };
        if state.gbuffer.as_ref().is_none_or(|g| g.size != size) {
            let gbuffer = GBuffer::new(ctx, size.0, size.1);
            state.bind_group = Some(deferred::gbuffer_bind_group(ctx, &state.gbuffer_layout, &gbuffer));
            state.gbuffer = Some(gbuffer);
        }
    }

    /// Uploads the lights and builds the cluster lists: into `encoder` by compute when given one,
    /// else on the CPU.
    fn write_lights(
        &mut self,
        ctx: &GpuContext,
        scene: &Scene,
        grid: &ClusterGrid,
        culled: bool,
        encoder: Option<&mut wgpu::CommandEncoder>,
    ) -> Result<(), RenderError> {
        let max = ctx.device.limits().max_storage_buffer_binding_size as usize / LIGHT_SIZE;
        if scene.lights.len() > max {
            return Err(RenderError::TooManyLights { lights: scene.lights.len(), max });
        }
        // Unculled, every fragment loops over every light; on Mesa's software rasterisers the loop
        // would stop silently at their loop budget and drop the lights after it.
        if !culled && ctx.loop_limited() && scene.lights.len() > MAX_UNCULLED_LIGHTS_SOFTWARE {
            return Err(RenderError::TooManyUnculledLights {
                lights: scene.lights.len(),
                max: MAX_UNCULLED_LIGHTS_SOFTWARE,
            });
        }
        let raw: Vec<LightRaw> = scene.lights.iter().map(LightRaw::from_light).collect();
        let mut grown = self.lights.write(ctx, bytemuck::cast_slice(&raw));
        if culled {
            let aspect = grid.width as f32 / grid.height as f32;
            let clip_from_view = scene.camera.clip_from_view(aspect);
            if self.cluster_aabbs.as_ref().is_none_or(|(g, p, _)| g != grid || *p != clip_from_view) {
                self.cluster_aabbs = Some((*grid, clip_from_view, grid.cluster_aabbs(clip_from_view)));
            }
            let aabbs = self.cluster_aabbs.as_ref().map_or(&[][..], |(_, _, a)| a.as_slice());
            if let Some(encoder) = encoder {
                if self.culler.is_none() {
                    self.culler = Some(GpuCuller::new(ctx));
                }
                if let Some(culler) = self.culler.as_mut() {
                    grown |= culler.encode(
                        ctx,
                        encoder,
                        grid,
                        scene.camera.view_from_world(),
                        clip_from_view,
                        aabbs,
                        &scene.lights,
                        &self.lights,
                        &mut self.cluster_headers,
                        &mut self.cluster_indices,
                    )?;
                }
                if grown {
                    self.rebuild_frame_bind_group(ctx);
                }
                return Ok(());
            }
            let lists = grid.assign_with(aabbs, &scene.lights, scene.camera.view_from_world(), clip_from_view);
            let max_entries = ctx.device.limits().max_storage_buffer_binding_size as usize / 4;
            if lists.indices.len() > max_entries {
                return Err(RenderError::ClusterListsTooLarge {
                    lights: scene.lights.len(),
                    entries: lists.indices.len(),
                    max: max_entries,
                });
            }
            grown |= self.cluster_headers.write(ctx, bytemuck::cast_slice(&lists.headers));
            grown |= self.cluster_indices.write(ctx, bytemuck::cast_slice(&lists.indices));
        }
        if grown {
            self.rebuild_frame_bind_group(ctx);
        }
        Ok(())
    }

    fn rebuild_frame_bind_group(&mut self, ctx: &GpuContext) {
        self.frame_bind_group = Self::frame_bind_group(
            ctx,
            &self.frame_layout,
            &self.frame_buffer,
            [&self.lights, &self.cluster_headers, &self.cluster_indices],
        );
    }

    /// Culls lights on the CPU even where compute shaders exist (the fallback path; tests compare
    /// the two).
    pub fn set_cpu_culling(&mut self, on: bool) {
        self.force_cpu_culling = on;
    }

    /// Whether culled frames run the compute path on this adapter.
    pub fn culls_on_gpu(&self, ctx: &GpuContext) -> bool {
        !self.force_cpu_culling && cull::supported(ctx)
    }

    /// The cluster lists of the last culled frame, read back from the GPU (waits for it).
    pub fn read_cluster_lists(&self, ctx: &GpuContext, cluster_count: usize) -> relief_core::clusters::ClusterLists {
        let headers: Vec<[u32; 2]> =
            bytemuck::pod_collect_to_vec(&self.cluster_headers.read(ctx, cluster_count as u64 * 8));
        let total = headers.iter().map(|h| (h[0] + h[1]) as u64).max().unwrap_or(0);
        let indices: Vec<u32> = bytemuck::pod_collect_to_vec(&self.cluster_indices.read(ctx, total * 4));
        relief_core::clusters::ClusterLists { headers, indices }
    }
}

/// Draws `order`, switching to `pipeline(object)` whenever it changes.
fn draw_objects<'p>(
    pass: &mut wgpu::RenderPass<'_>,
    gpu: &GpuScene,
    scene: &Scene,
    order: &[usize],
    pipeline: impl Fn(usize) -> &'p wgpu::RenderPipeline,
) {
    let mut current: Option<&wgpu::RenderPipeline> = None;
    for &i in order {
        let p = pipeline(i);
        if current.is_none_or(|c| !std::ptr::eq(c, p)) {
            pass.set_pipeline(p);
            current = Some(p);
        }
        let object = &scene.objects[i];
        let mesh = &gpu.meshes[object.mesh];
        if mesh.index_count == 0 {
            continue;
        }
        pass.set_bind_group(1, &gpu.materials[object.material].bind_group, &[]);
        pass.set_bind_group(2, &gpu.objects[i].bind_group, &[]);
        pass.set_vertex_buffer(0, mesh.vertices.slice(..));
        pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..mesh.index_count, 0, 0..1);
    }
}

/// The world transform of an object placed at `translation` with rotation and scale, for callers
/// that build scenes by hand.
pub fn place(translation: Vec3, rotation: glam::Quat, scale: Vec3) -> Mat4 {
    Mat4::from_scale_rotation_translation(scale, rotation, translation)
}
