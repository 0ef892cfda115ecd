//! The GPU options every command shares (`--backend`, `--width`, `--height`, `--msaa`) and opening
//! the device and an offscreen target from them.

use anyhow::{Context, bail};
use clap::ValueEnum;
use relief_render::{BackendChoice, GpuContext, OffscreenTarget, Pipeline};

/// `--backend`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BackendArg {
    /// Vulkan, then GL.
    Auto,
    /// OpenGL ES through EGL (Mesa's llvmpipe where there is no GPU).
    #[value(alias = "gles", alias = "opengl")]
    Gl,
    /// A real GPU, or Mesa's lavapipe.
    #[value(alias = "vk")]
    Vulkan,
}

impl From<BackendArg> for BackendChoice {
    fn from(arg: BackendArg) -> Self {
        match arg {
            BackendArg::Auto => Self::Auto,
            BackendArg::Gl => Self::Gl,
            BackendArg::Vulkan => Self::Vulkan,
        }
    }
}

/// `--msaa`: the sample counts the targets support.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Msaa {
    /// No multisampling.
    #[value(name = "1")]
    Off,
    /// Four samples per pixel.
    #[value(name = "4")]
    X4,
}

impl Msaa {
    pub fn samples(self) -> u32 {
        match self {
            Self::Off => 1,
            Self::X4 => 4,
        }
    }
}

#[derive(clap::Args, Debug, Clone)]
pub struct GpuArgs {
    /// GPU backend.
    // `WGPU_BACKEND` is often written in capitals, and wgpu's own spellings (gles, vk) are accepted.
    #[arg(long, env = "WGPU_BACKEND", value_enum, default_value_t = BackendArg::Auto, ignore_case = true)]
    pub backend: BackendArg,
    /// Image width in pixels.
    #[arg(long, default_value_t = 1920, value_parser = clap::value_parser!(u32).range(1..=65_536))]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 1080, value_parser = clap::value_parser!(u32).range(1..=65_536))]
    pub height: u32,
    /// Multisample anti-aliasing samples, 1 being off. Default: 4 forward, 1 deferred (which needs 1).
    #[arg(long, value_enum)]
    pub msaa: Option<Msaa>,
}

impl GpuArgs {
    /// The sample count for `pipeline`, defaulting to what it supports best.
    pub fn samples(&self, pipeline: Pipeline) -> u32 {
        samples(self.msaa, pipeline)
    }
}

/// The sample count `--msaa` gives for `pipeline`, defaulting to what it supports best.
pub fn samples(msaa: Option<Msaa>, pipeline: Pipeline) -> u32 {
    msaa.map_or(
        match pipeline {
            Pipeline::Forward => 4,
            Pipeline::Deferred => 1,
        },
        Msaa::samples,
    )
}

/// Opens the GPU and an offscreen target, with errors that name the option at fault.
pub fn open_target(gpu: &GpuArgs, pipeline: Pipeline) -> anyhow::Result<(GpuContext, OffscreenTarget)> {
    let samples = gpu.samples(pipeline);
    if pipeline == Pipeline::Deferred && samples != 1 {
        bail!("--msaa {samples}: the deferred pipeline renders without MSAA; use --msaa 1 or --pipeline forward");
    }
    let ctx = GpuContext::new(gpu.backend.into())?;
    let target = OffscreenTarget::new(&ctx, gpu.width, gpu.height, samples)
        .with_context(|| format!("--width {} --height {} --msaa {samples}", gpu.width, gpu.height))?;
    Ok((ctx, target))
}
