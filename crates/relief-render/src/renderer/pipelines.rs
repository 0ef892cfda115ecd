//! Compiled pipelines, made on first use and kept: forward pipelines by [`PipelineKey`], shader
//! modules by tangent-light variant and custom shader, and the deferred pipelines with a G-buffer
//! sized to the target.

use std::collections::HashMap;
use std::sync::Arc;

use super::render_list::{PipelineKey, RenderList};
use super::{NormalPath, RenderError, Renderer};
use crate::deferred::{self, GBuffer};
use crate::forward::{FrameVariant, MaterialVariant, ShaderVariant};
use crate::{GpuContext, forward};

/// Shader modules by tangent-light variant, custom shader id and feature variant.
pub(super) type ModuleCache = HashMap<(u32, u64, ShaderVariant), wgpu::ShaderModule>;

/// "line L, column C of the shader: " for a naga error at `location` in `full` when it falls in
/// the material's own source (which `full` holds verbatim), so the author finds it in their file;
/// empty otherwise.
fn custom_line(full: &str, custom: &str, location: Option<wgpu::naga::SourceLocation>) -> String {
    let (Some(location), Some(start)) = (location, full.find(custom)) else { return String::new() };
    let end = start + custom.len();
    let offset = location.offset as usize;
    if offset < start || offset >= end {
        return String::new();
    }
    let line = custom[..offset - start].matches('\n').count() + 1;
    format!("line {line}, column {} of the shader: ", location.line_position)
}

/// The pipeline-key hash of a custom shader source.
fn shader_id(source: &str) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    source.hash(&mut h);
    h.finish().max(1)
}

/// A custom shader may use only what the engine passes it (`CustomInput`, the frame and material
/// it can read): a resource of its own would pass naga but not match the engine's pipeline layout,
/// which wgpu reports by panicking, and an entry point of its own would never run. Both are refused
/// here, naming the material and the declaration.
fn refuse_own_resources(material: usize, module: &wgpu::naga::Module) -> Result<(), RenderError> {
    use std::sync::OnceLock;
    use wgpu::naga::AddressSpace;
    // The names the built-in module declares; anything else with a binding is the material's own.
    static BUILT_IN: OnceLock<(Vec<String>, Vec<String>)> = OnceLock::new();
    let (globals, entries) = BUILT_IN.get_or_init(|| {
        let source = forward::forward_source(8, &ShaderVariant::default());
        wgpu::naga::front::wgsl::parse_str(&source).map_or_else(
            |_| (Vec::new(), Vec::new()),
            |m| {
                let globals = m.global_variables.iter().filter_map(|(_, g)| g.name.clone()).collect();
                let entries = m.entry_points.iter().map(|e| e.name.clone()).collect();
                (globals, entries)
            },
        )
    });
    for (_, global) in module.global_variables.iter() {
        let name = global.name.clone().unwrap_or_default();
        let own_resource = !matches!(global.space, AddressSpace::Private | AddressSpace::Function);
        if own_resource && !globals.contains(&name) {
            return Err(RenderError::CustomShaderResource {
                material,
                declaration: format!("`var {name}` in the {:?} address space", global.space),
            });
        }
    }
    if let Some(entry) = module.entry_points.iter().find(|e| !entries.contains(&e.name)) {
        return Err(RenderError::CustomShaderResource {
            material,
            declaration: format!("the entry point `{}`", entry.name),
        });
    }
    Ok(())
}

/// The deferred pipelines, and the G-buffer with its bind group for the current target size.
#[derive(Debug)]
pub(super) struct DeferredState {
    gbuffer_layout: wgpu::BindGroupLayout,
    lighting_layout: wgpu::PipelineLayout,
    /// By material variant and double-sidedness.
    pub(super) gbuffer_pipelines: HashMap<(MaterialVariant, bool), wgpu::RenderPipeline>,
    /// By the frame's view and culling.
    pub(super) lighting_pipelines: HashMap<FrameVariant, wgpu::RenderPipeline>,
    pub(super) gbuffer: GBuffer,
    pub(super) bind_group: wgpu::BindGroup,
}

