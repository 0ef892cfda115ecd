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

/// One property value. Vectors, quaternions and matrices carry no space of their own: an engine
/// property's documentation says which (`position` and `rotation` are relative to the parent).
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A flag; a shader sees 0 or 1.
    Bool(bool),
    /// A whole number; written where a float is stored, it widens to the float.
    Int(i64),
    /// A number.
    Float(f32),
    /// Two numbers.
    Vec2(Vec2),
    /// Three numbers: a point, direction, scale or linear RGB colour, by the property's meaning.
    Vec3(Vec3),
    /// Four numbers.
    Vec4(Vec4),
    /// A rotation (unit quaternion).
    Quat(Quat),
    /// A 3×3 matrix, column-major.
    Mat3(Mat3),
    /// A 4×4 matrix, column-major.
    Mat4(Mat4),
    /// Text, shared cheaply between copies.
    String(Arc<str>),
    /// Linear RGBA.
    Color(Vec4),
    /// A mesh asset of the same world.
    Mesh(MeshId),
    /// A material asset of the same world.
    Material(MaterialId),
    /// A texture asset of the same world.
    Texture(TextureId),
}

/// The type of a [`Value`], without the value: what a property keeps once created. Its `Display`
/// is [`ValueType::name`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ValueType {
    /// [`Value::Bool`], named `bool`.
    Bool,
    /// [`Value::Int`], named `integer`.
    Int,
    /// [`Value::Float`], named `float`.
    Float,
    /// [`Value::Vec2`], named `vec2`.
    Vec2,
    /// [`Value::Vec3`], named `vec3`.
    Vec3,
    /// [`Value::Vec4`], named `vec4`.
    Vec4,
    /// [`Value::Quat`], named `quat`.
    Quat,
    /// [`Value::Mat3`], named `mat3`.
    Mat3,
    /// [`Value::Mat4`], named `mat4`.
    Mat4,
    /// [`Value::String`], named `string`.
    String,
    /// [`Value::Color`], named `colour`.
    Color,
    /// [`Value::Mesh`], named `mesh`.
    Mesh,
    /// [`Value::Material`], named `material`.
    Material,
    /// [`Value::Texture`], named `texture`.
    Texture,
}

impl ValueType {
    /// The lower-case name messages use ("integer", "vec3", "colour").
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

    /// The name with its indefinite article, for messages: "a vec3", "an integer".
    pub fn with_article(self) -> &'static str {
        match self {
            Self::Bool => "a bool",
            Self::Int => "an integer",
            Self::Float => "a float",
            Self::Vec2 => "a vec2",
            Self::Vec3 => "a vec3",
            Self::Vec4 => "a vec4",
            Self::Quat => "a quat",
            Self::Mat3 => "a mat3",
            Self::Mat4 => "a mat4",
            Self::String => "a string",
            Self::Color => "a colour",
            Self::Mesh => "a mesh",
            Self::Material => "a material",
            Self::Texture => "a texture",
        }
    }
}

impl fmt::Display for ValueType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl Value {
    /// Which variant this is.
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

/// Which passes receive a property as a shader input (the thesis's render mask): a bit set, one
/// bit per pass that reads properties, combined with `|`. New properties get [`RenderMask::NONE`].
///
/// Only the forward pass reads properties: custom shaders, the one place they reach, are drawn
/// forward in deferred frames too, and the G-buffer and deferred lighting passes have no per-object
/// inputs. A pass that comes to read them gets its bit then.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RenderMask(pub u32);

impl RenderMask {
    /// Engine-internal or script-only: no shader sees it.
    pub const NONE: Self = Self(0);
    /// The forward pass: the value reaches a custom shader as one of the object's
    /// [`user_uniforms`](crate::scene::Object::user_uniforms).
    pub const FORWARD: Self = Self(1);
    /// Every pass, present and future.
    pub const ALL: Self = Self(u32::MAX);

    /// True when every bit of `other` is set here; never for an empty `other`.
    pub fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0 && other.0 != 0
    }
}

