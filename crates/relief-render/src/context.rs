//! The wgpu instance, adapter, device and queue, chosen by backend, with an error that tells a user
//! what to install when nothing is found.

use std::fmt;
use std::sync::{Arc, Mutex};

/// Which wgpu backend to use. `Auto` tries Vulkan first (a real GPU or lavapipe), then GL (llvmpipe
/// through surfaceless EGL works on any Linux machine with Mesa).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BackendChoice {
    /// Vulkan if an adapter is found, else GL.
    #[default]
    Auto,
    /// OpenGL / OpenGL ES through EGL only.
    Gl,
    /// Vulkan only.
    Vulkan,
}

impl BackendChoice {
    /// Reads a command-line or environment spelling, case-insensitively: `auto`, `gl` (also `gles`,
    /// `opengl`) or `vulkan` (also `vk`). `None` for anything else.
    pub fn parse(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "auto" => Some(Self::Auto),
            "gl" | "gles" | "opengl" => Some(Self::Gl),
            "vulkan" | "vk" => Some(Self::Vulkan),
            _ => None,
        }
    }

    /// The backends tried, in order.
    fn candidates(self) -> &'static [wgpu::Backends] {
        match self {
            Self::Auto => &[wgpu::Backends::VULKAN, wgpu::Backends::GL],
            Self::Gl => &[wgpu::Backends::GL],
            Self::Vulkan => &[wgpu::Backends::VULKAN],
        }
    }
}

impl fmt::Display for BackendChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Auto => "auto",
            Self::Gl => "gl",
            Self::Vulkan => "vulkan",
        })
    }
}

/// Why no [`GpuContext`] could be opened; each message says what to install or change.
#[derive(Debug, thiserror::Error)]
pub enum ContextError {
    /// No backend in the choice offered an adapter.
    #[error(
        "no GPU adapter found (backends tried: {tried}). Relief renders through wgpu and needs either \
         Vulkan or OpenGL/EGL. On a machine without a GPU, install Mesa's software rasterisers: \
         `apt-get install -y libegl1 libgl1-mesa-dri` for the GL backend (llvmpipe) or \
         `apt-get install -y mesa-vulkan-drivers` for Vulkan (lavapipe); with a GPU, install its \
         vendor's Vulkan driver. Choose a backend with `--backend gl|vulkan` or WGPU_BACKEND. \
         Details: {details}"
    )]
    NoAdapter {
        /// The backends tried, comma-separated, in order.
        tried: String,
        /// Each backend's own error, `backend: message`, separated by `; `.
        details: String,
    },
    /// An adapter was found but refused to create a device.
    #[error("the {backend} adapter `{adapter}` refused a device: {source}")]
    Device {
        /// The adapter's backend, as wgpu's `Debug` spells it (`Vulkan`, `Gl`).
        backend: String,
        /// The adapter's name as its driver reports it.
        adapter: String,
        /// wgpu's error.
        source: wgpu::RequestDeviceError,
    },
    /// The adapter lacks a capability the renderer cannot do without.
    #[error("the {adapter} adapter lacks {what}, which the renderer needs")]
    Unsupported {
        /// The adapter's name as its driver reports it.
        adapter: String,
        /// The missing capability and what needs it, in words.
        what: String,
    },
}

/// One device and queue, shared by every target and renderer created from it.
#[derive(Debug)]
pub struct GpuContext {
    /// The instance the adapter came from; window surfaces must be created from it.
    pub instance: wgpu::Instance,
    /// The adapter in use (its info names the backend and the driver).
    pub adapter: wgpu::Adapter,
    /// The device, opened with every limit the adapter offers and no optional features.
    pub device: wgpu::Device,
    /// The device's only queue.
    pub queue: wgpu::Queue,
    /// The first wgpu error no error scope caught (wgpu's default handler would panic on it).
    uncaptured: Arc<Mutex<Option<String>>>,
}

/// A wgpu validation or out-of-memory error, caught rather than left to panic the process.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("the GPU refused {what}: {message}")]
pub struct GpuError {
    /// What was being done, in words ("the frame", "the scene's upload").
    pub what: String,
    /// wgpu's message, which names the resource or pipeline by its label.
    pub message: String,
}

