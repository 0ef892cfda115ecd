//! The entity hierarchy (the thesis's chapter 7.2): one root, every entity a property container
//! with a local transform, composed parent × local down the tree. Cameras, lights and models are
//! entities whose properties the renderer understands; the `spawn_*` builders set them up so a user
//! never needs the names.
//!
//! Thread safety: a [`World`] is a cheap clonable handle, `Send + Sync`. Every entity has its own
//! lock, held only for the duration of one read or write, so any thread can read or write any
//! property while the renderer runs; the hierarchy has a separate lock taken only to add, remove or
//! move entities and, briefly, to list them. [`World::snapshot`] copies each entity under its lock
//! once, so a frame never sees a torn matrix or half of a transform; no lock is held across a frame.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, RwLock, RwLockReadGuard, RwLockWriteGuard};

use glam::{Mat4, Quat, Vec3, Vec4};

use crate::property::{FromValue, MaterialId, MeshId, PropertyError, PropertyStore, RenderMask, TextureId, Value};
use crate::scene::{Object, Scene};
use crate::texture::Texture;
use crate::{Attenuation, Camera, Light, LightKind, Material, Mesh, Projection};

/// Property names the engine reads. Scripts use the same names (`cube.position = …`).
pub mod props {
    /// Vec3, local translation.
    pub const POSITION: &str = "position";
    /// Quat, local rotation.
    pub const ROTATION: &str = "rotation";
    /// Vec3, local scale.
    pub const SCALE: &str = "scale";
    /// Bool; a hidden entity is not drawn and hides its children.
    pub const VISIBLE: &str = "visible";
    /// Mesh handle of a model.
    pub const MESH: &str = "mesh";
    /// Material handle of a model.
    pub const MATERIAL: &str = "material";
    /// String: `point`, `directional` or `spot`. Directional and spot lights shine along the
    /// entity's local −Z.
    pub const LIGHT_TYPE: &str = "light_type";
    /// Colour (linear RGB) of a light.
    pub const COLOR: &str = "color";
    /// Float multiplier of a light's colour.
    pub const INTENSITY: &str = "intensity";
    /// Float: the thesis's ambient coefficient.
    pub const AMBIENT: &str = "ambient";
    /// Vec3: constant, linear and quadratic attenuation (equation 21).
    pub const ATTENUATION: &str = "attenuation";
    /// Float, scene units: where a point or spot light ends (glTF's `range`); absent, the range
    /// follows from the attenuation and the 1/256 cut-off.
    pub const RANGE: &str = "range";
    /// Floats, radians: spot cone half-angles.
    pub const INNER_ANGLE: &str = "inner_angle";
    pub const OUTER_ANGLE: &str = "outer_angle";
    /// Float, radians: a perspective camera's vertical field of view.
    pub const FOV_Y: &str = "fov_y";
    /// Float: an orthographic camera's visible height; present means orthographic.
    pub const ORTHO_HEIGHT: &str = "ortho_height";
    pub const NEAR: &str = "near";
    pub const FAR: &str = "far";
}

/// An entity's identity; never reused within a world.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct EntityId(pub u64);

/// What the renderer does with an entity (the thesis's "classes that create entities").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EntityKind {
    /// A grouping node: transform and properties only.
    Entity,
    Model,
    Camera,
    Light,
}

