//! Screenshots (P, `--screenshot-frame`): the frame drawn again offscreen and written as a PNG,
//! at the window's size with the panel painted over it as the window shows it, or at
//! `--screenshot-size` without it.

use std::path::{Path, PathBuf};

use relief_core::scene::Scene;
use relief_render::target::COLOR_FORMAT;
use relief_render::{FrameOptions, OffscreenTarget, Renderer};

use super::gui::Painted;
use super::running::Running;

/// The screenshots asked for and taken.
#[derive(Debug, Default)]
pub struct Screenshots {
    /// P was pressed: one is taken after the next frame.
    pub requested: bool,
    taken: u32,
}

impl Screenshots {
    /// Where the next one goes: relief-view-NNNN.png in `dir`, numbered from 1.
    pub fn next_path(&mut self, dir: &Path) -> PathBuf {
        self.taken += 1;
        dir.join(format!("relief-view-{:04}.png", self.taken))
    }
}

/// Draws `scene` again offscreen and writes it as a PNG: at `size`, or at the window's size with
/// the panel painted over it as the window shows it.
pub fn write(
    r: &mut Running,
    scene: &Scene,
    options: &FrameOptions,
    path: &Path,
    size: Option<(u32, u32)>,
    panel: Option<&Painted>,
) -> anyhow::Result<(u32, u32)> {
    let (w, h) = size.unwrap_or_else(|| r.target.size());
    let target = OffscreenTarget::new(&r.ctx, w, h, r.target.sample_count())?;
    let renderers = &mut r.renderers;
    let (renderer, gpu) = if r.target.format() == COLOR_FORMAT {
        (&mut renderers.renderer, &mut renderers.gpu)
    } else {
        let (renderer, gpu) =
            renderers.shot.get_or_insert_with(|| (Renderer::new(&r.ctx, COLOR_FORMAT, r.target.sample_count()), None));
        (renderer, gpu)
    };
    renderer.render_uploading(&r.ctx, gpu, scene, &target, options)?;
    if let (Some(painted), None) = (panel, size) {
        r.gui.paint(&r.ctx, COLOR_FORMAT, target.output_view(), (w, h), painted)?;
    }
    target.save_png(&r.ctx, path)?;
    Ok((w, h))
}
