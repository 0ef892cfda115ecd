//! The winit application: one window, a frame per redraw (script update with the real `dt`, the
//! camera, the renderer, present), input delivered to the script, the screenshot key, hot reload.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use glam::Vec3;
use relief_core::camera::{Camera, Projection};
use relief_core::scene::Scene;
use relief_render::target::COLOR_FORMAT;
use relief_render::{FrameOptions, GpuContext, GpuScene, OffscreenTarget, Renderer, SurfaceTarget};
use relief_script::{InputEvent, InputState};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::ActiveEventLoop;
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use super::camera::{Fly, FlyKeys, Orbit};
use super::keys::{button_name, key_name};
use super::reload::Watch;
use crate::cli::ViewArgs;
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
    start: Instant,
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
    /// `--time-frames`: the frames still to skip and the window's frame times so far (ms).
    timing: Option<(u32, Vec<f64>)>,
    /// Set once the timing is printed: the loop ends after this frame.
    done: bool,
}

impl<'a> App<'a> {
    pub fn new(args: &'a ViewArgs, source: Source, options: FrameOptions, samples: u32) -> Self {
        let watch = match (&source, &args.source.scene) {
            (Source::Script(_), Some(path)) => Some(Watch::new(path)),
            _ => None,
        };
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
            start: now,
            last: now,
            frame: 0,
            cursor: (0.0, 0.0),
            drag: None,
            shift: false,
            screenshot: false,
            screenshots: 0,
            watch,
            script_failed: false,
            timing: args.time_frames.map(|_| (WARM_UP_FRAMES, Vec::new())),
            done: false,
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
        let renderer = Renderer::new(&ctx, target.format(), target.sample_count());
        println!("relief view: {} ({:?}, {:?})", ctx.describe(), target.format(), target.present_mode());
        Ok(Running { window, ctx, target, renderer, gpu: None, shot: None })
    }

    fn title(&self) -> String {
        match &self.args.source.scene {
            Some(p) => format!("relief view — {}", p.display()),
            None => "relief view — demo".into(),
        }
    }

