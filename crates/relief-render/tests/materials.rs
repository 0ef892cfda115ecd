//! Material features on the GPU: alpha blending (sorted far to near, after opaque), alpha masking,
//! object-space normal maps and the DirectX green flag.

#![allow(clippy::unwrap_used)]

mod common;

use glam::{Mat4, Quat, Vec3};
use relief_core::colour::encode_srgb8;
use relief_core::scene::{Object, Scene};
use relief_core::texture::{ColorSpace, Filter, Texture};
use relief_core::{AlphaMode, Camera, Light, Material, NormalMapMode, Projection, heightmap, primitives};
use relief_render::{FrameOptions, GpuContext, OffscreenTarget, RenderTarget, Renderer, ViewMode};

const SIZE: u32 = 64;

fn ortho_camera() -> Camera {
    Camera {
        position: Vec3::new(0.0, 0.0, 3.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        projection: Projection::Orthographic { height: 2.0, near: 0.1, far: 10.0 },
    }
}

/// Unlit: only the emissive colour reaches the image, so blending arithmetic is exact.
fn glow(color: Vec3, opacity: f32, alpha_mode: AlphaMode) -> Material {
    Material { diffuse: Vec3::ZERO, specular: Vec3::ZERO, emissive: color, opacity, alpha_mode, ..Material::default() }
}

fn at_z(z: f32) -> Mat4 {
    Mat4::from_translation(Vec3::new(0.0, 0.0, z))
}

fn render(ctx: &GpuContext, scene: &Scene, view: ViewMode) -> image::RgbaImage {
    render_with(ctx, scene, &FrameOptions { view, clear_color: Vec3::ZERO, ..FrameOptions::default() })
}

fn render_with(ctx: &GpuContext, scene: &Scene, options: &FrameOptions) -> image::RgbaImage {
    let target = OffscreenTarget::new(ctx, SIZE, SIZE, 1).unwrap();
    let mut renderer = Renderer::new(ctx, target.format(), 1);
    let mut gpu = renderer.upload(ctx, scene).unwrap();
    renderer.render(ctx, &mut gpu, scene, &target, options).unwrap();
    target.read_rgba8(ctx).unwrap()
}

fn close(pixel: &image::Rgba<u8>, expected: [u8; 3], tolerance: u8) -> bool {
    (0..3).all(|i| pixel[i].abs_diff(expected[i]) <= tolerance)
}

#[test]
fn blended_objects_are_sorted_far_to_near_whatever_the_scene_order() {
    let red = Vec3::new(1.0, 0.0, 0.0);
    let green = Vec3::new(0.0, 1.0, 0.0);
    let blue = Vec3::new(0.0, 0.0, 1.0);
    let scene = Scene {
        meshes: vec![primitives::quad(2.0, 2.0).into()],
        materials: vec![
            glow(red, 1.0, AlphaMode::Opaque),
            glow(green, 0.5, AlphaMode::Blend),
            glow(blue, 0.5, AlphaMode::Blend),
        ],
        // Nearest first in the list, and the opaque one last: the renderer must reorder.
        objects: vec![Object::new(0, 2, at_z(0.6)), Object::new(0, 1, at_z(0.3)), Object::new(0, 0, at_z(0.0))],
        camera: ortho_camera(),
        ..Scene::default()
    };
    // Linear-light blending: red, then green at ½ over it, then blue at ½ over that.
    let expected = encode_srgb8(blue * 0.5 + (green * 0.5 + red * 0.5) * 0.5);
    let wrong_order = encode_srgb8(green * 0.5 + (blue * 0.5 + red * 0.5) * 0.5);
    assert_ne!(expected, wrong_order);
    for (backend, ctx) in common::contexts() {
        let image = render(&ctx, &scene, ViewMode::Shaded);
        let p = image.get_pixel(SIZE / 2, SIZE / 2);
        assert!(close(p, expected, 1), "{backend}: {p:?}, expected {expected:?}");
    }
}

#[test]
fn masked_texels_below_the_cutoff_are_discarded() {
    // Left half transparent, right half opaque.
    let rgba: Vec<u8> =
        (0..SIZE * SIZE).flat_map(|i| [255, 255, 255, if i % SIZE < SIZE / 2 { 0 } else { 255 }]).collect();
    let mut mask = Texture::new(SIZE, SIZE, rgba, ColorSpace::Srgb).unwrap();
    mask.filter = Filter::Nearest;
    mask.mipmaps = false;
    let front = Material { diffuse_texture: Some(0), ..glow(Vec3::new(0.0, 0.0, 1.0), 1.0, AlphaMode::Mask) };
    let scene = Scene {
        meshes: vec![primitives::quad(2.0, 2.0).into()],
        textures: vec![mask.into()],
        materials: vec![glow(Vec3::new(1.0, 0.0, 0.0), 1.0, AlphaMode::Opaque), front],
        objects: vec![Object::new(0, 1, at_z(0.5)), Object::new(0, 0, at_z(0.0))],
        camera: ortho_camera(),
        ..Scene::default()
    };
    for (backend, ctx) in common::contexts() {
        let image = render(&ctx, &scene, ViewMode::Shaded);
        assert!(close(image.get_pixel(8, 32), [255, 0, 0], 0), "{backend}: masked half shows what is behind");
        assert!(close(image.get_pixel(56, 32), [0, 0, 255], 0), "{backend}: opaque half shows the front quad");
    }
}

/// A 1-texel-per-pixel normal map holding `n` everywhere, linear.
fn constant_normal_map(n: Vec3) -> Texture {
    let texel = heightmap::encode_normal_rgba8(n.normalize());
    let mut t = Texture::new(SIZE, SIZE, texel.repeat((SIZE * SIZE) as usize), ColorSpace::Linear).unwrap();
    t.filter = Filter::Nearest;
    t.mipmaps = false;
    t
}

fn normal_view_centre(ctx: &GpuContext, material: Material, map: Texture, world_from_local: Mat4) -> glam::Vec3 {
    let scene = Scene {
        meshes: vec![primitives::quad(2.0, 2.0).into()],
        textures: vec![map.into()],
        materials: vec![Material { normal_texture: Some(0), ..material }],
        objects: vec![Object::new(0, 0, world_from_local)],
        lights: vec![Light::point(Vec3::new(0.0, 0.0, 2.0), Vec3::ONE)],
        camera: ortho_camera(),
    };
    let p = *render(ctx, &scene, ViewMode::Normals).get_pixel(SIZE / 2, SIZE / 2);
    Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) / 255.0 * 2.0 - Vec3::ONE
}

