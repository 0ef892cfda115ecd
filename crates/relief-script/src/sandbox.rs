//! The sandbox every Lua state runs in: which standard libraries exist, the refusals that replace
//! the rest, and the per-callback budgets (instructions and wall time through the instruction
//! hook, memory through the allocator limit).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use mlua::{HookTriggers, Lua, LuaOptions, MultiValue, StdLib, VmState};

use crate::error::{BudgetExceeded, BudgetKind, Location, Stopped, caller_location, where_error};

/// Instructions between two hook calls: small enough that a tight loop is caught promptly, large
/// enough that the hook costs little.
const HOOK_STRIDE: u32 = 1000;

/// The most text `load` takes from a reader function, all pieces together.
pub(crate) const MAX_CHUNK_BYTES: usize = 16 * 1024 * 1024;

/// Above this many elements, `table.move` runs as Lua (under the hook) instead of as one C loop
/// that nothing interrupts: Lua's `table.move({}, 1, 1 << 50, 2)` loops for days without
/// allocating.
const MOVE_IN_C: i64 = 1 << 20;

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
    /// A callback is running (not between callbacks, not in a thread's `relief.sleep`): what the
    /// watchdog looks at.
    active: AtomicBool,
}

/// Marks a budget's callback as running until dropped.
pub(crate) struct Running<'a>(&'a Budget);

