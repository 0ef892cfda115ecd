//! The userdata types that stand for world ids in Lua: meshes, materials, textures and entities.
//!
//! This module sits below every module that converts, names or creates these values, so `convert`
//! can recognise them without depending on the modules that give them their behaviour. Meshes and
//! textures have no fields, so their metatables are here; a material's fields (`m.diffuse`) live
//! in `assets` and an entity's in `entity`, because both read the world. It must not use any
//! other module of the crate.

use mlua::{MetaMethod, UserData, UserDataMethods, Value as LuaValue};
use relief_core::property::{MaterialId, MeshId, TextureId};
use relief_core::world::EntityId;

/// A mesh in the world's asset list (`relief.mesh.*`, a model's meshes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct MeshHandle(pub MeshId);

/// A material in the world's asset list, edited in place through its fields.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct MaterialHandle(pub MaterialId);

/// A texture in the world's asset list (`relief.texture.*`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct TextureHandle(pub TextureId);

/// An entity of the world; one userdata per entity and Lua state (cached by `entity`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct EntityHandle(pub EntityId);

impl UserData for MeshHandle {
    fn add_methods<M: UserDataMethods<Self>>(methods: &mut M) {
        methods.add_meta_method(MetaMethod::ToString, |_, m, ()| Ok(format!("mesh#{}", m.0.0)));
        methods.add_meta_method(MetaMethod::Eq, |_, m, o: LuaValue| Ok(is_same::<MeshHandle>(&o, *m)));
    }
}

impl UserData for TextureHandle {
    fn add_methods<M: UserDataMethods<Self>>(methods: &mut M) {
        methods.add_meta_method(MetaMethod::ToString, |_, t, ()| Ok(format!("texture#{}", t.0.0)));
        methods.add_meta_method(MetaMethod::Eq, |_, t, o: LuaValue| Ok(is_same::<TextureHandle>(&o, *t)));
    }
}

/// `__eq` of a handle: `other` is a handle of the same type with the same id.
pub(crate) fn is_same<T: 'static + PartialEq + Copy>(other: &LuaValue, this: T) -> bool {
    matches!(other, LuaValue::UserData(ud) if ud.borrow::<T>().is_ok_and(|o| *o == this))
}
