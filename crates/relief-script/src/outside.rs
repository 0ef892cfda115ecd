//! Memory the engine holds on a script's behalf outside Lua, counted against the script's memory
//! limit.
//!
//! Lua's allocator limit sees only Lua's own heap. A property value, an entity, a mesh, a texture
//! or the arguments of a spawned thread live on the Rust heap, so without this a script could ask
//! for any amount: one 128 MiB string assigned to 500 properties is 64 GiB. Each such object is
//! counted here by its size in bytes, per destination: a property slot `(entity, name)` counts
//! the bytes last written to it (so overwriting credits the old value and removing the property
//! or its entity credits it all); an entity counts a fixed estimate plus its name; meshes,
//! textures and materials count their data for as long as the world keeps them (it keeps them
//! all); spawn arguments count until the thread has copied them into its own state.
//!
//! The rule: a write that would take the writing state's Lua memory plus everything counted here
//! past [`crate::ScriptOptions::memory_limit_bytes`] is refused, with the memory-limit error at
//! the script's line, and nothing is written. The count is one pool for the whole script (its main
//! state and its threads together); each state's own Lua heap is held to the limit by Lua's
//! allocator as before.

use std::collections::HashMap;
use std::sync::Arc;

use mlua::Lua;
use relief_core::mesh::Mesh;
use relief_core::property::Value;
use relief_core::world::EntityId;

use crate::error::where_error;
use crate::state::{Shared, shared};

/// What one property slot costs besides its name and value: the map entry and the value's
/// inline size, an estimate.
pub(crate) const SLOT_BYTES: usize = 96;
/// What one entity costs besides its name: its node in the hierarchy, its transforms and the
/// properties its builder sets, an estimate.
pub(crate) const ENTITY_BYTES: usize = 512;
/// What one material costs, an estimate (a material is a fixed-size struct).
pub(crate) const MATERIAL_BYTES: usize = 256;

/// Bytes held outside Lua for one script (see the module docs).
#[derive(Debug, Default)]
pub(crate) struct Outside {
    /// Per entity: its own cost and that of each property slot the script wrote.
    entities: HashMap<EntityId, Held>,
    /// Meshes, textures, materials and spawn arguments in flight.
    other: usize,
    total: usize,
}

#[derive(Debug, Default)]
struct Held {
    own: usize,
    slots: HashMap<String, usize>,
}

/// Heap bytes of a property value beyond its inline size.
pub(crate) fn value_bytes(value: &Value) -> usize {
    match value {
        Value::String(s) => s.len(),
        _ => 0,
    }
}

/// Heap bytes of a mesh's vertex and index data.
pub(crate) fn mesh_bytes(mesh: &Mesh) -> usize {
    // Position, normal (3 floats each), uv (2) and tangent (4) per vertex; optional attributes are
    // counted at the size of a uv each, which is what the common one (a second uv set) takes.
    let n = mesh.positions.len();
    let optional = if mesh.optional == Default::default() { 0 } else { n * 8 };
    n * 48 + mesh.indices.len() * 4 + optional
}

fn refusal(lua: &Lua, limit: usize, what: &str, lua_bytes: usize, outside: usize) -> mlua::Error {
    where_error(
        lua,
        format!(
            "script stopped: exceeded its memory limit of {limit} bytes ({} MiB): {what} would take the memory held for the script past it (Lua holds {lua_bytes} bytes; the engine holds {outside} bytes outside Lua on the script's behalf)",
            limit / (1024 * 1024)
        ),
    )
}

impl Outside {
    /// Checks that `new` bytes in place of `old` fit beside `lua`'s memory.
    fn check(&self, lua: &Lua, limit: usize, what: &str, old: usize, new: usize) -> mlua::Result<()> {
        let after = self.total - old.min(self.total) + new;
        let lua_bytes = lua.used_memory();
        if new > old && lua_bytes.saturating_add(after) > limit {
            return Err(refusal(lua, limit, what, lua_bytes, self.total));
        }
        Ok(())
    }

    fn slot(&self, id: EntityId, name: &str) -> usize {
        self.entities.get(&id).and_then(|h| h.slots.get(name)).copied().unwrap_or(0)
    }

    fn set_slot(&mut self, id: EntityId, name: &str, bytes: usize) {
        let held = self.entities.entry(id).or_default();
        let old = held.slots.insert(name.to_string(), bytes).unwrap_or(0);
        self.total = self.total - old + bytes;
    }

    fn clear_slot(&mut self, id: EntityId, name: &str) {
        if let Some(old) = self.entities.get_mut(&id).and_then(|h| h.slots.remove(name)) {
            self.total -= old;
        }
    }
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
    outside.check(lua, shared.options.memory_limit_bytes, &what, old, new)?;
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
    outside.check(lua, shared.options.memory_limit_bytes, &what, 0, ENTITY_BYTES + name.len())
}

/// Counts an entity the script made.
pub(crate) fn spawned(lua: &Lua, id: EntityId, name: &str) -> mlua::Result<()> {
    let shared = shared(lua)?;
    let mut outside = shared.outside.lock().unwrap_or_else(|e| e.into_inner());
    let new = ENTITY_BYTES + name.len();
    outside.entities.entry(id).or_default().own += new;
    outside.total += new;
    Ok(())
}

/// Credits entities the script removed, with all their property slots.
pub(crate) fn despawned(lua: &Lua, ids: &[EntityId]) -> mlua::Result<()> {
    let shared = shared(lua)?;
    let mut outside = shared.outside.lock().unwrap_or_else(|e| e.into_inner());
    for id in ids {
        if let Some(held) = outside.entities.remove(id) {
            outside.total -= held.own + held.slots.values().sum::<usize>();
        }
    }
    Ok(())
}

/// Checks that `bytes` more (an asset, `what`) fit, and counts them for good: the world keeps
/// every mesh, texture and material it is given.
pub(crate) fn add_asset(lua: &Lua, what: &str, bytes: usize) -> mlua::Result<()> {
    let shared = shared(lua)?;
    let mut outside = shared.outside.lock().unwrap_or_else(|e| e.into_inner());
    outside.check(lua, shared.options.memory_limit_bytes, what, 0, bytes)?;
    outside.other += bytes;
    outside.total += bytes;
    Ok(())
}

/// What may still be allocated on the script's behalf by `lua`: its limit less Lua's memory and
/// everything counted outside Lua.
pub(crate) fn room(lua: &Lua) -> mlua::Result<usize> {
    let shared = shared(lua)?;
    let total = shared.outside.lock().unwrap_or_else(|e| e.into_inner()).total;
    Ok(shared.options.memory_limit_bytes.saturating_sub(lua.used_memory()).saturating_sub(total))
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
        let mut outside = self.shared.outside.lock().unwrap_or_else(|e| e.into_inner());
        outside.other -= self.bytes.min(outside.other);
        outside.total -= self.bytes.min(outside.total);
    }
}
