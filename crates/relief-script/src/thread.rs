//! `relief.spawn`: a function runs on a new OS thread in a fresh sandboxed Lua state that shares
//! the world. The function travels as bytecode (`Function::dump`), which carries code but not
//! upvalues, so a function that uses locals of the code around it is refused up front instead of
//! meeting `nil` in the thread; arguments are copied (numbers, strings, booleans, vectors,
//! handles, entities, and tables of those).

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use mlua::chunk::ChunkMode;
use mlua::{Function, Lua, Table, Value as LuaValue, Variadic};
use relief_core::property::Value;
use relief_core::world::EntityId;

use crate::charge::InFlight;
use crate::convert::{from_lua, to_lua, type_name};
use crate::entity::push_entity;
use crate::error::{Location, ScriptError, caller_location, from_lua as error_from_lua, where_error};
use crate::handle::EntityHandle;
use crate::outside::value_bytes;
use crate::sandbox::Budget;
use crate::state::{Shared, shared, state_budget};

/// At most this many spawned threads run at once, so a runaway loop of spawns cannot exhaust the
/// machine.
const MAX_THREADS: usize = 64;
const MAX_DEPTH: usize = 32;

/// Makes a state with the whole API installed, for a spawned thread. Passed in by the API's
/// installer rather than imported, because that installer is what installs this module.
pub(crate) type NewState = fn(Arc<Shared>, bool) -> mlua::Result<(Lua, Arc<Budget>)>;

/// A Lua value copied between states.
#[derive(Debug)]
enum Transfer {
    Nil,
    Bool(bool),
    Int(i64),
    Num(f64),
    Str(Vec<u8>),
    Prop(Value),
    Entity(EntityId),
    Table(Vec<(Transfer, Transfer)>),
}

fn pack(lua: &Lua, v: &LuaValue, depth: usize) -> mlua::Result<Transfer> {
    if depth > MAX_DEPTH {
        return Err(where_error(lua, "relief.spawn: an argument nests tables too deeply (or refers to itself)"));
    }
    Ok(match v {
        LuaValue::Nil => Transfer::Nil,
        LuaValue::Boolean(b) => Transfer::Bool(*b),
        LuaValue::Integer(i) => Transfer::Int(*i),
        LuaValue::Number(n) => Transfer::Num(*n),
        LuaValue::String(s) => Transfer::Str(s.as_bytes().to_vec()),
        LuaValue::Table(t) => {
            let mut out = Vec::new();
            for pair in t.pairs::<LuaValue, LuaValue>() {
                let (k, v) = pair?;
                out.push((pack(lua, &k, depth + 1)?, pack(lua, &v, depth + 1)?));
            }
            Transfer::Table(out)
        }
        LuaValue::UserData(ud) if ud.is::<EntityHandle>() => Transfer::Entity(ud.borrow::<EntityHandle>()?.0),
        other => match from_lua(other, None) {
            Ok(Some(p)) => Transfer::Prop(p),
            _ => {
                return Err(where_error(
                    lua,
                    format!(
                        "relief.spawn: a {} cannot be passed to a thread; pass numbers, strings, booleans, vectors, colours, handles, entities or tables of those",
                        type_name(other)
                    ),
                ));
            }
        },
    })
}

fn unpack(lua: &Lua, t: &Transfer) -> mlua::Result<LuaValue> {
    Ok(match t {
        Transfer::Nil => LuaValue::Nil,
        Transfer::Bool(b) => LuaValue::Boolean(*b),
        Transfer::Int(i) => LuaValue::Integer(*i),
        Transfer::Num(n) => LuaValue::Number(*n),
        Transfer::Str(s) => LuaValue::String(lua.create_string(s)?),
        Transfer::Prop(p) => to_lua(lua, p)?,
        Transfer::Entity(id) => LuaValue::UserData(push_entity(lua, *id)?),
        Transfer::Table(pairs) => {
            let table = lua.create_table()?;
            for (k, v) in pairs {
                table.raw_set(unpack(lua, k)?, unpack(lua, v)?)?;
            }
            LuaValue::Table(table)
        }
    })
}

/// Counts a thread as busy for [`crate::Script::settle`] while alive and not sleeping.
struct Busy(Arc<Shared>);

impl Busy {
    fn new(shared: Arc<Shared>) -> Self {
        shared.busy.fetch_add(1, Ordering::SeqCst);
        Self(shared)
    }
}

