//! The frame's lights on the GPU: the light buffer, and the light-culling pass of the frame plan,
//! which builds the cluster lists by compute ([`crate::cull`]) or, where the adapter has no
//! compute, on the CPU with `ClusterGrid::assign`.

use glam::{Mat4, Vec3};
use relief_core::clusters::ClusterGrid;
use relief_core::scene::Scene;

use super::{MAX_UNCULLED_LIGHTS_SOFTWARE, RenderError, Renderer};
use crate::GpuContext;
use crate::cull::{self, GpuCuller};
use crate::gpu_types::LightRaw;
use crate::storage::GrowBuffer;

pub(super) const LIGHT_SIZE: usize = std::mem::size_of::<LightRaw>();

/// Cluster boxes and the grid and projection they were computed for.
pub(super) type ClusterBoxes = (ClusterGrid, Mat4, Vec<(Vec3, Vec3)>);

impl Renderer {
    pub(super) fn frame_bind_group(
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

    fn rebuild_frame_bind_group(&mut self, ctx: &GpuContext) {
        self.frame_bind_group = Self::frame_bind_group(
            ctx,
            &self.frame_layout,
            &self.frame_buffer,
            [&self.lights, &self.cluster_headers, &self.cluster_indices],
        );
    }

    /// Uploads the scene's lights, refusing counts the adapter cannot hold or (unculled, on a
    /// software adapter) cannot loop over.
    pub(super) fn upload_lights(&mut self, ctx: &GpuContext, scene: &Scene, culled: bool) -> Result<(), RenderError> {
        let max = ctx.device.limits().max_storage_buffer_binding_size as usize / LIGHT_SIZE;
        if scene.lights.len() > max {
            return Err(RenderError::TooManyLights { lights: scene.lights.len(), max, limit: "the light buffer" });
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
        if self.lights.write(ctx, bytemuck::cast_slice(&raw)) {
            self.rebuild_frame_bind_group(ctx);
        }
        Ok(())
    }

    /// The light-culling pass: the cluster lists for `grid`, recorded into `encoder` by compute
    /// where the adapter has it, else built on the CPU and uploaded.
    pub(super) fn cull_lights(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        grid: &ClusterGrid,
    ) -> Result<(), RenderError> {
        let aspect = grid.width as f32 / grid.height as f32;
        let clip_from_view = scene.camera.clip_from_view(aspect);
        if self.cluster_aabbs.as_ref().is_none_or(|(g, p, _)| g != grid || *p != clip_from_view) {
            self.cluster_aabbs = Some((*grid, clip_from_view, grid.cluster_aabbs(clip_from_view)));
        }
        let aabbs = self.cluster_aabbs.as_ref().map_or(&[][..], |(_, _, a)| a.as_slice());
        let grown = if self.culls_on_gpu(ctx) {
            let culler = self.culler.get_or_insert_with(|| GpuCuller::new(ctx));
            culler.encode(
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
            )?
        } else {
            let lists = grid.assign_with(aabbs, &scene.lights, scene.camera.view_from_world(), clip_from_view);
            let max_entries = ctx.device.limits().max_storage_buffer_binding_size as usize / 4;
            if lists.indices.len() > max_entries {
                return Err(RenderError::ClusterListsTooLarge {
                    lights: scene.lights.len(),
                    what: "cluster lists",
                    entries: lists.indices.len(),
                    max: max_entries,
                });
            }
            self.cluster_headers.write(ctx, bytemuck::cast_slice(&lists.headers))
                | self.cluster_indices.write(ctx, bytemuck::cast_slice(&lists.indices))
        };
        if grown {
            self.rebuild_frame_bind_group(ctx);
        }
        Ok(())
    }

    /// Culls lights on the CPU even where compute shaders exist (the fallback path; tests compare
    /// the two).
    #[cfg(feature = "testing")]
    pub fn set_cpu_culling(&mut self, on: bool) {
        self.force_cpu_culling = on;
    }

    /// Whether culled frames run the compute path on this adapter.
    pub fn culls_on_gpu(&self, ctx: &GpuContext) -> bool {
        !self.force_cpu_culling && cull::supported(ctx)
    }

    /// The cluster lists of the last culled frame, read back from the GPU (waits for it), for the
    /// tests that hold them to the CPU's.
    #[cfg(feature = "testing")]
    pub fn read_cluster_lists(&self, ctx: &GpuContext, cluster_count: usize) -> relief_core::clusters::ClusterLists {
        let headers: Vec<[u32; 2]> =
            bytemuck::pod_collect_to_vec(&self.cluster_headers.read(ctx, cluster_count as u64 * 8));
        let total = headers.iter().map(|h| (h[0] + h[1]) as u64).max().unwrap_or(0);
        let indices: Vec<u32> = bytemuck::pod_collect_to_vec(&self.cluster_indices.read(ctx, total * 4));
        relief_core::clusters::ClusterLists { headers, indices }
    }
}
