//! The render passes of the frame plan ([`super::plan`]), one function each. Each records its draws
//! into the frame's command encoder; which attachments it clears, loads and stores follows from its
//! place in the plan.

use std::collections::HashMap;

use relief_core::scene::Scene;

use super::pipelines::DeferredState;
use super::plan::{FramePlan, Resource};
use super::render_list::{PipelineKey, RenderList};
use super::sync::GpuScene;
use crate::deferred;
use crate::target::Attachments;

/// What every render pass of one frame shares.
pub(super) struct FrameContext<'a> {
    pub attachments: Attachments<'a>,
    pub frame_bind_group: &'a wgpu::BindGroup,
    pub gpu: &'a GpuScene,
    pub scene: &'a Scene,
    pub list: &'a RenderList,
    pub pipelines: &'a HashMap<PipelineKey, wgpu::RenderPipeline>,
    pub clear: wgpu::Color,
    pub plan: &'a FramePlan,
}

impl FrameContext<'_> {
    fn store(&self, index: usize, resource: Resource) -> wgpu::StoreOp {
        if self.plan.read_later(index, resource) { wgpu::StoreOp::Store } else { wgpu::StoreOp::Discard }
    }

    fn color(&self, load: wgpu::LoadOp<wgpu::Color>) -> Option<wgpu::RenderPassColorAttachment<'_>> {
        Some(wgpu::RenderPassColorAttachment {
            view: self.attachments.color,
            depth_slice: None,
            resolve_target: self.attachments.resolve,
            ops: wgpu::Operations { load, store: wgpu::StoreOp::Store },
        })
    }

    fn depth(
        &self,
        load: wgpu::LoadOp<f32>,
        store: wgpu::StoreOp,
    ) -> Option<wgpu::RenderPassDepthStencilAttachment<'_>> {
        Some(wgpu::RenderPassDepthStencilAttachment {
            view: self.attachments.depth,
            depth_ops: Some(wgpu::Operations { load, store }),
            stencil_ops: None,
        })
    }

    fn forward_pipeline(&self, i: usize) -> &wgpu::RenderPipeline {
        &self.pipelines[&self.list.keys[i]]
    }
}

fn begin<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    label: &str,
    color_attachments: &[Option<wgpu::RenderPassColorAttachment<'_>>],
    depth_stencil_attachment: Option<wgpu::RenderPassDepthStencilAttachment<'_>>,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments,
        depth_stencil_attachment,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// Forward: clears colour and depth, draws every opaque object lit per fragment. Returns the draw
/// calls it recorded, as every pass here does.
pub(super) fn forward_opaque(encoder: &mut wgpu::CommandEncoder, frame: &FrameContext<'_>, index: usize) -> u32 {
    let mut pass = begin(
        encoder,
        "relief forward opaque",
        &[frame.color(wgpu::LoadOp::Clear(frame.clear))],
        frame.depth(wgpu::LoadOp::Clear(1.0), frame.store(index, Resource::Depth)),
    );
    pass.set_bind_group(0, frame.frame_bind_group, &[]);
    draw_objects(&mut pass, frame, &frame.list.opaque, |i| frame.forward_pipeline(i))
}

/// Deferred: the built-in-shaded opaque objects into the G-buffer, with the frame's depth.
pub(super) fn gbuffer(
    encoder: &mut wgpu::CommandEncoder,
    frame: &FrameContext<'_>,
    index: usize,
    state: &DeferredState,
) -> u32 {
    let color_attachments: Vec<Option<wgpu::RenderPassColorAttachment>> = state
        .gbuffer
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
    let mut pass = begin(
        encoder,
        "relief g-buffer",
        &color_attachments,
        frame.depth(wgpu::LoadOp::Clear(1.0), frame.store(index, Resource::Depth)),
    );
    pass.set_bind_group(0, frame.frame_bind_group, &[]);
    let key = |i: usize| (frame.list.keys[i].variant.material, frame.list.keys[i].double_sided);
    draw_objects(&mut pass, frame, &frame.list.gbuffer, |i| &state.gbuffer_pipelines[&key(i)])
}

/// Deferred: one full-screen triangle lights every pixel from the G-buffer into the output.
pub(super) fn deferred_lighting(
    encoder: &mut wgpu::CommandEncoder,
    frame: &FrameContext<'_>,
    state: &DeferredState,
) -> u32 {
    let mut pass = begin(encoder, "relief deferred lighting", &[frame.color(wgpu::LoadOp::Clear(frame.clear))], None);
    pass.set_pipeline(&state.lighting_pipelines[&frame.list.frame]);
    pass.set_bind_group(0, frame.frame_bind_group, &[]);
    pass.set_bind_group(1, &state.bind_group, &[]);
    pass.draw(0..3, 0..1);
    1
}

/// After the opaque work: custom-shaded opaque objects the G-buffer could not take (deferred
/// frames), then the blended ones far to near, depth-tested against what came before.
pub(super) fn forward_blended(encoder: &mut wgpu::CommandEncoder, frame: &FrameContext<'_>, index: usize) -> u32 {
    let mut pass = begin(
        encoder,
        "relief forward blended",
        &[frame.color(wgpu::LoadOp::Load)],
        frame.depth(wgpu::LoadOp::Load, frame.store(index, Resource::Depth)),
    );
    pass.set_bind_group(0, frame.frame_bind_group, &[]);
    let mut draws = 0;
    if frame.list.pipeline == super::Pipeline::Deferred {
        draws += draw_objects(&mut pass, frame, &frame.list.custom_opaque, |i| frame.forward_pipeline(i));
    }
    draws + draw_objects(&mut pass, frame, &frame.list.blended, |i| frame.forward_pipeline(i))
}

/// Draws `order`, switching to `pipeline(object)` whenever it changes; returns the draw calls.
fn draw_objects<'p>(
    pass: &mut wgpu::RenderPass<'_>,
    frame: &FrameContext<'_>,
    order: &[usize],
    pipeline: impl Fn(usize) -> &'p wgpu::RenderPipeline,
) -> u32 {
    let (gpu, scene) = (frame.gpu, frame.scene);
    let mut current: Option<&wgpu::RenderPipeline> = None;
    let mut draws = 0;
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
        draws += 1;
    }
    draws
}
