//! `bake`: a finely tessellated sphere baked onto a coarse one. The maps must hold the fine
//! sphere's own (radial) normals, decoded through the renderer's tangent frame of the coarse
//! mesh, and the coarse sphere rendered with its baked map must show the normals the fine sphere
//! shows.

#![allow(clippy::unwrap_used)]

mod common;

use glam::{Vec2, Vec3};
use relief_assets::bake::{BakeError, BakeOptions, bake, decode_at};
use relief_core::heightmap::decode_normal_rgba8;
use relief_core::scene::{Object, Scene};
use relief_core::{Material, Mesh, NormalMapMode, primitives};
use relief_render::ViewMode;

fn texel(texture: &relief_core::texture::Texture, x: u32, y: u32) -> [u8; 4] {
    let i = ((y * texture.width + x) * 4) as usize;
    texture.rgba8[i..i + 4].try_into().unwrap()
}

/// Barycentrics of the texel centre (x, y) in triangle `t` of `mesh`'s UV layout, if inside.
fn texel_in_triangle(mesh: &Mesh, t: usize, (w, h): (u32, u32)) -> Option<(u32, u32, Vec3)> {
    let idx = &mesh.indices[t * 3..t * 3 + 3];
    let uv = [0, 1, 2].map(|k| mesh.uvs[idx[k] as usize] * Vec2::new(w as f32, h as f32));
    let centre = (uv[0] + uv[1] + uv[2]) / 3.0;
    let (x, y) = (centre.x.floor() as u32, centre.y.floor() as u32);
    let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
    let area = (uv[1] - uv[0]).perp_dot(uv[2] - uv[0]);
    let b = Vec3::new(
        (uv[1] - p).perp_dot(uv[2] - p) / area,
        (uv[2] - p).perp_dot(uv[0] - p) / area,
        (uv[0] - p).perp_dot(uv[1] - p) / area,
    );
    // Well inside, so the texel is the triangle's own and not padding or a neighbour's.
    (b.min_element() > 0.05).then_some((x, y, b))
}

