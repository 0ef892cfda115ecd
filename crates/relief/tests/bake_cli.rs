//! `relief bake HIGH LOW` as a user meets it: two model files in, three maps out whose contents
//! are what the surfaces say; missing files, a missing folder and meshes that do not meet end in a
//! message naming the problem and a non-zero exit, never a panic.

#![allow(clippy::unwrap_used)]

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use glam::Vec2;
use relief_core::{Mesh, primitives};

fn relief(args: &[&str]) -> (Option<i32>, String, String) {
    let output = Command::new(env!("CARGO_BIN_EXE_relief")).args(args).output().unwrap();
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

fn scratch_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("relief-bake-cli-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(path: &Path) -> &str {
    path.to_str().expect("temp paths are UTF-8 here")
}

/// The mesh as an OBJ (v flipped back to OBJ's bottom-left origin).
fn write_obj(path: &Path, mesh: &Mesh) {
    let mut text = String::new();
    for p in &mesh.positions {
        writeln!(text, "v {} {} {}", p.x, p.y, p.z).unwrap();
    }
    for uv in &mesh.uvs {
        writeln!(text, "vt {} {}", uv.x, 1.0 - uv.y).unwrap();
    }
    for n in &mesh.normals {
        writeln!(text, "vn {} {} {}", n.x, n.y, n.z).unwrap();
    }
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [t[0] + 1, t[1] + 1, t[2] + 1];
        writeln!(text, "f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}").unwrap();
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn a_bumpy_surface_bakes_onto_a_quad_into_three_maps() {
    let dir = scratch_dir("maps");
    let low = primitives::quad(2.0, 2.0);
    // A ridge along x: 0.2 deep at u = 0.5, rising to the surface at the edges.
    let high = relief_core::displacement::displace(
        &relief_core::displacement::subdivide(&low, 6).unwrap(),
        0.2,
        |uv: Vec2| 1.0 - (std::f32::consts::PI * uv.x).sin(),
    )
    .unwrap();
    let (high_path, low_path) = (dir.join("high.obj"), dir.join("wall.obj"));
    write_obj(&high_path, &high);
    write_obj(&low_path, &low);
    let (code, stdout, stderr) = relief(&[
        "bake",
        s(&high_path),
        s(&low_path),
        "--out-dir",
        s(&dir),
        "--width",
        "64",
        "--height",
        "32",
        "--max-distance",
        "0.3",
    ]);
    assert_eq!(code, Some(0), "{stdout}\n{stderr}");
    assert!(stdout.contains("2048 of 2048 texels covered") && stdout.contains("0 found no surface"), "{stdout}");
    let map = |suffix: &str| image::open(dir.join(format!("wall_{suffix}.png"))).unwrap().to_rgba8();
    let (tangent, height) = (map("tangent_normal"), map("height"));
    assert_eq!(tangent.dimensions(), (64, 32));
    assert_eq!(map("object_normal").dimensions(), (64, 32));
    // Heights: deepest (black) in the middle column, white at the edges.
    let h = |x: u32| height.get_pixel(x, 16)[0];
    assert!(h(32) < 8 && h(0) > 240 && h(63) > 240, "{} {} {}", h(0), h(32), h(63));
    // The ridge's left flank faces +x (red above 128), the right one −x, the middle straight up.
    let r = |x: u32| tangent.get_pixel(x, 16)[0];
    assert!(r(16) > 150 && r(48) < 106 && r(32).abs_diff(128) < 6, "{} {} {}", r(16), r(32), r(48));
    // Texel centres 0.5/64 from the edges and 0.5/64 from the middle: sin(π/128) to sin(π·31.5/64).
    let scale: f32 =
        stdout.split("height_scale ").nth(1).unwrap().trim_end_matches(|c: char| !c.is_ascii_digit()).parse().unwrap();
    let expected = 0.2 * ((std::f32::consts::PI * 31.5 / 64.0).sin() - (std::f32::consts::PI * 0.5 / 64.0).sin());
    assert!((scale - expected).abs() < 0.005, "{scale} vs {expected}: {stdout}");
}

#[test]
fn bad_inputs_end_in_a_message_not_a_panic() {
    let dir = scratch_dir("bad");
    let low = dir.join("low.obj");
    write_obj(&low, &primitives::quad(2.0, 2.0));
    let far = dir.join("far.obj");
    let mut moved = primitives::quad(2.0, 2.0);
    for p in &mut moved.positions {
        p.z += 10.0;
    }
    write_obj(&far, &moved);
    for (args, words) in [
        (vec!["bake", "nope.obj", s(&low)], vec!["nope.obj"]),
        (vec!["bake", s(&low), s(&low), "--out-dir", s(&dir.join("missing"))], vec!["--out-dir", "not a folder"]),
        (vec!["bake", s(&low), s(&low), "--width", "0"], vec!["--width"]),
        (vec!["bake", s(&low), s(&low), "--max-distance=-1"], vec!["not a positive distance"]),
    ] {
        let (code, stdout, stderr) = relief(&args);
        assert!(matches!(code, Some(1 | 2)), "{args:?}: {code:?}\n{stdout}\n{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        for w in words {
            assert!(stderr.contains(w), "{args:?}: `{w}` not in {stderr}");
        }
    }
    // Meshes that never meet: the maps are written and the miss is said, with what to do about it.
    let (code, stdout, _) =
        relief(&["bake", s(&far), s(&low), "--out-dir", s(&dir), "--width", "16", "--height", "16"]);
    assert_eq!(code, Some(0));
    assert!(stdout.contains("256 found no surface") && stdout.contains("raise --max-distance"), "{stdout}");
}
