//! `relief texture …` as a user meets it: bad files and sizes end in a message naming the file and
//! a non-zero exit (never a panic), good input writes maps that `inspect` reads back as what they
//! are, and `relief render` warns about a model whose normal map looks DirectX.

#![allow(clippy::unwrap_used)]

use relief_core::test_support::png_header_only as png_header;
use std::path::{Path, PathBuf};
use std::process::Command;

#[derive(Debug)]
struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

fn relief(args: &[&str]) -> Run {
    let output = Command::new(env!("CARGO_BIN_EXE_relief")).args(args).env_remove("WGPU_BACKEND").output().unwrap();
    Run {
        code: output.status.code(),
        stdout: String::from_utf8_lossy(&output.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
    }
}

fn scratch_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("relief-texture-cli-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(path: &Path) -> &str {
    path.to_str().expect("temp paths are UTF-8 here")
}

/// Refused with `code`, no panic, nothing written, and stderr mentioning every one of `words`.
fn assert_refused(args: &[&str], code: i32, words: &[&str]) {
    let run = relief(args);
    let stderr = run.stderr.to_lowercase();
    let missing: Vec<&&str> = words.iter().filter(|w| !stderr.contains(&w.to_lowercase())).collect();
    assert!(
        run.code == Some(code)
            && missing.is_empty()
            && !run.stderr.contains("panicked")
            && !run.stdout.contains("wrote"),
        "relief {args:?}: exit {:?} (expected {code}), missing {missing:?}; stderr:\n{}",
        run.code,
        run.stderr
    );
}

fn assert_ok(run: &Run) {
    assert_eq!(run.code, Some(0), "relief failed:\n{}", run.stderr);
    assert!(!run.stderr.contains("panicked"), "{}", run.stderr);
}

/// Heights with mixed curvature everywhere, as an 8-bit greyscale PNG.
fn write_heights(path: &Path) {
    let image = image::GrayImage::from_fn(64, 64, |x, y| {
        let (x, y) = (x as f32 * std::f32::consts::TAU / 64.0, y as f32 * std::f32::consts::TAU / 64.0);
        image::Luma([(128.0 + 50.0 * (2.0 * x).sin() * (3.0 * y).sin() + 30.0 * (x + 3.0 * y).cos()) as u8])
    });
    image.save(path).unwrap();
}

/// A unit quad facing +Z with UVs over the whole image, and an MTL naming `norm` for it.
fn write_quad(dir: &Path, uv_scale: f32, normal_map: Option<&str>) -> PathBuf {
    let obj = dir.join("quad.obj");
    let mut text = String::from("mtllib quad.mtl\nusemtl m\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n");
    for (u, v) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
        text += &format!("vt {} {}\n", u * uv_scale, v * uv_scale);
    }
    text += "vn 0 0 1\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n";
    std::fs::write(&obj, text).unwrap();
    let mtl = match normal_map {
        Some(file) => format!("newmtl m\nKd 0.8 0.8 0.8\nnorm {file}\n"),
        None => "newmtl m\nKd 0.8 0.8 0.8\n".into(),
    };
    std::fs::write(dir.join("quad.mtl"), mtl).unwrap();
    obj
}

#[test]
fn bad_files_are_refused_naming_the_file() {
    let dir = scratch_dir("bad-files");
    let missing = dir.join("missing.png");
    assert_refused(&["texture", "inspect", s(&missing)], 1, &[s(&missing), "cannot read"]);
    let garbage = dir.join("garbage.png");
    std::fs::write(&garbage, "not an image").unwrap();
    assert_refused(&["texture", "inspect", s(&garbage)], 1, &[s(&garbage), "not a png, jpeg or webp"]);
    assert_refused(&["texture", "flip-green", s(&garbage), s(&dir.join("o.png"))], 1, &[s(&garbage)]);
    assert_refused(&["texture", "inspect", s(&dir)], 1, &[s(&dir), "not a regular file"]);
    let truncated = dir.join("truncated.png");
    std::fs::write(&truncated, png_header(32, 32)).unwrap();
    assert_refused(&["texture", "height-to-normal", s(&truncated), s(&dir.join("o.png"))], 1, &[s(&truncated)]);
    assert!(!dir.join("o.png").exists());
}