#[test]
fn object_space_maps_rotate_with_the_object_and_tangent_maps_follow_the_surface() {
    let tilt = Vec3::new(0.4, 0.3, 1.0).normalize();
    let turn = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
    for (backend, ctx) in common::contexts() {
        for path in ["object", "tangent"] {
            let mode = if path == "object" { NormalMapMode::ObjectSpace } else { NormalMapMode::TangentSpace };
            let material = Material { normal_mode: mode, ..Material::default() };
            let n = normal_view_centre(&ctx, material.clone(), constant_normal_map(tilt), Mat4::from_quat(turn));
            // Object space: the stored normal is in the quad's local frame, so it turns with it.
            // Tangent space: the quad's tangent (+X local) turns too, so the result is the same.
            let expected = turn * tilt;
            assert!((n - expected).length() < 0.02, "{backend} {path}: {n} vs {expected}");
        }
    }
}

#[test]
fn directx_flag_flips_green_only() {
    let tilt = Vec3::new(0.3, 0.5, 1.0).normalize();
    for (backend, ctx) in common::contexts() {
        let gl = Material { normal_mode: NormalMapMode::TangentSpace, ..Material::default() };
        let dx = Material { normal_green_down: true, ..gl.clone() };
        let n_gl = normal_view_centre(&ctx, gl, constant_normal_map(tilt), Mat4::IDENTITY);
        let n_dx = normal_view_centre(&ctx, dx, constant_normal_map(tilt), Mat4::IDENTITY);
        assert!((n_gl - tilt).length() < 0.02, "{backend}: {n_gl}");
        assert!((n_dx - Vec3::new(tilt.x, -tilt.y, tilt.z)).length() < 0.02, "{backend}: {n_dx}");
    }
}

