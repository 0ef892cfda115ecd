//! Property values to Lua and back. Writes take the stored type as a hint, so the conversions a
//! script expects happen here (an integer into a float property, an `rgb` into a vec3 colour) and
//! everything else is the property store's typed error.

use glam::{Mat3, Mat4};
use mlua::{Lua, Value as LuaValue};
use relief_core::property::{Value, ValueType};

use crate::handle::{EntityHandle, MaterialHandle, MeshHandle, TextureHandle};
use crate::math::{LColor, LMat4, LQuat, LVec2, LVec3, LVec4, Math};

pub(crate) fn to_lua(lua: &Lua, value: &Value) -> mlua::Result<LuaValue> {
    Ok(match value {
        Value::Bool(b) => LuaValue::Boolean(*b),
        Value::Int(i) => LuaValue::Integer(*i),
        Value::Float(f) => LuaValue::Number(*f as f64),
        Value::Vec2(v) => LuaValue::UserData(lua.create_userdata(LVec2(*v))?),
        Value::Vec3(v) => LuaValue::UserData(lua.create_userdata(LVec3(*v))?),
        Value::Vec4(v) => LuaValue::UserData(lua.create_userdata(LVec4(*v))?),
        Value::Quat(q) => LuaValue::UserData(lua.create_userdata(LQuat(*q))?),
        Value::Mat3(m) => LuaValue::UserData(lua.create_userdata(LMat4(Mat4::from_mat3(*m)))?),
        Value::Mat4(m) => LuaValue::UserData(lua.create_userdata(LMat4(*m))?),
        Value::String(s) => LuaValue::String(lua.create_string(s.as_bytes())?),
        Value::Color(c) => LuaValue::UserData(lua.create_userdata(LColor(*c))?),
        Value::Mesh(id) => LuaValue::UserData(lua.create_userdata(MeshHandle(*id))?),
        Value::Material(id) => LuaValue::UserData(lua.create_userdata(MaterialHandle(*id))?),
        Value::Texture(id) => LuaValue::UserData(lua.create_userdata(TextureHandle(*id))?),
    })
}

/// The property value a Lua value stands for; `Ok(None)` when it is not one at all (a function, a
/// table, an entity), `Err` when it is one but cannot be used (a string that is not UTF-8).
pub(crate) fn from_lua(value: &LuaValue, hint: Option<ValueType>) -> Result<Option<Value>, String> {
    let v = match value {
        LuaValue::Boolean(b) => Value::Bool(*b),
        LuaValue::Integer(i) => match hint {
            Some(ValueType::Float) => Value::Float(*i as f32),
            _ => Value::Int(*i),
        },
        LuaValue::Number(n) => {
            let f = *n as f32;
            if !f.is_finite() {
                return Err(format!("{n} is not a finite number"));
            }
            Value::Float(f)
        }
        LuaValue::String(s) => match s.to_str() {
            Ok(s) => Value::String(s.as_ref().into()),
            Err(_) => return Err("the string is not valid UTF-8".into()),
        },
        LuaValue::UserData(ud) => {
            if let Ok(m) = ud.borrow::<MeshHandle>() {
                Value::Mesh(m.0)
            } else if let Ok(m) = ud.borrow::<MaterialHandle>() {
                Value::Material(m.0)
            } else if let Ok(t) = ud.borrow::<TextureHandle>() {
                Value::Texture(t.0)
            } else {
                match Math::of(value) {
                    Some(Math::V2(v)) => Value::Vec2(v),
                    Some(Math::V3(v)) => match hint {
                        Some(ValueType::Color) => Value::Color(v.extend(1.0)),
                        _ => Value::Vec3(v),
                    },
                    Some(Math::V4(v)) => match hint {
                        Some(ValueType::Color) => Value::Color(v),
                        _ => Value::Vec4(v),
                    },
                    Some(Math::C(c)) => match hint {
                        Some(ValueType::Vec3) => Value::Vec3(c.truncate()),
                        Some(ValueType::Vec4) => Value::Vec4(c),
                        _ => Value::Color(c),
                    },
                    Some(Math::Q(q)) => Value::Quat(q),
                    Some(Math::M4(m)) => match hint {
                        Some(ValueType::Mat3) => Value::Mat3(Mat3::from_mat4(m)),
                        _ => Value::Mat4(m),
                    },
                    Some(Math::Num(_)) | None => return Ok(None),
                }
            }
        }
        _ => return Ok(None),
    };
    Ok(Some(v))
}

/// What a Lua value is called in messages: engine types by their own names.
pub(crate) fn type_name(value: &LuaValue) -> &'static str {
    if let LuaValue::UserData(ud) = value {
        if ud.is::<MeshHandle>() {
            return "mesh";
        }
        if ud.is::<MaterialHandle>() {
            return "material";
        }
        if ud.is::<TextureHandle>() {
            return "texture";
        }
        if ud.is::<EntityHandle>() {
            return "entity";
        }
        return match Math::of(value) {
            Some(Math::V2(_)) => "vec2",
            Some(Math::V3(_)) => "vec3",
            Some(Math::V4(_)) => "vec4",
            Some(Math::Q(_)) => "quat",
            Some(Math::M4(_)) => "mat4",
            Some(Math::C(_)) => "colour",
            _ => "userdata",
        };
    }
    match value {
        LuaValue::Integer(_) | LuaValue::Number(_) => "number",
        other => other.type_name(),
    }
}
