//! The renderer. A frame is a plan of passes (`plan`): light culling (`lights`,
//! `crate::cull`), then forward opaque, or the G-buffer and deferred lighting, then forward
//! blended (`passes`). What is drawn is decided without the GPU (`render_list`); the scene's GPU
//! copies live in `sync`, compiled pipelines in `pipelines`.

mod displace;
mod error;
mod lights;
mod passes;
mod pipelines;
mod plan;
mod render_list;
mod stats;
mod sync;

use std::collections::HashMap;
use std::sync::Arc;

use glam::Vec3;
use relief_core::ShadingModel;
use relief_core::clusters::ClusterGrid;
use relief_core::scene::Scene;

use crate::GpuContext;
use crate::cull::GpuCuller;
use crate::gpu_types::{FrameRaw, FrameSettings, ObjectRaw, ViewMode};
use crate::storage::GrowBuffer;
use crate::target::RenderTarget;
pub use error::RenderError;
use lights::{ClusterBoxes, LIGHT_SIZE};
use passes::FrameContext;
use pipelines::DeferredState;
use plan::{FramePlan, Pass};
pub use render_list::DeferredFallback;
use render_list::{PipelineKey, RenderList};
pub use stats::FrameStats;
pub use sync::GpuScene;
#[cfg(feature = "testing")]
pub use sync::MATERIAL_TEXTURES;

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
    /// Reads `tangent` / `tangent-space` or `world` / `world-space`; `None` for anything else.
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
    /// Every object in one pass, lit per fragment (forward+ when culling is on).
    #[default]
    Forward,
    /// Opaque objects through the G-buffer; blended ones forward afterwards with the same lights.
    Deferred,
}

impl Pipeline {
    /// Reads `forward` or `deferred`; `None` for anything else.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "forward" => Some(Self::Forward),
            "deferred" => Some(Self::Deferred),
            _ => None,
        }
    }
}

/// How one frame is drawn; the scene says what is drawn. The default is forward, culled,
/// tangent-space, shaded, each material's own model, a near-black clear colour, time 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameOptions {
    /// The pipeline asked for; [`FrameStats::pipeline`] tells the one that ran (deferred falls
    /// back to forward for some views).
    pub pipeline: Pipeline,
    /// Clustered light culling (forward+ and tiled deferred); off applies every light everywhere.
    pub culling: bool,
    /// Which space normal mapping happens in.
    pub normal_path: NormalPath,
    /// What the fragment shader writes: the lit image or a debug view.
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

/// Iterations of the shader loop budget an unculled fragment keeps for its loops besides the light
/// loop: the parallax march (at most 64 layers and 6 refinement steps) with room to spare. It is
/// what brings the budget's 65,535 down to a round 65,000 lights. Parallax self-shadowing's taps
/// (up to 16,384 a pixel, `SHADOW_TAP_BUDGET` in forward/parallax.wgsl) are not counted in it.
const OTHER_FRAGMENT_LOOPS_MARGIN: usize = 535;

/// The most lights an unculled frame may have on an adapter with a shader loop budget
/// ([`GpuContext::loop_limited`]): [`relief_core::clusters::SHADER_LOOP_BUDGET`] less a margin for
/// the fragment shader's other loops. A frame with more is refused (culling has no such limit).
pub const MAX_UNCULLED_LIGHTS_SOFTWARE: usize =
    relief_core::clusters::SHADER_LOOP_BUDGET as usize - OTHER_FRAGMENT_LOOPS_MARGIN;

