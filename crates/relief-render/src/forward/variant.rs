//! What a lit pass's shader is specialised for. Each pipeline is compiled with its material's
//! feature set and the frame's view and culling as WGSL constants, so the per-pixel work is only
//! what that material and frame use: a material without an emissive texture samples none, a
//! Blinn-Phong material lit as Blinn-Phong converts nothing, the shaded view carries no debug-view
//! switch. The driver folds the branches on these constants when it compiles the module, so one
//! WGSL source still covers every combination; the variants are compiled on first use and kept.

use relief_core::{AlphaMode, Light, Material, NormalMapMode, ShadingModel, SurfaceDetail};

use crate::ViewMode;
use crate::gpu_types::{light_kind_code, normal_mode_code, shading_model_code, surface_detail_code};

/// The names of the constants a variant writes (not codes themselves, though `NORMAL_MODE` holds
/// one), for the naga test that checks every WGSL constant has its Rust side.
#[cfg(any(test, feature = "testing"))]
pub const VARIANT_CONSTANTS: [&str; 20] = [
    "VIEW",
    "CULLED",
    "UNROLLED_LIGHTS",
    "LIGHT_KINDS",
    "HAS_DIFFUSE_TEXTURE",
    "NORMAL_MODE",
    "TWO_CHANNEL_NORMALS",
    "SURFACE_DETAIL",
    "PARALLAX_CLIP",
    "PARALLAX_SHADOWS",
    "PARALLAX_DEPTH",
    "HAS_EMISSIVE_TEXTURE",
    "HAS_METALLIC_ROUGHNESS_TEXTURE",
    "HAS_OCCLUSION_TEXTURE",
    "AUTHORED_MODEL",
    "SHADING_MODEL",
    "UNLIT",
    "ALPHA_TEST",
    "UV_TRANSFORMS",
    "VERTEX_COLORS",
];

/// The frame settings a lit pass (forward, or deferred lighting) is compiled for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct FrameVariant {
    /// What the pass writes: the lit colour or one debug view.
    pub view: ViewMode,
    /// Lights come from the cluster lists rather than every light.
    pub culled: bool,
    /// Unculled, how many lights are shaded one statement each before the loop takes the rest
    /// (one of [`super::TANGENT_LIGHT_VARIANTS`], the smallest that covers the scene's lights);
    /// 0 when culled.
    pub unrolled_lights: u32,
    /// A bit per light kind the frame's lights use (`1 << light_kind_code`); with one kind, the
    /// shaders test no light's kind.
    pub light_kinds: u32,
}

/// The surface features a draw pipeline (forward or G-buffer) is compiled for: the material's,
/// and whether the mesh has vertex colours.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MaterialVariant {
    /// The material has a base-colour texture (else its colour stands alone).
    pub diffuse_texture: bool,
    /// [`normal_mode_code`] of the mode that applies: `NORMAL_NONE` without a normal texture.
    pub normal_mode: u32,
    /// The tangent-space map stores x and y only; z is rebuilt (false for every other mode).
    pub two_channel_normals: bool,
    /// [`surface_detail_code`] of the height method that applies
    /// ([`Material::effective_surface_detail`]): `DETAIL_NONE` samples no height texture.
    pub surface_detail: u32,
    /// Parallax on a height texture clamped in both directions: fragments whose marched UV
    /// leaves 0..1 are discarded, so quads and boxes show the relief's silhouette.
    pub parallax_clip: bool,
    /// Parallax self-shadowing ([`Material::parallax_shadows`] on a parallax method): each light
    /// is attenuated by a march toward it through the height field.
    pub parallax_shadows: bool,
    /// Parallax depth offset ([`Material::parallax_depth_offset`] on a parallax method): the
    /// pipeline uses the `*_depth` fragment entry points, which write `frag_depth`.
    pub parallax_depth: bool,
    /// The material has an emissive texture.
    pub emissive_texture: bool,
    /// The material has a metallic-roughness texture.
    pub metallic_roughness_texture: bool,
    /// The material has an occlusion texture with a strength above zero.
    pub occlusion_texture: bool,
    /// [`shading_model_code`] of the model the material was authored for.
    pub authored_model: u32,
    /// [`shading_model_code`] of the model it is lit with (the frame's override, or its own).
    pub shading_model: u32,
    /// KHR_materials_unlit: the base colour is the result.
    pub unlit: bool,
    /// Pixels under the alpha cut-off are discarded (every mode but opaque).
    pub alpha_test: bool,
    /// A texture the material has reads the second UV set or transforms its UVs.
    pub uv_transforms: bool,
    /// The mesh has vertex colours (else its vertices carry white, which multiplies nothing).
    pub vertex_colors: bool,
}

