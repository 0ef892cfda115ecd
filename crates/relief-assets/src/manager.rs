//! The asset manager: textures and whole model files behind shared [`Handle`]s, loaded on a pool of
//! background threads, cached by canonical path, unloaded when idle and reloaded when their file
//! changes (the thesis's chapter 7.5, with its frame loop never waiting on the disk).
//!
//! This module owns the cache, the loader threads and the bookkeeping of when each asset was last
//! used; decoding is the importers' ([`crate::import`], the crate's image decoder), and nothing here
//! touches the GPU: a renderer uploads what [`Handle::get`] returns and re-uploads when
//! [`Handle::generation`] changes.
//!
//! Life of an asset:
//!
//! - `load_*` returns at once. Until the loader thread finishes, [`Handle::get`] gives
//!   [`AssetState::Loading`] with a placeholder (an empty [`Imported`], or a 1×1 texture that reads
//!   as neutral for its [`TextureUse`]: grey for colour, a flat normal for a normal map, white for
//!   other data), then [`AssetState::Ready`], or [`AssetState::Failed`] with a message naming the
//!   file ([`Handle::placeholder`] still gives something to draw). Nothing panics: a loader that
//!   panics is caught and reported as `Failed`.
//! - Every `get` marks the asset used at [`Clock::now`]. [`AssetManager::collect_idle`] (called once a
//!   frame, or less) unloads a ready asset unused for the idle timeout, **unless** someone still holds
//!   the `Arc<T>` a `get` returned: dropping the cache's reference would then free nothing, and a
//!   later `get` would load a second copy. An unloaded asset keeps its slot, so every [`Handle`]
//!   stays valid; the next `get` queues a background reload and returns the placeholder meanwhile.
//!   An idle entry that no handle outside the cache refers to is forgotten altogether.
//! - [`AssetManager::poll_changes`] compares the modification time and size of each loaded file,
//!   and of every other file a model was made from ([`Imported::dependencies`]: buffers, images,
//!   MTL libraries), with those seen when it was read, and reloads in the background when any
//!   differs. A dependency that appears or disappears counts as a change, so a model whose texture
//!   was missing picks it up once it is written; a texture loaded on its own watches only its file.
//!   The old asset keeps being served until the new one is ready, then is replaced in place (the
//!   generation increments); a reload that fails keeps the old asset and logs a warning, because a
//!   file caught half-written by an editor should not blank the viewer.

use std::collections::HashMap;
use std::fmt;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError, Weak};
use std::thread;
use std::time::{Duration, Instant, SystemTime};

use relief_core::texture::{ColorSpace, Filter, Texture};

use crate::Imported;

/// Loads one texture file; the error is a message (the manager prefixes the path when it is absent).
pub type TextureLoader = Arc<dyn Fn(&Path, ColorSpace) -> Result<Texture, String> + Send + Sync>;
/// Loads one model file; the error is a message (the manager prefixes the path when it is absent).
pub type ModelLoader = Arc<dyn Fn(&Path) -> Result<Imported, String> + Send + Sync>;

/// Default number of loader threads: enough to overlap disk reads with decoding without starving
/// the frame loop of cores.
pub const DEFAULT_LOADER_THREADS: usize = 4;
/// Default time an asset may go unused before [`AssetManager::collect_idle`] unloads it.
pub const DEFAULT_IDLE_TIMEOUT: Duration = Duration::from_secs(60);
/// Loading shorter than this shows no progress bar, so quick loads do not flicker one on stderr.
pub const PROGRESS_BAR_DELAY: Duration = Duration::from_millis(300);

/// A monotonic time source, injectable so idle unloading can be tested without sleeping.
pub trait Clock: Send + Sync {
    /// Time since an arbitrary fixed origin.
    fn now(&self) -> Duration;
}

/// Wall time since the clock was created.
#[derive(Debug, Clone, Copy)]
pub struct SystemClock {
    origin: Instant,
}

impl SystemClock {
    /// A clock reading zero now.
    pub fn new() -> Self {
        Self { origin: Instant::now() }
    }
}

impl Default for SystemClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for SystemClock {
    fn now(&self) -> Duration {
        self.origin.elapsed()
    }
}

