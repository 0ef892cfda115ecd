//! The winit application: one window, a frame per redraw (script update with the real `dt`, the
//! camera, the panel's edits, the renderer, the panel, present), input delivered to the panel
//! first and then to the camera and the script, the viewer's keys, screenshots, dropped files and
//! hot reload.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use glam::Vec3;
use relief_core::camera::{Camera, Projection};
use relief_core::material::SurfaceDetail;
use relief_core::scene::Scene;
use relief_render::DeferredFallback;
use relief_render::target::COLOR_FORMAT;
use relief_render::{
    FrameOptions, GpuContext, GpuScene, OffscreenTarget, Pipeline, RenderTarget, Renderer, SurfaceTarget, ViewMode,
};
use relief_script::{InputEvent, InputState};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::ActiveEventLoop;
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use super::camera::{Fly, FlyKeys, Orbit};
use super::gui::{Gui, Painted};
use super::keys::{button_name, key_name};
use super::reload::Watch;
use super::tweaks::Tweaks;
use super::ui::{self, PanelState, Request, Stats};
use crate::cli::{Demo, ViewArgs};
use crate::render::Source;
use crate::render::frames::SceneSource;

/// The longest step a frame's `dt` may be, so a stall (a breakpoint, a slow first frame) does not
/// throw animations a long way forward.
const MAX_DT: f32 = 0.25;
/// Field of view when the scene's camera is orthographic, radians.
const DEFAULT_FOV_Y: f32 = 0.8;

/// Where the camera comes from: the scene's (script, file, demo) until the user grabs it.
#[derive(Debug)]
struct CameraRig {
    user: bool,
    orbit: Option<Orbit>,
    fly: Option<Fly>,
    fov_y: f32,
    bounds: Option<(Vec3, Vec3)>,
}

impl CameraRig {
    /// Takes control from the scene (at the view it has now).
    fn grab(&mut self) -> Option<&mut Orbit> {
        self.user = true;
        self.orbit.as_mut()
    }

    /// Gives the camera back to the scene.
    fn release(&mut self) {
        self.user = false;
        self.fly = None;
    }

    /// Frames the whole scene from where the user's orbit looks.
    fn frame_scene(&mut self) {
        let (bounds, fov) = (self.bounds, self.fov_y);
        self.fly = None;
        if let (Some(o), Some((lo, hi))) = (self.grab(), bounds) {
            o.frame(lo, hi, fov);
        }
    }

    fn radius(&self) -> f32 {
        self.bounds.map_or(10.0, |(lo, hi)| (hi - lo).length() * 0.5)
    }

    fn center(&self) -> Vec3 {
        self.bounds.map_or(Vec3::ZERO, |(lo, hi)| (lo + hi) * 0.5)
    }

    /// The camera to draw with this frame.
    fn resolve(&mut self, scene: &Camera, dt: f32, keys: FlyKeys) -> Camera {
        if !self.user || self.orbit.is_none() {
            self.fov_y = match scene.projection {
                Projection::Perspective { fov_y, .. } => fov_y,
                _ => DEFAULT_FOV_Y,
            };
            self.orbit = Some(Orbit::from_camera(scene));
            return *scene;
        }
        let (radius, center) = (self.radius(), self.center());
        if let Some(fly) = &mut self.fly {
            fly.step(dt, keys);
            return fly.camera(self.fov_y, center, radius);
        }
        self.orbit.map_or(*scene, |o| o.camera(self.fov_y, radius))
    }
}

/// The world-space box around every object's mesh.
fn scene_bounds(scene: &Scene) -> Option<(Vec3, Vec3)> {
    let mut bounds: Option<(Vec3, Vec3)> = None;
    for object in &scene.objects {
        let Some(mesh) = scene.meshes.get(object.mesh) else { continue };
        for p in &mesh.positions {
            let w = object.world_from_local.transform_point3(*p);
            bounds = Some(bounds.map_or((w, w), |(lo, hi)| (lo.min(w), hi.max(w))));
        }
    }
    bounds
}

