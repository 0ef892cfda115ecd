//! Hand-made glTF files, written to a temporary folder: the forms and attribute types the corpus
//! does not cover (u8/u32 and non-indexed geometry, TEXCOORD_1, COLOR_0, supplied tangents, data
//! URIs, GLB, quantised attributes, instancing, WebP, texture transforms), missing textures, height
//! maps from the extras, and two-channel normal maps.

#![allow(clippy::unwrap_used)]

mod common;

use common::hand_made::{Quad, TANGENTS, base64, expect_error, png, temp_dir, write};
use glam::{Vec2, Vec3, Vec4};
use relief_assets::import;
use relief_core::texture::ColorSpace;

#[test]
fn every_index_type_and_non_indexed_geometry_give_the_same_quad() {
    let dir = temp_dir("index-types");
    let mut meshes = Vec::new();
    for index_type in [Some(5121), Some(5123), Some(5125)] {
        let quad = Quad { index_type, ..Quad::default() };
        let imported = import(quad.write_gltf(&dir, &format!("quad-{index_type:?}.gltf"))).unwrap();
        meshes.push(imported.meshes[0].mesh.clone());
    }
    assert!(meshes.windows(2).all(|w| w[0] == w[1]));
    assert_eq!(meshes[0].indices, vec![0, 1, 2, 0, 2, 3]);
    // Non-indexed: six vertices, one per corner.
    let corners = [0usize, 1, 2, 0, 2, 3];
    let positions: Vec<f32> =
        corners.iter().flat_map(|&i| Quad::default().positions[i * 3..i * 3 + 3].to_vec()).collect();
    let quad = Quad { index_type: None, positions, ..Quad::default() };
    let imported = import(quad.write_gltf(&dir, "non-indexed.gltf")).unwrap();
    let mesh = &imported.meshes[0].mesh;
    assert_eq!(mesh.indices, (0..6).collect::<Vec<u32>>());
    let corner_positions: Vec<Vec3> = meshes[0].indices.iter().map(|&i| meshes[0].positions[i as usize]).collect();
    assert_eq!(mesh.positions, corner_positions);
}

#[test]
fn glb_and_data_uri_forms_read_every_attribute_and_material_field() {
    let dir = temp_dir("forms");
    write(&dir, "image.png", &png());
    let quad = Quad { image_uri: "image.png".into(), ..Quad::default() };
    let glb = import(write(&dir, "quad.glb", &quad.glb_bytes())).unwrap();
    let embedded = import(quad.write_gltf(&dir, "quad.gltf")).unwrap();
    assert_eq!(glb.meshes, embedded.meshes);
    assert!(glb.warnings.is_empty(), "{:?}", glb.warnings);
    let m = &glb.meshes[0];
    assert_eq!(m.mesh.optional.uv1.as_deref(), Some(&[Vec2::new(0.5, 0.25); 4][..]));
    let colors = m.mesh.optional.colors.as_ref().unwrap();
    assert_eq!(colors[0], Vec4::new(1.0, 0.0, 0.0, 1.0));
    assert_eq!(colors[1], Vec4::new(0.0, 1.0, 0.0, 1.0));
    // Supplied tangents are used exactly as stored, w = −1 included.
    assert!(m.tangents_supplied);
    let stored: Vec<Vec4> = TANGENTS.chunks_exact(4).map(Vec4::from_slice).collect();
    assert_eq!(m.mesh.tangents, stored);

    let material = &glb.materials[0];
    assert_eq!(material.normal_scale, 0.5);
    assert_eq!(material.alpha_mode, relief_core::AlphaMode::Mask);
    assert_eq!(material.alpha_cutoff, 0.3);
    assert!(material.double_sided);
    assert_eq!(material.emissive, Vec3::new(4.0, 2.0, 0.0), "factor × KHR_materials_emissive_strength");
    // One image used as colour and as normal map: two textures, one per colour space, with the
    // sampler's clamp and nearest filter.
    let (colour, normal) = (material.diffuse_texture.unwrap(), material.normal_texture.unwrap());
    assert_ne!(colour, normal);
    assert_eq!(glb.textures[colour].color_space, ColorSpace::Srgb);
    assert_eq!(glb.textures[normal].color_space, ColorSpace::Linear);
    assert_eq!(glb.textures[colour].rgba8, glb.textures[normal].rgba8);
    assert_eq!(glb.textures[colour].wrap_u, relief_core::texture::Wrap::ClampToEdge);
    assert_eq!(glb.textures[colour].wrap_v, relief_core::texture::Wrap::MirroredRepeat, "wrapT is its own mode");
    assert_eq!(glb.textures[colour].filter, relief_core::texture::Filter::Nearest);
    assert!(!glb.textures[colour].mipmaps);
    // The node tree: child under parent, TRS as given.
    assert_eq!(glb.nodes.len(), 2);
    assert_eq!(glb.nodes[1].parent, Some(0));
    assert_eq!(glb.nodes[0].translation, Vec3::new(1.0, 2.0, 3.0));
    assert_eq!(glb.nodes[1].scale, Vec3::splat(2.0));
    assert_eq!(glb.nodes[1].instances, vec![(0, 0)]);
}