const ADD_USER: &str = "fn custom_shade(color: vec4<f32>, c: CustomInput) -> vec4<f32> {\n    return vec4<f32>(color.rgb + c.user[0].xyz, color.a);\n}\n";

#[test]
fn forward_masked_properties_reach_a_custom_shader() {
    use relief_core::property::{RenderMask, Value};
    use relief_core::world::{World, props};
    use relief_render::Pipeline;
    // A user property on an entity, masked for the forward pass, is the shader's c.user[0].
    let world = World::new();
    let mesh = world.add_mesh(primitives::quad(2.0, 2.0));
    let material = world
        .add_material(Material { custom_shader: Some(ADD_USER.into()), ..glow(Vec3::ZERO, 1.0, AlphaMode::Opaque) });
    let quad = world.spawn_model(world.root(), "quad", mesh, material).unwrap();
    let camera = world.spawn_camera(world.root(), "camera", Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, 0.8).unwrap();
    world.set(camera, props::ORTHO_HEIGHT, Value::Float(2.0)).unwrap();
    world.set_with_mask(quad, "tint", Value::Vec3(Vec3::new(0.25, 0.5, 0.0)), RenderMask::FORWARD).unwrap();
    // Not masked for the forward pass: must not take a slot.
    world.set(quad, "aaa_script_only", Value::Float(9.0)).unwrap();
    for (backend, ctx) in common::contexts() {
        for pipeline in [Pipeline::Forward, Pipeline::Deferred] {
            let target = OffscreenTarget::new(&ctx, SIZE, SIZE, 1).unwrap();
            let mut renderer = Renderer::new(&ctx, target.format(), 1);
            let scene = world.snapshot();
            let mut gpu = renderer.upload(&ctx, &scene).unwrap();
            let options = FrameOptions { pipeline, clear_color: Vec3::ZERO, ..FrameOptions::default() };
            renderer.render(&ctx, &mut gpu, &scene, &target, &options).unwrap();
            let p = *target.read_rgba8(&ctx).unwrap().get_pixel(SIZE / 2, SIZE / 2);
            let expected = encode_srgb8(Vec3::new(0.25, 0.5, 0.0));
            assert!(close(&p, expected, 1), "{backend} {pipeline:?}: {p:?}, expected {expected:?}");
            // The next frame sees a new value.
            world.set(quad, "tint", Value::Vec3(Vec3::new(0.0, 0.0, 1.0))).unwrap();
            let scene = world.snapshot();
            renderer.render(&ctx, &mut gpu, &scene, &target, &options).unwrap();
            let p = *target.read_rgba8(&ctx).unwrap().get_pixel(SIZE / 2, SIZE / 2);
            assert!(close(&p, [0, 0, 255], 1), "{backend} {pipeline:?}: {p:?} after the change");
            world.set(quad, "tint", Value::Vec3(Vec3::new(0.25, 0.5, 0.0))).unwrap();
        }
    }
}

#[test]
fn a_broken_custom_shader_is_an_error_naming_the_material() {
    let (_, ctx) = common::contexts().swap_remove(0);
    let scene = Scene {
        meshes: vec![primitives::quad(2.0, 2.0).into()],
        materials: vec![
            Material::default(),
            Material {
                custom_shader: Some(
                    "// a comment\nfn custom_shade(color: vec4<f32>) -> f32 {\n    return oops;\n}".into(),
                ),
                ..Material::default()
            },
        ],
        objects: vec![Object::new(0, 1, Mat4::IDENTITY)],
        camera: ortho_camera(),
        ..Scene::default()
    };
    let target = OffscreenTarget::new(&ctx, SIZE, SIZE, 1).unwrap();
    let mut renderer = Renderer::new(&ctx, target.format(), 1);
    let mut gpu = renderer.upload(&ctx, &scene).unwrap();
    let err = renderer.render(&ctx, &mut gpu, &scene, &target, &FrameOptions::default()).unwrap_err().to_string();
    assert!(err.contains("material 1") && err.contains("custom shader"), "{err}");
    assert!(err.contains("oops"), "naga's message points at the problem: {err}");
    assert!(err.contains("line 3, column 12 of the shader"), "and where in the material's own source: {err}");
}