/// What exists once the window does.
struct Running {
    window: Arc<Window>,
    ctx: GpuContext,
    target: SurfaceTarget,
    renderer: Renderer,
    gpu: Option<GpuScene>,
    /// For screenshots when the surface's format is not the PNG path's.
    shot: Option<(Renderer, Option<GpuScene>)>,
    gui: Gui,
    /// `--dev`: a renderer built from the saved engine shaders, used once it has drawn a frame.
    rebuilt: Option<Renderer>,
}

pub struct App<'a> {
    args: &'a ViewArgs,
    source: Source,
    options: FrameOptions,
    samples: u32,
    running: Option<Running>,
    /// The error that ended the loop, returned by `finish`.
    fatal: Option<anyhow::Error>,
    input: InputState,
    events: Vec<InputEvent>,
    rig: CameraRig,
    /// Seconds of scene time: the real time since the source opened, less the time paused.
    clock: f32,
    /// F8: the clock stops and the script is not updated (input to it is dropped meanwhile).
    paused: bool,
    last: Instant,
    frame: u32,
    cursor: (f32, f32),
    drag: Option<MouseButton>,
    shift: bool,
    screenshot: bool,
    screenshots: u32,
    watch: Option<Watch>,
    /// A script whose update failed stops updating (its world keeps being drawn) until it is
    /// reloaded.
    script_failed: bool,
    /// `--time-frames`: the window's and the offscreen frame times so far.
    timing: Option<Timing>,
    /// Set once the timing is printed: the loop ends after this frame.
    done: bool,
    /// What the window's title and messages call the scene.
    scene_name: String,
    panel: PanelState,
    tweaks: Tweaks,
    requests: Vec<Request>,
    stats: Stats,
    /// The last error of a reload, a script, or a dropped file, shown in the window until the
    /// next good reload.
    error: Option<String>,
    /// The source a reload replaced, kept until the new one has drawn a frame: a reload whose
    /// first frame fails (a custom shader that does not compile) goes back to it.
    previous: Option<(Source, FrameOptions)>,
    /// `--dev`: the engine's WGSL files, watched.
    engine_shaders: Option<Watch>,
}

