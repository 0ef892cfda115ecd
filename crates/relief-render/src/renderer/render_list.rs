//! What a frame draws, decided from the scene snapshot and the frame options alone: which pipeline
//! really runs (deferred falls back to forward for views the G-buffer cannot serve, and says so),
//! the opaque and blended draw lists, the objects whose custom shaders the G-buffer cannot hold,
//! and each object's pipeline key. Nothing here touches wgpu, so its tests run without an adapter.

use glam::Vec3;
use relief_core::scene::Scene;

use super::{FrameOptions, NormalPath, Pipeline};
use crate::ViewMode;
use crate::forward::{self, FrameVariant, MaterialVariant, ShaderVariant};

/// Everything that selects a compiled forward pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PipelineKey {
    /// The normal-mapping path (selects the `vs_*`/`fs_*` entry points).
    pub path: NormalPath,
    /// Alpha-blended (no depth writes) rather than opaque.
    pub blended: bool,
    /// Lights whose tangent-space vectors the vertex shader interpolates (see
    /// `forward::TANGENT_LIGHT_VARIANTS`); 1 where per-fragment vectors are used.
    pub tangent_lights: u32,
    /// Hash of the material's custom shader, 0 for the built-in shading.
    pub shader: u64,
    /// Back faces are drawn too (no culling).
    pub double_sided: bool,
    /// The material features, view and culling its shader is compiled for.
    pub variant: ShaderVariant,
}

/// Why a frame asked for deferred shading is drawn forward.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DeferredFallback {
    /// The G-buffer stores no tangents or UVs, so the `tangents` and `uv` views come from the
    /// forward pass.
    ViewNeedsForward(ViewMode),
}

/// The draw lists of one frame. Object indices refer to `scene.objects`.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderList {
    /// The pipeline that runs: `options.pipeline`, unless [`fallback`](Self::fallback) says why not.
    pub pipeline: Pipeline,
    /// Why a deferred frame runs forward; `None` when the pipeline asked for runs.
    pub fallback: Option<DeferredFallback>,
    /// Opaque objects in scene order (forward draws all of them in its opaque pass).
    pub opaque: Vec<usize>,
    /// The opaque objects the G-buffer pass draws: those with the built-in shading and no parallax
    /// self-shadowing.
    pub gbuffer: Vec<usize>,
    /// Opaque objects the G-buffer cannot hold: those with a custom shader, and those whose
    /// material shadows itself by parallax (the lighting pass has no height texture to march). In
    /// deferred frames they are drawn forward after the lighting pass, depth-tested against the
    /// G-buffer's depth.
    pub custom_opaque: Vec<usize>,
    /// Blended objects, far to near (by their bounding-box centre's view depth).
    pub blended: Vec<usize>,
    /// Per object: the forward pipeline it is drawn with.
    pub keys: Vec<PipelineKey>,
    /// The view and culling the frame's lit passes are compiled for.
    pub frame: FrameVariant,
}

impl RenderList {
    /// The lists for `scene` under `options`. `mesh_centers[m]` is mesh `m`'s bounding-box centre
    /// in its local space (the blended sort key); `material_shaders[m]` is material `m`'s custom
    /// shader id, 0 for none.
    pub fn build(scene: &Scene, options: &FrameOptions, mesh_centers: &[Vec3], material_shaders: &[u64]) -> Self {
        let (pipeline, fallback) = Self::pipeline_for(options);
        // Per-vertex light vectors only help without culling: culled lights vary per cluster.
        let tangent_lights = match (options.normal_path, options.culling) {
            (NormalPath::TangentSpace, false) => forward::tangent_light_variant(scene.lights.len()),
            _ => 1,
        };
        let material_of = |i: usize| &scene.materials[scene.objects[i].material];
        let frame = FrameVariant::new(options.view, options.culling, &scene.lights);
        let has_colors = |m: usize| scene.meshes.get(m).is_some_and(|m| m.optional.colors.is_some());
        let height_clamped = |m: &relief_core::Material| {
            let clamp = relief_core::texture::Wrap::ClampToEdge;
            m.height_texture.and_then(|t| scene.textures.get(t)).is_some_and(|t| t.wrap_u == clamp && t.wrap_v == clamp)
        };
        let shader_of = |i: usize| material_shaders.get(scene.objects[i].material).copied().unwrap_or(0);
        let keys = (0..scene.objects.len())
            .map(|i| PipelineKey {
                path: options.normal_path,
                blended: material_of(i).is_blended(),
                tangent_lights,
                shader: shader_of(i),
                double_sided: material_of(i).double_sided,
                variant: ShaderVariant {
                    frame,
                    material: MaterialVariant::of(material_of(i), options.shading_override)
                        .with_vertex_colors(has_colors(scene.objects[i].mesh))
                        .with_height_clamped(height_clamped(material_of(i))),
                },
            })
            .collect::<Vec<_>>();
        let view_from_world = scene.camera.view_from_world();
        let depth_of = |i: usize| {
            let o = &scene.objects[i];
            let center = mesh_centers.get(o.mesh).copied().unwrap_or(Vec3::ZERO);
            view_from_world.transform_point3(o.world_from_local.transform_point3(center)).z
        };
        let (mut blended, opaque): (Vec<usize>, Vec<usize>) = (0..scene.objects.len()).partition(|&i| keys[i].blended);
        // View space looks down −Z: the most negative z is the farthest, drawn first.
        blended.sort_by(|&a, &b| depth_of(a).total_cmp(&depth_of(b)));
        let (custom_opaque, gbuffer): (Vec<usize>, Vec<usize>) =
            opaque.iter().partition(|&&i| keys[i].shader != 0 || keys[i].variant.material.parallax_shadows);
        Self { pipeline, fallback, opaque, gbuffer, custom_opaque, blended, keys, frame }
    }
}

