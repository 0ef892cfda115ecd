//! glam's types as Lua values: `vec2 vec3 vec4 quat mat4 rgb rgba`. Each is a copy: `p.x = 1` changes
//! `p`, never the entity it was read from (assign it back: `e.position = p`). Angles are radians,
//! colours linear RGB.

use glam::{EulerRot, Mat4, Quat, Vec2, Vec3, Vec4};
use mlua::{FromLua, Lua, MetaMethod, UserData, UserDataFields, UserDataMethods, Value as LuaValue, Variadic};

use crate::error::where_error;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LVec2(pub Vec2);
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LVec3(pub Vec3);
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LVec4(pub Vec4);
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LQuat(pub Quat);
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LMat4(pub Mat4);
/// Linear RGBA.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LColor(pub Vec4);

/// Any math value, for operators that mix types.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Math {
    Num(f32),
    V2(Vec2),
    V3(Vec3),
    V4(Vec4),
    Q(Quat),
    M4(Mat4),
    C(Vec4),
}

impl Math {
    pub(crate) fn of(v: &LuaValue) -> Option<Math> {
        match v {
            LuaValue::Integer(i) => Some(Math::Num(*i as f32)),
            LuaValue::Number(n) => Some(Math::Num(*n as f32)),
            LuaValue::UserData(ud) => {
                if let Ok(v) = ud.borrow::<LVec3>() {
                    Some(Math::V3(v.0))
                } else if let Ok(v) = ud.borrow::<LVec2>() {
                    Some(Math::V2(v.0))
                } else if let Ok(v) = ud.borrow::<LVec4>() {
                    Some(Math::V4(v.0))
                } else if let Ok(v) = ud.borrow::<LQuat>() {
                    Some(Math::Q(v.0))
                } else if let Ok(v) = ud.borrow::<LMat4>() {
                    Some(Math::M4(v.0))
                } else if let Ok(v) = ud.borrow::<LColor>() {
                    Some(Math::C(v.0))
                } else {
                    None
                }
            }
            _ => None,
        }
    }

    fn name(&self) -> &'static str {
        match self {
            Math::Num(_) => "number",
            Math::V2(_) => "vec2",
            Math::V3(_) => "vec3",
            Math::V4(_) => "vec4",
            Math::Q(_) => "quat",
            Math::M4(_) => "mat4",
            Math::C(_) => "colour",
        }
    }

    pub(crate) fn into_lua(self, lua: &Lua) -> mlua::Result<LuaValue> {
        Ok(match self {
            Math::Num(n) => LuaValue::Number(n as f64),
            Math::V2(v) => LuaValue::UserData(lua.create_userdata(LVec2(v))?),
            Math::V3(v) => LuaValue::UserData(lua.create_userdata(LVec3(v))?),
            Math::V4(v) => LuaValue::UserData(lua.create_userdata(LVec4(v))?),
            Math::Q(v) => LuaValue::UserData(lua.create_userdata(LQuat(v))?),
            Math::M4(v) => LuaValue::UserData(lua.create_userdata(LMat4(v))?),
            Math::C(v) => LuaValue::UserData(lua.create_userdata(LColor(v))?),
        })
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Op {
    Add,
    Sub,
    Mul,
    Div,
}

impl Op {
    fn verb(self) -> &'static str {
        match self {
            Op::Add => "add",
            Op::Sub => "subtract",
            Op::Mul => "multiply",
            Op::Div => "divide",
        }
    }
}

