//! Materials as the thesis's shader has them (opacity, shininess, diffuse, ambient, specular, emissive,
//! a diffuse and a normal texture), with the corrections and additions of DESIGN.md.

use glam::{Vec2, Vec3};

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

/// What a material's height texture does to its surface: one setting per material, the
/// height-based methods of the thesis's Table 2 and the parallax family. Whatever the method, a
/// normal texture still applies as [`NormalMapMode`] says (under parallax, read at the marched UV).
///
/// Heights are the texture's red channel, linear, white high. Bump mapping uses only their slopes;
/// the parallax methods put white on the mesh's surface and black `height_scale` below it (the
/// relief a mesh displaced by `(h − 1) · height_scale` along its normal would show).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SurfaceDetail {
    /// The height texture is ignored.
    #[default]
    None,
    /// The shading normal is tilted by the height field's slope (Mikkelsen's surface gradient).
    Bump,
    /// One parallax step from the height under the pixel, with offset limiting (Welsh 2004).
    ParallaxOffset,
    /// A linear march through the height field, interpolated between the last two layers.
    ParallaxOcclusion,
    /// The same march refined by bisection (relief mapping, Policarpo et al. 2005).
    Relief,
    /// Real geometry: the mesh refined `displacement_levels` times (or, with
    /// `displacement_edge_pixels`, as far as the camera needs) and its vertices moved by
    /// `(h − 1) · height_scale` along their normals ([`crate::displacement`]), when first drawn;
    /// every pass draws the moved mesh, and no per-pixel work is done.
    Displacement,
}

impl SurfaceDetail {
    /// Every method with the name the CLI, scripts and glTF extras use.
    pub const ALL: [(&'static str, SurfaceDetail); 6] = [
        ("none", Self::None),
        ("bump", Self::Bump),
        ("parallax-offset", Self::ParallaxOffset),
        ("parallax-occlusion", Self::ParallaxOcclusion),
        ("relief", Self::Relief),
        ("displacement", Self::Displacement),
    ];

    /// The method named `s` in [`ALL`](Self::ALL); `None` for any other name.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.iter().find(|(name, _)| *name == s).map(|&(_, d)| d)
    }

    /// The method's name in [`ALL`](Self::ALL).
    pub fn name(self) -> &'static str {
        Self::ALL.iter().find(|(_, d)| *d == self).map_or("none", |&(name, _)| name)
    }

    /// True for the methods that march the height field and move the UV.
    pub fn is_parallax(self) -> bool {
        matches!(self, Self::ParallaxOffset | Self::ParallaxOcclusion | Self::Relief)
    }

    /// The method the fragment stage runs: displacement moves the mesh instead, so none.
    pub fn per_pixel(self) -> Self {
        if self == Self::Displacement { Self::None } else { self }
    }
}

/// The reflection model evaluated per light.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ShadingModel {
    /// Thesis equation 19.
    #[default]
    BlinnPhong,
    /// Thesis equation 18.
    Phong,
    /// Cook-Torrance with the GGX distribution, height-correlated Smith visibility and Schlick's
    /// Fresnel, as the glTF specification's appendix B describes, from `metallic` and `roughness`.
    Pbr,
}

impl ShadingModel {
    /// The model named `"blinn-phong"`, `"phong"` or `"pbr"` (the names the CLI and scripts use);
    /// `None` for anything else.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "blinn-phong" => Some(Self::BlinnPhong),
            "phong" => Some(Self::Phong),
            "pbr" => Some(Self::Pbr),
            _ => None,
        }
    }
}

/// How a material's alpha (`opacity` × diffuse texture alpha × vertex colour alpha) is used
/// (glTF's `alphaMode`).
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

/// Which UV set a texture reads and how those UVs are transformed first (glTF's `texCoord` and
/// `KHR_texture_transform`): `uv' = translate(offset) · rotate(rotation) · scale(scale) · uv`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    /// 0 reads the mesh's `uvs`; 1 the second set (`Mesh::optional.uv1`).
    pub set: u32,
    /// Added last, in UV units (1 = one texture width or height).
    pub offset: Vec2,
    /// Radians; the specification's matrix `[cos −sin; sin cos]` applied to (u, v).
    pub rotation: f32,
    /// Multiplies (u, v) first; 2 repeats the texture twice across the surface.
    pub scale: Vec2,
}

impl Default for UvTransform {
    fn default() -> Self {
        Self { set: 0, offset: Vec2::ZERO, rotation: 0.0, scale: Vec2::ONE }
    }
}

impl UvTransform {
    /// True when [`apply`](Self::apply) leaves every UV unchanged (whichever set is chosen), so the
    /// transform can be skipped.
    pub fn is_identity(&self) -> bool {
        *self == Self { set: self.set, ..Self::default() }
    }

