//! Reading and writing entity properties, change recording, and the checks on the engine's own
//! properties whose values form a closed set (a light's type), made when a value is written so a
//! typo fails where it was written rather than in a frame that silently lacks the light.

use glam::{Mat4, Quat, Vec3};

use super::held::Held;
use super::{EntityId, EntityKind, EntityState, PropertyChange, World, WorldError, lock, props};
use crate::LightType;
use crate::property::{FromValue, PropertyError, PropertyStore, RenderMask, Value, ValueType};

pub(super) fn transform_defaults(store: &mut PropertyStore) {
    // Fresh store: these cannot conflict.
    let _ = store.set(props::POSITION, Value::Vec3(Vec3::ZERO));
    let _ = store.set(props::ROTATION, Value::Quat(Quat::IDENTITY));
    let _ = store.set(props::SCALE, Value::Vec3(Vec3::ONE));
    let _ = store.set(props::VISIBLE, Value::Bool(true));
}

/// The local transform from a property store (scale, then rotation, then translation).
pub fn local_transform(store: &PropertyStore) -> Mat4 {
    let t = store.get_as::<Vec3>(props::POSITION).unwrap_or(Vec3::ZERO);
    let r = store.get_as::<Quat>(props::ROTATION).map(|q| q.normalize()).unwrap_or(Quat::IDENTITY);
    let s = store.get_as::<Vec3>(props::SCALE).unwrap_or(Vec3::ONE);
    Mat4::from_scale_rotation_translation(s, if r.is_finite() { r } else { Quat::IDENTITY }, t)
}

/// Why a light's type must be one of the names; the message a script writer sees.
const LIGHT_TYPE_WHY: &str = "a light's type is one of: point, directional, spot";

/// The light type a `light_type` value names, if it names one.
pub(super) fn light_type_of(value: &Value) -> Option<LightType> {
    match value {
        Value::String(s) => LightType::parse(s),
        _ => None,
    }
}

/// Refuses a value an entity of `kind` cannot hold in its engine property `name`.
fn check_engine_property(kind: EntityKind, name: &str, value: &Value) -> Result<(), PropertyError> {
    if kind != EntityKind::Light || name != props::LIGHT_TYPE {
        return Ok(());
    }
    match value {
        Value::String(s) if LightType::parse(s).is_none() => {
            Err(PropertyError::Invalid { name: name.into(), value: s.to_string(), why: LIGHT_TYPE_WHY })
        }
        Value::String(_) => Ok(()),
        other => Err(PropertyError::TypeMismatch {
            name: name.into(),
            expected: ValueType::String,
            found: other.value_type(),
        }),
    }
}

impl World {
    /// Runs `f` on an entity's properties under its lock, so several reads or writes are atomic
    /// with respect to every other thread and to snapshots.
    ///
    /// A light whose `light_type` `f` leaves naming no light type gets its previous value back
    /// and the call fails; `f`'s other writes stay. Writes made through the store are not
    /// recorded for [`World::watch`].
    ///
    /// `f` may call back into the World, except for calls that lock an entity (reading or
    /// writing properties, [`World::snapshot`], [`World::batch`], [`World::update_material`]):
    /// those return [`WorldError::Reentrant`] (`snapshot` panics; [`World::try_snapshot`]
    /// returns the error), since waiting for a second entity's lock while holding this one could
    /// deadlock against another thread doing the same.
    pub fn with_properties<R>(&self, id: EntityId, f: impl FnOnce(&mut PropertyStore) -> R) -> Result<R, WorldError> {
        self.may_lock_entity("World::with_properties")?;
        let cell = self.cell(id)?;
        let mut state = lock(&cell.state);
        let checked = cell.kind == EntityKind::Light;
        let before = checked.then(|| {
            let p = &state.properties;
            (p.get(props::LIGHT_TYPE).cloned(), p.mask(props::LIGHT_TYPE).unwrap_or(RenderMask::NONE))
        });
        let r = {
            let _held = self.hold(Held::Entity(id));
            f(&mut state.properties)
        };
        if let Some((old, mask)) = before
            && let Some(new) = state.properties.get(props::LIGHT_TYPE)
            && let Err(source) = check_engine_property(cell.kind, props::LIGHT_TYPE, new)
        {
            state.properties.remove(props::LIGHT_TYPE);
            if let Some(old) = old {
                // The slot was just emptied, so this cannot conflict.
                let _ = state.properties.set_with_mask(props::LIGHT_TYPE, old, mask);
            }
            return Err(WorldError::Property { entity: id.0, name: state.name.clone(), source });
        }
        Ok(r)
    }