#[test]
fn a_gltf_lists_the_files_it_names_even_missing_ones() {
    let dir = temp_dir("dependencies");
    let quad = Quad { image_uri: "sub/gone.png".into(), ..Quad::default() };
    let (bin, json) = quad.build();
    write(&dir, "quad.bin", &bin);
    let path = write(&dir, "quad.gltf", json.replace("BUFFER_URI", r#","uri":"quad.bin""#).as_bytes());
    let imported = import(&path).unwrap();
    // Neither the named image nor the file of that name beside the model exists yet; both are
    // watched, since either appearing would give the model its texture.
    assert_eq!(imported.warnings.len(), 2, "{:?}", imported.warnings);
    let mut expected = vec![dir.join("quad.bin"), dir.join("sub/gone.png"), dir.join("gone.png")];
    assert_eq!(imported.dependencies, expected);
    write(&dir, "gone.png", &png());
    let imported = import(&path).unwrap();
    assert!(imported.warnings.is_empty(), "the file beside the model stands in: {:?}", imported.warnings);
    assert_eq!(imported.dependencies, expected);
    // Data URIs and GLB chunks name no file.
    expected.clear();
    let embedded = Quad { image_uri: format!("data:image/png;base64,{}", base64(&png())), ..Quad::default() };
    let imported = import(write(&dir, "embedded.glb", &embedded.glb_bytes())).unwrap();
    assert!(imported.warnings.is_empty(), "{:?}", imported.warnings);
    assert_eq!(imported.dependencies, expected);
}

#[test]
fn quantized_attributes_import_under_khr_mesh_quantization() {
    // gltfpack's output: i16 positions scaled back by the node, i8 normalised normals and tangents
    // (w = −1 stored as −127), u16 normalised UVs, the extension required.
    let gltf = r#"{"asset":{"version":"2.0"},
"extensionsUsed":["KHR_mesh_quantization"],"extensionsRequired":["KHR_mesh_quantization"],
"buffers":[{"byteLength":92,"uri":"data:application/octet-stream;base64,nP+c/wAAAABkAJz/AAAAAGQAZAAAAAAAnP9kAAAAAAAAAH8AAAB/AAAAfwAAAH8AAAD//////////wAAAAAAAH8AAIF/AACBfwAAgX8AAIEAAAEAAgAAAAIAAwA="}],
"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":32,"byteStride":8},{"buffer":0,"byteOffset":32,"byteLength":16,"byteStride":4},
{"buffer":0,"byteOffset":48,"byteLength":16},{"buffer":0,"byteOffset":64,"byteLength":16},{"buffer":0,"byteOffset":80,"byteLength":12}],
"accessors":[{"bufferView":0,"componentType":5122,"count":4,"type":"VEC3","min":[-100,-100,0],"max":[100,100,0]},
{"bufferView":1,"componentType":5120,"normalized":true,"count":4,"type":"VEC3"},
{"bufferView":2,"componentType":5123,"normalized":true,"count":4,"type":"VEC2"},
{"bufferView":3,"componentType":5120,"normalized":true,"count":4,"type":"VEC4"},
{"bufferView":4,"componentType":5123,"count":6,"type":"SCALAR"}],
"meshes":[{"primitives":[{"attributes":{"POSITION":0,"NORMAL":1,"TEXCOORD_0":2,"TANGENT":3},"indices":4}]}],
"nodes":[{"mesh":0,"scale":[0.01,0.01,0.01]}],"scenes":[{"nodes":[0]}],"scene":0}"#;
    let dir = temp_dir("quantized");
    let imported = import(write(&dir, "quantized.gltf", gltf.as_bytes())).unwrap();
    assert!(imported.warnings.is_empty(), "{:?}", imported.warnings);
    let mesh = &imported.meshes[0].mesh;
    assert_eq!(mesh.positions[2], Vec3::new(100.0, 100.0, 0.0), "integers as stored");
    let world = imported.world_from_nodes()[0].transform_point3(mesh.positions[2]);
    assert!(world.abs_diff_eq(Vec3::new(1.0, 1.0, 0.0), 1e-6), "{world}: the node scales them back");
    assert!(mesh.normals.iter().all(|n| *n == Vec3::Z));
    assert_eq!(mesh.uvs[0], Vec2::new(0.0, 1.0));
    assert_eq!(mesh.uvs[2], Vec2::new(1.0, 0.0));
    assert!(mesh.tangents.iter().all(|t| *t == Vec4::new(1.0, 0.0, 0.0, -1.0)), "{:?}", mesh.tangents);
}

