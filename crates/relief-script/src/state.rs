//! What every Lua state of one script shares ([`Shared`]: the world, the readable folders, the
//! threads and their errors) and how a state finds it again from inside a callback.
//!
//! This module sits below everything that installs or runs Lua code: it knows the sandbox, never
//! the `relief` API, so the API modules and [`crate::Script`] can both depend on it without a
//! circle.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use std::sync::{Arc, Mutex, Weak};
use std::thread::JoinHandle;
use std::time::Duration;

use mlua::Lua;
use relief_core::property::{MaterialId, TextureId};
use relief_core::world::World;

use crate::error::ScriptError;
use crate::outside::Outside;
use crate::printed::Printed;
use crate::sandbox::{Budget, new_state};

/// Limits and permissions of a script.
#[derive(Clone, Debug)]
pub struct ScriptOptions {
    /// Folders besides the script's own that `relief.texture.load` may read (`--allow-path`).
    pub allowed_paths: Vec<PathBuf>,
    /// Lua VM instructions one callback (the main chunk, one `update`, one event) may run.
    pub instructions_per_callback: u64,
    /// Wall time one callback may take.
    pub time_per_callback: Duration,
    /// Memory of each Lua state (the main one and each spawned thread's), in bytes. What the
    /// script makes the engine hold outside Lua (property values, entities, meshes, textures,
    /// spawn arguments) counts against it too: see `outside`.
    pub memory_limit_bytes: usize,
    /// When set, a watchdog thread ends the process (exit status
    /// [`WATCHDOG_EXIT_CODE`](crate::WATCHDOG_EXIT_CODE), a message on standard error naming the
    /// script and its last line) if a callback runs this long past its time budget inside one call
    /// that cannot be interrupted. Off by default, so a host's process is never ended unasked; the
    /// `relief` program turns it on.
    pub watchdog: Option<Duration>,
}

impl Default for ScriptOptions {
    fn default() -> Self {
        Self {
            allowed_paths: Vec::new(),
            instructions_per_callback: 50_000_000,
            time_per_callback: Duration::from_secs(2),
            memory_limit_bytes: 256 * 1024 * 1024,
            watchdog: None,
        }
    }
}

/// What every Lua state of one script shares.
#[derive(Debug)]
pub(crate) struct Shared {
    pub world: World,
    pub script_dir: PathBuf,
    /// Canonical folders readable by the engine's loaders (the script's folder first).
    pub allowed: Vec<PathBuf>,
    pub options: ScriptOptions,
    /// The script's file as Lua names it in messages.
    pub chunk_file: String,
    pub stop: Arc<AtomicBool>,
    pub threads: Mutex<Vec<JoinHandle<()>>>,
    /// Spawned threads alive and not in `relief.sleep`.
    pub busy: AtomicUsize,
    pub errors: Mutex<Vec<ScriptError>>,
    pub builtin_textures: Mutex<HashMap<&'static str, TextureId>>,
    pub default_material: Mutex<Option<MaterialId>>,
    /// What the script's `print` has written so far (see `output`).
    pub printed: Mutex<Printed>,
    /// The budgets of the script's Lua states, for the watchdog.
    pub budgets: Mutex<Vec<Weak<Budget>>>,
    /// Set once the script and all its threads are gone, so the watchdog ends.
    pub ended: AtomicBool,
    /// Bytes held outside Lua on the script's behalf (see `outside`).
    pub outside: Mutex<Outside>,
    /// Every file the script's loaders have read (textures, models and the files they name,
    /// shaders), canonical, in first-read order: what a host watches to reload on a change.
    pub reads: Mutex<Vec<PathBuf>>,
}

impl Shared {
    /// A script's shared state before any Lua state exists: no threads, no errors, nothing cached.
    pub fn new(
        world: World,
        script_dir: PathBuf,
        allowed: Vec<PathBuf>,
        options: ScriptOptions,
        chunk_file: String,
    ) -> Self {
        Self {
            world,
            script_dir,
            allowed,
            options,
            chunk_file,
            stop: Arc::new(AtomicBool::new(false)),
            threads: Mutex::new(Vec::new()),
            busy: AtomicUsize::new(0),
            errors: Mutex::new(Vec::new()),
            builtin_textures: Mutex::new(HashMap::new()),
            default_material: Mutex::new(None),
            printed: Mutex::new(Printed::default()),
            budgets: Mutex::new(Vec::new()),
            ended: AtomicBool::new(false),
            outside: Mutex::new(Outside::default()),
            reads: Mutex::new(Vec::new()),
        }
    }

    /// Records that a loader read `file`.
    pub fn read(&self, file: &std::path::Path) {
        let file = file.canonicalize().unwrap_or_else(|_| file.to_path_buf());
        let mut reads = self.reads.lock().unwrap_or_else(|e| e.into_inner());
        if !reads.contains(&file) {
            reads.push(file);
        }
    }
}

/// Per-state data behind `Lua::app_data`.
struct StateData {
    shared: Arc<Shared>,
    budget: Arc<Budget>,
    main: bool,
}

/// A sandboxed state under the script's budgets that knows its [`Shared`], with no API installed
/// yet. `main` marks the script's own state, as opposed to a spawned thread's.
pub(crate) fn sandboxed(shared: Arc<Shared>, main: bool) -> mlua::Result<(Lua, Arc<Budget>)> {
    let o = &shared.options;
    let budget = Arc::new(Budget::new(o.instructions_per_callback, o.time_per_callback, shared.stop.clone()));
    let lua = new_state(budget.clone(), o.memory_limit_bytes)?;
    shared.budgets.lock().unwrap_or_else(|e| e.into_inner()).push(Arc::downgrade(&budget));
    lua.set_app_data(StateData { shared, budget: budget.clone(), main });
    Ok((lua, budget))
}

pub(crate) fn shared(lua: &Lua) -> mlua::Result<Arc<Shared>> {
    lua.app_data_ref::<StateData>()
        .map(|d| d.shared.clone())
        .ok_or_else(|| mlua::Error::runtime("internal: the Lua state has no Relief context"))
}

/// The state's own budget, and whether it is the script's main state.
pub(crate) fn state_budget(lua: &Lua) -> mlua::Result<(Arc<Budget>, bool)> {
    lua.app_data_ref::<StateData>()
        .map(|d| (d.budget.clone(), d.main))
        .ok_or_else(|| mlua::Error::runtime("internal: the Lua state has no Relief context"))
}
