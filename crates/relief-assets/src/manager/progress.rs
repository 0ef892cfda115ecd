//! How far the current burst of loads has come, for a loading screen or a progress bar. A burst
//! starts when a load is queued with none in flight and ends when the last one finishes; the
//! counts start again from zero with the next, so a bar shows what is being waited for now.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use super::clock::Clock;
use super::lock;

/// Loads of the current burst (or of the last, once it is over), from
/// [`AssetManager::progress`](super::AssetManager::progress).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LoadProgress {
    /// Loads finished, ready or failed (a failed one counts: nothing more will come of it).
    pub loaded: u64,
    /// Loads queued, finished or not.
    pub total: u64,
    /// Time on the manager's [`Clock`] since the burst's first load was queued; once it is over,
    /// how long it took. Zero before the first load.
    pub elapsed: Duration,
}

impl LoadProgress {
    /// True while a load of the burst is queued or running.
    pub fn is_loading(&self) -> bool {
        self.loaded < self.total
    }

    /// `loaded / total`, in 0..=1; 1 when nothing was loaded.
    pub fn fraction(&self) -> f64 {
        if self.total == 0 { 1.0 } else { self.loaded as f64 / self.total as f64 }
    }
}

/// The counts behind [`LoadProgress`], kept by the loader jobs.
pub(super) struct Progress {
    clock: Arc<dyn Clock>,
    burst: Mutex<Burst>,
}

#[derive(Clone, Copy, Default)]
struct Burst {
    loaded: u64,
    total: u64,
    /// When its first load was queued.
    started: Duration,
    /// When its last load finished, once it has.
    ended: Option<Duration>,
}

impl Progress {
    pub(super) fn new(clock: Arc<dyn Clock>) -> Self {
        // Before the first load: a burst of nothing, over as it began.
        Self { clock, burst: Mutex::new(Burst { ended: Some(Duration::ZERO), ..Burst::default() }) }
    }

    /// A load was queued.
    pub(super) fn queued(&self) {
        let now = self.clock.now();
        let mut burst = lock(&self.burst);
        if burst.loaded == burst.total {
            *burst = Burst { started: now, ..Burst::default() };
        }
        burst.total += 1;
        burst.ended = None;
    }

    /// A queued load finished (or was never run).
    pub(super) fn finished(&self) {
        let now = self.clock.now();
        let mut burst = lock(&self.burst);
        burst.loaded += 1;
        if burst.loaded == burst.total {
            burst.ended = Some(now);
        }
    }

    pub(super) fn get(&self) -> LoadProgress {
        let burst = *lock(&self.burst);
        let until = burst.ended.unwrap_or_else(|| self.clock.now());
        LoadProgress { loaded: burst.loaded, total: burst.total, elapsed: until.saturating_sub(burst.started) }
    }
}