impl EntityKind {
    pub fn name(self) -> &'static str {
        match self {
            Self::Entity => "entity",
            Self::Model => "model",
            Self::Camera => "camera",
            Self::Light => "light",
        }
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorldError {
    #[error("entity {0} does not exist (it may have been removed)")]
    NoEntity(u64),
    #[error("entity {entity} (`{name}`): {source}")]
    Property { entity: u64, name: String, source: PropertyError },
    #[error("cannot make entity {child} a child of {parent}: {parent} is {child} or one of its descendants")]
    Cycle { child: u64, parent: u64 },
    #[error("the root entity cannot be removed or moved")]
    Root,
    #[error("{kind} handle {id} does not exist")]
    NoAsset { kind: &'static str, id: u32 },
}

/// A property change, recorded for entities that asked to be told (see [`World::watch`]).
#[derive(Clone, Debug, PartialEq)]
pub struct PropertyChange {
    pub entity: EntityId,
    pub name: String,
    pub old: Option<Value>,
    pub new: Value,
}

#[derive(Debug)]
struct EntityState {
    name: String,
    properties: PropertyStore,
    watched: bool,
}

#[derive(Debug)]
struct EntityCell {
    kind: EntityKind,
    state: Mutex<EntityState>,
}

#[derive(Debug, Default)]
struct Node {
    parent: Option<EntityId>,
    children: Vec<EntityId>,
}

#[derive(Debug, Default)]
struct Assets {
    meshes: Vec<Arc<Mesh>>,
    mesh_extras: Vec<Option<Arc<crate::scene::MeshExtras>>>,
    textures: Vec<Arc<Texture>>,
    materials: Vec<Material>,
}

#[derive(Debug)]
struct Inner {
    next_id: AtomicU64,
    root: EntityId,
    entities: RwLock<HashMap<EntityId, Arc<EntityCell>>>,
    hierarchy: RwLock<HashMap<EntityId, Node>>,
    assets: RwLock<Assets>,
    active_camera: Mutex<Option<EntityId>>,
    changes: Mutex<Vec<PropertyChange>>,
}

/// A handle to a shared entity hierarchy and its assets.
#[derive(Clone, Debug)]
pub struct World {
    inner: Arc<Inner>,
}

impl Default for World {
    fn default() -> Self {
        Self::new()
    }
}

// Poisoning means another thread panicked mid-write of one value; the data is still a whole value
// (every write replaces one), so recover rather than spread the panic.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}
fn read<T>(m: &RwLock<T>) -> RwLockReadGuard<'_, T> {
    m.read().unwrap_or_else(|e| e.into_inner())
}
fn write<T>(m: &RwLock<T>) -> RwLockWriteGuard<'_, T> {
    m.write().unwrap_or_else(|e| e.into_inner())
}

