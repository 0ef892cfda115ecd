//! The WGSL library every pass shares, split by concern. WGSL has no imports, so a pass's module
//! is these sources concatenated in dependency order, then the pass's own files, which live beside
//! the Rust that binds them (`forward/`, `deferred/`, `cull/`). This module knows nothing of the
//! passes, so composition has no cycle: passes depend on the library, never the reverse.

/// The GPU structs and codes: the WGSL twin of [`crate::gpu_types`].
pub const TYPES: &str = include_str!("types.wgsl");
/// sRGB decoding and the debug views' colours.
pub const COLOUR: &str = include_str!("colour.wgsl");
/// Tangent frames, normal-map decoding and the G-buffer's normal encoding.
pub const NORMALS: &str = include_str!("normals.wgsl");
/// One light at one point: reflection models, attenuation, the light vector.
pub const LIGHTING: &str = include_str!("lighting.wgsl");
/// The frame's bindings (group 0) and the loop over a pixel's lights; the pass supplies
/// `detail_shadow`, the one function the loop calls that the library does not define.
pub const LIGHT_LIST: &str = include_str!("light_list.wgsl");
/// The debug-view switch.
pub const DEBUG_VIEW: &str = include_str!("debug_view.wgsl");

/// What a pass that lights pixels starts with, in dependency order.
pub const LIT_PASS_LIBRARY: [&str; 6] = [TYPES, COLOUR, NORMALS, LIGHTING, LIGHT_LIST, DEBUG_VIEW];

/// `library` followed by `own`, one module.
pub fn compose(library: &[&str], own: &[&str]) -> String {
    library.iter().chain(own).copied().collect::<Vec<_>>().join("\n")
}
