//! Files built to hurt the importer (issue 12, "Bounded imports"), one test per hole: an OBJ
//! statement continued over many lines, an `EXT_mesh_gpu_instancing` count far beyond the file,
//! accessor counts beyond any buffer, an image header claiming more texels than the machine holds;
//! and every field of the import budget refused just over its limit and accepted at it.

#![allow(clippy::unwrap_used)]

mod common;

use relief_core::test_support::png_header_only;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::hand_made::{base64, floats};
use relief_assets::{BudgetItem, ImportBudget, ImportError, ImportOptions, Imported, import, import_with};

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("relief-assets-hostile-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// A `width × height` PNG of mid grey.
fn png(width: u32, height: u32) -> Vec<u8> {
    let image = image::RgbaImage::from_pixel(width, height, image::Rgba([128, 128, 128, 255]));
    let mut bytes = Vec::new();
    image.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png).unwrap();
    bytes
}

fn with_budget(budget: ImportBudget) -> ImportOptions {
    ImportOptions { budget, ..ImportOptions::default() }
}

fn import_under(path: &Path, budget: ImportBudget) -> Result<Imported, ImportError> {
    import_with(path, &with_budget(budget)).map(|(imported, _)| imported)
}

/// The error must be OverBudget for `what`, name `path`, and report the limit and the total found.
#[track_caller]
fn assert_over(result: Result<Imported, ImportError>, path: &Path, what: BudgetItem, limit: u64, found: u64) {
    match result {
        Err(ImportError::OverBudget { path: p, what: w, limit: l, found: f }) => {
            assert_eq!((p.as_path(), w, l, f), (path, what, limit, found));
        }
        Err(other) => panic!("expected over budget for {what}, got: {other}"),
        Ok(_) => panic!("expected over budget for {what}, but the import succeeded"),
    }
}

/// Before the fix, joining each `\` line re-formatted the whole statement so far: quadratic. In
/// this test's profile (`[profile.test]`, opt-level 1) the old code took 0.82 s for 40 000
/// continuations, 4.1 s for 80 000 and 9.4 s for the 120 000 here; joined into one buffer the
/// whole import takes under 0.1 s. Two seconds is a generous margin either way.
#[test]
fn obj_line_continuations_join_in_linear_time() {
    const CONTINUATIONS: usize = 120_000;
    let dir = temp_dir("continuations");
    let mut text = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3");
    for _ in 0..CONTINUATIONS {
        text.push_str(" \\\n1 2 3");
    }
    text.push_str("\nf 1 2 3\n");
    let path = write(&dir, "continued.obj", text.as_bytes());
    let started = Instant::now();
    let imported = import(&path).unwrap();
    let took = started.elapsed();
    assert!(took < Duration::from_secs(2), "{CONTINUATIONS} continuations took {took:?}");
    // One face of 3 + 3·n corners fans into 3·n + 1 triangles, then the plain face on the line
    // after the continued statement adds one: every continued line was joined, none swallowed.
    let mesh = &imported.meshes[0].mesh;
    assert_eq!(mesh.triangle_count(), 3 * CONTINUATIONS + 2);
    assert_eq!(mesh.vertex_count(), 3, "the corners name the same three vertices");
    assert_eq!(&mesh.indices[..6], &[0, 1, 2, 0, 2, 0]);
}

