//! The face of one cached asset: a [`Handle`] and what its `get` sees.

use std::fmt;
use std::path::Path;
use std::sync::atomic::Ordering;
use std::sync::{Arc, PoisonError};
use std::time::{Duration, Instant};

use super::lock;
use super::slot::{Slot, Status};

/// What [`Handle::get`] sees.
#[derive(Debug, Clone)]
pub enum AssetState<T> {
    /// Not ready yet (first load, or reload after unloading); holds the placeholder to draw meanwhile.
    Loading(Arc<T>),
    /// Loaded; the asset itself. During a hot reload this is still the old asset.
    Ready(Arc<T>),
    /// The load failed; the message names the file.
    Failed(String),
}

impl<T> AssetState<T> {
    /// The loaded asset, if ready.
    pub fn ready(&self) -> Option<&Arc<T>> {
        match self {
            Self::Ready(asset) => Some(asset),
            _ => None,
        }
    }

    /// True while the placeholder is served (first load, or reload after unloading).
    pub fn is_loading(&self) -> bool {
        matches!(self, Self::Loading(_))
    }

    /// The failure message, if the load failed.
    pub fn error(&self) -> Option<&str> {
        match self {
            Self::Failed(message) => Some(message),
            _ => None,
        }
    }
}

/// Where a slot stands, read without marking the asset used or triggering a reload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoadStatus {
    /// The first load, or a reload after unloading, is queued or running.
    Loading,
    /// Ready (possibly with a hot reload in flight, which keeps serving the old asset).
    Ready,
    /// The last load failed; [`Handle::get`] gives the message.
    Failed,
    /// Unloaded by [`AssetManager::collect_idle`](crate::AssetManager::collect_idle); the next [`Handle::get`] reloads it.
    Unloaded,
}

/// A shared reference to one cached asset. Cheap to clone; stays valid across unloading and hot
/// reloads, and after the manager is dropped (a ready asset stays readable).
pub struct Handle<T> {
    pub(super) slot: Arc<Slot<T>>,
}

impl<T> Clone for Handle<T> {
    fn clone(&self) -> Self {
        Self { slot: Arc::clone(&self.slot) }
    }
}

impl<T> fmt::Debug for Handle<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Handle")
            .field("path", &self.slot.path)
            .field("generation", &self.slot.generation.load(Ordering::SeqCst))
            .finish_non_exhaustive()
    }
}

impl<T: Send + Sync + 'static> Handle<T> {
    /// The asset as it stands, marking it used; an unloaded asset is queued for reloading and the
    /// placeholder returned until it arrives.
    pub fn get(&self) -> AssetState<T> {
        let mut state = lock(&self.slot.state);
        self.slot.touch(&mut state);
        self.slot.state_to_public(&state)
    }

    /// Blocks until no load of this asset is in flight (first load, reload or hot reload) or until
    /// `timeout`, then returns [`Handle::get`]'s answer. For tests and command-line tools; a frame
    /// loop calls `get` instead.
    pub fn wait(&self, timeout: Duration) -> AssetState<T> {
        let deadline = Instant::now() + timeout;
        let mut state = lock(&self.slot.state);
        self.slot.touch(&mut state);
        while matches!(state.status, Status::Loading) || state.reloading {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            state = self.slot.finished.wait_timeout(state, left).unwrap_or_else(PoisonError::into_inner).0;
        }
        state.last_used = self.slot.clock.now();
        self.slot.state_to_public(&state)
    }

    /// Where the slot stands, without marking it used or reloading it.
    pub fn status(&self) -> LoadStatus {
        let state = lock(&self.slot.state);
        match state.status {
            Status::Loading => LoadStatus::Loading,
            Status::Ready(_) => LoadStatus::Ready,
            Status::Failed(_) => LoadStatus::Failed,
            Status::Unloaded => LoadStatus::Unloaded,
        }
    }
}

impl<T> Handle<T> {
    /// What [`AssetState::Loading`] carries: something to draw while the asset is not ready, and
    /// after its load failed.
    pub fn placeholder(&self) -> Arc<T> {
        Arc::clone(&self.slot.placeholder)
    }

    /// True when both handles refer to the same cached asset.
    pub fn ptr_eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.slot, &other.slot)
    }

    /// The canonical path the asset is cached under.
    pub fn path(&self) -> &Path {
        &self.slot.path
    }

    /// Completed loads of this asset (0 while the first is in flight); it increments whenever `get`
    /// may return a different `Arc`, so a renderer re-uploads when it changes.
    pub fn generation(&self) -> u64 {
        self.slot.generation.load(Ordering::SeqCst)
    }
}
