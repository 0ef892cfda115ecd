//! The winit application: one window, a frame per redraw (the session's update with the real
//! `dt`, the camera, the panel's edits, the renderer, the panel, present, screenshots and
//! timing), window events given to the panel first and then routed to the camera, the script and
//! the viewer's keys.

use std::path::PathBuf;
use std::time::Instant;

use relief_core::material::SurfaceDetail;
use relief_core::scene::Scene;
use relief_render::DeferredFallback;
use relief_render::{FrameOptions, Pipeline, RenderTarget, Renderer, ViewMode};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::ActiveEventLoop;
use winit::window::WindowId;

use super::camera::FlyKeys;
use super::gui::Painted;
use super::input::{Input, Routed};
use super::keys::ViewerKey;
use super::rig::CameraRig;
use super::running::Running;
use super::screenshot::{self, Screenshots};
use super::session::Session;
use super::timing::Timing;
use super::tweaks::Tweaks;
use super::ui::{self, PanelState, Request, Stats};
use crate::cli::ViewArgs;
use crate::render::Source;

/// The longest step a frame's `dt` may be, so a stall (a breakpoint, a slow first frame) does not
/// throw animations a long way forward.
const MAX_DT: f32 = 0.25;

pub struct App<'a> {
    args: &'a ViewArgs,
    session: Session,
    samples: u32,
    running: Option<Running>,
    /// The error that ended the loop, returned by `finish`.
    fatal: Option<anyhow::Error>,
    input: Input,
    rig: CameraRig,
    last: Instant,
    screenshots: Screenshots,
    /// `--time-frames`.
    timing: Option<Timing>,
    /// Set once the timing is printed or the `--screenshot-frame` written: the loop ends after
    /// this frame.
    done: bool,
    panel: PanelState,
    tweaks: Tweaks,
    requests: Vec<Request>,
    stats: Stats,
    /// The last error of a reload, a script, or a dropped file, shown in the window until the
    /// next good reload.
    error: Option<String>,
}

impl<'a> App<'a> {
    pub fn new(args: &'a ViewArgs, source: Source, options: FrameOptions, samples: u32) -> Self {
        Self {
            args,
            session: Session::new(args, source, options),
            samples,
            running: None,
            fatal: None,
            input: Input::default(),
            rig: CameraRig::default(),
            last: Instant::now(),
            screenshots: Screenshots::default(),
            timing: args.time_frames.map(Timing::new),
            done: false,
            // Timing compares the renderer's frame in the window with the same frame offscreen,
            // which has no panel.
            panel: PanelState::new(!args.no_panel && args.time_frames.is_none()),
            tweaks: Tweaks::default(),
            requests: Vec::new(),
            stats: Stats::default(),
            error: None,
        }
    }

    /// The loop's outcome, once it has ended.
    pub fn finish(self) -> anyhow::Result<()> {
        self.fatal.map_or(Ok(()), Err)
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, error: anyhow::Error) {
        self.fatal = Some(error);
        event_loop.exit();
    }