#[test]
fn wrong_sizes_are_refused_before_decoding() {
    let dir = scratch_dir("sizes");
    let wide = dir.join("wide.png");
    std::fs::write(&wide, png_header(20_000, 4)).unwrap();
    assert_refused(&["texture", "inspect", s(&wide)], 1, &[s(&wide), "20000×4", "larger than 16384"]);
    // 16384² is a size a GPU takes, but twice the tools' texel budget.
    let huge = dir.join("huge.png");
    std::fs::write(&huge, png_header(16_384, 16_384)).unwrap();
    assert_refused(&["texture", "flip-green", s(&huge), s(&dir.join("o.png"))], 1, &[s(&huge), "more than the limit"]);
    let empty = dir.join("empty.png");
    std::fs::write(&empty, png_header(0, 8)).unwrap();
    assert_refused(&["texture", "inspect", s(&empty)], 1, &[s(&empty), "dimension"]);
}

#[test]
fn bad_outputs_and_options_are_refused() {
    let dir = scratch_dir("outputs");
    let heights = dir.join("h.png");
    write_heights(&heights);
    let jpeg = dir.join("n.jpg");
    assert_refused(&["texture", "height-to-normal", s(&heights), s(&jpeg)], 1, &[s(&jpeg), "must be a .png"]);
    let nowhere = dir.join("no/such/folder/n.png");
    assert_refused(&["texture", "flip-green", s(&heights), s(&nowhere)], 1, &["does not exist"]);
    assert_refused(
        &["texture", "height-to-normal", s(&heights), s(&dir.join("n.png")), "--strength=-2"],
        2,
        &["strength"],
    );
    assert_refused(
        &["texture", "height-to-normal", s(&heights), s(&dir.join("n.png")), "--wrap", "mirror"],
        2,
        &["repeat", "clamp"],
    );
    assert_refused(&["texture", "flip-green", s(&heights)], 2, &["OUT"]);
    assert_refused(&["texture", "inspect"], 2, &["FILE"]);
}

#[test]
fn models_that_cannot_define_a_basis_are_refused() {
    let dir = scratch_dir("models");
    let heights = dir.join("h.png");
    write_heights(&heights);
    let map = dir.join("n.png");
    assert_ok(&relief(&["texture", "height-to-normal", s(&heights), s(&map)]));
    let out = dir.join("o.png");
    let missing = dir.join("missing.glb");
    assert_refused(&["texture", "tangent-to-object", s(&missing), s(&map), s(&out)], 1, &[s(&missing), "cannot read"]);
    let text = dir.join("notes.txt");
    std::fs::write(&text, "hello").unwrap();
    assert_refused(&["texture", "tangent-to-object", s(&text), s(&map), s(&out)], 1, &[s(&text), "unsupported"]);
    // Every UV the same: no triangle has area in the image.
    let obj = write_quad(&dir, 0.0, None);
    assert_refused(&["texture", "object-to-tangent", s(&obj), s(&map), s(&out)], 1, &[s(&obj), "covers no texel"]);
    assert!(!out.exists());
}

fn inspect_json(path: &Path) -> String {
    let run = relief(&["texture", "inspect", "--json", s(path)]);
    assert_ok(&run);
    run.stdout
}