/// A clock that only moves when told to, for tests.
#[derive(Debug, Default)]
pub struct FakeClock {
    nanos: AtomicU64,
}

impl FakeClock {
    /// A clock standing at zero.
    pub fn new() -> Self {
        Self::default()
    }

    /// Moves the clock forward by `by`; every thread sees the new time at once.
    pub fn advance(&self, by: Duration) {
        self.nanos.fetch_add(u64::try_from(by.as_nanos()).unwrap_or(u64::MAX), Ordering::SeqCst);
    }
}

impl Clock for FakeClock {
    fn now(&self) -> Duration {
        Duration::from_nanos(self.nanos.load(Ordering::SeqCst))
    }
}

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
    /// Unloaded by [`AssetManager::collect_idle`]; the next [`Handle::get`] reloads it.
    Unloaded,
}

/// What a file looked like when it was read; a difference means it changed on disk.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct FileStamp {
    modified: Option<SystemTime>,
    len: u64,
}

/// One file an asset was made from and how it looked when it was read (`None`: it could not be
/// stat'ed, typically because it does not exist yet).
#[derive(Debug, Clone, PartialEq, Eq)]
struct Watched {
    path: PathBuf,
    stamp: Option<FileStamp>,
}

impl Watched {
    fn now(path: &Path) -> Self {
        Self { path: path.to_path_buf(), stamp: file_stamp(path) }
    }

    fn changed(&self) -> bool {
        file_stamp(&self.path) != self.stamp
    }
}

fn file_stamp(path: &Path) -> Option<FileStamp> {
    let metadata = std::fs::metadata(path).ok()?;
    Some(FileStamp { modified: metadata.modified().ok(), len: metadata.len() })
}

enum Status<T> {
    Loading,
    Ready(Arc<T>),
    Failed(String),
    Unloaded,
}

struct SlotState<T> {
    status: Status<T>,
    /// A hot reload is in flight while `status` keeps serving the old asset.
    reloading: bool,
    last_used: Duration,
    /// The asset's own file first, then the other files its last load used. Empty until the first
    /// load finishes. Replaced (never edited) by each load, so a poll that stat'ed a snapshot can
    /// tell with `Arc::ptr_eq` whether a load finished meanwhile.
    watched: Arc<[Watched]>,
}

/// Which other files an asset of this kind depends on; a texture names none.
struct Watching<T> {
    /// Those a loaded asset names.
    dependencies: fn(&T) -> &[PathBuf],
    /// Those its file names, read without loading it, for when a load fails.
    named_files: fn(&Path) -> Vec<PathBuf>,
}

/// One cached asset. Handles, the cache and in-flight jobs share it, so it outlives any of them.
struct Slot<T> {
    path: PathBuf,
    load: LoadFn<T>,
    placeholder: Arc<T>,
    watching: Watching<T>,
    clock: Arc<dyn Clock>,
    /// For reloads asked for through a handle; weak so handles do not keep the loader threads alive.
    manager: Weak<Inner>,
    state: Mutex<SlotState<T>>,
    /// Signalled whenever a load finishes, for [`Handle::wait`].
    finished: Condvar,
    generation: AtomicU64,
}

fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    // Loader panics are caught before they can poison anything, and every critical section leaves
    // the state consistent, so a poisoned lock is still safe to use.
    mutex.lock().unwrap_or_else(PoisonError::into_inner)
}