fn transform_defaults(store: &mut PropertyStore) {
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

impl World {
    pub fn new() -> Self {
        let root = EntityId(0);
        let mut properties = PropertyStore::default();
        transform_defaults(&mut properties);
        let cell = EntityCell {
            kind: EntityKind::Entity,
            state: Mutex::new(EntityState { name: "root".into(), properties, watched: false }),
        };
        let inner = Inner {
            next_id: AtomicU64::new(1),
            root,
            entities: RwLock::new(HashMap::from([(root, Arc::new(cell))])),
            hierarchy: RwLock::new(HashMap::from([(root, Node::default())])),
            assets: RwLock::new(Assets::default()),
            active_camera: Mutex::new(None),
            changes: Mutex::new(Vec::new()),
        };
        Self { inner: Arc::new(inner) }
    }

    pub fn root(&self) -> EntityId {
        self.inner.root
    }

    fn cell(&self, id: EntityId) -> Result<Arc<EntityCell>, WorldError> {
        read(&self.inner.entities).get(&id).cloned().ok_or(WorldError::NoEntity(id.0))
    }

    /// Adds an entity under `parent` with the default transform.
    pub fn spawn(&self, parent: EntityId, kind: EntityKind, name: &str) -> Result<EntityId, WorldError> {
        let mut hierarchy = write(&self.inner.hierarchy);
        let parent_node = hierarchy.get_mut(&parent).ok_or(WorldError::NoEntity(parent.0))?;
        let id = EntityId(self.inner.next_id.fetch_add(1, Ordering::Relaxed));
        parent_node.children.push(id);
        hierarchy.insert(id, Node { parent: Some(parent), children: Vec::new() });
        let mut properties = PropertyStore::default();
        transform_defaults(&mut properties);
        let cell =
            EntityCell { kind, state: Mutex::new(EntityState { name: name.into(), properties, watched: false }) };
        write(&self.inner.entities).insert(id, Arc::new(cell));
        Ok(id)
    }

    /// Removes an entity and all its descendants.
    pub fn despawn(&self, id: EntityId) -> Result<(), WorldError> {
        if id == self.inner.root {
            return Err(WorldError::Root);
        }
        let mut hierarchy = write(&self.inner.hierarchy);
        let node = hierarchy.get(&id).ok_or(WorldError::NoEntity(id.0))?;
        if let Some(parent) = node.parent.and_then(|p| hierarchy.get_mut(&p)) {
            parent.children.retain(|&c| c != id);
        }
        let mut stack = vec![id];
        let mut entities = write(&self.inner.entities);
        while let Some(e) = stack.pop() {
            if let Some(node) = hierarchy.remove(&e) {
                stack.extend(node.children);
            }
            entities.remove(&e);
        }
        Ok(())
    }

    /// Moves `id` under `new_parent`, keeping its local transform.
    pub fn reparent(&self, id: EntityId, new_parent: EntityId) -> Result<(), WorldError> {
        if id == self.inner.root {
            return Err(WorldError::Root);
        }
        let mut hierarchy = write(&self.inner.hierarchy);
        if !hierarchy.contains_key(&id) {
            return Err(WorldError::NoEntity(id.0));
        }
        // Walk up from the new parent: finding `id` means the move would make a cycle.
        let mut cursor = Some(new_parent);
        while let Some(c) = cursor {
            if c == id {
                return Err(WorldError::Cycle { child: id.0, parent: new_parent.0 });
            }
            cursor = hierarchy.get(&c).ok_or(WorldError::NoEntity(c.0))?.parent;
        }
        let old_parent = hierarchy.get(&id).and_then(|n| n.parent);
        if let Some(p) = old_parent.and_then(|p| hierarchy.get_mut(&p)) {
            p.children.retain(|&c| c != id);
        }
        if let Some(p) = hierarchy.get_mut(&new_parent) {
            p.children.push(id);
        }
        if let Some(n) = hierarchy.get_mut(&id) {
            n.parent = Some(new_parent);
        }
        Ok(())
    }

    pub fn exists(&self, id: EntityId) -> bool {
        read(&self.inner.entities).contains_key(&id)
    }

    pub fn parent(&self, id: EntityId) -> Result<Option<EntityId>, WorldError> {
        read(&self.inner.hierarchy).get(&id).map(|n| n.parent).ok_or(WorldError::NoEntity(id.0))
    }

    pub fn children(&self, id: EntityId) -> Result<Vec<EntityId>, WorldError> {
        read(&self.inner.hierarchy).get(&id).map(|n| n.children.clone()).ok_or(WorldError::NoEntity(id.0))
    }

    pub fn kind(&self, id: EntityId) -> Result<EntityKind, WorldError> {
        Ok(self.cell(id)?.kind)
    }

    pub fn name(&self, id: EntityId) -> Result<String, WorldError> {
        Ok(lock(&self.cell(id)?.state).name.clone())
    }

    /// All entities, parents before children, in child order (the thesis's recursive walk).
    pub fn depth_first(&self) -> Vec<EntityId> {
        let hierarchy = read(&self.inner.hierarchy);
        let mut out = Vec::with_capacity(hierarchy.len());
        let mut stack = vec![self.inner.root];
        while let Some(id) = stack.pop() {
            out.push(id);
            if let Some(node) = hierarchy.get(&id) {
                stack.extend(node.children.iter().rev());
            }
        }
        out
    }

    /// Runs `f` on an entity's properties under its lock, so several reads or writes are atomic
    /// with respect to every other thread and to snapshots.
    pub fn with_properties<R>(&self, id: EntityId, f: impl FnOnce(&mut PropertyStore) -> R) -> Result<R, WorldError> {
        let cell = self.cell(id)?;
        let mut state = lock(&cell.state);
        Ok(f(&mut state.properties))
    }

    /// Sets one property; returns the value it replaced.
    pub fn set(&self, id: EntityId, name: &str, value: Value) -> Result<Option<Value>, WorldError> {
        let cell = self.cell(id)?;
        let mut state = lock(&cell.state);
        let new = value.clone();
        let old = state.properties.set(name, value).map_err(|source| WorldError::Property {
            entity: id.0,
            name: state.name.clone(),
            source,
        })?;
        if state.watched {
            let new = state.properties.get(name).cloned().unwrap_or(new);
            lock(&self.inner.changes).push(PropertyChange { entity: id, name: name.into(), old: old.clone(), new });
        }
        Ok(old)
    }

    pub fn set_with_mask(&self, id: EntityId, name: &str, value: Value, mask: RenderMask) -> Result<(), WorldError> {
        self.set(id, name, value)?;
        self.with_properties(id, |p| p.set_mask(name, mask))?.map_err(|source| WorldError::Property {
            entity: id.0,
            name: name.into(),
            source,
        })
    }

    pub fn get(&self, id: EntityId, name: &str) -> Result<Value, WorldError> {
        let cell = self.cell(id)?;
        let state = lock(&cell.state);
        state.properties.get(name).cloned().ok_or_else(|| WorldError::Property {
            entity: id.0,
            name: state.name.clone(),
            source: PropertyError::Missing { name: name.into() },
        })
    }

    pub fn get_as<T: FromValue>(&self, id: EntityId, name: &str) -> Result<T, WorldError> {
        let cell = self.cell(id)?;
        let state = lock(&cell.state);
        state.properties.get_as(name).map_err(|source| WorldError::Property {
            entity: id.0,
            name: state.name.clone(),
            source,
        })
    }

    pub fn remove_property(&self, id: EntityId, name: &str) -> Result<Option<Value>, WorldError> {
        self.with_properties(id, |p| p.remove(name))
    }

    pub fn list(&self, id: EntityId) -> Result<Vec<(String, crate::property::ValueType, RenderMask)>, WorldError> {
        self.with_properties(id, |p| p.list())
    }

    /// Records every later change of this entity's properties for [`World::take_changes`].
    pub fn watch(&self, id: EntityId, on: bool) -> Result<(), WorldError> {
        let cell = self.cell(id)?;
        lock(&cell.state).watched = on;
        Ok(())
    }

    /// Changes recorded since the last call, oldest first.
    pub fn take_changes(&self) -> Vec<PropertyChange> {
        std::mem::take(&mut *lock(&self.inner.changes))
    }

    /// `world_from_local` of an entity: its parents' transforms composed with its own.
    pub fn world_transform(&self, id: EntityId) -> Result<Mat4, WorldError> {
        let mut chain = Vec::new();
        let mut cursor = Some(id);
        {
            let hierarchy = read(&self.inner.hierarchy);
            while let Some(c) = cursor {
                chain.push(c);
                cursor = hierarchy.get(&c).ok_or(WorldError::NoEntity(c.0))?.parent;
            }
        }
        let mut m = Mat4::IDENTITY;
        for c in chain.iter().rev() {
            m *= self.with_properties(*c, |p| local_transform(p))?;
        }
        Ok(m)
    }

    pub fn set_active_camera(&self, id: EntityId) -> Result<(), WorldError> {
        if self.kind(id)? != EntityKind::Camera {
            return Err(WorldError::Property {
                entity: id.0,
                name: self.name(id)?,
                source: PropertyError::Invalid {
                    name: "camera".into(),
                    value: self.kind(id)?.name().into(),
                    why: "only a camera entity can be the active camera",
                },
            });
        }
        *lock(&self.inner.active_camera) = Some(id);
        Ok(())
    }

    // ---- assets ----

    pub fn add_mesh(&self, mesh: Mesh) -> MeshId {
        self.add_mesh_with_extras(mesh, None)
    }

    /// A mesh with a second UV set or vertex colours (see [`crate::scene::MeshExtras`]).
    pub fn add_mesh_with_extras(&self, mesh: Mesh, extras: Option<crate::scene::MeshExtras>) -> MeshId {
        let mut assets = write(&self.inner.assets);
        assets.meshes.push(Arc::new(mesh));
        assets.mesh_extras.push(extras.map(Arc::new));
        MeshId(assets.meshes.len() as u32 - 1)
    }

    pub fn add_texture(&self, texture: Texture) -> TextureId {
        let mut assets = write(&self.inner.assets);
        assets.textures.push(Arc::new(texture));
        TextureId(assets.textures.len() as u32 - 1)
    }

    pub fn add_material(&self, material: Material) -> MaterialId {
        let mut assets = write(&self.inner.assets);
        assets.materials.push(material);
        MaterialId(assets.materials.len() as u32 - 1)
    }

    pub fn material(&self, id: MaterialId) -> Result<Material, WorldError> {
        read(&self.inner.assets)
            .materials
            .get(id.0 as usize)
            .cloned()
            .ok_or(WorldError::NoAsset { kind: "material", id: id.0 })
    }

    /// Changes a material in place (all models using it see the change next frame).
    pub fn update_material<R>(&self, id: MaterialId, f: impl FnOnce(&mut Material) -> R) -> Result<R, WorldError> {
        let mut assets = write(&self.inner.assets);
        let texture_count = assets.textures.len();
        let m = assets.materials.get_mut(id.0 as usize).ok_or(WorldError::NoAsset { kind: "material", id: id.0 })?;
        let mut edited = m.clone();
        let r = f(&mut edited);
        for t in [
            edited.diffuse_texture,
            edited.normal_texture,
            edited.emissive_texture,
            edited.occlusion_texture,
            edited.metallic_roughness_texture,
        ]
        .into_iter()
        .flatten()
        {
            if t >= texture_count {
                return Err(WorldError::NoAsset { kind: "texture", id: t as u32 });
            }
        }
        *m = edited;
        Ok(r)
    }

    pub fn mesh_count(&self) -> usize {
        read(&self.inner.assets).meshes.len()
    }

    pub fn texture_count(&self) -> usize {
        read(&self.inner.assets).textures.len()
    }

    // ---- builders ----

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

    fn spawn_light(&self, parent: EntityId, name: &str, kind: &str, color: Vec3) -> Result<EntityId, WorldError> {
        let id = self.spawn(parent, EntityKind::Light, name)?;
        self.with_properties(id, |p| {
            let a = Attenuation::default();
            let _ = p.set(props::LIGHT_TYPE, Value::String(kind.into()));
            let _ = p.set(props::COLOR, Value::Color(color.extend(1.0)));
            let _ = p.set(props::INTENSITY, Value::Float(1.0));
            let _ = p.set(props::AMBIENT, Value::Float(0.0));
            let _ = p.set(props::ATTENUATION, Value::Vec3(Vec3::new(a.constant, a.linear, a.quadratic)));
            let _ = p.set(props::INNER_ANGLE, Value::Float(0.35));
            let _ = p.set(props::OUTER_ANGLE, Value::Float(0.5));
        })?;
        Ok(id)
    }

    pub fn spawn_point_light(
        &self,
        parent: EntityId,
        name: &str,
        position: Vec3,
        color: Vec3,
    ) -> Result<EntityId, WorldError> {
        let id = self.spawn_light(parent, name, "point", color)?;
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
        let id = self.spawn_light(parent, name, "directional", color)?;
        self.set(id, props::ROTATION, Value::Quat(rotation_towards(direction)))?;
        Ok(id)
    }

    pub fn spawn_spot_light(
        &self,
        parent: EntityId,
        name: &str,
        position: Vec3,
        direction: Vec3,
        color: Vec3,
    ) -> Result<EntityId, WorldError> {
        let id = self.spawn_light(parent, name, "spot", color)?;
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
        let mut active = lock(&self.inner.active_camera);
        if active.is_none() {
            *active = Some(id);
        }
        Ok(id)
    }

    // ---- the frame ----

    /// Calls `f` for every entity, parents first (the thesis's recursive update).
    pub fn update(&self, mut f: impl FnMut(EntityId)) {
        for id in self.depth_first() {
            if self.exists(id) {
                f(id);
            }
        }
    }

    /// A consistent, render-ready copy of the world: every entity is read once under its own lock.
    pub fn snapshot(&self) -> Scene {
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
            mesh_extras: assets.mesh_extras.clone(),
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
                        });
                        scene.user_uniforms.push(user_uniforms(&c.properties));
                    }
                }
                EntityKind::Light if visible => {
                    if let Some(light) = light_from(&c.properties, m) {
                        scene.lights.push(light);
                    }
                }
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