    /// Re-runs a saved script; a broken one is reported and the running one kept.
    fn reload(&mut self) {
        let Some(path) = self.watch.as_ref().map(|w| w.path().to_path_buf()) else { return };
        match crate::render::script::ScriptScene::load(&path, &self.args.source.allow_path, 60.0) {
            Ok(scene) => {
                let source = Source::Script(scene);
                match source.settings(self.args.look.frame_options(), &self.args.look) {
                    Ok(options) if options.pipeline == self.options.pipeline || self.samples == 1 => {
                        self.options = options;
                    }
                    Ok(_) => eprintln!(
                        "relief: the reloaded script's pipeline needs --msaa 1; keeping {:?}",
                        self.options.pipeline
                    ),
                    Err(e) => {
                        eprintln!(
                            "relief: reload of {} failed, the last good version keeps running: {e:#}",
                            path.display()
                        );
                        return;
                    }
                }
                self.source = source;
                self.script_failed = false;
                self.start = Instant::now();
                if let Some(r) = &mut self.running {
                    // The new world's meshes and materials are new: upload them afresh.
                    r.gpu = None;
                    if let Some((_, gpu)) = &mut r.shot {
                        *gpu = None;
                    }
                }
                println!("relief view: reloaded {}", path.display());
            }
            Err(e) => {
                eprintln!("relief: reload of {} failed, the last good version keeps running: {e:#}", path.display())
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
        let dt = (now - self.last).as_secs_f32().min(MAX_DT);
        self.last = now;
        let t = (now - self.start).as_secs_f32();
        if self.watch.as_mut().is_some_and(|w| w.changed(now)) {
            self.reload();
        }
        self.step_source(dt, t)?;
        let index = self.frame;
        self.frame = self.frame.wrapping_add(1);
        let mut scene = self.source.frame(index, t)?.scene.into_owned();
        if self.rig.bounds.is_none() {
            self.rig.bounds = scene_bounds(&scene);
        }
        let keys = if self.rig.fly.is_some() { self.fly_keys() } else { FlyKeys::default() };
        scene.camera = self.rig.resolve(&scene.camera, dt, keys);
        let options = FrameOptions { time: t, ..self.options };
        let Some(r) = &mut self.running else { return Ok(()) };
        let gpu = match &mut r.gpu {
            Some(g) => g,
            None => r.gpu.insert(r.renderer.upload(&r.ctx, &scene)?),
        };
        let started = Instant::now();
        if let Some(frame) = r.target.acquire(&r.ctx)? {
            r.renderer.render(&r.ctx, gpu, &scene, &frame, &options)?;
            r.window.pre_present_notify();
            frame.present(&r.ctx);
            if self.timing.is_some() {
                // Waited for, as the offscreen frames below are, so the two compare like with like.
                r.ctx.wait_idle();
            }
        }
        if let (Some((skip, times)), Some(wanted)) = (&mut self.timing, self.args.time_frames) {
            if *skip > 0 {
                *skip -= 1;
            } else {
                times.push(started.elapsed().as_secs_f64() * 1000.0);
            }
            if times.len() >= wanted as usize && !self.done {
                let window = median(times);
                let offscreen = time_offscreen(r, &scene, &options, wanted)?;
                let (w, h) = r.target.size();
                println!(
                    "relief view: median frame at {w}×{h} over {wanted} frames: {window:.2} ms in the window, \
                     {offscreen:.2} ms offscreen; window / offscreen {:.3}",
                    window / offscreen
                );
                self.done = true;
            }
        }
        if std::mem::take(&mut self.screenshot) {
            self.screenshots += 1;
            let path = self.args.screenshot_dir.join(format!("relief-view-{:04}.png", self.screenshots));
            match screenshot(r, &scene, &options, &path) {
                Ok((w, h)) => println!("wrote {} ({w}×{h})", path.display()),
                Err(e) => eprintln!("relief: screenshot failed: {e:#}"),
            }
        }
        Ok(())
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
                Key::Character(c) if c.eq_ignore_ascii_case("p") => self.screenshot = true,
                Key::Character(c) if c.eq_ignore_ascii_case("f") => {
                    let (bounds, fov) = (self.rig.bounds, self.rig.fov_y);
                    self.rig.fly = None;
                    if let (Some(o), Some((lo, hi))) = (self.rig.grab(), bounds) {
                        o.frame(lo, hi, fov);
                    }
                }
                Key::Character(c) if c.eq_ignore_ascii_case("c") => {
                    self.rig.fly = match self.rig.fly.take() {
                        Some(_) => None,
                        None => self.rig.grab().map(|o| Fly::from_orbit(o)),
                    };
                }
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

/// Frames of `--time-frames` left unmeasured first (pipelines compile, caches fill).
const WARM_UP_FRAMES: u32 = 5;

fn median(times: &[f64]) -> f64 {
    let mut sorted = times.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted.get(sorted.len() / 2).copied().unwrap_or(0.0)
}

/// The median of `n` renders of `scene` into an offscreen target of the window's size and sample
/// count, each waited for, after as many unmeasured ones as the window had.
fn time_offscreen(r: &mut Running, scene: &Scene, options: &FrameOptions, n: u32) -> anyhow::Result<f64> {
    let (w, h) = r.target.size();
    let target = OffscreenTarget::new(&r.ctx, w, h, r.target.sample_count())?;
    let mut renderer = Renderer::new(&r.ctx, COLOR_FORMAT, r.target.sample_count());
    let mut gpu = renderer.upload(&r.ctx, scene)?;
    let mut times = Vec::new();
    for i in 0..n + WARM_UP_FRAMES {
        let started = Instant::now();
        renderer.render(&r.ctx, &mut gpu, scene, &target, options)?;
        r.ctx.wait_idle();
        if i >= WARM_UP_FRAMES {
            times.push(started.elapsed().as_secs_f64() * 1000.0);
        }
    }
    Ok(median(&times))
}

/// Draws `scene` again into an offscreen target of the window's size and writes it as a PNG.
fn screenshot(r: &mut Running, scene: &Scene, options: &FrameOptions, path: &PathBuf) -> anyhow::Result<(u32, u32)> {
    let (w, h) = r.target.size();
    let target = OffscreenTarget::new(&r.ctx, w, h, r.target.sample_count())?;
    let (renderer, gpu) = if r.target.format() == COLOR_FORMAT {
        (&mut r.renderer, &mut r.gpu)
    } else {
        let (renderer, gpu) =
            r.shot.get_or_insert_with(|| (Renderer::new(&r.ctx, COLOR_FORMAT, r.target.sample_count()), None));
        (renderer, gpu)
    };
    let gpu = match gpu {
        Some(g) => g,
        None => gpu.insert(renderer.upload(&r.ctx, scene)?),
    };
    renderer.render(&r.ctx, gpu, scene, &target, options)?;
    let image = target.read_rgba8(&r.ctx)?;
    image.save(path).with_context(|| format!("writing {}", path.display()))?;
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
            WindowEvent::KeyboardInput { event, .. } => {
                self.key(event_loop, &event.logical_key, event.state == ElementState::Pressed, event.repeat);
            }
            WindowEvent::CursorMoved { position, .. } => self.mouse_moved(position.x as f32, position.y as f32),
            WindowEvent::MouseInput { state, button, .. } => {
                let pressed = state == ElementState::Pressed;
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
                if self.rig.fly.is_none()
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