impl<T: Send + Sync + 'static> Slot<T> {
    fn state_to_public(&self, state: &SlotState<T>) -> AssetState<T> {
        match &state.status {
            Status::Ready(asset) => AssetState::Ready(Arc::clone(asset)),
            Status::Failed(message) => AssetState::Failed(message.clone()),
            Status::Loading | Status::Unloaded => AssetState::Loading(Arc::clone(&self.placeholder)),
        }
    }

    /// Marks the asset used and, if it was unloaded, queues its reload (the caller holds `state`).
    fn touch(self: &Arc<Self>, state: &mut SlotState<T>) {
        state.last_used = self.clock.now();
        if matches!(state.status, Status::Unloaded) {
            match self.manager.upgrade() {
                Some(inner) if inner.queue(Arc::clone(self)) => state.status = Status::Loading,
                _ => state.status = Status::Failed(self.no_loader()),
            }
        }
    }

    fn no_loader(&self) -> String {
        format!("{}: cannot load, the asset manager's loader threads are gone", self.path.display())
    }

    /// Runs on a loader thread.
    fn run_load(&self, progress: &Progress) {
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
    fn collect_idle(&self, now: Duration, idle_timeout: Duration) -> bool {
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
    fn forgettable(self: &Arc<Self>, now: Duration, idle_timeout: Duration) -> bool {
        let state = lock(&self.state);
        let busy = matches!(state.status, Status::Loading) || state.reloading;
        Arc::strong_count(self) == 1 && !busy && now.saturating_sub(state.last_used) >= idle_timeout
    }

    /// Queues a reload if the file, or another file the asset was made from, changed since it was
    /// read; returns true when it did.
    fn poll_change(self: &Arc<Self>, inner: &Inner) -> bool {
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

/// A shared reference to one cached asset. Cheap to clone; stays valid across unloading and hot
/// reloads, and after the manager is dropped (a ready asset stays readable).
pub struct Handle<T> {
    slot: Arc<Slot<T>>,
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

type Job = Box<dyn FnOnce() + Send>;
/// One slot's loader, with any per-asset setting (a texture's colour space) already bound.
type LoadFn<T> = Arc<dyn Fn(&Path) -> Result<T, String> + Send + Sync>;
/// A texture's canonical path and use (which fixes its colour space and placeholder).
type TextureKey = (PathBuf, TextureUse);

/// What a texture's texels mean to the shader. It decides the colour space the file is decoded in
/// and the placeholder shown until it is ready, which is chosen to read as "no effect" for that
/// use, so a model drawn while its textures load looks plain rather than wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TextureUse {
    /// Base colour, diffuse or emissive: sRGB. Placeholder: mid-grey (128, 128, 128), visibly
    /// "not loaded yet" without hiding the lighting.
    Color,
    /// A tangent-space normal map: linear. Placeholder: (128, 128, 255), the flat normal (0, 0, 1)
    /// to within 1/127, so the geometric normal shows through (grey would decode to a normal
    /// lying in the surface).
    NormalMap,
    /// Other linear data (occlusion, metallic-roughness, height): linear. Placeholder: white, which
    /// leaves the material's factors unchanged.
    Data,
}

impl TextureUse {
    /// In declaration order.
    pub const ALL: [Self; 3] = [Self::Color, Self::NormalMap, Self::Data];

    /// The colour space the file is decoded in: sRGB for [`TextureUse::Color`], linear otherwise.
    pub fn color_space(self) -> ColorSpace {
        match self {
            Self::Color => ColorSpace::Srgb,
            Self::NormalMap | Self::Data => ColorSpace::Linear,
        }
    }

    /// The 1×1 RGBA8 texel that stands in for a texture of this use.
    pub fn placeholder_texel(self) -> [u8; 4] {
        match self {
            Self::Color => [128, 128, 128, 255],
            Self::NormalMap => [128, 128, 255, 255],
            Self::Data => [255, 255, 255, 255],
        }
    }
}

/// Loads queued and finished since the queue last ran dry, so a progress bar shows the current burst.
#[derive(Debug, Default)]
struct Progress {
    counts: Mutex<(u64, u64)>,
}

impl Progress {
    fn queued(&self) {
        let mut counts = lock(&self.counts);
        if counts.0 == counts.1 {
            *counts = (0, 0);
        }
        counts.1 += 1;
    }

    fn finished(&self) {
        lock(&self.counts).0 += 1;
    }

    fn get(&self) -> (u64, u64) {
        *lock(&self.counts)
    }
}

struct Inner {
    jobs: Sender<Job>,
    clock: Arc<dyn Clock>,
    idle_timeout: Duration,
    progress: Arc<Progress>,
    texture_loader: TextureLoader,
    model_loader: ModelLoader,
    /// Indexed by `TextureUse as usize`, so in [`TextureUse::ALL`] order.
    texture_placeholders: [Arc<Texture>; 3],
    model_placeholder: Arc<Imported>,
    textures: Mutex<HashMap<TextureKey, Arc<Slot<Texture>>>>,
    models: Mutex<HashMap<PathBuf, Arc<Slot<Imported>>>>,
}

impl Inner {
    /// Queues a load of `slot`; false when no loader thread is left to run it. Loader threads catch
    /// loader panics and stop only once every sender is gone, so from a live `Inner` this succeeds.
    #[must_use]
    fn queue<T: Send + Sync + 'static>(&self, slot: Arc<Slot<T>>) -> bool {
        self.progress.queued();
        let progress = Arc::clone(&self.progress);
        let job: Job = Box::new(move || {
            slot.run_load(&progress);
        });
        if self.jobs.send(job).is_err() {
            self.progress.finished();
            return false;
        }
        true
    }

    fn get_or_insert<K: std::hash::Hash + Eq, T: Send + Sync + 'static>(
        self: &Arc<Self>,
        map: &Mutex<HashMap<K, Arc<Slot<T>>>>,
        key: K,
        path: PathBuf,
        load: LoadFn<T>,
        placeholder: &Arc<T>,
        watching: Watching<T>,
    ) -> Handle<T> {
        let mut map = lock(map);
        if let Some(slot) = map.get(&key) {
            let slot = Arc::clone(slot);
            drop(map);
            let mut state = lock(&slot.state);
            slot.touch(&mut state);
            drop(state);
            return Handle { slot };
        }
        let slot = Arc::new(Slot {
            path,
            load,
            placeholder: Arc::clone(placeholder),
            watching,
            clock: Arc::clone(&self.clock),
            manager: Arc::downgrade(self),
            state: Mutex::new(SlotState {
                status: Status::Loading,
                reloading: false,
                last_used: self.clock.now(),
                watched: Arc::new([]),
            }),
            finished: Condvar::new(),
            generation: AtomicU64::new(0),
        });
        map.insert(key, Arc::clone(&slot));
        drop(map);
        if !self.queue(Arc::clone(&slot)) {
            lock(&slot.state).status = Status::Failed(slot.no_loader());
        }
        Handle { slot }
    }
}

/// Caches textures and models by canonical path and loads them on background threads. Cheap to
/// clone (an `Arc` inside); clones share the cache and the threads, which stop once the last clone
/// is dropped and the queued loads are done.
#[derive(Clone)]
pub struct AssetManager {
    inner: Arc<Inner>,
}

impl fmt::Debug for AssetManager {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("AssetManager")
            .field("idle_timeout", &self.inner.idle_timeout)
            .field("entries", &self.entry_count())
            .field("progress", &self.progress())
            .finish_non_exhaustive()
    }
}

