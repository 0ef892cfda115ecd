//! Broken and hostile hand-made files, written to a temporary folder: each must give a typed error
//! naming the file (or the documented sanitising), never a panic; device URIs are refused, the
//! files a failed import names are still known, and a read policy is asked before any named file
//! is read.

#![allow(clippy::unwrap_used)]

mod common;

use std::path::Path;

use common::hand_made::{Quad, expect_error, png, temp_dir, write};
use relief_assets::{ImportError, import};
use relief_core::texture::ColorSpace;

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
