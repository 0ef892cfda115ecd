//! Shared by the integration tests: the asset corpus, an orthographic normal-view renderer, where
//! failing image tests write their images, and the hand-made files of the import tests
//! ([`hand_made`]).

#![allow(dead_code, clippy::unwrap_used)]

pub mod hand_made;

use std::path::{Path, PathBuf};

use glam::Vec3;
use relief_core::scene::Scene;
use relief_core::{Camera, Projection};
use relief_render::{BackendChoice, FrameOptions, GpuContext, OffscreenTarget, RenderTarget, Renderer, ViewMode};

/// Every file below `dir` whose extension is one of `extensions`, in sorted (so stable) order.
pub fn files(dir: &Path, extensions: &[&str], out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let mut entries: Vec<_> = entries.flatten().map(|e| e.path()).collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            files(&path, extensions, out);
        } else if path.extension().and_then(|e| e.to_str()).is_some_and(|e| extensions.contains(&e)) {
            out.push(path);
        }
    }
}

/// The repository's asset corpus (`assets/corpus/`); a missing one fails the test.
pub fn corpus() -> PathBuf {
    relief_core::test_support::corpus_dir()
}

/// The GL context (llvmpipe on a machine without a GPU), or `None` with a notice when there is no
/// GL at all and `RELIEF_REQUIRE_BACKENDS` does not name it.
pub fn gl() -> Option<GpuContext> {
    match GpuContext::new(BackendChoice::Gl) {
        Ok(ctx) => Some(ctx),
        Err(e) => {
            let required = std::env::var("RELIEF_REQUIRE_BACKENDS").unwrap_or_default();
            assert!(!required.to_ascii_lowercase().contains("gl"), "GL is required but unavailable: {e}");
            relief_core::test_support::skipped("relief-assets image tests", &format!("GL backend unavailable: {e}"));
            None
        }
    }
}

/// An orthographic camera looking down −Z at `center`, `height` scene units tall.
pub fn ortho_camera(center: Vec3, height: f32) -> Camera {
    Camera {
        position: center + Vec3::Z * 10.0,
        target: center,
        up: Vec3::Y,
        projection: Projection::Orthographic { height, near: 0.1, far: 30.0 },
    }
}

pub fn render(ctx: &GpuContext, scene: &Scene, view: ViewMode, width: u32, height: u32) -> image::RgbaImage {
    let target = OffscreenTarget::new(ctx, width, height, 1).unwrap();
    let mut renderer = Renderer::new(ctx, target.format(), target.sample_count());
    let mut gpu = renderer.upload(ctx, scene).unwrap();
    let options = FrameOptions { view, clear_color: Vec3::ZERO, ..FrameOptions::default() };
    renderer.render(ctx, &mut gpu, scene, &target, &options).unwrap();
    ctx.wait_idle();
    target.read_rgba8(ctx).unwrap()
}

pub fn artifact_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/test-artifacts");
    let _ = std::fs::create_dir_all(&dir);
    dir
}

/// Contexts for GL and Vulkan, whichever exist here; a missing backend that
/// `RELIEF_REQUIRE_BACKENDS` (comma-separated: `gl,vulkan`) names fails the test.
pub fn contexts() -> Vec<(&'static str, GpuContext)> {
    let required = std::env::var("RELIEF_REQUIRE_BACKENDS").unwrap_or_default().to_ascii_lowercase();
    let mut out = Vec::new();
    for (name, choice) in [("gl", BackendChoice::Gl), ("vulkan", BackendChoice::Vulkan)] {
        match GpuContext::new(choice) {
            Ok(ctx) => out.push((name, ctx)),
            Err(e) => {
                assert!(
                    !required.split(',').any(|r| r.trim() == name),
                    "backend {name} is required by RELIEF_REQUIRE_BACKENDS but unavailable: {e}"
                );
                relief_core::test_support::skipped(
                    &format!("relief-assets {name} image tests"),
                    &format!("backend unavailable: {e}"),
                );
            }
        }
    }
    out
}