#[test]
fn gltf_alpha_cutoff_applies_to_mask_only() {
    let dir = temp_dir("alpha_modes");
    let with = |name: &str, to: &str| {
        let edit = (r#""alphaMode":"MASK","alphaCutoff":0.3"#.to_string(), to.to_string());
        let quad = Quad { edits: vec![edit], ..Quad::default() };
        let material = import(quad.write_gltf(&dir, name)).unwrap().materials[0].clone();
        (material.alpha_mode, material.alpha_cutoff)
    };
    // MASK without a cutoff takes glTF's default; BLEND ignores one, even if given, so a glass at
    // 30 % alpha is blended rather than discarded.
    assert_eq!(with("mask.gltf", r#""alphaMode":"MASK""#), (relief_core::AlphaMode::Mask, 0.5));
    assert_eq!(with("blend.gltf", r#""alphaMode":"BLEND""#), (relief_core::AlphaMode::Blend, 0.0));
    assert_eq!(
        with("blend_cut.gltf", r#""alphaMode":"BLEND","alphaCutoff":0.7"#),
        (relief_core::AlphaMode::Blend, 0.0)
    );
}

#[test]
fn gpu_instancing_becomes_one_node_per_instance() {
    let gltf = |attributes: &str| {
        format!(
            r#"{{"asset":{{"version":"2.0"}},
"extensionsUsed":["EXT_mesh_gpu_instancing"],"extensionsRequired":["EXT_mesh_gpu_instancing"],
"buffers":[{{"byteLength":108,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAAAAAAAAAAAAAAAAAAAQAAAAAAAAAAAAACAQAAAAAAAAAAAAACAPwAAgD8AAIA/AAAAQAAAAEAAAABAAACAPwAAgD8AAIA/"}}],
"bufferViews":[{{"buffer":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":36}},{{"buffer":0,"byteOffset":72,"byteLength":36}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
{{"bufferView":1,"componentType":5126,"count":3,"type":"VEC3"}},{{"bufferView":2,"componentType":5126,"count":3,"type":"VEC3"}},
{{"bufferView":2,"componentType":5126,"count":2,"type":"VEC3"}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
"nodes":[{{"name":"forest","mesh":0,"translation":[0,10,0],"extensions":{{"EXT_mesh_gpu_instancing":{{"attributes":{attributes}}}}}}}],
"scenes":[{{"nodes":[0]}}],"scene":0}}"#
        )
    };
    let dir = temp_dir("instancing");
    let path = write(&dir, "forest.gltf", gltf(r#"{"TRANSLATION":1,"SCALE":2}"#).as_bytes());
    let imported = import(&path).unwrap();
    assert!(imported.warnings.is_empty(), "{:?}", imported.warnings);
    let names: Vec<&str> = imported.nodes.iter().map(|n| n.name.as_str()).collect();
    assert_eq!(names, ["forest", "forest#0", "forest#1", "forest#2"]);
    assert!(imported.nodes[0].instances.is_empty(), "the node itself draws nothing");
    let world = imported.world_from_nodes();
    // Instance 1: scaled by 2 and moved 2 along x, then the node's own 10 up.
    let corner = world[2].transform_point3(Vec3::new(1.0, 0.0, 0.0));
    assert!(corner.abs_diff_eq(Vec3::new(4.0, 10.0, 0.0), 1e-6), "{corner}");
    assert_eq!(imported.to_scene().objects.len(), 3);

    let path = write(&dir, "uneven.gltf", gltf(r#"{"TRANSLATION":1,"SCALE":3}"#).as_bytes());
    expect_error(import(&path), &path, "attributes have different lengths [3, 2]");
    let path = write(&dir, "nowhere.gltf", gltf(r#"{"TRANSLATION":9}"#).as_bytes());
    expect_error(import(&path), &path, "TRANSLATION names no accessor (9)");
}

#[test]
fn webp_textures_are_preferred_and_may_stand_alone() {
    let dir = temp_dir("webp");
    let mut webp = Vec::new();
    let teal = image::RgbaImage::from_pixel(2, 2, image::Rgba([0, 128, 128, 255]));
    image::codecs::webp::WebPEncoder::new_lossless(&mut webp)
        .encode(teal.as_raw(), 2, 2, image::ExtendedColorType::Rgba8)
        .unwrap();
    let webp_uri = format!("data:image/webp;base64,{}", base64(&webp));
    let png_uri = format!("data:image/png;base64,{}", base64(&png()));
    // Used (with the PNG as fallback): the WebP source wins. Required: the texture may name it only.
    for (label, images, texture, required) in [
        (
            "fallback",
            format!(r#"[{{"uri":"{png_uri}"}},{{"uri":"{webp_uri}"}}]"#),
            r#"{"source":0,"sampler":0,"extensions":{"EXT_texture_webp":{"source":1}}}"#,
            false,
        ),
        (
            "alone",
            format!(r#"[{{"uri":"{webp_uri}"}}]"#),
            r#"{"sampler":0,"extensions":{"EXT_texture_webp":{"source":0}}}"#,
            true,
        ),
    ] {
        let quad = Quad {
            required: if required { vec!["EXT_texture_webp".into()] } else { Vec::new() },
            edits: vec![
                (r#""images":[{"uri":"missing.png"}]"#.into(), format!(r#""images":{images}"#)),
                (r#""textures":[{"source":0,"sampler":0}]"#.into(), format!(r#""textures":[{texture}]"#)),
            ],
            ..Quad::default()
        };
        let imported = import(quad.write_gltf(&dir, &format!("{label}.gltf"))).unwrap();
        assert!(imported.warnings.is_empty(), "{label}: {:?}", imported.warnings);
        let colour = imported.materials[0].diffuse_texture.unwrap();
        assert_eq!(imported.textures[colour].texel(0, 0), [0, 128, 128, 255], "{label}: the WebP texels");
    }
}

#[test]
fn texture_transforms_apply_to_every_texture_slot() {
    let dir = temp_dir("transforms");
    write(&dir, "image.png", &png());
    let normal = r#""normalTexture":{"index":0,"scale":0.5}"#;
    let with = |normal_ext: &str, occlusion_ext: &str| {
        let edited = format!(
            r#""normalTexture":{{"index":0,"scale":0.5,"extensions":{{"KHR_texture_transform":{normal_ext}}}}},"occlusionTexture":{{"index":0,"texCoord":1,"extensions":{{"KHR_texture_transform":{occlusion_ext}}}}}"#
        );
        Quad { image_uri: "image.png".into(), edits: vec![(normal.into(), edited)], ..Quad::default() }
    };
    let quad = with(
        r#"{"offset":[0.25,0.5],"rotation":1.5,"scale":[2,3]}"#,
        r#"{"offset":[0.1,0.2],"scale":[4,4],"texCoord":0}"#,
    );
    let imported = import(quad.write_gltf(&dir, "transforms.gltf")).unwrap();
    assert!(imported.warnings.is_empty(), "{:?}", imported.warnings);
    let m = &imported.materials[0];
    assert_eq!(m.normal_uv.set, 0);
    assert_eq!(m.normal_uv.offset, Vec2::new(0.25, 0.5));
    assert_eq!(m.normal_uv.rotation, 1.5);
    assert_eq!(m.normal_uv.scale, Vec2::new(2.0, 3.0));
    // The extension's texCoord overrides the info's.
    assert_eq!(m.occlusion_uv.set, 0);
    assert_eq!(m.occlusion_uv.offset, Vec2::new(0.1, 0.2));
    assert_eq!(m.occlusion_uv.scale, Vec2::splat(4.0));
    assert_eq!(m.occlusion_uv.rotation, 0.0);

    // A malformed transform is ignored with a warning naming it; the texture stays.
    let quad = with(r#"{"offset":"left"}"#, r#"{}"#);
    let imported = import(quad.write_gltf(&dir, "bad-transform.gltf")).unwrap();
    let m = &imported.materials[0];
    assert!(m.normal_texture.is_some());
    assert_eq!(m.normal_uv.offset, Vec2::ZERO);
    assert_eq!(m.occlusion_uv.set, 1, "no override in an empty transform");
    assert!(
        imported.warnings.iter().any(|w| w.contains("KHR_texture_transform is malformed") && w.contains("quad")),
        "{:?}",
        imported.warnings
    );
}

#[test]
fn normal_mapped_primitives_without_tangents_get_mikktspace_and_keep_extras_in_step() {
    let dir = temp_dir("generated");
    let quad = Quad { with_tangents: false, ..Quad::default() };
    let imported = import(quad.write_gltf(&dir, "quad.gltf")).unwrap();
    let m = &imported.meshes[0];
    assert!(!m.tangents_supplied);
    for (t, n) in m.mesh.tangents.iter().zip(&m.mesh.normals) {
        // UV v runs down the image as y rises, so +u is +x and the bitangent (up the image) is +y.
        assert!(t.truncate().abs_diff_eq(Vec3::X, 1e-5) && t.w == 1.0, "{t}");
        assert!(n.cross(t.truncate()).abs_diff_eq(Vec3::Y, 1e-5));
    }
    assert_eq!(m.mesh.optional.uv1.as_ref().unwrap().len(), m.mesh.vertex_count());
}

#[test]
fn a_missing_texture_is_a_warning_and_a_visible_checker() {
    let dir = temp_dir("missing-texture");
    let imported = import(Quad::default().write_gltf(&dir, "quad.gltf")).unwrap();
    assert!(
        imported.warnings.iter().any(|w| w.contains("missing.png") && w.contains("checker")),
        "{:?}",
        imported.warnings
    );
    let t = &imported.textures[imported.materials[0].diffuse_texture.unwrap()];
    assert_eq!((t.texel(0, 0), t.texel(1, 0)), ([255, 0, 255, 255], [0, 0, 0, 255]));
    // A corrupt image file is the same: a warning, not a failure.
    write(&dir, "corrupt.png", b"\x89PNG\r\n\x1a\nthis is not the rest of a png");
    let quad = Quad { image_uri: "corrupt.png".into(), ..Quad::default() };
    let imported = import(quad.write_gltf(&dir, "corrupt.gltf")).unwrap();
    assert!(imported.warnings.iter().any(|w| w.contains("checker")));
}

#[test]
fn a_height_map_comes_from_the_material_extras_and_anything_malformed_is_a_warning() {
    use relief_core::SurfaceDetail;
    let dir = temp_dir("height-extras");
    let with = |extras: &str| Quad {
        image_uri: format!("data:image/png;base64,{}", base64(&png())),
        edits: vec![(
            r#""name":"quad","pbrMetallicRoughness""#.into(),
            format!(r#""name":"quad","extras":{extras},"pbrMetallicRoughness""#),
        )],
        ..Quad::default()
    };
    let quad = with(r#"{"relief_height":{"index":0,"scale":0.02,"method":"relief","shadows":true}}"#);
    let imported = import(quad.write_gltf(&dir, "height.gltf")).unwrap();
    assert!(imported.warnings.is_empty(), "{:?}", imported.warnings);
    let m = &imported.materials[0];
    assert_eq!((m.height_scale, m.surface_detail), (0.02, SurfaceDetail::Relief));
    assert!(m.parallax_shadows && !m.parallax_depth_offset, "shadows as written, depth offset by default off");
    let height = &imported.textures[m.height_texture.unwrap()];
    assert_eq!(height.color_space, ColorSpace::Linear, "heights are data, not colour");
    assert_eq!(m.height_texture, m.normal_texture, "one linear texture for both uses of image 0");

    let displaced = with(r#"{"relief_height":{"index":0,"method":"displacement","levels":6,"edge_pixels":3}}"#);
    let imported = import(displaced.write_gltf(&dir, "displaced.gltf")).unwrap();
    assert!(imported.warnings.is_empty(), "{:?}", imported.warnings);
    let m = &imported.materials[0];
    assert_eq!(
        (m.surface_detail, m.displacement_levels, m.displacement_edge_pixels),
        (SurfaceDetail::Displacement, 6, 3.0)
    );

    let imported = import(with(r#"{"relief_height":{"index":7}}"#).write_gltf(&dir, "bad.gltf")).unwrap();
    assert_eq!(imported.materials[0].height_texture, None);
    assert_eq!(imported.warnings.len(), 1, "{:?}", imported.warnings);
    assert!(imported.warnings[0].contains("bad.gltf: material `quad`: extras.relief_height.index 7 names no texture"));
}

/// A 64×64 tangent-space normal map of a bumpy height field (OpenGL convention, blue as written).
fn bumpy_normal_map() -> Vec<u8> {
    use relief_core::heightmap::{HeightField, NormalMapOptions, normal_map_rgba8_with};
    let side = 64u32;
    let data = (0..side * side)
        .map(|i| {
            let (x, y) = ((i % side) as f32, (i / side) as f32);
            2.0 * (x * std::f32::consts::TAU / 16.0).sin() * (y * std::f32::consts::TAU / 32.0).cos()
        })
        .collect();
    let field = HeightField { width: side, height: side, data };
    normal_map_rgba8_with(&field, &NormalMapOptions::default())
}

fn png_of(side: u32, rgba8: Vec<u8>) -> Vec<u8> {
    let image = image::RgbaImage::from_raw(side, side, rgba8).unwrap();
    let mut bytes = Vec::new();
    image.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png).unwrap();
    bytes
}

fn two_channel_warnings(imported: &relief_assets::Imported) -> Vec<&String> {
    imported.warnings.iter().filter(|w| w.contains("two-channel")).collect()
}

#[test]
fn two_channel_normal_maps_are_detected_on_import_and_then_decode_right() {
    use relief_assets::{ImportOptions, import_with};
    use relief_core::shading::{decode_tangent_normal, decode_two_channel_normal};
    let dir = temp_dir("two-channel");
    let rgb = bumpy_normal_map();
    let rg: Vec<u8> = rgb.chunks_exact(4).flat_map(|t| [t[0], t[1], 0, t[3]]).collect();
    write(&dir, "rgb.png", &png_of(64, rgb.clone()));
    write(&dir, "rg.png", &png_of(64, rg.clone()));
    let rg_model = Quad { image_uri: "rg.png".into(), ..Quad::default() }.write_gltf(&dir, "rg.gltf");
    let rgb_model = Quad { image_uri: "rgb.png".into(), ..Quad::default() }.write_gltf(&dir, "rgb.gltf");

    // The RG map: flagged, with a warning naming the material, the texture and what was done.
    let imported = import(&rg_model).unwrap();
    let m = &imported.materials[0];
    assert_eq!(m.normal_mode, relief_core::NormalMapMode::TangentSpace);
    let t = m.normal_texture.unwrap();
    assert!(m.normal_two_channel, "{:?}", imported.warnings);
    assert_eq!(
        two_channel_warnings(&imported),
        [&format!(
            "{}: material 0's normal map (texture {t}) stores x and y only (blue is constant): read as two-channel (z rebuilt \
             from red and green)",
            rg_model.display()
        )],
    );
    // GPU-free: read as two-channel, its texels give the three-channel map's normals; read as
    // three channels (blue 0) they would lie in the surface's plane.
    let texture = &imported.textures[t];
    assert_eq!(texture.rgba8, rg, "the texels are kept as stored");
    let (mut worst_two, mut best_three) = (0.0f32, f32::MAX);
    for (stored, original) in texture.rgba8.chunks_exact(4).zip(rgb.chunks_exact(4)) {
        let unit = |c: u8| f32::from(c) / 255.0;
        let want =
            decode_tangent_normal(Vec3::new(unit(original[0]), unit(original[1]), unit(original[2])), 1.0, false);
        let two = decode_two_channel_normal(Vec2::new(unit(stored[0]), unit(stored[1])), 1.0, false);
        let three = decode_tangent_normal(Vec3::new(unit(stored[0]), unit(stored[1]), unit(stored[2])), 1.0, false);
        worst_two = worst_two.max(two.angle_between(want).to_degrees());
        best_three = best_three.min(three.angle_between(want).to_degrees());
    }
    assert!(worst_two < 3.0, "two-channel decode off by up to {worst_two}°");
    assert!(best_three > 20.0, "three-channel decode of the RG map off by at least {best_three}°");

    // Turned off, the material stays as the file says.
    let off = ImportOptions { detect_two_channel: false, ..ImportOptions::default() };
    let (imported, _) = import_with(&rg_model, &off).unwrap();
    assert!(!imported.materials[0].normal_two_channel);
    assert!(two_channel_warnings(&imported).is_empty(), "{:?}", imported.warnings);

    // The three-channel map of the same relief is not flagged.
    let imported = import(&rgb_model).unwrap();
    assert!(!imported.materials[0].normal_two_channel);
    assert!(two_channel_warnings(&imported).is_empty(), "{:?}", imported.warnings);

    // Flat maps, blue constant at 255 or 0 but red and green constant too, are not flagged.
    for (name, texel) in [("flat.png", [128u8, 128, 255, 255]), ("flat-rg.png", [128, 128, 0, 255])] {
        write(&dir, name, &png_of(16, texel.repeat(16 * 16)));
        let model = Quad { image_uri: name.into(), ..Quad::default() }.write_gltf(&dir, &format!("{name}.gltf"));
        let imported = import(&model).unwrap();
        assert!(!imported.materials[0].normal_two_channel, "{name}");
        assert!(two_channel_warnings(&imported).is_empty(), "{name}: {:?}", imported.warnings);
    }
}
