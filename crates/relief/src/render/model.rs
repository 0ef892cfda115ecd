//! A model file as a frame source: imported once through the asset manager, then the same scene
//! each frame.

use std::borrow::Cow;
use std::path::Path;
use std::time::Duration;

use anyhow::{Context, bail};
use relief_core::Camera;
use relief_core::scene::Scene;

use super::frames::{Frame, SceneSource};

/// How `--camera` and `--light-rig` change the imported scene.
#[derive(Clone, Copy, Debug)]
pub struct Staging {
    /// `--camera framed`: ignore the file's own camera.
    pub framed_camera: bool,
    /// `--light-rig`: add the default lights to the file's own.
    pub light_rig: bool,
}

#[derive(Debug)]
pub struct Model {
    /// As given, for the report.
    path: String,
    scene: Scene,
    /// The file's cameras by node name, and the framing camera, for a viewer to choose from.
    cameras: Vec<(String, Camera)>,
    camera: Option<usize>,
}

impl Model {
    /// Imports `path`, with a default light rig and framing camera when the file has none, and
    /// prints the importer's warnings.
    pub fn load(path: &Path, staging: Staging) -> anyhow::Result<Self> {
        // Through the asset manager, so a slow load shows a progress bar on stderr.
        let manager = relief_assets::AssetManager::new().context("starting the asset loader threads")?;
        let handle = manager.load_model(path);
        let bar = crate::progress::LoadBar::start(&manager);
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
        // Mistakes the importer cannot see, since the file says nothing about them.
        for warning in relief_assets::texture_tools::normal_map_warnings(&imported.materials, &imported.textures) {
            eprintln!("relief: warning: {prefix}: {warning}");
        }
        let mut cameras = imported.cameras();
        let framing = imported.framing_camera();
        cameras.push(("framing the model".into(), framing));
        let has_lights = imported.nodes.iter().any(|n| n.light.is_some());
        // With the manager gone this is the import's only handle: its textures move into the
        // scene rather than being copied beside it.
        drop((bar, handle, manager));
        let mut scene = match std::sync::Arc::try_unwrap(imported) {
            Ok(owned) => owned.into_scene(),
            Err(shared) => shared.to_scene(),
        };
        if staging.framed_camera {
            scene.camera = framing;
        }
        // A file without lights already got the rig in `to_scene`.
        if staging.light_rig && has_lights {
            scene.lights.extend(relief_assets::default_light_rig());
        }
        let camera = if staging.framed_camera || cameras.len() == 1 { cameras.len() - 1 } else { 0 };
        Ok(Self { path: prefix, scene, cameras, camera: Some(camera) })
    }

    /// The names of the cameras [`use_camera`](Self::use_camera) chooses from.
    pub fn camera_names(&self) -> Vec<String> {
        self.cameras.iter().map(|(n, _)| n.clone()).collect()
    }

    /// Which of [`camera_names`](Self::camera_names) the frames look through.
    pub fn camera(&self) -> Option<usize> {
        self.camera
    }

    /// Looks through camera `i` of [`camera_names`](Self::camera_names) from the next frame on.
    pub fn use_camera(&mut self, i: usize) {
        if let Some((_, c)) = self.cameras.get(i) {
            self.scene.camera = *c;
            self.camera = Some(i);
        }
    }
}

impl SceneSource for Model {
    fn frame(&mut self, _index: u32, _t: f32) -> anyhow::Result<Frame<'_>> {
        let scene = &self.scene;
        let note = format!("{}: {} objects, {} lights", self.path, scene.objects.len(), scene.lights.len());
        Ok(Frame { scene: Cow::Borrowed(scene), note })
    }
}