fn apply(op: Op, a: Math, b: Math) -> Option<Math> {
    use Math::*;
    macro_rules! same {
        ($a:expr, $b:expr, $wrap:ident) => {
            match op {
                Op::Add => Some($wrap($a + $b)),
                Op::Sub => Some($wrap($a - $b)),
                Op::Mul => Some($wrap($a * $b)),
                Op::Div => Some($wrap($a / $b)),
            }
        };
    }
    macro_rules! scaled {
        ($v:expr, $s:expr, $wrap:ident, $vec_first:expr) => {
            match op {
                Op::Mul => Some($wrap($v * $s)),
                Op::Div if $vec_first => Some($wrap($v / $s)),
                _ => None,
            }
        };
    }
    match (a, b) {
        (Num(x), Num(y)) => same!(x, y, Num),
        (V2(x), V2(y)) => same!(x, y, V2),
        (V3(x), V3(y)) => same!(x, y, V3),
        (V4(x), V4(y)) => same!(x, y, V4),
        (C(x), C(y)) => same!(x, y, C),
        (V2(v), Num(s)) => scaled!(v, s, V2, true),
        (Num(s), V2(v)) => scaled!(v, s, V2, false),
        (V3(v), Num(s)) => scaled!(v, s, V3, true),
        (Num(s), V3(v)) => scaled!(v, s, V3, false),
        (V4(v), Num(s)) => scaled!(v, s, V4, true),
        (Num(s), V4(v)) => scaled!(v, s, V4, false),
        (C(v), Num(s)) => scaled!(v, s, C, true),
        (Num(s), C(v)) => scaled!(v, s, C, false),
        (Q(x), Q(y)) if op == Op::Mul => Some(Q(x * y)),
        (Q(q), V3(v)) if op == Op::Mul => Some(V3(q * v)),
        (M4(x), M4(y)) if op == Op::Mul => Some(M4(x * y)),
        (M4(m), V4(v)) if op == Op::Mul => Some(V4(m * v)),
        _ => None,
    }
}

fn arith(lua: &Lua, op: Op, a: LuaValue, b: LuaValue) -> mlua::Result<LuaValue> {
    let (Some(x), Some(y)) = (Math::of(&a), Math::of(&b)) else {
        return Err(where_error(lua, format!("cannot {} a {} and a {}", op.verb(), a.type_name(), b.type_name())));
    };
    match apply(op, x, y) {
        Some(r) => r.into_lua(lua),
        None => Err(where_error(lua, format!("cannot {} a {} and a {}", op.verb(), x.name(), y.name()))),
    }
}

/// Unknown fields are errors at the caller's line (mlua's own message has no location).
fn add_strict_fields<T: UserData, M: UserDataMethods<T>>(methods: &mut M, name: &'static str) {
    methods.add_meta_function(MetaMethod::Index, move |lua, (_, key): (LuaValue, LuaValue)| -> mlua::Result<()> {
        Err(where_error(lua, format!("a {name} has no field `{}`", key.to_string().unwrap_or_default())))
    });
    methods.add_meta_function(
        MetaMethod::NewIndex,
        move |lua, (_, key, _): (LuaValue, LuaValue, LuaValue)| -> mlua::Result<()> {
            Err(where_error(lua, format!("a {name} has no field `{}` to set", key.to_string().unwrap_or_default())))
        },
    );
}

fn add_operators<T: UserData, M: UserDataMethods<T>>(methods: &mut M) {
    methods.add_meta_function(MetaMethod::Add, |lua, (a, b): (LuaValue, LuaValue)| arith(lua, Op::Add, a, b));
    methods.add_meta_function(MetaMethod::Sub, |lua, (a, b): (LuaValue, LuaValue)| arith(lua, Op::Sub, a, b));
    methods.add_meta_function(MetaMethod::Mul, |lua, (a, b): (LuaValue, LuaValue)| arith(lua, Op::Mul, a, b));
    methods.add_meta_function(MetaMethod::Div, |lua, (a, b): (LuaValue, LuaValue)| arith(lua, Op::Div, a, b));
    methods.add_meta_function(MetaMethod::Eq, |_, (a, b): (LuaValue, LuaValue)| Ok(Math::of(&a) == Math::of(&b)));
}

