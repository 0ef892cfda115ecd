//! Property containers: the named, typed values every entity holds (the thesis's chapter 7.2). A
//! property keeps its type once created: writing another type is a typed error, so a script that
//! assigns a string to a light's colour is told so instead of silently breaking the renderer.

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

use glam::{Mat3, Mat4, Quat, Vec2, Vec3, Vec4};

/// Handle of a mesh asset in a [`crate::world::World`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MeshId(pub u32);
/// Handle of a material asset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MaterialId(pub u32);
/// Handle of a texture asset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TextureId(pub u32);

#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Bool(bool),
    Int(i64),
    Float(f32),
    Vec2(Vec2),
    Vec3(Vec3),
    Vec4(Vec4),
    Quat(Quat),
    Mat3(Mat3),
    Mat4(Mat4),
    String(Arc<str>),
    /// Linear RGBA.
    Color(Vec4),
    Mesh(MeshId),
    Material(MaterialId),
    Texture(TextureId),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ValueType {
    Bool,
    Int,
    Float,
    Vec2,
    Vec3,
    Vec4,
    Quat,
    Mat3,
    Mat4,
    String,
    Color,
    Mesh,
    Material,
    Texture,
}

impl ValueType {
    pub fn name(self) -> &'static str {
        match self {
            Self::Bool => "bool",
            Self::Int => "integer",
            Self::Float => "float",
            Self::Vec2 => "vec2",
            Self::Vec3 => "vec3",
            Self::Vec4 => "vec4",
            Self::Quat => "quat",
            Self::Mat3 => "mat3",
            Self::Mat4 => "mat4",
            Self::String => "string",
            Self::Color => "colour",
            Self::Mesh => "mesh",
            Self::Material => "material",
            Self::Texture => "texture",
        }
    }
}

impl fmt::Display for ValueType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl Value {
    pub fn value_type(&self) -> ValueType {
        match self {
            Self::Bool(_) => ValueType::Bool,
            Self::Int(_) => ValueType::Int,
            Self::Float(_) => ValueType::Float,
            Self::Vec2(_) => ValueType::Vec2,
            Self::Vec3(_) => ValueType::Vec3,
            Self::Vec4(_) => ValueType::Vec4,
            Self::Quat(_) => ValueType::Quat,
            Self::Mat3(_) => ValueType::Mat3,
            Self::Mat4(_) => ValueType::Mat4,
            Self::String(_) => ValueType::String,
            Self::Color(_) => ValueType::Color,
            Self::Mesh(_) => ValueType::Mesh,
            Self::Material(_) => ValueType::Material,
            Self::Texture(_) => ValueType::Texture,
        }
    }

    /// Accepts the one lossless widening scripts rely on: an integer where a float is stored.
    fn coerce_to(self, ty: ValueType) -> Value {
        match (self, ty) {
            (Value::Int(i), ValueType::Float) => Value::Float(i as f32),
            (v, _) => v,
        }
    }
}

/// Which passes receive a property as a shader input (the thesis's render mask).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RenderMask(pub u32);

impl RenderMask {
    /// Engine-internal or script-only: no shader sees it.
    pub const NONE: Self = Self(0);
    pub const FORWARD: Self = Self(1);
    pub const DEFERRED_GEOMETRY: Self = Self(2);
    pub const DEFERRED_LIGHTING: Self = Self(4);
    pub const ALL: Self = Self(u32::MAX);

