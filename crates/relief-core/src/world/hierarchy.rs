//! The tree of entities: adding, removing and moving them, walking it, composing transforms down
//! it, and which camera is active.

use std::sync::Arc;
use std::sync::atomic::Ordering;

use glam::Mat4;

use super::{EntityCell, EntityId, EntityKind, Node, World, WorldError, lock, read, write};
use crate::property::PropertyError;

impl World {
    /// Adds an entity under `parent` with the default transform.
    pub fn spawn(&self, parent: EntityId, kind: EntityKind, name: &str) -> Result<EntityId, WorldError> {
        let mut hierarchy = write(&self.inner.hierarchy);
        let parent_node = hierarchy.get_mut(&parent).ok_or(WorldError::NoEntity(parent.0))?;
        let id = EntityId(self.inner.next_id.fetch_add(1, Ordering::Relaxed));
        parent_node.children.push(id);
        hierarchy.insert(id, Node { parent: Some(parent), children: Vec::new() });
        write(&self.inner.entities).insert(id, Arc::new(EntityCell::new(kind, name)));
        Ok(id)
    }

    /// Removes an entity and all its descendants. When the active camera goes with them, the
    /// remaining camera spawned first (lowest id) becomes active, so a scene that still has a
    /// camera keeps looking through one.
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
        let mut active = lock(&self.inner.active_camera);
        if active.is_some_and(|a| !entities.contains_key(&a)) {
            *active = entities.iter().filter(|(_, c)| c.kind == EntityKind::Camera).map(|(&id, _)| id).min();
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

    /// True while `id` is spawned and not yet despawned.
    pub fn exists(&self, id: EntityId) -> bool {
        read(&self.inner.entities).contains_key(&id)
    }

    /// The entity's parent; `None` for the root.
    pub fn parent(&self, id: EntityId) -> Result<Option<EntityId>, WorldError> {
        read(&self.inner.hierarchy).get(&id).map(|n| n.parent).ok_or(WorldError::NoEntity(id.0))
    }

    /// The entity's direct children, in the order they were spawned or moved under it.
    pub fn children(&self, id: EntityId) -> Result<Vec<EntityId>, WorldError> {
        read(&self.inner.hierarchy).get(&id).map(|n| n.children.clone()).ok_or(WorldError::NoEntity(id.0))
    }

    /// What the entity is; fixed when it is spawned.
    pub fn kind(&self, id: EntityId) -> Result<EntityKind, WorldError> {
        Ok(self.cell(id)?.kind)
    }

    /// The name given at spawn; names need not be unique.
    pub fn name(&self, id: EntityId) -> Result<String, WorldError> {
        self.may_lock_entity("World::name")?;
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
            m *= self.with_properties(*c, |p| super::local_transform(p))?;
        }
        Ok(m)
    }

    /// Makes `id` the camera the snapshot looks through. Errors when `id` does not exist or is
    /// not a camera entity.
    pub fn set_active_camera(&self, id: EntityId) -> Result<(), WorldError> {
        let kind = {
            // Held while the choice is recorded, so a concurrent despawn cannot leave a removed
            // camera active.
            let entities = read(&self.inner.entities);
            let cell = entities.get(&id).ok_or(WorldError::NoEntity(id.0))?;
            if cell.kind == EntityKind::Camera {
                *lock(&self.inner.active_camera) = Some(id);
                return Ok(());
            }
            cell.kind
        };
        // The name is read after the entity table is released: the state lock comes after it in
        // the lock order, and a closure holding this entity's lock may be the caller.
        let name = self.name(id).unwrap_or_else(|_| "?".into());
        Err(WorldError::Property {
            entity: id.0,
            name,
            source: PropertyError::Invalid {
                name: "camera".into(),
                value: kind.name().into(),
                why: "only a camera entity can be the active camera",
            },
        })
    }

    /// The camera the snapshot looks through, once one is chosen: the first made by
    /// [`World::spawn_camera`], one given to [`World::set_active_camera`], or the one a removal
    /// handed over to. Before that the snapshot uses the first camera entity it meets, if any.
    pub fn active_camera(&self) -> Option<EntityId> {
        *lock(&self.inner.active_camera)
    }

    /// Makes `id` the active camera if there is none yet and it still exists.
    pub(super) fn activate_if_first(&self, id: EntityId) {
        let entities = read(&self.inner.entities);
        let mut active = lock(&self.inner.active_camera);
        if active.is_none() && entities.contains_key(&id) {
            *active = Some(id);
        }
    }
}