/// Settings for an [`AssetManager`]; every one has a default.
pub struct AssetManagerBuilder {
    threads: usize,
    idle_timeout: Duration,
    clock: Arc<dyn Clock>,
    texture_loader: TextureLoader,
    model_loader: ModelLoader,
}

impl fmt::Debug for AssetManagerBuilder {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("AssetManagerBuilder")
            .field("threads", &self.threads)
            .field("idle_timeout", &self.idle_timeout)
            .finish_non_exhaustive()
    }
}

impl Default for AssetManagerBuilder {
    fn default() -> Self {
        Self {
            threads: DEFAULT_LOADER_THREADS,
            idle_timeout: DEFAULT_IDLE_TIMEOUT,
            clock: Arc::new(SystemClock::new()),
            texture_loader: Arc::new(|path, color_space| {
                crate::images::decode_file(path).map(|decoded| {
                    let mut texture = decoded.to_texture(color_space);
                    // On the loader thread, so the frame that uploads it only copies.
                    texture.build_mips();
                    texture
                })
            }),
            model_loader: Arc::new(|path| crate::import(path).map_err(|e| e.to_string())),
        }
    }
}

impl AssetManagerBuilder {
    /// Number of loader threads (at least one).
    pub fn threads(mut self, threads: usize) -> Self {
        self.threads = threads.max(1);
        self
    }

    /// How long a ready asset may go without a [`Handle::get`] before
    /// [`AssetManager::collect_idle`] unloads it ([`DEFAULT_IDLE_TIMEOUT`] unless set).
    pub fn idle_timeout(mut self, idle_timeout: Duration) -> Self {
        self.idle_timeout = idle_timeout;
        self
    }

    /// The time source for idle tracking ([`SystemClock`] unless set; tests pass a [`FakeClock`]).
    pub fn clock(mut self, clock: Arc<dyn Clock>) -> Self {
        self.clock = clock;
        self
    }