#[test]
fn made_maps_inspect_as_what_they_are_and_flip_green_twice_is_the_identity() {
    let dir = scratch_dir("round-trips");
    let heights = dir.join("h.png");
    write_heights(&heights);
    let (gl, dx) = (dir.join("gl.png"), dir.join("dx.png"));
    let run = relief(&["texture", "height-to-normal", s(&heights), s(&gl), "--strength", "8", "--wrap", "clamp"]);
    assert_ok(&run);
    assert!(run.stdout.contains(&format!("wrote {}", gl.display())), "{}", run.stdout);
    assert_ok(&relief(&[
        "texture",
        "height-to-normal",
        s(&heights),
        s(&dx),
        "--strength",
        "8",
        "--convention",
        "directx",
    ]));
    let json = inspect_json(&gl);
    assert!(
        json.contains("\"kind\":\"tangent-space-normal-map\"") && json.contains("\"convention\":\"opengl\""),
        "{json}"
    );
    // 64×64: a vote of four 32×32 tiles, every one reading OpenGL.
    assert!(json.contains("\"tiles\":{\"side\":32,\"tiles\":4,") && json.contains("\"directx\":0,"), "{json}");
    assert!(inspect_json(&dx).contains("\"convention\":\"directx\""));
    let report = relief(&["texture", "inspect", s(&dx)]);
    assert_ok(&report);
    assert!(report.stdout.contains("DirectX (green down the image)"), "{}", report.stdout);
    assert!(report.stdout.contains("  tiles:       4 tiles of 32×32: 0 read OpenGL, 4 DirectX"), "{}", report.stdout);
    assert!(report.stdout.contains("flip-green"), "{}", report.stdout);

    let (once, twice) = (dir.join("once.png"), dir.join("twice.png"));
    assert_ok(&relief(&["texture", "flip-green", s(&gl), s(&once)]));
    assert_ok(&relief(&["texture", "flip-green", s(&once), s(&twice)]));
    assert!(inspect_json(&once).contains("\"convention\":\"directx\""));
    let (a, b) = (image::open(&gl).unwrap().into_rgba8(), image::open(&twice).unwrap().into_rgba8());
    assert_eq!(a.as_raw(), b.as_raw());
    assert_ne!(a.as_raw(), image::open(&once).unwrap().into_rgba8().as_raw());
    // A greyscale height map is no normal map.
    assert!(inspect_json(&heights).contains("\"kind\":\"greyscale\""));
}

#[test]
fn object_and_tangent_space_round_trip_through_a_model() {
    let dir = scratch_dir("space");
    let heights = dir.join("h.png");
    write_heights(&heights);
    let map = dir.join("n.png");
    assert_ok(&relief(&["texture", "height-to-normal", s(&heights), s(&map), "--strength", "8"]));
    let obj = write_quad(&dir, 1.0, None);
    let (object, back) = (dir.join("object.png"), dir.join("back.png"));
    let run = relief(&["texture", "tangent-to-object", s(&obj), s(&map), s(&object)]);
    assert_ok(&run);
    assert!(run.stdout.contains("4096 texels inside"), "{}", run.stdout);
    assert_ok(&relief(&["texture", "object-to-tangent", s(&obj), s(&object), s(&back)]));
    let (a, b) = (image::open(&map).unwrap().into_rgba8(), image::open(&back).unwrap().into_rgba8());
    let worst = a.as_raw().iter().zip(b.as_raw()).map(|(x, y)| x.abs_diff(*y)).max().unwrap();
    assert!(worst <= 2, "round trip off by {worst} of 255");
}

#[test]
fn render_warns_about_a_directx_normal_map() {
    let dir = scratch_dir("render-warning");
    let heights = dir.join("h.png");
    write_heights(&heights);
    let dx = dir.join("dx.png");
    assert_ok(&relief(&[
        "texture",
        "height-to-normal",
        s(&heights),
        s(&dx),
        "--strength",
        "8",
        "--convention",
        "directx",
    ]));
    let gl = dir.join("gl.png");
    assert_ok(&relief(&["texture", "height-to-normal", s(&heights), s(&gl), "--strength", "8"]));
    for (map, warned) in [("dx.png", true), ("gl.png", false)] {
        let obj = write_quad(&dir, 1.0, Some(map));
        let out = dir.join("render.png");
        let run = relief(&[
            "render",
            s(&obj),
            "--backend",
            "gl",
            "--width",
            "32",
            "--height",
            "32",
            "--msaa",
            "1",
            "--out",
            s(&out),
        ]);
        assert_ok(&run);
        assert_eq!(run.stderr.contains("looks DirectX"), warned, "{map}: {}", run.stderr);
        assert!(out.exists(), "a warning does not stop the render");
    }
}
