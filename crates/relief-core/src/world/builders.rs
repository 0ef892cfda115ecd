//! Entities the renderer understands, set up with every property it reads, so a user never needs
//! the property names: models, the three light types and cameras.

use glam::{Quat, Vec3};

use super::{EntityId, EntityKind, World, WorldError, props};
use crate::property::{MaterialId, MeshId, Value};
use crate::{Attenuation, LightType};

/// The rotation that turns local −Z (the way lights and cameras face) towards `direction`.
pub fn rotation_towards(direction: Vec3) -> Quat {
    let d = direction.normalize_or(Vec3::NEG_Z);
    // Keep +Y up where possible, as a look-at would, instead of the shortest arc's arbitrary roll.
    let up = if d.cross(Vec3::Y).length_squared() < 1e-8 { Vec3::Z } else { Vec3::Y };
    let world_from_view = glam::camera::rh::view::look_to_mat4(Vec3::ZERO, d, up).inverse();
    Quat::from_mat4(&world_from_view).normalize()
}

impl World {
    /// A model entity drawing `mesh` with `material`.
    pub fn spawn_model(
        &self,
        parent: EntityId,
        name: &str,
        mesh: MeshId,
        material: MaterialId,
    ) -> Result<EntityId, WorldError> {
        let id = self.spawn(parent, EntityKind::Model, name)?;
        self.set(id, props::MESH, Value::Mesh(mesh))?;
        self.set(id, props::MATERIAL, Value::Material(material))?;
        Ok(id)
    }

    fn spawn_light(&self, parent: EntityId, name: &str, kind: LightType, color: Vec3) -> Result<EntityId, WorldError> {
        let id = self.spawn(parent, EntityKind::Light, name)?;
        self.with_properties(id, |p| {
            let a = Attenuation::default();
            let _ = p.set(props::LIGHT_TYPE, Value::String(kind.name().into()));
            let _ = p.set(props::COLOR, Value::Color(color.extend(1.0)));
            let _ = p.set(props::INTENSITY, Value::Float(1.0));
            let _ = p.set(props::AMBIENT, Value::Float(0.0));
            let _ = p.set(props::ATTENUATION, Value::Vec3(Vec3::new(a.constant, a.linear, a.quadratic)));
            let _ = p.set(props::INNER_ANGLE, Value::Float(0.35));
            let _ = p.set(props::OUTER_ANGLE, Value::Float(0.5));
        })?;
        Ok(id)
    }

    /// A point light at `position` (relative to `parent`) with linear-RGB `color`, intensity 1, no
    /// ambient term and the default [`Attenuation`].
    pub fn spawn_point_light(
        &self,
        parent: EntityId,
        name: &str,
        position: Vec3,
        color: Vec3,
    ) -> Result<EntityId, WorldError> {
        let id = self.spawn_light(parent, name, LightType::Point, color)?;
        self.set(id, props::POSITION, Value::Vec3(position))?;
        Ok(id)
    }

    /// `direction` is where the light travels.
    pub fn spawn_directional_light(
        &self,
        parent: EntityId,
        name: &str,
        direction: Vec3,
        color: Vec3,
    ) -> Result<EntityId, WorldError> {
        let id = self.spawn_light(parent, name, LightType::Directional, color)?;
        self.set(id, props::ROTATION, Value::Quat(rotation_towards(direction)))?;
        Ok(id)
    }

    /// A spot light at `position` shining along `direction` (both relative to `parent`), with
    /// linear-RGB `color`, the default [`Attenuation`] and cone half-angles 0.35 and 0.5 radians.
    pub fn spawn_spot_light(
        &self,
        parent: EntityId,
        name: &str,
        position: Vec3,
        direction: Vec3,
        color: Vec3,
    ) -> Result<EntityId, WorldError> {
        let id = self.spawn_light(parent, name, LightType::Spot, color)?;
        self.set(id, props::POSITION, Value::Vec3(position))?;
        self.set(id, props::ROTATION, Value::Quat(rotation_towards(direction)))?;
        Ok(id)
    }

    /// A perspective camera at `position` looking at `target`; the first camera becomes active.
    pub fn spawn_camera(
        &self,
        parent: EntityId,
        name: &str,
        position: Vec3,
        target: Vec3,
        fov_y: f32,
    ) -> Result<EntityId, WorldError> {
        let id = self.spawn(parent, EntityKind::Camera, name)?;
        self.with_properties(id, |p| {
            let _ = p.set(props::POSITION, Value::Vec3(position));
            let _ = p.set(props::ROTATION, Value::Quat(rotation_towards(target - position)));
            let _ = p.set(props::FOV_Y, Value::Float(fov_y));
            let _ = p.set(props::NEAR, Value::Float(0.1));
            let _ = p.set(props::FAR, Value::Float(200.0));
        })?;
        self.activate_if_first(id);
        Ok(id)
    }
}
