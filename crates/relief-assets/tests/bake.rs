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