    /// Replaces the PNG/JPEG decoder (for tests, or other formats).
    pub fn texture_loader(mut self, loader: TextureLoader) -> Self {
        self.texture_loader = loader;
        self
    }

    /// Replaces [`crate::import`] (for tests, or other formats).
    pub fn model_loader(mut self, loader: ModelLoader) -> Self {
        self.model_loader = loader;
        self
    }

    /// Starts the loader threads; fails only when the OS refuses to start a thread.
    pub fn build(self) -> std::io::Result<AssetManager> {
        let (sender, receiver) = mpsc::channel::<Job>();
        let receiver = Arc::new(Mutex::new(receiver));
        for index in 0..self.threads {
            let receiver = Arc::clone(&receiver);
            thread::Builder::new().name(format!("relief-loader-{index}")).spawn(move || loader_thread(&receiver))?;
        }
        let placeholder = |texture_use: TextureUse| {
            Arc::new(Texture {
                width: 1,
                height: 1,
                rgba8: texture_use.placeholder_texel().to_vec(),
                color_space: texture_use.color_space(),
                filter: Filter::Nearest,
                wrap_u: Default::default(),
                wrap_v: Default::default(),
                mipmaps: false,
                mips: Vec::new(),
            })
        };
        Ok(AssetManager {
            inner: Arc::new(Inner {
                jobs: sender,
                clock: self.clock,
                idle_timeout: self.idle_timeout,
                progress: Arc::default(),
                texture_loader: self.texture_loader,
                model_loader: self.model_loader,
                texture_placeholders: TextureUse::ALL.map(placeholder),
                model_placeholder: Arc::new(Imported::default()),
                textures: Mutex::default(),
                models: Mutex::default(),
            }),
        })
    }
}

fn loader_thread(receiver: &Mutex<Receiver<Job>>) {
    loop {
        // The lock is held only while waiting for a job, not while running it, so threads load in
        // parallel and take turns at the queue.
        let job = lock(receiver).recv();
        match job {
            Ok(job) => job(),
            Err(mpsc::RecvError) => return,
        }
    }
}

/// The cache key: the canonical path, so `a/../b.png` and `b.png` share one asset. A file that does
/// not exist cannot be canonicalised; its absolute path is used and its load fails with that name.
fn canonical(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).or_else(|_| std::path::absolute(path)).unwrap_or_else(|_| path.to_path_buf())
}

impl AssetManager {
    /// Four loader threads, a 60 s idle timeout, the system clock and the crate's own loaders.
    pub fn new() -> std::io::Result<Self> {
        Self::builder().build()
    }

    /// A builder starting from the defaults of [`AssetManager::new`].
    pub fn builder() -> AssetManagerBuilder {
        AssetManagerBuilder::default()
    }

    /// The texture at `path` decoded in `color_space`: [`TextureUse::Color`] for sRGB,
    /// [`TextureUse::Data`] for linear. A normal map wants [`AssetManager::load_normal_map`], whose
    /// placeholder is a flat normal rather than white.
    pub fn load_texture(&self, path: impl AsRef<Path>, color_space: ColorSpace) -> Handle<Texture> {
        let texture_use = match color_space {
            ColorSpace::Srgb => TextureUse::Color,
            ColorSpace::Linear => TextureUse::Data,
        };
        self.load_texture_for(path, texture_use)
    }

    /// A tangent-space normal map (linear, flat-normal placeholder).
    pub fn load_normal_map(&self, path: impl AsRef<Path>) -> Handle<Texture> {
        self.load_texture_for(path, TextureUse::NormalMap)
    }

    /// The texture at `path` for `texture_use`, which fixes its colour space and placeholder. The
    /// same file for another use is a separate asset, since its texels are read differently.
    pub fn load_texture_for(&self, path: impl AsRef<Path>, texture_use: TextureUse) -> Handle<Texture> {
        let path = canonical(path.as_ref());
        let loader = Arc::clone(&self.inner.texture_loader);
        let color_space = texture_use.color_space();
        let load = Arc::new(move |path: &Path| loader(path, color_space));
        let placeholder = &self.inner.texture_placeholders[texture_use as usize];
        self.inner.get_or_insert(
            &self.inner.textures,
            (path.clone(), texture_use),
            path,
            load,
            placeholder,
            Watching { dependencies: |_| &[], named_files: |_| Vec::new() },
        )
    }

