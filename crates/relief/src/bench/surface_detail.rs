//! `relief bench --suite surface-detail`: the thesis's Table 2, measured. One scene — a wall and a
//! sphere with a bevelled-brick relief made from a height field, so the ground truth is exact — is
//! drawn with each surface-detail method (the normal map both from `height-to-normal` and from
//! `bake`) and compared with the same relief as real, displaced
//! geometry: vertices, triangles, the median frame time under moving lights, and the FLIP error
//! against the displaced reference at a front and a grazing view. One picture shows every method
//! with its FLIP error map.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context as _;
use glam::{Mat4, Vec3};
use image::{RgbImage, RgbaImage};
use relief_assets::bake::{BakeOptions, bake};
use relief_core::displacement::{ScreenMeasure, displaced_mesh, subdivide_to_screen};
use relief_core::heightmap::{HeightField, NormalFilter, normal_map_rgba8};
use relief_core::scene::{Object, Scene};
use relief_core::texture::{ColorSpace, Texture, Wrap};
use relief_core::{Camera, Light, Material, Mesh, NormalMapMode, Projection, SurfaceDetail, primitives};
use relief_render::{FrameOptions, GpuContext, OffscreenTarget, Pipeline, RenderTarget, Renderer};

use super::args::BenchArgs;
use super::stats::median;
use crate::gpu::open_target;

/// The wall: 4 × 4 units facing +Z, one tile of the height field.
const WALL: f32 = 4.0;
/// The sphere in front of it.
const SPHERE_RADIUS: f32 = 0.9;
const SPHERE_CENTRE: Vec3 = Vec3::new(-0.9, -0.6, 1.2);
/// Black is this far below white, in local units (2.5 % of the wall's width).
const DEPTH: f32 = 0.1;
/// Height texels across the wall; the sphere's map has twice as many around as down, so a texel
/// covers the same length either way at its equator.
const TEXELS: u32 = 256;
/// Refinement of the reference meshes: two vertices per height texel across the wall, and about
/// that on the sphere's equator.
const WALL_LEVELS: u32 = 9;
const SPHERE_LEVELS: u32 = 4;
/// The adaptive row refines, up to those levels, until no edge looks longer than this.
const EDGE_PIXELS: f32 = 2.0;
/// A pixel over this FLIP value counts as a visible difference.
const VISIBLE: f32 = 0.1;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Method {
    Displaced,
    DisplacedAdaptive,
    NormalMap,
    BakedNormalMap,
    Bump,
    ParallaxOffset,
    ParallaxOcclusion,
    ParallaxOcclusionShadows,
    Relief,
    Flat,
}

const METHODS: [(Method, &str); 10] = [
    (Method::Displaced, "displaced geometry (reference)"),
    // Its triangles are the front view's; the grazing view is refined again for its camera.
    (Method::DisplacedAdaptive, "displaced, refined to 2-pixel edges"),
    (Method::NormalMap, "normal map (height-to-normal)"),
    (Method::BakedNormalMap, "normal map (bake of the displaced mesh)"),
    (Method::Bump, "bump (surface gradient)"),
    (Method::ParallaxOffset, "parallax offset"),
    (Method::ParallaxOcclusion, "parallax occlusion"),
    // What self-shadowing costs: the reference casts no shadows, so its FLIP column also shows
    // what the shadows change.
    (Method::ParallaxOcclusionShadows, "parallax occlusion + self-shadowing"),
    (Method::Relief, "relief mapping"),
    (Method::Flat, "flat (no detail)"),
];

/// Bevelled bricks, 1 on a brick's face, falling to 0 in the mortar over a bevel: continuous, with
/// steep sides, which is where the methods differ. `u`, `v` in 0..1, `rows` courses of bricks
/// down, and `aspect` times as many brick lengths across as a square surface would have.
fn bricks(u: f32, v: f32, rows: f32, aspect: f32) -> f32 {
    let y = v * rows;
    let course = y.floor();
    let x = u * rows * 0.5 * aspect + if course as i64 % 2 == 0 { 0.0 } else { 0.5 };
    let (fx, fy) = (x.fract(), y.fract());
    // Distance to the nearest mortar line, in course heights (a brick is 2 × 1).
    let edge = (fx.min(1.0 - fx) * 2.0).min(fy.min(1.0 - fy));
    let (mortar, bevel) = (0.06, 0.12);
    ((edge - mortar) / bevel).clamp(0.0, 1.0)
}

