//! `relief`: the command-line program. `render` draws the built-in demo, or a Lua scene script, to
//! PNGs; `bench` measures the cost of normal mapping on the demo.

mod bench;
mod bench_models;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Context, bail};
use clap::{Parser, Subcommand};
use relief_core::TangentMethod;
use relief_core::demo::{self, DemoOptions};
use relief_core::scene::Scene;
use relief_core::world::World;
use relief_core::{LightKind, ShadingModel};
use relief_render::{
    BackendChoice, FrameOptions, GpuContext, NormalPath, OffscreenTarget, Pipeline, RenderTarget, Renderer, ViewMode,
};
use relief_script::{Script, ScriptOptions};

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
    /// Multisample anti-aliasing: 1 (off) or 4. Default: 4 forward, 1 deferred (which needs 1).
    #[arg(long, value_parser = parse_msaa)]
    pub msaa: Option<u32>,
}

impl GpuArgs {
    /// The sample count for `pipeline`, defaulting to what it supports best.
    pub fn samples(&self, pipeline: Pipeline) -> u32 {
        self.msaa.unwrap_or(match pipeline {
            Pipeline::Forward => 4,
            Pipeline::Deferred => 1,
        })
    }
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Render the built-in demo (the thesis's Picture 13), or a Lua scene script, to a PNG.
    Render {
        /// A Lua scene script (`.lua`) or a model (`.glb`, `.gltf`, `.obj`) to render instead of the
        /// built-in demo.
        scene: Option<PathBuf>,
        /// Built-in scene when no SCENE is given: `cubes` (the thesis's Picture 13) or `lights` (a
        /// brick room lit by --lights moving coloured point lights).
        #[arg(long, default_value = "cubes", value_parser = ["cubes", "lights"])]
        demo: String,
        /// Number of point lights in `--demo lights`.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1_048_576))]
        lights: Option<u32>,
        /// About how many lights reach each point in `--demo lights` (their ranges follow).
        #[arg(long, default_value_t = 8.0, value_parser = parse_reach)]
        reach: f32,
        /// Rendering pipeline: forward or deferred (default: forward, or what a script sets in
        /// `relief.root.pipeline`).
        #[arg(long, value_parser = parse_pipeline)]
        pipeline: Option<Pipeline>,
        /// Clustered light culling: on (forward+ / tiled deferred) or off (every light on every
        /// pixel) (default: on, or a script's `relief.root.culling`).
        #[arg(long, value_parser = ["on", "off"])]
        culling: Option<String>,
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
        /// Render only frame K (0-based) of the animation, after K + 1 updates, to OUT.
        #[arg(long, value_name = "K", conflicts_with = "frames", value_parser = clap::value_parser!(u32).range(0..=1_000_000))]
        frame: Option<u32>,
        /// A folder (besides the script's own) the script may read textures from; repeatable.
        #[arg(long = "allow-path", value_name = "DIR")]
        allow_path: Vec<PathBuf>,
        /// What to draw: shaded, normals, tangents, uv, albedo, diffuse, specular or light-count.
        #[arg(long, default_value = "shaded", value_parser = parse_view)]
        view: ViewMode,
        /// Normal-mapping path: tangent (the thesis's) or world.
        #[arg(long, default_value = "tangent", value_parser = parse_path)]
        normal_path: NormalPath,
        /// Reflection model for every material: blinn-phong, phong or pbr (default: each material's own).
        #[arg(long, value_parser = parse_shading)]
        shading: Option<ShadingModel>,
        /// Tangent generation for the built-in demo: mikktspace or per-triangle (the thesis's equation 23).
        #[arg(long, default_value = "mikktspace", value_parser = parse_tangents)]
        tangents: TangentMethod,
        /// For a model file: `file` views it through the file's first camera (a camera framing the
        /// model when it has none); `framed` always frames the model.
        #[arg(long, default_value = "file", value_parser = ["file", "framed"])]
        camera: String,
        /// For a model file: add the default key and fill lights to the file's own lights (a file
        /// with none gets them anyway).
        #[arg(long)]
        light_rig: bool,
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

fn parse_pipeline(s: &str) -> Result<Pipeline, String> {
    one_of(s, "pipeline", &["forward", "deferred"], Pipeline::parse)
}

fn parse_path(s: &str) -> Result<NormalPath, String> {
    one_of(s, "normal path", &["tangent", "world"], NormalPath::parse)
}

fn parse_shading(s: &str) -> Result<ShadingModel, String> {
    one_of(s, "shading model", &["blinn-phong", "phong", "pbr"], ShadingModel::parse)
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

fn parse_reach(s: &str) -> Result<f32, String> {
    let v = parse_finite(s, "reach")?;
    if !(0.1..=1000.0).contains(&v) {
        return Err(format!("reach `{s}` must be between 0.1 and 1000"));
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
pub fn open_target(gpu: &GpuArgs, pipeline: Pipeline) -> anyhow::Result<(GpuContext, OffscreenTarget)> {
    let samples = gpu.samples(pipeline);
    if pipeline == Pipeline::Deferred && samples != 1 {
        bail!("--msaa {samples}: the deferred pipeline renders without MSAA; use --msaa 1 or --pipeline forward");
    }
    let ctx = GpuContext::new(gpu.backend)?;
    let target = OffscreenTarget::new(&ctx, gpu.width, gpu.height, samples)
        .with_context(|| format!("--width {} --height {} --msaa {samples}", gpu.width, gpu.height))?;
    Ok((ctx, target))
}

fn frame_path(out: &Path, index: u32) -> PathBuf {
    let stem = out.file_stem().map_or_else(|| "relief".into(), |s| s.to_string_lossy().into_owned());
    out.with_file_name(format!("{stem}-{index:04}.png"))
}

/// What `render` was asked to draw and how.
#[derive(Debug)]
struct RenderJob<'a> {
    gpu: &'a GpuArgs,
    out: &'a Path,
    time: f32,
    frames: u32,
    fps: f32,
    frame: Option<u32>,
    options: FrameOptions,
    tangents: TangentMethod,
    demo: &'a str,
    lights: Option<u32>,
    reach: f32,
    /// Whether --pipeline / --culling were given; otherwise a script may choose.
    pipeline_given: bool,
    culling_given: bool,
    /// `--camera framed`: ignore a model file's own camera.
    framed_camera: bool,
    /// `--light-rig`: add the default lights to a model file's own.
    light_rig: bool,
}

impl RenderJob<'_> {
    /// The frame indices to write, and whether OUT is numbered.
    fn frames(&self) -> (std::ops::Range<u32>, bool) {
        match self.frame {
            Some(k) => (k..k + 1, false),
            None => (0..self.frames, self.frames > 1),
        }
    }

    fn path(&self, frame: u32, numbered: bool) -> PathBuf {
        if numbered { frame_path(self.out, frame) } else { self.out.to_path_buf() }
    }
}

fn check_out(out: &Path) -> anyhow::Result<()> {
    if out.extension().is_none_or(|e| !e.eq_ignore_ascii_case("png")) {
        bail!("--out {}: the output must be a .png file", out.display());
    }
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty())
        && !dir.is_dir()
    {
        bail!("--out {}: the folder {} does not exist", out.display(), dir.display());
    }
    Ok(())
}

/// Draws one scene and writes it.
fn write_frame(
    ctx: &GpuContext,
    target: &OffscreenTarget,
    renderer: &mut Renderer,
    gpu_scene: &mut Option<relief_render::GpuScene>,
    scene: &Scene,
    job: &RenderJob<'_>,
    path: &Path,
) -> anyhow::Result<()> {
    let gpu = match gpu_scene {
        Some(g) => g,
        None => gpu_scene.insert(renderer.upload(ctx, scene)?),
    };
    renderer.render(ctx, gpu, scene, target, &job.options)?;
    let image = target.read_rgba8(ctx)?;
    image.save(path).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

fn render_demo(job: &RenderJob<'_>) -> anyhow::Result<()> {
    if job.demo == "lights" {
        return render_lights_demo(job);
    }
    if job.lights.is_some() {
        bail!("--lights applies to --demo lights only");
    }
    let (ctx, target) = open_target(job.gpu, job.options.pipeline)?;
    let mut renderer = Renderer::new(&ctx, target.format(), target.sample_count());
    let mut scene = demo::demo_scene(&DemoOptions { time: job.time, tangents: job.tangents, ..DemoOptions::default() });
    let mut gpu_scene = None;
    let (frames, numbered) = job.frames();
    for frame in frames {
        let t = job.time + frame as f32 / job.fps;
        if let LightKind::Point { position, .. } = &mut scene.lights[0].kind {
            *position = demo::light_position(t);
        }
        let path = job.path(frame, numbered);
        write_frame(&ctx, &target, &mut renderer, &mut gpu_scene, &scene, job, &path)?;
        let gpu = job.gpu;
        println!("wrote {} ({}×{}, {}, light at t = {t:.3} s)", path.display(), gpu.width, gpu.height, ctx.describe());
    }
    Ok(())
}

fn render_lights_demo(job: &RenderJob<'_>) -> anyhow::Result<()> {
    let lights = job.lights.unwrap_or(256);
    let (ctx, target) = open_target(job.gpu, job.options.pipeline)?;
    let mut renderer = Renderer::new(&ctx, target.format(), target.sample_count());
    let mut gpu_scene = None;
    let (frames, numbered) = job.frames();
    for frame in frames {
        let t = job.time + frame as f32 / job.fps;
        let scene = demo::lights_scene(&demo::LightsOptions { lights, time: t, reach: job.reach });
        let path = job.path(frame, numbered);
        write_frame(&ctx, &target, &mut renderer, &mut gpu_scene, &scene, job, &path)?;
        let gpu = job.gpu;
        println!(
            "wrote {} ({}×{}, {}, {lights} lights, {:?}, t = {t:.3} s)",
            path.display(),
            gpu.width,
            gpu.height,
            ctx.describe(),
            job.options.pipeline
        );
    }
    Ok(())
}

/// Imports a model file and renders it (with a default light rig and framing camera when the file
/// has none).
fn render_model(job: &RenderJob<'_>, path: &Path) -> anyhow::Result<()> {
    // Through the asset manager, so a slow load shows a progress bar on stderr.
    let manager = relief_assets::AssetManager::new().context("starting the asset loader threads")?;
    let handle = manager.load_model(path);
    let _bar = manager.progress_bar();
    let imported = match handle.wait(Duration::from_secs(600)) {
        relief_assets::AssetState::Ready(imported) => imported,
        relief_assets::AssetState::Failed(message) => bail!("{message}"),
        _ => bail!("{}: still loading after 10 minutes", path.display()),
    };
    let prefix = path.display().to_string();
    for warning in &imported.warnings {
        // Most importer warnings name the file already.
        if warning.starts_with(&prefix) {
            eprintln!("relief: warning: {warning}");
        } else {
            eprintln!("relief: warning: {prefix}: {warning}");
        }
    }
    let mut scene = imported.to_scene();
    if job.framed_camera {
        scene.camera = imported.framing_camera();
    }
    // A file without lights already got the rig in `to_scene`.
    if job.light_rig && imported.nodes.iter().any(|n| n.light.is_some()) {
        scene.lights.extend(relief_assets::default_light_rig());
    }
    let (ctx, target) = open_target(job.gpu, job.options.pipeline)?;
    let mut renderer = Renderer::new(&ctx, target.format(), target.sample_count());
    let mut gpu_scene = None;
    let (frames, numbered) = job.frames();
    for frame in frames {
        let out = job.path(frame, numbered);
        write_frame(&ctx, &target, &mut renderer, &mut gpu_scene, &scene, job, &out)?;
        let gpu = job.gpu;
        println!(
            "wrote {} ({}×{}, {}, {}: {} objects, {} lights)",
            out.display(),
            gpu.width,
            gpu.height,
            ctx.describe(),
            path.display(),
            scene.objects.len(),
            scene.lights.len()
        );
    }
    Ok(())
}

/// How long to let spawned script threads finish what they were doing before a frame is drawn.
const SETTLE: Duration = Duration::from_secs(10);

/// Runs a scene script and renders its frames: before frame i, `update(1/fps, time + i/fps)`.
/// A script chooses its pipeline per scene through properties of the root entity
/// (`relief.root.pipeline = "deferred"`, `relief.root.culling = false`); flags given on the command
/// line win.
fn scene_settings<'a>(job: &RenderJob<'a>, world: &World, path: &Path) -> anyhow::Result<RenderJob<'a>> {
    let mut options = job.options;
    let root = world.root();
    if !job.pipeline_given
        && let Ok(name) = world.get_as::<std::sync::Arc<str>>(root, "pipeline")
    {
        options.pipeline = Pipeline::parse(&name).with_context(|| {
            format!(
                "{}: relief.root.pipeline = \"{name}\" is not a pipeline; use \"forward\" or \"deferred\"",
                path.display()
            )
        })?;
    }
    if !job.culling_given
        && let Ok(on) = world.get_as::<bool>(root, "culling")
    {
        options.culling = on;
    }
    Ok(RenderJob { options, ..*job })
}

fn render_script(job: &RenderJob<'_>, path: &Path, allow: &[PathBuf]) -> anyhow::Result<()> {
    let extension = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    // Assimp formats go to the importer even when the feature is off: it answers with how to enable it.
    let model = relief_assets::MODEL_EXTENSIONS.contains(&extension.as_str())
        || relief_assets::ASSIMP_EXTENSIONS.contains(&extension.as_str());
    if model {
        if !allow.is_empty() {
            bail!("--allow-path applies to Lua scripts only");
        }
        return render_model(job, path);
    }
    if extension != "lua" {
        bail!(
            "{}: a SCENE must be a Lua script (.lua) or a model ({})",
            path.display(),
            relief_assets::model_extensions().iter().map(|e| format!(".{e}")).collect::<Vec<_>>().join(", ")
        );
    }
    for dir in allow {
        if !dir.is_dir() {
            bail!("--allow-path {}: no such folder", dir.display());
        }
    }
    // The script runs before the GPU opens, so a broken script fails fast and without a GPU.
    let world = World::new();
    let options = ScriptOptions { allowed_paths: allow.to_vec(), ..ScriptOptions::default() };
    let mut script = Script::load(path, world.clone(), options)?;
    let job = &scene_settings(job, &world, path)?;
    let (frames, numbered) = job.frames();
    let dt = 1.0 / job.fps;
    let mut ready = None;
    for frame in 0..frames.end {
        script.update(dt, job.time + frame as f32 * dt)?;
        script.settle(SETTLE);
        script.check_threads()?;
        if !frames.contains(&frame) {
            continue;
        }
        let (ctx, target, renderer, gpu_scene) = match &mut ready {
            Some(r) => r,
            None => {
                let (ctx, target) = open_target(job.gpu, job.options.pipeline)?;
                let renderer = Renderer::new(&ctx, target.format(), target.sample_count());
                ready.insert((ctx, target, renderer, None))
            }
        };
        let scene = world.snapshot();
        let out = job.path(frame, numbered);
        let t = job.time + frame as f32 * dt;
        let timed = RenderJob { options: FrameOptions { time: t, ..job.options }, ..*job };
        write_frame(ctx, target, renderer, gpu_scene, &scene, &timed, &out)?;
        let gpu = job.gpu;
        println!(
            "wrote {} ({}×{}, {}, {} frame {frame} at t = {t:.3} s)",
            out.display(),
            gpu.width,
            gpu.height,
            ctx.describe(),
            path.display()
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Render {
            scene,
            demo,
            lights,
            reach,
            pipeline,
            culling,
            gpu,
            out,
            time,
            frames,
            fps,
            frame,
            allow_path,
            view,
            normal_path,
            shading,
            tangents,
            camera,
            light_rig,
        } => {
            let job = RenderJob {
                gpu,
                out,
                time: *time,
                frames: *frames,
                fps: *fps,
                frame: *frame,
                options: FrameOptions {
                    pipeline: pipeline.unwrap_or_default(),
                    culling: culling.as_deref() != Some("off"),
                    normal_path: *normal_path,
                    view: *view,
                    shading_override: *shading,
                    ..FrameOptions::default()
                },
                tangents: *tangents,
                demo,
                lights: *lights,
                reach: *reach,
                pipeline_given: pipeline.is_some(),
                culling_given: culling.is_some(),
                framed_camera: camera == "framed",
                light_rig: *light_rig,
            };
            check_out(out).and_then(|()| match scene {
                Some(_) if demo != "cubes" || lights.is_some() => {
                    bail!("--demo and --lights choose a built-in scene; they cannot be combined with a SCENE file")
                }
                Some(path) => render_script(&job, path, allow_path),
                None if !allow_path.is_empty() => bail!("--allow-path only applies when rendering a SCENE script"),
                None => render_demo(&job),
            })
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
