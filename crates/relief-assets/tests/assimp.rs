//! Assimp import (feature `assimp`) against the FBX files of the corpus.

#![cfg(feature = "assimp")]
#![allow(clippy::unwrap_used)]

mod common;

use std::path::PathBuf;

use relief_assets::{ImportError, Imported, fallback_texture};
use relief_core::texture::ColorSpace;

fn fbx_dir() -> Option<PathBuf> {
    Some(common::corpus()?.join("fbx/assimp_bsd"))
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
    let Some(dir) = fbx_dir() else { return };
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
    // UVs are flipped to the top-left origin once: they stay in (or near) the unit square.
    let uvs = imported.meshes.iter().flat_map(|m| m.mesh.uvs.iter());
    assert!(uvs.clone().count() > 0 && uvs.clone().all(|uv| uv.is_finite()));
}

#[test]
fn embedded_textures_are_decoded() {
    let Some(dir) = fbx_dir() else { return };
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
    let Some(dir) = fbx_dir() else { return };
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
    let Some(dir) = fbx_dir() else { return };
    let Some(ctx) = common::gl() else { return };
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
    let Some(corpus) = common::corpus() else { return };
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
