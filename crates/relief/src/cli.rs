//! The command line: subcommands, their options, and one `clap::ValueEnum` for every closed set of
//! names, each converted to the library's own type by a `From` impl here and nowhere else. clap
//! lists the allowed values when one is misspelled.

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};
use relief_core::{ShadingModel, TangentMethod};
use relief_render::{FrameOptions, NormalPath, Pipeline, ViewMode};

use crate::bench::BenchArgs;
use crate::gpu::{BackendArg, GpuArgs, Msaa};

#[derive(Parser, Debug)]
#[command(name = "relief", version, about = "Relief: dynamic lighting and normal mapping on wgpu")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render the built-in demo (the thesis's Picture 13), or a Lua scene script, to a PNG.
    Render(RenderArgs),
    /// Open a window on the built-in demo, a Lua scene script or a model: orbit, fly, play, edit.
    View(ViewArgs),
    /// Measure frame times of the demo: diffuse only vs normal-mapped on both paths.
    Bench(BenchArgs),
    /// Texture tools: height-to-normal, flip-green, object-to-tangent, tangent-to-object, inspect.
    Texture(crate::texture::TextureArgs),
    /// Bake HIGH's detail into maps for LOW: tangent-space and object-space normal maps (in the
    /// renderer's own tangent basis for LOW) and a height map.
    Bake(crate::bake::BakeArgs),
}

#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    pub source: SourceArgs,
    #[command(flatten)]
    pub look: LookArgs,
    #[command(flatten)]
    pub gpu: GpuArgs,
    /// Output PNG path.
    #[arg(long, default_value = "relief.png")]
    pub out: PathBuf,
    /// Seconds along the light's orbit (one orbit takes 8 s), so the moving light can be seen.
    #[arg(long, default_value_t = 0.0, value_parser = parse_time)]
    pub time: f32,
    /// Render this many frames along the light's path instead of one, as OUT-0000.png, OUT-0001.png, …
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub frames: u32,
    /// Frames per second of the sequence written by --frames.
    #[arg(long, default_value_t = 12.0, value_parser = parse_fps)]
    pub fps: f32,
    /// Render only frame K (0-based) of the animation, after K + 1 updates, to OUT.
    #[arg(long, value_name = "K", conflicts_with = "frames", value_parser = clap::value_parser!(u32).range(0..=1_000_000))]
    pub frame: Option<u32>,
}

/// `relief view`: the same scene and look options as `render`, in a window.
#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    #[command(flatten)]
    pub source: SourceArgs,
    #[command(flatten)]
    pub look: LookArgs,
    /// The backend, the window's first size (--width, --height) and MSAA.
    #[command(flatten)]
    pub gpu: WindowArgs,
    /// Show frames as soon as they are drawn instead of waiting for the display (to measure).
    #[arg(long)]
    pub no_vsync: bool,
    /// Folder the screenshot key (P) writes relief-view-NNNN.png files to.
    #[arg(long, value_name = "DIR", default_value = ".")]
    pub screenshot_dir: PathBuf,
    /// Read the engine's own WGSL from relief-render's source tree (the one this binary was built
    /// from, or DIR, a copy of its `src` folder) and rebuild the pipelines when a file is saved; a
    /// file that does not compile shows its error and the last good shaders keep drawing.
    #[arg(long, value_name = "DIR", num_args = 0..=1, default_missing_value = "")]
    pub dev: Option<PathBuf>,
    /// Start with the panel hidden (Tab shows it).
    #[arg(long)]
    pub no_panel: bool,
    /// Screenshots (P) rendered offscreen at this size, e.g. 3840x2160, instead of the window's
    /// (the panel is left out of them).
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub screenshot_size: Option<(u32, u32)>,
    /// Write a screenshot of frame N (as P does, panel included when shown), then quit: for
    /// scripted pictures of the viewer.
    #[arg(long, value_name = "N")]
    pub screenshot_frame: Option<u32>,
    /// Time N frames in the window and the same N frames offscreen at the window's size, in
    /// alternating blocks of 5 (each frame waited for, after 5 unmeasured ones; the panel hidden),
    /// print both medians and their ratio, and quit.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(3..=100_000))]
    pub time_frames: Option<u32>,
}

/// `relief view`'s GPU options: those of [`GpuArgs`], but the window's size is what fits the
/// screen unless given.
#[derive(clap::Args, Debug)]
pub struct WindowArgs {
    /// GPU backend.
    #[arg(long, env = "WGPU_BACKEND", value_enum, default_value_t = BackendArg::Auto, ignore_case = true)]
    pub backend: BackendArg,
    /// Window width in pixels [default: 1920, or less to fit the screen, keeping 16:9].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=65_536))]
    pub width: Option<u32>,
    /// Window height in pixels [default: 1080, or less to fit the screen, keeping 16:9].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=65_536))]
    pub height: Option<u32>,
    /// Multisample anti-aliasing samples, 1 being off. Default: 4 forward, 1 deferred (which needs 1).
    #[arg(long, value_enum)]
    pub msaa: Option<Msaa>,
}

