//! Every glTF and OBJ asset of the shared corpus imports into valid meshes, materials and scenes,
//! and facts the corpus's MANIFEST states hold after import.

#![allow(clippy::unwrap_used)]

mod common;

use common::files;

use std::path::Path;

use relief_core::texture::ColorSpace;
use relief_core::world::{EntityKind, World};

#[test]
fn every_gltf_and_obj_asset_imports() {
    let corpus = common::corpus();
    let mut paths = Vec::new();
    files(&corpus, &["gltf", "glb", "obj"], &mut paths);
    assert!(paths.len() >= 20, "expected the whole corpus, found {} files", paths.len());
    for path in &paths {
        let imported = relief_assets::import(path).unwrap_or_else(|e| panic!("{e}"));
        let name = path.strip_prefix(&corpus).unwrap().display().to_string();
        assert!(!imported.meshes.is_empty(), "{name}: no meshes");
        for m in &imported.meshes {
            m.mesh.validate().unwrap_or_else(|e| panic!("{name}: {}: {e}", m.name));
            assert!(m.mesh.triangle_count() > 0, "{name}: {} has no triangles", m.name);
            assert!(m.mesh.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-2), "{name}: unit normals");
        }
        let scene = imported.to_scene();
        scene.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!scene.objects.is_empty() && !scene.lights.is_empty(), "{name}: drawable with lights");
        let triangles: usize = imported.meshes.iter().map(|m| m.mesh.triangle_count()).sum();
        println!(
            "{name}: {} meshes, {triangles} triangles, {} textures, {} warnings {:?}",
            imported.meshes.len(),
            imported.textures.len(),
            imported.warnings.len(),
            imported.warnings
        );
        // The corpus is complete: nothing in it should need a fallback texture.
        assert!(!imported.warnings.iter().any(|w| w.contains("checker")), "{name}: {:?}", imported.warnings);
        // Its normal maps all store three channels: none is taken for a two-channel one.
        assert!(!imported.warnings.iter().any(|w| w.contains("two-channel")), "{name}: {:?}", imported.warnings);
        assert!(!imported.materials.iter().any(|m| m.normal_two_channel), "{name}: a material read as two-channel");
    }
}

/// What detecting two-channel normal maps costs the big models' imports (printed; run with
/// `--nocapture`): the median of six imports with it on and off, alternating which goes first, and
/// the check alone.
#[test]
fn two_channel_detection_costs_the_helmets_little() {
    use relief_assets::{ImportOptions, import_with};
    let corpus = common::corpus();
    for relative in ["gltf/DamagedHelmet/glTF/DamagedHelmet.gltf", "gltf/FlightHelmet/glTF-512px/FlightHelmet.gltf"] {
        let path = corpus.join(relative);
        // The MANIFEST lists both, and the corpus is the repository's: a missing one is a broken checkout.
        assert!(path.is_file(), "{relative} is missing from the corpus");
        let (mut on, mut off, mut inside) = (Vec::new(), Vec::new(), Vec::new());
        for run in 0..6 {
            // Alternating which goes first, so that neither always follows the other.
            for detect in [run % 2 == 0, run % 2 == 1] {
                let times = if detect { &mut on } else { &mut off };
                let options = ImportOptions { detect_two_channel: detect, ..ImportOptions::default() };
                let (imported, timings) = import_with(&path, &options).unwrap();
                assert!(!imported.materials.iter().any(|m| m.normal_two_channel), "{relative}");
                times.push(timings.total.as_secs_f64() * 1e3);
                if detect {
                    inside.push(timings.two_channel.as_secs_f64() * 1e3);
                }
            }
        }
        let median = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let (on, off, inside) = (median(&mut on), median(&mut off), median(&mut inside));
        // The check alone, on every normal map the import checks.
        let imported = relief_assets::import(&path).unwrap();
        let checking = std::time::Instant::now();
        let mut maps: Vec<usize> = imported.materials.iter().filter_map(|m| m.normal_texture).collect();
        maps.dedup();
        for &t in &maps {
            assert!(!relief_assets::texture_tools::is_two_channel_rgba8(&imported.textures[t].rgba8));
        }
        let check = checking.elapsed().as_secs_f64() * 1e3;
        // The worst case, a map whose blue is constant (read in full): the RG copy of the first,
        // which must be found.
        let first = &imported.textures[maps[0]];
        let rg: Vec<u8> = first.rgba8.chunks_exact(4).flat_map(|t| [t[0], t[1], 0, 255]).collect();
        let checking = std::time::Instant::now();
        assert!(relief_assets::texture_tools::is_two_channel_rgba8(&rg), "{relative}: its RG copy");
        let worst = checking.elapsed().as_secs_f64() * 1e3;
        println!(
            "{relative}: import {off:.1} ms without detection, {on:.1} ms with ({:+.1} ms, of which the detection {inside:.2} ms); the check alone {check:.2} ms \
             over {} normal maps, {worst:.1} ms on the {}×{} RG copy of the first",
            on - off,
            maps.len(),
            first.width,
            first.height
        );
    }
}