impl std::ops::BitOr for RenderMask {
    type Output = Self;

    fn bitor(self, other: Self) -> Self {
        Self(self.0 | other.0)
    }
}

impl std::ops::BitOrAssign for RenderMask {
    fn bitor_assign(&mut self, other: Self) {
        self.0 |= other.0;
    }
}

/// A property read or write that cannot be done; the message names the property.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PropertyError {
    /// A read (or a mask change) of a property that does not exist.
    #[error("no property `{name}`")]
    Missing {
        /// The property asked for.
        name: String,
    },
    /// A write of another type than the property holds, or a read as another type.
    #[error("property `{name}` holds {}, not {}", .expected.with_article(), .found.with_article())]
    TypeMismatch {
        /// The property.
        name: String,
        /// The type the property holds (or, for an engine property, must hold).
        expected: ValueType,
        /// The type the caller wrote or asked for.
        found: ValueType,
    },
    /// A value of the right type that the property still cannot take (a `light_type` naming no
    /// light type).
    #[error("`{value}` is not a valid value for property `{name}`: {why}")]
    Invalid {
        /// The property.
        name: String,
        /// The refused value, as text.
        value: String,
        /// What the property accepts.
        why: &'static str,
    },
}

/// One stored property: its value and the passes that receive it.
#[derive(Clone, Debug, PartialEq)]
pub struct Property {
    /// The current value; its type is fixed when the property is created.
    pub value: Value,
    /// Which shader passes see it.
    pub mask: RenderMask,
}

/// An entity's properties, listed in name order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PropertyStore {
    entries: BTreeMap<String, Property>,
}

/// Conversion from a stored value, for typed getters.
pub trait FromValue: Sized {
    /// The [`ValueType`] this Rust type reads.
    const TYPE: ValueType;
    /// The value as `Self`, or `None` when it holds another type (no widening on reads).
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
    /// The value of `name`, if the store has it.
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

    /// Changes which passes see an existing property; [`PropertyError::Missing`] if there is none.
    pub fn set_mask(&mut self, name: &str, mask: RenderMask) -> Result<(), PropertyError> {
        let p = self.entries.get_mut(name).ok_or_else(|| PropertyError::Missing { name: name.into() })?;
        p.mask = mask;
        Ok(())
    }

    /// The render mask of `name`, if the store has it.
    pub fn mask(&self, name: &str) -> Option<RenderMask> {
        self.entries.get(name).map(|p| p.mask)
    }

    /// Deletes the property and returns its value; a later `set` may give it any type.
    pub fn remove(&mut self, name: &str) -> Option<Value> {
        self.entries.remove(name).map(|p| p.value)
    }

    /// True when the store has a property `name`.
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
        store.set("count", Value::Int(3)).unwrap();
        let e = store.get_as::<Arc<str>>("count").unwrap_err();
        assert_eq!(e.to_string(), "property `count` holds an integer, not a string");
        let e = store.set("count", Value::String("x".into())).unwrap_err();
        assert_eq!(e.to_string(), "property `count` holds an integer, not a string");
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
        // A pass with a bit of its own (none reads properties yet) sees only ALL's.
        let other_pass: Vec<_> = store.for_pass(RenderMask(2)).map(|(n, _)| n).collect();
        assert_eq!(other_pass, vec!["everywhere"]);
    }

    #[test]
    fn masks_combine_with_bit_or() {
        let other = RenderMask(2);
        let both = RenderMask::FORWARD | other;
        assert_eq!(both, RenderMask(3));
        assert!(both.contains(RenderMask::FORWARD) && both.contains(other));
        assert_eq!(RenderMask::NONE | RenderMask::FORWARD, RenderMask::FORWARD);
        assert_eq!(RenderMask::ALL | RenderMask::FORWARD, RenderMask::ALL);
        let mut mask = RenderMask::NONE;
        mask |= RenderMask::FORWARD;
        assert_eq!(mask, RenderMask::FORWARD);
        mask |= other;
        assert_eq!(mask, both);
    }
}
