//! Hand-made files, written to a temporary folder: the glTF forms and attribute types the corpus
//! does not cover (u8/u32 and non-indexed geometry, TEXCOORD_1, COLOR_0, supplied tangents, data
//! URIs, missing textures), and broken files, each of which must give a typed error naming the file
//! (or the documented sanitising), never a panic.

#![allow(clippy::unwrap_used)]

mod common;

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3, Vec4};
use relief_assets::{ImportError, import};
use relief_core::texture::ColorSpace;

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("relief-assets-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            out.push(if k <= chunk.len() { ALPHABET[(n >> (18 - 6 * k) & 63) as usize] as char } else { '=' });
        }
    }
    out
}

fn floats(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// A unit quad in the XY plane facing +Z: positions, normals, UV0, UV1, COLOR_0 (u8 normalised)
/// and TANGENT with w = −1, indices of `index_type` (5121 u8, 5123 u16, 5125 u32, or None for
/// non-indexed), and a normal-mapped material whose images are `image_uri`.
struct Quad {
    index_type: Option<u32>,
    positions: Vec<f32>,
    indices: Vec<u32>,
    /// Overrides of the JSON (accessor 0's byteOffset etc.) by plain text replacement.
    edits: Vec<(String, String)>,
    image_uri: String,
    required: Vec<String>,
    with_tangents: bool,
    /// TEXCOORD_0 for each vertex; the default repeats the quad's corners.
    uvs: Option<Vec<f32>>,
}

impl Default for Quad {
    fn default() -> Self {
        Self {
            index_type: Some(5123),
            positions: vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0],
            indices: vec![0, 1, 2, 0, 2, 3],
            edits: Vec::new(),
            image_uri: "missing.png".into(),
            required: Vec::new(),
            with_tangents: true,
            uvs: None,
        }
    }
}

const TANGENTS: [f32; 16] = [0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, -1.0, 0.6, 0.8, 0.0, -1.0, 0.0, 1.0, 0.0, 1.0];

impl Quad {
    fn vertex_count(&self) -> usize {
        self.positions.len() / 3
    }

