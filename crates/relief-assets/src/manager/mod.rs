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
//! - [`AssetManager::progress`] counts the loads of the current burst and times it, for a loading
//!   screen; the manager draws nothing itself.
//!
//! The rooms: `slot` is one asset's state machine (every transition above), `handle` its public
//! face, `stamp` what a watched file looked like, `clock` the time source, `pool` the loader
//! threads, `progress` the burst's counts, `builder` the settings; this module holds the cache.

mod builder;
mod clock;
mod handle;
mod pool;
mod progress;
mod slot;
mod stamp;

use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicU64;
use std::sync::mpsc::Sender;
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::time::Duration;

use relief_core::texture::{ColorSpace, Texture};

use crate::Imported;

pub use builder::AssetManagerBuilder;
pub use clock::{Clock, SystemClock};
pub use handle::{AssetState, Handle, LoadStatus};
pub use progress::LoadProgress;

use pool::Job;
use progress::Progress;
use slot::{LoadFn, Slot, SlotState, Status, Watching};

fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    // Loader panics are caught before they can poison anything, and every critical section leaves
    // the state consistent, so a poisoned lock is still safe to use.
    mutex.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Loads one texture file; the error is a message (the manager prefixes the path when it is absent).
pub type TextureLoader = Arc<dyn Fn(&Path, ColorSpace) -> Result<Texture, String> + Send + Sync>;
/// Loads one model file; the error is a message (the manager prefixes the path when it is absent).
pub type ModelLoader = Arc<dyn Fn(&Path) -> Result<Imported, String> + Send + Sync>;

/// Default number of loader threads: enough to overlap disk reads with decoding without starving
/// the frame loop of cores.
pub const DEFAULT_LOADER_THREADS: usize = 4;
/// Default time an asset may go unused before [`AssetManager::collect_idle`] unloads it.
pub const DEFAULT_IDLE_TIMEOUT: Duration = Duration::from_secs(60);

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

/// What every clone of an [`AssetManager`] shares: the job queue, the settings and the cache.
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

    /// How far the current burst of loads has come (every load queued since the queue last ran
    /// dry, hot reloads included): what a loading screen or a progress bar shows. Cheap; read it
    /// every frame, or from a thread of the caller's own. Drawing it is the caller's business (the
    /// `relief` command line draws a bar on stderr once loading has taken 300 ms).
    pub fn progress(&self) -> LoadProgress {
        self.inner.progress.get()
    }

    /// Number of cached entries (loaded, loading, failed or unloaded).
    pub fn entry_count(&self) -> usize {
        lock(&self.inner.textures).len() + lock(&self.inner.models).len()
    }
}