impl Drop for Running<'_> {
    fn drop(&mut self) {
        self.0.active.store(false, Ordering::SeqCst);
    }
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
            active: AtomicBool::new(false),
        }
    }

    /// Starts a callback: a fresh budget, marked running until the guard drops.
    pub(crate) fn start(&self) -> Running<'_> {
        self.reset();
        self.active.store(true, Ordering::SeqCst);
        Running(self)
    }

    /// Marks the callback as waiting (a spawned thread's `relief.sleep`) or running again.
    pub(crate) fn set_active(&self, active: bool) {
        self.active.store(active, Ordering::SeqCst);
    }

    /// How long the running callback has run past its time budget; `None` between callbacks or
    /// within the budget.
    pub(crate) fn overrun(&self) -> Option<Duration> {
        if !self.active.load(Ordering::SeqCst) {
            return None;
        }
        self.elapsed().checked_sub(self.time).filter(|d| !d.is_zero())
    }

    /// The callback's time budget.
    pub(crate) fn time(&self) -> Duration {
        self.time
    }

    /// Charges `steps` instructions' worth of work done inside one engine call (pattern matching)
    /// and checks the budget as the hook would, placing a stop at the Lua line that made the call.
    pub(crate) fn charge(&self, lua: &Lua, steps: u64) -> mlua::Result<()> {
        match self.tick(steps, None) {
            Ok(()) => Ok(()),
            Err(e) => {
                if let Some(location) = caller_location(lua) {
                    *self.last_seen.lock().unwrap_or_else(|e| e.into_inner()) = Some(location);
                }
                Err(self.tripped_error().unwrap_or(e))
            }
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
        let location = location.or_else(|| self.last_seen()).unwrap_or_else(|| Location { file: "?".into(), line: 0 });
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
local refuse, recheck, MAX_CHUNK, MOVE_IN_C = ...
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

local raw_load, raw_concat, raw_byte, rawget = load, table.concat, string.byte, rawget
local raw_pcall = pcall
local function binary_refused(what)
  refuse(what, "only text chunks may be loaded (binary chunks can crash the interpreter)")
end
-- Lua's parser calls a reader function itself and catches every error it raises, a budget stop
-- included, so the reader would run unbudgeted forever. The reader is called here instead, in Lua
-- under the instruction hook, and the parser only ever sees a string.
local function read_chunk(reader)
  local parts, size = {}, 0
  while true do
    local ok, piece = raw_pcall(reader)
    recheck()
    if not ok then return nil, piece end
    if piece == nil or piece == "" then break end
    if type(piece) ~= "string" then return nil, "reader function must return a string" end
    size = size + #piece
    if size > MAX_CHUNK then
      refuse("load of a chunk over " .. MAX_CHUNK .. " bytes", "a reader function may return at most " .. MAX_CHUNK .. " bytes in all")
    end
    parts[#parts + 1] = piece
  end
  return raw_concat(parts)
end
load = function(chunk, chunkname, mode, ...)
  if mode ~= nil and mode ~= "t" then binary_refused("load with mode \"" .. tostring(mode) .. "\"") end
  if type(chunk) == "function" then
    local text, err = read_chunk(chunk)
    if text == nil then return nil, err end
    chunk = text
    if chunkname == nil then chunkname = "=(load)" end
  end
  if type(chunk) == "string" and raw_byte(chunk, 1) == 27 then binary_refused("load of a binary chunk") end
  if select("#", ...) > 0 then return raw_load(chunk, chunkname, "t", ...) end
  return raw_load(chunk, chunkname, "t")
end

-- Lua runs `__gc` metamethods with every hook off, so a finalizer could loop past every budget and
-- hang the state's close. An object is only marked for finalisation when its metatable has a raw
-- `__gc` field at the moment `setmetatable` is called, so refusing that one moment closes the way in.
local raw_setmetatable = setmetatable
-- The global, not the local of the same name above that the refusals use.
_ENV.setmetatable = function(t, mt)
  if type(mt) == "table" and rawget(mt, "__gc") ~= nil then
    refuse("setmetatable with a __gc field", "finalizers run outside every budget; release resources explicitly, or use a to-be-closed variable (local x <close>)")
  end
  return raw_setmetatable(t, mt)
end

-- C library loops whose length a script chooses without allocating anything, so neither the hook
-- nor the memory limit would ever stop them; each runs as Lua instead, under the hook.
local raw_tointeger = math.tointeger
local raw_move, rawequal, error, maxinteger = table.move, rawequal, error, math.maxinteger
table.move = function(a1, f, e, t, a2)
  local fi, ei, ti = raw_tointeger(f), raw_tointeger(e), raw_tointeger(t)
  -- Empty, short or invalid ranges go to Lua's own (its checks raise the usual errors).
  if not (fi and ei and ti) or ei < fi or not (fi > 0 or ei < maxinteger + fi) then return raw_move(a1, f, e, t, a2) end
  local n = ei - fi + 1
  if n < MOVE_IN_C or ti > maxinteger - n + 1 then return raw_move(a1, f, e, t, a2) end
  raw_move(a1, 1, 0, t, a2)  -- checks both tables without moving anything
  local dest = a2 == nil and a1 or a2
  if ti > ei or ti > fi or not rawequal(a1, dest) then
    for i = 0, n - 1 do dest[ti + i] = a1[fi + i] end
  else
    for i = n - 1, 0, -1 do dest[ti + i] = a1[fi + i] end
  end
  return dest
end
-- table.insert and table.remove shift up to #t elements in C; without a metatable #t is bounded by
-- memory, but a `__len` metamethod can make it anything, so tables with a metatable are shifted here.
local raw_insert, raw_remove, getmetatable = table.insert, table.remove, getmetatable
table.insert = function(t, ...)
  local nargs = select("#", ...)
  if type(t) ~= "table" or getmetatable(t) == nil or nargs ~= 2 then return raw_insert(t, ...) end
  local pos, v = ...
  local e = raw_tointeger(#t)
  if e == nil then error("object length is not an integer", 2) end
  e = e + 1
  local p = raw_tointeger(pos)
  if p == nil then return raw_insert(t, pos, v) end
  if p < 1 or p > e then error("bad argument #2 to 'insert' (position out of bounds)", 2) end
  for i = e, p + 1, -1 do t[i] = t[i - 1] end
  t[p] = v
end
table.remove = function(t, ...)
  if type(t) ~= "table" or getmetatable(t) == nil then return raw_remove(t, ...) end
  local size = raw_tointeger(#t)
  if size == nil then error("object length is not an integer", 2) end
  local pos = ...
  if select("#", ...) == 0 then pos = size end
  local p = raw_tointeger(pos)
  if p == nil then return raw_remove(t, pos) end
  if p ~= size and (p < 1 or p > size + 1) then error("bad argument #2 to 'remove' (position out of bounds)", 2) end
  local value = t[p]
  for i = p, size - 1 do t[i] = t[i + 1] end
  t[p < size and size or p] = nil
  return value
end

local raw_xpcall = xpcall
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
    lua.load(PRELUDE).set_name("=relief sandbox").call::<()>((refuse, recheck, MAX_CHUNK_BYTES, MOVE_IN_C))?;

    let stride = HOOK_STRIDE.min(u32::try_from(budget.instructions).unwrap_or(u32::MAX)).max(1);
    let hook_budget = budget.clone();
    // A global hook, so coroutines the script creates are counted too.
    lua.set_global_hook(HookTriggers::new().every_nth_instruction(stride), move |lua, debug| {
        let source = debug.source();
        let location = match (source.short_src, debug.current_line()) {
            (Some(file), Some(line)) if !file.starts_with("relief ") => {
                Some(Location { file: file.into_owned(), line })
            }
            _ => None,
        };
        let inside_script = location.is_some();
        if let Err(e) = hook_budget.tick(u64::from(stride), location) {
            // Stopped inside the sandbox's own Lua (a wrapper): name the script's line that called it.
            if !inside_script && let Some(caller) = caller_location(lua) {
                *hook_budget.last_seen.lock().unwrap_or_else(|e| e.into_inner()) = Some(caller);
                return Err(hook_budget.tripped_error().unwrap_or(e));
            }
            return Err(e);
        }
        Ok(VmState::Continue)
    })?;
    install_rep(&lua)?;
    lua.set_memory_limit(memory_limit)?;
    Ok(lua)
}

/// `string.rep` that does not loop over empty copies: Lua's copies an empty string `n` times, one
/// empty `memcpy` at a time, so `(""):rep(math.maxinteger)` runs for centuries inside one call.
/// In Rust rather than in the prelude, so the common case costs no Lua instructions.
fn install_rep(lua: &Lua) -> mlua::Result<()> {
    let string: mlua::Table = lua.globals().get("string")?;
    let raw: mlua::Function = string.get("rep")?;
    let rep = lua.create_function(move |_, (s, n, sep): (mlua::Value, mlua::Value, mlua::Value)| {
        let empty = |v: &mlua::Value| matches!(v, mlua::Value::String(s) if s.as_bytes().is_empty());
        let many = match &n {
            mlua::Value::Integer(i) => *i > 1,
            mlua::Value::Number(f) => *f > 1.0,
            _ => false,
        };
        if many && empty(&s) && (sep.is_nil() || empty(&sep)) {
            return raw.call::<MultiValue>((s, 1, sep));
        }
        raw.call::<MultiValue>((s, n, sep))
    })?;
    string.set("rep", rep)
}
