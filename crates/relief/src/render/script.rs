//! A Lua scene script as a frame source: before frame i, `update(1/fps, time + i/fps)`, then the
//! world's snapshot.

use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use relief_core::world::World;
use relief_render::{FrameOptions, Pipeline};
use relief_script::{Script, ScriptOptions};

use super::frames::{Frame, SceneSource};

/// How long to let spawned script threads finish what they were doing before a frame is drawn.
const SETTLE: Duration = Duration::from_secs(10);

#[derive(Debug)]
pub struct ScriptScene {
    /// As given, for the report.
    path: String,
    world: World,
    script: Script,
    /// Seconds between updates.
    dt: f32,
}

/// Which of the frame options the command line set; a script may choose the others.
#[derive(Clone, Copy, Debug)]
pub struct Given {
    pub pipeline: bool,
    pub culling: bool,
}

impl ScriptScene {
    /// Runs the script's main chunk. It runs before the GPU opens, so a broken script fails fast
    /// and without a GPU.
    pub fn load(path: &Path, allow: &[PathBuf], fps: f32) -> anyhow::Result<Self> {
        let world = World::new();
        // The watchdog ends the program if one call of the script cannot be interrupted (see
        // docs/lua-api.md, "Sandbox and budgets").
        let options = ScriptOptions {
            allowed_paths: allow.to_vec(),
            watchdog: Some(Duration::from_secs(1)),
            ..ScriptOptions::default()
        };
        let script = Script::load(path, world.clone(), options)?;
        Ok(Self { path: path.display().to_string(), world, script, dt: 1.0 / fps })
    }

    /// A script chooses its pipeline per scene through properties of the root entity
    /// (`relief.root.pipeline = "deferred"`, `relief.root.culling = false`); flags given on the
    /// command line win.
    pub fn settings(&self, mut options: FrameOptions, given: Given) -> anyhow::Result<FrameOptions> {
        let world = &self.world;
        let root = world.root();
        if !given.pipeline
            && let Ok(name) = world.get_as::<Arc<str>>(root, "pipeline")
        {
            options.pipeline = Pipeline::parse(&name).with_context(|| {
                format!(
                    "{}: relief.root.pipeline = \"{name}\" is not a pipeline; use \"forward\" or \"deferred\"",
                    self.path
                )
            })?;
        }
        if !given.culling
            && let Ok(on) = world.get_as::<bool>(root, "culling")
        {
            options.culling = on;
        }
        Ok(options)
    }
}

impl ScriptScene {
    /// One displayed frame of a real-time host: `update(dt, t)` with the time that really passed.
    /// Spawned threads are not waited for, so a frame never stalls on them.
    pub fn step(&mut self, dt: f32, t: f32) -> anyhow::Result<()> {
        self.script.update(dt, t)?;
        self.script.check_threads()?;
        Ok(())
    }

    /// The script's world, for a host that chooses among its cameras.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The files the script read (textures, models, shaders), for a host that reloads on a save.
    pub fn files_read(&self) -> Vec<PathBuf> {
        self.script.files_read()
    }

    /// The running script, for a host that feeds it input.
    pub fn script_mut(&mut self) -> &mut Script {
        &mut self.script
    }
}

impl SceneSource for ScriptScene {
    fn advance(&mut self, _index: u32, t: f32) -> anyhow::Result<()> {
        self.script.update(self.dt, t)?;
        self.script.settle(SETTLE);
        self.script.check_threads()?;
        Ok(())
    }

    fn frame(&mut self, index: u32, t: f32) -> anyhow::Result<Frame<'_>> {
        let note = format!("{} frame {index} at t = {t:.3} s", self.path);
        Ok(Frame { scene: Cow::Owned(self.world.snapshot()), note })
    }
}
