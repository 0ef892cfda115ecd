//! The GPU image against the CPU mirror of the shading equations (relief_core::shading), pixel by
//! pixel, on scenes where every pixel's surface point is known analytically.

#![allow(clippy::unwrap_used)]

mod common;

use glam::{Mat4, Quat, Vec2, Vec3, Vec4};
use relief_core::colour;
use relief_core::scene::{Object, Scene};
use relief_core::shading::{self, Surface};
use relief_core::texture::{ColorSpace, Filter, Texture};
use relief_core::{
    Attenuation, Camera, Light, LightKind, Material, NormalMapMode, Projection, ShadingModel, heightmap, primitives,
};
use relief_render::{
    FrameOptions, GpuContext, NormalPath, OffscreenTarget, Pipeline, RenderTarget, Renderer, ViewMode,
};

const SIZE: u32 = 128;

fn diffuse_texture(filter: Filter) -> Texture {
    diffuse_texture_sized(filter, (SIZE, SIZE))
}

/// The diffuse pattern at `w`×`h` texels (at [`SIZE`]² one level a texel along each axis).
fn diffuse_texture_sized(filter: Filter, (w, h): (u32, u32)) -> Texture {
    let mut rgba = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let (x, y) = (x * SIZE / w, y * SIZE / h);
            rgba.extend_from_slice(&[(40 + x) as u8, (60 + y) as u8, (200 - (x + y) / 2) as u8, 255]);
        }
    }
    let mut t = Texture::new(w, h, rgba, ColorSpace::Srgb).unwrap();
    t.filter = filter;
    t.mipmaps = false;
    t
}

/// A smooth, known pattern of tangent-space normals (both tilts, both signs).
fn normal_texture(filter: Filter) -> Texture {
    normal_texture_sized(filter, (SIZE, SIZE))
}

fn normal_texture_sized(filter: Filter, (w, h): (u32, u32)) -> Texture {
    let mut rgba = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = (x as f32 / w as f32, y as f32 / h as f32);
            let n = Vec3::new(
                0.6 * (fx * std::f32::consts::TAU * 2.0).sin(),
                0.5 * (fy * std::f32::consts::TAU * 1.5).cos(),
                1.0,
            )
            .normalize();
            rgba.extend_from_slice(&heightmap::encode_normal_rgba8(n));
        }
    }
    let mut t = Texture::new(w, h, rgba, ColorSpace::Linear).unwrap();
    t.filter = filter;
    t.mipmaps = false;
    t
}

fn lights() -> Vec<Light> {
    vec![
        Light {
            kind: LightKind::Point {
                position: Vec3::new(0.5, 0.4, 1.2),
                attenuation: Attenuation { constant: 1.0, linear: 0.3, quadratic: 0.2 },
            },
            color: Vec3::new(1.0, 0.9, 0.8),
            ambient: 0.05,
            range: None,
        },
        Light {
            kind: LightKind::Point {
                position: Vec3::new(-0.9, -0.5, 0.7),
                attenuation: Attenuation { constant: 0.8, linear: 0.0, quadratic: 0.6 },
            },
            color: Vec3::new(0.9, 0.2, 0.1),
            ambient: 0.0,
            range: None,
        },
        Light {
            kind: LightKind::Directional { direction: Vec3::new(-0.4, -0.6, -1.0).normalize() },
            color: Vec3::new(0.1, 0.2, 0.5),
            ambient: 0.03,
            range: None,
        },
        Light {
            kind: LightKind::Spot {
                position: Vec3::new(0.0, 1.0, 1.5),
                direction: Vec3::new(0.0, -0.6, -1.0).normalize(),
                attenuation: Attenuation::NONE,
                inner_angle: 0.25,
                outer_angle: 0.45,
            },
            color: Vec3::new(0.2, 0.5, 0.2),
            ambient: 0.0,
            range: None,
        },
    ]
}

fn material() -> Material {
    Material {
        diffuse: Vec3::new(0.9, 1.0, 0.95),
        ambient: Vec3::ONE,
        specular: Vec3::new(0.6, 0.6, 0.5),
        emissive: Vec3::new(0.01, 0.0, 0.02),
        shininess: 20.0,
        diffuse_texture: Some(0),
        normal_texture: Some(1),
        normal_mode: NormalMapMode::TangentSpace,
        ..Material::default()
    }
}

