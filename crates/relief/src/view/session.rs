//! The reload session: what is viewed (the source, its frame options, its name) and its clock, and
//! what keeps it current — the watch on a script and the files it read, `--dev`'s watch on the
//! engine's shaders, files dropped on the window, and the last good source a reload replaced,
//! gone back to when the new one's first frame fails.

use std::path::{Path, PathBuf};
use std::time::Instant;

use relief_core::scene::Scene;
use relief_render::FrameOptions;

use super::input::Input;
use super::reload::Watch;
use crate::cli::{Demo, ViewArgs};
use crate::render::Source;
use crate::render::frames::SceneSource;
use crate::render::script::ScriptScene;

/// The update rate sources are opened at. The viewer steps a script with the real time between
/// frames instead; this is only the nominal rate a source is built for.
const UPDATES_PER_SECOND: f32 = 60.0;

pub struct Session {
    pub source: Source,
    pub options: FrameOptions,
    /// What the window's title and messages call the scene.
    pub name: String,
    /// Seconds of scene time: the real time since the source opened, less the time paused.
    clock: f32,
    /// F8: the clock stops and the script is not updated (input to it is dropped meanwhile).
    pub paused: bool,
    frame: u32,
    watch: Option<Watch>,
    /// `--dev`: the engine's WGSL files, watched.
    engine_shaders: Option<Watch>,
    /// A script whose update failed stops updating (its world keeps being drawn) until it is
    /// reloaded.
    script_failed: bool,
    /// The source a reload replaced, kept until the new one has drawn a frame: a reload whose
    /// first frame fails (a custom shader that does not compile) goes back to it.
    previous: Option<(Source, FrameOptions)>,
}

/// Opens the source `args` name, as `relief render` would.
pub fn open_source(args: &ViewArgs) -> anyhow::Result<Source> {
    crate::render::open_source(&args.source, 0.0, UPDATES_PER_SECOND)
}

impl Session {
    pub fn new(args: &ViewArgs, source: Source, options: FrameOptions) -> Self {
        let watch = args.source.scene.as_ref().and_then(|path| watch_for(&source, path));
        Self {
            source,
            options,
            name: args.source.scene.as_ref().map_or_else(|| "demo".into(), |p| p.display().to_string()),
            clock: 0.0,
            paused: false,
            frame: 0,
            watch,
            engine_shaders: relief_render::shader::source_dir().map(|dir| {
                let files = relief_render::shader::files_in(&dir);
                let mut watch = Watch::new(&files[0]);
                watch.also(files);
                watch
            }),
            script_failed: false,
            previous: None,
        }
    }

    /// Whether the script or a file it read was saved since the last look.
    pub fn script_saved(&mut self, now: Instant) -> bool {
        self.watch.as_mut().is_some_and(|w| w.changed(now))
    }

    /// Whether an engine shader was saved since the last look (`--dev`).
    pub fn engine_shaders_saved(&mut self, now: Instant) -> bool {
        self.engine_shaders.as_mut().is_some_and(|w| w.changed(now))
    }

    /// The watched script run again (`None` when no script is watched), with the options to draw
    /// it with: the panel's choices outlive the script's own, all but its pipeline.
    pub fn reload(&mut self, args: &ViewArgs) -> Option<(PathBuf, anyhow::Result<(Source, FrameOptions)>)> {
        let path = self.watch.as_ref()?.path().to_path_buf();
        let loaded = ScriptScene::load(&path, &args.source.allow_path, UPDATES_PER_SECOND)
            .map(Source::Script)
            .and_then(|source| source.settings(args.look.frame_options(), &args.look).map(|o| (source, o)));
        let loaded = loaded.map(|(source, options)| {
            if let (Some(w), Source::Script(script)) = (&mut self.watch, &source) {
                w.also(script.files_read());
            }
            (source, FrameOptions { pipeline: options.pipeline, ..self.options })
        });
        Some((path, loaded))
    }

    /// A model or a script dropped on the window, with its own options.
    pub fn open_dropped(args: &ViewArgs, path: &Path) -> anyhow::Result<(Source, FrameOptions)> {
        let mut source_args = args.source.clone();
        let is_script = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("lua"));
        source_args.scene = Some(path.to_path_buf());
        source_args.demo = Demo::Cubes;
        source_args.lights = None;
        if !is_script {
            source_args.allow_path.clear();
        }
        crate::render::open_source(&source_args, 0.0, UPDATES_PER_SECOND)
            .and_then(|source| source.settings(args.look.frame_options(), &args.look).map(|o| (source, o)))
    }

    /// Makes `source` the one drawn with `options` (whose pipeline the caller has switched to, or
    /// could not), from scene time 0; the old one is kept until the new one has drawn a frame.
    pub fn replace(&mut self, source: Source, options: FrameOptions) {
        let old = std::mem::replace(&mut self.source, source);
        let old_options = self.options;
        self.options = options;
        self.previous = Some((old, old_options));
        self.script_failed = false;
        self.clock = 0.0;
    }

    /// After [`replace`](Self::replace) with a dropped file at `path`: it is the scene now.
    pub fn opened(&mut self, path: &Path) {
        self.watch = watch_for(&self.source, path);
        self.name = path.display().to_string();
    }

    /// The source drew a frame: the one it replaced is no longer needed.
    pub fn drew(&mut self) {
        self.previous = None;
    }

    /// The source failed to draw: goes back to the one it replaced, if there is one.
    pub fn roll_back(&mut self) -> bool {
        let Some((previous, options)) = self.previous.take() else { return false };
        self.source = previous;
        self.options = options;
        true
    }

    /// The frame's update, `dt` seconds after the last: the clock and the source move on, a
    /// script with the input since the last update. A script whose update fails stops updating
    /// until it is reloaded: the message is returned. Paused, nothing moves and the input is
    /// dropped.
    pub fn update(&mut self, dt: f32, input: &mut Input) -> anyhow::Result<Option<String>> {
        if self.paused {
            input.drop_events();
            return Ok(None);
        }
        self.clock += dt;
        let events = input.take_events();
        let t = self.clock;
        match &mut self.source {
            Source::Script(scene) => {
                if self.script_failed {
                    return Ok(None);
                }
                let script = scene.script_mut();
                script.set_input(&input.state);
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
                    return Ok(Some(format!("{e:#}")));
                }
                Ok(None)
            }
            other => other.advance(self.frame, t).map(|()| None),
        }
    }

    /// The next frame's scene, and the scene time it shows.
    pub fn next_frame(&mut self) -> anyhow::Result<(u32, f32, Scene)> {
        let (index, t) = (self.frame, self.clock);
        self.frame = self.frame.wrapping_add(1);
        Ok((index, t, self.source.frame(index, t)?.scene.into_owned()))
    }
}

/// A watch on a script and the files it read; `None` for other sources.
fn watch_for(source: &Source, path: &Path) -> Option<Watch> {
    let Source::Script(script) = source else { return None };
    let mut watch = Watch::new(path);
    watch.also(script.files_read());
    Some(watch)
}