impl Drop for Busy {
    fn drop(&mut self) {
        self.0.busy.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Heap bytes of a packed argument, for the memory count: its bytes and an entry's size.
fn transfer_bytes(t: &Transfer) -> usize {
    std::mem::size_of::<Transfer>()
        + match t {
            Transfer::Str(s) => s.len(),
            Transfer::Prop(p) => value_bytes(p),
            Transfer::Table(pairs) => pairs.iter().map(|(k, v)| transfer_bytes(k) + transfer_bytes(v)).sum(),
            _ => 0,
        }
}

fn run_thread(
    shared: &Arc<Shared>,
    new_lua: NewState,
    bytecode: &[u8],
    args: Vec<Transfer>,
    in_flight: InFlight,
) -> Result<(), ScriptError> {
    let fallback = Location { file: shared.chunk_file.clone(), line: 0 };
    let limit = shared.options.memory_limit_bytes;
    let (lua, budget) = new_lua(shared.clone(), false).map_err(|e| error_from_lua(&e, &fallback, limit))?;
    let run = || -> mlua::Result<()> {
        let f = lua.load(bytecode).set_mode(ChunkMode::Binary).into_function()?;
        f.set_environment(lua.globals())?;
        let mut values = Vec::with_capacity(args.len());
        for a in &args {
            values.push(unpack(&lua, a)?);
        }
        // The arguments now live in the thread's own state, under its own limit.
        drop(args);
        drop(in_flight);
        let _running = budget.start();
        f.call::<()>(Variadic::from_iter(values))
    };
    run().map_err(|e| {
        let fallback = budget.last_seen().unwrap_or(fallback.clone());
        error_from_lua(&e, &fallback, limit)
    })
}

fn spawn(lua: &Lua, new_lua: NewState, f: LuaValue, args: Variadic<LuaValue>) -> mlua::Result<()> {
    let LuaValue::Function(f) = f else {
        return Err(where_error(lua, format!("relief.spawn(fn, ...) needs a function first, not a {}", type_name(&f))));
    };
    let info = f.info();
    if info.what == "C" {
        return Err(where_error(lua, "relief.spawn needs a Lua function written in the script, not a built-in"));
    }
    let has_env = f.environment().is_some();
    let captured = usize::from(info.num_upvalues).saturating_sub(usize::from(has_env));
    if captured > 0 {
        return Err(where_error(
            lua,
            format!(
                "relief.spawn: the function uses {captured} local variable(s) of the code around it (upvalues); a spawned function runs in its own Lua state and cannot see them. Pass them as arguments, relief.spawn(function(a, b) … end, a, b), or share them through entities and their properties"
            ),
        ));
    }
    let shared = shared(lua)?;
    if shared.stop.load(Ordering::SeqCst) {
        return Err(where_error(lua, "relief.spawn: the scene is shutting down"));
    }
    let packed: Vec<Transfer> = args.iter().map(|a| pack(lua, a, 0)).collect::<mlua::Result<_>>()?;
    let bytecode = dump(&f);
    // Counted until the thread has copied them into its own state.
    let in_flight = InFlight::new(lua, packed.iter().map(transfer_bytes).sum::<usize>() + bytecode.len())?;
    let spawned_at = caller_location(lua).unwrap_or(Location { file: shared.chunk_file.clone(), line: 0 });
    let mut threads = shared.threads.lock().unwrap_or_else(|e| e.into_inner());
    threads.retain(|h| !h.is_finished());
    if threads.len() >= MAX_THREADS {
        return Err(where_error(lua, format!("relief.spawn: {MAX_THREADS} threads are already running")));
    }
    let busy = Busy::new(shared.clone());
    let thread_shared = shared.clone();
    let handle = std::thread::Builder::new()
        .name("relief-script".into())
        .spawn(move || {
            let _busy = busy;
            if let Err(error) = run_thread(&thread_shared, new_lua, &bytecode, packed, in_flight) {
                // Stopping at shutdown is the owner's doing, not the script's fault.
                if !thread_shared.stop.load(Ordering::SeqCst) {
                    thread_shared
                        .errors
                        .lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .push(ScriptError::Thread { spawned_at, error: Box::new(error) });
                }
            }
        })
        .map_err(|e| where_error(lua, format!("relief.spawn: the system refused a new thread: {e}")))?;
    threads.push(handle);
    Ok(())
}

/// Keeps debug information (`strip = false`) so errors in the thread still name file and line.
fn dump(f: &Function) -> Vec<u8> {
    f.dump(false)
}

/// `relief.sleep(seconds)`: waits, waking early when the scene shuts down (the sleep then raises
/// the stop, so the thread ends instead of running on). In the main state the wait never outlasts
/// the callback's time budget: a sleep longer than what remains waits only for the rest and then
/// raises the budget error at the caller's line. In a spawned thread the callback budget starts
/// again afterwards, so a loop that sleeps each step may run indefinitely.
fn sleep(lua: &Lua, seconds: f64) -> mlua::Result<()> {
    if !(seconds.is_finite() && seconds >= 0.0) {
        return Err(where_error(lua, format!("relief.sleep takes seconds ≥ 0, not {seconds}")));
    }
    let shared = shared(lua)?;
    if shared.world.in_batch() {
        // Frames wait for a batch to end; sleeping in one would stall them for the sleep.
        return Err(where_error(
            lua,
            "relief.sleep cannot be called inside relief.atomic: frames wait for the atomic function to return",
        ));
    }
    let (budget, main) = state_budget(lua)?;
    let wanted = Duration::from_secs_f64(seconds.min(86_400.0));
    let remaining = if main { budget.remaining_time() } else { wanted };
    let over_budget = main && wanted > remaining;
    let until = Instant::now() + wanted.min(remaining);
    if !main {
        shared.busy.fetch_sub(1, Ordering::SeqCst);
        // A thread may sleep for as long as the scene runs: not a stuck call.
        budget.set_active(false);
    }
    let mut stopped = false;
    loop {
        if shared.stop.load(Ordering::SeqCst) {
            stopped = true;
            break;
        }
        let now = Instant::now();
        if now >= until {
            break;
        }
        std::thread::sleep((until - now).min(Duration::from_millis(10)));
    }
    if !main {
        shared.busy.fetch_add(1, Ordering::SeqCst);
        budget.reset();
        budget.set_active(true);
    }
    if stopped {
        return Err(budget.trip_stop());
    }
    if over_budget {
        let location = caller_location(lua).unwrap_or(Location { file: shared.chunk_file.clone(), line: 0 });
        return Err(budget.trip_time(location));
    }
    Ok(())
}

pub(crate) fn install(lua: &Lua, relief: &Table, new_lua: NewState) -> mlua::Result<()> {
    relief.set(
        "spawn",
        lua.create_function(move |lua, (f, args): (LuaValue, Variadic<LuaValue>)| spawn(lua, new_lua, f, args))?,
    )?;
    relief.set("sleep", lua.create_function(|lua, seconds: f64| sleep(lua, seconds))?)?;
    Ok(())
}
