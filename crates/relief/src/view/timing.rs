//! `--time-frames`: the window's frame times and those of the same frames rendered offscreen at
//! the window's size and sample count by a renderer of their own, each frame waited for, measured
//! turn by turn; the medians and their ratio are printed once enough frames are in.

use std::time::Instant;

use relief_core::scene::Scene;
use relief_render::target::COLOR_FORMAT;
use relief_render::{FrameOptions, GpuContext, GpuScene, OffscreenTarget, Renderer, SurfaceTarget};

/// Frames left unmeasured first (pipelines compile, caches fill).
const WARM_UP_FRAMES: u32 = 5;

/// Window frames timed between two offscreen blocks: the two are measured turn by turn, so a change
/// in the load of a shared machine falls on both rather than on whichever ran at the time.
const TIMING_BLOCK: usize = 5;

fn median(times: &[f64]) -> f64 {
    let mut sorted = times.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted.get(sorted.len() / 2).copied().unwrap_or(0.0)
}

pub struct Timing {
    /// How many frames of each to time.
    wanted: usize,
    /// Window frames still to leave out.
    skip: u32,
    window: Vec<f64>,
    offscreen: Vec<f64>,
    bench: Option<(OffscreenTarget, Renderer, GpuScene)>,
    /// Set once the times are printed.
    pub reported: bool,
}

impl Timing {
    pub fn new(frames: u32) -> Self {
        Self {
            wanted: frames as usize,
            skip: WARM_UP_FRAMES,
            window: Vec::new(),
            offscreen: Vec::new(),
            bench: None,
            reported: false,
        }
    }

    /// Takes the window frame that began at `started` and was waited for; after each block of
    /// them, renders as many offscreen. Prints the result once all are in.
    pub fn frame_done(
        &mut self,
        ctx: &GpuContext,
        window: &SurfaceTarget,
        started: Instant,
        scene: &Scene,
        options: &FrameOptions,
    ) -> anyhow::Result<()> {
        if self.skip > 0 {
            self.skip -= 1;
        } else if self.window.len() < self.wanted {
            self.window.push(started.elapsed().as_secs_f64() * 1000.0);
            if self.window.len().is_multiple_of(TIMING_BLOCK) || self.window.len() == self.wanted {
                self.offscreen_block(ctx, window, scene, options)?;
                // The X server may still be taking the last picture in while the offscreen
                // block ran; the window frame after it is left out.
                self.skip = 1;
            }
        }
        if self.window.len() >= self.wanted && !self.reported {
            let (window_ms, offscreen_ms) = (median(&self.window), median(&self.offscreen));
            let (w, h) = window.size();
            println!(
                "relief view: median frame at {w}×{h} over {} frames, window and offscreen in \
                 alternating blocks of {TIMING_BLOCK}: {window_ms:.2} ms in the window, {offscreen_ms:.2} ms \
                 offscreen; window / offscreen {:.3}",
                self.wanted,
                window_ms / offscreen_ms
            );
            self.reported = true;
        }
        Ok(())
    }

    /// Renders `scene` offscreen until there are as many offscreen times as window times: one
    /// unmeasured frame first (as many as the window had, the first time).
    fn offscreen_block(
        &mut self,
        ctx: &GpuContext,
        window: &SurfaceTarget,
        scene: &Scene,
        options: &FrameOptions,
    ) -> anyhow::Result<()> {
        let mut unmeasured = 1;
        if self.bench.is_none() {
            let (w, h) = window.size();
            let target = OffscreenTarget::new(ctx, w, h, window.sample_count())?;
            let renderer = Renderer::new(ctx, COLOR_FORMAT, window.sample_count());
            let gpu = renderer.upload(ctx, scene)?;
            self.bench = Some((target, renderer, gpu));
            unmeasured = WARM_UP_FRAMES;
        }
        let Some((target, renderer, gpu)) = &mut self.bench else { return Ok(()) };
        for i in 0..unmeasured + (self.window.len() - self.offscreen.len()) as u32 {
            let started = Instant::now();
            renderer.render(ctx, gpu, scene, target, options)?;
            ctx.wait_idle();
            if i >= unmeasured {
                self.offscreen.push(started.elapsed().as_secs_f64() * 1000.0);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_is_the_middle_time() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[]), 0.0);
    }
}