/// An object's forward-masked properties as shader values (see `Scene::user_uniforms`).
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

/// The rotation that turns local −Z (the way lights and cameras face) towards `direction`.
pub fn rotation_towards(direction: Vec3) -> Quat {
    let d = direction.normalize_or(Vec3::NEG_Z);
    // Keep +Y up where possible, as a look-at would, instead of the shortest arc's arbitrary roll.
    let up = if d.cross(Vec3::Y).length_squared() < 1e-8 { Vec3::Z } else { Vec3::Y };
    let world_from_view = glam::camera::rh::view::look_to_mat4(Vec3::ZERO, d, up).inverse();
    Quat::from_mat4(&world_from_view).normalize()
}

fn light_from(p: &PropertyStore, world_from_local: Mat4) -> Option<Light> {
    let color =
        p.get_color(props::COLOR).unwrap_or(Vec4::ONE).truncate() * p.get_or(props::INTENSITY, 1.0f32).unwrap_or(1.0);
    let ambient = p.get_or(props::AMBIENT, 0.0f32).unwrap_or(0.0);
    let a = p.get_or(props::ATTENUATION, Vec3::new(1.0, 0.0, 0.0)).unwrap_or(Vec3::X);
    let attenuation = Attenuation { constant: a.x, linear: a.y, quadratic: a.z };
    let position = world_from_local.transform_point3(Vec3::ZERO);
    let direction = world_from_local.transform_vector3(Vec3::NEG_Z).normalize_or(Vec3::NEG_Z);
    let kind = match p.get_as::<Arc<str>>(props::LIGHT_TYPE).ok().as_deref().unwrap_or("point") {
        "directional" => LightKind::Directional { direction },
        "spot" => LightKind::Spot {
            position,
            direction,
            attenuation,
            inner_angle: p.get_or(props::INNER_ANGLE, 0.35f32).unwrap_or(0.35),
            outer_angle: p.get_or(props::OUTER_ANGLE, 0.5f32).unwrap_or(0.5),
        },
        "point" => LightKind::Point { position, attenuation },
        _ => return None,
    };
    let range = p.get_as::<f32>(props::RANGE).ok().filter(|r| r.is_finite() && *r > 0.0);
    Some(Light { kind, color, ambient, range })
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