    /// The model file at `path` (`.gltf`, `.glb`, `.obj`), imported whole.
    pub fn load_model(&self, path: impl AsRef<Path>) -> Handle<Imported> {
        let path = canonical(path.as_ref());
        let loader = Arc::clone(&self.inner.model_loader);
        let load = Arc::new(move |path: &Path| loader(path));
        self.inner.get_or_insert(
            &self.inner.models,
            path.clone(),
            path,
            load,
            &self.inner.model_placeholder,
            Watching { dependencies: |m| &m.dependencies, named_files: |p| crate::named_files(p) },
        )
    }

    /// Same as [`Handle::wait`].
    pub fn wait<T: Send + Sync + 'static>(&self, handle: &Handle<T>, timeout: Duration) -> AssetState<T> {
        handle.wait(timeout)
    }

    /// Unloads ready assets unused for the idle timeout whose `Arc` no one else holds, and forgets
    /// idle entries no handle refers to. Returns how many assets were unloaded.
    pub fn collect_idle(&self) -> usize {
        let now = self.inner.clock.now();
        let timeout = self.inner.idle_timeout;
        let mut unloaded = 0;
        {
            let mut textures = lock(&self.inner.textures);
            unloaded += textures.values().filter(|slot| slot.collect_idle(now, timeout)).count();
            textures.retain(|_, slot| !slot.forgettable(now, timeout));
        }
        let mut models = lock(&self.inner.models);
        unloaded += models.values().filter(|slot| slot.collect_idle(now, timeout)).count();
        models.retain(|_, slot| !slot.forgettable(now, timeout));
        unloaded
    }

    /// Queues a background reload of every loaded (or failed) asset whose file, or any other file
    /// it was made from, changed in modification time or size (or appeared, or disappeared) since
    /// it was read. Returns how many were queued.
    pub fn poll_changes(&self) -> usize {
        let textures: Vec<_> = lock(&self.inner.textures).values().cloned().collect();
        let models: Vec<_> = lock(&self.inner.models).values().cloned().collect();
        textures.iter().filter(|slot| slot.poll_change(&self.inner)).count()
            + models.iter().filter(|slot| slot.poll_change(&self.inner)).count()
    }

    /// `(done, total)` loads since the queue last ran dry; equal when nothing is loading.
    pub fn progress(&self) -> (u64, u64) {
        self.inner.progress.get()
    }

    /// Number of cached entries (loaded, loading, failed or unloaded).
    pub fn entry_count(&self) -> usize {
        lock(&self.inner.textures).len() + lock(&self.inner.models).len()
    }

    /// A progress bar for the command line, or `None` when nothing is loading. It stays hidden for
    /// [`PROGRESS_BAR_DELAY`] and is drawn to stderr only if loading is still going on then; a
    /// background thread keeps it up to date and clears it when the queue runs dry.
    pub fn progress_bar(&self) -> Option<indicatif::ProgressBar> {
        let (done, total) = self.progress();
        if done >= total {
            return None;
        }
        let bar = indicatif::ProgressBar::with_draw_target(Some(total), indicatif::ProgressDrawTarget::hidden());
        bar.set_style(
            indicatif::ProgressStyle::with_template("loading assets {bar:30} {pos}/{len} {elapsed}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        let progress = Arc::clone(&self.inner.progress);
        let updater = bar.clone();
        let spawned = thread::Builder::new().name("relief-load-progress".into()).spawn(move || {
            let started = Instant::now();
            let mut shown = false;
            loop {
                let (done, total) = progress.get();
                if done >= total {
                    updater.finish_and_clear();
                    return;
                }
                if !shown && started.elapsed() >= PROGRESS_BAR_DELAY {
                    updater.set_draw_target(indicatif::ProgressDrawTarget::stderr());
                    shown = true;
                }
                updater.set_length(total);
                updater.set_position(done);
                thread::sleep(Duration::from_millis(50));
            }
        });
        // Without its updater thread the bar would never move; better none than a frozen one.
        spawned.ok().map(|_| bar)
    }
}
