//! Entities as Lua values. One userdata per entity and Lua state (cached weakly), so entities
//! compare and key tables by identity. Reading a field looks, in order, at the instance's own Lua
//! values and its class chain (for instances of `relief.class` classes), then the entity methods
//! and fields (`id name kind`), then the entity's properties. Writing sets a property, except that
//! Lua-only values (functions, tables, entities) assigned to a class instance stay in its table.

use glam::{Quat, Vec3};
use mlua::{AnyUserData, Lua, MetaMethod, Table, UserData, UserDataMethods, Value as LuaValue};
use relief_core::property::{RenderMask, ValueType};
use relief_core::world::{EntityId, World, props, rotation_towards};

use crate::charge;
use crate::convert::{from_lua, to_lua, type_name};
use crate::error::where_error;
use crate::handle::EntityHandle;
use crate::math::{LVec3, Math};
use crate::state::shared;

const CACHE: &str = "relief.entities";
const INSTANCES: &str = "relief.instances";
const METHODS: &str = "relief.entity_methods";

/// The Lua value of an entity, the same userdata each time within one state.
pub(crate) fn push_entity(lua: &Lua, id: EntityId) -> mlua::Result<AnyUserData> {
    let cache: Table = lua.named_registry_value(CACHE)?;
    if let Some(ud) = cache.raw_get::<Option<AnyUserData>>(id.0)? {
        return Ok(ud);
    }
    let ud = lua.create_userdata(EntityHandle(id))?;
    cache.raw_set(id.0, &ud)?;
    Ok(ud)
}

/// The class-instance record `{class = …, fields = {…}}` of an entity, if it is one.
pub(crate) fn instance(lua: &Lua, id: EntityId) -> mlua::Result<Option<Table>> {
    lua.named_registry_value::<Table>(INSTANCES)?.raw_get(id.0)
}

pub(crate) fn register_instance(lua: &Lua, id: EntityId, class: &Table) -> mlua::Result<()> {
    let record = lua.create_table()?;
    record.raw_set("class", class)?;
    record.raw_set("fields", lua.create_table()?)?;
    lua.named_registry_value::<Table>(INSTANCES)?.raw_set(id.0, record)
}

/// Entities with a class-instance record in this state, in no particular order.
pub(crate) fn instance_ids(lua: &Lua) -> mlua::Result<Vec<EntityId>> {
    let mut out = Vec::new();
    for pair in lua.named_registry_value::<Table>(INSTANCES)?.pairs::<u64, LuaValue>() {
        out.push(EntityId(pair?.0));
    }
    Ok(out)
}

/// An entity argument, with a message naming what was passed instead.
pub(crate) fn entity_arg(lua: &Lua, value: &LuaValue, what: &str) -> mlua::Result<EntityId> {
    if let LuaValue::UserData(ud) = value
        && let Ok(e) = ud.borrow::<EntityHandle>()
    {
        return Ok(e.0);
    }
    Err(where_error(lua, format!("{what} must be an entity, not a {}", type_name(value))))
}

fn world(lua: &Lua) -> mlua::Result<World> {
    Ok(shared(lua)?.world.clone())
}

/// Looks `key` up in an instance's fields, then its class chain (classes inherit through their
/// metatables' `__index`, so a plain `get` walks the chain).
fn instance_lookup(record: &Table, key: &LuaValue) -> mlua::Result<LuaValue> {
    let fields: Table = record.raw_get("fields")?;
    let v: LuaValue = fields.raw_get(key)?;
    if !v.is_nil() {
        return Ok(v);
    }
    let class: Table = record.raw_get("class")?;
    class.get(key)
}

fn index(lua: &Lua, id: EntityId, key: LuaValue) -> mlua::Result<LuaValue> {
    if let Some(record) = instance(lua, id)? {
        let v = instance_lookup(&record, &key)?;
        if !v.is_nil() {
            return Ok(v);
        }
    }
    let LuaValue::String(name) = &key else {
        return Ok(LuaValue::Nil);
    };
    let name = name.to_string_lossy();
    let methods: Table = lua.named_registry_value(METHODS)?;
    let m: LuaValue = methods.raw_get(name.as_str())?;
    if !m.is_nil() {
        return Ok(m);
    }
    let world = world(lua)?;
    let gone = |e| where_error(lua, e);
    match name.as_str() {
        "id" => return Ok(LuaValue::Integer(id.0 as i64)),
        "name" => return Ok(LuaValue::String(lua.create_string(world.name(id).map_err(gone)?)?)),
        "kind" => return Ok(LuaValue::String(lua.create_string(world.kind(id).map_err(gone)?.name())?)),
        _ => {}
    }
    match world.with_properties(id, |p| p.get(&name).cloned()).map_err(gone)? {
        Some(v) => to_lua(lua, &v),
        None => Ok(LuaValue::Nil),
    }
}