/// Draws scenes into targets of one colour format and sample count. Holds the compiled pipelines
/// and per-frame buffers; the scene's own GPU copies are a separate [`GpuScene`], so one renderer
/// can draw several scenes.
#[derive(Debug)]
pub struct Renderer {
    format: wgpu::TextureFormat,
    sample_count: u32,
    frame_layout: wgpu::BindGroupLayout,
    material_layout: wgpu::BindGroupLayout,
    object_layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    /// One module per tangent-light variant (see `forward::TANGENT_LIGHT_VARIANTS`), custom shader
    /// and feature variant (`forward::ShaderVariant`), compiled on first use.
    modules: pipelines::ModuleCache,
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
    defaults: sync::Defaults,
    /// What the last frame drew, for callers that count it or want to know what ran (a deferred
    /// frame's fallback to forward, say).
    last_stats: Option<FrameStats>,
    /// Triangles of the objects' meshes as the last frame drew them (displaced meshes refined).
    last_triangles: u64,
    displaced: displace::DisplacedMeshes,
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

impl Renderer {
    /// Builds pipelines for targets of `format` with `sample_count` samples.
    pub fn new(ctx: &GpuContext, format: wgpu::TextureFormat, sample_count: u32) -> Self {
        let device = &ctx.device;
        let vf = wgpu::ShaderStages::VERTEX_FRAGMENT;
        let uniform_entry = sync::uniform_entry;
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("relief frame"),
            entries: &[uniform_entry(0, vf), storage_entry(1, vf), storage_entry(2, vf), storage_entry(3, vf)],
        });
        let material_layout = sync::material_layout(ctx);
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
            defaults: sync::Defaults::new(ctx),
            last_stats: None,
            last_triangles: 0,
            displaced: displace::DisplacedMeshes::default(),
        }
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
            return Err(RenderError::TargetMismatch { format: target.format(), samples: target.sample_count() });
        }
        if RenderList::pipeline_for(options).0 == Pipeline::Deferred && target.sample_count() != 1 {
            return Err(RenderError::DeferredMsaa);
        }
        // Objects whose material displaces are drawn with their moved meshes, in every pass.
        let scene = self.displaced.apply(scene, target.size().1)?;
        let scene = scene.as_ref();
        self.last_triangles =
            scene.objects.iter().filter_map(|o| scene.meshes.get(o.mesh)).map(|m| (m.indices.len() / 3) as u64).sum();
        // Anything wgpu refuses while the frame is built is this frame's error, not a panic.
        let submitted = ctx.scoped("the frame", || self.draw(ctx, gpu, scene, target, options))??;
        match ctx.take_uncaptured_error() {
            Some(error) => Err(error.into()),
            None => Ok(submitted),
        }
    }

    /// [`render`](Self::render) once the target is known to fit.
    fn draw(
        &mut self,
        ctx: &GpuContext,
        gpu: &mut GpuScene,
        scene: &Scene,
        target: &dyn RenderTarget,
        options: &FrameOptions,
    ) -> Result<wgpu::SubmissionIndex, RenderError> {
        self.sync(ctx, gpu, scene)?;
        let material_shaders = self.material_shaders(scene)?;
        let list = RenderList::build(scene, options, &gpu.mesh_centers(), &material_shaders);
        let plan = FramePlan::for_frame(&list, options.culling);
        let grid = cluster_grid(scene, target.size());
        self.upload_lights(ctx, scene, options.culling)?;
        self.write_uniforms(ctx, gpu, scene, options, &grid);
        for key in &list.keys {
            self.ensure_pipeline(ctx, *key);
        }
        if list.pipeline == Pipeline::Deferred {
            self.ensure_deferred(ctx, target.size(), &list);
        }

        let mut encoder =
            ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("relief frame") });
        if plan.passes.contains(&Pass::LightCulling) {
            self.cull_lights(ctx, &mut encoder, scene, &grid)?;
        }
        let c = options.clear_color;
        let frame = FrameContext {
            attachments: target.attachments(),
            frame_bind_group: &self.frame_bind_group,
            gpu,
            scene,
            list: &list,
            pipelines: &self.pipelines,
            clear: wgpu::Color { r: c.x as f64, g: c.y as f64, b: c.z as f64, a: 1.0 },
            plan: &plan,
        };
        let deferred = self.deferred.as_ref();
        let mut draw_calls = 0;
        for (index, pass) in plan.passes.iter().enumerate() {
            draw_calls += match (pass, deferred) {
                (Pass::LightCulling, _) => 0,
                (Pass::ForwardOpaque, _) => passes::forward_opaque(&mut encoder, &frame, index),
                (Pass::GBuffer, Some(state)) => passes::gbuffer(&mut encoder, &frame, index, state),
                (Pass::DeferredLighting, Some(state)) => passes::deferred_lighting(&mut encoder, &frame, state),
                (Pass::ForwardBlended, _) => passes::forward_blended(&mut encoder, &frame, index),
                (Pass::GBuffer | Pass::DeferredLighting, None) => {
                    debug_assert!(false, "ensure_deferred runs for every deferred plan");
                    0
                }
            };
        }
        let submitted = ctx.queue.submit([encoder.finish()]);
        self.last_stats = Some(FrameStats {
            pipeline: list.pipeline,
            fallback: list.fallback,
            draw_calls,
            triangles: self.last_triangles,
        });
        Ok(submitted)
    }

    /// Whether a mesh refined for the camera (`Material::displacement_edge_pixels`) that the
    /// camera has moved away from is refined again on a thread of its own, the old mesh drawn
    /// until the new one is done, instead of within the frame. Off by default, so every frame is
    /// exactly its scene's (pictures, benches, tests); an interactive viewer turns it on, since a
    /// large refinement takes longer than a frame. The first refinement of a mesh is always made
    /// in the frame: there is nothing to draw before it.
    pub fn set_background_refinement(&mut self, on: bool) {
        self.displaced.background = on;
    }

    /// The triangles of every object's mesh as the last frame drew it: a displaced object's
    /// refined mesh, not its source.
    pub fn last_frame_triangles(&self) -> u64 {
        self.last_triangles
    }

    /// What the last frame rendered drew; `None` before the first.
    pub fn last_frame_stats(&self) -> Option<FrameStats> {
        self.last_stats
    }

    /// The frame uniforms (camera, light count, view, cluster grid) and each object's transform.
    fn write_uniforms(
        &self,
        ctx: &GpuContext,
        gpu: &GpuScene,
        scene: &Scene,
        options: &FrameOptions,
        grid: &ClusterGrid,
    ) {
        let settings = FrameSettings {
            lights: &scene.lights,
            view: options.view,
            shading_override: options.shading_override,
            culled: options.culling,
            grid,
            time: options.time,
        };
        ctx.queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&FrameRaw::new(&scene.camera, &settings)));
        for (object, g) in scene.objects.iter().zip(&gpu.objects) {
            let raw = ObjectRaw::new(object.world_from_local, &object.user_uniforms);
            ctx.queue.write_buffer(&g.buffer, 0, bytemuck::bytes_of(&raw));
        }
    }
}

/// The cluster grid of a frame of `size` pixels seen by the scene's camera.
fn cluster_grid(scene: &Scene, (width, height): (u32, u32)) -> ClusterGrid {
    let (near, far) = match scene.camera.projection {
        relief_core::Projection::Perspective { near, far, .. }
        | relief_core::Projection::Orthographic { near, far, .. } => (near, far),
    };
    ClusterGrid::new(width, height, near, far)
}
