//! Khronos's NormalTangentTest and NormalTangentMirrorTest, rendered in the world-normal debug view
//! (GL, orthographic, looking down −Z): every normal-mapped quad must show the normals of the real
//! hemisphere in its row, pixel for pixel at the same relative position. A flipped green channel or
//! a dropped tangent w must break that (shown by breaking it on purpose). Also TextureCoordinateTest
//! (labelled corners where they belong) and the OBJ twin of NormalTangentTest (same image as glTF).
//!
//! The cells are found in the image, not hard-coded: connected non-black squares; a cell is "real
//! geometry" when it still shows a hemisphere with normal mapping switched off.

#![allow(clippy::unwrap_used)]

mod common;

use std::collections::VecDeque;
use std::f32::consts::FRAC_PI_2;

use glam::{Quat, Vec3};
use relief_assets::Imported;
use relief_core::NormalMapMode;
use relief_core::scene::Scene;
use relief_render::{GpuContext, ViewMode};

const SIZE: u32 = 512;

/// Per-cell mean angular error (degrees) a correct render stays under; measured 1.3° (generated
/// tangents) and 4.2° (supplied) at worst, against ≥ 49° for the broken conventions.
const MAX_CELL_MEAN_DEGREES: f32 = 6.0;
/// What a broken convention must exceed in at least one cell.
const BROKEN_CELL_MEAN_DEGREES: f32 = 12.0;

#[derive(Clone, Copy, Debug)]
struct Cell {
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
}

impl Cell {
    fn width(&self) -> u32 {
        self.x1 - self.x0 + 1
    }
    fn height(&self) -> u32 {
        self.y1 - self.y0 + 1
    }
    fn center(&self) -> (f32, f32) {
        ((self.x0 + self.x1) as f32 * 0.5, (self.y0 + self.y1) as f32 * 0.5)
    }
}

fn decode(p: &image::Rgba<u8>) -> Vec3 {
    (Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) / 255.0 * 2.0 - 1.0).normalize_or_zero()
}

fn is_background(p: &image::Rgba<u8>) -> bool {
    p[0] < 8 && p[1] < 8 && p[2] < 8
}

/// Square-ish connected regions of non-background pixels (the label bars are too thin to count).
fn cells(image: &image::RgbaImage) -> Vec<Cell> {
    let (w, h) = image.dimensions();
    let mut seen = vec![false; (w * h) as usize];
    let mut out = Vec::new();
    for start in 0..w * h {
        if seen[start as usize] || is_background(image.get_pixel(start % w, start / w)) {
            continue;
        }
        let mut cell = Cell { x0: u32::MAX, y0: u32::MAX, x1: 0, y1: 0 };
        let mut area = 0;
        let mut queue = VecDeque::from([start]);
        seen[start as usize] = true;
        while let Some(i) = queue.pop_front() {
            let (x, y) = (i % w, i / w);
            area += 1;
            (cell.x0, cell.y0, cell.x1, cell.y1) = (cell.x0.min(x), cell.y0.min(y), cell.x1.max(x), cell.y1.max(y));
            for (nx, ny) in [(x.wrapping_sub(1), y), (x + 1, y), (x, y.wrapping_sub(1)), (x, y + 1)] {
                if nx < w && ny < h && !seen[(ny * w + nx) as usize] && !is_background(image.get_pixel(nx, ny)) {
                    seen[(ny * w + nx) as usize] = true;
                    queue.push_back(ny * w + nx);
                }
            }
        }
        let aspect = cell.width() as f32 / cell.height() as f32;
        if area > 400 && (0.8..1.25).contains(&aspect) {
            out.push(cell);
        }
    }
    out
}

/// Pixels of `cell` whose normal leans more than `degrees` off +Z: the hemisphere's footprint.
fn curved_fraction(image: &image::RgbaImage, cell: &Cell, degrees: f32) -> f32 {
    let cos = degrees.to_radians().cos();
    let mut curved = 0;
    for y in cell.y0..=cell.y1 {
        for x in cell.x0..=cell.x1 {
            if decode(image.get_pixel(x, y)).z < cos {
                curved += 1;
            }
        }
    }
    curved as f32 / (cell.width() * cell.height()) as f32
}

