//! The `relief` table: entity builders taking tables of named arguments, assets, lookup and
//! threads. Units: radians, linear colours, scene units, seconds. The classes (`class.rs`) build on
//! these builders, so they are added to the table by the state's maker in `script.rs`, not here.

use std::collections::HashMap;

use glam::Vec3;
use mlua::{Function, Lua, MultiValue, Table, Value as LuaValue, Variadic};
use relief_core::Material;
use relief_core::property::{MaterialId, Value, ValueType};
use relief_core::world::{EntityId, EntityKind, World, props};

use crate::assets;
use crate::charge;
use crate::convert::{from_lua, type_name};
use crate::entity::{self, entity_arg, push_entity};
use crate::error::where_error;
use crate::handle::{MaterialHandle, MeshHandle};
use crate::math::Math;
use crate::state::shared;
use crate::thread::{self, NewState};

const COMMON: &[&str] = &["name", "parent", "position", "rotation", "scale", "visible"];
const LIGHT_COMMON: &[&str] = &["color", "intensity", "ambient"];

/// Which builder is running: its Lua name and the fields it takes beyond [`COMMON`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Builder {
    pub who: &'static str,
    pub kind: EntityKind,
    /// For lights: the fixed type, or `None` to read `type =` (the `relief.Light` class).
    pub light_type: Option<&'static str>,
    pub fields: &'static [&'static str],
}

pub(crate) const ENTITY: Builder =
    Builder { who: "relief.entity", kind: EntityKind::Entity, light_type: None, fields: &[] };
pub(crate) const MODEL: Builder =
    Builder { who: "relief.model", kind: EntityKind::Model, light_type: None, fields: &["mesh", "material"] };
pub(crate) const CAMERA: Builder = Builder {
    who: "relief.camera",
    kind: EntityKind::Camera,
    light_type: None,
    fields: &["target", "fov", "near", "far", "ortho_height", "active"],
};
const POINT: Builder =
    Builder { who: "relief.point_light", kind: EntityKind::Light, light_type: Some("point"), fields: &["attenuation"] };
const DIRECTIONAL: Builder = Builder {
    who: "relief.directional_light",
    kind: EntityKind::Light,
    light_type: Some("directional"),
    fields: &["direction"],
};
const SPOT: Builder = Builder {
    who: "relief.spot_light",
    kind: EntityKind::Light,
    light_type: Some("spot"),
    fields: &["direction", "attenuation", "inner_angle", "outer_angle"],
};
pub(crate) const LIGHT: Builder = Builder {
    who: "relief.Light",
    kind: EntityKind::Light,
    light_type: None,
    fields: &["type", "direction", "attenuation", "inner_angle", "outer_angle"],
};

struct Args<'a> {
    lua: &'a Lua,
    who: &'static str,
    map: HashMap<String, LuaValue>,
}

