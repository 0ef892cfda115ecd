//! The world as the renderer sees it: [`World::snapshot`] copies each entity once under its lock
//! and turns models, lights and the active camera into a flat [`Scene`].

use std::collections::HashMap;
use std::sync::Arc;

use glam::{Mat4, Vec3, Vec4};

use super::held::Held;
use super::properties::light_type_of;
use super::{EntityCell, EntityId, EntityKind, World, WorldError, local_transform, lock, props, read, write};
use crate::property::{MaterialId, MeshId, PropertyStore, RenderMask, Value};
use crate::scene::{Object, Scene};
use crate::{Attenuation, Camera, Light, LightKind, LightType, Projection};

impl World {
    /// Calls `f` for every entity, parents first (the thesis's recursive update).
    pub fn update(&self, mut f: impl FnMut(EntityId)) {
        for id in self.depth_first() {
            if self.exists(id) {
                f(id);
            }
        }
    }

    /// Runs `f` so that its writes reach snapshots together: a snapshot taken on another thread
    /// sees all of them or none. Spawns, despawns, reparenting and camera changes made in `f` are
    /// included. Batches run one at a time, so two that write the same entities never interleave;
    /// a batch inside a batch is part of the outer one. Writes outside any batch do not wait.
    ///
    /// Without a batch, a snapshot is consistent per entity only. Snapshots and other batches wait
    /// for a running batch, so keep `f` short. Refused with [`WorldError::Reentrant`] inside a
    /// [`World::with_properties`] or [`World::update_material`] closure.
    pub fn batch<R>(&self, f: impl FnOnce(&World) -> R) -> Result<R, WorldError> {
        if self.in_batch() {
            return Ok(f(self));
        }
        self.may_take_outer_lock("World::batch")?;
        // Batches take turns on their own lock, then share the gate, so a snapshot (which takes
        // the gate exclusively, and is preferred by it) waits for at most the one batch running
        // and is never starved by a queue of them.
        let _turn = lock(&self.inner.batch_turn);
        let _gate = read(&self.inner.gate);
        let _held = self.hold(Held::Batch);
        Ok(f(self))
    }

    /// A consistent, render-ready copy of the world: every entity is read once under its own
    /// lock, and no [`World::batch`] is half done.
    ///
    /// # Panics
    ///
    /// Inside a [`World::with_properties`] closure of this world on the same thread, where it
    /// would deadlock; [`World::try_snapshot`] returns the error instead. Nothing a script or a
    /// file does can call it there.
    pub fn snapshot(&self) -> Scene {
        self.try_snapshot().unwrap_or_else(|e| panic!("{e}"))
    }

    /// [`World::snapshot`], or [`WorldError::Reentrant`] inside a [`World::with_properties`]
    /// closure. Inside a batch or an [`World::update_material`] closure on the same thread it
    /// does not wait for other batches (that could deadlock), so it is consistent per entity
    /// only, and it sees the enclosing batch's writes so far.
    pub fn try_snapshot(&self) -> Result<Scene, WorldError> {
        self.may_lock_entity("World::snapshot")?;
        let _gate = (!self.in_batch() && !self.editing_material()).then(|| write(&self.inner.gate));
        Ok(self.copy_scene())
    }

    fn copy_scene(&self) -> Scene {
        struct Copied {
            kind: EntityKind,
            properties: PropertyStore,
        }
        let order: Vec<(EntityId, Option<EntityId>)> = {
            let hierarchy = read(&self.inner.hierarchy);
            let mut out = Vec::with_capacity(hierarchy.len());
            let mut stack = vec![self.inner.root];
            while let Some(id) = stack.pop() {
                if let Some(node) = hierarchy.get(&id) {
                    out.push((id, node.parent));
                    stack.extend(node.children.iter().rev());
                }
            }
            out
        };
        let cells: Vec<(EntityId, Option<EntityId>, Arc<EntityCell>)> = {
            let entities = read(&self.inner.entities);
            order.into_iter().filter_map(|(id, parent)| entities.get(&id).map(|c| (id, parent, c.clone()))).collect()
        };
        let mut world_from_local: HashMap<EntityId, (Mat4, bool)> = HashMap::with_capacity(cells.len());
        let mut copied = Vec::with_capacity(cells.len());
        for (id, parent, cell) in cells {
            let properties = lock(&cell.state).properties.clone();
            let (parent_m, parent_visible) =
                parent.and_then(|p| world_from_local.get(&p).copied()).unwrap_or((Mat4::IDENTITY, true));
            let visible = parent_visible && properties.get_or(props::VISIBLE, true).unwrap_or(true);
            world_from_local.insert(id, (parent_m * local_transform(&properties), visible));
            copied.push((id, Copied { kind: cell.kind, properties }));
        }

        let assets = read(&self.inner.assets);
        let mut scene = Scene {
            meshes: assets.meshes.clone(),
            textures: assets.textures.clone(),
            materials: assets.materials.clone(),
            ..Scene::default()
        };
        drop(assets);
        let active = *lock(&self.inner.active_camera);
        let mut first_camera = None;
        for (id, c) in &copied {
            let (m, visible) = world_from_local[id];
            match c.kind {
                EntityKind::Model if visible => {
                    let (Ok(mesh), Ok(material)) = (
                        c.properties.get_as::<MeshId>(props::MESH),
                        c.properties.get_as::<MaterialId>(props::MATERIAL),
                    ) else {
                        continue;
                    };
                    if (mesh.0 as usize) < scene.meshes.len() && (material.0 as usize) < scene.materials.len() {
                        scene.objects.push(Object {
                            mesh: mesh.0 as usize,
                            material: material.0 as usize,
                            world_from_local: m,
                            user_uniforms: user_uniforms(&c.properties),
                        });
                    }
                }
                EntityKind::Light if visible => scene.lights.push(light_from(&c.properties, m)),
                EntityKind::Camera => {
                    let camera = camera_from(&c.properties, m);
                    if Some(*id) == active {
                        scene.camera = camera;
                        first_camera = None;
                    } else if first_camera.is_none() && active.is_none() {
                        first_camera = Some(camera);
                    }
                }
                _ => {}
            }
        }
        if let Some(camera) = first_camera {
            scene.camera = camera;
        }
        scene
    }
}