/// A glTF of about 700 bytes declaring `instances` `EXT_mesh_gpu_instancing` instances through a
/// sparse accessor without a buffer view (zeros plus one substitution), on each of `nodes` nodes.
fn instancing_bomb(dir: &Path, instances: u64, nodes: usize) -> PathBuf {
    let mut bin = floats(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    bin.extend(0u32.to_le_bytes());
    bin.extend(floats(&[5.0, 0.0, 0.0]));
    write(dir, "bomb.bin", &bin);
    let node_list: Vec<String> = (0..nodes)
        .map(|i| {
            format!(
                r#"{{"name":"n{i}","mesh":0,"extensions":{{"EXT_mesh_gpu_instancing":{{"attributes":{{"TRANSLATION":1}}}}}}}}"#
            )
        })
        .collect();
    let roots: Vec<String> = (0..nodes).map(|i| i.to_string()).collect();
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"extensionsUsed":["EXT_mesh_gpu_instancing"],
"buffers":[{{"byteLength":52,"uri":"bomb.bin"}}],
"bufferViews":[{{"buffer":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":4}},{{"buffer":0,"byteOffset":40,"byteLength":12}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
{{"componentType":5126,"count":{instances},"type":"VEC3","sparse":{{"count":1,"indices":{{"bufferView":1,"componentType":5125}},"values":{{"bufferView":2}}}}}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
"nodes":[{}],"scenes":[{{"nodes":[{}]}}],"scene":0}}"#,
        node_list.join(","),
        roots.join(",")
    );
    write(dir, "bomb.gltf", json.as_bytes())
}

/// Before the budget, the bomb below with a million instances took 543 MB to import, and with
/// 16 Mi instances the import aborted on allocation failure after 8.9 GB (under a 12 GB cap; on a
/// 4 GiB machine, an out-of-memory kill). Now the default budget refuses it from the declared
/// count, before the accessor is read or any instance node made.
#[test]
fn an_instancing_bomb_is_refused_by_the_default_budget_before_anything_is_allocated() {
    let dir = temp_dir("instancing-bomb");
    let path = instancing_bomb(&dir, 16 << 20, 1);
    assert!(std::fs::metadata(&path).unwrap().len() < 1024, "the bomb is a small file");
    let started = Instant::now();
    let result = import(&path);
    let took = started.elapsed();
    assert_over(result, &path, BudgetItem::Instances, ImportBudget::DEFAULT.max_instances, 16 << 20);
    // Refused in 0.28 ms here (unoptimised test build, 2 cores shared with other builds); before
    // the budget the same file allocated for seconds until it failed. 20 ms is 70 times the
    // measurement, argued: the test runs beside the whole suite on a loaded machine, and what it
    // must catch is instance nodes being made at all (16 Mi of them cannot be made in 20 ms).
    eprintln!("16 Mi declared instances refused in {took:?}");
    assert!(took < Duration::from_millis(20), "refused in {took:?}");
    // Four nodes sharing the accessor: the first is already too many.
    let path = instancing_bomb(&dir, 100_000, 4);
    let e = import(&path).map(|_| ()).unwrap_err();
    assert!(matches!(e, ImportError::OverBudget { what: BudgetItem::Instances, found: 300_000, .. }), "{e}");
    assert!(e.to_string().contains("bomb.gltf") && e.to_string().contains("instances"), "{e}");
    // Within the budget the same file imports, one node per instance.
    let path = instancing_bomb(&dir, 1000, 2);
    let imported = import(&path).unwrap();
    assert_eq!(imported.nodes.iter().filter(|n| n.name.contains('#')).count(), 2000);
    assert_eq!(imported.nodes.iter().map(|n| n.instances.len()).sum::<usize>(), 2000);
}

/// A glTF whose accessors claim far more elements than its buffer, which is not even there: the
/// counts alone refuse it, before any buffer is read.
#[test]
fn declared_accessor_counts_are_refused_before_any_buffer_is_read() {
    let dir = temp_dir("declared-counts");
    let primitives: Vec<String> = (0..64).map(|_| r#"{"attributes":{"POSITION":0,"NORMAL":0}}"#.to_string()).collect();
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":12,"uri":"absent.bin"}}],
"bufferViews":[{{"buffer":0,"byteLength":12}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":1000000,"type":"VEC3","min":[0,0,0],"max":[1,1,1]}}],
"meshes":[{{"primitives":[{}]}}],"nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0}}"#,
        primitives.join(",")
    );
    let path = write(&dir, "claims.gltf", json.as_bytes());
    // 64 primitives of a million vertices: the fifth passes the 4 Mi default.
    assert_over(import(&path), &path, BudgetItem::Vertices, 4 << 20, 5_000_000);
    // Without a budget the missing buffer is what fails it, which shows the budget came first.
    let e = import_under(&path, ImportBudget::UNLIMITED).map(|_| ()).unwrap_err();
    assert!(matches!(e, ImportError::Buffer { .. }), "{e}");
}

/// An image header claiming 16384 × 16384 texels (1 GiB decoded), in a file of about 50 bytes:
/// refused from the header by the default budget (128 Mi texels). Before, a 1 MB PNG of that size
/// took 2.1 GB at peak and 5.4 s to import.
#[test]
fn an_image_header_claiming_huge_dimensions_is_refused_before_decoding() {
    let dir = temp_dir("huge-header");
    write(&dir, "huge.png", &png_header_only(16384, 16384));
    write(&dir, "m.mtl", b"newmtl m\nmap_Kd huge.png\n");
    let obj = write(&dir, "m.obj", b"mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nusemtl m\nf 1/1 2/1 3/1\n");
    let started = Instant::now();
    assert_over(import(&obj), &obj, BudgetItem::Texels, 128 << 20, 16384 * 16384);
    assert!(started.elapsed() < Duration::from_secs(1), "{:?}", started.elapsed());
    // With room in the budget the header passes and decoding then fails on the missing texels (a
    // warning and the checker): so the refusal above came from the header, not from decoding.
    let imported = import_under(&obj, ImportBudget::UNLIMITED).unwrap();
    assert!(imported.warnings.iter().any(|w| w.contains("huge.png")), "{:?}", imported.warnings);
    assert_eq!(imported.textures[0].width, 8, "the checker stands in");

    // The same header as a glTF image, in a data URI.
    let gltf = textured_triangle_gltf(&dir, "huge.gltf", &png_header_only(16384, 16384), None);
    assert_over(import(&gltf), &gltf, BudgetItem::Texels, 128 << 20, 2 * 16384 * 16384);
}

/// One triangle with normals and u16 indices, its material's base colour and normal textures both
/// `image` (two textures: one sRGB, one linear), on one node; with `instances`, that node has
/// `EXT_mesh_gpu_instancing` with that many translations.
fn textured_triangle_gltf(dir: &Path, name: &str, image: &[u8], instances: Option<usize>) -> PathBuf {
    let mut bin = floats(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    bin.extend(floats(&[0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0]));
    bin.extend(floats(&[0.0, 0.0, 1.0, 0.0, 0.0, 1.0]));
    bin.extend([0u16, 1, 2, 0].iter().flat_map(|i| i.to_le_bytes()));
    let count = instances.unwrap_or(0);
    for i in 0..count {
        bin.extend(floats(&[i as f32, 0.0, 0.0]));
    }
    let (extension, used) = match instances {
        Some(_) => (
            r#","extensions":{"EXT_mesh_gpu_instancing":{"attributes":{"TRANSLATION":4}}}"#,
            r#""EXT_mesh_gpu_instancing""#,
        ),
        None => ("", ""),
    };
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"extensionsUsed":[{used}],
"buffers":[{{"byteLength":{len},"uri":"data:application/octet-stream;base64,{bin}"}}],
"bufferViews":[{{"buffer":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":36}},{{"buffer":0,"byteOffset":72,"byteLength":24}},{{"buffer":0,"byteOffset":96,"byteLength":6}},{{"buffer":0,"byteOffset":104,"byteLength":{inst_len}}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
{{"bufferView":1,"componentType":5126,"count":3,"type":"VEC3"}},{{"bufferView":2,"componentType":5126,"count":3,"type":"VEC2"}},
{{"bufferView":3,"componentType":5123,"count":3,"type":"SCALAR"}},{{"bufferView":4,"componentType":5126,"count":{count_or_one},"type":"VEC3"}}],
"images":[{{"uri":"data:image/png;base64,{png}"}}],"textures":[{{"source":0}}],
"materials":[{{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":0}}}},"normalTexture":{{"index":0}}}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1,"TEXCOORD_0":2}},"indices":3,"material":0}}]}}],
"nodes":[{{"mesh":0{extension}}}],"scenes":[{{"nodes":[0]}}],"scene":0}}"#,
        len = bin.len(),
        bin = base64(&bin),
        inst_len = (12 * count).max(12),
        count_or_one = count.max(1),
        png = base64(image),
    );
    write(dir, name, json.as_bytes())
}

/// Every field with a small custom budget: a glTF triangle (3 vertices, 3 indices, 5 instances,
/// a 2×3 image used as two textures: 12 texels) and an OBJ quad (4 vertices, 6 indices, 1
/// instance, a 2×3 texture: 6 texels), each accepted at the limit and refused one below it.
#[test]
fn each_budget_field_refuses_just_over_and_accepts_at_the_limit() {
    let dir = temp_dir("limits");
    let gltf = textured_triangle_gltf(&dir, "triangle.gltf", &png(2, 3), Some(5));
    write(&dir, "tex.png", &png(2, 3));
    write(&dir, "q.mtl", b"newmtl q\nmap_Kd tex.png\n");
    let obj = write(
        &dir,
        "quad.obj",
        b"mtllib q.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nusemtl q\nf 1/1/1 2/1/1 3/1/1 4/1/1\n",
    );
    let exact = |max_vertices, max_indices, max_instances, max_texels| ImportBudget {
        max_vertices,
        max_indices,
        max_instances,
        max_texels,
    };
    for (path, at_limit) in [(&gltf, exact(3, 3, 5, 12)), (&obj, exact(4, 6, 1, 6))] {
        let imported = import_under(path, at_limit).unwrap_or_else(|e| panic!("at the limit: {e}"));
        let vertices: usize = imported.meshes.iter().map(|m| m.mesh.vertex_count()).sum();
        let indices: usize = imported.meshes.iter().map(|m| m.mesh.indices.len()).sum();
        let instances: usize = imported.nodes.iter().map(|n| n.instances.len()).sum();
        let texels: u64 = imported.textures.iter().map(|t| u64::from(t.width) * u64::from(t.height)).sum();
        assert_eq!(
            (vertices as u64, indices as u64, instances as u64, texels),
            (at_limit.max_vertices, at_limit.max_indices, at_limit.max_instances, at_limit.max_texels),
            "{}: the import holds exactly what was counted",
            path.display()
        );
        for what in [BudgetItem::Vertices, BudgetItem::Indices, BudgetItem::Instances, BudgetItem::Texels] {
            let mut over = at_limit;
            let limit = at_limit.limit(what) - 1;
            match what {
                BudgetItem::Vertices => over.max_vertices = limit,
                BudgetItem::Indices => over.max_indices = limit,
                BudgetItem::Instances => over.max_instances = limit,
                BudgetItem::Texels => over.max_texels = limit,
            }
            assert_over(import_under(path, over), path, what, limit, limit + 1);
        }
    }
}

/// The callers that pass no options (the CLI's `import_timed`, the asset manager's `import`, a
/// script's `import_with(ImportOptions { read_policy, ..Default::default() })`) all get the
/// default budget.
#[test]
fn every_entry_point_applies_the_default_budget() {
    let dir = temp_dir("entry-points");
    let path = instancing_bomb(&dir, 1 << 20, 1);
    let is_over = |e: &ImportError| matches!(e, ImportError::OverBudget { what: BudgetItem::Instances, .. });
    assert!(is_over(&import(&path).map(|_| ()).unwrap_err()));
    assert!(is_over(&relief_assets::import_timed(&path).map(|_| ()).unwrap_err()));
    let policy: relief_assets::ReadPolicy = std::sync::Arc::new(|_: &Path| Ok(()));
    let sandboxed = ImportOptions { read_policy: Some(policy), ..Default::default() };
    assert_eq!(sandboxed.budget, ImportBudget::DEFAULT);
    assert!(is_over(&import_with(&path, &sandboxed).map(|_| ()).unwrap_err()));
    let manager = relief_assets::AssetManager::new().unwrap();
    let handle = manager.load_model(&path);
    match handle.wait(Duration::from_secs(30)) {
        relief_assets::AssetState::Failed(message) => assert!(message.contains("import budget"), "{message}"),
        _ => panic!("the manager loaded the bomb"),
    }
}