/// One quad with `source` as its material's custom shader, rendered once: the frame's result.
fn render_custom(ctx: &GpuContext, source: String) -> Result<wgpu::SubmissionIndex, relief_render::RenderError> {
    let scene = Scene {
        meshes: vec![primitives::quad(2.0, 2.0).into()],
        materials: vec![Material { custom_shader: Some(source.into()), ..Material::default() }],
        objects: vec![Object::new(0, 0, Mat4::IDENTITY)],
        camera: ortho_camera(),
        ..Scene::default()
    };
    let target = OffscreenTarget::new(ctx, SIZE, SIZE, 1).unwrap();
    let mut renderer = Renderer::new(ctx, target.format(), 1);
    let mut gpu = renderer.upload(ctx, &scene).unwrap();
    renderer.render(ctx, &mut gpu, &scene, &target, &FrameOptions::default())
}

#[test]
fn a_custom_shader_with_resources_or_entry_points_of_its_own_is_refused_naming_them() {
    // Each passes naga on its own; the first would then not match the engine's pipeline layout
    // (which wgpu reports by panicking), the others would never run.
    let cases = [
        ("@group(3) @binding(0) var<uniform> extra: vec4<f32>;\n", "extra"),
        ("@group(1) @binding(11) var<storage, read> more: array<f32>;\n", "more"),
        ("var<workgroup> shared_cache: array<f32, 4>;\n", "shared_cache"),
        ("@fragment fn fs_mine() -> @location(0) vec4<f32> { return vec4<f32>(1.0); }\n", "fs_mine"),
    ];
    for (backend, ctx) in common::contexts() {
        for (declaration, name) in cases {
            let source = format!("{declaration}{}", relief_render::testing::forward::DEFAULT_CUSTOM_SHADE);
            let err = render_custom(&ctx, source).unwrap_err();
            let text = err.to_string();
            assert!(
                matches!(err, relief_render::RenderError::CustomShaderResource { material: 0, .. }),
                "{backend}: {name}: {text}"
            );
            assert!(text.contains("material 0") && text.contains(name), "{backend}: {text}");
        }
        // Helpers and private variables stay allowed.
        let helper = format!(
            "var<private> scale: f32 = 0.5;\nfn halve(c: vec4<f32>) -> vec4<f32> {{ return c * scale; }}\n{}",
            "fn custom_shade(color: vec4<f32>, c: CustomInput) -> vec4<f32> {\n    return halve(color);\n}\n"
        );
        render_custom(&ctx, helper).unwrap();
    }
}

#[test]
fn double_sided_materials_show_and_light_their_back_faces() {
    use relief_render::{NormalPath, Pipeline};
    // A quad turned away from the camera, lit from the camera's side: single-sided it is culled;
    // double-sided its back is drawn and lit as if it faced the light, like its front would be.
    let turned = Mat4::from_rotation_y(std::f32::consts::PI);
    let lit = Light::point(Vec3::new(0.0, 0.0, 2.0), Vec3::ONE).with_attenuation(relief_core::Attenuation::NONE);
    let scene_with = |double_sided: bool, world_from_local: Mat4| Scene {
        meshes: vec![primitives::quad(2.0, 2.0).into()],
        materials: vec![Material { double_sided, specular: Vec3::ZERO, ..Material::default() }],
        objects: vec![Object::new(0, 0, world_from_local)],
        lights: vec![lit],
        camera: ortho_camera(),
        ..Scene::default()
    };
    for (backend, ctx) in common::contexts() {
        for (pipeline, path) in [
            (Pipeline::Forward, NormalPath::TangentSpace),
            (Pipeline::Forward, NormalPath::WorldSpace),
            (Pipeline::Deferred, NormalPath::WorldSpace),
        ] {
            for culling in [false, true] {
                let options = FrameOptions {
                    pipeline,
                    normal_path: path,
                    culling,
                    clear_color: Vec3::ZERO,
                    ..FrameOptions::default()
                };
                let draw = |scene: &Scene| *render_with(&ctx, scene, &options).get_pixel(SIZE / 2, SIZE / 2);
                let front = draw(&scene_with(false, Mat4::IDENTITY));
                let culled = draw(&scene_with(false, turned));
                let back = draw(&scene_with(true, turned));
                let what = format!("{backend} {pipeline:?} {path:?} culling {culling}");
                assert!(front[0] > 200, "{what}: the front faces the light ({front:?})");
                assert!(close(&culled, [0, 0, 0], 0), "{what}: single-sided back faces are culled ({culled:?})");
                assert!(
                    close(&back, [front[0], front[1], front[2]], 2),
                    "{what}: the back is lit like the front ({back:?} vs {front:?})"
                );
            }
        }
    }
}

