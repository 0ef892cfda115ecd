//! A frame as an ordered plan of passes, each declaring the targets it reads and writes. The plan is
//! decided from the render list alone (no GPU), and an attachment is stored at the end of a pass only
//! if a later pass in the plan reads it.
//!
//! Coming passes go in as one variant and one line in [`FramePlan::for_frame`]: a shadow pass per
//! shadow-casting light (writes a shadow map, before the lighting passes read it), a depth prepass
//! (writes depth before the opaque pass), tone mapping (reads an HDR colour target, writes the
//! output) and an overlay for a UI drawn into a window surface (loads the output, last).

use super::Pipeline;
use super::render_list::RenderList;

/// What a pass reads or writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Resource {
    /// The per-cluster light lists (and the light buffer they index).
    ClusterLists,
    /// The output colour (the MSAA colour with its resolve target, where there is one).
    Color,
    /// The depth buffer the scene's meshes are tested against.
    Depth,
    /// The deferred pipeline's albedo, normal and material targets.
    GBuffer,
}

/// One pass of a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pass {
    /// Builds the cluster lists, by compute or on the CPU ([`crate::cull`]).
    LightCulling,
    /// Forward: every opaque object, lit per fragment.
    ForwardOpaque,
    /// Deferred: the built-in-shaded opaque objects into the G-buffer.
    GBuffer,
    /// Deferred: one full-screen pass lighting every pixel from the G-buffer.
    DeferredLighting,
    /// Forward, after the opaque work: custom-shaded opaque objects (deferred frames only) and
    /// the blended ones, far to near.
    ForwardBlended,
}

impl Pass {
    /// A short lower-case name, for test messages.
    #[cfg(test)]
    pub fn name(self) -> &'static str {
        match self {
            Pass::LightCulling => "light culling",
            Pass::ForwardOpaque => "forward opaque",
            Pass::GBuffer => "g-buffer",
            Pass::DeferredLighting => "deferred lighting",
            Pass::ForwardBlended => "forward blended",
        }
    }

    /// What the pass needs an earlier pass (or the frame's inputs) to have written.
    pub fn reads(self) -> &'static [Resource] {
        match self {
            Pass::LightCulling => &[],
            Pass::ForwardOpaque => &[Resource::ClusterLists],
            Pass::GBuffer => &[],
            // The G-buffer keeps its own copy of depth (as a colour) for position reconstruction.
            Pass::DeferredLighting => &[Resource::ClusterLists, Resource::GBuffer],
            Pass::ForwardBlended => &[Resource::ClusterLists, Resource::Color, Resource::Depth],
        }
    }

    /// What the pass writes; [`FramePlan::read_later`] says which of them it must store. The
    /// plan's tests hold the passes to it; `read_later` needs only the reads.
    #[cfg(test)]
    pub fn writes(self) -> &'static [Resource] {
        match self {
            Pass::LightCulling => &[Resource::ClusterLists],
            Pass::ForwardOpaque => &[Resource::Color, Resource::Depth],
            Pass::GBuffer => &[Resource::GBuffer, Resource::Depth],
            Pass::DeferredLighting => &[Resource::Color],
            Pass::ForwardBlended => &[Resource::Color],
        }
    }
}

/// The passes of one frame, in order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FramePlan {
    /// In the order they are recorded; each appears at most once.
    pub passes: Vec<Pass>,
}

impl FramePlan {
    /// The plan for a frame with these draw lists; `culled` adds the culling pass.
    pub fn for_frame(list: &RenderList, culled: bool) -> Self {
        let mut passes = Vec::new();
        if culled {
            passes.push(Pass::LightCulling);
        }
        match list.pipeline {
            Pipeline::Forward => {
                passes.push(Pass::ForwardOpaque);
                if !list.blended.is_empty() {
                    passes.push(Pass::ForwardBlended);
                }
            }
            Pipeline::Deferred => {
                passes.push(Pass::GBuffer);
                passes.push(Pass::DeferredLighting);
                if !list.blended.is_empty() || !list.custom_opaque.is_empty() {
                    passes.push(Pass::ForwardBlended);
                }
            }
        }
        Self { passes }
    }

    /// Whether a pass after the one at `index` reads `resource` (so that pass must store it).
    pub fn read_later(&self, index: usize, resource: Resource) -> bool {
        self.passes.iter().skip(index + 1).any(|p| p.reads().contains(&resource))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn list(pipeline: Pipeline, blended: Vec<usize>, custom_opaque: Vec<usize>) -> RenderList {
        RenderList {
            pipeline,
            fallback: None,
            opaque: Vec::new(),
            gbuffer: Vec::new(),
            custom_opaque,
            blended,
            keys: Vec::new(),
            frame: crate::forward::FrameVariant::default(),
        }
    }

    #[test]
    fn plans_list_their_passes_in_order() {
        use Pass::*;
        let plan = |l: &RenderList, culled| FramePlan::for_frame(l, culled).passes;
        assert_eq!(plan(&list(Pipeline::Forward, vec![], vec![]), true), [LightCulling, ForwardOpaque]);
        assert_eq!(plan(&list(Pipeline::Forward, vec![3], vec![]), false), [ForwardOpaque, ForwardBlended]);
        assert_eq!(plan(&list(Pipeline::Deferred, vec![], vec![]), true), [LightCulling, GBuffer, DeferredLighting]);
        assert_eq!(
            plan(&list(Pipeline::Deferred, vec![], vec![2]), true),
            [LightCulling, GBuffer, DeferredLighting, ForwardBlended]
        );
    }

    #[test]
    fn attachments_are_stored_only_for_later_readers() {
        let forward = FramePlan::for_frame(&list(Pipeline::Forward, vec![], vec![]), true);
        assert!(!forward.read_later(1, Resource::Depth), "nothing reads the forward pass's depth");
        let blended = FramePlan::for_frame(&list(Pipeline::Forward, vec![1], vec![]), true);
        assert!(blended.read_later(1, Resource::Depth) && blended.read_later(1, Resource::Color));
        let deferred = FramePlan::for_frame(&list(Pipeline::Deferred, vec![], vec![]), false);
        assert!(deferred.read_later(0, Resource::GBuffer) && !deferred.read_later(0, Resource::Depth));
        let deferred_glass = FramePlan::for_frame(&list(Pipeline::Deferred, vec![4], vec![]), false);
        assert!(deferred_glass.read_later(0, Resource::Depth), "glass is depth-tested against the g-buffer's depth");
        // Every pass reads only what an earlier pass wrote (or the frame's inputs).
        for plan in [forward, blended, deferred, deferred_glass] {
            for (i, pass) in plan.passes.iter().enumerate() {
                for r in pass.reads() {
                    let written = plan.passes[..i].iter().any(|p| p.writes().contains(r));
                    let input = *r == Resource::ClusterLists && !plan.passes.contains(&Pass::LightCulling);
                    assert!(written || input, "{} reads {r:?} before anything writes it", pass.name());
                }
            }
        }
    }
}