/// An object's forward-masked properties as shader values (see [`Object::user_uniforms`]).
fn user_uniforms(p: &PropertyStore) -> Vec<(Arc<str>, Vec4)> {
    p.for_pass(RenderMask::FORWARD)
        .filter_map(|(name, value)| {
            let v = match value {
                Value::Bool(b) => Vec4::new(f32::from(u8::from(*b)), 0.0, 0.0, 0.0),
                Value::Int(i) => Vec4::new(*i as f32, 0.0, 0.0, 0.0),
                Value::Float(f) => Vec4::new(*f, 0.0, 0.0, 0.0),
                Value::Vec2(v) => v.extend(0.0).extend(0.0),
                Value::Vec3(v) => v.extend(0.0),
                Value::Vec4(v) | Value::Color(v) => *v,
                Value::Quat(q) => Vec4::from(*q),
                _ => return None,
            };
            Some((Arc::from(name), v))
        })
        .take(crate::scene::USER_UNIFORMS)
        .collect()
}

fn light_from(p: &PropertyStore, world_from_local: Mat4) -> Light {
    let color =
        p.get_color(props::COLOR).unwrap_or(Vec4::ONE).truncate() * p.get_or(props::INTENSITY, 1.0f32).unwrap_or(1.0);
    let ambient = p.get_or(props::AMBIENT, 0.0f32).unwrap_or(0.0);
    let a = p.get_or(props::ATTENUATION, Vec3::new(1.0, 0.0, 0.0)).unwrap_or(Vec3::X);
    let attenuation = Attenuation { constant: a.x, linear: a.y, quadratic: a.z };
    let position = world_from_local.transform_point3(Vec3::ZERO);
    let direction = world_from_local.transform_vector3(Vec3::NEG_Z).normalize_or(Vec3::NEG_Z);
    let light_type = match p.get(props::LIGHT_TYPE) {
        None => LightType::Point,
        Some(value) => light_type_of(value).unwrap_or_else(|| {
            debug_assert!(false, "World::set and with_properties refuse a light type of {value:?}");
            LightType::Point
        }),
    };
    let kind = match light_type {
        LightType::Point => LightKind::Point { position, attenuation },
        LightType::Directional => LightKind::Directional { direction },
        LightType::Spot => LightKind::Spot {
            position,
            direction,
            attenuation,
            inner_angle: p.get_or(props::INNER_ANGLE, 0.35f32).unwrap_or(0.35),
            outer_angle: p.get_or(props::OUTER_ANGLE, 0.5f32).unwrap_or(0.5),
        },
    };
    let range = p.get_as::<f32>(props::RANGE).ok().filter(|r| r.is_finite() && *r > 0.0);
    Light { kind, color, ambient, range }
}

fn camera_from(p: &PropertyStore, world_from_local: Mat4) -> Camera {
    let position = world_from_local.transform_point3(Vec3::ZERO);
    let forward = world_from_local.transform_vector3(Vec3::NEG_Z).normalize_or(Vec3::NEG_Z);
    let up = world_from_local.transform_vector3(Vec3::Y).normalize_or(Vec3::Y);
    let near = p.get_or(props::NEAR, 0.1f32).unwrap_or(0.1).max(1e-4);
    let far = p.get_or(props::FAR, 200.0f32).unwrap_or(200.0).max(near * 2.0);
    let projection = match p.get_as::<f32>(props::ORTHO_HEIGHT) {
        Ok(height) => Projection::Orthographic { height: height.max(1e-4), near, far },
        Err(_) => {
            Projection::Perspective { fov_y: p.get_or(props::FOV_Y, 0.8f32).unwrap_or(0.8).clamp(0.01, 3.1), near, far }
        }
    };
    Camera { position, target: position + forward, up, projection }
}
