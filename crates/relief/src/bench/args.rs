//! The options of `relief bench`.

use clap::ValueEnum;

use crate::gpu::GpuArgs;

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    #[command(flatten)]
    pub gpu: GpuArgs,
    /// Timed frames per configuration (after warm-up); the median is reported.
    #[arg(long, default_value_t = 40, value_parser = clap::value_parser!(u32).range(3..=100_000))]
    pub frames: u32,
    /// Extra coloured point lights beside the demo's one (a second table row set uses 7 more).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=4096))]
    pub extra_lights: u32,
    /// Which measurement.
    #[arg(long, value_enum, default_value_t = Suite::NormalMapping)]
    pub suite: Suite,
    /// The asset corpus, for `--suite models` (the repository's copy, from its root).
    #[arg(long, env = "RELIEF_ASSETS", default_value = "assets/corpus")]
    pub assets: std::path::PathBuf,
    /// Timed loads per model for `--suite models` (after one cold run, reported apart).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub runs: u32,
    /// Light counts for `--suite lights`, comma-separated.
    #[arg(long, default_value = "1,16,256,1024,4096,16384", value_delimiter = ',')]
    pub lights: Vec<u32>,
    /// About how many lights reach each point of the lights room (`--suite lights`).
    #[arg(long, default_value_t = 8.0)]
    pub reach: f32,
    /// Forward rendering without culling is skipped above this many lights (it becomes unbearable).
    #[arg(long, default_value_t = 256)]
    pub unculled_max: u32,
}

/// `--suite`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Suite {
    /// The demo: diffuse only vs both normal-mapping paths.
    NormalMapping,
    /// The many-lights room at 1 to 16,384 lights: forward without culling, forward+, deferred;
    /// MSAA is forced to 1 there, as deferred needs.
    Lights,
    /// Load time to first frame of FlightHelmet, DamagedHelmet and the 100k dragon, and tangent
    /// generation alone.
    Models,
    /// The thesis's Table 2: every surface-detail method against displaced geometry (frame time,
    /// vertices, FLIP error at a front and a grazing view), and a picture of them side by side.
    SurfaceDetail,
}
