//! Surface detail on the GPU (issue 13): two-channel normal maps against three-channel ones, bump
//! mapping against normal mapping by a map made from the same heights, and parallax occlusion
//! against the same relief as displaced geometry. Every comparison runs in forward and deferred
//! frames and on both normal-mapping paths, on each backend present.

#![allow(clippy::unwrap_used)]

mod common;

use glam::{Mat4, Vec2, Vec3, Vec4};
use relief_core::displacement::{ScreenMeasure, subdivide_to_screen};
use relief_core::heightmap::{self, HeightField, NormalFilter};
use relief_core::scene::{Object, Scene};
use relief_core::shading::sample_bilinear;
use relief_core::texture::{ColorSpace, Filter, Texture};
use relief_core::{Camera, Light, Material, Mesh, NormalMapMode, Projection, SurfaceDetail, normals, primitives};
use relief_render::{FrameOptions, GpuContext, NormalPath, OffscreenTarget, Pipeline, RenderTarget, Renderer};

const SIZE: u32 = 128;
/// Texels of the relief textures along each side.
const TEXELS: u32 = 128;

/// Every frame kind a surface method must work in.
const FRAMES: [(Pipeline, NormalPath); 3] = [
    (Pipeline::Forward, NormalPath::TangentSpace),
    (Pipeline::Forward, NormalPath::WorldSpace),
    (Pipeline::Deferred, NormalPath::WorldSpace),
];

/// A smooth relief with slopes in every direction: two crossed sine ridges and a dome, in 0..1.
fn relief() -> HeightField {
    let tau = std::f32::consts::TAU;
    HeightField::new(TEXELS, TEXELS, |x, row| {
        let (u, v) = ((x as f32 + 0.5) / TEXELS as f32, (row as f32 + 0.5) / TEXELS as f32);
        let ridges = 0.25 * (tau * 2.0 * u).sin() * (tau * 1.5 * v).cos();
        let dome = 0.25 * (1.0 - ((u - 0.5).powi(2) + (v - 0.5).powi(2)) * 4.0).max(0.0);
        0.5 + ridges + dome - 0.125
    })
}

fn linear_texture(rgba: Vec<u8>) -> Texture {
    let mut t = Texture::new(TEXELS, TEXELS, rgba, ColorSpace::Linear).unwrap();
    t.filter = Filter::Linear;
    t.mipmaps = false;
    t
}

fn height_texture(h: &HeightField) -> Texture {
    linear_texture(h.data.iter().flat_map(|&v| [(v.clamp(0.0, 1.0) * 255.0).round() as u8, 0, 0, 255]).collect())
}