struct Maps {
    height: Texture,
    normal: Texture,
    field: HeightField,
}

/// The height texture and the matching normal map for a surface `length_u` × `length_v` units
/// long, drawn with `width` × `height` texels.
fn maps(width: u32, height: u32, length_u: f32, rows: f32) -> anyhow::Result<Maps> {
    let aspect = width as f32 / height as f32;
    let field = HeightField::new(width, height, |x, y| {
        bricks((x as f32 + 0.5) / width as f32, (y as f32 + 0.5) / height as f32, rows, aspect)
    });
    let rgba8: Vec<u8> = field.data.iter().flat_map(|&h| [(h * 255.0).round() as u8, 0, 0, 255]).collect();
    let mut height_texture = Texture::new(width, height, rgba8, ColorSpace::Linear)?;
    height_texture.wrap_u = Wrap::Repeat;
    height_texture.wrap_v = Wrap::Repeat;
    // Heights are 0..1 per texel; in local units a texel is length_u / width long and a unit of
    // height is DEPTH deep, so the slope per texel is DEPTH · Δh / (length_u / width).
    let strength = DEPTH * width as f32 / length_u;
    let mut normal =
        Texture::new(width, height, normal_map_rgba8(&field, strength, NormalFilter::Sobel), ColorSpace::Linear)?;
    normal.wrap_u = Wrap::Repeat;
    normal.wrap_v = Wrap::Repeat;
    Ok(Maps { height: height_texture, normal, field })
}

struct Prepared {
    scene: Scene,
    vertices: usize,
    triangles: usize,
    /// Refined for the camera: the triangles the grazing view gets.
    grazing_triangles: Option<usize>,
}

/// The material of `method` for a surface with the height and normal textures `height` and
/// `normal`, refined at most `levels` times where it displaces.
fn material_for(method: Method, (height, normal): (usize, usize), levels: u32) -> Material {
    let base = Material {
        diffuse: Vec3::new(0.62, 0.36, 0.26),
        specular: Vec3::splat(0.25),
        shininess: 24.0,
        ..Material::default()
    };
    let with_height =
        |detail| Material { height_texture: Some(height), height_scale: DEPTH, surface_detail: detail, ..base.clone() };
    match method {
        Method::Displaced | Method::Flat => base,
        Method::NormalMap | Method::BakedNormalMap => {
            Material { normal_texture: Some(normal), normal_mode: NormalMapMode::TangentSpace, ..base }
        }
        Method::DisplacedAdaptive => Material {
            displacement_levels: levels,
            displacement_edge_pixels: EDGE_PIXELS,
            ..with_height(SurfaceDetail::Displacement)
        },
        Method::Bump => with_height(SurfaceDetail::Bump),
        Method::ParallaxOffset => with_height(SurfaceDetail::ParallaxOffset),
        Method::ParallaxOcclusion => with_height(SurfaceDetail::ParallaxOcclusion),
        Method::ParallaxOcclusionShadows => {
            Material { parallax_shadows: true, ..with_height(SurfaceDetail::ParallaxOcclusion) }
        }
        Method::Relief => with_height(SurfaceDetail::Relief),
    }
}