impl RenderList {
    /// The pipeline a frame with `options` runs, and why it is not the one asked for, if it is not.
    pub fn pipeline_for(options: &FrameOptions) -> (Pipeline, Option<DeferredFallback>) {
        match (options.pipeline, options.view) {
            (Pipeline::Deferred, view @ (ViewMode::Tangents | ViewMode::Uv)) => {
                (Pipeline::Forward, Some(DeferredFallback::ViewNeedsForward(view)))
            }
            (pipeline, _) => (pipeline, None),
        }
    }
}

/// A mesh's bounding-box centre, local space (the origin for an empty mesh).
pub fn mesh_center(positions: &[Vec3]) -> Vec3 {
    if positions.is_empty() {
        return Vec3::ZERO;
    }
    let (min, max) = positions.iter().fold((Vec3::MAX, Vec3::MIN), |(lo, hi), &p| (lo.min(p), hi.max(p)));
    (min + max) * 0.5
}

#[cfg(test)]
mod tests {
    use glam::Mat4;
    use relief_core::demo::{self, DemoOptions};
    use relief_core::scene::Object;
    use relief_core::{AlphaMode, Material};

    use super::*;

    fn centers(scene: &Scene) -> Vec<Vec3> {
        scene.meshes.iter().map(|m| mesh_center(&m.positions)).collect()
    }

    /// The demo plus three glass panes at increasing distance and one custom-shaded cube.
    fn scene() -> Scene {
        let mut scene = demo::demo_scene(&DemoOptions::default());
        scene.materials.push(Material { opacity: 0.5, alpha_mode: AlphaMode::Blend, ..Material::default() });
        let glass = scene.materials.len() - 1;
        scene.materials.push(Material { custom_shader: Some("fn custom_shade() {}".into()), ..Material::default() });
        let custom = scene.materials.len() - 1;
        // The camera is at z = 5.2 looking at the origin: z = 2 is nearest, z = −2 farthest.
        for z in [0.0, 2.0, -2.0] {
            scene.objects.push(Object::new(0, glass, Mat4::from_translation(Vec3::new(0.0, 0.0, z))));
        }
        scene.objects.push(Object::new(0, custom, Mat4::IDENTITY));
        scene
    }

    #[test]
    fn blended_objects_are_sorted_far_to_near_and_custom_shaders_leave_the_gbuffer() {
        let scene = scene();
        let shaders: Vec<u64> = scene.materials.iter().map(|m| u64::from(m.custom_shader.is_some()) * 7).collect();
        let list = RenderList::build(&scene, &FrameOptions::default(), &centers(&scene), &shaders);
        assert_eq!(list.blended, vec![4, 2, 3], "z = −2, 0, 2: far to near");
        assert_eq!(list.opaque, vec![0, 1, 5]);
        assert_eq!(list.gbuffer, vec![0, 1]);
        assert_eq!(list.custom_opaque, vec![5]);
        assert!(list.keys[2].blended && !list.keys[0].blended);
        assert_eq!(list.keys[5].shader, 7);
        assert_eq!(list.fallback, None);
    }

    #[test]
    fn self_shadowing_parallax_leaves_the_gbuffer_and_depth_offset_stays() {
        let mut scene = scene();
        let parallax = Material {
            height_texture: Some(0),
            surface_detail: relief_core::SurfaceDetail::ParallaxOcclusion,
            ..Material::default()
        };
        let shadowed = Material { parallax_shadows: true, ..parallax.clone() };
        let offset = Material { parallax_depth_offset: true, ..parallax };
        for m in [shadowed, offset] {
            scene.materials.push(m);
            scene.objects.push(Object::new(0, scene.materials.len() - 1, Mat4::IDENTITY));
        }
        let shaders = vec![0; scene.materials.len()];
        let options = FrameOptions { pipeline: Pipeline::Deferred, ..FrameOptions::default() };
        let list = RenderList::build(&scene, &options, &centers(&scene), &shaders);
        assert_eq!(list.custom_opaque, vec![6], "the lighting pass cannot march a height texture");
        assert_eq!(list.gbuffer, vec![0, 1, 5, 7], "a depth offset is the G-buffer pass's to write");
        assert!(list.keys[6].variant.material.parallax_shadows && !list.keys[6].variant.material.parallax_depth);
        assert!(list.keys[7].variant.material.parallax_depth && !list.keys[7].variant.material.parallax_shadows);
    }