impl Args<'_> {
    fn err(&self, m: impl std::fmt::Display) -> mlua::Error {
        where_error(self.lua, format!("{}: {m}", self.who))
    }

    fn get(&self, key: &str) -> Option<&LuaValue> {
        self.map.get(key).filter(|v| !v.is_nil())
    }

    fn vec3(&self, key: &str) -> mlua::Result<Option<Vec3>> {
        match self.get(key) {
            None => Ok(None),
            Some(v) => match Math::of(v) {
                Some(Math::V3(v)) => Ok(Some(v)),
                _ => Err(self.err(format!("`{key}` must be a vec3, not a {}", type_name(v)))),
            },
        }
    }

    fn number(&self, key: &str) -> mlua::Result<Option<f32>> {
        match self.get(key) {
            None => Ok(None),
            Some(LuaValue::Integer(i)) => Ok(Some(*i as f32)),
            Some(LuaValue::Number(n)) if n.is_finite() => Ok(Some(*n as f32)),
            Some(v) => Err(self.err(format!("`{key}` must be a finite number, not a {}", type_name(v)))),
        }
    }

    fn string(&self, key: &str) -> mlua::Result<Option<String>> {
        match self.get(key) {
            None => Ok(None),
            Some(LuaValue::String(s)) => Ok(Some(s.to_string_lossy())),
            Some(v) => Err(self.err(format!("`{key}` must be a string, not a {}", type_name(v)))),
        }
    }

    fn boolean(&self, key: &str) -> mlua::Result<Option<bool>> {
        match self.get(key) {
            None => Ok(None),
            Some(LuaValue::Boolean(b)) => Ok(Some(*b)),
            Some(v) => Err(self.err(format!("`{key}` must be true or false, not a {}", type_name(v)))),
        }
    }

    /// A property value converted as a write to a property of type `ty` would be.
    fn typed(&self, key: &str, ty: ValueType) -> mlua::Result<Option<Value>> {
        let Some(v) = self.get(key) else { return Ok(None) };
        match from_lua(v, Some(ty)) {
            Ok(Some(value)) if value.value_type() == ty => Ok(Some(value)),
            Ok(Some(Value::Int(i))) if ty == ValueType::Float => Ok(Some(Value::Float(i as f32))),
            Err(e) => Err(self.err(format!("`{key}`: {e}"))),
            _ => Err(self.err(format!("`{key}` must be a {ty}, not a {}", type_name(v)))),
        }
    }
}

fn default_material(lua: &Lua, world: &World) -> mlua::Result<MaterialId> {
    let shared = shared(lua)?;
    let mut slot = shared.default_material.lock().unwrap_or_else(|e| e.into_inner());
    Ok(*slot.get_or_insert_with(|| world.add_material(Material::default())))
}