fn prepare(method: Method, wall: &Maps, sphere: &Maps, viewport_height: u32) -> anyhow::Result<Prepared> {
    let wall_mesh = primitives::quad(WALL, WALL);
    let sphere_mesh = primitives::uv_sphere(SPHERE_RADIUS, 64, 32);
    let (wall_mesh, sphere_mesh): (Mesh, Mesh) = if method == Method::Displaced {
        (
            displaced_mesh(&wall_mesh, &wall.height, |uv| uv, DEPTH, WALL_LEVELS)?,
            displaced_mesh(&sphere_mesh, &sphere.height, |uv| uv, DEPTH, SPHERE_LEVELS)?,
        )
    } else {
        (wall_mesh, sphere_mesh)
    };
    // The baked row's maps come from `relief bake`'s library: rays from the low meshes into the
    // displaced ones, in the renderer's own tangent frames, at the height maps' sizes.
    let baked = if method == Method::BakedNormalMap {
        let bake_onto = |low: &Mesh, maps: &Maps, levels: u32| -> anyhow::Result<Texture> {
            let high = displaced_mesh(low, &maps.height, |uv| uv, DEPTH, levels)?;
            let options = BakeOptions {
                width: maps.height.width,
                height: maps.height.height,
                max_distance: Some(DEPTH * 1.5),
                ..BakeOptions::default()
            };
            let mut map = bake(&high, low, &options, &|_, _| {})?.tangent_normals;
            map.wrap_u = Wrap::Repeat;
            map.wrap_v = Wrap::Repeat;
            Ok(map)
        };
        Some((bake_onto(&wall_mesh, wall, WALL_LEVELS)?, bake_onto(&sphere_mesh, sphere, SPHERE_LEVELS)?))
    } else {
        None
    };
    let placements = [Mat4::IDENTITY, Mat4::from_translation(SPHERE_CENTRE) * Mat4::from_rotation_y(0.6)];
    let (mut vertices, mut triangles) = (0, 0);
    let mut grazing_triangles = None;
    for ((mesh, placement), levels) in
        [&wall_mesh, &sphere_mesh].into_iter().zip(placements).zip([WALL_LEVELS, SPHERE_LEVELS])
    {
        let refined;
        let mesh = if method == Method::DisplacedAdaptive {
            // What the renderer will draw from the front.
            let measure = ScreenMeasure::new(&camera(View::Front), placement, viewport_height as f32);
            refined = subdivide_to_screen(mesh, levels, EDGE_PIXELS, &measure)?;
            let grazing = ScreenMeasure::new(&camera(View::Grazing), placement, viewport_height as f32);
            *grazing_triangles.get_or_insert(0) +=
                subdivide_to_screen(mesh, levels, EDGE_PIXELS, &grazing)?.indices.len() / 3;
            &refined
        } else {
            mesh
        };
        vertices += mesh.positions.len();
        triangles += mesh.indices.len() / 3;
    }
    let mut scene = Scene {
        meshes: vec![Arc::new(wall_mesh), Arc::new(sphere_mesh)],
        textures: vec![
            Arc::new(wall.height.clone()),
            Arc::new(baked.as_ref().map_or_else(|| wall.normal.clone(), |b| b.0.clone())),
            Arc::new(sphere.height.clone()),
            Arc::new(baked.as_ref().map_or_else(|| sphere.normal.clone(), |b| b.1.clone())),
        ],
        ..Scene::default()
    };
    scene.materials = vec![material_for(method, (0, 1), WALL_LEVELS), material_for(method, (2, 3), SPHERE_LEVELS)];
    scene.objects = vec![Object::new(0, 0, placements[0]), Object::new(1, 1, placements[1])];
    Ok(Prepared { scene, vertices, triangles, grazing_triangles })
}

/// Two lights circling in front of the wall, at time `t` seconds.
fn lights(t: f32) -> Vec<Light> {
    let a = t * 0.9;
    let mut warm = Light::point(Vec3::new(2.2 * a.cos(), 1.4, 2.0 + 0.8 * a.sin()), Vec3::new(1.0, 0.85, 0.7) * 1.4);
    let mut cool = Light::point(Vec3::new(-2.0 * a.sin(), -1.5, 2.4), Vec3::new(0.55, 0.65, 1.0) * 0.8);
    warm.ambient = 0.08;
    cool.ambient = 0.02;
    vec![warm, cool]
}

#[derive(Clone, Copy)]
enum View {
    Front,
    Grazing,
}

fn camera(view: View) -> Camera {
    let projection = Projection::Perspective { fov_y: 0.75, near: 0.1, far: 50.0 };
    match view {
        View::Front => Camera { position: Vec3::new(0.0, 0.0, 6.5), target: Vec3::ZERO, up: Vec3::Y, projection },
        // About 72° from the wall's normal: where the thesis expects the illusion to break.
        View::Grazing => {
            Camera { position: Vec3::new(5.6, 0.3, 1.9), target: Vec3::new(0.3, 0.0, 0.0), up: Vec3::Y, projection }
        }
    }
}

