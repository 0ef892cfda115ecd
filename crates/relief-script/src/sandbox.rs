//! The sandbox every Lua state runs in: which standard libraries exist, the refusals that replace
//! the rest, and the per-callback budgets (instructions and wall time through the instruction
//! hook, memory through the allocator limit).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use mlua::{HookTriggers, Lua, LuaOptions, MultiValue, StdLib, VmState};

use crate::error::{BudgetExceeded, BudgetKind, Location, Stopped, where_error};

/// Instructions between two hook calls: small enough that a tight loop is caught promptly, large
/// enough that the hook costs little.
const HOOK_STRIDE: u32 = 1000;

/// The budget of the callback now running in one Lua state.
#[derive(Debug)]
pub(crate) struct Budget {
    instructions: u64,
    time: Duration,
    used: AtomicU64,
    start: Mutex<Instant>,
    /// Set once a budget is exceeded, so a script's `pcall` cannot swallow the stop.
    tripped: AtomicBool,
    stop: Arc<AtomicBool>,
    /// Where the hook last saw the script, to place errors Lua reports without a line (memory).
    last_seen: Mutex<Option<Location>>,
}

impl Budget {
    pub(crate) fn new(instructions: u64, time: Duration, stop: Arc<AtomicBool>) -> Self {
        Self {
            instructions: instructions.max(1),
            time,
            used: AtomicU64::new(0),
            start: Mutex::new(Instant::now()),
            tripped: AtomicBool::new(false),
            stop,
            last_seen: Mutex::new(None),
        }
    }

    /// Starts a new callback's budget.
    pub(crate) fn reset(&self) {
        self.used.store(0, Ordering::Relaxed);
        *self.start.lock().unwrap_or_else(|e| e.into_inner()) = Instant::now();
        self.tripped.store(false, Ordering::Relaxed);
    }