struct Comparison {
    /// (mapped cell, its mean angular error in degrees against the real hemisphere).
    cells: Vec<(Cell, f32)>,
}

impl Comparison {
    fn worst(&self) -> f32 {
        self.cells.iter().map(|c| c.1).fold(0.0, f32::max)
    }
    fn mean(&self) -> f32 {
        self.cells.iter().map(|c| c.1).sum::<f32>() / self.cells.len() as f32
    }
}

fn fit_camera(scene: &mut Scene) {
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for o in &scene.objects {
        for &p in &scene.meshes[o.mesh].positions {
            let p = o.world_from_local.transform_point3(p);
            (lo, hi) = (lo.min(p), hi.max(p));
        }
    }
    let extent = hi - lo;
    scene.camera = common::ortho_camera((lo + hi) * 0.5, extent.x.max(extent.y) * 1.04);
}

/// The geometry-only render (normal mapping off) that tells real hemispheres from quads.
fn geometry_only(scene: &Scene) -> Scene {
    let mut flat = scene.clone();
    for m in &mut flat.materials {
        m.normal_mode = NormalMapMode::None;
    }
    flat
}

/// Compares every normal-mapped cell with the nearest real-geometry cell to its left in its row.
fn compare(ctx: &GpuContext, scene: &Scene, tag: &str) -> Comparison {
    let mapped_image = common::render(ctx, scene, ViewMode::Normals, SIZE, SIZE);
    let geometry_image = common::render(ctx, &geometry_only(scene), ViewMode::Normals, SIZE, SIZE);
    let found = cells(&geometry_image);
    let (real, quads): (Vec<Cell>, Vec<Cell>) =
        found.iter().partition(|c| curved_fraction(&geometry_image, c, 10.0) > 0.1);
    assert!(
        !real.is_empty() && !quads.is_empty(),
        "{tag}: no cells found ({} real, {} mapped)",
        real.len(),
        quads.len()
    );
    let mut result = Comparison { cells: Vec::new() };
    for quad in &quads {
        let (qx, qy) = quad.center();
        let Some(reference) = real
            .iter()
            .filter(|r| (r.center().1 - qy).abs() < quad.height() as f32 * 0.5 && r.center().0 < qx)
            .min_by(|a, b| (qx - a.center().0).total_cmp(&(qx - b.center().0)))
        else {
            continue;
        };
        let (mut sum, mut count) = (0.0f32, 0);
        for y in reference.y0..=reference.y1 {
            for x in reference.x0..=reference.x1 {
                let n_real = decode(geometry_image.get_pixel(x, y));
                // Only the hemisphere: the flat border agrees trivially and would dilute the error.
                if n_real.z > 3f32.to_radians().cos() {
                    continue;
                }
                let fx = (x - reference.x0) as f32 / reference.width() as f32;
                let fy = (y - reference.y0) as f32 / reference.height() as f32;
                let mx = (quad.x0 + (fx * quad.width() as f32) as u32).min(quad.x1);
                let my = (quad.y0 + (fy * quad.height() as f32) as u32).min(quad.y1);
                let n_mapped = decode(mapped_image.get_pixel(mx, my));
                sum += n_real.dot(n_mapped).clamp(-1.0, 1.0).acos().to_degrees();
                count += 1;
            }
        }
        assert!(count > 100, "{tag}: hemisphere at {reference:?} covers only {count} pixels");
        result.cells.push((*quad, sum / count as f32));
    }
    let expected_pairs = quads.len();
    assert_eq!(result.cells.len(), expected_pairs, "{tag}: every mapped cell has a real hemisphere to its left");
    if result.worst() > MAX_CELL_MEAN_DEGREES {
        mapped_image.save(common::artifact_dir().join(format!("{tag}-normals.png"))).unwrap();
    }
    println!(
        "{tag}: {} mapped cells vs {} hemispheres; mean error {:.2}°, worst cell {:.2}°",
        result.cells.len(),
        real.len(),
        result.mean(),
        result.worst()
    );
    result
}

