//! [`Script`]: the main Lua state of a scene script, its frame callbacks, and the threads it
//! started.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use mlua::{Function, Lua, ObjectLike, Value as LuaValue};
use relief_core::world::World;

use crate::convert::to_lua;
use crate::entity::{instance, instance_ids, push_entity};
use crate::error::{Location, ScriptError, from_lua};
use crate::sandbox::Budget;
use crate::state::{ScriptOptions, Shared, sandboxed};

/// A sandboxed state with the whole API installed: math types, the `relief` table and its classes.
/// Spawned threads get theirs from here too, through the API's installer.
fn new_lua(shared: Arc<Shared>, main: bool) -> mlua::Result<(Lua, Arc<Budget>)> {
    let (lua, budget) = sandboxed(shared, main)?;
    crate::pattern::install(&lua, &budget)?;
    crate::math::install(&lua)?;
    crate::output::install(&lua)?;
    let (relief, entity_methods) = crate::api::install(&lua, new_lua)?;
    crate::input::install(&lua, &relief)?;
    crate::class::install(&lua, &relief, &entity_methods)?;
    lua.globals().set("relief", relief)?;
    Ok((lua, budget))
}

/// A running scene script: its main Lua state, the world it builds, and the threads it spawned.
/// Dropping it stops and joins the threads.
pub struct Script {
    lua: Lua,
    budget: Arc<Budget>,
    shared: Arc<Shared>,
    watchdog: Option<std::thread::JoinHandle<()>>,
}

impl std::fmt::Debug for Script {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Script").field("file", &self.shared.chunk_file).finish_non_exhaustive()
    }
}

impl Script {
    /// Reads and runs the script at `path` against `world`. Lua names the chunk by `path` as given,
    /// so errors read `scene.lua:12: …`.
    pub fn load(path: impl AsRef<Path>, world: World, options: ScriptOptions) -> Result<Self, ScriptError> {
        let path = path.as_ref();
        let source =
            std::fs::read(path).map_err(|e| ScriptError::Read { path: path.to_path_buf(), message: e.to_string() })?;
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        Self::from_source(&path.display().to_string(), &source, &dir, world, options)
    }

    /// Runs `source` as if read from a file called `name` in folder `dir` (the folder textures are
    /// read from). `dir` and every allowed path must exist, or the result is [`ScriptError::Read`].
    pub fn from_source(
        name: &str,
        source: &[u8],
        dir: &Path,
        world: World,
        options: ScriptOptions,
    ) -> Result<Self, ScriptError> {
        let canonical = |p: &Path| {
            p.canonicalize().map_err(|e| ScriptError::Read {
                path: p.to_path_buf(),
                message: format!("cannot use it as a folder scripts may read: {e}"),
            })
        };
        let script_dir = canonical(dir)?;
        let mut allowed = vec![script_dir.clone()];
        for p in &options.allowed_paths {
            allowed.push(canonical(p)?);
        }
        let shared = Arc::new(Shared::new(world, script_dir, allowed, options, name.to_string()));
        let limit = shared.options.memory_limit_bytes;
        let file = Location { file: name.to_string(), line: 0 };
        let (lua, budget) = new_lua(shared.clone(), true).map_err(|e| from_lua(&e, &file, limit))?;
        let watchdog = match shared.options.watchdog {
            Some(grace) => Some(crate::watchdog::start(shared.clone(), grace).map_err(|e| ScriptError::Read {
                path: PathBuf::from(name),
                message: format!("cannot start the script's watchdog thread: {e}"),
            })?),
            None => None,
        };
        let script = Self { lua, budget, shared, watchdog };
        // Binary chunks can crash the interpreter, so even the main file must be text.
        let chunk = script.lua.load(source).set_name(format!("@{name}")).set_mode(mlua::chunk::ChunkMode::Text);
        let running = script.budget.start();
        let result = chunk.exec();
        drop(running);
        result.map_err(|e| script.error(&e))?;
        Ok(script)
    }

    fn error(&self, e: &mlua::Error) -> ScriptError {
        let fallback =
            self.budget.last_seen().unwrap_or_else(|| Location { file: self.shared.chunk_file.clone(), line: 0 });
        from_lua(e, &fallback, self.shared.options.memory_limit_bytes)
    }

    /// The world the script builds, shared with the host: take snapshots of it to render.
    pub fn world(&self) -> &World {
        &self.shared.world
    }

