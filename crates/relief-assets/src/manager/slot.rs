//! One cached asset's state machine: loading, ready (perhaps with a hot reload in flight), failed
//! or unloaded, with the files it was made from and when it was last used. Every transition is
//! here; the manager and the handles only call these.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, Weak};
use std::time::Duration;

use super::clock::Clock;
use super::handle::AssetState;
use super::progress::Progress;
use super::stamp::Watched;
use super::{Inner, lock};

/// One slot's loader, with any per-asset setting (a texture's colour space) already bound.
pub(super) type LoadFn<T> = Arc<dyn Fn(&Path) -> Result<T, String> + Send + Sync>;

/// Where a slot stands; [`super::LoadStatus`] is its public face.
pub(super) enum Status<T> {
    Loading,
    Ready(Arc<T>),
    Failed(String),
    Unloaded,
}

pub(super) struct SlotState<T> {
    pub status: Status<T>,
    /// A hot reload is in flight while `status` keeps serving the old asset.
    pub reloading: bool,
    pub last_used: Duration,
    /// The asset's own file first, then the other files its last load used. Empty until the first
    /// load finishes. Replaced (never edited) by each load, so a poll that stat'ed a snapshot can
    /// tell with `Arc::ptr_eq` whether a load finished meanwhile.
    pub watched: Arc<[Watched]>,
}

/// Which other files an asset of this kind depends on; a texture names none.
pub(super) struct Watching<T> {
    /// Those a loaded asset names.
    pub dependencies: fn(&T) -> &[PathBuf],
    /// Those its file names, read without loading it, for when a load fails.
    pub named_files: fn(&Path) -> Vec<PathBuf>,
}

/// One cached asset. Handles, the cache and in-flight jobs share it, so it outlives any of them.
pub(super) struct Slot<T> {
    pub path: PathBuf,
    pub load: LoadFn<T>,
    pub placeholder: Arc<T>,
    pub watching: Watching<T>,
    pub clock: Arc<dyn Clock>,
    /// For reloads asked for through a handle; weak so handles do not keep the loader threads alive.
    pub manager: Weak<Inner>,
    pub state: Mutex<SlotState<T>>,
    /// Signalled whenever a load finishes, for [`super::Handle::wait`].
    pub finished: Condvar,
    pub generation: AtomicU64,
}

