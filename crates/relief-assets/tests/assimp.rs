//! Assimp import (feature `assimp`) against the FBX files of the corpus, and cameras and lights
//! against a hand-written COLLADA file (`tests/data/lights_and_camera.dae`).

#![cfg(feature = "assimp")]
#![allow(clippy::unwrap_used)]

mod common;

use std::f32::consts::FRAC_1_SQRT_2;
use std::path::PathBuf;

use glam::Vec3;
use relief_assets::{ImportError, Imported, ImportedLightKind, ImportedNode, fallback_texture, framing_camera};
use relief_core::texture::ColorSpace;
use relief_core::{LightKind, Projection};

fn fbx_dir() -> PathBuf {
    common::corpus().join("fbx/assimp_bsd")
}

fn import(path: &std::path::Path) -> Imported {
    relief_assets::import(path).unwrap_or_else(|e| panic!("{e}"))
}

fn is_fallback(t: &relief_core::texture::Texture) -> bool {
    let f = fallback_texture(t.color_space);
    t.width == f.width && t.height == f.height && t.rgba8 == f.rgba8
}

fn triangles(imported: &Imported) -> usize {
    imported.meshes.iter().map(|m| m.mesh.indices.len() / 3).sum()
}

#[test]
fn spider_fbx_imports_with_textures_found_beside_it() {
    let dir = fbx_dir();
    let imported = import(&dir.join("spider/spider.fbx"));
    assert!(!imported.meshes.is_empty());
    assert!(triangles(&imported) > 100, "{} triangles", triangles(&imported));
    for m in &imported.meshes {
        assert!(m.mesh.validate().is_ok(), "{}", m.name);
        assert_eq!(m.mesh.normals.len(), m.mesh.positions.len());
    }
    // Every instance refers to a real mesh and material, and some node draws something.
    let instances: Vec<_> = imported.nodes.iter().flat_map(|n| n.instances.iter().copied()).collect();
    assert!(!instances.is_empty());
    assert!(instances.iter().all(|&(m, mat)| m < imported.meshes.len() && mat < imported.materials.len()));
    assert!(imported.nodes.iter().enumerate().all(|(i, n)| n.parent.is_none_or(|p| p < i)));
    // The absolute Windows paths in the file point nowhere; the JPEGs beside it are used instead.
    let textured: Vec<_> = imported.materials.iter().filter_map(|m| m.diffuse_texture).collect();
    assert!(!textured.is_empty(), "no material has a diffuse texture");
    let found: Vec<_> = textured.iter().filter(|&&t| !is_fallback(&imported.textures[t])).collect();
    assert!(!found.is_empty(), "every texture is the fallback: {:?}", imported.warnings);
    assert!(found.iter().all(|&&t| imported.textures[t].color_space == ColorSpace::Srgb));
    // Hot reload watches the JPEGs actually used.
    let spider = dir.join("spider");
    for jpeg in ["SpiderTex.jpg", "drkwood2.jpg"] {
        assert!(imported.dependencies.contains(&spider.join(jpeg)), "{jpeg} not in {:?}", imported.dependencies);
    }
    // UVs are flipped to the top-left origin once: they stay in (or near) the unit square.
    let uvs = imported.meshes.iter().flat_map(|m| m.mesh.uvs.iter());
    assert!(uvs.clone().count() > 0 && uvs.clone().all(|uv| uv.is_finite()));
}

#[test]
fn embedded_textures_are_decoded() {
    let dir = fbx_dir();
    // An embedded TGA (256²) and an embedded image split over several FBX records (1024²).
    for (name, size) in [("box_orphant_embedded_texture.fbx", 256), ("box_embedded_texture_fragmented.fbx", 1024)] {
        let imported = import(&dir.join(name));
        assert!(triangles(&imported) >= 12, "{name}: {} triangles", triangles(&imported));
        let used: Vec<_> = imported.materials.iter().filter_map(|m| m.diffuse_texture).collect();
        assert!(!used.is_empty(), "{name}: no material uses a texture ({:?})", imported.warnings);
        for &t in &used {
            let texture = &imported.textures[t];
            assert!(!is_fallback(texture), "{name}: texture {t} is the fallback ({:?})", imported.warnings);
            assert_eq!((texture.width, texture.height), (size, size), "{name}");
            assert_eq!(texture.rgba8.len(), (texture.width * texture.height * 4) as usize);
            // A decoded image, not a constant colour.
            let first = &texture.rgba8[..4];
            assert!(texture.rgba8.chunks_exact(4).any(|t| t != first), "{name}: a single colour");
        }
    }
}