    fn open(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<Running> {
        let screen = event_loop.primary_monitor().or_else(|| event_loop.available_monitors().next()).map(|m| m.size());
        let size = super::window::first_size((self.args.gpu.width, self.args.gpu.height), screen);
        let running = Running::open(event_loop, self.args, &self.title(), size, self.samples)?;
        self.stats.adapter = running.ctx.describe();
        Ok(running)
    }

    fn title(&self) -> String {
        format!("relief view — {}", self.session.name)
    }

    /// Makes `source` the one drawn, keeping the user's camera and edits; the old one is kept
    /// until the new one has drawn a frame.
    fn replace_source(&mut self, source: Source, options: FrameOptions) {
        let mut pipeline = self.session.options.pipeline;
        if options.pipeline != pipeline {
            pipeline = self.switch_pipeline(options.pipeline);
        }
        self.session.replace(source, FrameOptions { pipeline, ..options });
        if let Some(r) = &mut self.running {
            // The new world's meshes and materials are new: upload them afresh.
            r.renderers.forget_scene();
        }
    }

    /// Draws with `pipeline` from the next frame.
    fn set_pipeline(&mut self, pipeline: Pipeline) {
        self.session.options.pipeline = self.switch_pipeline(pipeline);
    }

    /// Readies the window for `pipeline`, rebuilding the renderer when the sample count changes
    /// (deferred draws without MSAA; forward gets `--msaa` back): `pipeline`, or the one drawn
    /// now if the switch failed.
    fn switch_pipeline(&mut self, pipeline: Pipeline) -> Pipeline {
        let samples = match pipeline {
            Pipeline::Deferred => 1,
            Pipeline::Forward => self.args.gpu.samples(Pipeline::Forward),
        };
        if let Some(r) = &mut self.running
            && let Err(e) = r.set_sample_count(samples)
        {
            self.error = Some(format!("cannot switch to {pipeline:?}: {e}"));
            return self.session.options.pipeline;
        }
        self.samples = samples;
        println!("relief view: pipeline {}", pipeline_name(pipeline));
        pipeline
    }

    /// Opens a file dropped on the window (a model or a script) in place of the scene.
    fn open_dropped(&mut self, path: PathBuf) {
        match Session::open_dropped(self.args, &path) {
            Ok((source, options)) => {
                // Kept as the last good source too: a dropped file whose first frame fails goes
                // back to the scene it replaced instead of ending the viewer.
                self.replace_source(source, options);
                self.rig.forget_scene();
                self.session.opened(&path);
                self.error = None;
                if let Some(r) = &self.running {
                    r.window.set_title(&self.title());
                }
                println!("relief view: opened {}", path.display());
            }
            Err(e) => {
                let message = format!("cannot open {}: {e:#}", path.display());
                eprintln!("relief: {message}");
                self.error = Some(message);
            }
        }
    }

    /// Re-runs a saved script; a broken one is reported (in the window too) and the running one
    /// kept.
    fn reload(&mut self) {
        let Some((path, loaded)) = self.session.reload(self.args) else { return };
        match loaded {
            Ok((source, options)) => {
                self.replace_source(source, options);
                self.error = None;
                println!("relief view: reloaded {}", path.display());
            }
            Err(e) => {
                let message = format!("reload of {} failed: {e:#}", path.display());
                eprintln!("relief: {message}, the last good version keeps running");
                self.error = Some(message);
            }
        }
    }

    /// One displayed frame.
    fn redraw(&mut self) -> anyhow::Result<()> {
        let now = Instant::now();
        let real_dt = (now - self.last).as_secs_f32();
        let dt = real_dt.min(MAX_DT);
        self.last = now;
        self.panel.frame_time(real_dt * 1000.0);
        if self.session.script_saved(now) {
            self.reload();
        }
        if self.session.engine_shaders_saved(now)
            && let Some(r) = &mut self.running
        {
            println!("relief view: engine shaders changed; rebuilding the pipelines");
            r.renderers.rebuild(&r.ctx, &r.target);
        }
        if let Some(message) = self.session.update(dt, &mut self.input)? {
            self.error = Some(message);
        }
        let (index, t, mut scene) = self.session.next_frame()?;
        self.rig.observe(&scene);
        let keys = if self.rig.flying() { self.input.fly_keys() } else { FlyKeys::default() };
        scene.camera = self.rig.resolve(&scene.camera, dt, keys);
        let slots = self.tweaks.apply(&mut scene);
        let options = FrameOptions { time: t, ..self.session.options };
        // A script's camera list walks its whole hierarchy: only while the panel shows it.
        let source = &self.session.source;
        let (cameras, active_camera) =
            if self.panel.shown { (source.camera_names(), source.camera()) } else { (Vec::new(), None) };
        let Some(r) = &mut self.running else { return Ok(()) };
        let started = Instant::now();
        let drawn = r.renderers.draw(&r.ctx, &r.target, &scene, &options);
        if drawn.rebuilt {
            self.error = None;
            println!("relief view: engine shaders rebuilt");
        }
        if let Some(e) = drawn.rebuild_failed {
            let message = format!("the engine's shaders: {e:#}");
            eprintln!("relief: error (the last good version keeps running): {message}");
            self.error = Some(message);
        }
        let frame = match drawn.frame {
            Ok(frame) => {
                self.session.drew();
                frame
            }
            Err(e) => {
                let message = format!("{}: {e:#}", self.session.name);
                if !self.session.roll_back() {
                    return Err(e);
                }
                eprintln!("relief: error (the last good version keeps running): {message}");
                self.error = Some(message);
                r.renderers.gpu = None;
                return Ok(());
            }
        };
        self.stats.size = r.target.size();
        self.stats.samples = r.target.sample_count();
        count(&mut self.stats, &scene, &r.renderers.renderer);
        // With nothing to show, egui is not run at all (its input is dropped), so the window's
        // frame is the renderer's and the presentation's alone.
        let quiet = !self.panel.shown && !self.panel.help && self.error.is_none();
        let painted = if quiet {
            r.gui.skip(&r.window)
        } else {
            r.gui.run(&r.window, &r.ctx, |ctx| {
                let controls = ui::Controls {
                    options: &mut self.session.options,
                    tweaks: &mut self.tweaks,
                    requests: &mut self.requests,
                };
                let shown = ui::Shown {
                    stats: &self.stats,
                    scene: &scene,
                    slots: &slots,
                    cameras: &cameras,
                    camera: active_camera,
                    user_camera: self.rig.user,
                    error: self.error.as_deref(),
                };
                ui::show(ctx, &mut self.panel, controls, &shown);
            })
        };
        if let Some(frame) = frame {
            r.gui.paint(&r.ctx, frame.format(), frame.output_view(), frame.size(), &painted)?;
            r.window.pre_present_notify();
            frame.present(&r.ctx);
            if self.timing.is_some() {
                // Waited for, as the offscreen frames are, so the two compare like with like.
                r.ctx.wait_idle();
            }
        }
        self.after_frame(index, started, &scene, &options, &painted)
    }

    /// What follows a displayed frame: `--time-frames`' timing (the frame began at `started`),
    /// the screenshot asked for, and the panel's requests.
    fn after_frame(
        &mut self,
        index: u32,
        started: Instant,
        scene: &Scene,
        options: &FrameOptions,
        painted: &Painted,
    ) -> anyhow::Result<()> {
        let Some(r) = &mut self.running else { return Ok(()) };
        if let Some(timing) = &mut self.timing {
            timing.frame_done(&r.ctx, &r.target, started, scene, options)?;
            self.done |= timing.reported;
        }
        let last_frame = self.args.screenshot_frame == Some(index);
        if std::mem::take(&mut self.screenshots.requested) || last_frame {
            let path = self.screenshots.next_path(&self.args.screenshot_dir);
            let panel = self.panel.shown.then_some(painted);
            match screenshot::write(r, scene, options, &path, self.args.screenshot_size, panel) {
                Ok((w, h)) => println!("wrote {} ({w}×{h})", path.display()),
                Err(e) if last_frame => return Err(e.context("the --screenshot-frame screenshot")),
                Err(e) => eprintln!("relief: screenshot failed: {e:#}"),
            }
            self.done |= last_frame;
        }
        for request in std::mem::take(&mut self.requests) {
            self.request(request);
        }
        Ok(())
    }

    fn request(&mut self, request: Request) {
        match request {
            Request::Pipeline(p) => self.set_pipeline(p),
            Request::Camera(i) => {
                self.rig.release();
                if let Err(e) = self.session.source.use_camera(i) {
                    self.error = Some(format!("cannot use camera {i}: {e:#}"));
                }
            }
            Request::ReleaseCamera => self.rig.release(),
            Request::FrameScene => self.rig.frame_scene(),
        }
    }

    /// The viewer's own keys (see [`ui::KEYS`]).
    fn viewer_key(&mut self, event_loop: &ActiveEventLoop, key: ViewerKey) {
        let options = &mut self.session.options;
        match key {
            ViewerKey::Quit => event_loop.exit(),
            ViewerKey::Panel => self.panel.shown = !self.panel.shown,
            ViewerKey::Help => self.panel.help = !self.panel.help,
            ViewerKey::Pause => {
                let paused = &mut self.session.paused;
                *paused = !*paused;
                println!("relief view: {}", if *paused { "paused" } else { "running" });
            }
            ViewerKey::Screenshot => self.screenshots.requested = true,
            ViewerKey::FrameScene => self.rig.frame_scene(),
            ViewerKey::Fly => self.rig.toggle_fly(),
            ViewerKey::ReleaseCamera => self.rig.release(),
            ViewerKey::NormalMaps => {
                self.tweaks.normal_maps = !self.tweaks.normal_maps;
                println!("relief view: normal maps {}", if self.tweaks.normal_maps { "on" } else { "off" });
            }
            ViewerKey::SurfaceDetail => {
                let all = SurfaceDetail::ALL;
                let next = match self.tweaks.surface_detail {
                    None => Some(all[0].1),
                    Some(d) => all.iter().position(|(_, m)| *m == d).and_then(|i| all.get(i + 1)).map(|(_, m)| *m),
                };
                self.tweaks.surface_detail = next;
                println!("relief view: height maps: {}", next.map_or("each material's own", SurfaceDetail::name));
            }
            ViewerKey::View => {
                let all = ViewMode::ALL;
                let i = all.iter().position(|(_, v)| *v == options.view).unwrap_or(0);
                let (name, view) = all[(i + 1) % all.len()];
                options.view = view;
                println!("relief view: view {name}");
            }
            ViewerKey::Shading => {
                let all = ui::SHADING;
                let i = all.iter().position(|s| *s == options.shading_override).unwrap_or(0);
                options.shading_override = all[(i + 1) % all.len()];
                println!("relief view: shading {:?}", options.shading_override);
            }
            ViewerKey::Pipeline => self.requests.push(Request::Pipeline(match options.pipeline {
                Pipeline::Forward => Pipeline::Deferred,
                Pipeline::Deferred => Pipeline::Forward,
            })),
            ViewerKey::NextCamera => {
                let n = self.session.source.camera_names().len();
                if n > 0 {
                    let next = self.session.source.camera().map_or(0, |i| (i + 1) % n);
                    self.requests.push(Request::Camera(next));
                }
            }
        }
    }
}

/// The panel's counts for the frame just drawn, as the renderer reports them: triangles as it drew
/// the objects' meshes (a displaced mesh refined), draw calls as its passes recorded them.
fn count(stats: &mut Stats, scene: &Scene, renderer: &Renderer) {
    stats.objects = scene.objects.len();
    stats.lights = scene.lights.len();
    stats.triangles = renderer.last_frame_triangles();
    if let Some(drawn) = renderer.last_frame_stats() {
        stats.draw_calls = drawn.draw_calls as usize;
        let why = drawn.fallback.map(|f| match f {
            DeferredFallback::ViewNeedsForward(v) => format!("the {} view needs the forward pass", ui::view_name(v)),
        });
        stats.ran = Some((drawn.pipeline, why));
    }
}

fn pipeline_name(p: Pipeline) -> &'static str {
    match p {
        Pipeline::Forward => "forward",
        Pipeline::Deferred => "deferred",
    }
}

impl ApplicationHandler for App<'_> {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.running.is_some() {
            return;
        }
        match self.open(event_loop) {
            Ok(r) => {
                r.window.request_redraw();
                self.running = Some(r);
                self.last = Instant::now();
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        // The panel sees every event first.
        let (panel_took, typing) = match &mut self.running {
            Some(r) => (r.gui.on_event(&r.window, &event), r.gui.wants_keyboard()),
            None => (false, false),
        };
        match &event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(r) = &mut self.running {
                    r.target.resize(&r.ctx, size.width, size.height);
                }
            }
            WindowEvent::DroppedFile(path) => self.open_dropped(path.clone()),
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw() {
                    self.fail(event_loop, e);
                } else if self.done {
                    event_loop.exit();
                }
            }
            _ => {}
        }
        match self.input.route(&event, panel_took, typing) {
            Some(Routed::Key(key)) => self.viewer_key(event_loop, key),
            Some(Routed::Drag(drag)) => {
                let height = self.running.as_ref().map_or(1.0, |r| r.target.size().1 as f32);
                self.rig.drag(drag, height);
            }
            Some(Routed::Zoom(steps)) => self.rig.zoom(steps),
            None => {}
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(r) = &self.running {
            r.window.request_redraw();
        }
    }
}