fn to_rgb(image: &RgbaImage) -> RgbImage {
    RgbImage::from_fn(image.width(), image.height(), |x, y| {
        let p = image.get_pixel(x, y).0;
        image::Rgb([p[0], p[1], p[2]])
    })
}

struct Error {
    mean: f32,
    visible_share: f32,
    map: RgbImage,
}

fn flip_error(reference: &RgbImage, test: &RgbImage) -> Error {
    let flip_image = |i: &RgbImage| nv_flip::FlipImageRgb8::with_data(i.width(), i.height(), i.as_raw());
    let map = nv_flip::flip(flip_image(reference), flip_image(test), nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let values = map.to_vec();
    let visible = values.iter().filter(|&&v| v > VISIBLE).count();
    let mean = nv_flip::FlipPool::from_image(&map).mean();
    let colours = map.apply_color_lut(&nv_flip::magma_lut());
    let map = RgbImage::from_raw(colours.width(), colours.height(), colours.to_vec()).unwrap_or_default();
    Error { mean, visible_share: visible as f32 / values.len().max(1) as f32, map }
}

fn render(
    ctx: &GpuContext,
    renderer: &mut Renderer,
    target: &OffscreenTarget,
    scene: &Scene,
    gpu: &mut relief_render::GpuScene,
) -> anyhow::Result<RgbImage> {
    renderer.render(ctx, gpu, scene, target, &FrameOptions::default())?;
    Ok(to_rgb(&target.read_rgba8(ctx)?))
}

/// Renders every method, times it, measures it against the displaced reference and writes the
/// side-by-side picture to `surface-detail.png` in the working directory.
pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    let (ctx, target) = open_target(&args.gpu, Pipeline::Forward)?;
    let mut renderer = Renderer::new(&ctx, target.format(), target.sample_count());
    println!(
        "relief bench --suite surface-detail: wall and sphere at {}×{}, MSAA {}, {} timed frames per method, {}",
        args.gpu.width,
        args.gpu.height,
        args.gpu.samples(Pipeline::Forward),
        args.frames,
        ctx.describe()
    );
    let wall = maps(TEXELS, TEXELS, WALL, 12.0)?;
    let sphere = maps(TEXELS * 2, TEXELS, std::f32::consts::TAU * SPHERE_RADIUS, 12.0)?;
    debug_assert_eq!(wall.field.width, TEXELS);
    let mut prepared = Vec::new();
    for (method, _) in METHODS {
        let p = prepare(method, &wall, &sphere, args.gpu.height).with_context(|| format!("preparing {method:?}"))?;
        let gpu = renderer.upload(&ctx, &p.scene)?;
        prepared.push((p, gpu));
    }

    // Round-robin under moving lights, so a slow spell hits every method alike.
    let mut times = vec![Vec::new(); METHODS.len()];
    for round in 0..args.frames + 2 {
        for (i, (p, gpu)) in prepared.iter_mut().enumerate() {
            p.scene.lights = lights(round as f32 * 0.1);
            p.scene.camera = camera(View::Front);
            let start = Instant::now();
            renderer.render(&ctx, gpu, &p.scene, &target, &FrameOptions::default())?;
            ctx.wait_idle();
            if round >= 2 {
                times[i].push(start.elapsed().as_secs_f64() * 1000.0);
            }
        }
    }
    let medians: Vec<f64> = times.into_iter().map(median).collect();

    // Errors at fixed lights, front and grazing, against the displaced reference (method 0).
    let mut images: Vec<[RgbImage; 2]> = Vec::new();
    for (p, gpu) in &mut prepared {
        p.scene.lights = lights(1.3);
        let mut pair = Vec::new();
        for view in [View::Front, View::Grazing] {
            p.scene.camera = camera(view);
            pair.push(render(&ctx, &mut renderer, &target, &p.scene, gpu)?);
        }
        images.push([pair.remove(0), pair.remove(0)]);
    }
    let errors: Vec<[Error; 2]> = images
        .iter()
        .map(|[front, grazing]| [flip_error(&images[0][0], front), flip_error(&images[0][1], grazing)])
        .collect();

    let normal_ms = medians[METHODS.iter().position(|(m, _)| *m == Method::NormalMap).unwrap_or(0)];
    println!(
        "\n| method | vertices | triangles | median frame (ms) | × normal map | FLIP front (mean) | front pixels > {VISIBLE} | FLIP grazing (mean) | grazing pixels > {VISIBLE} |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (((_, name), (p, _)), (ms, [front, grazing])) in METHODS.iter().zip(&prepared).zip(medians.iter().zip(&errors))
    {
        println!(
            "| {name} | {} | {} | {ms:.1} | {:.2} | {:.4} | {:.1} % | {:.4} | {:.1} % |",
            p.vertices,
            p.triangles,
            ms / normal_ms,
            front.mean,
            front.visible_share * 100.0,
            grazing.mean,
            grazing.visible_share * 100.0
        );
    }
    for ((_, name), (p, _)) in METHODS.iter().zip(&prepared) {
        if let Some(grazing) = p.grazing_triangles {
            println!("\n{name}: {} triangles at the front view, {grazing} at the grazing view", p.triangles);
        }
    }
    let picture = side_by_side(&images, &errors);
    let out = Path::new("surface-detail.png");
    picture.save(out).with_context(|| format!("writing {}", out.display()))?;
    println!(
        "\nwrote {} (rows: methods as listed, each named in its first tile; columns: front, its FLIP map, grazing, its FLIP map)",
        out.display()
    );
    Ok(())
}

/// One row per method: front view, its error map, grazing view, its error map; each a quarter of
/// the frame's size, under a header naming the columns. Each row's first tile names its method and
/// each error map its mean FLIP, in the picture itself.
fn side_by_side(images: &[[RgbImage; 2]], errors: &[[Error; 2]]) -> RgbImage {
    let (w, h) = (images[0][0].width() / 4, images[0][0].height() / 4);
    let (w, h) = (w.max(1), h.max(1));
    // Font pixels two image pixels wide from 1080p frames (tiles 480 wide), one below that.
    let scale = if w >= 400 { 2 } else { 1 };
    let header = super::label::size("X", scale).1 + 2 * scale;
    let mut out = RgbImage::new(w * 4, header + h * images.len() as u32);
    let columns = ["front", "front: FLIP against the reference", "grazing", "grazing: FLIP against the reference"];
    for (col, name) in columns.iter().enumerate() {
        super::label::draw(&mut out, col as u32 * w + scale, scale, name, scale);
    }
    for (row, ((pair, errs), (_, method))) in images.iter().zip(errors).zip(METHODS).enumerate() {
        let tiles = [&pair[0], &errs[0].map, &pair[1], &errs[1].map];
        let top = header + row as u32 * h;
        for (col, tile) in tiles.into_iter().enumerate() {
            let small = image::imageops::resize(tile, w, h, image::imageops::FilterType::Triangle);
            image::imageops::replace(&mut out, &small, (col as u32 * w) as i64, top as i64);
        }
        let margin = 2 * scale;
        super::label::draw(&mut out, margin, top + margin, method, scale);
        for (col, err) in [(1, &errs[0]), (3, &errs[1])] {
            super::label::draw(&mut out, col * w + margin, top + margin, &format!("mean {:.4}", err.mean), scale);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bricks_are_high_on_faces_and_low_in_the_mortar() {
        assert_eq!(bricks(0.25, 0.5 / 12.0, 12.0, 1.0), 1.0, "the middle of a brick");
        assert_eq!(bricks(0.0, 0.5 / 12.0, 12.0, 1.0), 0.0, "a vertical mortar joint of an even course");
        assert_eq!(bricks(0.25, 0.0, 12.0, 1.0), 0.0, "a horizontal joint");
        let bevel = bricks(0.25, 0.12 / 12.0, 12.0, 1.0);
        assert!(bevel > 0.0 && bevel < 1.0, "{bevel}");
        // Odd courses are offset by half a brick: the even course's joint is an odd brick's middle.
        assert_eq!(bricks(0.0, 1.5 / 12.0, 12.0, 1.0), 1.0);
    }
}
