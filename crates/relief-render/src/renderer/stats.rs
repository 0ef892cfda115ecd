//! What a frame drew, as the renderer counted it while recording the passes.

use super::{DeferredFallback, Pipeline};

/// The counts of the last frame rendered ([`Renderer::last_frame_stats`](super::Renderer::last_frame_stats)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// The pipeline that ran: the one asked for, unless [`fallback`](Self::fallback) says why not.
    pub pipeline: Pipeline,
    /// Why a frame asked for deferred shading was drawn forward; `None` when the pipeline asked
    /// for ran.
    pub fallback: Option<DeferredFallback>,
    /// Draw calls recorded in the frame's render passes: one per drawn object in each pass that
    /// draws it, plus the deferred lighting pass's full-screen triangle. Objects whose mesh has no
    /// triangles are not drawn; light culling's compute dispatches are not draws.
    pub draw_calls: u32,
    /// The triangles of every object's mesh as the frame drew it: a displaced object's refined
    /// mesh, not its source.
    pub triangles: u64,
}