impl WindowArgs {
    /// The sample count for `pipeline`, defaulting to what it supports best.
    pub fn samples(&self, pipeline: Pipeline) -> u32 {
        crate::gpu::samples(self.msaa, pipeline)
    }
}

/// What to draw: a built-in demo or a SCENE file, and how to stage it. Shared by `render` and
/// `view`.
#[derive(clap::Args, Clone, Debug)]
pub struct SourceArgs {
    /// A Lua scene script (`.lua`) or a model (`.glb`, `.gltf`, `.obj`) to render instead of the
    /// built-in demo.
    pub scene: Option<PathBuf>,
    /// Built-in scene when no SCENE is given.
    #[arg(long, value_enum, default_value_t = Demo::Cubes)]
    pub demo: Demo,
    /// Number of point lights in `--demo lights`.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1_048_576))]
    pub lights: Option<u32>,
    /// About how many lights reach each point in `--demo lights` (their ranges follow).
    #[arg(long, default_value_t = 8.0, value_parser = parse_reach)]
    pub reach: f32,
    /// A folder (besides the script's own) the script may read textures from; repeatable.
    #[arg(long = "allow-path", value_name = "DIR")]
    pub allow_path: Vec<PathBuf>,
    /// Tangent generation for the built-in demo.
    // Case is ignored, as the library's parser of the same names (used by scene files) ignores it.
    #[arg(long, value_enum, default_value_t = TangentsArg::Mikktspace, ignore_case = true)]
    pub tangents: TangentsArg,
    /// For a model file: which camera to view it through.
    #[arg(long, value_enum, default_value_t = CameraChoice::File)]
    pub camera: CameraChoice,
    /// For a model file: add the default key and fill lights to the file's own lights (a file
    /// with none gets them anyway).
    #[arg(long)]
    pub light_rig: bool,
}

/// How to draw it: pipeline, culling, view, normal path, reflection model. Shared by `render` and
/// `view`.
#[derive(clap::Args, Debug)]
pub struct LookArgs {
    /// Rendering pipeline (default: forward, or what a script sets in `relief.root.pipeline`).
    #[arg(long, value_enum)]
    pub pipeline: Option<PipelineArg>,
    /// Clustered light culling (default: on, or a script's `relief.root.culling`).
    #[arg(long, value_enum)]
    pub culling: Option<Culling>,
    /// What to draw.
    #[arg(long, value_enum, default_value_t = ViewArg::Shaded)]
    pub view: ViewArg,
    /// Normal-mapping path.
    #[arg(long, value_enum, default_value_t = NormalPathArg::Tangent)]
    pub normal_path: NormalPathArg,
    /// Reflection model for every material (default: each material's own).
    #[arg(long, value_enum)]
    pub shading: Option<ShadingArg>,
}

impl LookArgs {
    /// The frame options these flags ask for, before a script's own choices.
    pub fn frame_options(&self) -> FrameOptions {
        FrameOptions {
            pipeline: self.pipeline.map(Into::into).unwrap_or_default(),
            culling: self.culling.is_none_or(Into::into),
            normal_path: self.normal_path.into(),
            view: self.view.into(),
            shading_override: self.shading.map(Into::into),
            ..FrameOptions::default()
        }
    }
}

/// `--demo`: the built-in scenes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Demo {
    /// The thesis's Picture 13: two brick cubes and an orbiting point light.
    Cubes,
    /// A brick room lit by --lights moving coloured point lights.
    Lights,
}

/// `--culling`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Culling {
    /// Clustered: forward+ / tiled deferred.
    On,
    /// Every light on every pixel.
    Off,
}

impl From<Culling> for bool {
    fn from(culling: Culling) -> Self {
        culling == Culling::On
    }
}

/// `--camera`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CameraChoice {
    /// The file's first camera (a camera framing the model when it has none).
    File,
    /// Always frame the model.
    Framed,
}

/// `--pipeline`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PipelineArg {
    Forward,
    Deferred,
}

impl From<PipelineArg> for Pipeline {
    fn from(arg: PipelineArg) -> Self {
        match arg {
            PipelineArg::Forward => Self::Forward,
            PipelineArg::Deferred => Self::Deferred,
        }
    }
}

/// `--view`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ViewArg {
    /// Full lighting.
    Shaded,
    /// World-space normal after normal mapping, stored as n·0.5+0.5.
    Normals,
    /// World-space tangent, stored as t·0.5+0.5.
    Tangents,
    /// fract(uv) in red/green; blue marks mirrored tangent frames.
    Uv,
    /// Diffuse texture × diffuse colour.
    Albedo,
    /// Sum of the diffuse terms.
    Diffuse,
    /// Sum of the specular terms.
    Specular,
    /// Heat map of how many lights reach each pixel's cluster.
    LightCount,
}

