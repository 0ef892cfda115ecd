//! The settings an [`AssetManager`] starts with.

use std::fmt;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use relief_core::texture::{Filter, Texture};

use super::clock::{Clock, SystemClock};
use super::progress::Progress;
use super::{
    AssetManager, DEFAULT_IDLE_TIMEOUT, DEFAULT_LOADER_THREADS, Inner, ModelLoader, TextureLoader, TextureUse,
};
use crate::Imported;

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

    /// How long a ready asset may go without a [`Handle::get`](crate::Handle::get) before
    /// [`AssetManager::collect_idle`] unloads it ([`DEFAULT_IDLE_TIMEOUT`] unless set).
    pub fn idle_timeout(mut self, idle_timeout: Duration) -> Self {
        self.idle_timeout = idle_timeout;
        self
    }

    /// The time source for idle tracking ([`SystemClock`] unless set; tests pass one they move themselves).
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
        let jobs = super::pool::start(self.threads)?;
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
                jobs,
                progress: Arc::new(Progress::new(Arc::clone(&self.clock))),
                clock: self.clock,
                idle_timeout: self.idle_timeout,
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
