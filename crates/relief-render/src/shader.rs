//! WGSL sources, embedded in the binary and composed by concatenation (WGSL has no imports): the
//! shared conventions and lighting modules come first, then each pass's own file.

pub const CONVENTIONS: &str = include_str!("shaders/conventions.wgsl");
pub const LIGHTING: &str = include_str!("shaders/lighting.wgsl");
pub const FORWARD: &str = include_str!("shaders/forward.wgsl");

/// Every composed module the renderer compiles, by name, so tests can validate each with naga.
pub fn modules() -> Vec<(&'static str, String)> {
    vec![("forward", forward_source())]
}

pub fn forward_source() -> String {
    [CONVENTIONS, LIGHTING, FORWARD].join("\n")
}
