//! `relief`: the command-line program. `render` draws the built-in demo to a PNG; `bench` measures
//! the cost of normal mapping on it.

mod bench;

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::{Parser, Subcommand};
use relief_core::TangentMethod;
use relief_core::demo::{self, DemoOptions};
use relief_core::{LightKind, ShadingModel};
use relief_render::{
    BackendChoice, FrameOptions, GpuContext, NormalPath, OffscreenTarget, RenderTarget, Renderer, ViewMode,
};

#[derive(Parser, Debug)]
#[command(name = "relief", version, about = "Relief: dynamic lighting and normal mapping on wgpu")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args, Debug, Clone)]
pub struct GpuArgs {
    /// GPU backend: auto (Vulkan, then GL), gl or vulkan.
    #[arg(long, env = "WGPU_BACKEND", default_value = "auto", value_parser = parse_backend)]
    pub backend: BackendChoice,
    /// Image width in pixels.
    #[arg(long, default_value_t = 1920, value_parser = clap::value_parser!(u32).range(1..=65_536))]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 1080, value_parser = clap::value_parser!(u32).range(1..=65_536))]
    pub height: u32,
    /// Multisample anti-aliasing: 1 (off) or 4.
    #[arg(long, default_value_t = 4, value_parser = parse_msaa)]
    pub msaa: u32,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Render the built-in demo (the thesis's Picture 13) to a PNG.
    Render {
        #[command(flatten)]
        gpu: GpuArgs,
        /// Output PNG path.
        #[arg(long, default_value = "relief.png")]
        out: PathBuf,
        /// Seconds along the light's orbit (one orbit takes 8 s), so the moving light can be seen.
        #[arg(long, default_value_t = 0.0, value_parser = parse_time)]
        time: f32,
        /// Render this many frames along the light's path instead of one, as OUT-0000.png, OUT-0001.png, …
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=10_000))]
        frames: u32,
        /// Frames per second of the sequence written by --frames.
        #[arg(long, default_value_t = 12.0, value_parser = parse_fps)]
        fps: f32,
        /// What to draw: shaded, normals, tangents, uv, albedo, diffuse or specular.
        #[arg(long, default_value = "shaded", value_parser = parse_view)]
        view: ViewMode,
        /// Normal-mapping path: tangent (the thesis's) or world.
        #[arg(long, default_value = "tangent", value_parser = parse_path)]
        normal_path: NormalPath,
        /// Reflection model for every material: blinn-phong or phong (default: each material's own).
        #[arg(long, value_parser = parse_shading)]
        shading: Option<ShadingModel>,
        /// Tangent generation: mikktspace or per-triangle (the thesis's equation 23).
        #[arg(long, default_value = "mikktspace", value_parser = parse_tangents)]
        tangents: TangentMethod,
    },
    /// Measure frame times of the demo: diffuse only vs normal-mapped on both paths.
    Bench(bench::BenchArgs),
}

fn one_of<T: Copy>(s: &str, what: &str, options: &[&str], parse: impl Fn(&str) -> Option<T>) -> Result<T, String> {
    parse(s).ok_or_else(|| format!("unknown {what} `{s}`; expected one of: {}", options.join(", ")))
}

fn parse_backend(s: &str) -> Result<BackendChoice, String> {
    one_of(s, "backend", &["auto", "gl", "vulkan"], BackendChoice::parse)
}

fn parse_view(s: &str) -> Result<ViewMode, String> {
    let names: Vec<&str> = ViewMode::ALL.iter().map(|(n, _)| *n).collect();
    one_of(s, "view", &names, ViewMode::parse)
}

fn parse_path(s: &str) -> Result<NormalPath, String> {
    one_of(s, "normal path", &["tangent", "world"], NormalPath::parse)
}

fn parse_shading(s: &str) -> Result<ShadingModel, String> {
    one_of(s, "shading model", &["blinn-phong", "phong"], ShadingModel::parse)
}

fn parse_tangents(s: &str) -> Result<TangentMethod, String> {
    one_of(s, "tangent method", &["mikktspace", "per-triangle"], TangentMethod::parse)
}

fn parse_msaa(s: &str) -> Result<u32, String> {
    match s {
        "1" => Ok(1),
        "4" => Ok(4),
        _ => Err(format!("MSAA sample count `{s}` is not supported; expected 1 or 4")),
    }
}

fn parse_finite(s: &str, what: &str) -> Result<f32, String> {
    let v: f32 = s.parse().map_err(|_| format!("{what} `{s}` is not a number"))?;
    if !v.is_finite() {
        return Err(format!("{what} `{s}` must be finite"));
    }
    Ok(v)
}

fn parse_time(s: &str) -> Result<f32, String> {
    parse_finite(s, "time")
}

fn parse_fps(s: &str) -> Result<f32, String> {
    let v = parse_finite(s, "fps")?;
    if v <= 0.0 {
        return Err(format!("fps `{s}` must be greater than zero"));
    }
    Ok(v)
}

/// Opens the GPU and an offscreen target, with errors that name the option at fault.
pub fn open_target(gpu: &GpuArgs) -> anyhow::Result<(GpuContext, OffscreenTarget)> {
    let ctx = GpuContext::new(gpu.backend)?;
    let target = OffscreenTarget::new(&ctx, gpu.width, gpu.height, gpu.msaa)
        .with_context(|| format!("--width {} --height {} --msaa {}", gpu.width, gpu.height, gpu.msaa))?;
    Ok((ctx, target))
}

fn frame_path(out: &std::path::Path, index: u32) -> PathBuf {
    let stem = out.file_stem().map_or_else(|| "relief".into(), |s| s.to_string_lossy().into_owned());
    out.with_file_name(format!("{stem}-{index:04}.png"))
}

#[allow(clippy::too_many_arguments)]
fn render(
    gpu: &GpuArgs,
    out: &std::path::Path,
    time: f32,
    frames: u32,
    fps: f32,
    view: ViewMode,
    normal_path: NormalPath,
    shading: Option<ShadingModel>,
    tangents: TangentMethod,
) -> anyhow::Result<()> {
    if out.extension().is_none_or(|e| !e.eq_ignore_ascii_case("png")) {
        bail!("--out {}: the output must be a .png file", out.display());
    }
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty())
        && !dir.is_dir()
    {
        bail!("--out {}: the folder {} does not exist", out.display(), dir.display());
    }
    let (ctx, target) = open_target(gpu)?;
    let mut renderer = Renderer::new(&ctx, target.format(), target.sample_count());
    let mut scene = demo::demo_scene(&DemoOptions { time, tangents, ..DemoOptions::default() });
    let mut gpu_scene = renderer.upload(&ctx, &scene)?;
    let options = FrameOptions { normal_path, view, shading_override: shading, ..FrameOptions::default() };
    for frame in 0..frames {
        let t = time + frame as f32 / fps;
        if let LightKind::Point { position, .. } = &mut scene.lights[0].kind {
            *position = demo::light_position(t);
        }
        renderer.render(&ctx, &mut gpu_scene, &scene, &target, &options)?;
        let image = target.read_rgba8(&ctx)?;
        let path = if frames == 1 { out.to_path_buf() } else { frame_path(out, frame) };
        image.save(&path).with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {} ({}×{}, {}, light at t = {t:.3} s)", path.display(), gpu.width, gpu.height, ctx.describe());
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Render { gpu, out, time, frames, fps, view, normal_path, shading, tangents } => {
            render(gpu, out, *time, *frames, *fps, *view, *normal_path, *shading, *tangents)
        }
        Command::Bench(args) => bench::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("relief: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
