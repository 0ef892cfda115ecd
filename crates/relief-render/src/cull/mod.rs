//! Clustered light culling by compute shader (`cluster_cull.wgsl`), used where the adapter
//! has compute (Vulkan, GL 4.3+ including llvmpipe). Where it does not (WebGL2), the renderer falls
//! back to the same assignment on the CPU (`relief_core::clusters`), which is also the oracle the
//! tests compare this with.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use relief_core::Light;
use relief_core::clusters::ClusterGrid;

use crate::storage::GrowBuffer;
use crate::{GpuContext, RenderError};

/// The culling passes' uniform, field for field the `Cull` struct of `cluster_cull.wgsl` (a naga
/// test checks sizes and offsets). Matrices are column-major, as glam's `to_cols_array_2d` gives
/// them.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct CullRaw {
    /// The camera's view matrix (view space looks down −Z).
    pub view_from_world: [[f32; 4]; 4],
    /// The camera's projection, for the cluster tiles' screen-space extents.
    pub clip_from_view: [[f32; 4]; 4],
    /// Tiles across, tiles down, depth slices, tile side in pixels.
    pub grid: [u32; 4],
    /// View depth (positive, world units) where the first slice begins.
    pub near: f32,
    /// View depth (positive, world units) where the last slice ends.
    pub far: f32,
    /// `slices / ln(far / near)`.
    pub slice_scale: f32,
    /// Padding to the WGSL layout; zero.
    pub _pad0: f32,
    /// Target size in pixels.
    pub viewport: [f32; 2],
    /// Padding to the WGSL layout; zero.
    pub _pad1: [f32; 2],
    /// Lights in the light buffer.
    pub light_count: u32,
    /// Tiles across × tiles down × slices.
    pub cluster_count: u32,
    /// Entries the index buffer holds.
    pub capacity: u32,
    /// Padding to the WGSL layout; zero.
    pub _pad2: u32,
}

/// True when the adapter can run the culling compute shaders.
pub fn supported(ctx: &GpuContext) -> bool {
    let flags = ctx.adapter.get_downlevel_capabilities().flags;
    flags.contains(wgpu::DownlevelFlags::COMPUTE_SHADERS)
        && ctx.device.limits().max_storage_buffers_per_shader_stage >= 5
        && ctx.device.limits().max_compute_workgroup_size_x >= 256
}

/// Workgroup counts of one culling frame, checked against the adapter's limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dispatch {
    /// Along x of the count and fill passes (64 lights a group; y is the depth slice).
    pub light_groups: u32,
    /// Of the finish pass (64 clusters a group).
    pub cluster_groups: u32,
}

impl Dispatch {
    /// The dispatch for `lights` lights over `clusters` clusters whose lists hold at most
    /// `entries_bound` entries, or the error that names the limit a frame would pass. Each limit
    /// here was once a place where lights could be lost without a word: a dispatch larger than the
    /// adapter allows, lists longer than one storage binding.
    pub fn plan(
        lights: usize,
        clusters: usize,
        entries_bound: usize,
        limits: &wgpu::Limits,
    ) -> Result<Self, RenderError> {
        let groups = |n: usize| u32::try_from(n.div_ceil(64).max(1)).unwrap_or(u32::MAX);
        let (light_groups, cluster_groups) = (groups(lights), groups(clusters));
        let max_groups = limits.max_compute_workgroups_per_dimension;
        if light_groups > max_groups {
            return Err(RenderError::TooManyLights {
                lights,
                max: max_groups as usize * 64,
                limit: "one culling dispatch",
            });
        }
        let binding_words = limits.max_storage_buffer_binding_size as usize / 4;
        // The boxes take 8 words a cluster, the headers 2; the grid is bounded (ClusterGrid::new),
        // so this holds on every adapter WebGPU allows, but say so if it ever does not.
        if cluster_groups > max_groups || clusters * 8 > binding_words {
            return Err(RenderError::ClusterListsTooLarge {
                lights,
                what: "cluster boxes",
                entries: clusters * 8,
                max: binding_words,
            });
        }
        if entries_bound > binding_words {
            return Err(RenderError::ClusterListsTooLarge {
                lights,
                what: "cluster lists",
                entries: entries_bound,
                max: binding_words,
            });
        }
        Ok(Self { light_groups, cluster_groups })
    }
}

