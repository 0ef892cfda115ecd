//! Hand-made files for the import tests: a glTF quad carrying every attribute and material field a
//! test may want (written as `.gltf` with a data URI, or as `.glb`), a tiny PNG, a fresh folder.

use std::path::{Path, PathBuf};

use glam::Vec3;
use relief_assets::ImportError;

pub fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("relief-assets-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn base64(bytes: &[u8]) -> String {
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

pub fn floats(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// A unit quad in the XY plane facing +Z: positions, normals, UV0, UV1, COLOR_0 (u8 normalised)
/// and TANGENT with w = −1, indices of `index_type` (5121 u8, 5123 u16, 5125 u32, or None for
/// non-indexed), and a normal-mapped material whose images are `image_uri`.
pub struct Quad {
    pub index_type: Option<u32>,
    pub positions: Vec<f32>,
    pub indices: Vec<u32>,
    /// Overrides of the JSON (accessor 0's byteOffset etc.) by plain text replacement.
    pub edits: Vec<(String, String)>,
    pub image_uri: String,
    pub required: Vec<String>,
    pub with_tangents: bool,
    /// TEXCOORD_0 for each vertex; the default repeats the quad's corners.
    pub uvs: Option<Vec<f32>>,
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

impl Quad {
    pub fn vertex_count(&self) -> usize {
        self.positions.len() / 3
    }

    /// The binary buffer and the JSON that describes it.
    pub fn build(&self) -> (Vec<u8>, String) {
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

    pub fn write_gltf(&self, dir: &Path, name: &str) -> PathBuf {
        let (bin, json) = self.build();
        let json =
            json.replace("BUFFER_URI", &format!(r#","uri":"data:application/octet-stream;base64,{}""#, base64(&bin)));
        let path = dir.join(name);
        std::fs::write(&path, json).unwrap();
        path
    }

    pub fn glb_bytes(&self) -> Vec<u8> {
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

/// The quad's TANGENT values, one vec4 a vertex, repeated when there are more than four.
pub const TANGENTS: [f32; 16] = [0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, -1.0, 0.6, 0.8, 0.0, -1.0, 0.0, 1.0, 0.0, 1.0];

pub fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// A 2×2 PNG: red, green / blue, white.
pub fn png() -> Vec<u8> {
    let image =
        image::RgbaImage::from_raw(2, 2, vec![255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 255])
            .unwrap();
    let mut bytes = Vec::new();
    image.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png).unwrap();
    bytes
}

pub fn expect_error(result: Result<relief_assets::Imported, ImportError>, path: &Path, needle: &str) -> ImportError {
    let error = result.expect_err("must fail");
    let message = error.to_string();
    assert!(message.contains(&path.display().to_string()), "names the file: {message}");
    assert!(message.contains(needle), "says what is wrong (`{needle}`): {message}");
    error
}
