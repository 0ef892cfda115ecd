//! One GPU code per enum, shared by the frame and the material: the numbers the WGSL constants
//! (`VIEW_*`, `MODEL_*`, `ALPHA_*`, `NORMAL_*`, `DETAIL_*`, `LIGHT_*` in `shader/types.wgsl`) must equal, which
//! the naga test checks.

use relief_core::{AlphaMode, LightKind, NormalMapMode, ShadingModel, SurfaceDetail};

/// What the fragment shader writes (the `--view` option).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ViewMode {
    /// Full lighting.
    #[default]
    Shaded,
    /// World-space normal after normal mapping, stored as n·0.5+0.5.
    Normals,
    /// World-space tangent, stored as t·0.5+0.5.
    Tangents,
    /// fract(uv) in red/green; blue marks mirrored (w < 0) tangent frames.
    Uv,
    /// Diffuse texture × diffuse colour.
    Albedo,
    /// Sum of the diffuse terms.
    Diffuse,
    /// Sum of the specular terms.
    Specular,
    /// Heat map of how many lights reach each pixel's cluster (all of them without culling).
    LightCount,
}

impl ViewMode {
    /// Every mode with its command-line and script name, in [`code`](Self::code) order.
    pub const ALL: [(&'static str, ViewMode); 8] = [
        ("shaded", ViewMode::Shaded),
        ("normals", ViewMode::Normals),
        ("tangents", ViewMode::Tangents),
        ("uv", ViewMode::Uv),
        ("albedo", ViewMode::Albedo),
        ("diffuse", ViewMode::Diffuse),
        ("specular", ViewMode::Specular),
        ("light-count", ViewMode::LightCount),
    ];

    /// The mode named `s` in [`ALL`](Self::ALL) (exact, lower case), `None` for any other name.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.iter().find(|(name, _)| *name == s).map(|&(_, v)| v)
    }

    /// The `VIEW_*` constant the shaders compare `Frame::view_mode` with.
    pub fn code(self) -> u32 {
        self as u32
    }
}

/// The `MODEL_*` code of a reflection model, shared by `Frame::shading_override` and
/// `Material::shading_model`.
pub fn shading_model_code(model: ShadingModel) -> u32 {
    match model {
        ShadingModel::BlinnPhong => 0,
        ShadingModel::Phong => 1,
        ShadingModel::Pbr => 2,
    }
}

/// `MODEL_UNLIT`: what the G-buffer stores for unlit materials (no model lights them). Only the
/// WGSL uses it; the naga test holds the two to one value.
#[cfg(any(test, feature = "testing"))]
pub const MODEL_UNLIT: u32 = 3;
/// `MODEL_FROM_MATERIAL`: `Frame::shading_override` when each material keeps its own model.
pub const MODEL_FROM_MATERIAL: u32 = 255;

/// The `ALPHA_*` code of an alpha mode.
pub fn alpha_mode_code(mode: AlphaMode) -> u32 {
    match mode {
        AlphaMode::Opaque => 0,
        AlphaMode::Mask => 1,
        AlphaMode::Blend => 2,
    }
}

/// The `NORMAL_*` code of a normal-map mode (a mode without a texture is drawn as `NORMAL_NONE`).
pub fn normal_mode_code(mode: NormalMapMode) -> u32 {
    match mode {
        NormalMapMode::None => 0,
        NormalMapMode::TangentSpace => 1,
        NormalMapMode::ObjectSpace => 2,
    }
}

/// The `DETAIL_*` code of a height method (the `SURFACE_DETAIL` variant constant holds one).
pub fn surface_detail_code(detail: SurfaceDetail) -> u32 {
    match detail {
        SurfaceDetail::None => 0,
        SurfaceDetail::Bump => 1,
        SurfaceDetail::ParallaxOffset => 2,
        SurfaceDetail::ParallaxOcclusion => 3,
        SurfaceDetail::Relief => 4,
        // The mesh is moved before it is drawn; the fragment stage does nothing for it.
        SurfaceDetail::Displacement => 0,
    }
}

/// The `LIGHT_*` code of a light kind.
pub fn light_kind_code(kind: &LightKind) -> u32 {
    match kind {
        LightKind::Point { .. } => 0,
        LightKind::Directional { .. } => 1,
        LightKind::Spot { .. } => 2,
    }
}