/// A number argument, refusing NaN and infinities (they would poison transforms silently).
pub(crate) fn finite(lua: &Lua, what: &str, v: f64) -> mlua::Result<f32> {
    let f = v as f32;
    if !f.is_finite() {
        return Err(where_error(lua, format!("{what} must be a finite number, not {v}")));
    }
    Ok(f)
}

fn fmt_num(x: f32) -> String {
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

macro_rules! vector_type {
    ($t:ident, $glam:ident, $name:literal, [$($field:ident),+]) => {
        impl UserData for $t {
            fn add_fields<F: UserDataFields<Self>>(fields: &mut F) {
                $(
                    fields.add_field_method_get(stringify!($field), |_, v| Ok(v.0.$field));
                    fields.add_field_method_set(stringify!($field), |lua, v, x: f64| {
                        v.0.$field = finite(lua, concat!($name, ".", stringify!($field)), x)?;
                        Ok(())
                    });
                )+
            }
            fn add_methods<M: UserDataMethods<Self>>(methods: &mut M) {
                methods.add_method("length", |_, v, ()| Ok(v.0.length()));
                methods.add_method("normalize", |_, v, ()| Ok($t(v.0.normalize_or_zero())));
                methods.add_method("dot", |lua, v, o: LuaValue| match Math::of(&o) {
                    Some(Math::$glam(o)) => Ok(v.0.dot(o)),
                    _ => Err(where_error(lua, format!(concat!($name, ":dot expects a ", $name, ", got a {}"), o.type_name()))),
                });
                methods.add_method("lerp", |lua, v, (o, t): (LuaValue, f64)| match Math::of(&o) {
                    Some(Math::$glam(o)) => Ok($t(v.0.lerp(o, t as f32))),
                    _ => Err(where_error(lua, concat!($name, ":lerp expects a ", $name, " and a number"))),
                });
                add_operators(methods);
                add_strict_fields(methods, $name);
                methods.add_meta_method(MetaMethod::Unm, |_, v, ()| Ok($t(-v.0)));
                methods.add_meta_method(MetaMethod::ToString, |_, v, ()| {
                    let parts: Vec<String> = v.0.to_array().iter().map(|&x| fmt_num(x)).collect();
                    Ok(format!(concat!($name, "({})"), parts.join(", ")))
                });
            }
        }
    };
}

macro_rules! math_from_lua {
    ($t:ident) => {
        impl FromLua for $t {
            fn from_lua(value: LuaValue, _: &Lua) -> mlua::Result<Self> {
                match &value {
                    LuaValue::UserData(ud) => {
                        if let Ok(v) = ud.borrow::<$t>() {
                            return Ok(*v);
                        }
                    }
                    _ => {}
                }
                Err(mlua::Error::FromLuaConversionError {
                    from: value.type_name(),
                    to: stringify!($t).into(),
                    message: None,
                })
            }
        }
    };
}

vector_type!(LVec2, V2, "vec2", [x, y]);
vector_type!(LVec4, V4, "vec4", [x, y, z, w]);

impl UserData for LVec3 {
    fn add_fields<F: UserDataFields<Self>>(fields: &mut F) {
        fields.add_field_method_get("x", |_, v| Ok(v.0.x));
        fields.add_field_method_get("y", |_, v| Ok(v.0.y));
        fields.add_field_method_get("z", |_, v| Ok(v.0.z));
        fields.add_field_method_set("x", |lua, v, x: f64| {
            v.0.x = finite(lua, "vec3.x", x)?;
            Ok(())
        });
        fields.add_field_method_set("y", |lua, v, x: f64| {
            v.0.y = finite(lua, "vec3.y", x)?;
            Ok(())
        });
        fields.add_field_method_set("z", |lua, v, x: f64| {
            v.0.z = finite(lua, "vec3.z", x)?;
            Ok(())
        });
    }
    fn add_methods<M: UserDataMethods<Self>>(methods: &mut M) {
        methods.add_method("length", |_, v, ()| Ok(v.0.length()));
        methods.add_method("normalize", |_, v, ()| Ok(LVec3(v.0.normalize_or_zero())));
        methods.add_method("dot", |_, v, o: LVec3| Ok(v.0.dot(o.0)));
        methods.add_method("cross", |_, v, o: LVec3| Ok(LVec3(v.0.cross(o.0))));
        methods.add_method("distance", |_, v, o: LVec3| Ok(v.0.distance(o.0)));
        methods.add_method("lerp", |_, v, (o, t): (LVec3, f64)| Ok(LVec3(v.0.lerp(o.0, t as f32))));
        add_operators(methods);
        add_strict_fields(methods, "vec3");
        methods.add_meta_method(MetaMethod::Unm, |_, v, ()| Ok(LVec3(-v.0)));
        methods.add_meta_method(MetaMethod::ToString, |_, v, ()| {
            Ok(format!("vec3({}, {}, {})", fmt_num(v.0.x), fmt_num(v.0.y), fmt_num(v.0.z)))
        });
    }
}

impl UserData for LQuat {
    fn add_fields<F: UserDataFields<Self>>(fields: &mut F) {
        fields.add_field_method_get("x", |_, q| Ok(q.0.x));
        fields.add_field_method_get("y", |_, q| Ok(q.0.y));
        fields.add_field_method_get("z", |_, q| Ok(q.0.z));
        fields.add_field_method_get("w", |_, q| Ok(q.0.w));
    }
    fn add_methods<M: UserDataMethods<Self>>(methods: &mut M) {
        methods.add_method("length", |_, q, ()| Ok(q.0.length()));
        methods.add_method("normalize", |_, q, ()| Ok(LQuat(q.0.normalize())));
        methods.add_method("inverse", |_, q, ()| Ok(LQuat(q.0.inverse())));
        methods.add_method("dot", |_, q, o: LQuat| Ok(q.0.dot(o.0)));
        methods.add_method("slerp", |_, q, (o, t): (LQuat, f64)| Ok(LQuat(q.0.slerp(o.0, t as f32))));
        methods.add_method("to_euler", |_, q, ()| Ok(q.0.to_euler(EulerRot::XYZ)));
        add_operators(methods);
        add_strict_fields(methods, "quat");
        methods.add_meta_method(MetaMethod::Unm, |_, q, ()| Ok(LQuat(-q.0)));
        methods.add_meta_method(MetaMethod::ToString, |_, q, ()| {
            let q = q.0;
            Ok(format!("quat({}, {}, {}, {})", fmt_num(q.x), fmt_num(q.y), fmt_num(q.z), fmt_num(q.w)))
        });
    }
}

impl UserData for LMat4 {
    fn add_methods<M: UserDataMethods<Self>>(methods: &mut M) {
        methods.add_method("inverse", |_, m, ()| Ok(LMat4(m.0.inverse())));
        methods.add_method("transpose", |_, m, ()| Ok(LMat4(m.0.transpose())));
        methods.add_method("transform_point", |_, m, p: LVec3| Ok(LVec3(m.0.transform_point3(p.0))));
        methods.add_method("transform_vector", |_, m, v: LVec3| Ok(LVec3(m.0.transform_vector3(v.0))));
        methods.add_method("column", |lua, m, i: i64| match i {
            1..=4 => Ok(LVec4(m.0.col(i as usize - 1))),
            _ => Err(where_error(lua, format!("mat4:column takes 1 to 4, not {i}"))),
        });
        add_operators(methods);
        add_strict_fields(methods, "mat4");
        methods.add_meta_method(MetaMethod::ToString, |_, m, ()| {
            let rows: Vec<String> = (0..4)
                .map(|r| {
                    let row = m.0.row(r);
                    format!("{}, {}, {}, {}", fmt_num(row.x), fmt_num(row.y), fmt_num(row.z), fmt_num(row.w))
                })
                .collect();
            Ok(format!("mat4({})", rows.join("; ")))
        });
    }
}

impl UserData for LColor {
    fn add_fields<F: UserDataFields<Self>>(fields: &mut F) {
        for (names, i) in [(["r", "x"], 0usize), (["g", "y"], 1), (["b", "z"], 2), (["a", "w"], 3)] {
            for name in names {
                fields.add_field_method_get(name, move |_, c| Ok(c.0[i]));
                fields.add_field_method_set(name, move |lua, c, x: f64| {
                    c.0[i] = finite(lua, "colour component", x)?;
                    Ok(())
                });
            }
        }
    }
    fn add_methods<M: UserDataMethods<Self>>(methods: &mut M) {
        add_operators(methods);
        add_strict_fields(methods, "colour");
        methods.add_meta_method(MetaMethod::ToString, |_, c, ()| {
            let c = c.0;
            Ok(format!("rgba({}, {}, {}, {})", fmt_num(c.x), fmt_num(c.y), fmt_num(c.z), fmt_num(c.w)))
        });
    }
}

math_from_lua!(LVec2);
math_from_lua!(LVec3);
math_from_lua!(LVec4);
math_from_lua!(LQuat);
math_from_lua!(LMat4);
math_from_lua!(LColor);

/// Reads `n` components for a constructor: none gives zeros, one number is splatted.
fn components(lua: &Lua, name: &str, args: &Variadic<LuaValue>, n: usize) -> mlua::Result<Vec<f32>> {
    let mut out = Vec::with_capacity(n);
    for (i, a) in args.iter().enumerate() {
        match a {
            LuaValue::Integer(x) => out.push(*x as f32),
            LuaValue::Number(x) => out.push(finite(lua, &format!("{name} argument {}", i + 1), *x)?),
            other => {
                return Err(where_error(
                    lua,
                    format!("{name} takes {n} numbers; argument {} is a {}", i + 1, other.type_name()),
                ));
            }
        }
    }
    match out.len() {
        0 => Ok(vec![0.0; n]),
        1 => Ok(vec![out[0]; n]),
        k if k == n => Ok(out),
        k => Err(where_error(lua, format!("{name} takes 0, 1 or {n} numbers, not {k}"))),
    }
}

/// Installs the global constructors.
pub(crate) fn install(lua: &Lua) -> mlua::Result<()> {
    let g = lua.globals();
    g.set(
        "vec2",
        lua.create_function(|lua, args: Variadic<LuaValue>| {
            let c = components(lua, "vec2", &args, 2)?;
            Ok(LVec2(Vec2::new(c[0], c[1])))
        })?,
    )?;
    g.set(
        "vec3",
        lua.create_function(|lua, args: Variadic<LuaValue>| {
            let c = components(lua, "vec3", &args, 3)?;
            Ok(LVec3(Vec3::new(c[0], c[1], c[2])))
        })?,
    )?;
    g.set(
        "vec4",
        lua.create_function(|lua, args: Variadic<LuaValue>| {
            let c = components(lua, "vec4", &args, 4)?;
            Ok(LVec4(Vec4::new(c[0], c[1], c[2], c[3])))
        })?,
    )?;
    g.set(
        "rgb",
        lua.create_function(|lua, args: Variadic<LuaValue>| {
            let c = components(lua, "rgb", &args, 3)?;
            Ok(LColor(Vec4::new(c[0], c[1], c[2], 1.0)))
        })?,
    )?;
    g.set(
        "rgba",
        lua.create_function(|lua, args: Variadic<LuaValue>| {
            let c = components(lua, "rgba", &args, 4)?;
            Ok(LColor(Vec4::new(c[0], c[1], c[2], c[3])))
        })?,
    )?;

    let quat = lua.create_table()?;
    quat.set("identity", lua.create_function(|_, ()| Ok(LQuat(Quat::IDENTITY)))?)?;
    quat.set(
        "from_axis_angle",
        lua.create_function(|lua, (axis, radians): (LVec3, f64)| {
            let axis = axis
                .0
                .try_normalize()
                .ok_or_else(|| where_error(lua, "quat.from_axis_angle: the axis has zero length (or is not finite)"))?;
            Ok(LQuat(Quat::from_axis_angle(axis, finite(lua, "angle", radians)?)))
        })?,
    )?;
    quat.set(
        "from_euler",
        lua.create_function(|lua, (x, y, z): (f64, f64, f64)| {
            let (x, y, z) = (finite(lua, "x", x)?, finite(lua, "y", y)?, finite(lua, "z", z)?);
            Ok(LQuat(Quat::from_euler(EulerRot::XYZ, x, y, z)))
        })?,
    )?;
    quat.set(
        "look_rotation",
        lua.create_function(|_, direction: LVec3| Ok(LQuat(relief_core::world::rotation_towards(direction.0))))?,
    )?;
    let quat_meta = lua.create_table()?;
    quat_meta.set(
        "__call",
        lua.create_function(|lua, (_, args): (LuaValue, Variadic<LuaValue>)| {
            if args.is_empty() {
                return Ok(LQuat(Quat::IDENTITY));
            }
            let c = components(lua, "quat", &args, 4)?;
            Ok(LQuat(Quat::from_xyzw(c[0], c[1], c[2], c[3])))
        })?,
    )?;
    quat.set_metatable(Some(quat_meta))?;
    g.set("quat", quat)?;

    let mat4 = lua.create_table()?;
    mat4.set("identity", lua.create_function(|_, ()| Ok(LMat4(Mat4::IDENTITY)))?)?;
    mat4.set("translation", lua.create_function(|_, v: LVec3| Ok(LMat4(Mat4::from_translation(v.0))))?)?;
    mat4.set("rotation", lua.create_function(|_, q: LQuat| Ok(LMat4(Mat4::from_quat(q.0.normalize()))))?)?;
    mat4.set("scale", lua.create_function(|_, v: LVec3| Ok(LMat4(Mat4::from_scale(v.0))))?)?;
    mat4.set(
        "from_trs",
        lua.create_function(|_, (t, r, s): (LVec3, LQuat, LVec3)| {
            Ok(LMat4(Mat4::from_scale_rotation_translation(s.0, r.0.normalize(), t.0)))
        })?,
    )?;
    let mat4_meta = lua.create_table()?;
    mat4_meta.set("__call", lua.create_function(|_, _: LuaValue| Ok(LMat4(Mat4::IDENTITY)))?)?;
    mat4.set_metatable(Some(mat4_meta))?;
    g.set("mat4", mat4)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn operators_follow_glam() {
        let q = Quat::from_rotation_y(0.5);
        assert_eq!(apply(Op::Mul, Math::Q(q), Math::V3(Vec3::X)), Some(Math::V3(q * Vec3::X)));
        assert_eq!(apply(Op::Mul, Math::Num(2.0), Math::V3(Vec3::ONE)), Some(Math::V3(Vec3::splat(2.0))));
        assert_eq!(apply(Op::Div, Math::Num(2.0), Math::V3(Vec3::ONE)), None, "scalar / vector is refused");
        assert_eq!(apply(Op::Add, Math::V3(Vec3::ONE), Math::V2(Vec2::ONE)), None);
        assert_eq!(apply(Op::Mul, Math::V3(Vec3::ONE), Math::Q(q)), None, "vector * quat has no meaning");
    }

    #[test]
    fn euler_order_is_x_then_y_then_z() {
        let (x, y, z) = (0.3, -0.7, 1.1);
        let expected = Quat::from_rotation_x(x) * Quat::from_rotation_y(y) * Quat::from_rotation_z(z);
        assert!(Quat::from_euler(EulerRot::XYZ, x, y, z).abs_diff_eq(expected, 1e-6));
    }
}