/// Writes a property (or, for class instances, a Lua-only value) on an entity.
pub(crate) fn assign(lua: &Lua, id: EntityId, name: &str, value: LuaValue) -> mlua::Result<()> {
    if matches!(name, "id" | "name" | "kind") {
        return Err(where_error(lua, format!("`{name}` of an entity is read-only")));
    }
    let world = world(lua)?;
    let record = instance(lua, id)?;
    if let Some(record) = &record {
        let fields: Table = record.raw_get("fields")?;
        let is_lua_only = from_lua(&value, None).ok().flatten().is_none() && !value.is_nil();
        if is_lua_only || !fields.raw_get::<LuaValue>(name)?.is_nil() {
            return fields.raw_set(name, value);
        }
    }
    if value.is_nil() {
        world.remove_property(id, name).map_err(|e| where_error(lua, e))?;
        return charge::remove_property(lua, id, name);
    }
    let hint: Option<ValueType> =
        world.with_properties(id, |p| p.get(name).map(|v| v.value_type())).map_err(|e| where_error(lua, e))?;
    let converted = from_lua(&value, hint).map_err(|e| where_error(lua, format!("property `{name}`: {e}")))?;
    let Some(v) = converted else {
        let why = if record.is_some() {
            "".to_string()
        } else {
            "; only instances of a relief.class keep Lua values such as functions and tables".to_string()
        };
        return Err(where_error(
            lua,
            format!(
                "cannot store a {} in property `{name}`: properties hold booleans, numbers, strings, vectors, quats, matrices, colours, meshes, materials and textures{why}",
                type_name(&value)
            ),
        ));
    };
    charge::write_property(lua, id, name, &v, || world.set(id, name, v.clone()).map_err(|e| where_error(lua, e)))?;
    Ok(())
}

impl UserData for EntityHandle {
    fn add_methods<M: UserDataMethods<Self>>(methods: &mut M) {
        methods.add_meta_method(MetaMethod::Index, |lua, e, key: LuaValue| index(lua, e.0, key));
        methods.add_meta_method(MetaMethod::NewIndex, |lua, e, (key, value): (LuaValue, LuaValue)| match key {
            LuaValue::String(k) => assign(lua, e.0, &k.to_string_lossy(), value),
            other => Err(where_error(lua, format!("entity fields are named by strings, not a {}", type_name(&other)))),
        });
        methods.add_meta_method(MetaMethod::Eq, |_, e, other: LuaValue| {
            Ok(matches!(&other, LuaValue::UserData(ud) if ud.borrow::<EntityHandle>().is_ok_and(|o| o.0 == e.0)))
        });
        methods.add_meta_method(MetaMethod::ToString, |lua, e, ()| {
            let world = world(lua)?;
            match (world.kind(e.0), world.name(e.0)) {
                (Ok(kind), Ok(name)) => Ok(format!("{}#{} \"{}\"", kind.name(), e.0.0, name)),
                _ => Ok(format!("entity#{} (removed)", e.0.0)),
            }
        });
    }
}

fn this(lua: &Lua, v: &LuaValue, method: &str) -> mlua::Result<EntityId> {
    entity_arg(lua, v, &format!("the receiver of :{method} (call it with a colon: e:{method}(…))"))
}

/// The rotation, in the parent's space, that turns local −Z of `id` towards a world point.
fn look_at_rotation(world: &World, id: EntityId, target_world: Vec3) -> Result<Quat, relief_core::world::WorldError> {
    let here = world.world_transform(id)?.transform_point3(Vec3::ZERO);
    let parent_rotation = match world.parent(id)? {
        Some(p) => {
            let (_, r, _) = world.world_transform(p)?.to_scale_rotation_translation();
            r
        }
        None => Quat::IDENTITY,
    };
    Ok((parent_rotation.inverse() * rotation_towards(target_world - here)).normalize())
}

fn mask_from(lua: &Lua, s: &str) -> mlua::Result<RenderMask> {
    Ok(match s {
        "forward" => RenderMask::FORWARD,
        "all" => RenderMask::ALL,
        "none" => RenderMask::NONE,
        // Once a mask that reached no pass: refused, so a property meant for a shader cannot
        // silently miss it.
        "deferred" => {
            return Err(where_error(
                lua,
                "render mask \"deferred\" reaches no pass: no deferred pass reads properties, and custom \
                 shaders are drawn by the forward pass in deferred frames too; use \"forward\"",
            ));
        }
        other => {
            return Err(where_error(lua, format!("render mask \"{other}\" is not one of: forward, all, none")));
        }
    })
}