    /// Applies the transform (not the set choice) to one UV: the matrix product of the
    /// KHR_texture_transform specification, `translation · rotation · scale`.
    pub fn apply(&self, uv: Vec2) -> Vec2 {
        let scaled = uv * self.scale;
        let (sin, cos) = self.rotation.sin_cos();
        Vec2::new(cos * scaled.x - sin * scaled.y, sin * scaled.x + cos * scaled.y) + self.offset
    }
}

/// A surface's parameters and textures. Colours are linear RGB; texture fields index
/// [`Scene::textures`](crate::scene::Scene::textures) (or a world's textures), and a missing
/// texture reads as white (normal maps: flat). The default is a white Blinn-Phong surface with a
/// mid-grey highlight, opaque and single-sided.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Linear RGB; multiplies the diffuse texture (a missing texture is white).
    pub diffuse: Vec3,
    /// Multiplies each light's ambient term.
    pub ambient: Vec3,
    /// Linear RGB reflectance of the highlight (Blinn-Phong and Phong only).
    pub specular: Vec3,
    /// Linear RGB light the surface emits itself, added unlit; multiplied by `emissive_texture`.
    pub emissive: Vec3,
    /// The Blinn-Phong/Phong exponent.
    pub shininess: f32,
    /// 0..1; multiplies the diffuse texture's alpha. Only `Mask` and `Blend` read the result.
    pub opacity: f32,
    /// Whether the alpha is ignored, tested against `alpha_cutoff`, or blended.
    pub alpha_mode: AlphaMode,
    /// Fragments with alpha below this are discarded in `Mask` and `Blend` modes (the thesis's 0.1,
    /// the default; glTF's `alphaCutoff` for its MASK materials, and 0 for its BLEND ones, which
    /// glTF never cuts).
    pub alpha_cutoff: f32,
    /// sRGB colour texture.
    pub diffuse_texture: Option<TextureId>,
    /// Linear normal texture, read according to `normal_mode`.
    pub normal_texture: Option<TextureId>,
    /// How `normal_texture` is read; `None` ignores it.
    pub normal_mode: NormalMapMode,
    /// Scales the tangent-space x and y of the decoded normal (glTF's `normalTexture.scale`).
    pub normal_scale: f32,
    /// The normal map follows the DirectX convention (+Y down the image): green is flipped on read.
    pub normal_green_down: bool,
    /// The tangent-space normal map stores x and y only (red and green, as BC5 does): z is rebuilt
    /// as `sqrt(saturate(1 − x² − y²))` after x and y are decoded to −1..1; blue is ignored.
    pub normal_two_channel: bool,
    /// Linear greyscale height texture (red channel, white high), used as `surface_detail` says.
    pub height_texture: Option<TextureId>,
    /// What `height_texture` does: bump, parallax, or nothing.
    pub surface_detail: SurfaceDetail,
    /// The height of a white texel above a black one, in the mesh's local units (so it scales
    /// with the object): bump slopes and parallax depth both follow from it.
    pub height_scale: f32,
    /// Parallax self-shadowing: each light's contribution is attenuated where the height field
    /// blocks the way from the marched point to the light (a march toward the light at the view
    /// march's level of detail, with a narrow penumbra). Only the parallax methods have a point
    /// to march from; bump and displacement ignore it. In deferred frames such a material is drawn
    /// by the forward pass after the lighting pass (the lighting pass has no height texture).
    pub parallax_shadows: bool,
    /// Parallax depth offset: the fragment's depth is that of the point the parallax march found
    /// (`frag_depth`), so the relief meets other geometry where its heights say. Costs early depth
    /// testing for the objects that use it; only the parallax methods have a point to write.
    pub parallax_depth_offset: bool,
    /// How many times [`SurfaceDetail::Displacement`] splits every triangle into four before
    /// moving its vertices (0 moves the mesh's own vertices only). The moved mesh is capped at
    /// [`crate::displacement::MAX_TRIANGLES`].
    pub displacement_levels: u32,
    /// Above 0, [`SurfaceDetail::Displacement`] refines by screen-space edge length instead of
    /// everywhere alike: up to `displacement_levels` times, only where the mesh's edges look
    /// longer than this many pixels from the frame's camera, so near parts get the detail and far
    /// and grazing parts keep their triangles
    /// ([`crate::displacement::subdivide_to_screen`]). The renderer refines again when the camera
    /// has moved by a tenth of its distance to the object. 0 (the default): uniform refinement;
    /// anything else must be a positive number of pixels, or the frame is an error.
    pub displacement_edge_pixels: f32,
    /// The reflection model, unless the frame overrides it.
    pub shading: ShadingModel,
    /// WGSL defining `fn custom_shade(color: vec4<f32>, c: CustomInput) -> vec4<f32>`, applied to the
    /// lit colour in the forward pass; `c.user[i]` are the object's forward-masked properties (see
    /// `relief_core::scene::Object::user_uniforms`). `None`: the built-in shading as is.
    pub custom_shader: Option<std::sync::Arc<str>>,
    /// Metallic-roughness parameters (glTF), kept for the PBR shading model; the Blinn-Phong and
    /// Phong models read `specular` and `shininess` instead.
    pub metallic: f32,
    /// Perceptual roughness, 0..1.
    pub roughness: f32,
    /// Linear texture: green = roughness, blue = metallic (glTF packing), multiplying the factors.
    pub metallic_roughness_texture: Option<TextureId>,
    /// Linear texture whose red channel is ambient occlusion.
    pub occlusion_texture: Option<TextureId>,
    /// 0 = no occlusion applied, 1 = full (glTF's `occlusionTexture.strength`).
    pub occlusion_strength: f32,
    /// sRGB texture multiplying `emissive`.
    pub emissive_texture: Option<TextureId>,
    /// Both faces are lit and drawn (with the normal flipped on the back face).
    pub double_sided: bool,
    /// UV set and transform of `diffuse_texture`.
    pub diffuse_uv: UvTransform,
    /// UV set and transform of `normal_texture`.
    pub normal_uv: UvTransform,
    /// UV set and transform of `height_texture`. Parallax moves the first UV set, so a height
    /// texture on the second set gives bump mapping only.
    pub height_uv: UvTransform,
    /// UV set and transform of `emissive_texture`.
    pub emissive_uv: UvTransform,
    /// UV set and transform of `occlusion_texture`.
    pub occlusion_uv: UvTransform,
    /// UV set and transform of `metallic_roughness_texture`.
    pub metallic_roughness_uv: UvTransform,
    /// Drawn in its base colour (`diffuse` × diffuse texture × vertex colour, with its alpha) and
    /// nothing else: no light, ambient or emission, whatever the shading model or `--shading`
    /// (glTF's `KHR_materials_unlit`, MTL's `illum 0`).
    pub unlit: bool,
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
            normal_two_channel: false,
            height_texture: None,
            surface_detail: SurfaceDetail::None,
            height_scale: 0.05,
            parallax_shadows: false,
            parallax_depth_offset: false,
            displacement_levels: 4,
            displacement_edge_pixels: 0.0,
            shading: ShadingModel::BlinnPhong,
            custom_shader: None,
            metallic: 0.0,
            roughness: 0.5,
            metallic_roughness_texture: None,
            occlusion_texture: None,
            occlusion_strength: 1.0,
            emissive_texture: None,
            double_sided: false,
            diffuse_uv: UvTransform::default(),
            normal_uv: UvTransform::default(),
            height_uv: UvTransform::default(),
            emissive_uv: UvTransform::default(),
            occlusion_uv: UvTransform::default(),
            metallic_roughness_uv: UvTransform::default(),
            unlit: false,
        }
    }
}

