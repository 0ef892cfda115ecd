//! The texture tools against data nobody here made: `inspect` classifies the corpus textures, their
//! green-flipped copies and their sRGB-encoded copies; object ↔ tangent conversion round-trips on a
//! curved mesh and agrees with the sphere's own geometry.

#![allow(clippy::unwrap_used)]

mod common;

use std::path::Path;

use relief_assets::ImportBudget;
use relief_assets::texture_tools::{self, ColourTags, Convention, Encoding, TextureKind, inspect_rgba8};

fn load(path: &Path) -> (u32, u32, Vec<u8>, ColourTags) {
    let source = texture_tools::SourceImage::read(path, &ImportBudget::default()).unwrap();
    let (w, h) = source.size();
    (w, h, source.decode_rgba8().unwrap(), ColourTags::of_png(source.bytes()))
}

fn srgb_encoded(rgba8: &[u8]) -> Vec<u8> {
    rgba8
        .chunks_exact(4)
        .flat_map(|t| {
            let e = |c: u8| (relief_core::colour::linear_to_srgb(f32::from(c) / 255.0) * 255.0).round() as u8;
            [e(t[0]), e(t[1]), e(t[2]), t[3]]
        })
        .collect()
}

fn flipped(rgba8: &[u8]) -> Vec<u8> {
    let mut out = rgba8.to_vec();
    relief_core::heightmap::flip_green_rgba8(&mut out);
    out
}

/// Every image of `textures/` in the corpus (MANIFEST.md: the `nor` maps and `cube_normal.png`
/// are tangent-space normal maps, OpenGL; everything else is colour, height or mask data), as it
/// is, with its green flipped and sRGB-encoded, is classified as what it is. None of the corpus
/// maps leaves the convention undetermined: each has bricks or stones with corners, whose heights
/// curve in both directions at once, and every tile of the convention vote that decides at all
/// decides for the map's own sign.
#[test]
fn inspect_classifies_the_corpus_textures_and_their_broken_copies() {
    let corpus = common::corpus();
    let mut files = Vec::new();
    for dir in ["textures/texturehaven_bricks", "textures/texturehaven_stone", "textures/bevy_parallax_example"] {
        for entry in std::fs::read_dir(corpus.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if matches!(path.extension().and_then(|e| e.to_str()), Some("jpg" | "png")) {
                files.push(path);
            }
        }
    }
    // Khronos's, from the glTF folder: another maker, lossless.
    files.push(corpus.join("gltf/NormalTangentTest/glTF/NormalTangentTest_Normal.png"));
    files.sort();
    let (mut normal_maps, mut others, mut failures) = (0, 0, Vec::new());
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let (w, h, rgba8, tags) = load(path);
        let is_normal_map = name.contains("_nor_") || name.contains("normal") || name.contains("Normal");
        let copies =
            [("as saved", rgba8.clone()), ("green flipped", flipped(&rgba8)), ("sRGB-encoded", srgb_encoded(&rgba8))];
        for (what, texels) in copies {
            let tags = if what == "as saved" { tags.clone() } else { ColourTags::default() };
            let r = inspect_rgba8(w, h, &texels, tags);
            let expected_convention = if what == "green flipped" { Convention::DirectX } else { Convention::OpenGl };
            let expected_encoding = if what == "sRGB-encoded" { Encoding::Srgb } else { Encoding::Linear };
            let ok = if is_normal_map {
                r.kind == TextureKind::TangentSpaceNormalMap
                    && !r.two_channel
                    && r.convention == Some(expected_convention)
                    && r.tiles.is_some_and(|v| {
                        // Unanimous: no decisive tile reads the other sign.
                        if expected_convention == Convention::OpenGl { v.directx == 0 } else { v.opengl == 0 }
                    })
                    && r.encoding == Some(expected_encoding)
            } else if what == "green flipped" {
                // Flipping green makes a grey or colour image no normal map either; nothing to say.
                !r.is_normal_map() || r.kind == TextureKind::ObjectSpaceNormalMap
            } else {
                !r.is_normal_map()
            };
            println!("{name} ({what}): {:?} {:?} {:?} {:?} {:?}", r.kind, r.encoding, r.convention, r.curl, r.tiles);
            if !ok {
                failures.push(format!("{name} ({what}):\n{}", r.to_text(&name)));
            }
        }
        if is_normal_map {
            normal_maps += 1;
        } else {
            others += 1;
        }
    }
    assert!(failures.is_empty(), "misclassified:\n{}", failures.join("\n"));
    // The corpus as MANIFEST.md lists it: 4 Poly Haven normal maps, Bevy's and Khronos's.
    assert_eq!(normal_maps, 6, "{files:?}");
    assert!(others >= 20, "{others} other textures");
}

/// DamagedHelmet's map was made in both conventions: its rivet rings read OpenGL, its triangle
/// decals DirectX (crops at (40, 680) and (960, 280); the rivets confirmed by eye). The whole map
/// sums to a green-down/green-up ratio of about 0.43, which would read DirectX; the tile vote finds
/// both signs and says undetermined, and `relief render` does not warn about it.
#[test]
fn inspect_calls_damaged_helmets_mixed_map_undetermined() {
    let corpus = common::corpus();
    let file = "gltf/DamagedHelmet/glTF/Default_normal.jpg";
    let r = texture_tools::inspect_file(&corpus.join(file), &ImportBudget::default()).unwrap();
    let text = r.to_text(file);
    println!("{text}{:?}", r.tiles);
    assert_eq!(r.kind, TextureKind::TangentSpaceNormalMap, "{text}");
    assert_eq!(r.convention, Some(Convention::Undetermined), "{text}");
    let vote = r.tiles.unwrap();
    assert!(vote.opengl > 0 && vote.directx > 0, "{vote:?}");
    assert_eq!(vote.whole_map, Convention::DirectX, "{vote:?}");
    assert!(text.contains("undetermined (mixed:"), "{text}");
    assert!(!r.problems.iter().any(|p| p.contains("DirectX")), "{:?}", r.problems);
}

/// The lossless maps are normalised; Poly Haven's JPEG maps are measurably short (mean length
/// about 0.94–0.96, a fifth of their texels more than 0.1 off), which inspect says.
#[test]
fn inspect_measures_normalisation() {
    let corpus = common::corpus();
    for (file, normalised) in [
        ("textures/bevy_parallax_example/cube_normal.png", true),
        ("gltf/NormalTangentTest/glTF/NormalTangentTest_Normal.png", true),
        ("textures/texturehaven_bricks/brick_4_nor_1k.jpg", false),
        ("textures/texturehaven_bricks/red_brick_03_nor_1k.jpg", false),
    ] {
        let r = texture_tools::inspect_file(&corpus.join(file), &ImportBudget::default()).unwrap();
        assert_eq!(r.normalised, Some(normalised), "{}", r.to_text(file));
        if !normalised {
            assert!(r.lengths_linear.mean < 0.97 && r.lengths_linear.off_share > 0.1, "{:?}", r.lengths_linear);
        }
    }
}
