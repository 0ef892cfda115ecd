//! `relief render`: checks what was asked, picks the scene source (a built-in demo, a model file or
//! a Lua script) and hands it to the one render loop in [`frames`]. `relief view` opens its scenes
//! through [`open_source`] too.

pub mod demo;
pub mod frames;
pub mod model;
pub mod script;

use std::path::{Path, PathBuf};

use anyhow::bail;
use relief_render::FrameOptions;

use crate::cli::{CameraChoice, Demo, LookArgs, RenderArgs, SourceArgs};
use frames::{Frame, Output, SceneSource, render_frames};

pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    check_out(&args.out)?;
    let output = Output {
        gpu: &args.gpu,
        out: &args.out,
        time: args.time,
        fps: args.fps,
        frames: args.frames,
        frame: args.frame,
        options: args.look.frame_options(),
    };
    let mut source = open_source(&args.source, args.time, output.fps)?;
    let output = Output { options: source.settings(output.options, &args.look)?, ..output };
    if let Source::Lights(room) = &mut source {
        room.pipeline = output.options.pipeline;
    }
    render_frames(&output, &mut source)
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

/// The scene source a command line asks for.
#[derive(Debug)]
pub enum Source {
    Cubes(demo::Cubes),
    Lights(demo::LightsRoom),
    Model(model::Model),
    Script(script::ScriptScene),
}

impl Source {
    /// The frame options after a script's own choices (`relief.root.pipeline`, `culling`), which
    /// flags given on the command line override.
    pub fn settings(&self, options: FrameOptions, look: &LookArgs) -> anyhow::Result<FrameOptions> {
        match self {
            Self::Script(scene) => {
                let given = script::Given { pipeline: look.pipeline.is_some(), culling: look.culling.is_some() };
                scene.settings(options, given)
            }
            _ => Ok(options),
        }
    }
}

impl Source {
    /// The scene's own cameras by name, for a viewer to look through: a model's (and one framing
    /// it), a script's camera entities; none for the demos.
    pub fn camera_names(&self) -> Vec<String> {
        match self {
            Self::Model(m) => m.camera_names(),
            Self::Script(s) => script_cameras(s.world()).into_iter().map(|(_, name)| name).collect(),
            Self::Cubes(_) | Self::Lights(_) => Vec::new(),
        }
    }

    /// Which of [`camera_names`](Self::camera_names) the frames look through.
    pub fn camera(&self) -> Option<usize> {
        match self {
            Self::Model(m) => m.camera(),
            Self::Script(s) => {
                let active = s.world().active_camera()?;
                script_cameras(s.world()).iter().position(|(id, _)| *id == active)
            }
            Self::Cubes(_) | Self::Lights(_) => None,
        }
    }

    /// Looks through camera `i` of [`camera_names`](Self::camera_names) from the next frame on (a
    /// script's camera becomes the active one, which the script may change again).
    pub fn use_camera(&mut self, i: usize) -> anyhow::Result<()> {
        match self {
            Self::Model(m) => m.use_camera(i),
            Self::Script(s) => {
                if let Some((id, _)) = script_cameras(s.world()).get(i) {
                    s.world().set_active_camera(*id)?;
                }
            }
            Self::Cubes(_) | Self::Lights(_) => {}
        }
        Ok(())
    }
}

/// A world's camera entities in hierarchy order, with names made unique by their id.
fn script_cameras(world: &relief_core::world::World) -> Vec<(relief_core::world::EntityId, String)> {
    world
        .depth_first()
        .into_iter()
        .filter(|&id| world.kind(id).is_ok_and(|k| k == relief_core::world::EntityKind::Camera))
        .map(|id| (id, format!("{} (#{})", world.name(id).unwrap_or_default(), id.0)))
        .collect()
}

impl SceneSource for Source {
    fn advance(&mut self, index: u32, t: f32) -> anyhow::Result<()> {
        match self {
            Self::Cubes(s) => s.advance(index, t),
            Self::Lights(s) => s.advance(index, t),
            Self::Model(s) => s.advance(index, t),
            Self::Script(s) => s.advance(index, t),
        }
    }

    fn frame(&mut self, index: u32, t: f32) -> anyhow::Result<Frame<'_>> {
        match self {
            Self::Cubes(s) => s.frame(index, t),
            Self::Lights(s) => s.frame(index, t),
            Self::Model(s) => s.frame(index, t),
            Self::Script(s) => s.frame(index, t),
        }
    }
}

/// Checks the scene options and opens the source: a built-in demo at `time` seconds, a model file,
/// or a Lua script run at `fps` updates a second (its main chunk runs here, before any GPU opens).
pub fn open_source(args: &SourceArgs, time: f32, fps: f32) -> anyhow::Result<Source> {
    match &args.scene {
        Some(_) if args.demo != Demo::Cubes || args.lights.is_some() => {
            bail!("--demo and --lights choose a built-in scene; they cannot be combined with a SCENE file")
        }
        Some(path) => open_file(args, path, fps),
        None if !args.allow_path.is_empty() => bail!("--allow-path only applies when rendering a SCENE script"),
        None => match args.demo {
            Demo::Lights => {
                let lights = args.lights.unwrap_or(256);
                // Named in the report only; `run` sets the one the frames use.
                let pipeline = relief_render::Pipeline::default();
                Ok(Source::Lights(demo::LightsRoom { lights, reach: args.reach, pipeline }))
            }
            Demo::Cubes if args.lights.is_some() => bail!("--lights applies to --demo lights only"),
            Demo::Cubes => Ok(Source::Cubes(demo::Cubes::new(time, args.tangents.into()))),
        },
    }
}

/// A SCENE: a model file by its extension, otherwise a Lua script.
fn open_file(args: &SourceArgs, path: &Path, fps: f32) -> anyhow::Result<Source> {
    let allow: &[PathBuf] = &args.allow_path;
    let extension = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    // Assimp formats go to the importer even when the feature is off: it answers with how to enable it.
    let is_model = relief_assets::MODEL_EXTENSIONS.contains(&extension.as_str())
        || relief_assets::ASSIMP_EXTENSIONS.contains(&extension.as_str());
    if is_model {
        if !allow.is_empty() {
            bail!("--allow-path applies to Lua scripts only");
        }
        let staging = model::Staging { framed_camera: args.camera == CameraChoice::Framed, light_rig: args.light_rig };
        return Ok(Source::Model(model::Model::load(path, staging)?));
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
    Ok(Source::Script(script::ScriptScene::load(path, allow, fps)?))
}