    /// Sets one property; returns the value it replaced. Engine properties with a closed set of
    /// values (a light's `light_type`) refuse anything outside it.
    pub fn set(&self, id: EntityId, name: &str, value: Value) -> Result<Option<Value>, WorldError> {
        self.write_property(id, name, value, None, "World::set")
    }

    /// [`set`](Self::set) and the property's render mask (see [`RenderMask`]) in one write, so no
    /// thread or snapshot sees the value without its mask.
    pub fn set_with_mask(&self, id: EntityId, name: &str, value: Value, mask: RenderMask) -> Result<(), WorldError> {
        self.write_property(id, name, value, Some(mask), "World::set_with_mask").map(|_| ())
    }

    fn write_property(
        &self,
        id: EntityId,
        name: &str,
        value: Value,
        mask: Option<RenderMask>,
        call: &'static str,
    ) -> Result<Option<Value>, WorldError> {
        self.may_lock_entity(call)?;
        let cell = self.cell(id)?;
        let mut state = lock(&cell.state);
        let refused =
            |state: &EntityState, source| WorldError::Property { entity: id.0, name: state.name.clone(), source };
        check_engine_property(cell.kind, name, &value).map_err(|source| refused(&state, source))?;
        let old = match mask {
            Some(mask) => state.properties.set_with_mask(name, value, mask),
            None => state.properties.set(name, value),
        }
        .map_err(|source| refused(&state, source))?;
        if state.watched
            && let Some(new) = state.properties.get(name)
        {
            self.record_change(id, name, old.clone(), new.clone());
        }
        Ok(old)
    }

    /// Folds a write into the change log: a property written again keeps its first `old` and
    /// takes the new `new`, so the log holds one entry per property however often it is written.
    fn record_change(&self, entity: EntityId, name: &str, old: Option<Value>, new: Value) {
        let mut log = lock(&self.inner.changes);
        let log = &mut *log;
        match log.index.get(&(entity, name.to_owned())) {
            Some(&i) => log.changes[i].new = new,
            None => {
                log.index.insert((entity, name.to_owned()), log.changes.len());
                log.changes.push(PropertyChange { entity, name: name.into(), old, new });
            }
        }
    }

    /// A copy of one property's value; an error when the entity or the property does not exist.
    pub fn get(&self, id: EntityId, name: &str) -> Result<Value, WorldError> {
        self.may_lock_entity("World::get")?;
        let cell = self.cell(id)?;
        let state = lock(&cell.state);
        state.properties.get(name).cloned().ok_or_else(|| WorldError::Property {
            entity: id.0,
            name: state.name.clone(),
            source: PropertyError::Missing { name: name.into() },
        })
    }

    /// One property as `T`, with a typed error when it is missing or holds another type.
    pub fn get_as<T: FromValue>(&self, id: EntityId, name: &str) -> Result<T, WorldError> {
        self.may_lock_entity("World::get_as")?;
        let cell = self.cell(id)?;
        let state = lock(&cell.state);
        state.properties.get_as(name).map_err(|source| WorldError::Property {
            entity: id.0,
            name: state.name.clone(),
            source,
        })
    }