    pub fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0 && other.0 != 0
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PropertyError {
    #[error("no property `{name}`")]
    Missing { name: String },
    #[error("property `{name}` holds a {expected}, not a {found}")]
    TypeMismatch { name: String, expected: ValueType, found: ValueType },
    #[error("`{value}` is not a valid value for property `{name}`: {why}")]
    Invalid { name: String, value: String, why: &'static str },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Property {
    pub value: Value,
    pub mask: RenderMask,
}

/// An entity's properties, listed in name order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PropertyStore {
    entries: BTreeMap<String, Property>,
}

/// Conversion from a stored value, for typed getters.
pub trait FromValue: Sized {
    const TYPE: ValueType;
    fn from_value(value: &Value) -> Option<Self>;
}

macro_rules! from_value {
    ($t:ty, $variant:ident) => {
        impl FromValue for $t {
            const TYPE: ValueType = ValueType::$variant;
            fn from_value(value: &Value) -> Option<Self> {
                match value {
                    Value::$variant(v) => Some(v.clone()),
                    _ => None,
                }
            }
        }
    };
}

from_value!(bool, Bool);
from_value!(i64, Int);
from_value!(f32, Float);
from_value!(Vec2, Vec2);
from_value!(Vec3, Vec3);
from_value!(Vec4, Vec4);
from_value!(Quat, Quat);
from_value!(Mat3, Mat3);
from_value!(Mat4, Mat4);
from_value!(Arc<str>, String);
from_value!(MeshId, Mesh);
from_value!(MaterialId, Material);
from_value!(TextureId, Texture);

impl PropertyStore {
    pub fn get(&self, name: &str) -> Option<&Value> {
        self.entries.get(name).map(|p| &p.value)
    }

    /// The value as `T`, with a typed error when it is missing or of another type.
    pub fn get_as<T: FromValue>(&self, name: &str) -> Result<T, PropertyError> {
        let value = self.get(name).ok_or_else(|| PropertyError::Missing { name: name.into() })?;
        T::from_value(value).ok_or_else(|| PropertyError::TypeMismatch {
            name: name.into(),
            expected: value.value_type(),
            found: T::TYPE,
        })
    }

    /// Like [`get_as`](Self::get_as) but `default` when the property does not exist.
    pub fn get_or<T: FromValue>(&self, name: &str, default: T) -> Result<T, PropertyError> {
        if self.entries.contains_key(name) { self.get_as(name) } else { Ok(default) }
    }

    /// Linear RGBA of a colour property (a vec3/vec4 is accepted too, as scripts often pass one).
    pub fn get_color(&self, name: &str) -> Result<Vec4, PropertyError> {
        match self.get(name) {
            Some(Value::Color(c) | Value::Vec4(c)) => Ok(*c),
            Some(Value::Vec3(c)) => Ok(c.extend(1.0)),
            Some(other) => Err(PropertyError::TypeMismatch {
                name: name.into(),
                expected: other.value_type(),
                found: ValueType::Color,
            }),
            None => Err(PropertyError::Missing { name: name.into() }),
        }
    }

    /// Creates the property or overwrites it with a value of the same type; returns the old value.
    pub fn set(&mut self, name: &str, value: Value) -> Result<Option<Value>, PropertyError> {
        match self.entries.get_mut(name) {
            Some(existing) => {
                let expected = existing.value.value_type();
                let value = value.coerce_to(expected);
                if value.value_type() != expected {
                    return Err(PropertyError::TypeMismatch { name: name.into(), expected, found: value.value_type() });
                }
                Ok(Some(std::mem::replace(&mut existing.value, value)))
            }
            None => {
                self.entries.insert(name.into(), Property { value, mask: RenderMask::NONE });
                Ok(None)
            }
        }
    }

    /// Creates or overwrites with a render mask.
    pub fn set_with_mask(
        &mut self,
        name: &str,
        value: Value,
        mask: RenderMask,
    ) -> Result<Option<Value>, PropertyError> {
        let old = self.set(name, value)?;
        if let Some(p) = self.entries.get_mut(name) {
            p.mask = mask;
        }
        Ok(old)
    }

    pub fn set_mask(&mut self, name: &str, mask: RenderMask) -> Result<(), PropertyError> {
        let p = self.entries.get_mut(name).ok_or_else(|| PropertyError::Missing { name: name.into() })?;
        p.mask = mask;
        Ok(())
    }