    /// Every file the script's loaders have read so far besides the script itself (textures,
    /// models and the buffers, images and material libraries they name, shaders), canonical: a
    /// host reloads the script when one changes.
    pub fn files_read(&self) -> Vec<std::path::PathBuf> {
        self.shared.reads.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Whether the script defines a global `update` or any class instances (so frames differ).
    pub fn is_animated(&self) -> bool {
        matches!(self.lua.globals().get::<LuaValue>("update"), Ok(LuaValue::Function(_)))
            || instance_ids(&self.lua).is_ok_and(|ids| !ids.is_empty())
    }

    /// One frame: the global `update(dt, t)` if there is one, then `update(self, dt)` of every
    /// class instance in hierarchy order (parents first), then `on_property_changed(self, name,
    /// old, new)` for each property change of an instance recorded since the last frame. Each call
    /// gets its own budget. `dt` and `t` are seconds.
    pub fn update(&mut self, dt: f32, t: f32) -> Result<(), ScriptError> {
        let lua = &self.lua;
        if let LuaValue::Function(f) = lua.globals().get::<LuaValue>("update").map_err(|e| self.error(&e))? {
            let _running = self.budget.start();
            f.call::<()>((dt, t)).map_err(|e| self.error(&e))?;
        }
        let world = self.shared.world.clone();
        let mut result = Ok(());
        world.update(|id| {
            if result.is_err() {
                return;
            }
            result = (|| -> mlua::Result<()> {
                if instance(lua, id)?.is_none() {
                    return Ok(());
                }
                let ud = push_entity(lua, id)?;
                if let LuaValue::Function(f) = ud.get::<LuaValue>("update")? {
                    let _running = self.budget.start();
                    f.call::<()>((&ud, dt))?;
                }
                Ok(())
            })();
        });
        result.map_err(|e| self.error(&e))?;
        for change in world.take_changes() {
            let deliver = || -> mlua::Result<()> {
                if instance(lua, change.entity)?.is_none() || !world.exists(change.entity) {
                    return Ok(());
                }
                let ud = push_entity(lua, change.entity)?;
                let LuaValue::Function(f) = ud.get::<LuaValue>("on_property_changed")? else {
                    return Ok(());
                };
                let old = match &change.old {
                    Some(v) => to_lua(lua, v)?,
                    None => LuaValue::Nil,
                };
                let new = to_lua(lua, &change.new)?;
                let _running = self.budget.start();
                f.call::<()>((&ud, change.name.as_str(), old, new))
            };
            deliver().map_err(|e| self.error(&e))?;
        }
        Ok(())
    }

    /// Calls a global function of the script by name (for hosts and tests); `Ok(false)` when the
    /// script defines none.
    pub fn call_global(&mut self, name: &str) -> Result<bool, ScriptError> {
        match self.lua.globals().get::<LuaValue>(name).map_err(|e| self.error(&e))? {
            LuaValue::Function(f) => {
                let f: Function = f;
                let _running = self.budget.start();
                f.call::<()>(()).map_err(|e| self.error(&e))?;
                Ok(true)
            }
            _ => Ok(false),
        }
    }

    /// Sets what `relief.input` reads until the next call; a host sets it once a frame.
    pub fn set_input(&self, state: &crate::input::InputState) {
        crate::input::set_state(&self.lua, state);
    }

    /// Calls the global the event names (`on_key`, …) with its own budget; `Ok(false)` when the
    /// script defines none.
    pub fn input_event(&mut self, event: &crate::input::InputEvent) -> Result<bool, ScriptError> {
        let _running = self.budget.start();
        crate::input::deliver(&self.lua, event, |f, args| f.call::<()>(args)).map_err(|e| self.error(&e))
    }

    /// Waits until every spawned thread has finished or is inside `relief.sleep`, at most
    /// `timeout`; returns whether that happened. Headless rendering calls this before each frame
    /// so work that threads were asked to do (loading, building) shows up in it.
    pub fn settle(&self, timeout: Duration) -> bool {
        let until = Instant::now() + timeout;
        loop {
            if self.shared.busy.load(Ordering::SeqCst) == 0 {
                return true;
            }
            if Instant::now() >= until {
                return false;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    /// Errors of spawned threads collected so far (each is reported once).
    pub fn take_thread_errors(&self) -> Vec<ScriptError> {
        std::mem::take(&mut *self.shared.errors.lock().unwrap_or_else(|e| e.into_inner()))
    }

    /// Takes the errors of spawned threads collected so far and returns the first as `Err`; the
    /// rest are dropped. Use [`Script::take_thread_errors`] to see them all.
    pub fn check_threads(&self) -> Result<(), ScriptError> {
        match self.take_thread_errors().into_iter().next() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Spawned threads not finished yet, those inside `relief.sleep` included.
    pub fn running_threads(&self) -> usize {
        let mut threads = self.shared.threads.lock().unwrap_or_else(|e| e.into_inner());
        threads.retain(|h| !h.is_finished());
        threads.len()
    }
}

impl Drop for Script {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        // Threads may spawn threads until they see the flag, so drain until none is left.
        loop {
            let handles = std::mem::take(&mut *self.shared.threads.lock().unwrap_or_else(|e| e.into_inner()));
            if handles.is_empty() {
                break;
            }
            for h in handles {
                let _ = h.join();
            }
        }
        self.shared.ended.store(true, Ordering::SeqCst);
        if let Some(w) = self.watchdog.take() {
            let _ = w.join();
        }
    }
}