#[test]
fn uv_transforms_second_uv_sets_and_vertex_colours_reach_the_texture_lookup() {
    use relief_core::OptionalAttributes;
    use relief_core::material::UvTransform;
    // Two texels: red on the left half of the image, green on the right.
    let mut stripes = Texture::new(2, 1, vec![255, 0, 0, 255, 0, 255, 0, 255], ColorSpace::Srgb).unwrap();
    stripes.filter = Filter::Nearest;
    stripes.mipmaps = false;
    let quad = primitives::quad(2.0, 2.0);
    let flipped_u: Vec<glam::Vec2> = quad.uvs.iter().map(|uv| glam::Vec2::new(1.0 - uv.x, uv.y)).collect();
    let n = quad.vertex_count();
    let scene_with = |material: Material, optional: OptionalAttributes| Scene {
        meshes: vec![relief_core::Mesh { optional, ..quad.clone() }.into()],
        textures: vec![stripes.clone().into()],
        materials: vec![Material { diffuse_texture: Some(0), ..material }],
        objects: vec![Object::new(0, 0, Mat4::IDENTITY)],
        camera: ortho_camera(),
        ..Scene::default()
    };
    let at = |image: &image::RgbaImage, u: f32| *image.get_pixel((u * SIZE as f32) as u32, SIZE / 2);
    for (backend, ctx) in common::contexts() {
        let plain = render(&ctx, &scene_with(Material::default(), OptionalAttributes::default()), ViewMode::Albedo);
        assert!(close(&at(&plain, 0.3), [255, 0, 0], 0), "{backend}: u = 0.3 is the red texel");
        // Scale u by 2: u = 0.3 reads 0.6, the green texel.
        let scaled = Material {
            diffuse_uv: UvTransform { scale: glam::Vec2::new(2.0, 1.0), ..UvTransform::default() },
            ..Material::default()
        };
        let image = render(&ctx, &scene_with(scaled, OptionalAttributes::default()), ViewMode::Albedo);
        assert!(
            close(&at(&image, 0.3), [0, 255, 0], 0),
            "{backend}: the transform moved the lookup: {:?}",
            at(&image, 0.3)
        );
        // The second UV set, mirrored in u, chosen for the diffuse texture.
        let second = Material { diffuse_uv: UvTransform { set: 1, ..UvTransform::default() }, ..Material::default() };
        let second_set = OptionalAttributes { uv1: Some(flipped_u.clone()), colors: None };
        let image = render(&ctx, &scene_with(second, second_set), ViewMode::Albedo);
        assert!(close(&at(&image, 0.3), [0, 255, 0], 0), "{backend}: TEXCOORD_1 is read: {:?}", at(&image, 0.3));
        // Vertex colours multiply the base colour.
        let tint = OptionalAttributes { uv1: None, colors: Some(vec![glam::Vec4::new(0.5, 1.0, 1.0, 1.0); n]) };
        let image = render(&ctx, &scene_with(Material::default(), tint), ViewMode::Albedo);
        let expected = encode_srgb8(Vec3::new(0.5, 0.0, 0.0));
        assert!(
            close(&at(&image, 0.3), expected, 1),
            "{backend}: COLOR_0 tints: {:?} vs {expected:?}",
            at(&image, 0.3)
        );
    }
}