#[test]
fn manifest_facts_hold_after_import() {
    let corpus = common::corpus();
    let gltf = corpus.join("gltf");
    let triangles = |i: &relief_assets::Imported| i.meshes.iter().map(|m| m.mesh.triangle_count()).sum::<usize>();

    let ntt = relief_assets::import(gltf.join("NormalTangentTest/glTF/NormalTangentTest.gltf")).unwrap();
    assert_eq!(triangles(&ntt), 7774);
    for form in ["glTF-Binary/NormalTangentTest.glb", "glTF-Embedded/NormalTangentTest.gltf"] {
        let other = relief_assets::import(gltf.join("NormalTangentTest").join(form)).unwrap();
        assert_eq!(other.meshes, ntt.meshes, "{form}: the same geometry as the .gltf + .bin form");
        assert_eq!(other.textures, ntt.textures, "{form}: the same textures");
    }

    let helmet = relief_assets::import(gltf.join("DamagedHelmet/glTF-Binary/DamagedHelmet.glb")).unwrap();
    assert_eq!(triangles(&helmet), 15452);
    let m = &helmet.materials[0];
    // Colour space follows use: base colour and emissive sRGB, the rest linear.
    let space = |t: Option<usize>| helmet.textures[t.unwrap()].color_space;
    assert_eq!(space(m.diffuse_texture), ColorSpace::Srgb);
    assert_eq!(space(m.emissive_texture), ColorSpace::Srgb);
    assert_eq!(space(m.normal_texture), ColorSpace::Linear);
    assert_eq!(space(m.occlusion_texture), ColorSpace::Linear);
    assert_eq!(space(m.metallic_roughness_texture), ColorSpace::Linear);
    assert!(!helmet.meshes[0].tangents_supplied, "generated with MikkTSpace");

    let bottle = relief_assets::import(gltf.join("WaterBottle/glTF/WaterBottle.gltf")).unwrap();
    let mirrored: usize = bottle.meshes.iter().map(|m| m.mesh.tangents.iter().filter(|t| t.w < 0.0).count()).sum();
    assert_eq!(mirrored, 82, "82 of 2,549 vertices have w = −1");
    assert_eq!(bottle.meshes[0].mesh.vertex_count(), 2549);

    let flight = relief_assets::import(gltf.join("FlightHelmet/glTF-512px/FlightHelmet.gltf")).unwrap();
    assert_eq!(triangles(&flight), 94722);
    assert_eq!(flight.materials.len(), 6);
    assert!(flight.materials.iter().all(|m| m.normal_texture.is_some()));
    assert!(flight.materials.iter().any(|m| m.is_blended()), "the lenses blend");

    let bunny = relief_assets::import(corpus.join("meshes/stanford-bunny.obj")).unwrap();
    assert_eq!(triangles(&bunny), 69451);
}