/// Creates an entity from a table of named arguments. With `strict`, unknown names are an error
/// (a typo should not pass silently); classes pass the rest on to `init`.
pub(crate) fn build(lua: &Lua, b: Builder, args: Option<&Table>, strict: bool) -> mlua::Result<EntityId> {
    let mut map = HashMap::new();
    if let Some(t) = args {
        for pair in t.pairs::<LuaValue, LuaValue>() {
            let (k, v) = pair?;
            match k {
                LuaValue::String(s) => {
                    map.insert(s.to_string_lossy(), v);
                }
                other if strict => {
                    return Err(where_error(
                        lua,
                        format!("{}: takes a table of named fields, not a {} key", b.who, type_name(&other)),
                    ));
                }
                _ => {}
            }
        }
    }
    let a = Args { lua, who: b.who, map };
    let light_fields: &[&str] = if b.kind == EntityKind::Light { LIGHT_COMMON } else { &[] };
    if strict {
        let mut unknown: Vec<&String> = a
            .map
            .keys()
            .filter(|k| ![COMMON, light_fields, b.fields].iter().any(|set| set.contains(&k.as_str())))
            .collect();
        unknown.sort();
        if let Some(k) = unknown.first() {
            let mut known: Vec<&str> = [COMMON, light_fields, b.fields].concat();
            known.sort_unstable();
            return Err(a.err(format!("unknown field `{k}`; it takes: {}", known.join(", "))));
        }
    }

    let world = shared(lua)?.world.clone();
    let w = |e: relief_core::world::WorldError| a.err(e);
    let parent = match a.get("parent") {
        Some(p) => entity_arg(lua, p, &format!("{}: `parent`", b.who))?,
        None => world.root(),
    };
    let name = a.string("name")?.unwrap_or_else(|| b.kind.name().to_string());
    let position = a.vec3("position")?;
    charge::reserve_entity(lua, &name)?;
    let id = match b.kind {
        EntityKind::Entity => world.spawn(parent, EntityKind::Entity, &name).map_err(w)?,
        EntityKind::Model => {
            let mesh = match a.get("mesh") {
                Some(LuaValue::UserData(ud)) if ud.is::<MeshHandle>() => ud.borrow::<MeshHandle>()?.0,
                Some(v) => {
                    return Err(a.err(format!("`mesh` must be a mesh (relief.mesh.cube() …), not a {}", type_name(v))));
                }
                None if strict => return Err(a.err("`mesh` is required (for example mesh = relief.mesh.cube(1))")),
                None => return Err(a.err("`mesh` is required: pass mesh = relief.mesh.cube(1) to new")),
            };
            let material = match a.get("material") {
                Some(LuaValue::UserData(ud)) if ud.is::<MaterialHandle>() => ud.borrow::<MaterialHandle>()?.0,
                Some(v) => {
                    return Err(
                        a.err(format!("`material` must be a material (relief.material{{…}}), not a {}", type_name(v)))
                    );
                }
                None => default_material(lua, &world)?,
            };
            world.spawn_model(parent, &name, mesh, material).map_err(w)?
        }
        EntityKind::Camera => {
            let position = position.unwrap_or(Vec3::new(0.0, 0.0, 5.0));
            let target = a.vec3("target")?.unwrap_or(Vec3::ZERO);
            let fov = a.number("fov")?.unwrap_or(0.8);
            if !(0.01..=3.1).contains(&fov) {
                return Err(a.err(format!("`fov` is {fov} radians; it must be between 0.01 and 3.1")));
            }
            let id = world.spawn_camera(parent, &name, position, target, fov).map_err(w)?;
            for key in ["near", "far", "ortho_height"] {
                if let Some(v) = a.number(key)? {
                    if v <= 0.0 {
                        return Err(a.err(format!("`{key}` must be greater than 0")));
                    }
                    world.set(id, key, Value::Float(v)).map_err(w)?;
                }
            }
            if a.boolean("active")?.unwrap_or(false) {
                world.set_active_camera(id).map_err(w)?;
            }
            id
        }
        EntityKind::Light => {
            let ty = match b.light_type {
                Some(t) => t.to_string(),
                None => a.string("type")?.unwrap_or_else(|| "point".into()),
            };
            let color = match a.typed("color", ValueType::Color)? {
                Some(Value::Color(c)) => c.truncate(),
                _ => Vec3::ONE,
            };
            let pos = position.unwrap_or(Vec3::ZERO);
            let id = match ty.as_str() {
                "point" => world.spawn_point_light(parent, &name, pos, color).map_err(w)?,
                "directional" => {
                    let d = a.vec3("direction")?.unwrap_or(Vec3::NEG_Y);
                    world.spawn_directional_light(parent, &name, d, color).map_err(w)?
                }
                "spot" => {
                    let d = a.vec3("direction")?.unwrap_or(Vec3::NEG_Z);
                    world.spawn_spot_light(parent, &name, pos, d, color).map_err(w)?
                }
                other => return Err(a.err(format!("light `type` \"{other}\" is not one of: point, directional, spot"))),
            };
            for key in [props::INTENSITY, props::AMBIENT, props::INNER_ANGLE, props::OUTER_ANGLE] {
                if let Some(v) = a.typed(key, ValueType::Float)? {
                    world.set(id, key, v).map_err(w)?;
                }
            }
            if let Some(v) = a.typed(props::ATTENUATION, ValueType::Vec3)? {
                world.set(id, props::ATTENUATION, v).map_err(w)?;
            }
            id
        }
    };
    charge::spawned(lua, id, &name)?;
    if let Some(p) = position {
        world.set(id, props::POSITION, Value::Vec3(p)).map_err(w)?;
    }
    if let Some(r) = a.get("rotation") {
        match Math::of(r) {
            Some(Math::Q(q)) => world.set(id, props::ROTATION, Value::Quat(q.normalize())).map_err(w)?,
            _ => return Err(a.err(format!("`rotation` must be a quat, not a {}", type_name(r)))),
        };
    }
    match a.get("scale").map(Math::of) {
        None => {}
        Some(Some(Math::V3(s))) => {
            world.set(id, props::SCALE, Value::Vec3(s)).map_err(w)?;
        }
        Some(Some(Math::Num(s))) => {
            world.set(id, props::SCALE, Value::Vec3(Vec3::splat(s))).map_err(w)?;
        }
        Some(_) => return Err(a.err("`scale` must be a vec3 or a number")),
    }
    if let Some(v) = a.boolean("visible")? {
        world.set(id, props::VISIBLE, Value::Bool(v)).map_err(w)?;
    }
    Ok(id)
}