impl Renderer {
    pub(super) fn module<'a>(
        modules: &'a mut ModuleCache,
        custom: &HashMap<u64, Arc<str>>,
        ctx: &GpuContext,
        tangent_lights: u32,
        shader: u64,
        variant: ShaderVariant,
    ) -> &'a wgpu::ShaderModule {
        modules.entry((tangent_lights, shader, variant)).or_insert_with(|| {
            let custom_shade = custom.get(&shader).map_or(forward::DEFAULT_CUSTOM_SHADE, |s| s);
            let source = forward::forward_source_with(tangent_lights, custom_shade, &variant);
            ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("relief forward"),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            })
        })
    }

    /// Each material's custom shader id (0: the built-in shading), each checked by naga on first
    /// sight.
    pub(super) fn material_shaders(&mut self, scene: &relief_core::scene::Scene) -> Result<Vec<u64>, RenderError> {
        scene
            .materials
            .iter()
            .enumerate()
            .map(|(i, m)| match &m.custom_shader {
                Some(source) => self.register_custom_shader(i, source),
                None => Ok(0),
            })
            .collect()
    }

    /// Checks a material's custom shader with naga before wgpu sees it, so a script's typo is an
    /// error naming the material, not a panic in the device's error handler.
    fn register_custom_shader(&mut self, material: usize, source: &Arc<str>) -> Result<u64, RenderError> {
        let id = shader_id(source);
        if self.custom_shaders.contains_key(&id) {
            return Ok(id);
        }
        // Checked once, in the default variant: the variant constants do not change what the
        // custom function may use.
        let full = forward::forward_source_with(8, source, &ShaderVariant::default());
        let at = |location: Option<wgpu::naga::SourceLocation>| custom_line(&full, source, location);
        let module = wgpu::naga::front::wgsl::parse_str(&full).map_err(|e| RenderError::Shader {
            material,
            message: format!("{}{}", at(e.location(&full)), e.emit_to_string(&full)),
        })?;
        wgpu::naga::valid::Validator::new(
            wgpu::naga::valid::ValidationFlags::all(),
            wgpu::naga::valid::Capabilities::default(),
        )
        .validate(&module)
        .map_err(|e| RenderError::Shader {
            material,
            message: format!("{}{}", at(e.location(&full)), e.emit_to_string(&full)),
        })?;
        refuse_own_resources(material, &module)?;
        self.custom_shaders.insert(id, source.clone());
        Ok(id)
    }

    /// Compiles the pipeline for `key` unless it exists.
    pub(super) fn ensure_pipeline(&mut self, ctx: &GpuContext, key: PipelineKey) {
        if self.pipelines.contains_key(&key) {
            return;
        }
        let module =
            Self::module(&mut self.modules, &self.custom_shaders, ctx, key.tangent_lights, key.shader, key.variant);
        // Only the depth-offset variants write frag_depth, which costs early depth testing.
        let (vs, fs) = match (key.path, key.variant.material.parallax_depth) {
            (NormalPath::TangentSpace, false) => ("vs_tangent", "fs_tangent"),
            (NormalPath::TangentSpace, true) => ("vs_tangent", "fs_tangent_depth"),
            (NormalPath::WorldSpace, false) => ("vs_world", "fs_world"),
            (NormalPath::WorldSpace, true) => ("vs_world", "fs_world_depth"),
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

    /// Creates the deferred state on first use, (re)sizes the G-buffer to the target, and compiles
    /// the G-buffer and lighting pipelines `list` needs that do not exist yet.
    pub(super) fn ensure_deferred(&mut self, ctx: &GpuContext, size: (u32, u32), list: &RenderList) {
        if let Some(state) = self.deferred.as_mut().filter(|s| s.gbuffer.size != size) {
            state.gbuffer = GBuffer::new(ctx, size.0, size.1);
            state.bind_group = deferred::gbuffer_bind_group(ctx, &state.gbuffer_layout, &state.gbuffer);
        }
        let state = self.deferred.get_or_insert_with(|| {
            let gbuffer_layout = deferred::gbuffer_layout(ctx);
            let lighting_layout = ctx.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("relief deferred lighting"),
                bind_group_layouts: &[Some(&self.frame_layout), Some(&gbuffer_layout)],
                immediate_size: 0,
            });
            let gbuffer = GBuffer::new(ctx, size.0, size.1);
            DeferredState {
                gbuffer_pipelines: HashMap::new(),
                lighting_pipelines: HashMap::new(),
                bind_group: deferred::gbuffer_bind_group(ctx, &gbuffer_layout, &gbuffer),
                gbuffer,
                gbuffer_layout,
                lighting_layout,
            }
        });
        for &i in &list.gbuffer {
            let key = list.keys[i];
            let entry = (key.variant.material, key.double_sided);
            if let std::collections::hash_map::Entry::Vacant(slot) = state.gbuffer_pipelines.entry(entry) {
                // The G-buffer stage does not depend on the view or culling: one module per material.
                let variant = ShaderVariant { frame: FrameVariant::default(), material: key.variant.material };
                let module = Self::module(&mut self.modules, &self.custom_shaders, ctx, 1, 0, variant);
                let depth_offset = key.variant.material.parallax_depth;
                slot.insert(deferred::gbuffer_pipeline(
                    ctx,
                    &self.pipeline_layout,
                    module,
                    key.double_sided,
                    depth_offset,
                ));
            }
        }
        state
            .lighting_pipelines
            .entry(list.frame)
            .or_insert_with(|| deferred::lighting_pipeline(ctx, &state.lighting_layout, self.format, &list.frame));
    }
}
