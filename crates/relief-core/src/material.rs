//! Materials as the thesis's shader has them (opacity, shininess, diffuse, ambient, specular, emissive,
//! a diffuse and a normal texture), with the corrections and additions of DESIGN.md.

use glam::Vec3;

use crate::texture::TextureId;

/// How the material's normal texture is interpreted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NormalMapMode {
    /// Ignore any normal texture: the interpolated vertex normal is used.
    #[default]
    None,
    /// Tangent-space map (thesis 6.3): +Z out of the surface, +Y up the image.
    TangentSpace,
    /// Object-space map (thesis 6.2): the texel is the normal in the mesh's local space.
    ObjectSpace,
}

/// The reflection model evaluated per light.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ShadingModel {
    /// Thesis equation 19.
    #[default]
    BlinnPhong,
    /// Thesis equation 18.
    Phong,
}

impl ShadingModel {
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "blinn-phong" => Some(Self::BlinnPhong),
            "phong" => Some(Self::Phong),
            _ => None,
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AlphaMode {
    /// Alpha is ignored; the surface is drawn with the opaque objects.
    #[default]
    Opaque,
    /// Fragments whose alpha is below `Material::alpha_cutoff` are discarded (the thesis's 0.1 test).
    Mask,
    /// Blended by `opacity × texture alpha`, drawn after all opaque objects, back to front.
    Blend,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Linear RGB; multiplies the diffuse texture (a missing texture is white).
    pub diffuse: Vec3,
    /// Multiplies each light's ambient term.
    pub ambient: Vec3,
    pub specular: Vec3,
    pub emissive: Vec3,
    /// The Blinn-Phong/Phong exponent.
    pub shininess: f32,
    pub opacity: f32,
    pub alpha_mode: AlphaMode,
    pub alpha_cutoff: f32,
    /// sRGB colour texture.
    pub diffuse_texture: Option<TextureId>,
    /// Linear normal texture, read according to `normal_mode`.
    pub normal_texture: Option<TextureId>,
    pub normal_mode: NormalMapMode,
    /// Scales the tangent-space x and y of the decoded normal (glTF's `normalTexture.scale`).
    pub normal_scale: f32,
    /// The normal map follows the DirectX convention (+Y down the image): green is flipped on read.
    pub normal_green_down: bool,
    pub shading: ShadingModel,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            diffuse: Vec3::ONE,
            ambient: Vec3::ONE,
            specular: Vec3::splat(0.5),
            emissive: Vec3::ZERO,
            shininess: 32.0,
            opacity: 1.0,
            alpha_mode: AlphaMode::Opaque,
            alpha_cutoff: 0.1,
            diffuse_texture: None,
            normal_texture: None,
            normal_mode: NormalMapMode::None,
            normal_scale: 1.0,
            normal_green_down: false,
            shading: ShadingModel::BlinnPhong,
        }
    }
}

impl Material {
    /// True when the material is blended and must be drawn after opaque geometry, sorted.
    pub fn is_blended(&self) -> bool {
        self.alpha_mode == AlphaMode::Blend
    }
}