#[test]
fn unlit_materials_show_their_base_colour_under_every_path_and_model() {
    use relief_core::ShadingModel;
    use relief_render::{NormalPath, Pipeline};
    // A strong coloured light, ambient and emission that an unlit material must all ignore.
    let base = Vec3::new(0.8, 0.25, 0.1);
    let light = Light::point(Vec3::new(0.5, 0.5, 2.0), Vec3::new(0.2, 1.0, 3.0)).with_ambient(0.3);
    let scene_with = |unlit: bool, shading: ShadingModel| Scene {
        meshes: vec![primitives::quad(2.0, 2.0).into()],
        materials: vec![Material {
            diffuse: base,
            emissive: Vec3::new(0.0, 0.5, 0.0),
            shading,
            unlit,
            ..Material::default()
        }],
        objects: vec![Object::new(0, 0, Mat4::IDENTITY)],
        lights: vec![light],
        camera: ortho_camera(),
        ..Scene::default()
    };
    let expected = encode_srgb8(base);
    for (backend, ctx) in common::contexts() {
        for (pipeline, path) in [
            (Pipeline::Forward, NormalPath::TangentSpace),
            (Pipeline::Forward, NormalPath::WorldSpace),
            (Pipeline::Deferred, NormalPath::WorldSpace),
        ] {
            for (model, forced) in [
                (ShadingModel::BlinnPhong, None),
                (ShadingModel::Pbr, None),
                (ShadingModel::Phong, Some(ShadingModel::Pbr)),
            ] {
                let options = FrameOptions {
                    pipeline,
                    normal_path: path,
                    shading_override: forced,
                    clear_color: Vec3::ZERO,
                    ..FrameOptions::default()
                };
                let draw = |scene: &Scene| render_with(&ctx, scene, &options);
                let what = format!("{backend} {pipeline:?} {path:?} {model:?} forced {forced:?}");
                let unlit = draw(&scene_with(true, model));
                let wrong = unlit.pixels().filter(|p| !close(p, expected, 1)).count();
                assert_eq!(wrong, 0, "{what}: every pixel is the base colour {expected:?}");
                // The same material lit is visibly different, so the check above can fail.
                let lit = draw(&scene_with(false, model));
                let p = lit.get_pixel(SIZE / 2, SIZE / 2);
                assert!(!close(p, expected, 8), "{what}: lit {p:?} vs unlit {expected:?}");
            }
        }
    }
}

#[test]
fn a_texture_that_brings_its_mip_chain_is_drawn_with_it() {
    use relief_core::material::UvTransform;
    use relief_core::texture::MipLevel;
    // White at full size; the chain it carries is black, which only minification can show.
    let mut texture = Texture::new(64, 64, vec![255; 64 * 64 * 4], ColorSpace::Srgb).unwrap();
    let built = texture.mip_chain();
    texture.mips = built
        .iter()
        .map(|l| MipLevel { width: l.width, height: l.height, rgba8: [0, 0, 0, 255].repeat(l.rgba8.len() / 4) })
        .collect();
    assert!(texture.has_mips());
    let scene_with = |texture: Texture| Scene {
        meshes: vec![primitives::quad(2.0, 2.0).into()],
        textures: vec![texture.into()],
        materials: vec![Material {
            diffuse_texture: Some(0),
            // 16 repeats over 64 pixels: about 4 pixels a repeat of 64 texels, mip level 4.
            diffuse_uv: UvTransform { scale: glam::Vec2::splat(16.0), ..UvTransform::default() },
            unlit: true,
            ..Material::default()
        }],
        objects: vec![Object::new(0, 0, Mat4::IDENTITY)],
        camera: ortho_camera(),
        ..Scene::default()
    };
    let without = Texture { mips: Vec::new(), ..texture.clone() };
    for (backend, ctx) in common::contexts() {
        let carried = render(&ctx, &scene_with(texture.clone()), ViewMode::Shaded);
        let rebuilt = render(&ctx, &scene_with(without.clone()), ViewMode::Shaded);
        let (c, r) = (carried.get_pixel(SIZE / 2, SIZE / 2), rebuilt.get_pixel(SIZE / 2, SIZE / 2));
        assert!(c[0] < 40, "{backend}: the carried black chain is sampled ({c:?})");
        assert!(r[0] > 215, "{backend}: a chain built from the white image is white ({r:?})");
    }
}