impl GpuContext {
    /// Opens the first adapter of the chosen backends that gives a device.
    pub fn new(choice: BackendChoice) -> Result<Self, ContextError> {
        let mut details = Vec::new();
        for &backends in choice.candidates() {
            let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
                backends,
                ..wgpu::InstanceDescriptor::new_without_display_handle()
            });
            let options = wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: false,
                compatible_surface: None,
                apply_limit_buckets: false,
            };
            let adapter = match pollster::block_on(instance.request_adapter(&options)) {
                Ok(adapter) => adapter,
                Err(e) => {
                    details.push(format!("{}: {e}", backend_name(backends)));
                    continue;
                }
            };
            return Self::from_adapter(instance, adapter);
        }
        let tried = choice.candidates().iter().map(|&b| backend_name(b)).collect::<Vec<_>>().join(", ");
        Err(ContextError::NoAdapter { tried, details: details.join("; ") })
    }

    /// Opens the device on `adapter` (which came from `instance`) as [`new`](Self::new) does on the
    /// adapter it picks: for hosts that choose their own, such as a window needing one that can
    /// present to its surface.
    pub fn from_adapter(instance: wgpu::Instance, adapter: wgpu::Adapter) -> Result<Self, ContextError> {
        let info = adapter.get_info();
        let limits = adapter.limits();
        if limits.max_storage_buffers_per_shader_stage < 1 {
            return Err(ContextError::Unsupported {
                adapter: info.name,
                what: "storage buffers in shaders (the light list lives in one)".into(),
            });
        }
        // Ask for exactly what the adapter offers, so the same code runs on downlevel GL and on GPUs
        // whose storage-buffer limits allow far larger light lists.
        let required_limits = limits;
        let descriptor = wgpu::DeviceDescriptor {
            label: Some("relief device"),
            required_features: wgpu::Features::empty(),
            required_limits,
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&descriptor)).map_err(|source| {
            ContextError::Device { backend: format!("{:?}", info.backend), adapter: info.name.clone(), source }
        })?;
        // wgpu's default handler panics on any error outside an error scope: keep the first one
        // instead, for `take_uncaptured_error` to report.
        let uncaptured = Arc::new(Mutex::new(None));
        let slot = Arc::clone(&uncaptured);
        device.on_uncaptured_error(Arc::new(move |error: wgpu::Error| {
            if let Ok(mut first) = slot.lock() {
                first.get_or_insert_with(|| error.to_string());
            }
        }));
        Ok(Self { instance, adapter, device, queue, uncaptured })
    }

    /// Runs `f` inside validation and out-of-memory error scopes: an error wgpu raises while it runs
    /// is returned as a [`GpuError`] about `what`, instead of reaching the uncaptured-error handler.
    pub fn scoped<T>(&self, what: &str, f: impl FnOnce() -> T) -> Result<T, GpuError> {
        let memory = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let value = f();
        let errors = [pollster::block_on(validation.pop()), pollster::block_on(memory.pop())];
        match errors.into_iter().flatten().next() {
            Some(error) => Err(GpuError { what: what.into(), message: error.to_string() }),
            None => Ok(value),
        }
    }

    /// The first wgpu error raised outside any error scope since the last call, if there was one.
    pub fn take_uncaptured_error(&self) -> Option<GpuError> {
        let message = self.uncaptured.lock().ok()?.take()?;
        Some(GpuError { what: "work outside a frame or upload".into(), message })
    }

    /// "Gl" or "Vulkan", and the adapter's name, for reports and benchmark tables.
    pub fn describe(&self) -> String {
        let info = self.adapter.get_info();
        format!("{:?} on {} ({})", info.backend, info.name, info.driver_info)
    }

    /// True on a CPU adapter (Mesa's llvmpipe and lavapipe), whose shaders stop looping after
    /// [`relief_core::clusters::SHADER_LOOP_BUDGET`] iterations per invocation, without an error.
    pub fn loop_limited(&self) -> bool {
        self.adapter.get_info().device_type == wgpu::DeviceType::Cpu
    }

    /// The backend of the adapter in use.
    pub fn backend(&self) -> wgpu::Backend {
        self.adapter.get_info().backend
    }

    /// Blocks until all submitted work has finished.
    pub fn wait_idle(&self) {
        // A lost device is reported by the next call on it.
        let _ = self.wait();
    }

    /// Blocks until all submitted work has finished, or the device is lost. A wait can end in
    /// `Timeout` even when asked to wait indefinitely (the GL backend waits on its fence for a
    /// bounded time): seen on llvmpipe with a 3840×2160 frame while other tests shared the cores.
    /// Slow work is not an error, so such waits are repeated, for up to ten minutes in all.
    pub fn wait(&self) -> Result<(), wgpu::PollError> {
        let start = std::time::Instant::now();
        loop {
            match self.device.poll(wgpu::PollType::wait_indefinitely()) {
                Err(wgpu::PollError::Timeout) if start.elapsed() < std::time::Duration::from_secs(600) => {}
                other => return other.map(|_| ()),
            }
        }
    }
}

fn backend_name(b: wgpu::Backends) -> String {
    if b == wgpu::Backends::GL {
        "gl".into()
    } else if b == wgpu::Backends::VULKAN {
        "vulkan".into()
    } else {
        format!("{b:?}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_adapter_error_names_the_backends_and_what_to_install() {
        let e = ContextError::NoAdapter { tried: "vulkan, gl".into(), details: "gl: none".into() };
        let message = e.to_string();
        for needle in ["vulkan, gl", "mesa-vulkan-drivers", "libgl1-mesa-dri", "--backend", "gl: none"] {
            assert!(message.contains(needle), "`{needle}` missing from: {message}");
        }
    }

    #[test]
    fn backend_names_parse() {
        assert_eq!(BackendChoice::parse("GL"), Some(BackendChoice::Gl));
        assert_eq!(BackendChoice::parse("vulkan"), Some(BackendChoice::Vulkan));
        assert_eq!(BackendChoice::parse("metal"), None);
        assert_eq!(BackendChoice::Auto.candidates(), &[wgpu::Backends::VULKAN, wgpu::Backends::GL]);
    }
}