impl MaterialVariant {
    /// The variant that draws `material` on a mesh without vertex colours, lit with
    /// `shading_override` when there is one.
    pub fn of(material: &Material, shading_override: Option<ShadingModel>) -> Self {
        let normal_mode = if material.normal_texture.is_some() { material.normal_mode } else { NormalMapMode::None };
        let m = material;
        let slots = [
            (m.diffuse_texture, m.diffuse_uv),
            (m.normal_texture, m.normal_uv),
            (m.emissive_texture, m.emissive_uv),
            (m.metallic_roughness_texture, m.metallic_roughness_uv),
            (m.occlusion_texture, m.occlusion_uv),
            (
                m.height_texture.filter(|_| material.effective_surface_detail().per_pixel() != SurfaceDetail::None),
                m.height_uv,
            ),
        ];
        let uv_transforms = slots.iter().any(|(t, uv)| t.is_some() && (uv.set != 0 || !uv.is_identity()));
        // Shadows and depth need the point a march found: bump has none.
        let parallax = material.effective_surface_detail().per_pixel().is_parallax();
        Self {
            diffuse_texture: material.diffuse_texture.is_some(),
            normal_mode: normal_mode_code(normal_mode),
            two_channel_normals: normal_mode == NormalMapMode::TangentSpace && material.normal_two_channel,
            surface_detail: surface_detail_code(material.effective_surface_detail().per_pixel()),
            parallax_clip: false,
            parallax_shadows: parallax && material.parallax_shadows,
            parallax_depth: parallax && material.parallax_depth_offset,
            emissive_texture: material.emissive_texture.is_some(),
            metallic_roughness_texture: material.metallic_roughness_texture.is_some(),
            // Strength 0 makes the occlusion factor exactly 1 whatever the texel.
            occlusion_texture: material.occlusion_texture.is_some() && material.occlusion_strength > 0.0,
            authored_model: shading_model_code(material.shading),
            shading_model: shading_model_code(shading_override.unwrap_or(material.shading)),
            unlit: material.unlit,
            alpha_test: material.alpha_mode != AlphaMode::Opaque,
            uv_transforms,
            vertex_colors: false,
        }
    }

    /// The same, with its height texture clamped to the edge in both directions when `clamped`
    /// is true (only parallax materials clip).
    pub fn with_height_clamped(self, clamped: bool) -> Self {
        let parallax = self.surface_detail >= surface_detail_code(SurfaceDetail::ParallaxOffset);
        Self { parallax_clip: clamped && parallax, ..self }
    }

    /// The same, on a mesh that has vertex colours when `colors` is true.
    pub fn with_vertex_colors(self, colors: bool) -> Self {
        Self { vertex_colors: colors, ..self }
    }
}

/// Everything a draw module is specialised for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct ShaderVariant {
    /// The frame's view and culling.
    pub frame: FrameVariant,
    /// The material's features.
    pub material: MaterialVariant,
}

impl Default for MaterialVariant {
    /// A plain Blinn-Phong material without textures.
    fn default() -> Self {
        Self::of(&Material::default(), None)
    }
}

impl FrameVariant {
    /// The variant of a frame with `lights`.
    pub fn new(view: ViewMode, culled: bool, lights: &[Light]) -> Self {
        let unrolled_lights = if culled { 0 } else { super::tangent_light_variant(lights.len()) };
        let light_kinds = lights.iter().fold(0, |bits, l| bits | 1 << light_kind_code(&l.kind));
        Self { view, culled, unrolled_lights, light_kinds }
    }

    /// The WGSL constants `VIEW`, `CULLED` and `UNROLLED_LIGHTS`.
    pub fn wgsl(&self) -> String {
        format!(
            "const VIEW: u32 = {}u;\nconst CULLED: bool = {};\nconst UNROLLED_LIGHTS: u32 = {}u;\n\
             const LIGHT_KINDS: u32 = {}u;\n",
            self.view.code(),
            self.culled,
            self.unrolled_lights,
            self.light_kinds
        )
    }
}

impl MaterialVariant {
    /// The WGSL constants the material code branches on.
    pub fn wgsl(&self) -> String {
        format!(
            "const HAS_DIFFUSE_TEXTURE: bool = {};\nconst NORMAL_MODE: u32 = {}u;\n\
             const TWO_CHANNEL_NORMALS: bool = {};\nconst SURFACE_DETAIL: u32 = {}u;\nconst PARALLAX_CLIP: bool = {};\n\
             const PARALLAX_SHADOWS: bool = {};\nconst PARALLAX_DEPTH: bool = {};\nconst HAS_EMISSIVE_TEXTURE: bool = {};\nconst HAS_METALLIC_ROUGHNESS_TEXTURE: bool = {};\n\
             const HAS_OCCLUSION_TEXTURE: bool = {};\nconst AUTHORED_MODEL: u32 = {}u;\n\
             const SHADING_MODEL: u32 = {}u;\nconst UNLIT: bool = {};\nconst ALPHA_TEST: bool = {};\n\
             const UV_TRANSFORMS: bool = {};\nconst VERTEX_COLORS: bool = {};\n",
            self.diffuse_texture,
            self.normal_mode,
            self.two_channel_normals,
            self.surface_detail,
            self.parallax_clip,
            self.parallax_shadows,
            self.parallax_depth,
            self.emissive_texture,
            self.metallic_roughness_texture,
            self.occlusion_texture,
            self.authored_model,
            self.shading_model,
            self.unlit,
            self.alpha_test,
            self.uv_transforms,
            self.vertex_colors,
        )
    }