impl<'a> App<'a> {
    pub fn new(args: &'a ViewArgs, source: Source, options: FrameOptions, samples: u32) -> Self {
        let watch = args.source.scene.as_ref().and_then(|path| watch_for(&source, path));
        let now = Instant::now();
        Self {
            args,
            source,
            options,
            samples,
            running: None,
            fatal: None,
            input: InputState::default(),
            events: Vec::new(),
            rig: CameraRig { user: false, orbit: None, fly: None, fov_y: DEFAULT_FOV_Y, bounds: None },
            clock: 0.0,
            paused: false,
            last: now,
            frame: 0,
            cursor: (0.0, 0.0),
            drag: None,
            shift: false,
            screenshot: false,
            screenshots: 0,
            watch,
            script_failed: false,
            timing: args.time_frames.map(|_| Timing { skip: WARM_UP_FRAMES, ..Timing::default() }),
            done: false,
            scene_name: args.source.scene.as_ref().map_or_else(|| "demo".into(), |p| p.display().to_string()),
            // Timing compares the renderer's frame in the window with the same frame offscreen,
            // which has no panel.
            panel: PanelState::new(!args.no_panel && args.time_frames.is_none()),
            tweaks: Tweaks::default(),
            requests: Vec::new(),
            stats: Stats::default(),
            error: None,
            previous: None,
            engine_shaders: relief_render::shader::source_dir().map(|dir| {
                let files = relief_render::shader::files_in(&dir);
                let mut watch = Watch::new(&files[0]);
                watch.also(files);
                watch
            }),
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
        let (w, h) = (self.args.gpu.width, self.args.gpu.height);
        let attributes =
            Window::default_attributes().with_title(self.title()).with_inner_size(winit::dpi::PhysicalSize::new(w, h));
        let window = Arc::new(event_loop.create_window(attributes).context("creating the window")?);
        let (ctx, target) =
            super::window::open(event_loop, &window, self.args.gpu.backend.into(), self.samples, !self.args.no_vsync)?;
        if !target.format().is_srgb() {
            eprintln!("relief: warning: the window offers no sRGB format ({:?}); colours look darker", target.format());
        }
        let renderer = window_renderer(&ctx, target.format(), target.sample_count());
        println!("relief view: {} ({:?}, {:?})", ctx.describe(), target.format(), target.present_mode());
        let gui = Gui::new(&window, &ctx, target.format());
        self.stats.adapter = ctx.describe();
        Ok(Running { window, ctx, target, renderer, gpu: None, shot: None, gui, rebuilt: None })
    }

    fn title(&self) -> String {
        format!("relief view — {}", self.scene_name)
    }

    /// Makes `source` the one drawn, keeping the user's camera and edits; the old one is kept
    /// until the new one has drawn a frame.
    fn replace_source(&mut self, source: Source, options: FrameOptions) {
        let old = std::mem::replace(&mut self.source, source);
        let old_options = self.options;
        if options.pipeline != self.options.pipeline {
            self.set_pipeline(options.pipeline);
        }
        self.options = FrameOptions { pipeline: self.options.pipeline, ..options };
        self.previous = Some((old, old_options));
        self.script_failed = false;
        self.clock = 0.0;
        if let Some(r) = &mut self.running {
            // The new world's meshes and materials are new: upload them afresh.
            r.gpu = None;
            if let Some((_, gpu)) = &mut r.shot {
                *gpu = None;
            }
        }
    }

    /// Draws with `pipeline` from the next frame, rebuilding the renderer when the sample count
    /// changes (deferred draws without MSAA; forward gets `--msaa` back).
    fn set_pipeline(&mut self, pipeline: Pipeline) {
        let samples = match pipeline {
            Pipeline::Deferred => 1,
            Pipeline::Forward => self.args.gpu.samples(Pipeline::Forward),
        };
        if let Some(r) = &mut self.running
            && samples != r.target.sample_count()
        {
            if let Err(e) = r.target.set_sample_count(&r.ctx, samples) {
                self.error = Some(format!("cannot switch to {pipeline:?}: {e}"));
                return;
            }
            r.renderer = window_renderer(&r.ctx, r.target.format(), samples);
            r.gpu = None;
            r.shot = None;
        }
        self.samples = samples;
        self.options.pipeline = pipeline;
        println!("relief view: pipeline {}", pipeline_name(pipeline));
    }

    /// Opens a file dropped on the window (a model or a script) in place of the scene.
    fn open_dropped(&mut self, path: PathBuf) {
        let mut args = self.args.source.clone();
        let is_script = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("lua"));
        args.scene = Some(path.clone());
        args.demo = Demo::Cubes;
        args.lights = None;
        if !is_script {
            args.allow_path.clear();
        }
        let opened = crate::render::open_source(&args, 0.0, 60.0)
            .and_then(|source| source.settings(self.args.look.frame_options(), &self.args.look).map(|o| (source, o)));
        match opened {
            Ok((source, options)) => {
                // Kept as the last good source too: a dropped file whose first frame fails goes
                // back to the scene it replaced instead of ending the viewer.
                self.replace_source(source, options);
                // A different scene: its own camera and bounds, not the last one's.
                self.rig.release();
                self.rig.bounds = None;
                self.watch = watch_for(&self.source, &path);
                self.scene_name = path.display().to_string();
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
        let Some(path) = self.watch.as_ref().map(|w| w.path().to_path_buf()) else { return };
        let loaded = crate::render::script::ScriptScene::load(&path, &self.args.source.allow_path, 60.0)
            .map(Source::Script)
            .and_then(|source| source.settings(self.args.look.frame_options(), &self.args.look).map(|o| (source, o)));
        match loaded {
            Ok((source, options)) => {
                // The panel's choices outlive the script's own.
                let kept = FrameOptions { pipeline: options.pipeline, ..self.options };
                if let (Some(w), Source::Script(script)) = (&mut self.watch, &source) {
                    w.also(script.files_read());
                }
                self.replace_source(source, kept);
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

    fn fly_keys(&self) -> FlyKeys {
        let k = |name: &str| self.input.key_down(name);
        FlyKeys { forward: k("w"), back: k("s"), left: k("a"), right: k("d"), up: k("e"), down: k("q") }
    }

    /// One displayed frame.
    fn redraw(&mut self) -> anyhow::Result<()> {
        let now = Instant::now();
        let real_dt = (now - self.last).as_secs_f32();
        let dt = real_dt.min(MAX_DT);
        self.last = now;
        self.panel.frame_time(real_dt * 1000.0);
        if self.watch.as_mut().is_some_and(|w| w.changed(now)) {
            self.reload();
        }
        if self.engine_shaders.as_mut().is_some_and(|w| w.changed(now))
            && let Some(r) = &mut self.running
        {
            println!("relief view: engine shaders changed; rebuilding the pipelines");
            r.rebuilt = Some(window_renderer(&r.ctx, r.target.format(), r.target.sample_count()));
        }
        if self.paused {
            self.events.clear();
        } else {
            self.clock += dt;
            self.step_source(dt, self.clock)?;
        }
        let t = self.clock;
        let index = self.frame;
        self.frame = self.frame.wrapping_add(1);
        let mut scene = self.source.frame(index, t)?.scene.into_owned();
        if self.rig.bounds.is_none() {
            self.rig.bounds = scene_bounds(&scene);
        }
        let keys = if self.rig.fly.is_some() { self.fly_keys() } else { FlyKeys::default() };
        scene.camera = self.rig.resolve(&scene.camera, dt, keys);
        let slots = self.tweaks.apply(&mut scene);
        let options = FrameOptions { time: t, ..self.options };
        // A script's camera list walks its whole hierarchy: only while the panel shows it.
        let (cameras, active_camera) =
            if self.panel.shown { (self.source.camera_names(), self.source.camera()) } else { (Vec::new(), None) };
        let Some(r) = &mut self.running else { return Ok(()) };
        let started = Instant::now();
        let mut drawn = None;
        if let Some(mut rebuilt) = r.rebuilt.take() {
            let mut gpu = None;
            match draw(&r.ctx, &r.target, &mut rebuilt, &mut gpu, &scene, &options) {
                Ok(frame) => {
                    r.renderer = rebuilt;
                    r.gpu = gpu;
                    r.shot = None;
                    self.error = None;
                    println!("relief view: engine shaders rebuilt");
                    drawn = Some(Ok(frame));
                }
                Err(e) => {
                    let message = format!("the engine's shaders: {e:#}");
                    eprintln!("relief: error (the last good version keeps running): {message}");
                    self.error = Some(message);
                }
            }
        }
        let drawn = drawn.unwrap_or_else(|| draw(&r.ctx, &r.target, &mut r.renderer, &mut r.gpu, &scene, &options));
        let frame = match drawn {
            Ok(frame) => {
                // The reloaded source drew: the one it replaced is no longer needed.
                self.previous = None;
                frame
            }
            Err(e) => match self.previous.take() {
                Some((previous, previous_options)) => {
                    let message = format!("{}: {e:#}", self.scene_name);
                    eprintln!("relief: error (the last good version keeps running): {message}");
                    self.error = Some(message);
                    self.source = previous;
                    self.options = previous_options;
                    r.gpu = None;
                    return Ok(());
                }
                None => return Err(e),
            },
        };
        self.stats.size = r.target.size();
        self.stats.samples = r.target.sample_count();
        count(&mut self.stats, &scene, &r.renderer);
        // With nothing to show, egui is not run at all (its input is dropped), so the window's
        // frame is the renderer's and the presentation's alone.
        let quiet = !self.panel.shown && !self.panel.help && self.error.is_none();
        let painted = if quiet {
            r.gui.skip(&r.window)
        } else {
            r.gui.run(&r.window, &r.ctx, |ctx| {
                let controls =
                    ui::Controls { options: &mut self.options, tweaks: &mut self.tweaks, requests: &mut self.requests };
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
                // Waited for, as the offscreen frames below are, so the two compare like with like.
                r.ctx.wait_idle();
            }
        }
        if let (Some(timing), Some(wanted)) = (&mut self.timing, self.args.time_frames) {
            let wanted = wanted as usize;
            if timing.skip > 0 {
                timing.skip -= 1;
            } else if timing.window.len() < wanted {
                timing.window.push(started.elapsed().as_secs_f64() * 1000.0);
                if timing.window.len().is_multiple_of(TIMING_BLOCK) || timing.window.len() == wanted {
                    timing.offscreen_block(r, &scene, &options)?;
                    // The X server may still be taking the last picture in while the offscreen
                    // block ran; the window frame after it is left out.
                    timing.skip = 1;
                }
            }
            if timing.window.len() >= wanted && !self.done {
                let (window, offscreen) = (median(&timing.window), median(&timing.offscreen));
                let (w, h) = r.target.size();
                println!(
                    "relief view: median frame at {w}×{h} over {wanted} frames, window and offscreen in \
                     alternating blocks of {TIMING_BLOCK}: {window:.2} ms in the window, {offscreen:.2} ms \
                     offscreen; window / offscreen {:.3}",
                    window / offscreen
                );
                self.done = true;
            }
        }
        let last_frame = self.args.screenshot_frame == Some(index);
        if std::mem::take(&mut self.screenshot) || last_frame {
            self.screenshots += 1;
            let path = self.args.screenshot_dir.join(format!("relief-view-{:04}.png", self.screenshots));
            let panel = self.panel.shown.then_some(&painted);
            match screenshot(r, &scene, &options, &path, self.args.screenshot_size, panel) {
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
                if let Err(e) = self.source.use_camera(i) {
                    self.error = Some(format!("cannot use camera {i}: {e:#}"));
                }
            }
            Request::ReleaseCamera => self.rig.release(),
            Request::FrameScene => self.rig.frame_scene(),
        }
    }

    /// Input events, then the source's update for this frame.
    fn step_source(&mut self, dt: f32, t: f32) -> anyhow::Result<()> {
        let events = std::mem::take(&mut self.events);
        match &mut self.source {
            Source::Script(scene) => {
                if self.script_failed {
                    return Ok(());
                }
                let script = scene.script_mut();
                script.set_input(&self.input);
                let mut result = Ok(());
                for e in &events {
                    if let Err(err) = script.input_event(e) {
                        result = Err(anyhow::Error::from(err));
                        break;
                    }
                }
                if let Err(e) = result.and_then(|()| scene.step(dt, t)) {
                    eprintln!("relief: error: {e:#}");
                    eprintln!("relief: the script stops updating until it is saved again");
                    self.error = Some(format!("{e:#}"));
                    self.script_failed = true;
                }
                Ok(())
            }
            other => other.advance(self.frame, t),
        }
    }

    fn key(&mut self, event_loop: &ActiveEventLoop, key: &Key, pressed: bool, repeat: bool) {
        if pressed && !repeat {
            match key {
                Key::Named(NamedKey::Escape) => event_loop.exit(),
                Key::Named(NamedKey::Tab) => self.panel.shown = !self.panel.shown,
                Key::Named(NamedKey::F1) => self.viewer_key("h"),
                Key::Named(NamedKey::F2) => self.viewer_key("f2"),
                Key::Named(NamedKey::F3) => self.viewer_key("f3"),
                Key::Named(NamedKey::F4) => self.viewer_key("f4"),
                Key::Named(NamedKey::F5) => self.viewer_key("f5"),
                Key::Named(NamedKey::F6) => self.viewer_key("f6"),
                Key::Named(NamedKey::F7) => self.viewer_key("f7"),
                Key::Named(NamedKey::F8) => {
                    self.paused = !self.paused;
                    println!("relief view: {}", if self.paused { "paused" } else { "running" });
                }
                Key::Character(c) => self.viewer_key(&c.to_lowercase()),
                _ => {}
            }
        }
        if repeat {
            return;
        }
        if let Some(name) = key_name(key) {
            let event = InputEvent::Key { key: name, pressed };
            self.input.apply(&event);
            self.events.push(event);
        }
    }

    /// The viewer's own keys (see [`ui::KEYS`]), by their script name; they reach the script too.
    /// The few letters are camera keys and P; what changes the picture is on F1–F7, which games
    /// rarely use.
    fn viewer_key(&mut self, key: &str) {
        match key {
            "p" => self.screenshot = true,
            "f" => self.rig.frame_scene(),
            "c" => {
                self.rig.fly = match self.rig.fly.take() {
                    Some(_) => None,
                    None => self.rig.grab().map(|o| Fly::from_orbit(o)),
                };
            }
            "r" => self.rig.release(),
            "h" => self.panel.help = !self.panel.help,
            "f2" => {
                self.tweaks.normal_maps = !self.tweaks.normal_maps;
                println!("relief view: normal maps {}", if self.tweaks.normal_maps { "on" } else { "off" });
            }
            "f3" => {
                let all = SurfaceDetail::ALL;
                let next = match self.tweaks.surface_detail {
                    None => Some(all[0].1),
                    Some(d) => all.iter().position(|(_, m)| *m == d).and_then(|i| all.get(i + 1)).map(|(_, m)| *m),
                };
                self.tweaks.surface_detail = next;
                println!("relief view: height maps: {}", next.map_or("each material's own", SurfaceDetail::name));
            }
            "f4" => {
                let all = ViewMode::ALL;
                let i = all.iter().position(|(_, v)| *v == self.options.view).unwrap_or(0);
                let (name, view) = all[(i + 1) % all.len()];
                self.options.view = view;
                println!("relief view: view {name}");
            }
            "f5" => {
                let all = ui::SHADING;
                let i = all.iter().position(|s| *s == self.options.shading_override).unwrap_or(0);
                self.options.shading_override = all[(i + 1) % all.len()];
                println!("relief view: shading {:?}", self.options.shading_override);
            }
            "f6" => self.requests.push(Request::Pipeline(match self.options.pipeline {
                Pipeline::Forward => Pipeline::Deferred,
                Pipeline::Deferred => Pipeline::Forward,
            })),
            "f7" => {
                let n = self.source.camera_names().len();
                if n > 0 {
                    let next = self.source.camera().map_or(0, |i| (i + 1) % n);
                    self.requests.push(Request::Camera(next));
                }
            }
            _ => {}
        }
    }

    fn mouse_moved(&mut self, x: f32, y: f32) {
        let (dx, dy) = (x - self.cursor.0, y - self.cursor.1);
        self.cursor = (x, y);
        let event = InputEvent::MouseMove { x, y };
        self.input.apply(&event);
        self.events.push(event);
        let height = self.running.as_ref().map_or(1.0, |r| r.target.size().1 as f32);
        let pan = matches!(self.drag, Some(MouseButton::Right) | Some(MouseButton::Middle))
            || (self.drag == Some(MouseButton::Left) && self.shift);
        let fov = self.rig.fov_y;
        match self.drag {
            None => {}
            Some(_) if self.rig.fly.is_some() => {
                self.rig.user = true;
                if let Some(f) = &mut self.rig.fly {
                    f.look(dx, dy);
                }
            }
            Some(_) if pan => {
                if let Some(o) = self.rig.grab() {
                    o.pan(dx, dy, height, fov);
                }
            }
            Some(MouseButton::Left) => {
                if let Some(o) = self.rig.grab() {
                    o.rotate(dx, dy);
                }
            }
            Some(_) => {}
        }
    }
}

/// A watch on a script and the files it read; `None` for other sources.
fn watch_for(source: &Source, path: &std::path::Path) -> Option<Watch> {
    let Source::Script(script) = source else { return None };
    let mut watch = Watch::new(path);
    watch.also(script.files_read());
    Some(watch)
}

/// Frames of `--time-frames` left unmeasured first (pipelines compile, caches fill).
const WARM_UP_FRAMES: u32 = 5;

fn median(times: &[f64]) -> f64 {
    let mut sorted = times.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted.get(sorted.len() / 2).copied().unwrap_or(0.0)
}

/// Window frames timed between two offscreen blocks: the two are measured turn by turn, so a change
/// in the load of a shared machine falls on both rather than on whichever ran at the time.
const TIMING_BLOCK: usize = 5;

/// `--time-frames`: the window's frame times and those of the same frames rendered offscreen at
/// the window's size and sample count by a renderer of their own, each frame waited for.
#[derive(Default)]
struct Timing {
    /// Window frames still to leave out.
    skip: u32,
    window: Vec<f64>,
    offscreen: Vec<f64>,
    bench: Option<(OffscreenTarget, Renderer, GpuScene)>,
}

impl Timing {
    /// Renders `scene` offscreen until there are as many offscreen times as window times: one
    /// unmeasured frame first (as many as the window had, the first time).
    fn offscreen_block(&mut self, r: &Running, scene: &Scene, options: &FrameOptions) -> anyhow::Result<()> {
        let mut unmeasured = 1;
        if self.bench.is_none() {
            let (w, h) = r.target.size();
            let target = OffscreenTarget::new(&r.ctx, w, h, r.target.sample_count())?;
            let renderer = Renderer::new(&r.ctx, COLOR_FORMAT, r.target.sample_count());
            let gpu = renderer.upload(&r.ctx, scene)?;
            self.bench = Some((target, renderer, gpu));
            unmeasured = WARM_UP_FRAMES;
        }
        let Some((target, renderer, gpu)) = &mut self.bench else { return Ok(()) };
        for i in 0..unmeasured + (self.window.len() - self.offscreen.len()) as u32 {
            let started = Instant::now();
            renderer.render(&r.ctx, gpu, scene, target, options)?;
            r.ctx.wait_idle();
            if i >= unmeasured {
                self.offscreen.push(started.elapsed().as_secs_f64() * 1000.0);
            }
        }
        Ok(())
    }
}

/// Acquires the window's next texture and renders `scene` into it (uploading the scene first
/// when it is new); `None` when the surface has no texture this frame.
fn draw<'t>(
    ctx: &GpuContext,
    target: &'t SurfaceTarget,
    renderer: &mut Renderer,
    gpu: &mut Option<GpuScene>,
    scene: &Scene,
    options: &FrameOptions,
) -> anyhow::Result<Option<relief_render::SurfaceFrame<'t>>> {
    let Some(frame) = target.acquire(ctx)? else { return Ok(None) };
    renderer.render_uploading(ctx, gpu, scene, &frame, options)?;
    Ok(Some(frame))
}

/// The panel's counts for the frame just drawn, as the renderer reports them.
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

/// Draws `scene` again offscreen and writes it as a PNG: at `size`, or at the window's size with
/// the panel painted over it as the window shows it.
fn screenshot(
    r: &mut Running,
    scene: &Scene,
    options: &FrameOptions,
    path: &PathBuf,
    size: Option<(u32, u32)>,
    panel: Option<&Painted>,
) -> anyhow::Result<(u32, u32)> {
    let (w, h) = size.unwrap_or_else(|| r.target.size());
    let target = OffscreenTarget::new(&r.ctx, w, h, r.target.sample_count())?;
    let (renderer, gpu) = if r.target.format() == COLOR_FORMAT {
        (&mut r.renderer, &mut r.gpu)
    } else {
        let (renderer, gpu) =
            r.shot.get_or_insert_with(|| (Renderer::new(&r.ctx, COLOR_FORMAT, r.target.sample_count()), None));
        (renderer, gpu)
    };
    renderer.render_uploading(&r.ctx, gpu, scene, &target, options)?;
    if let (Some(painted), None) = (panel, size) {
        r.gui.paint(&r.ctx, COLOR_FORMAT, target.output_view(), (w, h), painted)?;
    }
    target.save_png(&r.ctx, path)?;
    Ok((w, h))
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
        // The panel sees every event first; what it uses (a click on it, typing in a field) goes
        // no further, except releases, which must always end a drag and a held key.
        let (panel_took, typing) = match &mut self.running {
            Some(r) => (r.gui.on_event(&r.window, &event), r.gui.wants_keyboard()),
            None => (false, false),
        };
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(r) = &mut self.running {
                    r.target.resize(&r.ctx, size.width, size.height);
                }
                if size.width > 0 && size.height > 0 {
                    self.events.push(InputEvent::Resize { width: size.width, height: size.height });
                }
            }
            WindowEvent::Focused(false) => self.input.release_all(),
            WindowEvent::ModifiersChanged(m) => self.shift = m.state().shift_key(),
            WindowEvent::KeyboardInput { event, is_synthetic, .. } => {
                let pressed = event.state == ElementState::Pressed;
                if is_synthetic {
                    // winit makes these up for keys held when the window gains or loses focus:
                    // the held state is true, but no key was pressed now, so nothing toggles and
                    // no `on_key` fires.
                    if let Some(name) = key_name(&event.logical_key) {
                        self.input.apply(&InputEvent::Key { key: name, pressed });
                    }
                    return;
                }
                // egui takes Tab and the function keys for its focus moves; they stay the
                // viewer's unless a text field is being typed in.
                let ours = matches!(
                    event.logical_key,
                    Key::Named(
                        NamedKey::Tab
                            | NamedKey::F1
                            | NamedKey::F2
                            | NamedKey::F3
                            | NamedKey::F4
                            | NamedKey::F5
                            | NamedKey::F6
                            | NamedKey::F7
                            | NamedKey::F8
                    )
                );
                if !(pressed && (typing || (panel_took && !ours))) {
                    self.key(event_loop, &event.logical_key, pressed, event.repeat);
                }
            }
            WindowEvent::DroppedFile(path) => self.open_dropped(path),
            WindowEvent::CursorMoved { position, .. } => self.mouse_moved(position.x as f32, position.y as f32),
            WindowEvent::MouseInput { state, button, .. } => {
                let pressed = state == ElementState::Pressed;
                if pressed && panel_took {
                    return;
                }
                if pressed {
                    self.drag.get_or_insert(button);
                } else if self.drag == Some(button) {
                    self.drag = None;
                }
                let event = InputEvent::MouseButton { button: button_name(button).into(), pressed };
                self.input.apply(&event);
                self.events.push(event);
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                if !panel_took
                    && self.rig.fly.is_none()
                    && let Some(o) = self.rig.grab()
                {
                    o.zoom(steps);
                }
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw() {
                    self.fail(event_loop, e);
                } else if self.done {
                    event_loop.exit();
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(r) = &self.running {
            r.window.request_redraw();
        }
    }
}

/// The window's renderer: a displacement refined for the camera is refined again in the
/// background as the camera moves, so moving does not stall frames (screenshots made apart from
/// the window keep refining in the frame, so they show exactly their view).
fn window_renderer(ctx: &relief_render::GpuContext, format: wgpu::TextureFormat, samples: u32) -> Renderer {
    let mut renderer = Renderer::new(ctx, format, samples);
    renderer.set_background_refinement(true);
    renderer
}
