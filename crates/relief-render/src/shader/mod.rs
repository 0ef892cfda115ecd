//! The WGSL library every pass shares, split by concern. WGSL has no imports, so a pass's module
//! is these sources concatenated in dependency order, then the pass's own files, which live beside
//! the Rust that binds them (`forward/`, `deferred/`, `cull/`). Passes depend on the library, never
//! the reverse; the library only keeps the table of every file (`FILES`), so that all of them can
//! be read from the source tree while the engine runs (`relief view --dev`). Only that switch is
//! public: [`set_source_dir`], [`source_dir`] and [`files_in`], what the viewer watches.

use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::sync::RwLock;

/// Every WGSL file of the engine by its path below `crates/relief-render/src`, as built in. Each
/// pass reads its files through [`file()`], so `--dev` can read them from the source tree instead.
pub(crate) const FILES: [(&str, &str); 16] = [
    // The GPU structs and codes: the WGSL twin of `crate::gpu_types`.
    ("shader/types.wgsl", include_str!("types.wgsl")),
    // sRGB decoding and the debug views' colours.
    ("shader/colour.wgsl", include_str!("colour.wgsl")),
    // Tangent frames, normal-map decoding and the G-buffer's normal encoding.
    ("shader/normals.wgsl", include_str!("normals.wgsl")),
    // One light at one point: reflection models, attenuation, the light vector.
    ("shader/lighting.wgsl", include_str!("lighting.wgsl")),
    // The frame's bindings (group 0) and the loop over a pixel's lights.
    ("shader/light_list.wgsl", include_str!("light_list.wgsl")),
    // The debug-view switch.
    ("shader/debug_view.wgsl", include_str!("debug_view.wgsl")),
    ("forward/vertex.wgsl", include_str!("../forward/vertex.wgsl")),
    ("forward/material.wgsl", include_str!("../forward/material.wgsl")),
    ("forward/custom.wgsl", include_str!("../forward/custom.wgsl")),
    ("forward/world_path.wgsl", include_str!("../forward/world_path.wgsl")),
    ("forward/tangent_path.wgsl", include_str!("../forward/tangent_path.wgsl")),
    ("forward/gbuffer.wgsl", include_str!("../forward/gbuffer.wgsl")),
    ("forward/surface_detail.wgsl", include_str!("../forward/surface_detail.wgsl")),
    ("forward/parallax.wgsl", include_str!("../forward/parallax.wgsl")),
    ("deferred/lighting.wgsl", include_str!("../deferred/lighting.wgsl")),
    ("cull/cluster_cull.wgsl", include_str!("../cull/cluster_cull.wgsl")),
];

/// What a pass that lights pixels starts with, in dependency order.
pub(crate) const LIT_PASS_LIBRARY: [&str; 6] = [
    "shader/types.wgsl",
    "shader/colour.wgsl",
    "shader/normals.wgsl",
    "shader/lighting.wgsl",
    "shader/light_list.wgsl",
    "shader/debug_view.wgsl",
];

/// Where [`file()`] reads the WGSL from instead of the built-in copies (`relief view --dev`).
static SOURCE_DIR: RwLock<Option<PathBuf>> = RwLock::new(None);

/// Reads the engine's WGSL from `dir` (the `src` folder of relief-render) from now on, for every
/// renderer made afterwards; `None` goes back to the built-in copies. A file missing there is
/// taken built in.
pub fn set_source_dir(dir: Option<PathBuf>) {
    *SOURCE_DIR.write().unwrap_or_else(|e| e.into_inner()) = dir;
}

/// The folder [`set_source_dir`] chose, if any.
pub fn source_dir() -> Option<PathBuf> {
    SOURCE_DIR.read().unwrap_or_else(|e| e.into_inner()).clone()
}

/// The WGSL file `name` (a path of [`FILES`]): from the source folder when one is set and the
/// file reads there, else built in. An unknown name is a programming error and reads as empty.
pub(crate) fn file(name: &str) -> Cow<'static, str> {
    if let Some(dir) = source_dir()
        && let Ok(text) = std::fs::read_to_string(dir.join(name))
    {
        return Cow::Owned(text);
    }
    let built_in = FILES.iter().find(|(n, _)| *n == name).map(|(_, text)| *text);
    debug_assert!(built_in.is_some(), "no WGSL file {name}");
    Cow::Borrowed(built_in.unwrap_or(""))
}

/// Every WGSL file of the engine below `dir` (the folder given to [`set_source_dir`]), for
/// watching them.
pub fn files_in(dir: &Path) -> Vec<PathBuf> {
    FILES.iter().map(|(name, _)| dir.join(name)).collect()
}

/// [`LIT_PASS_LIBRARY`]'s files, joined.
pub(crate) fn lit_pass_library() -> String {
    LIT_PASS_LIBRARY.iter().map(|name| file(name)).collect::<Vec<_>>().join("\n")
}

/// `library` followed by `own`, one module.
pub(crate) fn compose(library: &[&str], own: &[&str]) -> String {
    library.iter().chain(own).copied().collect::<Vec<_>>().join("\n")
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn every_wgsl_file_of_the_crate_is_in_the_table_and_reads_as_built() {
        let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
        let mut on_disk = Vec::new();
        for dir in ["shader", "forward", "deferred", "cull"] {
            for entry in std::fs::read_dir(src.join(dir)).unwrap() {
                let name = entry.unwrap().file_name().to_string_lossy().into_owned();
                if name.ends_with(".wgsl") {
                    on_disk.push(format!("{dir}/{name}"));
                }
            }
        }
        on_disk.sort();
        let mut listed: Vec<String> = FILES.iter().map(|(n, _)| n.to_string()).collect();
        listed.sort();
        assert_eq!(on_disk, listed, "a new WGSL file must be listed in FILES");
        for (name, text) in FILES {
            assert_eq!(std::fs::read_to_string(src.join(name)).unwrap(), text, "{name}");
        }
    }

    #[test]
    fn a_source_folder_replaces_the_files_it_has() {
        // Other tests compose shaders meanwhile: the replacement only adds a comment.
        let dir = std::env::temp_dir().join(format!("relief-wgsl-dev-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("shader")).unwrap();
        let edited = format!("{}\n// edited in the source tree\n", file("shader/colour.wgsl"));
        std::fs::write(dir.join("shader/colour.wgsl"), &edited).unwrap();
        set_source_dir(Some(dir.clone()));
        let (colour, types) = (file("shader/colour.wgsl"), file("shader/types.wgsl"));
        set_source_dir(None);
        assert_eq!(colour, edited);
        assert_eq!(types, FILES[0].1, "a file the folder lacks is the built-in one");
        assert!(!file("shader/colour.wgsl").contains("edited"), "None goes back to the built-in files");
        assert!(lit_pass_library().contains(FILES[1].1));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