    #[test]
    fn deferred_falls_back_to_forward_for_views_the_gbuffer_cannot_serve_and_says_why() {
        let scene = scene();
        let shaders = vec![0; scene.materials.len()];
        for (view, expected) in [
            (ViewMode::Shaded, None),
            (ViewMode::Normals, None),
            (ViewMode::LightCount, None),
            (ViewMode::Tangents, Some(DeferredFallback::ViewNeedsForward(ViewMode::Tangents))),
            (ViewMode::Uv, Some(DeferredFallback::ViewNeedsForward(ViewMode::Uv))),
        ] {
            let options = FrameOptions { pipeline: Pipeline::Deferred, view, ..FrameOptions::default() };
            let list = RenderList::build(&scene, &options, &centers(&scene), &shaders);
            assert_eq!(list.fallback, expected, "{view:?}");
            let runs = if expected.is_some() { Pipeline::Forward } else { Pipeline::Deferred };
            assert_eq!(list.pipeline, runs, "{view:?}");
        }
        // Forward frames never fall back, whatever the view.
        let options = FrameOptions { view: ViewMode::Uv, ..FrameOptions::default() };
        assert_eq!(RenderList::build(&scene, &options, &centers(&scene), &shaders).fallback, None);
    }

    #[test]
    fn tangent_light_vectors_are_interpolated_only_for_unculled_tangent_space_frames() {
        let mut scene = scene();
        scene.lights.extend((0..4).map(|i| relief_core::Light::point(Vec3::splat(i as f32), Vec3::ONE)));
        let shaders = vec![0; scene.materials.len()];
        let key = |normal_path, culling| {
            let options = FrameOptions { normal_path, culling, ..FrameOptions::default() };
            RenderList::build(&scene, &options, &centers(&scene), &shaders).keys[0].tangent_lights
        };
        assert_eq!(key(NormalPath::TangentSpace, false), forward::tangent_light_variant(5));
        assert!(key(NormalPath::TangentSpace, false) >= 5, "five lights interpolated per vertex");
        assert_eq!(key(NormalPath::TangentSpace, true), 1);
        assert_eq!(key(NormalPath::WorldSpace, false), 1);
    }

    #[test]
    fn mesh_centres_are_bounding_box_centres() {
        assert_eq!(mesh_center(&[]), Vec3::ZERO);
        assert_eq!(mesh_center(&[Vec3::new(-1.0, 0.0, 2.0), Vec3::new(3.0, 4.0, 2.0)]), Vec3::new(1.0, 2.0, 2.0));
    }

    #[test]
    fn each_object_is_keyed_by_its_materials_features_and_the_frames_view() {
        use crate::gpu_types::{normal_mode_code, shading_model_code};
        use relief_core::{NormalMapMode, ShadingModel};
        let scene = scene();
        let shaders = vec![0; scene.materials.len()];
        let options = FrameOptions { view: ViewMode::Specular, culling: false, ..FrameOptions::default() };
        let list = RenderList::build(&scene, &options, &centers(&scene), &shaders);
        // The demo: the left cube is diffuse only, the right one normal-mapped; both textured.
        let (left, right) = (list.keys[0].variant.material, list.keys[1].variant.material);
        assert_eq!(left.normal_mode, normal_mode_code(NormalMapMode::None));
        assert_eq!(right.normal_mode, normal_mode_code(NormalMapMode::TangentSpace));
        assert!(left.diffuse_texture && right.diffuse_texture && !left.emissive_texture);
        assert_ne!(list.keys[0], list.keys[1], "different features, different pipelines");
        assert!(list.keys[2].variant.material.alpha_test, "the glass is alpha-tested");
        assert!(!left.vertex_colors && !left.uv_transforms, "the demo's cube has neither");
        let mut coloured = scene.clone();
        let mut mesh = (*coloured.meshes[0]).clone();
        mesh.optional.colors = Some(vec![glam::Vec4::ONE; mesh.positions.len()]);
        coloured.meshes[0] = mesh.into();
        let list_coloured = RenderList::build(&coloured, &options, &centers(&coloured), &shaders);
        assert!(list_coloured.keys[0].variant.material.vertex_colors);
        assert_eq!(list.frame, FrameVariant::new(ViewMode::Specular, false, &scene.lights));
        assert_eq!(list.frame.unrolled_lights, 1, "the demo's one light is unrolled");
        assert!(list.keys.iter().all(|k| k.variant.frame == list.frame));

        let pbr = FrameOptions { shading_override: Some(ShadingModel::Pbr), ..options };
        let list = RenderList::build(&scene, &pbr, &centers(&scene), &shaders);
        assert_eq!(list.keys[0].variant.material.shading_model, shading_model_code(ShadingModel::Pbr));
        assert_eq!(list.keys[0].variant.material.authored_model, shading_model_code(ShadingModel::BlinnPhong));
    }
}