impl Material {
    /// True when the material is blended and must be drawn after opaque geometry, sorted.
    pub fn is_blended(&self) -> bool {
        self.alpha_mode == AlphaMode::Blend
    }

    /// The height method that applies: [`SurfaceDetail::None`] without a height texture or with a
    /// zero or non-finite scale, and bump in place of parallax when the height texture reads the
    /// second UV set (parallax moves the first).
    pub fn effective_surface_detail(&self) -> SurfaceDetail {
        if self.height_texture.is_none() || !self.height_scale.is_finite() || self.height_scale == 0.0 {
            return SurfaceDetail::None;
        }
        if self.surface_detail.is_parallax() && self.height_uv.set != 0 {
            return SurfaceDetail::Bump;
        }
        self.surface_detail
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn surface_detail_names_round_trip_and_unknown_names_are_refused() {
        for (name, d) in SurfaceDetail::ALL {
            assert_eq!(SurfaceDetail::parse(name), Some(d));
            assert_eq!(d.name(), name);
        }
        assert_eq!(SurfaceDetail::parse("Relief"), None);
        assert_eq!(SurfaceDetail::parse("pom"), None);
        assert!(SurfaceDetail::Relief.is_parallax() && !SurfaceDetail::Bump.is_parallax());
    }

    #[test]
    fn height_detail_needs_a_texture_a_scale_and_the_first_uv_set_for_parallax() {
        let m = Material { surface_detail: SurfaceDetail::Relief, ..Material::default() };
        assert_eq!(m.effective_surface_detail(), SurfaceDetail::None, "no texture");
        let m = Material { height_texture: Some(0), ..m };
        assert_eq!(m.effective_surface_detail(), SurfaceDetail::Relief);
        let flat = Material { height_scale: 0.0, ..m.clone() };
        assert_eq!(flat.effective_surface_detail(), SurfaceDetail::None);
        let nan = Material { height_scale: f32::NAN, ..m.clone() };
        assert_eq!(nan.effective_surface_detail(), SurfaceDetail::None);
        let mut second = m;
        second.height_uv.set = 1;
        assert_eq!(second.effective_surface_detail(), SurfaceDetail::Bump);
    }
}
