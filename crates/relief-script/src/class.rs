//! Lua classes over the engine's entity kinds (the thesis's scriptable classes). `relief.Entity`,
//! `relief.Model`, `relief.Camera` and `relief.Light` are class tables; `relief.class(Base)` makes a
//! subclass whose metatable's `__index` is `Base`, so lookups walk the chain and `Class.super`
//! names the base for explicit base calls. `Class.new{…}` (or `Class{…}`) spawns a real entity of
//! the chain's engine kind, records it as an instance, calls `init(self, args)` and starts
//! watching its properties for `on_property_changed`.

use mlua::{Function, Lua, Table, Value as LuaValue, Variadic};

use crate::api::{self, Builder};
use crate::entity::{instance, push_entity, register_instance};
use crate::error::where_error;
use crate::state::shared;

fn builder_for(kind: &str) -> Option<Builder> {
    Some(match kind {
        "entity" => api::ENTITY,
        "model" => api::MODEL,
        "camera" => api::CAMERA,
        "light" => api::LIGHT,
        _ => return None,
    })
}

fn instantiate(lua: &Lua, class: &Table, args: Option<Table>) -> mlua::Result<LuaValue> {
    let kind: String = class.get("__kind")?;
    let name: String = class.get::<Option<String>>("__name")?.unwrap_or_else(|| "class".into());
    let Some(mut b) = builder_for(&kind) else {
        return Err(where_error(lua, format!("{name}.new: the class has no engine kind (make it with relief.class)")));
    };
    b.who = "Class.new";
    let id = api::build(lua, b, args.as_ref(), false)?;
    register_instance(lua, id, class)?;
    let ud = push_entity(lua, id)?;
    if let Some(record) = instance(lua, id)? {
        let class: Table = record.raw_get("class")?;
        if let LuaValue::Function(init) = class.get::<LuaValue>("init")? {
            let args = match args {
                Some(t) => t,
                None => lua.create_table()?,
            };
            init.call::<()>((&ud, args))?;
        }
    }
    shared(lua)?.world.watch(id, true).map_err(|e| where_error(lua, e))?;
    Ok(LuaValue::UserData(ud))
}

/// `new` of one class: accepts `C.new{…}` and `C:new{…}`.
fn constructor(lua: &Lua, class: &Table) -> mlua::Result<Function> {
    let class = class.clone();
    lua.create_function(move |lua, args: Variadic<LuaValue>| {
        let mut it = args.into_iter();
        let mut first = it.next();
        if let Some(LuaValue::Table(t)) = &first
            && t.equals(&class)?
        {
            first = it.next();
        }
        let table = match first {
            Some(LuaValue::Table(t)) => Some(t),
            None | Some(LuaValue::Nil) => None,
            Some(other) => {
                return Err(where_error(
                    lua,
                    format!("Class.new takes a table of named fields, not a {}", crate::convert::type_name(&other)),
                ));
            }
        };
        instantiate(lua, &class, table)
    })
}

fn class_metatable(lua: &Lua, base: Option<&Table>) -> mlua::Result<Table> {
    let meta = lua.create_table()?;
    if let Some(base) = base {
        meta.set("__index", base)?;
    }
    meta.set(
        "__call",
        lua.create_function(|_, (class, args): (Table, Option<Table>)| {
            let new: Function = class.get("new")?;
            new.call::<LuaValue>(args)
        })?,
    )?;
    meta.set(
        "__tostring",
        lua.create_function(|_, class: Table| {
            Ok(format!("class {}", class.get::<Option<String>>("__name")?.unwrap_or_else(|| "?".into())))
        })?,
    )?;
    Ok(meta)
}

fn is_class(t: &Table) -> mlua::Result<bool> {
    Ok(t.get::<Option<String>>("__kind")?.is_some())
}

pub(crate) fn install(lua: &Lua, relief: &Table, entity_methods: &Table) -> mlua::Result<()> {
    let noop = lua.create_function(|_, _: Variadic<LuaValue>| Ok(()))?;
    let entity = lua.create_table()?;
    for pair in entity_methods.pairs::<LuaValue, LuaValue>() {
        let (k, v) = pair?;
        entity.raw_set(k, v)?;
    }
    entity.raw_set("__kind", "entity")?;
    entity.raw_set("__name", "Entity")?;
    entity.raw_set("update", &noop)?;
    entity.raw_set("on_property_changed", &noop)?;
    entity.raw_set("init", &noop)?;
    entity.raw_set("new", constructor(lua, &entity)?)?;
    entity.set_metatable(Some(class_metatable(lua, None)?))?;
    relief.set("Entity", &entity)?;
    for (name, kind) in [("Model", "model"), ("Camera", "camera"), ("Light", "light")] {
        let c = lua.create_table()?;
        c.raw_set("__kind", kind)?;
        c.raw_set("__name", name)?;
        c.raw_set("super", &entity)?;
        c.raw_set("new", constructor(lua, &c)?)?;
        c.set_metatable(Some(class_metatable(lua, Some(&entity))?))?;
        relief.set(name, c)?;
    }
    relief.set(
        "class",
        lua.create_function(|lua, (base, name): (LuaValue, Option<String>)| {
            let base = match base {
                LuaValue::Table(t) if is_class(&t)? => t,
                other => {
                    return Err(where_error(
                        lua,
                        format!(
                            "relief.class(base) needs a class (relief.Entity, relief.Model, relief.Camera, relief.Light or one made by relief.class), not a {}",
                            crate::convert::type_name(&other)
                        ),
                    ));
                }
            };
            let c = lua.create_table()?;
            c.raw_set("super", &base)?;
            let base_name: String = base.get::<Option<String>>("__name")?.unwrap_or_default();
            c.raw_set("__name", name.unwrap_or_else(|| format!("{base_name} subclass")))?;
            c.raw_set("new", constructor(lua, &c)?)?;
            c.set_metatable(Some(class_metatable(lua, Some(&base))?))?;
            Ok(c)
        })?,
    )?;
    Ok(())
}
