//! What the current thread holds of each world while it runs a caller's closure, so that a call
//! back into the World that would wait for a lock this thread already holds — or break the lock
//! order and deadlock against another thread — is refused with [`WorldError::Reentrant`] instead.
//!
//! The order is: the batch gate, then the material-edit lock, then one entity's state. A thread
//! may take a lock later in the order while holding an earlier one, never the other way round, and
//! never a second entity's state: that is what makes deadlock impossible, and these checks are what
//! enforce it for closures the World cannot see into.

use std::cell::RefCell;
use std::sync::Arc;

use super::{EntityId, World, WorldError};

/// A lock the thread took for a closure it is running.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Held {
    /// Inside [`World::batch`]: the gate that snapshots and other batches wait on.
    Batch,
    /// Inside [`World::update_material`]'s closure.
    MaterialEdit,
    /// Inside [`World::with_properties`]'s closure: that entity's state lock.
    Entity(EntityId),
}

impl Held {
    fn callback(self) -> &'static str {
        match self {
            Self::Batch => "World::batch",
            Self::MaterialEdit => "World::update_material",
            Self::Entity(_) => "World::with_properties",
        }
    }
}

thread_local! {
    /// (the world's address, what is held), innermost last.
    static HELD: RefCell<Vec<(usize, Held)>> = const { RefCell::new(Vec::new()) };
}

fn key(world: &World) -> usize {
    Arc::as_ptr(&world.inner) as usize
}

/// Pops its entry when the closure returns or unwinds.
#[derive(Debug)]
pub(super) struct HeldGuard {
    world: usize,
}

impl Drop for HeldGuard {
    fn drop(&mut self) {
        HELD.with(|h| {
            let mut h = h.borrow_mut();
            if let Some(i) = h.iter().rposition(|(w, _)| *w == self.world) {
                h.remove(i);
            }
        });
    }
}

impl World {
    /// Records that this thread now holds `what` of this world until the guard drops.
    pub(super) fn hold(&self, what: Held) -> HeldGuard {
        let world = key(self);
        HELD.with(|h| h.borrow_mut().push((world, what)));
        HeldGuard { world }
    }

    fn holding(&self, pred: impl Fn(Held) -> bool) -> Option<Held> {
        let world = key(self);
        HELD.with(|h| h.borrow().iter().rev().find(|(w, what)| *w == world && pred(*what)).map(|(_, what)| *what))
    }

    /// True while this thread runs a [`World::batch`] of this world (for callers that must not
    /// block inside one, such as a script's sleep).
    pub fn in_batch(&self) -> bool {
        self.holding(|h| h == Held::Batch).is_some()
    }

    /// True inside an [`World::update_material`] closure of this world on this thread.
    pub(super) fn editing_material(&self) -> bool {
        self.holding(|h| h == Held::MaterialEdit).is_some()
    }

    /// Refuses `call`, which takes an entity's state lock, inside a property closure: the thread
    /// already holds one entity's lock and may not wait for another (or the same) one.
    pub(super) fn may_lock_entity(&self, call: &'static str) -> Result<(), WorldError> {
        match self.holding(|h| matches!(h, Held::Entity(_))) {
            Some(held) => Err(WorldError::Reentrant { call, callback: held.callback() }),
            None => Ok(()),
        }
    }

    /// Refuses `call`, which waits on the batch gate or takes the material-edit lock, where a
    /// lock later in the order is held. (A batch inside a batch runs within the outer one and
    /// never waits, so it is not refused.)
    pub(super) fn may_take_outer_lock(&self, call: &'static str) -> Result<(), WorldError> {
        match self.holding(|h| matches!(h, Held::Entity(_) | Held::MaterialEdit)) {
            Some(held) => Err(WorldError::Reentrant { call, callback: held.callback() }),
            None => Ok(()),
        }
    }
}