#[test]
fn a_fine_sphere_baked_onto_a_coarse_one_gives_the_sphere_normals() {
    let high = primitives::uv_sphere(1.0, 192, 96);
    let low = primitives::uv_sphere(1.0, 12, 6);
    let size = (256, 128);
    let options = BakeOptions { width: size.0, height: size.1, ..BakeOptions::default() };
    let progress_calls = std::sync::atomic::AtomicUsize::new(0);
    let baked = bake(&high, &low, &options, &|_, total| {
        assert_eq!(total, size.1 as usize);
        progress_calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(progress_calls.into_inner(), size.1 as usize, "one progress call per row");
    assert_eq!(baked.missed, 0, "every ray from the coarse sphere meets the fine one");
    // A UV sphere's pole rows are triangles covering half their texels.
    assert!(baked.covered > (size.0 * size.1) as usize * 8 / 10, "{} texels covered", baked.covered);
    // The coarse sphere's faces are inside the fine one: heights from 0 at the shared vertices up to
    // the gap at a face's middle.
    assert!(baked.height_min > -2e-3 && baked.height_min < 0.01, "min {}", baked.height_min);
    assert!(baked.height_scale > 0.02 && baked.height_scale < 0.15, "scale {}", baked.height_scale);

    let (mut checked, mut worst_tangent, mut worst_object) = (0, 0.0f32, 0.0f32);
    for t in 0..low.indices.len() / 3 {
        let Some((x, y, b)) = texel_in_triangle(&low, t, size) else { continue };
        let idx = &low.indices[t * 3..t * 3 + 3];
        let point: Vec3 = (0..3).map(|k| low.positions[idx[k] as usize] * b[k]).sum();
        let expected = point.normalize();
        let decoded = decode_at(&low, t, b, decode_normal_rgba8(texel(&baked.tangent_normals, x, y)));
        worst_tangent = worst_tangent.max(decoded.angle_between(expected));
        let object = decode_normal_rgba8(texel(&baked.object_normals, x, y));
        worst_object = worst_object.max(object.angle_between(expected));
        checked += 1;
    }
    assert!(checked > 100, "only {checked} triangles had a texel well inside");
    // 8-bit texels round each component by up to 1/255: about 0.008 rad.
    assert!(worst_tangent < 0.02, "tangent-space map off by {worst_tangent} rad");
    assert!(worst_object < 0.02, "object-space map off by {worst_object} rad");
}

/// A bumpy, finely tessellated surface baked onto a flat quad and seen straight on through an
/// orthographic camera: each view ray is the ray the bake cast, so every pixel of the quad with its
/// baked map must show the normal the bumpy surface shows there — an exact oracle, up to 8-bit
/// texels and filtering.
#[test]
fn a_quad_with_its_baked_map_renders_the_normals_of_the_surface_baked_into_it() {
    let Some(ctx) = common::gl() else { return };
    let bumps = |uv: Vec2| {
        let (x, y) = (uv.x * std::f32::consts::TAU * 2.0, uv.y * std::f32::consts::TAU * 2.0);
        0.5 + 0.25 * (x.sin() + y.cos())
    };
    let low = primitives::quad(2.0, 2.0);
    let high =
        relief_core::displacement::displace(&relief_core::displacement::subdivide(&low, 7).unwrap(), 0.25, bumps)
            .unwrap();
    // The relief reaches 0.25 below the quad, past the default search distance (5 % of 2.8).
    let short =
        bake(&high, &low, &BakeOptions { width: 64, height: 64, ..BakeOptions::default() }, &|_, _| {}).unwrap();
    assert!(short.missed > 0, "the default distance cannot reach the deepest parts");
    let options = BakeOptions { width: 256, height: 256, max_distance: Some(0.3), ..BakeOptions::default() };
    let baked = bake(&high, &low, &options, &|_, _| {}).unwrap();
    assert_eq!(baked.missed, 0);
    assert!(
        (baked.height_min + 0.25).abs() < 0.01 && (baked.height_scale - 0.25).abs() < 0.01,
        "{} {}",
        baked.height_min,
        baked.height_scale
    );
    let scene = |mesh: Mesh, material: Material, textures| Scene {
        meshes: vec![std::sync::Arc::new(mesh)],
        textures,
        materials: vec![material],
        objects: vec![Object::new(0, 0, glam::Mat4::IDENTITY)],
        camera: common::ortho_camera(Vec3::ZERO, 2.0),
        ..Scene::default()
    };
    let size = 128;
    let truth = common::render(&ctx, &scene(high, Material::default(), vec![]), ViewMode::Normals, size, size);
    let mapped = Material { normal_texture: Some(0), normal_mode: NormalMapMode::TangentSpace, ..Material::default() };
    let baked_render = common::render(
        &ctx,
        &scene(low.clone(), mapped, vec![std::sync::Arc::new(baked.tangent_normals)]),
        ViewMode::Normals,
        size,
        size,
    );
    let flat = common::render(&ctx, &scene(low, Material::default(), vec![]), ViewMode::Normals, size, size);
    let diff = |a: &image::RgbaImage, b: &image::RgbaImage| {
        let (mut sum, mut n) = (0u64, 0u64);
        let mut errors = Vec::new();
        for (x, y, p) in a.enumerate_pixels() {
            // The displaced surface sits below the quad's plane; its edge pixels see past it.
            if x < 2 || y < 2 || x >= size - 2 || y >= size - 2 {
                continue;
            }
            let q = b.get_pixel(x, y);
            for c in 0..3 {
                let d = p[c].abs_diff(q[c]);
                sum += u64::from(d);
                errors.push(d);
            }
            n += 3;
        }
        errors.sort_unstable();
        (sum as f32 / n as f32, errors[errors.len() * 99 / 100])
    };
    let (baked_mean, baked_p99) = diff(&truth, &baked_render);
    let (flat_mean, _) = diff(&truth, &flat);
    eprintln!(
        "normal view against the bumpy surface: baked map {baked_mean:.2} (99th percentile {baked_p99}), flat {flat_mean:.2}"
    );
    if baked_mean > 1.5 || baked_p99 > 6 {
        for (name, image) in [("truth", &truth), ("baked", &baked_render), ("flat", &flat)] {
            image.save(common::artifact_dir().join(format!("bake-{name}.png"))).unwrap();
        }
    }
    assert!(baked_mean <= 1.5 && baked_p99 <= 6, "baked: mean {baked_mean}, 99th percentile {baked_p99}");
    assert!(flat_mean > 8.0 * baked_mean.max(0.5), "without the map: {flat_mean}");
}

/// Texel centres that fall exactly on the high mesh's grid lines, with rays along an axis: the
/// BVH's slab test must not lose them (0 · ∞ in its arithmetic once missed every ray here).
#[test]
fn rays_along_an_axis_through_grid_lines_still_hit() {
    let low = primitives::quad(2.0, 2.0);
    let high = relief_core::displacement::displace(
        &relief_core::displacement::subdivide(&low, 6).unwrap(),
        0.2,
        |uv: Vec2| 1.0 - (std::f32::consts::PI * uv.x).sin(),
    )
    .unwrap();
    // 16 texels across 2 units: centres at odd sixteenths, all on the 1/32 grid of level 6.
    let options = BakeOptions { width: 16, height: 16, max_distance: Some(0.3), ..BakeOptions::default() };
    let baked = bake(&high, &low, &options, &|_, _| {}).unwrap();
    assert_eq!((baked.covered, baked.missed), (256, 0));
    // The deepest and shallowest texel centres are at u = 7.5/16 and 0.5/16.
    let pi = std::f32::consts::PI;
    let expected = 0.2 * ((pi * 7.5 / 16.0).sin() - (pi * 0.5 / 16.0).sin());
    assert!((baked.height_scale - expected).abs() < 0.005, "{} vs {expected}", baked.height_scale);
}

#[test]
fn bad_inputs_are_refused_by_name() {
    let low = primitives::uv_sphere(1.0, 8, 4);
    let high = primitives::uv_sphere(1.0, 32, 16);
    let err = bake(&high, &low, &BakeOptions { width: 0, ..BakeOptions::default() }, &|_, _| {}).unwrap_err();
    assert_eq!(err, BakeError::Size { width: 0, height: 1024 });
    let mut no_uvs = low.clone();
    no_uvs.uvs.clear();
    assert_eq!(bake(&high, &no_uvs, &BakeOptions::default(), &|_, _| {}).unwrap_err(), BakeError::NoUvs);
    let mut broken = high.clone();
    broken.indices.push(u32::MAX);
    broken.indices.extend([0, 0]);
    let err = bake(&broken, &low, &BakeOptions::default(), &|_, _| {}).unwrap_err();
    assert!(matches!(err, BakeError::Mesh { which: "high", .. }), "{err:?}");
    assert!(err.to_string().starts_with("high mesh:"), "{err}");
}

/// The second half on the sphere itself: the fine sphere lit with its own normals, and the
/// coarse sphere lit through its baked tangent-space map, under one perspective camera and one set
/// of lights, must look the same wherever both cover the pixel and its neighbours (the coarse
/// sphere's silhouette is a polygon inside the fine one's circle).
///
/// The coarse sphere is faceted (hard edges, one normal per face), so the map has the whole curve
/// to restore: on a smooth UV sphere the interpolated vertex normals already are the radial
/// direction at every point of a face, and its baked map is flat. That smooth coarse sphere is
/// kept as the floor no normal map can go under: a pixel sees the coarse face, up to 1.7 % of the
/// radius inside the fine sphere, so it shows the normal of a slightly different point (parallax,
/// growing towards the silhouette). Without the map the facets show, and the same comparison must
/// come out at least 3 times worse and past twice the thresholds, so the thresholds can fail.
#[test]
fn a_coarse_sphere_with_its_baked_map_renders_like_the_fine_sphere() {
    use relief_core::light::{Attenuation, Light, LightKind};
    use relief_core::{Camera, Projection};

    let high = primitives::uv_sphere(1.0, 192, 96);
    let smooth = primitives::uv_sphere(1.0, 24, 12);
    let faceted = relief_core::normals::flat_normals(&smooth);
    let options = BakeOptions { width: 512, height: 256, ..BakeOptions::default() };
    let baked = bake(&high, &faceted, &options, &|_, _| {}).unwrap();
    assert_eq!(baked.missed, 0);

    let lights = vec![
        Light {
            kind: LightKind::Directional { direction: Vec3::new(-0.5, -0.6, -0.7).normalize() },
            color: Vec3::new(0.9, 0.85, 0.8),
            ambient: 0.05,
            range: None,
        },
        Light {
            kind: LightKind::Point {
                position: Vec3::new(1.8, -0.6, 2.2),
                attenuation: Attenuation { constant: 1.0, linear: 0.1, quadratic: 0.05 },
            },
            color: Vec3::new(0.3, 0.4, 0.7),
            ambient: 0.0,
            range: None,
        },
    ];
    let camera = Camera {
        position: Vec3::new(0.4, 0.5, 3.2),
        target: Vec3::ZERO,
        up: Vec3::Y,
        projection: Projection::Perspective { fov_y: 40f32.to_radians(), near: 0.5, far: 10.0 },
    };
    let surface = Material {
        diffuse: Vec3::new(0.8, 0.75, 0.7),
        ambient: Vec3::ONE,
        specular: Vec3::splat(0.5),
        shininess: 32.0,
        ..Material::default()
    };
    let scene = |mesh: &Mesh, material: Material, textures: Vec<_>| Scene {
        meshes: vec![std::sync::Arc::new(mesh.clone())],
        textures,
        materials: vec![material],
        objects: vec![Object::new(0, 0, glam::Mat4::IDENTITY)],
        lights: lights.clone(),
        camera,
    };
    let mapped = Material { normal_texture: Some(0), normal_mode: NormalMapMode::TangentSpace, ..surface.clone() };
    let fine = scene(&high, surface.clone(), vec![]);
    let cases = [
        ("baked", scene(&faceted, mapped, vec![std::sync::Arc::new(baked.tangent_normals)])),
        ("no map", scene(&faceted, surface.clone(), vec![])),
        ("smooth floor", scene(&smooth, surface, vec![])),
    ];

    let size = 256i64;
    for (backend, ctx) in common::contexts() {
        let render = |s: &Scene, view| common::render(&ctx, s, view, size as u32, size as u32);
        // Coverage from the normal view: n · 0.5 + 0.5 is never black, the clear colour is.
        let covered =
            |s: &Scene| render(s, ViewMode::Normals).pixels().map(|p| p[0] | p[1] | p[2] != 0).collect::<Vec<_>>();
        let (fine_cover, coarse_cover) = (covered(&fine), covered(&cases[1].1));
        let inside = |x: i64, y: i64| {
            x >= 0 && y >= 0 && x < size && y < size && {
                let i = (y * size + x) as usize;
                fine_cover[i] && coarse_cover[i]
            }
        };
        let mask: Vec<bool> = (0..size * size)
            .map(|i| (-1..=1).all(|dy| (-1..=1).all(|dx| inside(i % size + dx, i / size + dy))))
            .collect();
        let compared = mask.iter().filter(|&&m| m).count();
        assert!(compared > (size * size) as usize / 2, "{backend}: only {compared} pixels covered by both");

        let truth = render(&fine, ViewMode::Shaded);
        let rgb = |i: &image::RgbaImage| image::DynamicImage::ImageRgba8(i.clone()).into_rgb8();
        let flip_image = |i: &image::RgbImage| nv_flip::FlipImageRgb8::with_data(i.width(), i.height(), i.as_raw());
        let truth_rgb = rgb(&truth);
        // (mean FLIP, mean |difference| per channel out of 255), both over the masked pixels.
        let compare = |test: &image::RgbaImage| {
            let map = nv_flip::flip(flip_image(&truth_rgb), flip_image(&rgb(test)), nv_flip::DEFAULT_PIXELS_PER_DEGREE);
            let flip =
                map.to_vec().iter().zip(&mask).filter(|(_, m)| **m).map(|(v, _)| v).sum::<f32>() / compared as f32;
            let abs: u64 = (truth.pixels().zip(test.pixels()).zip(&mask))
                .filter(|(_, m)| **m)
                .map(|((a, b), _)| (0..3).map(|c| u64::from(a[c].abs_diff(b[c]))).sum::<u64>())
                .sum();
            (flip, abs as f32 / (3 * compared) as f32)
        };
        let images = cases.each_ref().map(|(_, s)| render(s, ViewMode::Shaded));
        let [baked_err, none_err, floor_err] = images.each_ref().map(compare);
        eprintln!(
            "{backend}: against the fine sphere over {compared} pixels, mean FLIP / mean |diff| (of 255): \
             baked map {:.4} / {:.2}, no map {:.4} / {:.2}, smooth coarse sphere (floor) {:.4} / {:.2}",
            baked_err.0, baked_err.1, none_err.0, none_err.1, floor_err.0, floor_err.1
        );
        let close = baked_err.0 <= 0.06 && baked_err.1 <= 2.5;
        let near_floor = baked_err.0 <= floor_err.0 + 0.02 && baked_err.1 <= floor_err.1 + 1.0;
        // Without the map: at least 3 times the baked error on both measures, past twice the
        // thresholds, and at least 5 times as far above the floor.
        let worse = none_err.0 >= (3.0 * baked_err.0).max(0.12)
            && none_err.1 >= (3.0 * baked_err.1).max(5.0)
            && none_err.0 - floor_err.0 >= 5.0 * (baked_err.0 - floor_err.0).max(0.002);
        if !(close && near_floor && worse) {
            let names = ["baked", "none", "floor"];
            for (name, image) in std::iter::once(("fine", &truth)).chain(names.into_iter().zip(&images)) {
                image.save(common::artifact_dir().join(format!("bake-sphere-{backend}-{name}.png"))).unwrap();
            }
        }
        assert!(close, "{backend}: baked map {baked_err:?}");
        assert!(near_floor, "{backend}: baked map {baked_err:?} against the floor {floor_err:?}");
        assert!(worse, "{backend}: without the map {none_err:?}, baked {baked_err:?}");
    }
}