    /// The binary buffer and the JSON that describes it.
    fn build(&self) -> (Vec<u8>, String) {
        let n = self.vertex_count();
        let mut bin = Vec::new();
        let mut views = Vec::new();
        let mut add = |bytes: Vec<u8>, bin: &mut Vec<u8>| {
            while !bin.len().is_multiple_of(4) {
                bin.push(0);
            }
            views.push(format!(r#"{{"buffer":0,"byteOffset":{},"byteLength":{}}}"#, bin.len(), bytes.len()));
            bin.extend(bytes);
        };
        add(floats(&self.positions), &mut bin);
        add(floats(&[0.0, 0.0, 1.0].repeat(n)), &mut bin);
        let uvs = self
            .uvs
            .clone()
            .unwrap_or_else(|| [0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0].repeat(n.div_ceil(4))[..2 * n].to_vec());
        add(floats(&uvs), &mut bin);
        add(floats(&[0.5, 0.25].repeat(n)), &mut bin);
        add([255u8, 0, 0, 255, 0, 255, 0, 255].repeat(n.div_ceil(2))[..4 * n].to_vec(), &mut bin);
        add(floats(&TANGENTS.repeat(n.div_ceil(4))[..4 * n]), &mut bin);
        let index_bytes: Vec<u8> = match self.index_type {
            Some(5121) => self.indices.iter().map(|&i| i as u8).collect(),
            Some(5125) => self.indices.iter().flat_map(|i| i.to_le_bytes()).collect(),
            _ => self.indices.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(),
        };
        add(index_bytes, &mut bin);
        let accessor = |view: usize, component: u32, count: usize, ty: &str, normalized: bool| {
            format!(
                r#"{{"bufferView":{view},"componentType":{component},"count":{count},"type":"{ty}"{}}}"#,
                if normalized { r#","normalized":true"# } else { "" }
            )
        };
        // POSITION must carry its bounds; NaN (which JSON cannot hold) is left out of them.
        let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for p in self.positions.chunks_exact(3).map(Vec3::from_slice) {
            let p = Vec3::select(p.is_finite_mask(), p, Vec3::ZERO);
            (lo, hi) = (lo.min(p), hi.max(p));
        }
        let position = accessor(0, 5126, n, "VEC3", false).replacen(
            '}',
            &format!(r#","min":[{},{},{}],"max":[{},{},{}]}}"#, lo.x, lo.y, lo.z, hi.x, hi.y, hi.z),
            1,
        );
        let mut accessors = vec![
            position,
            accessor(1, 5126, n, "VEC3", false),
            accessor(2, 5126, n, "VEC2", false),
            accessor(3, 5126, n, "VEC2", false),
            accessor(4, 5121, n, "VEC4", true),
            accessor(5, 5126, n, "VEC4", false),
        ];
        let indices = match self.index_type {
            Some(t) => {
                accessors.push(accessor(6, t, self.indices.len(), "SCALAR", false));
                r#","indices":6"#.to_string()
            }
            None => String::new(),
        };
        let tangent = if self.with_tangents { r#","TANGENT":5"# } else { "" };
        let required = if self.required.is_empty() {
            String::new()
        } else {
            format!(
                r#","extensionsRequired":[{0}],"extensionsUsed":[{0}]"#,
                self.required.iter().map(|e| format!("\"{e}\"")).collect::<Vec<_>>().join(",")
            )
        };
        let mut json = format!(
            r#"{{"asset":{{"version":"2.0"}}{required},
"buffers":[{{"byteLength":{len}BUFFER_URI}}],
"bufferViews":[{views}],
"accessors":[{accessors}],
"images":[{{"uri":"{image}"}}],
"samplers":[{{"magFilter":9728,"minFilter":9728,"wrapS":33071,"wrapT":33648}}],
"textures":[{{"source":0,"sampler":0}}],
"materials":[{{"name":"quad","pbrMetallicRoughness":{{"baseColorTexture":{{"index":0}}}},"normalTexture":{{"index":0,"scale":0.5}},"alphaMode":"MASK","alphaCutoff":0.3,"doubleSided":true,"emissiveFactor":[1,0.5,0],"extensions":{{"KHR_materials_emissive_strength":{{"emissiveStrength":4}}}}}}],
"meshes":[{{"name":"quad","primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1,"TEXCOORD_0":2,"TEXCOORD_1":3,"COLOR_0":4{tangent}}}{indices},"material":0}}]}}],
"nodes":[{{"name":"parent","translation":[1,2,3],"children":[1]}},{{"name":"child","mesh":0,"scale":[2,2,2]}}],
"scenes":[{{"nodes":[0]}}],"scene":0}}"#,
            len = bin.len(),
            views = views.join(","),
            accessors = accessors.join(","),
            image = self.image_uri,
        );
        for (from, to) in &self.edits {
            assert!(json.contains(from.as_str()), "edit `{from}` matches nothing");
            json = json.replacen(from.as_str(), to, 1);
        }
        (bin, json)
    }

    fn write_gltf(&self, dir: &Path, name: &str) -> PathBuf {
        let (bin, json) = self.build();
        let json =
            json.replace("BUFFER_URI", &format!(r#","uri":"data:application/octet-stream;base64,{}""#, base64(&bin)));
        let path = dir.join(name);
        std::fs::write(&path, json).unwrap();
        path
    }

    fn glb_bytes(&self) -> Vec<u8> {
        let (mut bin, json) = self.build();
        let mut json = json.replace("BUFFER_URI", "").into_bytes();
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let total = 12 + 8 + json.len() + 8 + bin.len();
        let mut out = Vec::new();
        out.extend(b"glTF");
        out.extend(2u32.to_le_bytes());
        out.extend((total as u32).to_le_bytes());
        out.extend((json.len() as u32).to_le_bytes());
        out.extend(b"JSON");
        out.extend(json);
        out.extend((bin.len() as u32).to_le_bytes());
        out.extend(b"BIN\0");
        out.extend(bin);
        out
    }
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// A 2×2 PNG: red, green / blue, white.
fn png() -> Vec<u8> {
    let image =
        image::RgbaImage::from_raw(2, 2, vec![255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 255])
            .unwrap();
    let mut bytes = Vec::new();
    image.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png).unwrap();
    bytes
}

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
fn unlit_materials_arrive_from_gltf_and_mtl() {
    let dir = temp_dir("unlit");
    let edit = (
        r#""extensions":{"KHR_materials_emissive_strength":{"emissiveStrength":4}}"#.to_string(),
        r#""extensions":{"KHR_materials_emissive_strength":{"emissiveStrength":4},"KHR_materials_unlit":{}}"#
            .to_string(),
    );
    let unlit = Quad { edits: vec![edit], ..Quad::default() };
    assert!(import(unlit.write_gltf(&dir, "unlit.gltf")).unwrap().materials[0].unlit);
    assert!(!import(Quad::default().write_gltf(&dir, "lit.gltf")).unwrap().materials[0].unlit);
    // MTL illumination model 0 is colour without lighting; 2 is the usual lit one.
    let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl flat\nf 1 2 3\nusemtl shiny\nf 1 2 3\n";
    write(&dir, "m.mtl", b"newmtl flat\nKd 1 0 0\nillum 0\nnewmtl shiny\nKd 0 1 0\nillum 2\n");
    let imported = import(write(&dir, "m.obj", obj.as_bytes())).unwrap();
    let by_colour = |kd: Vec3| imported.materials.iter().find(|m| m.diffuse == kd).unwrap().unlit;
    assert!(by_colour(Vec3::X));
    assert!(!by_colour(Vec3::Y));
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

fn expect_error(result: Result<relief_assets::Imported, ImportError>, path: &Path, needle: &str) -> ImportError {
    let error = result.expect_err("must fail");
    let message = error.to_string();
    assert!(message.contains(&path.display().to_string()), "names the file: {message}");
    assert!(message.contains(needle), "says what is wrong (`{needle}`): {message}");
    error
}

#[test]
fn broken_files_give_typed_errors_naming_the_file() {
    let dir = temp_dir("broken");
    let glb = Quad::default().glb_bytes();
    for cut in [5, 12, 30, glb.len() - 10] {
        let path = write(&dir, &format!("truncated-{cut}.glb"), &glb[..cut]);
        let e = expect_error(import(&path), &path, "glTF");
        assert!(matches!(e, ImportError::Gltf { .. }), "{e:?}");
    }

    let path = Quad {
        edits: vec![(
            r#""bufferView":0,"componentType":5126"#.into(),
            r#""bufferView":0,"byteOffset":4000,"componentType":5126"#.into(),
        )],
        ..Quad::default()
    }
    .write_gltf(&dir, "bad-offset.gltf");
    assert!(matches!(expect_error(import(&path), &path, "accessor 0"), ImportError::Primitive { .. }));

    // A header claiming four billion vertices is refused before anything is allocated.
    let path = Quad {
        edits: vec![(
            r#""componentType":5126,"count":4,"type":"VEC3""#.into(),
            r#""componentType":5126,"count":4000000000,"type":"VEC3""#.into(),
        )],
        ..Quad::default()
    }
    .write_gltf(&dir, "absurd-count.gltf");
    // The default budget refuses the count before any buffer is read; without one, the bytes
    // the count would need are compared with the bytes present.
    let e = import(&path).map(|_| ()).unwrap_err();
    assert!(
        matches!(e, ImportError::OverBudget { what: relief_assets::BudgetItem::Vertices, found: 4_000_000_000, .. }),
        "{e}"
    );
    let unlimited =
        relief_assets::ImportOptions { budget: relief_assets::ImportBudget::UNLIMITED, ..Default::default() };
    expect_error(relief_assets::import_with(&path, &unlimited).map(|(i, _)| i), &path, "4000000000 elements");

    let path = Quad { edits: vec![(r#""byteLength":"#.into(), r#""byteLength":1"#.into())], ..Quad::default() }
        .write_gltf(&dir, "short-buffer.gltf");
    assert!(matches!(expect_error(import(&path), &path, "bytes but only"), ImportError::Buffer { .. }));

    let path = Quad { indices: vec![0, 1, 2, 0, 2, 9], ..Quad::default() }.write_gltf(&dir, "index-range.gltf");
    expect_error(import(&path), &path, "index 9 at position 5 is out of range for 4 vertices");

    let mut positions = Quad::default().positions;
    positions[4] = f32::NAN;
    let path = Quad { positions, ..Quad::default() }.write_gltf(&dir, "nan.gltf");
    expect_error(import(&path), &path, "vertex 1 has a non-finite position");

    let path =
        Quad { required: vec!["KHR_draco_mesh_compression".into()], ..Quad::default() }.write_gltf(&dir, "draco.gltf");
    let e = expect_error(import(&path), &path, "KHR_draco_mesh_compression");
    assert!(matches!(e, ImportError::RequiredExtension { .. }));
    // A required extension Relief does support is fine.
    let path =
        Quad { required: vec!["KHR_texture_transform".into()], ..Quad::default() }.write_gltf(&dir, "transform.gltf");
    assert!(import(&path).is_ok());

    // An image with no source, or a view without a MIME type, costs its textures, not the model
    // (the gltf crate's `Image::source` would panic on both).
    for (image, why) in [
        (r#"{"name":"no source"}"#, "neither a uri nor a bufferView"),
        (r#"{"bufferView":0}"#, "bufferView comes without a mimeType"),
    ] {
        let edit = vec![(r#"{"uri":"missing.png"}"#.to_string(), image.to_string())];
        let path = Quad { edits: edit, ..Quad::default() }.write_gltf(&dir, "bad-image.gltf");
        let imported = import(&path).unwrap();
        assert!(imported.warnings.iter().any(|w| w.contains(why)), "{:?}", imported.warnings);
    }
    // gltf-json's own validation would index the accessor list with this unchecked.
    let edit = vec![(r#""POSITION":0"#.to_string(), r#""POSITION":99"#.to_string())];
    let path = Quad { edits: edit, ..Quad::default() }.write_gltf(&dir, "position-range.gltf");
    let e = expect_error(import(&path), &path, "POSITION names accessor 99 but the file has");
    assert!(matches!(e, ImportError::Primitive { .. }), "{e}");

    let path = write(&dir, "garbage.gltf", b"{ this is not json");
    assert!(matches!(expect_error(import(&path), &path, "glTF"), ImportError::Gltf { .. }));
    let path = write(&dir, "model.xyz", b"");
    let e = expect_error(import(&path), &path, ".xyz");
    assert!(e.to_string().contains(".gltf, .glb, .obj"));
    // The Assimp formats are listed too: as read with the feature, as available without it.
    let assimp =
        if cfg!(feature = "assimp") { ".obj, .fbx, .dae" } else { "with the `assimp` feature also .fbx, .dae" };
    assert!(e.to_string().contains(assimp), "{e}");
    // An Assimp format without the feature says how to get it.
    if !cfg!(feature = "assimp") {
        let path = write(&dir, "model.fbx", b"");
        let e = expect_error(import(&path), &path, ".fbx");
        assert!(matches!(e, ImportError::AssimpNotBuilt { .. }), "{e}");
        assert!(e.to_string().contains("--features assimp"), "{e}");
    }
    let path = dir.join("does-not-exist.glb");
    assert!(matches!(expect_error(import(&path), &path, "cannot read"), ImportError::Io { .. }));
}

#[test]
fn zero_area_and_degenerate_uv_triangles_import_without_nan() {
    let dir = temp_dir("degenerate");
    // Triangle 0 has zero area (a repeated corner); triangle 1 (vertices 0, 2, 3) has all three
    // UVs equal, so its UVs define no tangent direction.
    let quad = Quad {
        indices: vec![0, 1, 1, 0, 2, 3],
        with_tangents: false,
        uvs: Some(vec![0.5, 0.5, 0.0, 0.0, 0.5, 0.5, 0.5, 0.5]),
        ..Quad::default()
    };
    let imported = import(quad.write_gltf(&dir, "degenerate.gltf")).unwrap();
    let m = &imported.meshes[0].mesh;
    m.validate().unwrap();
    assert!(m.tangents.iter().all(|t| t.is_finite() && (t.w == 1.0 || t.w == -1.0)));
    assert!(m.normals.iter().all(|n| n.is_finite()));
}

#[test]
fn obj_reads_mtl_fields_flips_v_once_and_survives_bad_files() {
    let dir = temp_dir("obj");
    std::fs::create_dir_all(dir.join("materials")).unwrap();
    write(&dir, "beside.png", &png());
    write(
        &dir,
        "materials/lib.mtl",
        b"newmtl shiny\nKa 0.1 0.2 0.3\nKd 0.4 0.5 0.6\nKs 0.7 0.8 0.9\nNs 64\nTr 0.25\nKe 1 0 0\nmap_Kd C:\\\\Users\\\\someone\\\\beside.png\nmap_Bump -bm 0.5 beside.png\n",
    );
    let obj = b"mtllib materials/lib.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl shiny\nf 1/1 2/2 3/3 4/4\n";
    let path = write(&dir, "quad.obj", obj);
    let imported = import(&path).unwrap();
    assert!(imported.warnings.is_empty(), "{:?}", imported.warnings);
    let m = &imported.materials[0];
    assert_eq!(
        (m.ambient, m.diffuse, m.specular),
        (Vec3::new(0.1, 0.2, 0.3), Vec3::new(0.4, 0.5, 0.6), Vec3::new(0.7, 0.8, 0.9))
    );
    assert_eq!((m.shininess, m.opacity, m.emissive), (64.0, 0.75, Vec3::X));
    assert!(m.is_blended());
    assert_eq!(m.normal_scale, 0.5, "-bm on a colour (normal) map is its scale");
    assert_eq!(imported.textures[m.diffuse_texture.unwrap()].color_space, ColorSpace::Srgb);
    assert_eq!(imported.textures[m.normal_texture.unwrap()].color_space, ColorSpace::Linear);
    let mesh = &imported.meshes[0].mesh;
    assert_eq!(mesh.triangle_count(), 2, "the quad is triangulated");
    // vt (0, 0) is the image's bottom-left: UV (0, 1) here.
    let corner = mesh.positions.iter().position(|&p| p == Vec3::ZERO).unwrap();
    assert_eq!(mesh.uvs[corner], Vec2::new(0.0, 1.0));
    assert!(mesh.normals.iter().all(|&n| n.abs_diff_eq(Vec3::Z, 1e-6)), "smooth normals generated");

    let path = write(&dir, "bad-index.obj", b"v 0 0 0\nv 1 0 0\nf 1 2 7\n");
    let error = import(&path).expect_err("out of range");
    assert!(error.to_string().contains("bad-index.obj"), "{error}");
    let path = write(&dir, "nan.obj", b"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
    assert!(import(&path).is_err());
    let path = write(&dir, "missing-mtl.obj", b"mtllib nowhere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let imported = import(&path).unwrap();
    assert!(imported.warnings.iter().any(|w| w.contains("material library")));
}

#[test]
fn uris_naming_devices_are_refused_not_read_forever() {
    // /dev/zero would be an endless read: the importer must check for a regular file first.
    let dir = std::env::temp_dir().join(format!("relief-devzero-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("devzero.gltf");
    std::fs::write(&path, r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"/dev/zero"}]}"#).unwrap();
    let start = std::time::Instant::now();
    let err = relief_assets::import(&path).map(|_| ()).unwrap_err().to_string();
    assert!(err.contains("/dev/zero") && err.contains("regular file"), "{err}");
    assert!(start.elapsed() < std::time::Duration::from_secs(5), "refused at once");
    let obj = dir.join("devzero.obj");
    std::fs::write(&obj, "mtllib /dev/zero\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    // A material library that cannot be read is a warning or an error, but never a hang.
    let _ = relief_assets::import(&obj);
    assert!(start.elapsed() < std::time::Duration::from_secs(5));
}

#[test]
fn obj_faces_may_mix_corner_forms() {
    let dir = temp_dir("obj-mixed");
    // A folded strip: triangles 1-3 lie in z = 0 facing +Z, triangle 4 hangs below the edge 1–2
    // facing −Y. Corners mix v, v/vt, v//vn and v/vt/vn, within faces and across them.
    let obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 -1\n\
               vt 0.25 0.75\nvt 1 0\nvt 0.5 0.5\n\
               vn 0.6 0 0.8\n\
               f 1/1/1 2//1 3\n\
               f 1/3 3/2 4\n\
               f 4 -5/-3 3//-1\n\
               f 2/2 1 5\n";
    let path = write(&dir, "mixed.obj", obj.as_bytes());
    let imported = import(&path).unwrap();
    assert!(imported.warnings.is_empty(), "{:?}", imported.warnings);
    assert_eq!(imported.meshes.len(), 1);
    let mesh = &imported.meshes[0].mesh;
    mesh.validate().unwrap();
    assert_eq!(mesh.triangle_count(), 4);
    assert!(mesh.normals.iter().all(|n| n.is_finite() && (n.length() - 1.0).abs() < 1e-5), "{:?}", mesh.normals);
    let corners: Vec<(Vec3, Vec2, Vec3)> = mesh
        .indices
        .iter()
        .map(|&i| (mesh.positions[i as usize], mesh.uvs[i as usize], mesh.normals[i as usize]))
        .collect();
    // The file's own normal is kept where given (f 1/1/1, 2//1, 3//-1).
    let given = Vec3::new(0.6, 0.0, 0.8);
    assert_eq!([corners[0].2, corners[1].2, corners[8].2], [given; 3]);
    // UVs where given, V flipped once: vt (0.25, 0.75) is UV (0.25, 0.25); `-5/-3` is v 1, vt 1.
    assert_eq!((corners[0].0, corners[0].1), (Vec3::ZERO, Vec2::new(0.25, 0.25)));
    assert_eq!((corners[7].0, corners[7].1), (Vec3::ZERO, Vec2::new(0.25, 0.25)));
    assert_eq!(corners[4].1, Vec2::new(1.0, 1.0), "vt 2 = (1, 0) flips to (1, 1)");
    // A corner without vt gets (0, 0), as a mesh without UVs does.
    assert_eq!(corners[1].1, Vec2::ZERO);
    // Corners without vn get the smooth normal of their position, the same on both sides of a UV
    // seam: position 1 appears as `1/3` (face 2) and as `1` (face 4), and both see the +Z faces
    // and the −Y face around it. Position 4 is only in +Z faces.
    let generated = |position: Vec3, uv: Vec2| {
        corners.iter().find(|c| c.0 == position && c.1 == uv).map(|c| c.2).expect("corner present")
    };
    let at_origin = [generated(Vec3::ZERO, Vec2::new(0.5, 0.5)), generated(Vec3::ZERO, Vec2::ZERO)];
    assert_eq!(at_origin[0], at_origin[1], "one smooth normal per position, whatever its UVs");
    assert!(at_origin[0].z > 0.0 && at_origin[0].y < 0.0, "{}", at_origin[0]);
    assert!(generated(Vec3::new(0.0, 1.0, 0.0), Vec2::ZERO).abs_diff_eq(Vec3::Z, 1e-6));
}

#[test]
fn malformed_obj_faces_are_errors_naming_file_and_line() {
    let dir = temp_dir("obj-malformed");
    let header = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n";
    // Line 6 is `o thing`; the body starts on line 7.
    for (name, body, line, needle) in [
        ("letter", "f 1/x/1 2/1/1 3/1/1", 7, "face corner `1/x/1`: texture coordinate index `x` is not a whole number"),
        ("range", "f 1 2 9", 7, "position index 9 is out of range: the file has 3 positions"),
        ("uv-range", "f 1/1 2/5 3/1", 7, "texture coordinate index 5 is out of range"),
        ("normal-range", "f 1//1 2//2 3//1", 7, "normal index 2 is out of range"),
        ("zero", "f 0 1 2", 7, "0 is not an index"),
        ("relative", "f -9 1 2", 7, "-9 reaches back past the first of the 3"),
        ("four-parts", "f 1/1/1/1 2 3", 7, "more than three indices"),
        ("no-position", "f /1 2 3", 7, "no position index"),
        ("short-vertex", "v 1 2\nf 1 2 3", 7, "`v` takes x y z"),
        ("short-normal", "vn 0 1\nf 1 2 3", 7, "`vn` takes x y z"),
        // A position is judged where a face uses it.
        ("nan", "v nan 0 0\nf 4 2 3", 8, "position 4 is [NaN, 0, 0], which is not finite"),
    ] {
        let path = write(&dir, &format!("{name}.obj"), format!("{header}o thing\n{body}\n").as_bytes());
        let error = import(&path).expect_err(name);
        let message = error.to_string();
        assert!(matches!(error, ImportError::ObjLine { line: l, .. } if l == line), "{name}: {error:?}");
        assert!(message.contains(&path.display().to_string()), "{name} names the file: {message}");
        assert!(message.contains(&format!("line {line}: ")), "{name} names line {line}: {message}");
        assert!(message.contains(needle), "{name} says `{needle}`: {message}");
        assert!(message.contains("`thing`"), "{name} names the object: {message}");
    }
}

#[test]
fn obj_lists_its_material_libraries_and_every_texture_path_tried() {
    let dir = temp_dir("obj-dependencies");
    std::fs::create_dir_all(dir.join("materials")).unwrap();
    write(&dir, "materials/lib.mtl", b"newmtl m\nKd 1 1 1\nmap_Kd textures/albedo.png\nnorm C:\\\\art\\\\normal.png\n");
    write(&dir, "normal.png", &png());
    let obj =
        "mtllib materials/lib.mtl\nmtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nusemtl m\nf 1/1 2/1 3/1\n";
    let path = write(&dir, "model.obj", obj.as_bytes());
    let imported = import(&path).unwrap();
    assert_eq!(
        imported.dependencies,
        [
            dir.join("materials/lib.mtl"),
            // Not there, nor is the file of that name beside the model; both are watched.
            dir.join("materials/textures/albedo.png"),
            dir.join("albedo.png"),
            // The foreign path points nowhere; the file beside the model is what was used.
            dir.join("materials/C:/art/normal.png"),
            dir.join("normal.png"),
            dir.join("missing.mtl"),
        ]
    );
    assert!(imported.warnings.iter().any(|w| w.contains("albedo.png")), "{:?}", imported.warnings);
    assert!(imported.warnings.iter().any(|w| w.contains("missing.mtl")), "{:?}", imported.warnings);
}

#[test]
fn mtl_colours_with_fewer_than_three_numbers_are_read_or_refused_without_panicking() {
    let dir = temp_dir("obj-short-colours");
    let obj = b"mtllib colours.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n";
    // The MTL specification lets r stand for all three.
    write(&dir, "colours.mtl", b"newmtl m\nKd 0.5\nKs 0.25\n");
    let imported = import(write(&dir, "grey.obj", obj)).unwrap();
    assert!(imported.warnings.is_empty(), "{:?}", imported.warnings);
    assert_eq!((imported.materials[0].diffuse, imported.materials[0].specular), (Vec3::splat(0.5), Vec3::splat(0.25)));
    // Two numbers made tobj's parser panic; now the library is refused with the line.
    write(&dir, "colours.mtl", b"newmtl m\nKd 1 0\n");
    let imported = import(write(&dir, "broken.obj", obj)).unwrap();
    assert!(
        imported.warnings.iter().any(|w| w.contains("material library") && w.contains("line 2: `Kd` needs r g b")),
        "{:?}",
        imported.warnings
    );
    assert_eq!(imported.meshes[0].mesh.triangle_count(), 1);
}

#[test]
fn named_files_come_from_the_text_alone_even_when_the_import_fails() {
    let dir = temp_dir("named-files");
    let obj = write(&dir, "broken.obj", b"mtllib a.mtl\nmtllib  sub/b.mtl\nv 0 0 0\nf 1 2 3\n");
    assert!(import(&obj).is_err(), "the face names vertices that do not exist");
    assert_eq!(relief_assets::named_files(&obj), vec![dir.join("a.mtl"), dir.join("sub/b.mtl")]);
    let gltf = write(
        &dir,
        "broken.gltf",
        br#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":8,"uri":"gone.bin"}],"images":[{"uri":"maps/t.png"}]}"#,
    );
    assert!(import(&gltf).is_err(), "the buffer is missing");
    let expected = vec![dir.join("gone.bin"), dir.join("maps/t.png"), dir.join("t.png")];
    assert_eq!(relief_assets::named_files(&gltf), expected);
    assert!(relief_assets::named_files(dir.join("nothing.glb")).is_empty());
}

#[test]
fn a_read_policy_is_asked_before_any_named_file_is_read() {
    use relief_assets::{ImportOptions, import_with};
    let base = temp_dir("read-policy");
    let dir = base.join("model");
    std::fs::create_dir_all(&dir).unwrap();
    write(&base, "outside.png", &png());
    let inside = dir.canonicalize().unwrap();
    let asked = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let log = std::sync::Arc::clone(&asked);
    let options = ImportOptions {
        read_policy: Some(std::sync::Arc::new(move |path: &Path| {
            log.lock().unwrap().push(path.to_path_buf());
            let canonical = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
            if canonical.starts_with(&inside) { Ok(()) } else { Err("outside the sandbox".into()) }
        })),
        ..ImportOptions::default()
    };
    // OBJ: a valid PNG outside is refused, so the checker stands in with a warning.
    write(&dir, "m.mtl", b"newmtl m\nmap_Kd ../outside.png\n");
    let obj = write(&dir, "m.obj", b"mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nusemtl m\nf 1/1 2/1 3/1\n");
    let (imported, _) = import_with(&obj, &options).unwrap();
    let texture = &imported.textures[imported.materials[0].diffuse_texture.unwrap()];
    assert_eq!(texture, &relief_assets::fallback_texture(ColorSpace::Srgb), "the outside PNG was not used");
    assert!(imported.warnings.iter().any(|w| w.contains("outside the sandbox")), "{:?}", imported.warnings);
    assert!(asked.lock().unwrap().contains(&dir.join("m.mtl")), "the library was asked about too");
    assert!(imported.dependencies.contains(&dir.join("../outside.png")));
    // Without a policy the same model reads it.
    let free = import(&obj).unwrap();
    let read = &free.textures[free.materials[0].diffuse_texture.unwrap()];
    assert_ne!(read, texture);
    // Imports build mip chains on the importing thread, so the upload only copies them.
    assert!(read.has_mips(), "{} mip levels", read.mips.len());

    // glTF: a buffer outside fails the import with the policy's reason.
    let quad = Quad::default();
    let (bin, json) = quad.build();
    write(&base, "outside.bin", &bin);
    let gltf = write(&dir, "q.gltf", json.replace("BUFFER_URI", r#","uri":"../outside.bin""#).as_bytes());
    let e = import_with(&gltf, &options).map(|_| ()).unwrap_err();
    assert!(matches!(e, ImportError::Buffer { .. }) && e.to_string().contains("outside the sandbox"), "{e}");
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