    pub(crate) fn last_seen(&self) -> Option<Location> {
        self.last_seen.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Wall time the callback now running may still take.
    pub(crate) fn remaining_time(&self) -> Duration {
        self.time.saturating_sub(self.elapsed())
    }

    /// Marks the time budget as spent at `location` (for a wait that reached it, such as
    /// `relief.sleep`) and returns the error to raise; a script's `pcall` re-raises it.
    pub(crate) fn trip_time(&self, location: Location) -> mlua::Error {
        *self.last_seen.lock().unwrap_or_else(|e| e.into_inner()) = Some(location.clone());
        self.tripped.store(true, Ordering::Relaxed);
        mlua::Error::external(BudgetExceeded { location, budget: BudgetKind::Time(self.time.as_millis() as u64) })
    }

    /// Marks the state as stopped by its owner (the scene shuts down) and returns the error to raise.
    pub(crate) fn trip_stop(&self) -> mlua::Error {
        self.tripped.store(true, Ordering::Relaxed);
        mlua::Error::external(Stopped)
    }

    fn elapsed(&self) -> Duration {
        self.start.lock().unwrap_or_else(|e| e.into_inner()).elapsed()
    }

    fn tick(&self, stride: u64, location: Option<Location>) -> mlua::Result<()> {
        if location.is_some() {
            *self.last_seen.lock().unwrap_or_else(|e| e.into_inner()) = location.clone();
        }
        if self.stop.load(Ordering::Relaxed) {
            self.tripped.store(true, Ordering::Relaxed);
            return Err(mlua::Error::external(Stopped));
        }
        let used = self.used.fetch_add(stride, Ordering::Relaxed) + stride;
        let budget = if used > self.instructions {
            BudgetKind::Instructions(self.instructions)
        } else if self.elapsed() > self.time {
            BudgetKind::Time(self.time.as_millis() as u64)
        } else {
            return Ok(());
        };
        self.tripped.store(true, Ordering::Relaxed);
        let location = location.unwrap_or_else(|| Location { file: "?".into(), line: 0 });
        Err(mlua::Error::external(BudgetExceeded { location, budget }))
    }

    /// The error to re-raise when a script caught a budget stop; `None` when nothing tripped.
    fn tripped_error(&self) -> Option<mlua::Error> {
        if !self.tripped.load(Ordering::Relaxed) {
            return None;
        }
        if self.stop.load(Ordering::Relaxed) {
            return Some(mlua::Error::external(Stopped));
        }
        let budget = if self.used.load(Ordering::Relaxed) > self.instructions {
            BudgetKind::Instructions(self.instructions)
        } else {
            BudgetKind::Time(self.time.as_millis() as u64)
        };
        let location = self.last_seen().unwrap_or_else(|| Location { file: "?".into(), line: 0 });
        Some(mlua::Error::external(BudgetExceeded { location, budget }))
    }
}

/// Replaces what scripts must not reach with refusals that say so, and wraps `pcall`, `xpcall`,
/// `coroutine.resume` so a budget stop cannot be caught and ignored.
const PRELUDE: &str = r##"
local refuse, recheck = ...
local rawpairs, setmetatable, select, type = pairs, setmetatable, select, type

local function refusing(libname, why, keep)
  local t = {}
  for k, v in rawpairs(keep or {}) do t[k] = v end
  return setmetatable(t, {
    __index = function(_, key) refuse(libname .. "." .. tostring(key), why) end,
    __newindex = function(_, key) refuse(libname .. "." .. tostring(key), why) end,
    __metatable = false,
  })
end

local keep_os = os and { clock = os.clock, time = os.time, date = os.date, difftime = os.difftime } or {}
os = refusing("os", "scripts may only read the clock (os.clock, os.time, os.date, os.difftime)", keep_os)
io = refusing("io", "scripts cannot open files; load textures with relief.texture.load")
debug = refusing("debug", "it can reach past the sandbox")
package = refusing("package", "scripts cannot load modules or native code")
require = function() refuse("require", "scripts cannot load modules or native code; put everything in the scene script") end
dofile = function() refuse("dofile", "scripts cannot read files; put everything in the scene script") end
loadfile = function() refuse("loadfile", "scripts cannot read files; put everything in the scene script") end
string.dump = function() refuse("string.dump", "binary chunks are not allowed") end

local raw_collectgarbage = collectgarbage
collectgarbage = function(opt, ...)
  if opt == "count" then return raw_collectgarbage("count") end
  refuse("collectgarbage(\"" .. tostring(opt or "collect") .. "\")", "only collectgarbage(\"count\") is allowed")
end

local raw_load = load
load = function(chunk, chunkname, mode, ...)
  if mode ~= nil and mode ~= "t" then
    refuse("load with mode \"" .. tostring(mode) .. "\"", "only text chunks may be loaded (binary chunks can crash the interpreter)")
  end
  if type(chunk) == "string" and chunk:byte(1) == 27 then
    refuse("load of a binary chunk", "only text chunks may be loaded (binary chunks can crash the interpreter)")
  end
  if select("#", ...) > 0 then return raw_load(chunk, chunkname, "t", ...) end
  return raw_load(chunk, chunkname, "t")
end

local raw_pcall, raw_xpcall = pcall, xpcall
pcall = function(...) return recheck(raw_pcall(...)) end
xpcall = function(...) return recheck(raw_xpcall(...)) end
if coroutine then
  local raw_resume = coroutine.resume
  coroutine.resume = function(...) return recheck(raw_resume(...)) end
end
"##;

/// A fresh sandboxed state with its budget hook and memory limit.
pub(crate) fn new_state(budget: Arc<Budget>, memory_limit: usize) -> mlua::Result<Lua> {
    let libs = StdLib::COROUTINE | StdLib::TABLE | StdLib::STRING | StdLib::UTF8 | StdLib::MATH | StdLib::OS;
    let lua = Lua::new_with(libs, LuaOptions::new())?;
    let refuse = lua.create_function(|lua, (name, why): (String, String)| -> mlua::Result<()> {
        Err(where_error(lua, format!("{name} is not available in Relief scripts: {why}")))
    })?;
    let check_budget = budget.clone();
    let recheck = lua.create_function(move |_, results: MultiValue| match check_budget.tripped_error() {
        Some(e) => Err(e),
        None => Ok(results),
    })?;
    lua.load(PRELUDE).set_name("=relief sandbox").call::<()>((refuse, recheck))?;

    let stride = HOOK_STRIDE.min(u32::try_from(budget.instructions).unwrap_or(u32::MAX)).max(1);
    let hook_budget = budget.clone();
    // A global hook, so coroutines the script creates are counted too.
    lua.set_global_hook(HookTriggers::new().every_nth_instruction(stride), move |_, debug| {
        let source = debug.source();
        let location = match (source.short_src, debug.current_line()) {
            (Some(file), Some(line)) if !file.starts_with("relief ") => {
                Some(Location { file: file.into_owned(), line })
            }
            _ => None,
        };
        hook_budget.tick(u64::from(stride), location)?;
        Ok(VmState::Continue)
    })?;
    lua.set_memory_limit(memory_limit)?;
    Ok(lua)
}
