//! The code the fuzz targets run, shared with the corpus replay test
//! (`crates/relief-assets/tests/fuzz_corpus.rs` includes this file with `#[path]`), so that stable CI
//! replays every corpus file through exactly the path libFuzzer exercises.
//!
//! relief-assets imports only from paths (`relief_assets::import`), and its image decoder is
//! private, so each input is written into a fresh scratch folder and imported from there:
//!
//! - [`gltf`]: the input is the model file (`fuzz.glb` when it starts with the GLB magic, else
//!   `fuzz.gltf`).
//! - [`obj`]: the input up to the first [`MTL_MARKER`] line is `fuzz.obj`; what follows it, when
//!   present, is `fuzz.mtl` beside it (so `mtllib fuzz.mtl` in the OBJ part reaches fuzzed MTL text).
//! - [`image`]: the input is `fuzz.png`, used by a fixed OBJ/MTL quad as diffuse map, as `map_Bump`
//!   (a grey image is converted from a height map) and as `norm` normal map.
//!
//! Every scratch folder also holds `tex.png`, a valid 2×2 PNG, for inputs that reference it. A
//! successful import is also turned into a render scene ([`relief_assets::Imported::to_scene`]),
//! which walks the node tree and frames the model's bounds.

#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

use relief_assets::{ImportError, Imported};

/// Separates the OBJ part of an [`obj`] input from its MTL part.
pub const MTL_MARKER: &[u8] = b"# --- mtl ---\n";

/// The valid texture every scratch folder holds as `tex.png`.
pub const TEXTURE_PNG: &[u8] = include_bytes!("../corpus/image/valid-rgba-2x2.png");

/// The fixed model around an [`image`] input: a quad using `fuzz.png` in three texture slots.
const IMAGE_OBJ: &str = "mtllib image.mtl\n\
    v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n\
    o diffuse\nusemtl diffuse\nf 1/1/1 2/2/1 3/3/1\n\
    o bump\nusemtl bump\nf 1/1/1 3/3/1 4/4/1\n\
    o norm\nusemtl norm\nf 2/2/1 3/3/1 4/4/1\n";
const IMAGE_MTL: &str = "newmtl diffuse\nKd 1 1 1\nmap_Kd fuzz.png\n\
    newmtl bump\nmap_Bump -bm 2 fuzz.png\n\
    newmtl norm\nnorm fuzz.png\n";

/// One fuzz target's code path.
pub type Target = fn(&[u8]) -> Result<Imported, ImportError>;

/// Every target by its name, which is also its corpus folder's (`fuzz/corpus/<name>/`).
pub const TARGETS: &[(&str, Target)] = &[("gltf", gltf), ("obj", obj), ("image", image)];

/// A glTF (`.gltf` JSON or `.glb`) model file.
pub fn gltf(data: &[u8]) -> Result<Imported, ImportError> {
    let scratch = Scratch::new();
    let name = if data.starts_with(b"glTF") { "fuzz.glb" } else { "fuzz.gltf" };
    let path = scratch.write(name, data);
    finish(relief_assets::import(path))
}

/// An OBJ file, optionally followed by [`MTL_MARKER`] and an MTL file.
pub fn obj(data: &[u8]) -> Result<Imported, ImportError> {
    let scratch = Scratch::new();
    let (obj, mtl) = match data.windows(MTL_MARKER.len()).position(|w| w == MTL_MARKER) {
        Some(at) => (&data[..at], Some(&data[at + MTL_MARKER.len()..])),
        None => (data, None),
    };
    if let Some(mtl) = mtl {
        scratch.write("fuzz.mtl", mtl);
    }
    let path = scratch.write("fuzz.obj", obj);
    finish(relief_assets::import(path))
}

/// An image file (PNG or JPEG, sniffed from the content), as an OBJ model's textures.
pub fn image(data: &[u8]) -> Result<Imported, ImportError> {
    let scratch = Scratch::new();
    scratch.write("fuzz.png", data);
    scratch.write("image.mtl", IMAGE_MTL.as_bytes());
    let path = scratch.write("image.obj", IMAGE_OBJ.as_bytes());
    finish(relief_assets::import(path))
}

fn finish(result: Result<Imported, ImportError>) -> Result<Imported, ImportError> {
    if let Ok(imported) = &result {
        let _ = imported.to_scene();
    }
    result
}

/// A folder of its own under the system temporary folder, removed on drop (a panic included).
struct Scratch(PathBuf);

impl Scratch {
    fn new() -> Self {
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("relief-fuzz-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("fuzz harness: cannot create {}: {e}", dir.display()));
        let scratch = Self(dir);
        scratch.write("tex.png", TEXTURE_PNG);
        scratch
    }

    fn write(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let path = self.0.join(name);
        std::fs::write(&path, bytes).unwrap_or_else(|e| panic!("fuzz harness: cannot write {}: {e}", path.display()));
        path
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