fn scene(filter: Filter, world_from_local: Mat4, camera: Camera) -> Scene {
    Scene {
        meshes: vec![primitives::quad(2.0, 2.0).into()],
        textures: vec![diffuse_texture(filter).into(), normal_texture(filter).into()],
        materials: vec![material()],
        objects: vec![Object::new(0, 0, world_from_local)],
        lights: lights(),
        camera,
    }
}

/// An orthographic camera whose view is exactly the 2×2 quad at the origin.
fn ortho_camera() -> Camera {
    Camera {
        position: Vec3::new(0.0, 0.0, 3.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        projection: Projection::Orthographic { height: 2.0, near: 0.1, far: 10.0 },
    }
}

/// The world position and UV that pixel (x, y)'s centre sees on the quad under [`ortho_camera`].
fn ortho_point(x: u32, y: u32) -> (Vec3, Vec2) {
    let uv = Vec2::new((x as f32 + 0.5) / SIZE as f32, (y as f32 + 0.5) / SIZE as f32);
    (Vec3::new(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0), uv)
}

/// What the CPU mirror says the pixel at a surface point with texture coordinate `uv` is.
fn expected(
    scene: &Scene,
    position: Vec3,
    uv: Vec2,
    model: ShadingModel,
    sample: fn(&Texture, Vec2) -> Vec4,
) -> [u8; 3] {
    let object = &scene.objects[0];
    let mesh = &scene.meshes[0];
    let material = &scene.materials[0];
    let linear = glam::Mat3::from_mat4(object.world_from_local);
    let n_world = (linear.inverse().transpose() * mesh.normals[0]).normalize();
    let t_world = (linear * mesh.tangents[0].truncate()).extend(mesh.tangents[0].w);
    let texel = sample(&scene.textures[1], uv).truncate();
    let n = shading::tbn(n_world, t_world)
        * shading::decode_tangent_normal(texel, material.normal_scale, material.normal_green_down);
    let albedo = sample(&scene.textures[0], uv).truncate() * material.diffuse;
    let surface = Surface { position, normal: n.normalize(), albedo };
    colour::encode_srgb8(shading::shade(&surface, material, model, scene.camera.eye(), &scene.lights).color())
}

fn cases() -> Vec<(NormalPath, ShadingModel, (Pipeline, bool))> {
    let mut out = Vec::new();
    for path in [NormalPath::TangentSpace, NormalPath::WorldSpace] {
        for model in [ShadingModel::BlinnPhong, ShadingModel::Phong, ShadingModel::Pbr] {
            for mode in MODES {
                out.push((path, model, mode));
            }
        }
    }
    out
}

/// Every way the renderer can light a pixel: forward with all lights, forward+ (clustered), and
/// deferred (clustered), so each is held to the same equations.
const MODES: [(Pipeline, bool); 3] =
    [(Pipeline::Forward, false), (Pipeline::Forward, true), (Pipeline::Deferred, true)];

fn render(ctx: &GpuContext, scene: &Scene, path: NormalPath, model: ShadingModel) -> image::RgbaImage {
    render_mode(ctx, scene, path, model, MODES[0])
}

fn render_mode(
    ctx: &GpuContext,
    scene: &Scene,
    path: NormalPath,
    model: ShadingModel,
    (pipeline, culling): (Pipeline, bool),
) -> image::RgbaImage {
    let target = OffscreenTarget::new(ctx, SIZE, SIZE, 1).unwrap();
    let mut renderer = Renderer::new(ctx, target.format(), target.sample_count());
    let mut gpu = renderer.upload(ctx, scene).unwrap();
    let options = FrameOptions {
        pipeline,
        culling,
        normal_path: path,
        view: ViewMode::Shaded,
        shading_override: Some(model),
        clear_color: Vec3::ZERO,
        time: 0.0,
    };
    renderer.render(ctx, &mut gpu, scene, &target, &options).unwrap();
    target.read_rgba8(ctx).unwrap()
}

struct Comparison {
    compared: usize,
    max_diff: u8,
    worst: (u32, u32),
}

fn compare(image: &image::RgbaImage, mut expect: impl FnMut(u32, u32) -> Option<[u8; 3]>) -> Comparison {
    let mut c = Comparison { compared: 0, max_diff: 0, worst: (0, 0) };
    for (x, y, p) in image.enumerate_pixels() {
        let Some(e) = expect(x, y) else { continue };
        c.compared += 1;
        let d = (0..3).map(|i| p[i].abs_diff(e[i])).max().unwrap();
        if d > c.max_diff {
            c.max_diff = d;
            c.worst = (x, y);
        }
    }
    c
}

/// Under an orthographic camera every ray has the same direction, so a flat, untextured quad lit
/// along that direction by a directional light has its Blinn-Phong highlight at full strength at
/// every pixel: n = l = v = h. An analytic value, not the mirror (which shares the eye's definition
/// with the shaders): a view vector taken from the camera's position instead tilts by up to 25° at
/// the quad's corners and halves the highlight there.
#[test]
fn orthographic_highlight_uses_the_one_view_direction() {
    let mut scene = scene(Filter::Nearest, Mat4::IDENTITY, ortho_camera());
    let material = Material {
        diffuse: Vec3::splat(0.3),
        ambient: Vec3::ZERO,
        specular: Vec3::splat(0.4),
        emissive: Vec3::ZERO,
        shininess: 40.0,
        diffuse_texture: None,
        normal_texture: None,
        ..Material::default()
    };
    scene.materials = vec![material];
    scene.textures.clear();
    scene.lights = vec![Light {
        kind: LightKind::Directional { direction: Vec3::NEG_Z },
        color: Vec3::ONE,
        ambient: 0.0,
        range: None,
    }];
    let full = colour::encode_srgb8(Vec3::splat(0.3 + 0.4));
    for (backend, ctx) in common::contexts() {
        for path in [NormalPath::TangentSpace, NormalPath::WorldSpace] {
            for mode in MODES {
                let image = render_mode(&ctx, &scene, path, ShadingModel::BlinnPhong, mode);
                let c = compare(&image, |_, _| Some(full));
                assert!(
                    c.max_diff <= 1,
                    "{backend} {path:?} {mode:?}: pixel {:?} differs from the full highlight {full:?} by {}",
                    c.worst,
                    c.max_diff
                );
            }
        }
    }
}

#[test]
fn orthographic_quad_matches_the_equations_at_every_pixel() {
    // The quad fills the target exactly and its textures have one texel per pixel, so each pixel
    // centre is a texel centre with a known UV and world position.
    let camera = ortho_camera();
    let scene = scene(Filter::Nearest, Mat4::IDENTITY, camera);
    for (backend, ctx) in common::contexts() {
        for (path, model, mode) in cases() {
            {
                let image = render_mode(&ctx, &scene, path, model, mode);
                let c = compare(&image, |x, y| {
                    let (position, uv) = ortho_point(x, y);
                    Some(expected(&scene, position, uv, model, shading::sample_nearest))
                });
                eprintln!(
                    "ortho {backend} {path:?} {model:?} {mode:?}: {} pixels, max diff {} at {:?}",
                    c.compared, c.max_diff, c.worst
                );
                assert_eq!(c.compared, (SIZE * SIZE) as usize);
                assert!(
                    c.max_diff <= 2,
                    "{backend} {path:?} {model:?}: pixel {:?} differs by {} levels",
                    c.worst,
                    c.max_diff
                );
            }
        }
    }
}

#[test]
fn rotated_scaled_quad_in_perspective_matches_the_equations() {
    let world_from_local = Mat4::from_scale_rotation_translation(
        Vec3::new(1.5, 0.8, 1.0),
        Quat::from_rotation_y(0.5) * Quat::from_rotation_x(-0.35) * Quat::from_rotation_z(0.2),
        Vec3::new(0.1, -0.05, 0.0),
    );
    let camera = Camera {
        position: Vec3::new(0.4, 0.3, 3.2),
        target: Vec3::ZERO,
        up: Vec3::Y,
        projection: Projection::Perspective { fov_y: 50f32.to_radians(), near: 0.1, far: 20.0 },
    };
    let scene = scene(Filter::Linear, world_from_local, camera);
    let world_from_clip = camera.clip_from_world(1.0).inverse();
    let local_from_world = world_from_local.inverse();
    let plane_normal = (glam::Mat3::from_mat4(world_from_local).inverse().transpose() * Vec3::Z).normalize();
    let plane_point = world_from_local.transform_point3(Vec3::ZERO);
    for (backend, ctx) in common::contexts() {
        for path in [NormalPath::TangentSpace, NormalPath::WorldSpace] {
            let model = ShadingModel::BlinnPhong;
            let image = render(&ctx, &scene, path, model);
            let c = compare(&image, |x, y| {
                // Cast the pixel centre's ray onto the quad's plane.
                let ndc =
                    Vec2::new((x as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0, 1.0 - (y as f32 + 0.5) / SIZE as f32 * 2.0);
                let near = world_from_clip.project_point3(ndc.extend(0.0));
                let far = world_from_clip.project_point3(ndc.extend(1.0));
                let dir = far - near;
                let t = (plane_point - near).dot(plane_normal) / dir.dot(plane_normal);
                let position = near + dir * t;
                let local = local_from_world.transform_point3(position);
                // Skip pixels the quad's edge cuts (partial coverage) and the last texel of each
                // edge (where repeat-wrapping blends in the opposite side).
                let margin = 2.5 / SIZE as f32 * 2.0;
                if local.x.abs() > 1.0 - margin || local.y.abs() > 1.0 - margin {
                    return None;
                }
                let uv = Vec2::new(local.x * 0.5 + 0.5, 0.5 - local.y * 0.5);
                Some(expected(&scene, position, uv, model, shading::sample_bilinear))
            });
            eprintln!(
                "perspective {backend} {path:?}: {} pixels, max diff {} at {:?}",
                c.compared, c.max_diff, c.worst
            );
            assert!(c.compared > 3000, "the quad covers a good part of the image ({} pixels)", c.compared);
            // Looser than the orthographic case: bilinear filtering on GPUs uses fixed-point weights
            // (8 bits on llvmpipe), and perspective-correct UVs differ from the ray cast in the last
            // float bits, so texels are blended slightly differently.
            assert!(c.max_diff <= 4, "{backend} {path:?}: pixel {:?} differs by {} levels", c.worst, c.max_diff);
        }
    }
}

#[test]
fn both_normal_paths_draw_the_demo_alike() {
    let scene =
        relief_core::demo::demo_scene(&relief_core::demo::DemoOptions { extra_lights: 11, ..Default::default() });
    for (backend, ctx) in common::contexts() {
        let target = OffscreenTarget::new(&ctx, 320, 180, 1).unwrap();
        let mut renderer = Renderer::new(&ctx, target.format(), 1);
        let mut gpu = renderer.upload(&ctx, &scene).unwrap();
        let mut images = Vec::new();
        for path in [NormalPath::TangentSpace, NormalPath::WorldSpace] {
            let options = FrameOptions { normal_path: path, ..FrameOptions::default() };
            renderer.render(&ctx, &mut gpu, &scene, &target, &options).unwrap();
            images.push(target.read_rgba8(&ctx).unwrap());
        }
        let (mut max, mut over) = (0u8, 0usize);
        for (a, b) in images[0].pixels().zip(images[1].pixels()) {
            let d = (0..3).map(|i| a[i].abs_diff(b[i])).max().unwrap();
            max = max.max(d);
            over += usize::from(d > 2);
        }
        eprintln!("{backend}: tangent vs world path, 12 lights: max diff {max}, {over} pixels over 2 levels");
        // Cube faces are flat, so the tangent frame is constant per face and both paths solve the
        // same equations; only rounding differs.
        assert!(max <= 3, "{backend}: paths differ by up to {max} levels");
    }
}

#[test]
fn normal_view_writes_the_mapped_world_normal() {
    let camera = ortho_camera();
    let scene = scene(Filter::Nearest, Mat4::IDENTITY, camera);
    for (backend, ctx) in common::contexts() {
        let target = OffscreenTarget::new(&ctx, SIZE, SIZE, 1).unwrap();
        let mut renderer = Renderer::new(&ctx, target.format(), 1);
        let mut gpu = renderer.upload(&ctx, &scene).unwrap();
        for path in [NormalPath::TangentSpace, NormalPath::WorldSpace] {
            let options = FrameOptions { normal_path: path, view: ViewMode::Normals, ..FrameOptions::default() };
            renderer.render(&ctx, &mut gpu, &scene, &target, &options).unwrap();
            let image = target.read_rgba8(&ctx).unwrap();
            let c = compare(&image, |x, y| {
                // An identity quad's tangent frame is the world axes, so the stored colour is the
                // texel itself (up to the decode's renormalisation).
                let n = heightmap::decode_normal_rgba8(scene.textures[1].texel(x, y));
                Some([0, 1, 2].map(|i| ((n[i] * 0.5 + 0.5) * 255.0).round() as u8))
            });
            assert!(c.max_diff <= 1, "{backend} {path:?}: normal view off by {} at {:?}", c.max_diff, c.worst);
        }
    }
}

#[test]
fn the_comparison_catches_flipped_green_and_the_thesis_gamma() {
    // Proof that the per-pixel comparison above has teeth: the two classic mistakes the thesis makes
    // (or invites) must push pixels far beyond the 2-level tolerance.
    let camera = ortho_camera();
    let scene = scene(Filter::Nearest, Mat4::IDENTITY, camera);
    let mut flipped = scene.clone();
    flipped.materials[0].normal_green_down = true;
    let (_, ctx) = common::contexts().swap_remove(0);
    let image = render(&ctx, &scene, NormalPath::TangentSpace, ShadingModel::BlinnPhong);
    let green = compare(&image, |x, y| {
        let (p, uv) = ortho_point(x, y);
        Some(expected(&flipped, p, uv, ShadingModel::BlinnPhong, shading::sample_nearest))
    });
    assert!(green.max_diff > 10, "a flipped green channel must be visible (max diff {})", green.max_diff);
    // The thesis's gamma: the texture's stored codes raised to 1/2.2, the result written unencoded.
    let mut thesis = scene.clone();
    let diffuse = std::sync::Arc::make_mut(&mut thesis.textures[0]);
    diffuse.color_space = ColorSpace::Linear;
    for (i, c) in diffuse.rgba8.iter_mut().enumerate() {
        if i % 4 != 3 {
            *c = ((*c as f32 / 255.0).powf(1.0 / 2.2) * 255.0).round() as u8;
        }
    }
    let gamma = compare(&image, |x, y| {
        let (p, uv) = ortho_point(x, y);
        let srgb = expected(&thesis, p, uv, ShadingModel::BlinnPhong, shading::sample_nearest);
        Some(srgb.map(|c| (colour::srgb_to_linear(c as f32 / 255.0) * 255.0).round() as u8))
    });
    assert!(gamma.max_diff > 10, "a wrong transfer function must be visible (max diff {})", gamma.max_diff);
}

/// Sixteen small coloured point lights on a ring `scale` wide over the quad.
fn ring_of_lights(scale: f32) -> Vec<Light> {
    (0..16)
        .map(|i| {
            let a = i as f32 / 16.0 * std::f32::consts::TAU;
            let color = Vec3::new(0.5 + 0.5 * a.cos(), 0.5 + 0.5 * (a + 2.0).cos(), 0.5 + 0.5 * (a + 4.0).cos()) * 0.08;
            Light {
                kind: LightKind::Point {
                    position: Vec3::new(1.2 * scale * a.cos(), 1.2 * a.sin(), 0.4 + 0.05 * i as f32),
                    attenuation: Attenuation { constant: 1.0, linear: 0.2, quadratic: 0.4 },
                },
                color,
                ambient: 0.002,
                range: None,
            }
        })
        .collect()
}

#[test]
fn twenty_lights_in_one_pass_match_the_equations() {
    // More lights than the tangent path interpolates (8), so its per-fragment fallback is checked too.
    let camera = ortho_camera();
    let mut scene = scene(Filter::Nearest, Mat4::IDENTITY, camera);
    scene.lights.extend(ring_of_lights(1.0));
    assert_eq!(scene.lights.len(), 20);
    for (backend, ctx) in common::contexts() {
        for path in [NormalPath::TangentSpace, NormalPath::WorldSpace] {
            let image = render(&ctx, &scene, path, ShadingModel::BlinnPhong);
            let c = compare(&image, |x, y| {
                let (position, uv) = ortho_point(x, y);
                Some(expected(&scene, position, uv, ShadingModel::BlinnPhong, shading::sample_nearest))
            });
            assert!(c.max_diff <= 2, "{backend} {path:?}: pixel {:?} differs by {} levels", c.worst, c.max_diff);
        }
    }
}

#[test]
fn metallic_roughness_materials_match_the_equations() {
    // Authored for PBR: drawn with it, and converted to Blinn-Phong when that is forced.
    let camera = ortho_camera();
    let mut scene = scene(Filter::Nearest, Mat4::IDENTITY, camera);
    scene.materials[0] =
        Material { shading: ShadingModel::Pbr, metallic: 0.6, roughness: 0.35, ..scene.materials[0].clone() };
    for (backend, ctx) in common::contexts() {
        for model in [ShadingModel::Pbr, ShadingModel::BlinnPhong] {
            for mode in MODES {
                let image = render_mode(&ctx, &scene, NormalPath::WorldSpace, model, mode);
                let c = compare(&image, |x, y| {
                    let (position, uv) = ortho_point(x, y);
                    Some(expected(&scene, position, uv, model, shading::sample_nearest))
                });
                eprintln!("pbr-authored {backend} {model:?} {mode:?}: max diff {} at {:?}", c.max_diff, c.worst);
                // The G-buffer keeps the base colour at 8-bit sRGB; metals tint their highlights with
                // it (F0), which moves a highlight pixel by up to one level more than forward.
                let tolerance = if mode.0 == Pipeline::Deferred { 3 } else { 2 };
                assert!(
                    c.max_diff <= tolerance,
                    "{backend} {model:?} {mode:?}: pixel {:?} differs by {}",
                    c.worst,
                    c.max_diff
                );
            }
        }
    }
}

/// The orthographic case at the size users render at (the default 1920×1080), one texel a pixel,
/// with the four lights and with twenty, on every lighting path, and once with every default
/// option (4× MSAA, forward+, tangent-space lighting). Clustered culling at this size once lost
/// every light; this is the check on the equations that would have seen it.
#[test]
fn orthographic_quad_matches_the_equations_at_the_default_size() {
    let size = (1920u32, 1080u32);
    let aspect = size.0 as f32 / size.1 as f32;
    let camera =
        Camera { projection: Projection::Orthographic { height: 2.0, near: 0.1, far: 10.0 }, ..ortho_camera() };
    let mut base = scene(Filter::Nearest, Mat4::IDENTITY, camera);
    base.meshes = vec![primitives::quad(2.0 * aspect, 2.0).into()];
    base.textures =
        vec![diffuse_texture_sized(Filter::Nearest, size).into(), normal_texture_sized(Filter::Nearest, size).into()];
    let mut many = base.clone();
    many.lights.extend(ring_of_lights(aspect));
    let mut one = base.clone();
    one.lights.truncate(1);
    let point = |x: u32, y: u32| {
        let uv = Vec2::new((x as f32 + 0.5) / size.0 as f32, (y as f32 + 0.5) / size.1 as f32);
        (Vec3::new((uv.x * 2.0 - 1.0) * aspect, 1.0 - uv.y * 2.0, 0.0), uv)
    };
    let expected_image = |scene: &Scene, model: ShadingModel| -> Vec<[u8; 3]> {
        (0..size.0 * size.1)
            .map(|i| {
                let (position, uv) = point(i % size.0, i / size.0);
                expected(scene, position, uv, model, shading::sample_nearest)
            })
            .collect()
    };
    let mut cases: Vec<(&str, &Scene, ShadingModel)> =
        [ShadingModel::BlinnPhong, ShadingModel::Phong, ShadingModel::Pbr].map(|m| ("4 lights", &base, m)).to_vec();
    cases.push(("1 light", &one, ShadingModel::BlinnPhong));
    cases.push(("20 lights", &many, ShadingModel::BlinnPhong));
    let contexts = common::contexts();
    for (label, scene, model) in cases {
        let expect = expected_image(scene, model);
        let lit = expect.iter().filter(|p| p.iter().any(|&c| c > 100)).count();
        assert!(lit > expect.len() / 4, "{label}: the lights reach most of the quad ({lit} bright pixels)");
        for (backend, ctx) in &contexts {
            let mut runs: Vec<(String, FrameOptions, u32)> = Vec::new();
            for path in [NormalPath::TangentSpace, NormalPath::WorldSpace] {
                for (pipeline, culling) in MODES {
                    let options = FrameOptions {
                        pipeline,
                        culling,
                        normal_path: path,
                        shading_override: Some(model),
                        clear_color: Vec3::ZERO,
                        ..FrameOptions::default()
                    };
                    runs.push((format!("{path:?} {pipeline:?} culling {culling}"), options, 1));
                }
            }
            if model == ShadingModel::BlinnPhong {
                runs.push(("every default option, 4× MSAA".into(), FrameOptions::default(), 4));
            }
            for (what, options, msaa) in runs {
                let target = OffscreenTarget::new(ctx, size.0, size.1, msaa).unwrap();
                let mut renderer = Renderer::new(ctx, target.format(), msaa);
                let mut gpu = renderer.upload(ctx, scene).unwrap();
                renderer.render(ctx, &mut gpu, scene, &target, &options).unwrap();
                let image = target.read_rgba8(ctx).unwrap();
                let c = compare(&image, |x, y| Some(expect[(y * size.0 + x) as usize]));
                eprintln!("1920×1080 {backend} {label} {model:?} {what}: max diff {} at {:?}", c.max_diff, c.worst);
                assert_eq!(c.compared, (size.0 * size.1) as usize);
                assert!(
                    c.max_diff <= 2,
                    "{backend} {label} {model:?} {what}: pixel {:?} differs from the equations by {} levels",
                    c.worst,
                    c.max_diff
                );
            }
        }
    }
}