    /// Every variant a material can produce, for validating each with naga in the tests: all
    /// texture sets, normal modes, model pairs, and unlit and alpha-tested materials.
    #[cfg(any(test, feature = "testing"))]
    pub fn all() -> Vec<Self> {
        let models = [ShadingModel::BlinnPhong, ShadingModel::Phong, ShadingModel::Pbr];
        let normal_modes = [NormalMapMode::None, NormalMapMode::TangentSpace, NormalMapMode::ObjectSpace];
        let mut out = Vec::new();
        for textures in 0u8..16 {
            for (n, normal_mode) in normal_modes.iter().enumerate() {
                for (a, authored) in models.iter().enumerate() {
                    // Every model pair once, the rest with the material's own model.
                    let lit = if textures == 0 && n == 0 { &models[..] } else { &models[a..=a] };
                    for model in lit {
                        out.push(Self {
                            diffuse_texture: textures & 1 != 0,
                            normal_mode: normal_mode_code(*normal_mode),
                            two_channel_normals: n == 1 && textures % 2 == 1,
                            surface_detail: 0,
                            parallax_clip: false,
                            parallax_shadows: false,
                            parallax_depth: false,
                            emissive_texture: textures & 2 != 0,
                            metallic_roughness_texture: textures & 4 != 0,
                            occlusion_texture: textures & 8 != 0,
                            authored_model: shading_model_code(*authored),
                            shading_model: shading_model_code(*model),
                            unlit: textures == 15 && n == 2,
                            alpha_test: textures % 3 == 0,
                            uv_transforms: textures % 4 == 1,
                            vertex_colors: textures % 2 == 0,
                        });
                    }
                }
            }
        }
        // Every height method with each normal mode, with and without UV transforms and alpha.
        for (d, (_, detail)) in SurfaceDetail::ALL.iter().enumerate().skip(1) {
            for (n, normal_mode) in normal_modes.iter().enumerate() {
                out.push(Self {
                    normal_mode: normal_mode_code(*normal_mode),
                    surface_detail: surface_detail_code(*detail),
                    diffuse_texture: true,
                    emissive_texture: n == 2,
                    occlusion_texture: d % 2 == 0,
                    alpha_test: n == 1,
                    uv_transforms: d % 2 == 1,
                    two_channel_normals: n == 1 && d > 2,
                    parallax_clip: d > 1 && n == 0,
                    // Shadows and depth offset on every parallax method, one normal mode each.
                    parallax_shadows: d > 1 && n != 1,
                    parallax_depth: d > 1 && n != 0,
                    ..Self::default()
                });
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_material_pays_only_for_what_it_has() {
        let plain = MaterialVariant::of(&Material::default(), None);
        assert!(!plain.diffuse_texture && !plain.emissive_texture && !plain.occlusion_texture);
        assert_eq!(plain.normal_mode, normal_mode_code(NormalMapMode::None));

        // A normal mode without a normal texture reads nothing.
        let no_map = Material { normal_mode: NormalMapMode::TangentSpace, ..Material::default() };
        assert_eq!(MaterialVariant::of(&no_map, None).normal_mode, normal_mode_code(NormalMapMode::None));
        let mapped = Material { normal_texture: Some(0), ..no_map };
        assert_eq!(MaterialVariant::of(&mapped, None).normal_mode, normal_mode_code(NormalMapMode::TangentSpace));
        assert!(!MaterialVariant::of(&mapped, None).two_channel_normals);
        let rg = Material { normal_two_channel: true, ..mapped.clone() };
        assert!(MaterialVariant::of(&rg, None).two_channel_normals);
        let rg_object = Material { normal_mode: NormalMapMode::ObjectSpace, ..rg };
        assert!(!MaterialVariant::of(&rg_object, None).two_channel_normals, "object-space maps need all three");

        // An occlusion texture at strength 0 changes nothing, so it is not sampled.
        let weak = Material { occlusion_texture: Some(1), occlusion_strength: 0.0, ..Material::default() };
        assert!(!MaterialVariant::of(&weak, None).occlusion_texture);
        let strong = Material { occlusion_strength: 0.5, ..weak };
        assert!(MaterialVariant::of(&strong, None).occlusion_texture);

        // The override picks the model lit with; the authored one stays for the conversion.
        let pbr = Material { shading: ShadingModel::Pbr, ..Material::default() };
        let v = MaterialVariant::of(&pbr, Some(ShadingModel::Phong));
        assert_eq!(v.authored_model, shading_model_code(ShadingModel::Pbr));
        assert_eq!(v.shading_model, shading_model_code(ShadingModel::Phong));
        assert!(MaterialVariant::of(&Material { alpha_mode: AlphaMode::Mask, ..Material::default() }, None).alpha_test);

        // UVs are transformed only where a texture the material has asks for it.
        let mut shifted = Material::default();
        shifted.occlusion_uv.offset = glam::Vec2::new(0.5, 0.0);
        assert!(!MaterialVariant::of(&shifted, None).uv_transforms, "no occlusion texture to read");
        shifted.occlusion_texture = Some(0);
        assert!(MaterialVariant::of(&shifted, None).uv_transforms);
        let mut second_set = Material { diffuse_texture: Some(0), ..Material::default() };
        assert!(!MaterialVariant::of(&second_set, None).uv_transforms);
        second_set.diffuse_uv.set = 1;
        assert!(MaterialVariant::of(&second_set, None).uv_transforms);
        assert!(MaterialVariant::of(&second_set, None).with_vertex_colors(true).vertex_colors);
    }

    #[test]
    fn height_methods_need_their_texture() {
        let bump = Material { surface_detail: SurfaceDetail::Bump, ..Material::default() };
        assert_eq!(MaterialVariant::of(&bump, None).surface_detail, surface_detail_code(SurfaceDetail::None));
        let mut bump = Material { height_texture: Some(0), ..bump };
        assert_eq!(MaterialVariant::of(&bump, None).surface_detail, surface_detail_code(SurfaceDetail::Bump));
        assert!(!MaterialVariant::of(&bump, None).uv_transforms);
        bump.height_uv.scale = glam::Vec2::splat(2.0);
        assert!(MaterialVariant::of(&bump, None).uv_transforms, "the height texture's transform is read");
        assert!(!MaterialVariant::of(&bump, None).with_height_clamped(true).parallax_clip, "bump has no march to clip");
        let relief = Material { surface_detail: SurfaceDetail::Relief, ..bump.clone() };
        assert!(MaterialVariant::of(&relief, None).with_height_clamped(true).parallax_clip);
        assert!(!MaterialVariant::of(&relief, None).with_height_clamped(false).parallax_clip);
        let ignored = Material { surface_detail: SurfaceDetail::None, ..bump };
        assert!(!MaterialVariant::of(&ignored, None).uv_transforms, "an unused height texture transforms nothing");
    }

    #[test]
    fn the_constants_name_every_feature() {
        let v = MaterialVariant { diffuse_texture: true, unlit: true, ..MaterialVariant::default() };
        let wgsl = v.wgsl();
        assert!(wgsl.contains("const HAS_DIFFUSE_TEXTURE: bool = true;"), "{wgsl}");
        assert!(wgsl.contains("const UNLIT: bool = true;"), "{wgsl}");
        assert!(wgsl.contains("const HAS_EMISSIVE_TEXTURE: bool = false;"), "{wgsl}");
        let point = Light::point(glam::Vec3::ZERO, glam::Vec3::ONE);
        let sun = Light::directional(glam::Vec3::NEG_Y, glam::Vec3::ONE);
        let frame = FrameVariant::new(ViewMode::LightCount, true, &[point, point, sun]).wgsl();
        let expected = "const CULLED: bool = true;\nconst UNROLLED_LIGHTS: u32 = 0u;\nconst LIGHT_KINDS: u32 = 3u;\n";
        assert_eq!(frame, format!("const VIEW: u32 = {}u;\n{expected}", ViewMode::LightCount.code()));
        let three = [point, point, point];
        assert_eq!(FrameVariant::new(ViewMode::Shaded, false, &three).unrolled_lights, 4);
        assert_eq!(FrameVariant::new(ViewMode::Shaded, false, &three).light_kinds, 1, "points only");
        assert_eq!(FrameVariant::new(ViewMode::Shaded, false, &vec![sun; 300]).unrolled_lights, 8);
        assert!(MaterialVariant::all().len() > 100);
        // Every constant the variants write is listed, and nothing else.
        let written: Vec<String> = format!("{}{}", FrameVariant::default().wgsl(), MaterialVariant::default().wgsl())
            .lines()
            .filter_map(|l| l.strip_prefix("const ")?.split(':').next().map(str::to_owned))
            .collect();
        assert_eq!(written, VARIANT_CONSTANTS);
    }
}