fn scene_of(imported: &Imported) -> Scene {
    let mut scene = imported.to_scene();
    fit_camera(&mut scene);
    scene
}

fn flipped_green(mut scene: Scene) -> Scene {
    for m in &mut scene.materials {
        m.normal_green_down = !m.normal_green_down;
    }
    scene
}

fn map_tangents(mut scene: Scene, f: impl Fn(f32) -> f32) -> Scene {
    for mesh in &mut scene.meshes {
        let mut m = (**mesh).clone();
        for t in &mut m.tangents {
            t.w = f(t.w);
        }
        *mesh = std::sync::Arc::new(m);
    }
    scene
}

#[test]
fn normal_tangent_test_quads_match_their_hemispheres_and_broken_conventions_do_not() {
    let corpus = common::corpus();
    let Some(ctx) = common::gl() else { return };
    let imported =
        relief_assets::import(corpus.join("gltf/NormalTangentTest/glTF-Binary/NormalTangentTest.glb")).unwrap();
    assert!(imported.meshes.iter().all(|m| !m.tangents_supplied), "NormalTangentTest has no tangents: generated");
    let scene = scene_of(&imported);
    let correct = compare(&ctx, &scene, "NormalTangentTest");
    assert_eq!(correct.cells.len(), 15, "five UV rotations × three columns");
    assert!(correct.worst() < MAX_CELL_MEAN_DEGREES, "correct tangents: worst cell {:.2}°", correct.worst());

    let green = compare(&ctx, &flipped_green(scene.clone()), "NormalTangentTest-flipped-green");
    assert!(green.worst() > BROKEN_CELL_MEAN_DEGREES, "a flipped green must be caught: {:.2}°", green.worst());
    let negated = compare(&ctx, &map_tangents(scene, |w| -w), "NormalTangentTest-negated-w");
    assert!(negated.worst() > BROKEN_CELL_MEAN_DEGREES, "a negated w must be caught: {:.2}°", negated.worst());
}

#[test]
fn normal_tangent_mirror_test_uses_supplied_handedness() {
    let corpus = common::corpus();
    let Some(ctx) = common::gl() else { return };
    let imported =
        relief_assets::import(corpus.join("gltf/NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb"))
            .unwrap();
    assert!(imported.meshes.iter().all(|m| m.tangents_supplied));
    let mirrored: usize = imported.meshes.iter().map(|m| m.mesh.tangents.iter().filter(|t| t.w < 0.0).count()).sum();
    assert!(mirrored > 0, "the file's w = −1 tangents survive import");
    let scene = scene_of(&imported);
    let correct = compare(&ctx, &scene, "NormalTangentMirrorTest");
    assert_eq!(correct.cells.len(), 30, "two groups × five rows × three mapped cells");
    assert!(correct.worst() < MAX_CELL_MEAN_DEGREES, "supplied tangents: worst cell {:.2}°", correct.worst());

    let ignored = compare(&ctx, &map_tangents(scene.clone(), |_| 1.0), "NormalTangentMirrorTest-ignored-w");
    assert!(ignored.worst() > BROKEN_CELL_MEAN_DEGREES, "ignoring w must be caught: {:.2}°", ignored.worst());
    let green = compare(&ctx, &flipped_green(scene), "NormalTangentMirrorTest-flipped-green");
    assert!(green.worst() > BROKEN_CELL_MEAN_DEGREES, "a flipped green must be caught: {:.2}°", green.worst());
}