/// Creates the entity-method table of a state.
pub(crate) fn install(lua: &Lua) -> mlua::Result<Table> {
    let cache = lua.create_table()?;
    let weak = lua.create_table()?;
    weak.set("__mode", "v")?;
    cache.set_metatable(Some(weak))?;
    lua.set_named_registry_value(CACHE, cache)?;
    lua.set_named_registry_value(INSTANCES, lua.create_table()?)?;

    let m = lua.create_table()?;
    m.set(
        "add_child",
        lua.create_function(|lua, (s, child): (LuaValue, LuaValue)| {
            let id = this(lua, &s, "add_child")?;
            let child = entity_arg(lua, &child, "e:add_child(child): child")?;
            world(lua)?.reparent(child, id).map_err(|e| where_error(lua, e))
        })?,
    )?;
    m.set(
        "children",
        lua.create_function(|lua, s: LuaValue| {
            let id = this(lua, &s, "children")?;
            let children = world(lua)?.children(id).map_err(|e| where_error(lua, e))?;
            let t = lua.create_table()?;
            for c in children {
                t.raw_push(push_entity(lua, c)?)?;
            }
            Ok(t)
        })?,
    )?;
    m.set(
        "parent",
        lua.create_function(|lua, s: LuaValue| {
            let id = this(lua, &s, "parent")?;
            match world(lua)?.parent(id).map_err(|e| where_error(lua, e))? {
                Some(p) => Ok(LuaValue::UserData(push_entity(lua, p)?)),
                None => Ok(LuaValue::Nil),
            }
        })?,
    )?;
    m.set(
        "remove",
        lua.create_function(|lua, s: LuaValue| {
            let id = this(lua, &s, "remove")?;
            let world = world(lua)?;
            let mut doomed = vec![id];
            let mut i = 0;
            while i < doomed.len() {
                doomed.extend(world.children(doomed[i]).unwrap_or_default());
                i += 1;
            }
            world.despawn(id).map_err(|e| where_error(lua, e))?;
            charge::despawned(lua, &doomed)?;
            let instances: Table = lua.named_registry_value(INSTANCES)?;
            for d in doomed {
                instances.raw_set(d.0, LuaValue::Nil)?;
            }
            Ok(())
        })?,
    )?;
    m.set(
        "look_at",
        lua.create_function(|lua, (s, target): (LuaValue, LuaValue)| {
            let id = this(lua, &s, "look_at")?;
            let world = world(lua)?;
            let point = match Math::of(&target) {
                Some(Math::V3(p)) => p,
                _ => {
                    let t = entity_arg(lua, &target, "e:look_at(target): target (a vec3 or an entity)")?;
                    world.world_transform(t).map_err(|e| where_error(lua, e))?.transform_point3(Vec3::ZERO)
                }
            };
            let r = look_at_rotation(&world, id, point).map_err(|e| where_error(lua, e))?;
            world.set(id, props::ROTATION, relief_core::property::Value::Quat(r)).map_err(|e| where_error(lua, e))?;
            Ok(())
        })?,
    )?;
    m.set(
        "set_mask",
        lua.create_function(|lua, (s, name, mask): (LuaValue, String, String)| {
            let id = this(lua, &s, "set_mask")?;
            let mask = mask_from(lua, &mask)?;
            world(lua)?
                .with_properties(id, |p| p.set_mask(&name, mask))
                .map_err(|e| where_error(lua, e))?
                .map_err(|e| where_error(lua, e))
        })?,
    )?;
    m.set(
        "properties",
        lua.create_function(|lua, s: LuaValue| {
            let id = this(lua, &s, "properties")?;
            let all = world(lua)?
                .with_properties(id, |p| {
                    p.list().into_iter().filter_map(|(n, _, _)| p.get(&n).cloned().map(|v| (n, v))).collect::<Vec<_>>()
                })
                .map_err(|e| where_error(lua, e))?;
            let t = lua.create_table()?;
            for (n, v) in all {
                t.raw_set(n, to_lua(lua, &v)?)?;
            }
            Ok(t)
        })?,
    )?;
    m.set(
        "get",
        lua.create_function(|lua, (s, name): (LuaValue, String)| {
            let id = this(lua, &s, "get")?;
            match world(lua)?.with_properties(id, |p| p.get(&name).cloned()).map_err(|e| where_error(lua, e))? {
                Some(v) => to_lua(lua, &v),
                None => Ok(LuaValue::Nil),
            }
        })?,
    )?;
    m.set(
        "set",
        lua.create_function(|lua, (s, name, value): (LuaValue, String, LuaValue)| {
            let id = this(lua, &s, "set")?;
            assign(lua, id, &name, value)
        })?,
    )?;
    m.set(
        "world_position",
        lua.create_function(|lua, s: LuaValue| {
            let id = this(lua, &s, "world_position")?;
            let m = world(lua)?.world_transform(id).map_err(|e| where_error(lua, e))?;
            Ok(LVec3(m.transform_point3(Vec3::ZERO)))
        })?,
    )?;
    m.set(
        "exists",
        lua.create_function(|lua, s: LuaValue| {
            let id = this(lua, &s, "exists")?;
            Ok(world(lua)?.exists(id))
        })?,
    )?;
    lua.set_named_registry_value(METHODS, &m)?;
    Ok(m)
}