    /// Deletes a property and returns its value (`None` when it had none). The snapshot reads a
    /// missing engine property as its default, except that a model without `mesh` or `material`
    /// is not drawn. Not recorded by [`World::watch`].
    pub fn remove_property(&self, id: EntityId, name: &str) -> Result<Option<Value>, WorldError> {
        self.with_properties(id, |p| p.remove(name))
    }

    /// `(name, type, mask)` of every property of the entity, in name order.
    pub fn list(&self, id: EntityId) -> Result<Vec<(String, ValueType, RenderMask)>, WorldError> {
        self.with_properties(id, |p| p.list())
    }

    /// Records every later change of this entity's properties for [`World::take_changes`].
    pub fn watch(&self, id: EntityId, on: bool) -> Result<(), WorldError> {
        self.may_lock_entity("World::watch")?;
        let cell = self.cell(id)?;
        lock(&cell.state).watched = on;
        Ok(())
    }

    /// The properties of watched entities that changed since the last call, one entry each
    /// however often they were written, in the order of their first write since then, each with
    /// its value before that write and after the last. A property written back to the value it
    /// had is not listed: it did not change.
    pub fn take_changes(&self) -> Vec<PropertyChange> {
        let log = std::mem::take(&mut *lock(&self.inner.changes));
        log.changes.into_iter().filter(|c| c.old.as_ref() != Some(&c.new)).collect()
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::LightKind;

    #[test]
    fn an_unknown_light_type_is_refused_when_it_is_written() {
        let world = World::new();
        let lamp = world.spawn_point_light(world.root(), "lamp", Vec3::Y, Vec3::ONE).unwrap();

        let err = world.set(lamp, props::LIGHT_TYPE, Value::String("laser".into())).unwrap_err();
        assert_eq!(
            err,
            WorldError::Property {
                entity: lamp.0,
                name: "lamp".into(),
                source: PropertyError::Invalid {
                    name: "light_type".into(),
                    value: "laser".into(),
                    why: LIGHT_TYPE_WHY
                },
            }
        );
        let text = err.to_string();
        assert!(text.contains("`light_type`") && text.contains("point, directional, spot"), "{text}");
        assert!(LIGHT_TYPE_WHY.ends_with(LightType::NAMES));
        assert_eq!(world.get_as::<std::sync::Arc<str>>(lamp, props::LIGHT_TYPE).as_deref(), Ok("point"));

        // Through the raw store too, and even after the property was removed and its type forgotten.
        let err = world.with_properties(lamp, |p| p.set(props::LIGHT_TYPE, Value::String("neon".into()))).unwrap_err();
        assert!(err.to_string().contains("`neon`"), "{err}");
        assert_eq!(world.get_as::<std::sync::Arc<str>>(lamp, props::LIGHT_TYPE).as_deref(), Ok("point"));
        world.remove_property(lamp, props::LIGHT_TYPE).unwrap();
        let err = world.set(lamp, props::LIGHT_TYPE, Value::Int(2)).unwrap_err();
        assert!(err.to_string().contains("`light_type` holds a string"), "{err}");
        assert!(world.with_properties(lamp, |p| p.set(props::LIGHT_TYPE, Value::Float(1.0))).is_err());
        assert_eq!(world.get(lamp, props::LIGHT_TYPE).ok(), None, "a refused write leaves it absent");

        // The light never disappears from the frame: absent means point, and valid names switch it.
        assert!(matches!(world.snapshot().lights[..], [crate::Light { kind: LightKind::Point { .. }, .. }]));
        world.set(lamp, props::LIGHT_TYPE, Value::String("spot".into())).unwrap();
        assert!(matches!(world.snapshot().lights[..], [crate::Light { kind: LightKind::Spot { .. }, .. }]));

        // Only lights are held to it: elsewhere `light_type` is an ordinary user property.
        let other = world.spawn(world.root(), EntityKind::Entity, "note").unwrap();
        assert_eq!(world.set(other, props::LIGHT_TYPE, Value::String("laser".into())), Ok(None));
    }
}
