//! `relief render SCENE.lua` as a user meets it: examples render, `--frame` and `--frames` follow
//! the script's `update`, and a broken script ends in `file:line` and a non-zero exit, never a panic.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

#[derive(Debug)]
struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

fn relief(args: &[&str]) -> Run {
    let output = Command::new(env!("CARGO_BIN_EXE_relief"))
        .args(args)
        .current_dir(workspace())
        .env_remove("WGPU_BACKEND")
        .output()
        .unwrap();
    Run {
        code: output.status.code(),
        stdout: String::from_utf8_lossy(&output.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
    }
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scratch_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("relief-script-cli-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn small<'a>(scene: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args =
        vec!["render", scene, "--backend", "gl", "--width", "160", "--height", "90", "--msaa", "1", "--out", out];
    args.extend_from_slice(extra);
    args
}

fn assert_success(run: &Run) {
    assert_eq!(run.code, Some(0), "relief failed:\n{}", run.stderr);
    assert!(!run.stderr.contains("panicked"), "{}", run.stderr);
}

fn non_background(path: &Path) -> usize {
    let image = image::open(path).unwrap().into_rgb8();
    let bg = *image.get_pixel(0, 0);
    image.pixels().filter(|p| p.0.iter().zip(bg.0).any(|(&a, b)| a.abs_diff(b) > 6)).count()
}

#[test]
fn the_demo_script_renders() {
    let dir = scratch_dir("demo");
    let out = dir.join("x.png");
    let run = relief(&small("examples/demo.lua", out.to_str().unwrap(), &[]));
    assert_success(&run);
    assert!(run.stdout.contains("wrote") && run.stdout.contains("160×90"), "{}", run.stdout);
    assert!(non_background(&out) > 160 * 90 / 5, "the cubes are in the picture");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn frame_and_frames_follow_update() {
    let dir = scratch_dir("frames");
    let seq = dir.join("seq.png");
    let run = relief(&small("examples/demo.lua", seq.to_str().unwrap(), &["--frames", "3", "--fps", "2"]));
    assert_success(&run);
    for i in 0..3 {
        assert!(dir.join(format!("seq-{i:04}.png")).exists(), "frame {i} written: {}", run.stdout);
    }
    assert!(run.stdout.contains("frame 2 at t = 1.000 s"), "{}", run.stdout);
    let one = dir.join("one.png");
    let run = relief(&small("examples/demo.lua", one.to_str().unwrap(), &["--frame", "2", "--fps", "2"]));
    assert_success(&run);
    assert!(run.stdout.contains("frame 2 at t = 1.000 s") && !run.stdout.contains("frame 0"), "{}", run.stdout);
    let a = image::open(&one).unwrap().into_rgb8();
    let b = image::open(dir.join("seq-0002.png")).unwrap().into_rgb8();
    assert_eq!(a, b, "--frame 2 is frame 2 of the sequence");
    let c = image::open(dir.join("seq-0000.png")).unwrap().into_rgb8();
    let changed =
        a.pixels().zip(c.pixels()).filter(|(p, q)| p.0.iter().zip(q.0).any(|(&u, v)| u.abs_diff(v) > 4)).count();
    assert!(changed > 100, "the light moved between frame 0 and 2 ({changed} pixels changed)");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_broken_script_exits_non_zero_with_file_and_line() {
    let dir = scratch_dir("broken");
    let cases = [
        ("syntax.lua", "local a = 1\nlocal b = = 2\n", "syntax.lua:2:"),
        ("runtime.lua", "local lamp = relief.point_light{}\n\nlamp.color = 'red'\n", "runtime.lua:3:"),
        ("loop.lua", "relief.entity{}\nwhile true do end\n", "loop.lua:2: script stopped: exceeded its budget"),
        ("escape.lua", "\nos.execute('touch /tmp/x')\n", "escape.lua:2: os.execute is not available"),
        ("update.lua", "function update(dt, t)\n  error('at frame ' .. t)\nend\n", "update.lua:2: at frame 0"),
        ("thread.lua", "relief.spawn(function()\n  error('in thread')\nend)\n", "thread.lua:2: in thread"),
    ];
    for (name, source, expected) in cases {
        std::fs::write(dir.join(name), source).unwrap();
        let out = dir.join("out.png");
        let run = relief(&small(dir.join(name).to_str().unwrap(), out.to_str().unwrap(), &[]));
        assert_eq!(run.code, Some(1), "{name}: {run:?}");
        assert!(!run.stderr.contains("panicked"), "{name}: {}", run.stderr);
        assert!(run.stderr.contains(expected), "{name}: stderr does not contain `{expected}`:\n{}", run.stderr);
        assert!(!out.exists(), "{name}: no image is written");
    }
    let run = relief(&small("no-such-scene.lua", dir.join("o.png").to_str().unwrap(), &[]));
    assert_eq!(run.code, Some(1));
    assert!(run.stderr.contains("no-such-scene.lua: cannot read the script"), "{}", run.stderr);
    let run = relief(&small("README.md", dir.join("o.png").to_str().unwrap(), &[]));
    assert!(run.code == Some(1) && run.stderr.contains("must be a Lua script"), "{}", run.stderr);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn allow_path_opens_a_folder_for_textures() {
    let dir = scratch_dir("allow");
    let scene_dir = dir.join("scene");
    let textures = dir.join("textures");
    std::fs::create_dir_all(&scene_dir).unwrap();
    std::fs::create_dir_all(&textures).unwrap();
    image::RgbaImage::from_pixel(4, 4, image::Rgba([255, 255, 255, 255])).save(textures.join("white.png")).unwrap();
    let script = scene_dir.join("scene.lua");
    std::fs::write(
        &script,
        "local t = relief.texture.load('../textures/white.png')\n\
         relief.model{ mesh = relief.mesh.cube(1), material = relief.material{ diffuse_texture = t } }\n\
         relief.point_light{ position = vec3(0, 2, 3) }\n\
         relief.camera{ position = vec3(0, 1, 3) }\n",
    )
    .unwrap();
    let out = dir.join("o.png");
    let refused = relief(&small(script.to_str().unwrap(), out.to_str().unwrap(), &[]));
    assert_eq!(refused.code, Some(1));
    assert!(refused.stderr.contains("scene.lua:1:") && refused.stderr.contains("--allow-path"), "{}", refused.stderr);
    let allowed =
        relief(&small(script.to_str().unwrap(), out.to_str().unwrap(), &["--allow-path", textures.to_str().unwrap()]));
    assert_success(&allowed);
    assert!(non_background(&out) > 100);
    let _ = std::fs::remove_dir_all(&dir);
}
