//! The [`Outside`] ledger applied to a script's Lua states: each write the engine would hold
//! outside Lua is checked against the writing state's memory and the script's limit before it is
//! made, and a refusal becomes the memory-limit error at the script's line.

use std::sync::Arc;

use mlua::Lua;
use relief_core::property::Value;
use relief_core::world::EntityId;

use crate::error::where_error;
use crate::outside::{ENTITY_BYTES, Outside, Refused, SLOT_BYTES, value_bytes};
use crate::state::{Shared, shared};

fn refusal(lua: &Lua, limit: usize, what: &str, Refused { lua_bytes, outside }: Refused) -> mlua::Error {
    where_error(
        lua,
        format!(
            "script stopped: exceeded its memory limit of {limit} bytes ({} MiB): {what} would take the memory held for the script past it (Lua holds {lua_bytes} bytes; the engine holds {outside} bytes outside Lua on the script's behalf)",
            limit / (1024 * 1024)
        ),
    )
}

/// [`Outside::check`] with `lua`'s memory, as the script's error.
fn check(lua: &Lua, outside: &Outside, limit: usize, what: &str, old: usize, new: usize) -> mlua::Result<()> {
    outside.check(limit, lua.used_memory(), old, new).map_err(|refused| refusal(lua, limit, what, refused))
}

/// Runs `write` (a property write of `value` to `(id, name)`) if its bytes fit, and counts them.
pub(crate) fn write_property<T>(
    lua: &Lua,
    id: EntityId,
    name: &str,
    value: &Value,
    write: impl FnOnce() -> mlua::Result<T>,
) -> mlua::Result<T> {
    let shared = shared(lua)?;
    let mut outside = shared.outside.lock().unwrap_or_else(|e| e.into_inner());
    let new = SLOT_BYTES + name.len() + value_bytes(value);
    let old = outside.slot(id, name);
    let what = format!("writing {} bytes to property `{name}`", value_bytes(value));
    check(lua, &outside, shared.options.memory_limit_bytes, &what, old, new)?;
    // Held across the write, so two threads cannot both pass the check on the same room.
    let result = write()?;
    outside.set_slot(id, name, new);
    Ok(result)
}

/// Credits a property the script removed.
pub(crate) fn remove_property(lua: &Lua, id: EntityId, name: &str) -> mlua::Result<()> {
    let shared = shared(lua)?;
    shared.outside.lock().unwrap_or_else(|e| e.into_inner()).clear_slot(id, name);
    Ok(())
}

/// Checks that a new entity called `name` fits. Call [`spawned`] once it exists. (Two threads may
/// both pass the check before either counts its entity: the overshoot is one entity a thread.)
pub(crate) fn reserve_entity(lua: &Lua, name: &str) -> mlua::Result<()> {
    let shared = shared(lua)?;
    let outside = shared.outside.lock().unwrap_or_else(|e| e.into_inner());
    let what = format!("a new entity named with {} bytes", name.len());
    check(lua, &outside, shared.options.memory_limit_bytes, &what, 0, ENTITY_BYTES + name.len())
}

/// Counts an entity the script made.
pub(crate) fn spawned(lua: &Lua, id: EntityId, name: &str) -> mlua::Result<()> {
    let shared = shared(lua)?;
    shared.outside.lock().unwrap_or_else(|e| e.into_inner()).add_entity(id, ENTITY_BYTES + name.len());
    Ok(())
}

/// Credits entities the script removed, with all their property slots.
pub(crate) fn despawned(lua: &Lua, ids: &[EntityId]) -> mlua::Result<()> {
    let shared = shared(lua)?;
    shared.outside.lock().unwrap_or_else(|e| e.into_inner()).remove_entities(ids);
    Ok(())
}

/// Checks that `bytes` more (an asset, `what`) fit, and counts them for good: the world keeps
/// every mesh, texture and material it is given.
pub(crate) fn add_asset(lua: &Lua, what: &str, bytes: usize) -> mlua::Result<()> {
    let shared = shared(lua)?;
    let mut outside = shared.outside.lock().unwrap_or_else(|e| e.into_inner());
    check(lua, &outside, shared.options.memory_limit_bytes, what, 0, bytes)?;
    outside.add_other(bytes);
    Ok(())
}

/// What may still be allocated on the script's behalf by `lua`: its limit less Lua's memory and
/// everything counted outside Lua.
pub(crate) fn room(lua: &Lua) -> mlua::Result<usize> {
    let shared = shared(lua)?;
    let outside = shared.outside.lock().unwrap_or_else(|e| e.into_inner());
    Ok(outside.room(shared.options.memory_limit_bytes, lua.used_memory()))
}

/// Bytes counted for a spawned thread's arguments, credited when dropped (once the thread has
/// copied them into its own state, or failed to start).
#[derive(Debug)]
pub(crate) struct InFlight {
    shared: Arc<Shared>,
    bytes: usize,
}

impl InFlight {
    pub(crate) fn new(lua: &Lua, bytes: usize) -> mlua::Result<Self> {
        add_asset(lua, &format!("copying {bytes} bytes of arguments to a new thread"), bytes)?;
        Ok(Self { shared: shared(lua)?, bytes })
    }
}

impl Drop for InFlight {
    fn drop(&mut self) {
        self.shared.outside.lock().unwrap_or_else(|e| e.into_inner()).remove_other(self.bytes);
    }
}
