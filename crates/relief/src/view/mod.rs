//! `relief view`: a window drawn by the same renderer and scene sources as `relief render`, in real
//! time. `app` is the winit application (the frame loop, events to the rooms below), composed of:
//! `session` (what is viewed, its clock, hot reload, dropped files; `reload` is its file watch),
//! `input` (routing events to the script, the camera and the viewer's keys; `keys` names them),
//! `rig` (whose camera is drawn; `camera` holds the pure orbit and fly controllers), `running`
//! (the window, the GPU and the renderers, opened by `window`), `screenshot`, `timing`
//! (`--time-frames`); `tweaks` is what the panel and keys change on top of each frame's scene,
//! `ui` the panel (egui) over that data, and `gui` the egui glue (events in, triangles painted
//! over the frame).
//!
//! This module owns the window and its input; it must not hold rendering logic (that is
//! `relief-render`'s) nor scene building (that is `render`'s sources').

mod app;
mod camera;
mod gui;
mod input;
mod keys;
mod reload;
mod rig;
mod running;
mod screenshot;
mod session;
mod timing;
mod tweaks;
mod ui;
mod window;

use anyhow::{Context, bail};
use relief_render::Pipeline;

use crate::cli::ViewArgs;

pub fn run(args: &ViewArgs) -> anyhow::Result<()> {
    if !args.screenshot_dir.is_dir() {
        bail!("--screenshot-dir {}: no such folder", args.screenshot_dir.display());
    }
    if let Some(dir) = &args.dev {
        let dir = if dir.as_os_str().is_empty() {
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../relief-render/src")
        } else {
            dir.clone()
        };
        if !dir.join("shader/types.wgsl").is_file() {
            bail!(
                "--dev {}: not relief-render's `src` folder (there is no shader/types.wgsl in it); --dev without a \
                 folder uses the source tree this binary was built from",
                dir.display()
            );
        }
        let dir = dir.canonicalize().with_context(|| format!("--dev {}", dir.display()))?;
        println!("relief view: engine shaders from {}", dir.display());
        relief_render::shader::set_source_dir(Some(dir));
    }
    // The source opens first, so a broken script fails before any window appears.
    let source = session::open_source(args)?;
    let options = source.settings(args.look.frame_options(), &args.look)?;
    let samples = args.gpu.samples(options.pipeline);
    if options.pipeline == Pipeline::Deferred && samples != 1 {
        bail!("--msaa {samples}: the deferred pipeline renders without MSAA; use --msaa 1 or --pipeline forward");
    }
    window::check_libraries()?;
    let event_loop = winit::event_loop::EventLoop::new().context(
        "cannot open a window: no display (set DISPLAY, or run under Xvfb; `relief render` needs no display)",
    )?;
    let mut app = app::App::new(args, source, options, samples);
    event_loop.run_app(&mut app).context("the window's event loop failed")?;
    app.finish()
}
