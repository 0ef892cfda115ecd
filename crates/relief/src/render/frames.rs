//! The one render loop of `relief render`: a [`SceneSource`] (the cubes, the lights room, a model
//! file, a script) gives the scene of each frame, and [`render_frames`] draws the frames asked for
//! and writes them as PNGs.

use std::borrow::Cow;
use std::ops::Range;
use std::path::{Path, PathBuf};

use relief_core::scene::Scene;
use relief_render::{FrameOptions, GpuContext, GpuScene, OffscreenTarget, RenderTarget, Renderer};

use crate::gpu::{GpuArgs, open_target};

/// Which frames to write, where, and how to draw them.
#[derive(Clone, Copy, Debug)]
pub struct Output<'a> {
    pub gpu: &'a GpuArgs,
    pub out: &'a Path,
    /// Seconds at frame 0.
    pub time: f32,
    pub fps: f32,
    /// `--frames`: how many, numbered OUT-0000.png … when more than one.
    pub frames: u32,
    /// `--frame K`: only this one, to OUT itself.
    pub frame: Option<u32>,
    /// Everything but the time, which each frame sets.
    pub options: FrameOptions,
}

impl Output<'_> {
    /// The frame indices to write, and whether OUT is numbered.
    fn written(&self) -> (Range<u32>, bool) {
        match self.frame {
            Some(k) => (k..k + 1, false),
            None => (0..self.frames, self.frames > 1),
        }
    }

    fn path(&self, frame: u32, numbered: bool) -> PathBuf {
        if !numbered {
            return self.out.to_path_buf();
        }
        let stem = self.out.file_stem().map_or_else(|| "relief".into(), |s| s.to_string_lossy().into_owned());
        self.out.with_file_name(format!("{stem}-{frame:04}.png"))
    }

    /// Seconds of the animation at `frame`.
    pub fn seconds(&self, frame: u32) -> f32 {
        self.time + frame as f32 / self.fps
    }
}

/// One frame to draw: its scene, and what the `wrote …` line says about it after the size and
/// the adapter.
#[derive(Debug)]
pub struct Frame<'a> {
    pub scene: Cow<'a, Scene>,
    pub note: String,
}

/// Where the scenes of `relief render` come from.
pub trait SceneSource {
    /// Moves to frame `index` at `t` seconds. Called for every frame from 0 up to the last one
    /// written, in order, also those not written (`--frame K` runs K + 1 updates of a script).
    fn advance(&mut self, _index: u32, _t: f32) -> anyhow::Result<()> {
        Ok(())
    }

    /// The frame `index` at `t` seconds, after `advance` has reached it; only for frames written.
    fn frame(&mut self, index: u32, t: f32) -> anyhow::Result<Frame<'_>>;
}

/// The GPU side, opened at the first frame written: a script runs its first update before a GPU
/// is needed, so a broken script fails fast and without one.
struct Drawing {
    ctx: GpuContext,
    target: OffscreenTarget,
    renderer: Renderer,
    /// Uploaded with the first frame; later frames update it.
    scene: Option<GpuScene>,
}

impl Drawing {
    fn open(output: &Output<'_>) -> anyhow::Result<Self> {
        let (ctx, target) = open_target(output.gpu, output.options.pipeline)?;
        let renderer = Renderer::new(&ctx, target.format(), target.sample_count());
        Ok(Self { ctx, target, renderer, scene: None })
    }

    fn write(&mut self, scene: &Scene, options: &FrameOptions, path: &Path) -> anyhow::Result<()> {
        self.renderer.render_uploading(&self.ctx, &mut self.scene, scene, &self.target, options)?;
        self.target.save_png(&self.ctx, path)?;
        Ok(())
    }
}

/// Draws the frames `output` asks for from `source` and writes each as a PNG, reporting it on
/// stdout.
pub fn render_frames(output: &Output<'_>, source: &mut impl SceneSource) -> anyhow::Result<()> {
    let (written, numbered) = output.written();
    let mut drawing = None;
    for index in 0..written.end {
        let t = output.seconds(index);
        source.advance(index, t)?;
        if !written.contains(&index) {
            continue;
        }
        let drawing = match &mut drawing {
            Some(d) => d,
            None => drawing.insert(Drawing::open(output)?),
        };
        let Frame { scene, note } = source.frame(index, t)?;
        let path = output.path(index, numbered);
        drawing.write(&scene, &FrameOptions { time: t, ..output.options }, &path)?;
        println!(
            "wrote {} ({}×{}, {}, {note})",
            path.display(),
            output.gpu.width,
            output.gpu.height,
            drawing.ctx.describe()
        );
    }
    Ok(())
}