#[test]
fn instantiate_builds_the_node_tree_as_entities() {
    let corpus = common::corpus();
    let imported = relief_assets::import(corpus.join("gltf/FlightHelmet/glTF-512px/FlightHelmet.gltf")).unwrap();
    let world = World::new();
    let group = world.spawn(world.root(), EntityKind::Entity, "helmet").unwrap();
    let entities = imported.instantiate(&world, group).unwrap();
    assert_eq!(entities.len(), imported.nodes.len());
    for (node, &id) in imported.nodes.iter().zip(&entities) {
        assert_eq!(world.name(id).unwrap(), node.name);
        let parent = node.parent.map_or(group, |p| entities[p]);
        assert_eq!(world.parent(id).unwrap(), Some(parent));
        let models = world.children(id).unwrap().into_iter().filter(|&c| world.kind(c).unwrap() == EntityKind::Model);
        assert_eq!(models.count(), node.instances.len());
    }
    let snapshot = world.snapshot();
    snapshot.validate().unwrap();
    let direct = imported.to_scene();
    assert_eq!(snapshot.objects.len(), direct.objects.len());
    for (a, b) in snapshot.objects.iter().zip(&direct.objects) {
        assert!(a.world_from_local.abs_diff_eq(b.world_from_local, 1e-5));
        assert_eq!(*snapshot.meshes[a.mesh], *direct.meshes[b.mesh]);
    }
}

/// NormalTangentMirrorTest's TANGENT accessor, read by the `gltf` crate's own reader, is exactly
/// what the import hands to the renderer.
#[test]
fn supplied_tangents_are_the_accessor_data_unchanged() {
    let corpus = common::corpus();
    let path = corpus.join("gltf/NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb");
    let gltf = gltf::Gltf::open(&path).unwrap();
    let blob = gltf.blob.as_deref().unwrap();
    let primitive = gltf.meshes().next().unwrap().primitives().next().unwrap();
    let reader = primitive.reader(|_| Some(blob));
    let stored: Vec<glam::Vec4> = reader.read_tangents().unwrap().map(glam::Vec4::from_array).collect();
    let imported = relief_assets::import(&path).unwrap();
    assert_eq!(imported.meshes[0].mesh.tangents, stored);
    assert_eq!(stored.iter().filter(|t| t.w < 0.0).count(), 80, "the MANIFEST's 80 mirrored vertices");
}

#[test]
fn every_gltf_and_obj_asset_renders() {
    // Imported, framed by the default camera and light rig, drawn: each must cover a fair share of
    // the image with lit pixels, so a model that imports but draws nothing (or black) fails.
    let corpus = common::corpus();
    let Some(ctx) = common::gl() else { return };
    let mut paths = Vec::new();
    files(&corpus, &["gltf", "glb", "obj"], &mut paths);
    let mut awaiting_skinning = Vec::new();
    for path in &paths {
        let name = path.strip_prefix(&corpus).unwrap().display().to_string();
        // A skinned mesh is placed by its joints, not its node (glTF 2.0 §3.7.3.1), and a morphed
        // one may rest far from its targets, so until skeletal animation lands their bind poses are
        // not a fair picture to judge. They still import (`every_gltf_and_obj_asset_imports`).
        if is_skinned_or_morphed(path) {
            awaiting_skinning.push(name);
            continue;
        }
        let scene = relief_assets::import(path).unwrap_or_else(|e| panic!("{e}")).to_scene();
        let image = common::render(&ctx, &scene, relief_render::ViewMode::Shaded, 96, 96);
        let background = image.get_pixel(0, 0).0;
        let drawn = image.pixels().filter(|p| p.0[..3] != background[..3]).count();
        let lit = image.pixels().filter(|p| p.0[..3].iter().any(|&c| c > 40)).count();
        assert!(drawn > 96 * 96 / 20, "{name}: only {drawn} pixels drawn");
        assert!(lit > drawn / 10, "{name}: only {lit} of {drawn} drawn pixels are lit");
    }
    if !awaiting_skinning.is_empty() {
        eprintln!(
            "\n*** NOTICE: not rendered until skeletal and morph animation exist (they import): {}\n",
            awaiting_skinning.join(", ")
        );
    }
    assert!(awaiting_skinning.len() <= 3, "only the MANIFEST's three animated files may wait: {awaiting_skinning:?}");
}

/// Whether a glTF file has a skin or a morph target.
fn is_skinned_or_morphed(path: &Path) -> bool {
    let Some(ext) = path.extension().and_then(|e| e.to_str()) else { return false };
    if ext == "obj" {
        return false;
    }
    let Ok(gltf) = gltf::Gltf::open(path) else { return false };
    gltf.skins().next().is_some() || gltf.meshes().any(|m| m.primitives().any(|p| p.morph_targets().next().is_some()))
}
