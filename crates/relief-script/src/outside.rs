//! Memory the engine holds on a script's behalf outside Lua, counted against the script's memory
//! limit: the ledger, and what each kind of object costs in it.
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
//! past [`crate::ScriptOptions::memory_limit_bytes`] is refused ([`Refused`]), and nothing is
//! written. The count is one pool for the whole script (its main state and its threads together);
//! each state's own Lua heap is held to the limit by Lua's allocator as before.
//!
//! A leaf: numbers in, a refusal out, no Lua. `charge` applies it to a script's Lua states.

use std::collections::HashMap;

use relief_core::mesh::{Mesh, OptionalAttributes};
use relief_core::property::Value;
use relief_core::world::EntityId;

/// What one property slot costs besides its name and value: the map entry and the value's
/// inline size, an estimate.
pub(crate) const SLOT_BYTES: usize = 96;
/// What one entity costs besides its name: its node in the hierarchy, its transforms and the
/// properties its builder sets, an estimate.
pub(crate) const ENTITY_BYTES: usize = 512;
/// What one material costs, an estimate (a material is a fixed-size struct).
pub(crate) const MATERIAL_BYTES: usize = 256;

/// Heap bytes of a property value beyond its inline size.
pub(crate) fn value_bytes(value: &Value) -> usize {
    match value {
        Value::String(s) => s.len(),
        _ => 0,
    }
}

/// Heap bytes of a mesh's vertex and index data.
pub(crate) fn mesh_bytes(mesh: &Mesh) -> usize {
    // Position, normal (3 floats each), uv (2) and tangent (4) per vertex.
    let n = mesh.positions.len();
    // Each optional attribute at its own size (a second uv set 8 bytes a vertex, colours 16);
    // naming every field means a new attribute cannot be left out of the count.
    let OptionalAttributes { uv1, colors } = &mesh.optional;
    let bytes = |len: Option<usize>, size: usize| len.unwrap_or(0) * size;
    let optional = bytes(uv1.as_ref().map(Vec::len), std::mem::size_of::<glam::Vec2>())
        + bytes(colors.as_ref().map(Vec::len), std::mem::size_of::<glam::Vec4>());
    n * 48 + mesh.indices.len() * 4 + optional
}

/// A write the ledger refused, with what was held when it was asked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Refused {
    /// The writing state's Lua memory, as given.
    pub lua_bytes: usize,
    /// What the ledger held outside Lua.
    pub outside: usize,
}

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

impl Outside {
    /// Everything counted.
    #[cfg(test)]
    fn total(&self) -> usize {
        self.total
    }

    /// Whether `new` bytes in place of `old` fit beside `lua_bytes` of Lua memory under `limit`.
    pub(crate) fn check(&self, limit: usize, lua_bytes: usize, old: usize, new: usize) -> Result<(), Refused> {
        let after = self.total - old.min(self.total) + new;
        if new > old && lua_bytes.saturating_add(after) > limit {
            return Err(Refused { lua_bytes, outside: self.total });
        }
        Ok(())
    }

    /// What may still be allocated under `limit` beside `lua_bytes` of Lua memory.
    pub(crate) fn room(&self, limit: usize, lua_bytes: usize) -> usize {
        limit.saturating_sub(lua_bytes).saturating_sub(self.total)
    }

    /// The bytes counted for property `name` of entity `id`.
    pub(crate) fn slot(&self, id: EntityId, name: &str) -> usize {
        self.entities.get(&id).and_then(|h| h.slots.get(name)).copied().unwrap_or(0)
    }

    pub(crate) fn set_slot(&mut self, id: EntityId, name: &str, bytes: usize) {
        let held = self.entities.entry(id).or_default();
        let old = held.slots.insert(name.to_string(), bytes).unwrap_or(0);
        self.total = self.total - old + bytes;
    }

    pub(crate) fn clear_slot(&mut self, id: EntityId, name: &str) {
        if let Some(old) = self.entities.get_mut(&id).and_then(|h| h.slots.remove(name)) {
            self.total -= old;
        }
    }

    /// Counts `bytes` for entity `id` itself.
    pub(crate) fn add_entity(&mut self, id: EntityId, bytes: usize) {
        self.entities.entry(id).or_default().own += bytes;
        self.total += bytes;
    }

    /// Credits entities with all their property slots.
    pub(crate) fn remove_entities(&mut self, ids: &[EntityId]) {
        for id in ids {
            if let Some(held) = self.entities.remove(id) {
                self.total -= held.own + held.slots.values().sum::<usize>();
            }
        }
    }

    /// Counts `bytes` of assets or spawn arguments.
    pub(crate) fn add_other(&mut self, bytes: usize) {
        self.other += bytes;
        self.total += bytes;
    }

    /// Credits `bytes` of spawn arguments (never more than was counted).
    pub(crate) fn remove_other(&mut self, bytes: usize) {
        self.other -= bytes.min(self.other);
        self.total -= bytes.min(self.total);
    }
}

#[cfg(test)]
mod tests {
    use glam::{Vec2, Vec3, Vec4};

    use super::*;

    #[test]
    fn optional_attributes_count_at_their_own_size() {
        let mut mesh = Mesh {
            positions: vec![Vec3::ZERO; 3],
            normals: vec![Vec3::Z; 3],
            uvs: vec![Vec2::ZERO; 3],
            tangents: Vec::new(),
            indices: vec![0, 1, 2],
            optional: OptionalAttributes::default(),
        };
        let plain = mesh_bytes(&mesh);
        assert_eq!(plain, 3 * 48 + 3 * 4);
        mesh.optional.colors = Some(vec![Vec4::ONE; 3]);
        assert_eq!(mesh_bytes(&mesh), plain + 3 * 16, "colours are four floats a vertex");
        mesh.optional.uv1 = Some(vec![Vec2::ZERO; 3]);
        assert_eq!(mesh_bytes(&mesh), plain + 3 * 16 + 3 * 8);
    }

    #[test]
    fn a_write_is_refused_only_when_it_grows_past_the_limit() {
        let id = EntityId(7);
        let mut outside = Outside::default();
        outside.set_slot(id, "a", 600);
        assert_eq!(outside.check(1000, 300, 0, 200), Err(Refused { lua_bytes: 300, outside: 600 }));
        // Replacing the slot's 600 bytes by 650 fits where adding 650 would not.
        assert_eq!(outside.check(1000, 300, 600, 650), Ok(()));
        // Shrinking is never refused, even past the limit.
        assert_eq!(outside.check(100, 300, 600, 10), Ok(()));
        assert_eq!(outside.room(1000, 300), 100);
        outside.add_entity(id, 50);
        outside.remove_entities(&[id]);
        assert_eq!(outside.total(), 0);
        outside.add_other(10);
        outside.remove_other(20);
        assert_eq!(outside.total(), 0);
    }
}