impl From<ViewArg> for ViewMode {
    fn from(arg: ViewArg) -> Self {
        match arg {
            ViewArg::Shaded => Self::Shaded,
            ViewArg::Normals => Self::Normals,
            ViewArg::Tangents => Self::Tangents,
            ViewArg::Uv => Self::Uv,
            ViewArg::Albedo => Self::Albedo,
            ViewArg::Diffuse => Self::Diffuse,
            ViewArg::Specular => Self::Specular,
            ViewArg::LightCount => Self::LightCount,
        }
    }
}

/// `--normal-path`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum NormalPathArg {
    /// The thesis's: lighting in tangent space.
    #[value(alias = "tangent-space")]
    Tangent,
    /// The map's normal moved into world space.
    #[value(alias = "world-space")]
    World,
}

impl From<NormalPathArg> for NormalPath {
    fn from(arg: NormalPathArg) -> Self {
        match arg {
            NormalPathArg::Tangent => Self::TangentSpace,
            NormalPathArg::World => Self::WorldSpace,
        }
    }
}

/// `--shading`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ShadingArg {
    /// The thesis's equation 19.
    BlinnPhong,
    /// The thesis's equation 18.
    Phong,
    /// Cook-Torrance (GGX), as glTF's appendix B.
    Pbr,
}

impl From<ShadingArg> for ShadingModel {
    fn from(arg: ShadingArg) -> Self {
        match arg {
            ShadingArg::BlinnPhong => Self::BlinnPhong,
            ShadingArg::Phong => Self::Phong,
            ShadingArg::Pbr => Self::Pbr,
        }
    }
}

/// `--tangents`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TangentsArg {
    /// Mikkelsen's MikkTSpace.
    Mikktspace,
    /// The thesis's equation 23.
    PerTriangle,
}

impl From<TangentsArg> for TangentMethod {
    fn from(arg: TangentsArg) -> Self {
        match arg {
            TangentsArg::Mikktspace => Self::MikkTSpace,
            TangentsArg::PerTriangle => Self::PerTriangle,
        }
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

/// `WIDTHxHEIGHT`, each 1 to 16384.
fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X', '×']).ok_or_else(|| format!("`{s}` is not WIDTHxHEIGHT (e.g. 3840x2160)"))?;
    let side = |v: &str, what: &str| -> Result<u32, String> {
        match v.trim().parse::<u32>() {
            Ok(n) if (1..=16384).contains(&n) => Ok(n),
            _ => Err(format!("the {what} `{v}` in `{s}` is not a whole number from 1 to 16384")),
        }
    };
    Ok((side(w, "width")?, side(h, "height")?))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use clap::CommandFactory;
    use relief_render::BackendChoice;

    use super::*;
    use crate::gpu::BackendArg;

    #[test]
    fn the_command_line_is_well_formed() {
        Cli::command().debug_assert();
    }

    /// Each spelling (aliases included) of an option that mirrors a library enum means what the
    /// library's own parser of that name (used by scripts and scene files) says.
    fn agree<A: ValueEnum + Copy, L: From<A> + PartialEq + std::fmt::Debug>(what: &str, parse: fn(&str) -> Option<L>) {
        for arg in A::value_variants() {
            let value = arg.to_possible_value().unwrap();
            for name in value.get_name_and_aliases() {
                assert_eq!(parse(name), Some(L::from(*arg)), "--{what} {name}");
            }
        }
    }

    #[test]
    fn option_names_agree_with_the_library() {
        agree::<BackendArg, BackendChoice>("backend", BackendChoice::parse);
        agree::<PipelineArg, Pipeline>("pipeline", Pipeline::parse);
        agree::<ViewArg, ViewMode>("view", ViewMode::parse);
        agree::<NormalPathArg, NormalPath>("normal-path", NormalPath::parse);
        agree::<ShadingArg, ShadingModel>("shading", ShadingModel::parse);
        agree::<TangentsArg, TangentMethod>("tangents", TangentMethod::parse);
        // A view mode the library adds must be offered here too.
        assert_eq!(ViewArg::value_variants().len(), ViewMode::ALL.len());
    }

    #[test]
    fn screenshot_sizes_are_read_and_bad_ones_named() {
        assert_eq!(parse_size("3840x2160"), Ok((3840, 2160)));
        assert_eq!(parse_size("640×480"), Ok((640, 480)));
        assert!(parse_size("3840").unwrap_err().contains("WIDTHxHEIGHT"));
        assert!(parse_size("0x10").unwrap_err().contains("width `0`"));
        assert!(parse_size("10x99999").unwrap_err().contains("height `99999`"));
    }
}