fn front_camera() -> Camera {
    Camera {
        position: Vec3::new(0.0, 0.0, 3.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        projection: Projection::Orthographic { height: 2.0, near: 0.1, far: 10.0 },
    }
}

/// A light off to the upper left, close enough that its direction changes across the quad, and a
/// Blinn-Phong material whose highlight reacts to the normal strongly.
fn quad_scene(material: Material, textures: Vec<Texture>, camera: Camera) -> Scene {
    Scene {
        meshes: vec![primitives::quad(2.0, 2.0).into()],
        textures: textures.into_iter().map(Into::into).collect(),
        materials: vec![Material {
            diffuse: Vec3::splat(0.7),
            specular: Vec3::splat(0.4),
            shininess: 24.0,
            ..material
        }],
        objects: vec![Object::new(0, 0, Mat4::IDENTITY)],
        lights: vec![Light::point(Vec3::new(-1.2, 1.0, 1.5), Vec3::ONE)],
        camera,
    }
}

fn render(ctx: &GpuContext, scene: &Scene, pipeline: Pipeline, normal_path: NormalPath) -> image::RgbaImage {
    let target = OffscreenTarget::new(ctx, SIZE, SIZE, 1).unwrap();
    let mut renderer = Renderer::new(ctx, target.format(), 1);
    let mut gpu = renderer.upload(ctx, scene).unwrap();
    let options = FrameOptions { pipeline, normal_path, clear_color: Vec3::ZERO, ..FrameOptions::default() };
    renderer.render(ctx, &mut gpu, scene, &target, &options).unwrap();
    target.read_rgba8(ctx).unwrap()
}

/// Mean and largest absolute difference over the RGB channels of the pixels inside `inset` of the
/// border, in 8-bit levels.
fn difference(a: &image::RgbaImage, b: &image::RgbaImage, inset: u32) -> (f32, u8) {
    let (mut sum, mut max, mut n) = (0u64, 0u8, 0u64);
    for y in inset..SIZE - inset {
        for x in inset..SIZE - inset {
            let (p, q) = (a.get_pixel(x, y), b.get_pixel(x, y));
            for c in 0..3 {
                let d = p[c].abs_diff(q[c]);
                sum += u64::from(d);
                max = max.max(d);
                n += 1;
            }
        }
    }
    (sum as f32 / n as f32, max)
}

fn save_on_failure(name: &str, images: &[&image::RgbaImage]) {
    for (i, image) in images.iter().enumerate() {
        let _ = image.save(common::artifact_dir().join(format!("{name}-{i}.png")));
    }
}

#[test]
fn a_two_channel_normal_map_renders_as_the_three_channel_one() {
    let h = relief();
    let rgb = heightmap::normal_map_rgba8(&h, 6.0, NormalFilter::CentralDifference);
    // BC5 keeps red and green; what a decoder gives for blue varies (0 here, the worst case for a
    // renderer that reads it anyway).
    let rg: Vec<u8> = rgb.chunks_exact(4).flat_map(|c| [c[0], c[1], 0, 255]).collect();
    let mapped = Material { normal_texture: Some(0), normal_mode: NormalMapMode::TangentSpace, ..Material::default() };
    let three = quad_scene(mapped.clone(), vec![linear_texture(rgb)], front_camera());
    let two = quad_scene(
        Material { normal_two_channel: true, ..mapped.clone() },
        vec![linear_texture(rg.clone())],
        front_camera(),
    );
    // The same blue-less texels read as three channels: what the flag prevents.
    let misread = quad_scene(mapped, vec![linear_texture(rg)], front_camera());
    let flat = quad_scene(Material::default(), vec![], front_camera());
    for (backend, ctx) in common::contexts() {
        for (pipeline, path) in FRAMES {
            let [a, b, wrong, plain] = [&three, &two, &misread, &flat].map(|s| render(&ctx, s, pipeline, path));
            let (mean, max) = difference(&a, &b, 0);
            let (relief_mean, _) = difference(&a, &plain, 0);
            let (wrong_mean, _) = difference(&a, &wrong, 0);
            eprintln!(
                "{backend:?} {pipeline:?} {path:?}: two vs three channels mean {mean:.3} max {max}; \
                 the relief itself {relief_mean:.2}; misread {wrong_mean:.2}"
            );
            // The rebuilt z differs from the stored one by the quantisation of 8-bit x, y and z
            // (under 1/127 each), a level or two of output: any decode mistake costs tens.
            let ok = mean < 0.5 && max <= 3 && relief_mean > 5.0 && wrong_mean > 5.0;
            if !ok {
                save_on_failure(&format!("two-channel-{backend:?}-{pipeline:?}-{path:?}"), &[&a, &b, &wrong]);
            }
            assert!(
                ok,
                "{backend:?} {pipeline:?} {path:?}: mean {mean}, max {max}, relief {relief_mean}, misread {wrong_mean}"
            );
        }
    }
}

#[test]
fn bump_mapping_agrees_with_normal_mapping_by_a_map_of_the_same_heights() {
    // The quad is 2 units wide and the texture TEXELS texels, so a texel is 2 / TEXELS units, and a
    // normal map made with `strength` (height units per texel) shows the relief whose white is
    // strength · 2 / TEXELS units above black: the height_scale that bump mapping must be given.
    let strength = 8.0;
    let height_scale = strength * 2.0 / TEXELS as f32;
    let h = relief();
    // Heights quantised as the 8-bit texture holds them, so both methods see the same field.
    let stored =
        HeightField { data: h.data.iter().map(|v| (v.clamp(0.0, 1.0) * 255.0).round() / 255.0).collect(), ..h };
    let normals = heightmap::normal_map_rgba8(&stored, strength, NormalFilter::CentralDifference);
    let normal_mapped = quad_scene(
        Material { normal_texture: Some(0), normal_mode: NormalMapMode::TangentSpace, ..Material::default() },
        vec![linear_texture(normals)],
        front_camera(),
    );
    let bumped = quad_scene(
        Material { height_texture: Some(0), height_scale, surface_detail: SurfaceDetail::Bump, ..Material::default() },
        vec![height_texture(&stored)],
        front_camera(),
    );
    let flat = quad_scene(Material::default(), vec![], front_camera());
    // Half the scale: what a slope error of a factor two would give.
    let weak = quad_scene(
        Material { height_scale: height_scale * 0.5, ..bumped.materials[0].clone() },
        bumped.textures.iter().map(|t| (**t).clone()).collect(),
        front_camera(),
    );
    for (backend, ctx) in common::contexts() {
        for (pipeline, path) in FRAMES {
            let [a, b, plain, half] = [&normal_mapped, &bumped, &flat, &weak].map(|s| render(&ctx, s, pipeline, path));
            // One texel from the border the bump taps wrap around the repeating texture while
            // the normal map's stencil wraps the same way; the inset only drops the edge pixels
            // whose 2×2 derivative quads straddle the quad's silhouette.
            let (mean, max) = difference(&a, &b, 1);
            let (relief_mean, _) = difference(&a, &plain, 1);
            let (half_mean, _) = difference(&a, &half, 1);
            eprintln!(
                "{backend:?} {pipeline:?} {path:?}: bump vs normal map mean {mean:.3} max {max}; \
                 flat {relief_mean:.2}; half strength {half_mean:.2}"
            );
            // Tolerance: both compute the same central difference of the same 8-bit heights
            // (bilinear filtering commutes with a whole-texel difference), so what is left is the
            // normal map's 8-bit encoding of the normal (±1/255 per component) and its filtering
            // of normalised vectors, a level or two of output.
            let ok = mean < 1.0 && max <= 3 && relief_mean > 5.0 && half_mean > 2.0 * mean.max(0.5);
            if !ok {
                save_on_failure(&format!("bump-{backend:?}-{pipeline:?}-{path:?}"), &[&a, &b, &half]);
            }
            assert!(
                ok,
                "{backend:?} {pipeline:?} {path:?}: mean {mean}, max {max}, flat {relief_mean}, half {half_mean}"
            );
        }
    }
}

/// The 2×2 quad cut into `cells`² cells with every vertex moved along the normal by (h − 1) ·
/// `depth`, h read from `heights` as the GPU's bilinear sampler reads it: the relief that parallax
/// shows (white on the surface, black `depth` below), as real geometry, with normals from the
/// displaced triangles (relief_core::normals, no shader code).
fn displaced_grid(heights: &Texture, depth: f32, cells: u32) -> Mesh {
    let mut mesh = Mesh::default();
    for j in 0..=cells {
        for i in 0..=cells {
            let uv = Vec2::new(i as f32, j as f32) / cells as f32;
            let h = sample_bilinear(heights, uv).x;
            mesh.positions.push(Vec3::new(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, (h - 1.0) * depth));
            mesh.uvs.push(uv);
            mesh.tangents.push(Vec4::new(1.0, 0.0, 0.0, 1.0));
        }
    }
    let row = cells + 1;
    for j in 0..cells {
        for i in 0..cells {
            let a = j * row + i;
            mesh.indices.extend([a, a + row, a + 1, a + 1, a + row, a + row + 1]);
        }
    }
    mesh.normals = normals::smooth_normals(&mesh.positions, &mesh.indices);
    mesh
}

fn rgb(image: &image::RgbaImage) -> image::RgbImage {
    image::DynamicImage::ImageRgba8(image.clone()).to_rgb8()
}

fn mean_flip(reference: &image::RgbaImage, test: &image::RgbaImage) -> f32 {
    let img = |i: &image::RgbImage| nv_flip::FlipImageRgb8::with_data(i.width(), i.height(), i.as_raw());
    let error = nv_flip::flip(img(&rgb(reference)), img(&rgb(test)), nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    nv_flip::FlipPool::from_image(&error).mean()
}

#[test]
fn parallax_occlusion_matches_the_relief_as_displaced_geometry_at_a_front_view() {
    let depth = 0.15;
    let heights = height_texture(&relief());
    // A perspective camera close enough that the quad's corners are seen 29° off the normal, and
    // the quad larger than the view, so no silhouette edge is in the picture.
    let camera = Camera {
        position: Vec3::new(0.0, 0.0, 2.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        projection: Projection::Perspective { fov_y: 2.0 * 0.4f32.atan(), near: 0.1, far: 10.0 },
    };
    // A colour pattern on the relief: parallax is about where the texture appears, and the pattern
    // makes a misplaced texel cost what a misplaced edge costs.
    let tau = std::f32::consts::TAU;
    let pattern: Vec<u8> = (0..TEXELS * TEXELS)
        .flat_map(|i| {
            let (u, v) = ((i % TEXELS) as f32 / TEXELS as f32, (i / TEXELS) as f32 / TEXELS as f32);
            let a = 0.5 + 0.45 * (tau * 6.0 * u).sin() * (tau * 6.0 * v).sin();
            let b = 0.5 + 0.45 * (tau * 4.0 * (u + v)).cos();
            [(a * 255.0) as u8, (b * 255.0) as u8, 160, 255]
        })
        .collect();
    let mut colour = Texture::new(TEXELS, TEXELS, pattern, ColorSpace::Srgb).unwrap();
    colour.mipmaps = false;
    let with = |detail| {
        let m = Material {
            diffuse_texture: Some(1),
            height_texture: Some(0),
            height_scale: depth,
            surface_detail: detail,
            ..Material::default()
        };
        quad_scene(m, vec![heights.clone(), colour.clone()], camera)
    };
    let mut reference = with(SurfaceDetail::None);
    reference.meshes = vec![displaced_grid(&heights, depth, 384).into()];
    // (method, depth it is given, largest mean difference in 8-bit levels, largest mean FLIP).
    // The bounds: the marched methods within the FLIP 0.05; what is left is the 8-bit
    // height quantisation, which shades the displaced triangles' normals and the texel-space
    // slopes differently (measured: mean 1.36 levels, FLIP 0.041 on llvmpipe and lavapipe).
    // Offset mapping, one step, is allowed more; bump mapping, which moves no texel, and a march
    // told the wrong depth must both be far off, or the comparison would prove nothing.
    let methods = [
        (SurfaceDetail::Bump, depth, f32::INFINITY, f32::INFINITY),
        (SurfaceDetail::ParallaxOcclusion, 2.0 * depth, f32::INFINITY, f32::INFINITY),
        (SurfaceDetail::ParallaxOffset, depth, 2.5, 0.07),
        (SurfaceDetail::ParallaxOcclusion, depth, 2.0, 0.05),
        (SurfaceDetail::Relief, depth, 2.0, 0.05),
    ];
    for (backend, ctx) in common::contexts() {
        for (pipeline, path) in FRAMES {
            let truth = render(&ctx, &reference, pipeline, path);
            let mut report = Vec::new();
            let mut means = Vec::new();
            let mut images = vec![truth.clone()];
            for &(detail, given, max_mean, max_flip) in &methods {
                let mut scene = with(detail);
                scene.materials[0].height_scale = given;
                let image = render(&ctx, &scene, pipeline, path);
                let (mean, _) = difference(&truth, &image, 0);
                let flip = mean_flip(&truth, &image);
                report.push(format!("{} at depth {given}: mean {mean:.2} FLIP {flip:.4}", detail.name()));
                means.push(mean);
                images.push(image);
                let bump = means[0];
                let ok = mean <= max_mean && flip <= max_flip && (max_mean.is_infinite() || mean < 0.4 * bump);
                if !ok {
                    save_on_failure(
                        &format!("parallax-{backend:?}-{pipeline:?}-{path:?}"),
                        &images.iter().collect::<Vec<_>>(),
                    );
                }
                assert!(ok, "{backend:?} {pipeline:?} {path:?}: {}", report.join("; "));
            }
            let (wrong_depth, pom) = (means[1], means[3]);
            assert!(wrong_depth > 2.0 * pom, "{backend:?} {pipeline:?} {path:?}: {}", report.join("; "));
            eprintln!("{backend:?} {pipeline:?} {path:?} against displaced geometry: {}", report.join("; "));
        }
    }
}

#[test]
fn parallax_on_a_clamped_height_map_clips_the_silhouette_where_the_march_leaves_the_texture() {
    // Seen from 45° above the far edge's side, rays into the relief travel towards the far edge;
    // near it they leave the texture, and a clamped material has nothing there to show.
    let camera = Camera {
        position: Vec3::new(0.0, -1.8, 1.8),
        target: Vec3::ZERO,
        up: Vec3::Y,
        projection: Projection::Perspective { fov_y: 1.2, near: 0.1, far: 10.0 },
    };
    let scene = |detail, wrap| {
        let mut heights = height_texture(&relief());
        heights.wrap_u = wrap;
        heights.wrap_v = wrap;
        let m = Material { height_texture: Some(0), height_scale: 0.15, surface_detail: detail, ..Material::default() };
        quad_scene(m, vec![heights], camera)
    };
    let background = |image: &image::RgbaImage| image.pixels().filter(|p| p[0] == 0 && p[1] == 0 && p[2] == 0).count();
    use relief_core::texture::Wrap;
    for (backend, ctx) in common::contexts() {
        for (pipeline, path) in FRAMES {
            let count = |detail, wrap| background(&render(&ctx, &scene(detail, wrap), pipeline, path));
            let tiled = count(SurfaceDetail::ParallaxOcclusion, Wrap::Repeat);
            let clipped = count(SurfaceDetail::ParallaxOcclusion, Wrap::ClampToEdge);
            let bump = count(SurfaceDetail::Bump, Wrap::ClampToEdge);
            eprintln!(
                "{backend:?} {pipeline:?} {path:?}: background pixels tiled {tiled}, clipped {clipped}, bump {bump}"
            );
            assert_eq!(bump, tiled, "{backend:?} {pipeline:?} {path:?}: only a march clips");
            assert!(clipped >= tiled + SIZE as usize / 2, "{backend:?} {pipeline:?} {path:?}: {clipped} vs {tiled}");
        }
    }
}

/// A perspective camera above and to the side, so a move along the quad's normal shifts and
/// rescales the picture.
fn oblique_camera() -> Camera {
    Camera {
        position: Vec3::new(0.9, 0.6, 2.6),
        target: Vec3::ZERO,
        up: Vec3::Y,
        projection: Projection::Perspective { fov_y: 0.9, near: 0.1, far: 10.0 },
    }
}

#[test]
fn displacement_by_a_constant_height_map_is_a_pure_offset() {
    let grey = linear_texture([128u8, 0, 0, 255].repeat((TEXELS * TEXELS) as usize));
    let scale = 0.6;
    let offset = (128.0 / 255.0 - 1.0) * scale;
    let displaced = Material {
        height_texture: Some(0),
        height_scale: scale,
        surface_detail: SurfaceDetail::Displacement,
        displacement_levels: 2,
        ..Material::default()
    };
    let scene = quad_scene(displaced, vec![grey.clone()], oblique_camera());
    // The oracle: the plain quad moved by the offset, no height map at all.
    let mut moved = quad_scene(Material::default(), vec![grey], oblique_camera());
    moved.objects[0].world_from_local = Mat4::from_translation(Vec3::new(0.0, 0.0, offset));
    let mut unmoved = moved.clone();
    unmoved.objects[0].world_from_local = Mat4::IDENTITY;
    for (backend, ctx) in common::contexts() {
        for (pipeline, path) in FRAMES {
            let a = render(&ctx, &scene, pipeline, path);
            let b = render(&ctx, &moved, pipeline, path);
            let (mean, max) = difference(&a, &b, 0);
            let (off_mean, _) = difference(&a, &render(&ctx, &unmoved, pipeline, path), 0);
            if mean > 0.2 || max > 3 || off_mean < 5.0 {
                save_on_failure(&format!("displacement-offset-{backend:?}-{pipeline:?}"), &[&a, &b]);
            }
            assert!(mean <= 0.2 && max <= 3, "{backend:?} {pipeline:?} {path:?}: mean {mean}, max {max}");
            assert!(off_mean >= 5.0, "{backend:?} {pipeline:?}: the offset shows too little ({off_mean})");
        }
    }
}

/// Renders `scene` (a displacing material on the quad) and the same relief built as a 64 × 64 grid
/// by the test itself (`displaced_grid`, which shares no code with `relief_core::displacement`) in
/// every frame kind on every backend, and holds them to a mean difference of `max_mean` levels and
/// a mean FLIP of `max_flip`; `also` gets each frame's context, kind, the grid's picture and the
/// mean, for checks of its own.
fn assert_matches_the_grid(
    what: &str,
    scene: &Scene,
    (heights, depth): (&Texture, f32),
    (max_mean, max_flip): (f32, f32),
    also: impl Fn(&GpuContext, (Pipeline, NormalPath), &image::RgbaImage, f32),
) {
    let mut reference = quad_scene(Material::default(), vec![heights.clone()], oblique_camera());
    reference.meshes = vec![displaced_grid(heights, depth, 64).into()];
    for (backend, ctx) in common::contexts() {
        for (pipeline, path) in FRAMES {
            let truth = render(&ctx, &reference, pipeline, path);
            let image = render(&ctx, scene, pipeline, path);
            let (mean, _) = difference(&truth, &image, 0);
            let flip = mean_flip(&truth, &image);
            eprintln!("{backend:?} {pipeline:?} {path:?}: {what} against the grid: mean {mean:.2} FLIP {flip:.4}");
            if mean > max_mean || flip > max_flip {
                save_on_failure(&format!("{what}-{backend:?}-{pipeline:?}").replace(' ', "-"), &[&truth, &image]);
            }
            assert!(
                mean <= max_mean && flip <= max_flip,
                "{backend:?} {pipeline:?} {path:?}: mean {mean}, FLIP {flip} (allowed {max_mean}, {max_flip})"
            );
            also(&ctx, (pipeline, path), &truth, mean);
        }
    }
}

/// The material's displacement against the same relief built as a grid, in every frame kind.
#[test]
fn displacement_as_a_material_matches_the_relief_built_as_geometry() {
    let depth = 0.3;
    let heights = height_texture(&relief());
    let material = Material {
        height_texture: Some(0),
        height_scale: depth,
        surface_detail: SurfaceDetail::Displacement,
        // 2 · 4^6 triangles: 64 × 64 cells, one per two height texels.
        displacement_levels: 6,
        ..Material::default()
    };
    let scene = quad_scene(material, vec![heights.clone()], oblique_camera());
    let flat = quad_scene(Material::default(), vec![heights.clone()], oblique_camera());
    // Measured in every frame kind on GL and Vulkan: mean 0.25 levels, FLIP 0.0085-0.0086 (the
    // grid and the material's refinement put their vertices at the same places); about twice that.
    let bounds = (0.5, 0.017);
    assert_matches_the_grid(
        "displaced material",
        &scene,
        (&heights, depth),
        bounds,
        |ctx, (pipeline, path), truth, mean| {
            let (flat_mean, _) = difference(truth, &render(ctx, &flat, pipeline, path), 0);
            eprintln!("  flat: {flat_mean:.2}");
            assert!(flat_mean > 4.0 * mean.max(0.5), "{pipeline:?} {path:?}: flat is only {flat_mean} off");
        },
    );
}

/// Refined by screen-space edge length, the same relief still matches the grid, from fewer
/// triangles than the uniform refinement of the same finest level.
#[test]
fn displacement_refined_for_the_camera_matches_the_relief_with_fewer_triangles() {
    let depth = 0.3;
    let heights = height_texture(&relief());
    let (levels, edge_pixels) = (7, 3.0);
    let material = Material {
        height_texture: Some(0),
        height_scale: depth,
        surface_detail: SurfaceDetail::Displacement,
        displacement_levels: levels,
        displacement_edge_pixels: edge_pixels,
        ..Material::default()
    };
    let scene = quad_scene(material, vec![heights.clone()], oblique_camera());
    let measure = ScreenMeasure::new(&scene.camera, Mat4::IDENTITY, SIZE as f32);
    let refined = subdivide_to_screen(&scene.meshes[0], levels, edge_pixels, &measure).unwrap();
    let (adaptive, uniform) = (refined.indices.len() / 3, 2 * 4usize.pow(levels));
    eprintln!("refined for the camera: {adaptive} triangles; uniformly to the same level: {uniform}");
    // 5,010 triangles measured (the refinement is CPU arithmetic, the same on every backend), of
    // 32,768 uniformly: the bound allows 10 % more, for a change of the split rule that keeps its
    // accuracy; fewer cannot pass by looking wrong, as the image comparison below holds them to
    // the grid.
    assert!(adaptive <= 5_511, "{adaptive} triangles (5,010 measured) against {uniform} uniformly");
    {
        // The renderer counts what it drew: the refined mesh.
        let (_, ctx) = common::contexts().swap_remove(0);
        let target = OffscreenTarget::new(&ctx, SIZE, SIZE, 1).unwrap();
        let mut renderer = Renderer::new(&ctx, target.format(), 1);
        let mut gpu = renderer.upload(&ctx, &scene).unwrap();
        renderer.render(&ctx, &mut gpu, &scene, &target, &FrameOptions::default()).unwrap();
        assert_eq!(renderer.last_frame_triangles(), adaptive as u64);
    }
    // Measured in every frame kind on GL and Vulkan: mean 0.52 levels, FLIP 0.0148 (coarser where
    // the camera sees less, so further from the grid than the uniform refinement); about twice that.
    assert_matches_the_grid("refined for the camera", &scene, (&heights, depth), (1.0, 0.03), |_, _, _, _| {});
}

#[test]
fn a_displacement_too_fine_to_make_is_an_error_naming_the_material() {
    let heights = height_texture(&relief());
    let material = Material {
        height_texture: Some(0),
        height_scale: 0.1,
        surface_detail: SurfaceDetail::Displacement,
        displacement_levels: 13,
        ..Material::default()
    };
    let scene = quad_scene(material, vec![heights], front_camera());
    let (_, ctx) = common::contexts().swap_remove(0);
    let target = OffscreenTarget::new(&ctx, SIZE, SIZE, 1).unwrap();
    let mut renderer = Renderer::new(&ctx, target.format(), 1);
    let mut gpu = renderer.upload(&ctx, &scene).unwrap();
    let err = renderer.render(&ctx, &mut gpu, &scene, &target, &FrameOptions::default()).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("material 0") && text.contains("lower the refinement level"), "{text}");
}
