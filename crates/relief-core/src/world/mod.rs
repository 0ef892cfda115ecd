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
//! Where several locks are held at once they are taken in one order: hierarchy, entities, one
//! entity's state, active camera.
//!
//! The `World` type and its shared state live here; its methods are spread by concern over
//! `hierarchy.rs` (adding, removing and moving entities, the active camera), `properties.rs`
//! (reading and writing them, with the engine's own properties checked), `assets.rs` (meshes,
//! textures, materials), `builders.rs` (`spawn_model`, `spawn_point_light`, …) and `snapshot.rs`
//! (the world as a render-ready [`crate::scene::Scene`]).

mod assets;
mod builders;
mod held;
mod hierarchy;
mod properties;
mod snapshot;

use std::collections::HashMap;
use std::sync::atomic::AtomicU64;
use std::sync::{Arc, Mutex, MutexGuard, RwLock, RwLockReadGuard, RwLockWriteGuard};

use crate::property::{PropertyError, PropertyStore, Value};

pub use builders::rotation_towards;
pub use properties::local_transform;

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
    /// String naming a [`crate::LightType`]: `point`, `directional` or `spot`; absent means point.
    /// Any other value is refused when it is written. Directional and spot lights shine along the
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
    /// Float, radians: a spot light's fully lit half-angle (0.35 when absent).
    pub const INNER_ANGLE: &str = "inner_angle";
    /// Float, radians: the half-angle beyond which a spot light gives nothing (0.5 when absent).
    pub const OUTER_ANGLE: &str = "outer_angle";
    /// Float, radians: a perspective camera's vertical field of view.
    pub const FOV_Y: &str = "fov_y";
    /// Float: an orthographic camera's visible height; present means orthographic.
    pub const ORTHO_HEIGHT: &str = "ortho_height";
    /// Float, scene units: a camera's near-plane distance (0.1 when absent, at least 1e-4).
    pub const NEAR: &str = "near";
    /// Float, scene units: a camera's far-plane distance (200 when absent, at least twice `near`).
    pub const FAR: &str = "far";
}

/// An entity's identity; never reused within a world. Ids grow in spawn order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct EntityId(pub u64);

/// What the renderer does with an entity (the thesis's "classes that create entities").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EntityKind {
    /// A grouping node: transform and properties only.
    Entity,
    /// Drawn: its `mesh` with its `material`, at its world transform, while visible.
    Model,
    /// A viewpoint looking down its local −Z with +Y up; the active one is the snapshot's camera.
    Camera,
    /// A light source of its `light_type`, placed and aimed (local −Z) by its transform.
    Light,
}

impl EntityKind {
    /// The lower-case name messages and scripts use: `entity`, `model`, `camera` or `light`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Entity => "entity",
            Self::Model => "model",
            Self::Camera => "camera",
            Self::Light => "light",
        }
    }
}

/// A world operation that cannot be done; entity ids are the inner numbers of [`EntityId`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorldError {
    /// The entity id was never spawned or has been despawned.
    #[error("entity {0} does not exist (it may have been removed)")]
    NoEntity(u64),
    /// A property read or write of an existing entity failed.
    #[error("entity {entity} (`{name}`): {source}")]
    Property {
        /// The entity's id.
        entity: u64,
        /// The entity's name, as given to [`World::spawn`].
        name: String,
        /// What was wrong with the property.
        source: PropertyError,
    },
    /// [`World::reparent`] would put an entity below itself.
    #[error("cannot make entity {child} a child of {parent}: {parent} is {child} or one of its descendants")]
    Cycle {
        /// The entity being moved.
        child: u64,
        /// The parent it was to move under.
        parent: u64,
    },
    /// The root was passed to [`World::despawn`] or [`World::reparent`].
    #[error("the root entity cannot be removed or moved")]
    Root,
    /// A call made inside a closure the World runs under a lock, which would wait for a lock the
    /// thread already holds or take locks out of order (and so could deadlock).
    #[error(
        "{call} cannot be called inside a {callback} closure on the same thread (it would wait for \
         a lock the closure holds); make the call after the closure returns"
    )]
    Reentrant {
        /// The refused call, such as `World::set`.
        call: &'static str,
        /// The closure it was called from, such as `World::with_properties`.
        callback: &'static str,
    },
    /// A mesh, material or texture handle that this world never handed out.
    #[error("{kind} handle {id} does not exist")]
    NoAsset {
        /// `mesh`, `material` or `texture`.
        kind: &'static str,
        /// The handle's index.
        id: u32,
    },
}

/// A property change, recorded for entities that asked to be told (see [`World::watch`]): one
/// per property that changed since the changes were last taken, however often it was written.
#[derive(Clone, Debug, PartialEq)]
pub struct PropertyChange {
    /// The watched entity.
    pub entity: EntityId,
    /// The property written.
    pub name: String,
    /// Its value before the first write since the changes were last taken; `None` when that write
    /// created it.
    pub old: Option<Value>,
    /// The value stored by the last write (after an integer's widening to a float).
    pub new: Value,
}

/// Changes since the last [`World::take_changes`], one entry per (entity, property), in the order
/// of each one's first write; bounded by the number of watched properties, not of writes.
#[derive(Debug, Default)]
struct ChangeLog {
    changes: Vec<PropertyChange>,
    index: HashMap<(EntityId, String), usize>,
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

impl EntityCell {
    fn new(kind: EntityKind, name: &str) -> Self {
        let mut properties = PropertyStore::default();
        properties::transform_defaults(&mut properties);
        Self { kind, state: Mutex::new(EntityState { name: name.into(), properties, watched: false }) }
    }
}

#[derive(Debug, Default)]
struct Node {
    parent: Option<EntityId>,
    children: Vec<EntityId>,
}

#[derive(Debug)]
struct Inner {
    next_id: AtomicU64,
    root: EntityId,
    entities: RwLock<HashMap<EntityId, Arc<EntityCell>>>,
    hierarchy: RwLock<HashMap<EntityId, Node>>,
    assets: RwLock<assets::Assets>,
    active_camera: Mutex<Option<EntityId>>,
    changes: Mutex<ChangeLog>,
    /// Held shared by the running [`World::batch`] and exclusively by a snapshot.
    gate: RwLock<()>,
    /// Held by the running [`World::batch`], so batches take turns.
    batch_turn: Mutex<()>,
    /// Held while an [`World::update_material`] closure runs, so two edits cannot lose each
    /// other's changes.
    material_edit: Mutex<()>,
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

impl World {
    /// An empty world: only the root entity, no assets, no active camera.
    pub fn new() -> Self {
        let root = EntityId(0);
        let inner = Inner {
            next_id: AtomicU64::new(1),
            root,
            entities: RwLock::new(HashMap::from([(root, Arc::new(EntityCell::new(EntityKind::Entity, "root")))])),
            hierarchy: RwLock::new(HashMap::from([(root, Node::default())])),
            assets: RwLock::new(assets::Assets::default()),
            active_camera: Mutex::new(None),
            changes: Mutex::new(ChangeLog::default()),
            gate: RwLock::new(()),
            batch_turn: Mutex::new(()),
            material_edit: Mutex::new(()),
        };
        Self { inner: Arc::new(inner) }
    }

    /// The root entity, parent of every top-level entity; it cannot be removed or moved.
    pub fn root(&self) -> EntityId {
        self.inner.root
    }

    fn cell(&self, id: EntityId) -> Result<Arc<EntityCell>, WorldError> {
        read(&self.inner.entities).get(&id).cloned().ok_or(WorldError::NoEntity(id.0))
    }
}