    pub fn mask(&self, name: &str) -> Option<RenderMask> {
        self.entries.get(name).map(|p| p.mask)
    }

    pub fn remove(&mut self, name: &str) -> Option<Value> {
        self.entries.remove(name).map(|p| p.value)
    }

    pub fn contains(&self, name: &str) -> bool {
        self.entries.contains_key(name)
    }

    /// `(name, type, mask)` of every property, in name order.
    pub fn list(&self) -> Vec<(String, ValueType, RenderMask)> {
        self.entries.iter().map(|(n, p)| (n.clone(), p.value.value_type(), p.mask)).collect()
    }

    /// Properties a pass receives, in name order.
    pub fn for_pass(&self, pass: RenderMask) -> impl Iterator<Item = (&str, &Value)> {
        self.entries.iter().filter(move |(_, p)| p.mask.contains(pass)).map(|(n, p)| (n.as_str(), &p.value))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_get_remove_and_list() {
        let mut store = PropertyStore::default();
        assert_eq!(store.set("speed", Value::Float(1.5)), Ok(None));
        assert_eq!(store.set("name", Value::String("door".into())), Ok(None));
        assert_eq!(store.get_as::<f32>("speed"), Ok(1.5));
        assert_eq!(store.set("speed", Value::Float(2.0)), Ok(Some(Value::Float(1.5))));
        let names: Vec<_> = store.list().into_iter().map(|(n, t, _)| (n, t)).collect();
        assert_eq!(names, vec![("name".to_string(), ValueType::String), ("speed".to_string(), ValueType::Float)]);
        assert_eq!(store.remove("speed"), Some(Value::Float(2.0)));
        assert_eq!(store.get_as::<f32>("speed"), Err(PropertyError::Missing { name: "speed".into() }));
    }

    #[test]
    fn type_mismatches_are_typed_errors() {
        let mut store = PropertyStore::default();
        store.set("position", Value::Vec3(Vec3::ONE)).unwrap();
        assert_eq!(
            store.set("position", Value::String("up".into())),
            Err(PropertyError::TypeMismatch {
                name: "position".into(),
                expected: ValueType::Vec3,
                found: ValueType::String
            })
        );
        assert_eq!(store.get_as::<Vec3>("position"), Ok(Vec3::ONE), "a refused write changes nothing");
        assert_eq!(
            store.get_as::<Quat>("position"),
            Err(PropertyError::TypeMismatch {
                name: "position".into(),
                expected: ValueType::Vec3,
                found: ValueType::Quat
            })
        );
        let e = store.set("position", Value::Bool(true)).unwrap_err();
        assert_eq!(e.to_string(), "property `position` holds a vec3, not a bool");
    }

    #[test]
    fn integers_widen_to_floats_but_not_back() {
        let mut store = PropertyStore::default();
        store.set("gain", Value::Float(0.5)).unwrap();
        store.set("gain", Value::Int(2)).unwrap();
        assert_eq!(store.get_as::<f32>("gain"), Ok(2.0));
        store.set("count", Value::Int(3)).unwrap();
        assert!(store.set("count", Value::Float(2.5)).is_err());
    }

    #[test]
    fn render_masks_select_properties_per_pass() {
        let mut store = PropertyStore::default();
        store.set_with_mask("glow", Value::Float(0.5), RenderMask::FORWARD).unwrap();
        store.set("script_only", Value::Int(1)).unwrap();
        store.set_with_mask("everywhere", Value::Vec2(Vec2::ONE), RenderMask::ALL).unwrap();
        let forward: Vec<_> = store.for_pass(RenderMask::FORWARD).map(|(n, _)| n).collect();
        assert_eq!(forward, vec!["everywhere", "glow"]);
        let deferred: Vec<_> = store.for_pass(RenderMask::DEFERRED_GEOMETRY).map(|(n, _)| n).collect();
        assert_eq!(deferred, vec!["everywhere"]);
    }
}