/// The Blender OBJ is Z-up (Blender's own axes, exported without conversion); a +90° turn about X
/// stands it up like the glTF, so both render the same normal image.
#[test]
fn obj_twin_of_normal_tangent_test_renders_like_the_gltf() {
    let corpus = common::corpus();
    let Some(ctx) = common::gl() else { return };
    let gltf = relief_assets::import(corpus.join("gltf/NormalTangentTest/glTF-Binary/NormalTangentTest.glb")).unwrap();
    let mut obj = relief_assets::import(
        corpus.join("obj/NormalTangentTest_emackey/NormalTangentTestPlatform_DERIVED_normalmapped.obj"),
    )
    .unwrap();
    obj.nodes[0].rotation = Quat::from_rotation_x(FRAC_PI_2);
    let gltf_scene = scene_of(&gltf);
    let mut obj_scene = obj.to_scene();
    obj_scene.camera = gltf_scene.camera;

    let correct = compare(&ctx, &obj_scene, "NormalTangentTest-obj");
    assert!(correct.worst() < MAX_CELL_MEAN_DEGREES, "OBJ quads vs hemispheres: worst cell {:.2}°", correct.worst());

    let rgb = |i: image::RgbaImage| image::DynamicImage::ImageRgba8(i).to_rgb8();
    let a = rgb(common::render(&ctx, &gltf_scene, ViewMode::Normals, SIZE, SIZE));
    let b = rgb(common::render(&ctx, &obj_scene, ViewMode::Normals, SIZE, SIZE));
    let flip = |i: &image::RgbImage| nv_flip::FlipImageRgb8::with_data(i.width(), i.height(), i.as_raw());
    let error = nv_flip::flip(flip(&a), flip(&b), nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mean = nv_flip::FlipPool::from_image(&error).mean();
    println!("OBJ vs glTF normal image: mean FLIP {mean:.4}");
    if mean > 0.05 {
        a.save(common::artifact_dir().join("ntt-gltf-normals.png")).unwrap();
        b.save(common::artifact_dir().join("ntt-obj-normals.png")).unwrap();
    }
    assert!(mean < 0.05, "OBJ and glTF normal images differ: mean FLIP {mean:.4}");
}

/// Each labelled quad of TextureCoordinateTest shows its own colour of the template (yellow top
/// left, orange top right, blue bottom left, green bottom right) where the node says it is.
#[test]
fn texture_coordinate_test_corners_are_where_the_model_says() {
    let corpus = common::corpus();
    let Some(ctx) = common::gl() else { return };
    let imported =
        relief_assets::import(corpus.join("gltf/TextureCoordinateTest/glTF/TextureCoordinateTest.gltf")).unwrap();
    let mut scene = imported.to_scene();
    fit_camera(&mut scene);
    let image = common::render(&ctx, &scene, ViewMode::Albedo, SIZE, SIZE);
    let clip_from_world = scene.camera.clip_from_world(1.0);
    let world_from_nodes = imported.world_from_nodes();
    let mut checked = 0;
    for (node, m) in imported.nodes.iter().zip(&world_from_nodes) {
        let expected_hue: fn([u8; 4]) -> bool = match node.name.as_str() {
            "TopLeftObj" => |p| p[0] > 180 && p[1] > 180 && p[2] < 80,
            "TopRightObj" => |p| p[0] > 180 && (40..180).contains(&p[1]) && p[2] < 80,
            "BottomLeftObj" => |p| p[2] > 180 && p[0] < 80,
            "BottomRightObj" => |p| p[1] > 180 && p[0] < 80 && p[2] < 80,
            _ => continue,
        };
        let (mesh, _) = node.instances[0];
        let positions = &imported.meshes[mesh].mesh.positions;
        let center_world = m.transform_point3(positions.iter().sum::<Vec3>() / positions.len() as f32);
        let (top, left) = (node.name.starts_with("Top"), node.name.contains("Left"));
        assert_eq!((center_world.y > 0.0, center_world.x < 0.0), (top, left), "{} sits in its corner", node.name);
        // The quad's centre, a little towards the middle of the model to stay off the labels.
        let ndc = clip_from_world.project_point3(center_world * 0.8);
        let (px, py) = (((ndc.x * 0.5 + 0.5) * SIZE as f32) as u32, ((0.5 - ndc.y * 0.5) * SIZE as f32) as u32);
        let p = image.get_pixel(px, py).0;
        assert!(expected_hue(p), "{}: albedo {p:?} at pixel ({px}, {py})", node.name);
        checked += 1;
    }
    assert_eq!(checked, 4);
}