/// The compute culling pipelines and their scratch buffers (cluster boxes, per-cluster counts),
/// kept between frames; the lists themselves live in buffers the renderer owns.
#[derive(Debug)]
pub(crate) struct GpuCuller {
    layout: wgpu::BindGroupLayout,
    count: wgpu::ComputePipeline,
    scan: wgpu::ComputePipeline,
    fill: wgpu::ComputePipeline,
    finish: wgpu::ComputePipeline,
    uniform: wgpu::Buffer,
    boxes: GrowBuffer,
    counts: GrowBuffer,
    boxes_key: Option<(ClusterGrid, Mat4)>,
}

fn entry(binding: u32, ty: wgpu::BufferBindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer { ty, has_dynamic_offset: false, min_binding_size: None },
        count: None,
    }
}

/// The composed compute module (the shared types for `Light`, then the culling passes).
pub fn cull_source() -> String {
    crate::shader::compose(
        &[&crate::shader::file("shader/types.wgsl")],
        &[&crate::shader::file("cull/cluster_cull.wgsl")],
    )
}

impl GpuCuller {
    /// Compiles the four culling passes (count, scan, fill, finish). Call only where
    /// [`supported`] is true.
    pub fn new(ctx: &GpuContext) -> Self {
        let storage = |read_only| wgpu::BufferBindingType::Storage { read_only };
        let layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("relief cull"),
            entries: &[
                entry(0, wgpu::BufferBindingType::Uniform),
                entry(1, storage(true)),
                entry(2, storage(true)),
                entry(3, storage(false)),
                entry(4, storage(false)),
                entry(5, storage(false)),
            ],
        });
        let pipeline_layout = ctx.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("relief cull"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("relief cluster_cull.wgsl"),
            source: wgpu::ShaderSource::Wgsl(cull_source().into()),
        });
        let pipeline = |entry: &str| {
            ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        Self {
            count: pipeline("cs_count"),
            scan: pipeline("cs_scan"),
            fill: pipeline("cs_fill"),
            finish: pipeline("cs_finish"),
            layout,
            uniform: ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("relief cull uniforms"),
                size: std::mem::size_of::<CullRaw>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            boxes: GrowBuffer::new(ctx, "relief cluster boxes", 4096),
            counts: GrowBuffer::new(ctx, "relief cluster counts", 4096),
            boxes_key: None,
        }
    }

    /// Records the culling passes into `encoder`, sizing `headers` and `indices` first. Returns true
    /// when either buffer was replaced (the frame bind group must then be rebuilt). Refuses, rather
    /// than truncating lists, a frame whose lights need more workgroups than one dispatch may have
    /// or more list entries than one storage binding holds.
    #[allow(clippy::too_many_arguments)]
    pub fn encode(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        grid: &ClusterGrid,
        view_from_world: Mat4,
        clip_from_view: Mat4,
        aabbs: &[(Vec3, Vec3)],
        lights: &[Light],
        light_buffer: &GrowBuffer,
        headers: &mut GrowBuffer,
        indices: &mut GrowBuffer,
    ) -> Result<bool, RenderError> {
        let clusters = grid.count();
        // An upper bound on the lists' total length: every cluster in each light's range (the
        // sphere test only removes entries), plus one per cluster as slack for rounding.
        let entries_bound: usize = lights
            .iter()
            .filter_map(|l| grid.light_bounds(l, view_from_world, clip_from_view))
            .map(|b| b.cluster_count())
            .sum::<usize>()
            + clusters;
        let dispatch = Dispatch::plan(lights.len(), clusters, entries_bound, &ctx.device.limits())?;
        let capacity = entries_bound;
        if self.boxes_key != Some((*grid, clip_from_view)) {
            let flat: Vec<[f32; 4]> =
                aabbs.iter().flat_map(|(lo, hi)| [lo.extend(0.0).to_array(), hi.extend(0.0).to_array()]).collect();
            self.boxes.write(ctx, bytemuck::cast_slice(&flat));
            self.boxes_key = Some((*grid, clip_from_view));
        }
        self.counts.ensure(ctx, clusters as u64 * 4);
        let mut grown = headers.ensure(ctx, clusters as u64 * 8);
        grown |= indices.ensure(ctx, capacity as u64 * 4);
        let raw = CullRaw {
            view_from_world: view_from_world.to_cols_array_2d(),
            clip_from_view: clip_from_view.to_cols_array_2d(),
            grid: [grid.tiles_x, grid.tiles_y, grid.slices, grid.tile_px],
            near: grid.near,
            far: grid.far,
            slice_scale: grid.slice_scale(),
            _pad0: 0.0,
            viewport: [grid.width as f32, grid.height as f32],
            _pad1: [0.0; 2],
            light_count: lights.len() as u32,
            cluster_count: clusters as u32,
            capacity: capacity as u32,
            _pad2: 0,
        };
        ctx.queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&raw));
        let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("relief cull"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: self.uniform.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: light_buffer.buffer.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: self.boxes.buffer.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: self.counts.buffer.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 4, resource: headers.buffer.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 5, resource: indices.buffer.as_entire_binding() },
            ],
        });
        encoder.clear_buffer(&self.counts.buffer, 0, Some(clusters as u64 * 4));
        let mut pass = encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("relief cull"), timestamp_writes: None });
        pass.set_bind_group(0, &bind_group, &[]);
        // Count and fill: one invocation per (light, slice), so that no invocation loops over more
        // than one slice's tiles (see `ClusterGrid::new`).
        for (pipeline, groups) in [
            (&self.count, [dispatch.light_groups, grid.slices]),
            (&self.scan, [1, 1]),
            (&self.fill, [dispatch.light_groups, grid.slices]),
            (&self.finish, [dispatch.cluster_groups, 1]),
        ] {
            pass.set_pipeline(pipeline);
            pass.dispatch_workgroups(groups[0], groups[1], 1);
        }
        Ok(grown)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use relief_core::clusters::{MAX_TILES_PER_SLICE, SHADER_LOOP_BUDGET, SLICES};

    #[test]
    fn dispatch_refuses_each_limit_at_its_edge() {
        let limits = wgpu::Limits::downlevel_defaults();
        let max_groups = limits.max_compute_workgroups_per_dimension as usize;
        let words = limits.max_storage_buffer_binding_size as usize / 4;
        let ok = Dispatch::plan(max_groups * 64, 1000, words, &limits).unwrap();
        assert_eq!(ok, Dispatch { light_groups: max_groups as u32, cluster_groups: 16 });
        assert!(matches!(
            Dispatch::plan(max_groups * 64 + 1, 1000, 10, &limits),
            Err(RenderError::TooManyLights { max, limit: "one culling dispatch", .. }) if max == max_groups * 64
        ));
        let too_long = Dispatch::plan(10, 1000, words + 1, &limits).unwrap_err();
        assert!(matches!(too_long, RenderError::ClusterListsTooLarge { what: "cluster lists", .. }), "{too_long}");
        assert!(too_long.to_string().contains(&format!("{}", words + 1)), "{too_long}");
        assert!(Dispatch::plan(0, 1, 1, &limits).is_ok_and(|d| d.light_groups == 1), "an empty frame still dispatches");
    }

    #[test]
    fn the_largest_grid_fits_every_binding_and_the_loop_budget() {
        let limits = wgpu::Limits::downlevel_defaults();
        let clusters = (MAX_TILES_PER_SLICE * SLICES) as usize;
        assert!(Dispatch::plan(1, clusters, clusters, &limits).is_ok());
        // The scan: each of its 256 threads walks its share of the clusters twice.
        let scan_iterations = 2 * clusters.div_ceil(256) + 8;
        // Count and fill: one slice's tiles, at most one loop exit a row (rows ≤ tiles), and the 8
        // box corners.
        let walk_iterations = 2 * MAX_TILES_PER_SLICE as usize + 8;
        assert!(scan_iterations.max(walk_iterations) < SHADER_LOOP_BUDGET as usize);
    }
}
