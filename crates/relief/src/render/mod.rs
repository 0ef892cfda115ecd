//! `relief render`: checks what was asked, picks the scene source (a built-in demo, a model file or
//! a Lua script) and hands it to the one render loop in [`frames`].

mod demo;
mod frames;
mod model;
mod script;

use std::path::{Path, PathBuf};

use anyhow::bail;
use relief_render::FrameOptions;

use crate::cli::{CameraChoice, Demo, RenderArgs};
use frames::{Output, render_frames};

pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    let output = Output {
        gpu: &args.gpu,
        out: &args.out,
        time: args.time,
        fps: args.fps,
        frames: args.frames,
        frame: args.frame,
        options: FrameOptions {
            pipeline: args.pipeline.map(Into::into).unwrap_or_default(),
            culling: args.culling.is_none_or(Into::into),
            normal_path: args.normal_path.into(),
            view: args.view.into(),
            shading_override: args.shading.map(Into::into),
            ..FrameOptions::default()
        },
    };
    check_out(&args.out)?;
    match &args.scene {
        Some(_) if args.demo != Demo::Cubes || args.lights.is_some() => {
            bail!("--demo and --lights choose a built-in scene; they cannot be combined with a SCENE file")
        }
        Some(path) => render_file(args, &output, path),
        None if !args.allow_path.is_empty() => bail!("--allow-path only applies when rendering a SCENE script"),
        None => render_demo(args, &output),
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

fn render_demo(args: &RenderArgs, output: &Output<'_>) -> anyhow::Result<()> {
    match args.demo {
        Demo::Lights => {
            let lights = args.lights.unwrap_or(256);
            let pipeline = output.options.pipeline;
            render_frames(output, &mut demo::LightsRoom { lights, reach: args.reach, pipeline })
        }
        Demo::Cubes if args.lights.is_some() => bail!("--lights applies to --demo lights only"),
        Demo::Cubes => render_frames(output, &mut demo::Cubes::new(args.time, args.tangents.into())),
    }
}

/// A SCENE: a model file by its extension, otherwise a Lua script.
fn render_file(args: &RenderArgs, output: &Output<'_>, path: &Path) -> anyhow::Result<()> {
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
        return render_frames(output, &mut model::Model::load(path, staging)?);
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
    let mut scene = script::ScriptScene::load(path, allow, output.fps)?;
    let given = script::Given { pipeline: args.pipeline.is_some(), culling: args.culling.is_some() };
    let output = Output { options: scene.settings(output.options, given)?, ..*output };
    render_frames(&output, &mut scene)
}