fn builder(lua: &Lua, b: Builder) -> mlua::Result<mlua::Function> {
    lua.create_function(move |lua, args: LuaValue| {
        let args = match args {
            LuaValue::Table(t) => Some(t),
            LuaValue::Nil => None,
            other => {
                return Err(where_error(
                    lua,
                    format!("{} takes a table of named fields ({}{{…}}), not a {}", b.who, b.who, type_name(&other)),
                ));
            }
        };
        let id = build(lua, b, args.as_ref(), true)?;
        push_entity(lua, id)
    })
}

/// Builds the `relief` table of a state (everything but the classes, which build on this module's
/// builders) and returns it with the entity methods table the classes extend. `new_lua` makes the
/// states of spawned threads.
pub(crate) fn install(lua: &Lua, new_lua: NewState) -> mlua::Result<(Table, Table)> {
    let methods = entity::install(lua)?;
    let world = shared(lua)?.world.clone();
    let relief = lua.create_table()?;
    relief.set("root", push_entity(lua, world.root())?)?;
    relief.set("entity", builder(lua, ENTITY)?)?;
    relief.set("model", builder(lua, MODEL)?)?;
    relief.set("camera", builder(lua, CAMERA)?)?;
    relief.set("point_light", builder(lua, POINT)?)?;
    relief.set("directional_light", builder(lua, DIRECTIONAL)?)?;
    relief.set("spot_light", builder(lua, SPOT)?)?;
    relief.set("mesh", assets::mesh_table(lua)?)?;
    relief.set("texture", assets::texture_table(lua)?)?;
    relief.set("shader", assets::shader_table(lua)?)?;
    relief.set("material", lua.create_function(|lua, args: Option<Table>| assets::create_material(lua, args))?)?;
    relief.set(
        "atomic",
        lua.create_function(|lua, (f, args): (Function, Variadic<LuaValue>)| {
            let world = shared(lua)?.world.clone();
            world
                .batch(|_| f.call::<MultiValue>(MultiValue::from_iter(args)))
                .map_err(|e| where_error(lua, format!("relief.atomic: {e}")))?
        })?,
    )?;
    relief.set(
        "find",
        lua.create_function(|lua, name: String| {
            let world = shared(lua)?.world.clone();
            let found = world.depth_first().into_iter().find(|&id| world.name(id).is_ok_and(|n| n == name));
            match found {
                Some(id) => Ok(LuaValue::UserData(push_entity(lua, id)?)),
                None => Ok(LuaValue::Nil),
            }
        })?,
    )?;
    relief.set(
        "load_model",
        lua.create_function(|lua, (path, parent): (LuaValue, Option<LuaValue>)| {
            let LuaValue::String(path) = path else {
                return Err(where_error(lua, "relief.load_model needs a path (a string)"));
            };
            let parent = match parent {
                None | Some(LuaValue::Nil) => None,
                Some(p) => Some(entity_arg(lua, &p, "relief.load_model(path, parent): parent")?),
            };
            assets::load_model(lua, &path.to_string_lossy(), parent)
        })?,
    )?;
    relief.set(
        "set_active_camera",
        lua.create_function(|lua, cam: LuaValue| {
            let id = entity_arg(lua, &cam, "relief.set_active_camera(camera): camera")?;
            shared(lua)?.world.set_active_camera(id).map_err(|e| where_error(lua, e))
        })?,
    )?;
    thread::install(lua, &relief, new_lua)?;
    Ok((relief, methods))
}