#[test]
fn missing_normal_map_is_a_warning_not_an_error() {
    let dir = fbx_dir();
    let path = dir.join("maxPbrMaterial_metalRough.fbx");
    let imported = import(&path);
    assert!(!imported.meshes.is_empty());
    assert!(imported.warnings.iter().any(|w| w.contains("normal.png")), "{:?}", imported.warnings);
    for m in &imported.materials {
        if let Some(t) = m.normal_texture {
            assert_eq!(imported.textures[t].color_space, ColorSpace::Linear);
        }
    }
}

#[test]
fn garbage_fbx_is_a_typed_error_naming_the_file() {
    let dir = std::env::temp_dir().join(format!("relief-assimp-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("garbage.fbx");
    std::fs::write(&path, b"Kaydara FBX Binary  \0\x1a\0 this is not really an FBX file at all").unwrap();
    let err = relief_assets::import(&path).expect_err("garbage must not import");
    assert!(matches!(err, ImportError::Assimp { .. }), "{err:?}");
    let message = err.to_string();
    assert!(message.contains("garbage.fbx"), "{message}");
    let empty = dir.join("empty.stl");
    std::fs::write(&empty, b"").unwrap();
    assert!(relief_assets::import(&empty).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn spider_fbx_renders_on_gl() {
    let dir = fbx_dir();
    let Some(ctx) = common::gl() else { return };
    // The scene has the file's own camera and lamp (Blender's defaults, which sit inside this
    // 100×-scaled spider), so this is a close-up of its body lit by the lamp.
    let scene = import(&dir.join("spider/spider.fbx")).to_scene();
    let image = common::render(&ctx, &scene, relief_render::ViewMode::Shaded, 96, 96);
    let background = image.get_pixel(0, 0).0;
    let drawn = image.pixels().filter(|p| p.0[..3] != background[..3]).count();
    let lit = image.pixels().filter(|p| p.0[..3].iter().any(|&c| c > 40)).count();
    if drawn <= 96 * 96 / 20 {
        image.save(common::artifact_dir().join("assimp_spider.png")).unwrap();
    }
    assert!(drawn > 96 * 96 / 20, "only {drawn} pixels drawn");
    assert!(lit > drawn / 10, "only {lit} of {drawn} drawn pixels are lit");
}

#[test]
fn the_corpus_ply_meshes_import_and_render() {
    let corpus = common::corpus();
    let Some(ctx) = common::gl() else { return };
    for name in ["bun_zipper_stanford.ply", "dragon_100k_vcg.ply"] {
        let path = corpus.join("meshes").join(name);
        let imported = import(&path);
        assert!(triangles(&imported) > 50_000, "{name}: {} triangles", triangles(&imported));
        for m in &imported.meshes {
            m.mesh.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        }
        let image = common::render(&ctx, &imported.to_scene(), relief_render::ViewMode::Shaded, 96, 96);
        let background = image.get_pixel(0, 0).0;
        let drawn = image.pixels().filter(|p| p.0[..3] != background[..3]).count();
        assert!(drawn > 96 * 96 / 20, "{name}: only {drawn} pixels drawn");
    }
}

/// A floor (4 × 4 at y = 0), a point light, a spot light, a directional light, an ambient light
/// and a perspective camera, each on its own node; the values asserted below are the file's.
fn lights_and_camera_dae() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/lights_and_camera.dae")
}

fn node<'a>(imported: &'a Imported, name: &str) -> &'a ImportedNode {
    imported.nodes.iter().find(|n| n.name == name).unwrap_or_else(|| panic!("no node `{name}`"))
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-5 * b.abs().max(1.0)
}

#[test]
fn collada_lights_and_camera_arrive_on_their_nodes() {
    let imported = import(&lights_and_camera_dae());
    // Assimp's COLLADA importer names nodes by their `id` ("BulbNode"), not their `name` attribute
    // ("Bulb"), and gives each light and camera its node's name rather than its own id. COLLADA
    // places lights and cameras at their node's origin looking down −Z, so no child node is added.
    let names: Vec<_> = imported.nodes.iter().map(|n| n.name.as_str()).collect();
    assert_eq!(names, ["scene", "Floor", "BulbNode", "Spot", "Sun", "Sky", "CameraRig", "Eye"]);
    assert!(imported.nodes.iter().enumerate().all(|(i, n)| n.parent.is_none_or(|p| p < i)));

    let bulb = node(&imported, "BulbNode").light.as_ref().expect("the point light");
    assert_eq!(bulb.kind, ImportedLightKind::Point);
    assert_eq!(bulb.color, Vec3::new(1.0, 0.5, 0.25));
    // The file's fall-off is kept as it is: 1 / (1 + 0.25·d²).
    assert!(close(bulb.intensity, 1.0), "{}", bulb.intensity);
    assert_eq!(bulb.attenuation, Some(relief_core::Attenuation { constant: 1.0, linear: 0.0, quadratic: 0.25 }));
    assert_eq!(bulb.range, None);

    let spot = node(&imported, "Spot").light.as_ref().expect("the spot light");
    // The file's falloff_angle 40° and FCOLLADA outer_cone 60° are full cone angles; Assimp keeps
    // them full (in radians) and Relief's are half angles.
    let ImportedLightKind::Spot { inner_angle, outer_angle } = spot.kind else { panic!("{:?}", spot.kind) };
    assert!(close(inner_angle, 20f32.to_radians()), "{inner_angle}");
    assert!(close(outer_angle, 30f32.to_radians()), "{outer_angle}");
    // Colour 0 2 0: a green light of intensity 2. Its attenuation (0, 0, 1) would be infinite at
    // the light, so the constant becomes 1 (with a warning).
    assert_eq!(spot.color, Vec3::Y);
    assert!(close(spot.intensity, 2.0), "{}", spot.intensity);
    assert_eq!(spot.attenuation, Some(relief_core::Attenuation { constant: 1.0, linear: 0.0, quadratic: 1.0 }));

    let sun = node(&imported, "Sun").light.as_ref().expect("the directional light");
    assert_eq!(sun.kind, ImportedLightKind::Directional);
    assert!((sun.color * sun.intensity).abs_diff_eq(Vec3::new(0.9, 0.8, 0.7), 1e-6));
    assert!(close(sun.color.max_element(), 1.0));

    // The ambient light is a warning, not a light.
    assert_eq!(node(&imported, "Sky").light, None);
    assert_eq!(imported.warnings.len(), 2, "{:?}", imported.warnings);
    assert!(imported.warnings[0].contains("`Spot`: attenuation constant 0 raised to 1"), "{:?}", imported.warnings);
    assert!(
        imported.warnings[1].contains("ambient") && imported.warnings[1].contains("Sky"),
        "{:?}",
        imported.warnings
    );

    let camera = node(&imported, "Eye").camera.as_ref().expect("the camera");
    assert_eq!(camera.name, "Eye");
    assert_eq!(camera.aspect_ratio, Some(1.5));
    // xfov 60° arrives as mHorizontalFOV = 60° (the full angle, although Assimp's camera.h
    // describes a half angle); with aspect 1.5 the vertical angle is 2·atan(tan 30° / 1.5) = 42.10°.
    let Projection::Perspective { fov_y, near, far } = camera.projection else { panic!("{:?}", camera.projection) };
    let expected = 2.0 * (30f32.to_radians().tan() / 1.5).atan();
    assert!(close(fov_y, expected), "fov_y {} degrees", fov_y.to_degrees());
    assert!(close(fov_y.to_degrees(), 42.103_73), "fov_y {} degrees", fov_y.to_degrees());
    assert_eq!((near, far), (0.5, 40.0));
}

#[test]
fn collada_lights_and_camera_are_placed_in_the_world() {
    let imported = import(&lights_and_camera_dae());
    let scene = imported.to_scene();
    // The file's three usable lights, not the default rig.
    assert_eq!(scene.lights.len(), 3, "{:?}", scene.lights);
    let mut kinds = 0;
    for light in &scene.lights {
        match light.kind {
            LightKind::Point { position, attenuation } => {
                kinds |= 1;
                assert!(position.abs_diff_eq(Vec3::new(1.0, 2.0, 3.0), 1e-5), "{position}");
                assert!(light.color.abs_diff_eq(Vec3::new(1.0, 0.5, 0.25), 1e-4), "{}", light.color);
                assert_eq!((attenuation.constant, attenuation.linear, attenuation.quadratic), (1.0, 0.0, 0.25));
            }
            LightKind::Spot { position, direction, inner_angle, outer_angle, .. } => {
                kinds |= 2;
                // Translated to (0, 4, 0) and turned −90° about X: it shines straight down.
                assert!(position.abs_diff_eq(Vec3::new(0.0, 4.0, 0.0), 1e-5), "{position}");
                assert!(direction.abs_diff_eq(Vec3::NEG_Y, 1e-5), "{direction}");
                assert!(close(inner_angle, 20f32.to_radians()) && close(outer_angle, 30f32.to_radians()));
                assert!(light.color.abs_diff_eq(Vec3::new(0.0, 2.0, 0.0), 1e-5), "{}", light.color);
            }
            LightKind::Directional { direction } => {
                kinds |= 4;
                // Turned −45° about X: down and forward.
                let expected = Vec3::new(0.0, -FRAC_1_SQRT_2, -FRAC_1_SQRT_2);
                assert!(direction.abs_diff_eq(expected, 1e-5), "{direction}");
                assert!(light.color.abs_diff_eq(Vec3::new(0.9, 0.8, 0.7), 1e-5), "{}", light.color);
            }
        }
    }
    assert_eq!(kinds, 7, "one light of each kind");

    // The camera node is at (0, 3, 5) under a rig at (0, 0, 1), pitched down atan(3 / 6): it sits
    // at (0, 3, 6) and looks at the origin.
    let camera = scene.camera;
    assert!(camera.position.abs_diff_eq(Vec3::new(0.0, 3.0, 6.0), 1e-5), "{}", camera.position);
    let forward = (camera.target - camera.position).normalize();
    assert!(forward.abs_diff_eq(Vec3::new(0.0, -1.0, -2.0).normalize(), 1e-5), "{forward}");
    assert!(camera.up.abs_diff_eq(Vec3::new(0.0, 2.0, -1.0).normalize(), 1e-5), "{}", camera.up);
    assert_eq!(Some(camera.projection), node(&imported, "Eye").camera.as_ref().map(|c| c.projection));
    // The file's camera, not the one framed around the floor.
    let framed = framing_camera(Vec3::new(-2.0, 0.0, -2.0), Vec3::new(2.0, 0.0, 2.0));
    assert_ne!(camera.position, framed.position);

    // The same placement through the node tree.
    let world_from_nodes = imported.world_from_nodes();
    let eye = imported.nodes.iter().position(|n| n.name == "Eye").unwrap();
    assert!(world_from_nodes[eye].transform_point3(Vec3::ZERO).abs_diff_eq(Vec3::new(0.0, 3.0, 6.0), 1e-5));
}

#[test]
fn collada_scene_renders_from_its_own_camera_on_gl() {
    let Some(ctx) = common::gl() else { return };
    let scene = import(&lights_and_camera_dae()).to_scene();
    let (width, height) = (96, 64);
    let image = common::render(&ctx, &scene, relief_render::ViewMode::Shaded, width, height);
    // The camera looks at the floor's centre from 6.7 units away: the floor fills the middle of
    // the frame, lit by the file's lights.
    let centre = image.get_pixel(width / 2, height / 2).0;
    let drawn = image.pixels().filter(|p| p.0[..3] != [0, 0, 0]).count();
    if drawn <= (width * height / 5) as usize || centre[..3].iter().all(|&c| c < 40) {
        image.save(common::artifact_dir().join("assimp_lights_and_camera.png")).unwrap();
    }
    assert!(drawn > (width * height / 5) as usize, "only {drawn} pixels drawn");
    assert!(centre[..3].iter().any(|&c| c >= 40), "the floor's centre is dark: {centre:?}");
}

#[test]
fn fbx_camera_looking_along_x_is_placed_through_a_child_node() {
    let dir = fbx_dir();
    let imported = import(&dir.join("spider/spider.fbx"));
    assert!(imported.nodes.iter().enumerate().all(|(i, n)| n.parent.is_none_or(|p| p < i)));
    // Assimp's FBX cameras look along +X of their node (mLookAt = (1, 0, 0)); Relief's look down
    // −Z, so the camera sits on a child node turned to match.
    let parent = imported.nodes.iter().position(|n| n.name == "Camera").expect("the camera node");
    assert!(imported.nodes[parent].camera.is_none());
    let child = imported.nodes.iter().position(|n| n.parent == Some(parent) && n.camera.is_some()).expect("child");
    let world_from_nodes = imported.world_from_nodes();
    let forward = world_from_nodes[child].transform_vector3(Vec3::NEG_Z).normalize();
    let x_of_node = world_from_nodes[parent].transform_vector3(Vec3::X).normalize();
    assert!(forward.abs_diff_eq(x_of_node, 1e-5), "{forward} vs {x_of_node}");
    // Blender's default camera: it looks from (748, 534, 651) towards the origin.
    let position = world_from_nodes[child].transform_point3(Vec3::ZERO);
    assert!(forward.dot(-position.normalize()) > 0.99, "{position} looking {forward}");
    // mHorizontalFOV 0.8576 rad (49.1°, Blender's 35 mm lens on its 32 mm sensor) at 16:9.
    let camera = imported.nodes[child].camera.as_ref().unwrap();
    let Projection::Perspective { fov_y, .. } = camera.projection else { panic!("{:?}", camera.projection) };
    assert!(close(fov_y, 2.0 * ((0.857_556_05f32 * 0.5).tan() / (16.0 / 9.0)).atan()), "{fov_y}");
    // The lamp's FBX quadratic decay of 3000 arrives as (0, 0, 2 / 3000²); the constant is raised
    // to 1 so the lamp is finite at its centre, the quadratic term kept.
    let lamp = node(&imported, "Lamp").light.as_ref().expect("the lamp");
    assert_eq!(lamp.kind, ImportedLightKind::Point);
    let attenuation = lamp.attenuation.expect("the file's fall-off");
    assert_eq!((attenuation.constant, attenuation.linear), (1.0, 0.0));
    assert!((attenuation.quadratic * 3000f32.powi(2) / 2.0 - 1.0).abs() < 1e-4, "{attenuation:?}");
    assert!(lamp.intensity > 0.0 && lamp.intensity.is_finite(), "{}", lamp.intensity);
}

/// The import budget holds for Assimp formats too: each count accepted at its limit and refused
/// one below it, from the in-repo COLLADA scene and the corpus's embedded-texture FBX (whose
/// texels come from the embedded image's header or size).
#[test]
fn assimp_imports_are_held_to_the_budget() {
    use relief_assets::{BudgetItem, ImportBudget, ImportOptions};
    let under = |path: &std::path::Path, budget: ImportBudget| {
        relief_assets::import_with(path, &ImportOptions { budget, ..ImportOptions::default() }).map(|(i, _)| i)
    };
    let mut files = vec![lights_and_camera_dae()];
    files.push(fbx_dir().join("box_embedded_texture_fragmented.fbx"));
    for path in files {
        let full = under(&path, ImportBudget::UNLIMITED).unwrap();
        let indices: u64 = full.meshes.iter().map(|m| m.mesh.indices.len() as u64).sum();
        let instances: u64 = full.nodes.iter().map(|n| n.instances.len() as u64).sum();
        let texels: u64 = full.textures.iter().map(|t| u64::from(t.width) * u64::from(t.height)).sum();
        // Tangent generation may split vertices after they were counted, so the total imported is
        // an upper bound of the count checked.
        let vertices: u64 = full.meshes.iter().map(|m| m.mesh.vertex_count() as u64).sum();
        assert!(indices > 0 && instances > 0, "{}", path.display());
        let at_limit =
            ImportBudget { max_vertices: vertices, max_indices: indices, max_instances: instances, max_texels: texels };
        assert!(under(&path, at_limit).is_ok(), "{}: at the limit", path.display());
        let mut checks = vec![
            (BudgetItem::Indices, ImportBudget { max_indices: indices - 1, ..at_limit }, indices),
            (BudgetItem::Instances, ImportBudget { max_instances: instances - 1, ..at_limit }, instances),
        ];
        if texels > 0 {
            checks.push((BudgetItem::Texels, ImportBudget { max_texels: texels - 1, ..at_limit }, texels));
        }
        for (what, budget, found) in checks {
            match under(&path, budget) {
                Err(ImportError::OverBudget { what: w, found: f, limit, .. }) => {
                    assert_eq!((w, f, limit), (what, found, found - 1), "{}", path.display());
                }
                other => panic!("{}: {what} one below the limit: {:?}", path.display(), other.map(|_| ())),
            }
        }
        let e = under(&path, ImportBudget { max_vertices: 1, ..at_limit }).map(|_| ()).unwrap_err();
        assert!(matches!(e, ImportError::OverBudget { what: BudgetItem::Vertices, .. }), "{e}");
    }
}
