//! Shared by the GPU integration tests: one context per backend that is present.
//!
//! A backend that is missing is skipped with a loud notice, unless `RELIEF_REQUIRE_BACKENDS`
//! (comma-separated: `gl,vulkan`) names it, in which case the test fails. CI sets it, so on CI every
//! image test runs on both GL (llvmpipe) and Vulkan (lavapipe).

#![allow(dead_code)]

use relief_render::{BackendChoice, GpuContext};

pub fn required_backends() -> Vec<String> {
    std::env::var("RELIEF_REQUIRE_BACKENDS")
        .unwrap_or_default()
        .split(',')
        .map(|s| s.trim().to_ascii_lowercase())
        .filter(|s| !s.is_empty())
        .collect()
}

/// Contexts for GL and Vulkan, whichever exist here.
pub fn contexts() -> Vec<(BackendChoice, GpuContext)> {
    let required = required_backends();
    let mut out = Vec::new();
    for (name, choice) in [("gl", BackendChoice::Gl), ("vulkan", BackendChoice::Vulkan)] {
        match GpuContext::new(choice) {
            Ok(ctx) => out.push((choice, ctx)),
            Err(e) => {
                assert!(
                    !required.contains(&name.to_string()),
                    "backend {name} is required by RELIEF_REQUIRE_BACKENDS but unavailable: {e}"
                );
                relief_core::test_support::skipped(
                    &format!("{name} image tests"),
                    &format!("backend unavailable: {e}"),
                );
            }
        }
    }
    assert!(!out.is_empty(), "no GPU backend at all: install Mesa (libegl1, libgl1-mesa-dri) or mesa-vulkan-drivers");
    out
}

/// Where failing image tests write their actual and difference images.
pub fn artifact_dir() -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/test-artifacts");
    let _ = std::fs::create_dir_all(&dir);
    dir
}
pub mod oracle;