impl<T: Send + Sync + 'static> Slot<T> {
    pub fn state_to_public(&self, state: &SlotState<T>) -> AssetState<T> {
        match &state.status {
            Status::Ready(asset) => AssetState::Ready(Arc::clone(asset)),
            Status::Failed(message) => AssetState::Failed(message.clone()),
            Status::Loading | Status::Unloaded => AssetState::Loading(Arc::clone(&self.placeholder)),
        }
    }

    /// Marks the asset used and, if it was unloaded, queues its reload (the caller holds `state`).
    pub fn touch(self: &Arc<Self>, state: &mut SlotState<T>) {
        state.last_used = self.clock.now();
        if matches!(state.status, Status::Unloaded) {
            match self.manager.upgrade() {
                Some(inner) if inner.queue(Arc::clone(self)) => state.status = Status::Loading,
                _ => state.status = Status::Failed(self.no_loader()),
            }
        }
    }

    pub fn no_loader(&self) -> String {
        format!("{}: cannot load, the asset manager's loader threads are gone", self.path.display())
    }

    /// Runs on a loader thread.
    pub fn run_load(&self, progress: &Progress) {
        // Stat before reading, so a write that lands during the read is seen as a change next poll.
        // That holds for the dependencies the previous load named too; ones first named by this
        // load can only be stat'ed once it returns.
        let previous: Vec<PathBuf> = lock(&self.state).watched.iter().skip(1).map(|w| w.path.clone()).collect();
        let own = Watched::now(&self.path);
        let before: Vec<Watched> = previous.iter().map(|path| Watched::now(path)).collect();
        let result = catch_unwind(AssertUnwindSafe(|| (self.load)(&self.path)))
            .unwrap_or_else(|_| Err("the loader panicked".to_string()))
            .map_err(|message| {
                let path = self.path.display().to_string();
                if message.contains(&path) { message } else { format!("{path}: {message}") }
            });
        let mut watched = vec![own];
        match &result {
            Ok(asset) => {
                for path in (self.watching.dependencies)(asset) {
                    if watched.iter().any(|w| &w.path == path) {
                        continue;
                    }
                    let seen = before.iter().find(|w| &w.path == path).cloned();
                    watched.push(seen.unwrap_or_else(|| Watched::now(path)));
                }
            }
            // A failed load names no files, so keep watching those of the last good one, and those
            // the file's text names (a missing `.bin`): fixing any of them is a reason to try again.
            Err(_) => {
                watched.extend(before);
                for path in (self.watching.named_files)(&self.path) {
                    if !watched.iter().any(|w| w.path == path) {
                        watched.push(Watched::now(&path));
                    }
                }
            }
        }
        let mut state = lock(&self.state);
        state.watched = watched.into();
        // A fresh asset gets a full idle period, however long its load took.
        state.last_used = self.clock.now();
        match result {
            Ok(asset) => {
                state.status = Status::Ready(Arc::new(asset));
                self.generation.fetch_add(1, Ordering::SeqCst);
            }
            Err(message) if state.reloading && matches!(state.status, Status::Ready(_)) => {
                tracing::warn!("hot reload failed, keeping the previous version: {message}");
            }
            Err(message) => {
                state.status = Status::Failed(message);
                self.generation.fetch_add(1, Ordering::SeqCst);
            }
        }
        state.reloading = false;
        // Counted before waiters wake, so whoever `wait`ed sees this load in `progress()`.
        progress.finished();
        drop(state);
        self.finished.notify_all();
    }

    /// Unloads the asset if idle and unshared; returns true when it did.
    pub fn collect_idle(&self, now: Duration, idle_timeout: Duration) -> bool {
        let mut state = lock(&self.state);
        let idle = now.saturating_sub(state.last_used) >= idle_timeout;
        let unshared = match &state.status {
            Status::Ready(asset) => Arc::strong_count(asset) == 1,
            _ => false,
        };
        if idle && unshared && !state.reloading {
            state.status = Status::Unloaded;
            true
        } else {
            false
        }
    }

    /// Idle and referred to only by the cache, so no one can ask for it through this slot again.
    pub fn forgettable(self: &Arc<Self>, now: Duration, idle_timeout: Duration) -> bool {
        let state = lock(&self.state);
        let busy = matches!(state.status, Status::Loading) || state.reloading;
        Arc::strong_count(self) == 1 && !busy && now.saturating_sub(state.last_used) >= idle_timeout
    }

    /// Queues a reload if the file, or another file the asset was made from, changed since it was
    /// read; returns true when it did.
    pub fn poll_change(self: &Arc<Self>, inner: &Inner) -> bool {
        let idle =
            |state: &SlotState<T>| !state.reloading && !matches!(state.status, Status::Loading | Status::Unloaded);
        let watched = {
            let state = lock(&self.state);
            if !idle(&state) {
                return false;
            }
            Arc::clone(&state.watched)
        };
        // Stat without the lock, so a frame calling `get` never waits on a model with many files.
        if !watched.iter().any(Watched::changed) {
            return false;
        }
        let mut state = lock(&self.state);
        // A load that finished meanwhile stamped the files afresh; the next poll judges those.
        if !Arc::ptr_eq(&state.watched, &watched) || !idle(&state) {
            return false;
        }
        if !inner.queue(Arc::clone(self)) {
            return false;
        }
        match state.status {
            Status::Ready(_) => state.reloading = true,
            // A file that failed and has since been fixed is simply loaded again.
            _ => state.status = Status::Loading,
        }
        true
    }
}
