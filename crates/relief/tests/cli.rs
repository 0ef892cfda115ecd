//! The `relief` binary as a user meets it: bad input must end in a clear message and a non-zero exit
//! (never a panic or a wgpu abort), and good input must write PNGs that show the demo.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

use image::{Rgb, RgbImage};

/// What the demo's clear colour, linear 0.02, becomes in the sRGB target.
const BACKGROUND: Rgb<u8> = Rgb([39, 39, 39]);

#[derive(Debug)]
struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

fn relief_with_env(args: &[&str], env: &[(&str, &str)]) -> Run {
    let mut command = Command::new(env!("CARGO_BIN_EXE_relief"));
    // clap reads WGPU_BACKEND; one set in the developer's or CI's shell must not change these runs.
    command.args(args).env_remove("WGPU_BACKEND");
    for (key, value) in env {
        command.env(key, value);
    }
    let output = command.output().unwrap();
    Run {
        code: output.status.code(),
        stdout: String::from_utf8_lossy(&output.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
    }
}

fn relief(args: &[&str]) -> Run {
    relief_with_env(args, &[])
}

/// A fresh folder of this process and test alone, so parallel tests and earlier runs cannot mix.
fn scratch_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("relief-cli-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn path_str(path: &Path) -> &str {
    path.to_str().expect("temp paths are UTF-8 here")
}

/// Checks that a run was refused properly; returns a description of what was wrong, if anything.
fn refusal_problem(run: &Run, exit_code: i32, words: &[&str]) -> Option<String> {
    let mut problems = Vec::new();
    if run.code != Some(exit_code) {
        problems.push(format!("exit code {:?}, expected {exit_code}", run.code));
    }
    if run.stderr.contains("panicked") {
        problems.push("it panicked".to_string());
    }
    let stderr = run.stderr.to_lowercase();
    for word in words {
        if !stderr.contains(&word.to_lowercase()) {
            problems.push(format!("stderr does not mention `{word}`"));
        }
    }
    if run.stdout.contains("wrote") {
        problems.push("it claims to have written an image".to_string());
    }
    (!problems.is_empty()).then(|| format!("{}; stderr:\n{}", problems.join(", "), run.stderr))
}

fn assert_refused(args: &[&str], env: &[(&str, &str)], exit_code: i32, words: &[&str]) {
    let run = relief_with_env(args, env);
    if let Some(problem) = refusal_problem(&run, exit_code, words) {
        panic!("relief {args:?} (env {env:?}): {problem}");
    }
}

/// clap's usage-error exit status.
const USAGE: i32 = 2;
/// What `main` returns for an error found after parsing.
const FAILURE: i32 = 1;

#[test]
fn bad_options_are_refused_by_the_parser() {
    let cases: &[(&[&str], &[&str])] = &[
        (&["render", "--width", "0"], &["--width", "0 is not in 1..=65536"]),
        (&["render", "--height", "0"], &["--height", "0 is not in 1..=65536"]),
        (&["render", "--width", "100000", "--height", "100000"], &["--width", "100000"]),
        (&["render", "--width", "wide"], &["--width", "wide"]),
        // A closed set names the bad value and lists the allowed ones (clap's wording).
        (&["render", "--msaa", "3"], &["--msaa", "invalid value '3'", "possible values: 1, 4"]),
        (&["render", "--view", "bogus"], &["--view", "invalid value 'bogus'", "normals"]),
        (&["render", "--backend", "metal"], &["--backend", "invalid value 'metal'", "vulkan"]),
        (&["render", "--normal-path", "sideways"], &["--normal-path", "invalid value 'sideways'", "tangent, world"]),
        (&["render", "--shading", "toon"], &["--shading", "invalid value 'toon'", "blinn-phong"]),
        (&["render", "--tangents", "magic"], &["--tangents", "invalid value 'magic'", "mikktspace"]),
        (&["render", "--camera", "orbit"], &["--camera", "invalid value 'orbit'", "file, framed"]),
        (&["bench", "--suite", "speed"], &["--suite", "invalid value 'speed'", "normal-mapping, lights, models"]),
        (&["render", "--time", "nan"], &["time `nan` must be finite"]),
        (&["render", "--time", "inf"], &["time `inf` must be finite"]),
        (&["render", "--fps", "0"], &["fps `0` must be greater than zero"]),
        (&["render", "--fps=-2"], &["fps `-2` must be greater than zero"]),
        (&["render", "--frames", "0"], &["--frames", "0 is not in 1..=10000"]),
        (&["frobnicate"], &["unrecognized subcommand", "frobnicate"]),
        (&[], &["usage"]),
    ];
    // All cases are run before failing, so one report lists every regression.
    let failures: Vec<String> = cases
        .iter()
        .filter_map(|(args, words)| {
            refusal_problem(&relief(args), USAGE, words).map(|p| format!("relief {args:?}: {p}"))
        })
        .collect();
    assert!(failures.is_empty(), "{} of {} cases wrong:\n{}", failures.len(), cases.len(), failures.join("\n"));
}

#[test]
fn bad_backend_in_environment_is_refused() {
    assert_refused(
        &["render"],
        &[("WGPU_BACKEND", "nonsense")],
        USAGE,
        &["invalid value 'nonsense'", "--backend", "auto, gl, vulkan"],
    );
}

#[test]
fn size_beyond_the_adapter_is_refused_not_a_wgpu_panic() {
    // 65536 passes clap's range, so only the adapter-limit check stands between it and wgpu.
    assert_refused(
        &["render", "--width", "65536", "--height", "65536", "--msaa", "1"],
        &[],
        FAILURE,
        &["target size 65536×65536 is invalid", "--width 65536 --height 65536", "on this adapter"],
    );
}

#[test]
fn bad_output_paths_are_refused_before_rendering() {
    let dir = scratch_dir("bad-out");
    assert_refused(
        &["render", "--out", "/nonexistent-dir/x.png"],
        &[],
        FAILURE,
        &["--out /nonexistent-dir/x.png", "the folder /nonexistent-dir does not exist"],
    );
    let jpg = dir.join("image.jpg");
    assert_refused(&["render", "--out", path_str(&jpg)], &[], FAILURE, &["image.jpg", "must be a .png file"]);
    assert!(!jpg.exists(), "a refused --out must not be written");
    let _ = std::fs::remove_dir_all(&dir);
}

fn open_rgb(path: &Path) -> RgbImage {
    image::open(path).unwrap_or_else(|e| panic!("{} does not decode: {e}", path.display())).into_rgb8()
}

fn is_background(p: &Rgb<u8>) -> bool {
    p.0.iter().zip(BACKGROUND.0).all(|(&a, b)| a.abs_diff(b) <= 2)
}

/// A small, quick render: GL (present wherever Mesa is), no MSAA.
fn small_render_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["render", "--backend", "gl", "--width", "64", "--height", "48", "--msaa", "1", "--out", out];
    args.extend_from_slice(extra);
    args
}

fn assert_success(run: &Run) {
    assert_eq!(run.code, Some(0), "relief failed:\n{}", run.stderr);
    assert!(!run.stderr.contains("panicked"), "{}", run.stderr);
}

#[test]
fn small_render_writes_the_demo() {
    let dir = scratch_dir("small");
    let out = dir.join("x.png");
    let run = relief(&small_render_args(path_str(&out), &[]));
    assert_success(&run);
    assert!(run.stdout.contains(&format!("wrote {}", out.display())), "stdout: {}", run.stdout);
    assert!(run.stdout.contains("64×48"), "stdout: {}", run.stdout);

    let image = open_rgb(&out);
    assert_eq!(image.dimensions(), (64, 48));
    for (x, y) in [(0, 0), (63, 0), (0, 47), (63, 47)] {
        assert!(
            is_background(image.get_pixel(x, y)),
            "corner ({x}, {y}) is {:?}, not the clear colour",
            image.get_pixel(x, y)
        );
    }
    // The cubes fill much of the middle of the frame (the thin gap between them is background).
    let centre: Vec<&Rgb<u8>> =
        (12..36).flat_map(|y| (8..56).map(move |x| (x, y))).map(|(x, y)| image.get_pixel(x, y)).collect();
    let covered = centre.iter().filter(|p| !is_background(p)).count();
    assert!(covered * 2 > centre.len(), "only {covered} of {} centre pixels show the cubes", centre.len());
    // Bricks are red-brown: lit cube pixels have more red than blue.
    let reddish = centre.iter().filter(|p| !is_background(p) && p.0[0] > p.0[2] + 10).count();
    assert!(reddish * 10 > covered * 8, "only {reddish} of {covered} cube pixels are brick-coloured");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The README's first command, exactly as written (1920×1080, 4× MSAA, culling on, the default
/// backend), against the same command with `--culling off`: the frame is lit by the point light, not
/// by ambient light alone (which tops out at 68 here), and culling changes no pixel by more than a
/// level.
#[test]
fn the_readme_command_draws_the_lit_demo() {
    let dir = scratch_dir("readme");
    let (culled, unculled) = (dir.join("relief.png"), dir.join("unculled.png"));
    let run = relief(&["render", "--out", path_str(&culled)]);
    assert_success(&run);
    assert!(run.stdout.contains("1920×1080"), "stdout: {}", run.stdout);
    assert_success(&relief(&["render", "--culling", "off", "--out", path_str(&unculled)]));
    let (a, b) = (open_rgb(&culled), open_rgb(&unculled));
    assert_eq!(a.dimensions(), (1920, 1080));
    let brightest = a.pixels().map(|p| p.0.into_iter().max().unwrap()).max().unwrap();
    assert!(brightest > 200, "the brightest pixel is {brightest}: the point light is missing");
    let diff = a.pixels().zip(b.pixels()).map(|(p, q)| (0..3).map(|i| p[i].abs_diff(q[i])).max().unwrap()).max();
    assert!(diff <= Some(1), "culled and unculled README renders differ by {diff:?} levels");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn frame_sequence_follows_the_light() {
    let dir = scratch_dir("frames");
    let out = dir.join("x.png");
    let run = relief(&small_render_args(path_str(&out), &["--frames", "3", "--fps", "2"]));
    assert_success(&run);
    assert!(!out.exists(), "a sequence writes numbered frames, not {}", out.display());
    let images: Vec<RgbImage> = (0..3)
        .map(|i| {
            let path = dir.join(format!("x-{i:04}.png"));
            assert!(run.stdout.contains(&format!("wrote {}", path.display())), "stdout: {}", run.stdout);
            open_rgb(&path)
        })
        .collect();
    assert!(!dir.join("x-0003.png").exists(), "three frames asked for, a fourth written");
    for t in ["0.000", "0.500", "1.000"] {
        assert!(run.stdout.contains(&format!("light at t = {t} s")), "no frame at t = {t} in stdout: {}", run.stdout);
    }
    for (a, b) in [(0, 1), (1, 2), (0, 2)] {
        let changed = images[a]
            .pixels()
            .zip(images[b].pixels())
            .filter(|(p, q)| p.0.iter().zip(q.0).any(|(&u, v)| u.abs_diff(v) > 4))
            .count();
        // The light sweeps across both cubes, so much of their area changes shade.
        assert!(changed > 200, "frames {a} and {b} differ in only {changed} pixels: the light did not move");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn normals_view_shows_unit_normals_on_the_right_cube() {
    let dir = scratch_dir("normals");
    let out = dir.join("n.png");
    let run = relief(&small_render_args(path_str(&out), &["--view", "normals"]));
    assert_success(&run);
    let image = open_rgb(&out);
    assert_eq!(image.dimensions(), (64, 48));

    // The right cube's screen box, from its non-background pixels in the right half.
    let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
    for (x, y, _) in image.enumerate_pixels().filter(|(x, _, p)| *x >= 32 && !is_background(p)) {
        (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
    }
    assert!(x1 > x0 + 8 && y1 > y0 + 8, "no right cube found: box ({x0}, {y0})..({x1}, {y1})");
    let (cx, cy) = ((x0 + x1) / 2, (y0 + y1) / 2);
    let p = image.get_pixel(cx, cy);
    assert!(!is_background(p), "right cube centre ({cx}, {cy}) is the clear colour");
    // The normals view stores n·0.5+0.5 exactly, so decoding must give a unit vector facing the camera.
    let n: Vec<f32> = p.0.iter().map(|&c| c as f32 / 255.0 * 2.0 - 1.0).collect();
    let length = n.iter().map(|c| c * c).sum::<f32>().sqrt();
    assert!((length - 1.0).abs() < 0.05, "right cube centre {p:?} decodes to {n:?}, length {length}");
    assert!(n[2] > 0.2, "right cube centre normal {n:?} does not face the camera (+z)");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn lights_demo_renders_deferred_and_forward_plus() {
    let dir = scratch_dir("lights");
    for pipeline in ["deferred", "forward"] {
        let out = dir.join(format!("{pipeline}.png"));
        let run =
            relief(&small_render_args(path_str(&out), &["--demo", "lights", "--lights", "64", "--pipeline", pipeline]));
        assert_success(&run);
        assert!(run.stdout.contains("64 lights"), "{}", run.stdout);
        let image = open_rgb(&out);
        let lit = image.pixels().filter(|p| !is_background(p) && p.0.iter().any(|&c| c > 40)).count();
        assert!(lit > 100, "{pipeline}: the lights show ({lit} lit pixels)");
    }
}

#[test]
fn pipeline_and_scene_options_are_checked() {
    let dir = scratch_dir("pipeline-options");
    let out = dir.join("x.png");
    let out = path_str(&out);
    for (args, words) in [
        (vec!["--pipeline", "sideways"], vec!["pipeline", "sideways"]),
        (vec!["--culling", "maybe"], vec!["culling", "maybe"]),
        (vec!["--demo", "teapot"], vec!["demo", "teapot"]),
        (vec!["--lights", "0", "--demo", "lights"], vec!["lights", "0"]),
    ] {
        let mut all = vec!["render", "--out", out];
        all.extend(args.iter().copied());
        assert_refused(&all, &[], 2, &words);
    }
    for (args, words) in [
        (vec!["--pipeline", "deferred", "--msaa", "4"], vec!["deferred", "--msaa 1"]),
        (vec!["--lights", "5"], vec!["--lights", "--demo lights"]),
        (vec!["model.xyz"], vec!["model.xyz", ".lua", ".glb"]),
        (vec!["model.fbx"], vec!["model.fbx", "--features assimp", "libassimp-dev"]),
    ] {
        let mut all = vec!["render", "--backend", "gl", "--out", out];
        all.extend(args.iter().copied());
        assert_refused(&all, &[], 1, &words);
    }
}

#[test]
fn model_files_render_with_a_default_rig() {
    let corpus =
        relief_core::test_support::corpus_dir().join("gltf/NormalTangentTest/glTF-Binary/NormalTangentTest.glb");
    let dir = scratch_dir("model");
    let out = dir.join("model.png");
    let run = relief(&[
        "render",
        path_str(&corpus),
        "--backend",
        "gl",
        "--width",
        "96",
        "--height",
        "96",
        "--msaa",
        "1",
        "--out",
        path_str(&out),
    ]);
    assert_success(&run);
    assert!(run.stdout.contains("2 lights"), "default key and fill lights: {}", run.stdout);
    let image = open_rgb(&out);
    let lit = image.pixels().filter(|p| !is_background(p)).count();
    assert!(lit > 96 * 96 / 6, "the framed model fills much of the view ({lit} pixels)");
}

#[test]
fn scripts_choose_their_pipeline_through_the_root_entity() {
    let dir = scratch_dir("script-pipeline");
    let script = dir.join("scene.lua");
    std::fs::write(
        &script,
        "relief.model{ mesh = relief.mesh.cube(1), material = relief.material{} }\n\
         relief.camera{ position = vec3(0, 0, 4), target = vec3(0, 0, 0) }\n\
         relief.point_light{ position = vec3(1, 1, 3), color = rgb(1, 1, 1) }\n\
         relief.root.pipeline = \"deferred\"\n",
    )
    .unwrap();
    let out = dir.join("x.png");
    let (script, out) = (path_str(&script), path_str(&out));
    // Deferred needs one sample: the script's choice shows in the refusal of --msaa 4 ...
    assert_refused(
        &["render", script, "--backend", "gl", "--msaa", "4", "--out", out],
        &[],
        1,
        &["deferred", "--msaa 1"],
    );
    // ... and in the default sample count, which it lowers to 1, so this render succeeds.
    assert_success(&relief(&["render", script, "--backend", "gl", "--width", "32", "--height", "32", "--out", out]));
    // The command line wins over the script.
    assert_success(&relief(&[
        "render",
        script,
        "--backend",
        "gl",
        "--pipeline",
        "forward",
        "--msaa",
        "4",
        "--width",
        "32",
        "--height",
        "32",
        "--out",
        out,
    ]));
    std::fs::write(dir.join("bad.lua"), "relief.root.pipeline = \"raytraced\"\n").unwrap();
    let bad = dir.join("bad.lua");
    assert_refused(
        &["render", path_str(&bad), "--backend", "gl", "--out", out],
        &[],
        1,
        &["bad.lua", "raytraced", "deferred"],
    );
}

#[test]
fn a_model_is_seen_through_its_own_camera_unless_framing_is_asked_for() {
    // One triangle at the origin, and a camera at z = 5 turned to look away from it.
    let gltf = r#"{"asset":{"version":"2.0"},
"buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AACAvwAAgL8AAAAAAACAPwAAgL8AAAAAAAAAAAAAgD8AAAAA"}],
"bufferViews":[{"buffer":0,"byteLength":36}],
"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[-1,-1,0],"max":[1,1,0]}],
"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
"cameras":[{"type":"perspective","perspective":{"yfov":0.8,"znear":0.1,"zfar":100}}],
"nodes":[{"mesh":0},{"camera":0,"translation":[0,0,5],"rotation":[0,1,0,0]}],
"scenes":[{"nodes":[0,1]}],"scene":0}"#;
    let dir = scratch_dir("own-camera");
    let model = dir.join("away.gltf");
    std::fs::write(&model, gltf).unwrap();
    let lit_pixels = |camera: &str| {
        let out = dir.join(format!("{camera}.png"));
        let mut args = small_render_args(path_str(&out), &["--camera", camera]);
        args.insert(1, path_str(&model));
        let run = relief(&args);
        assert_success(&run);
        open_rgb(&out).pixels().filter(|p| !is_background(p)).count()
    };
    assert_eq!(lit_pixels("file"), 0, "the file's camera looks away from the triangle");
    assert!(lit_pixels("framed") > 200, "the framing camera sees it");
    assert_refused(&["render", path_str(&model), "--camera", "orbit"], &[], 2, &["orbit", "file", "framed"]);
}

#[test]
fn the_default_rig_can_join_a_models_own_lights() {
    let gltf = r#"{"asset":{"version":"2.0"},"extensionsUsed":["KHR_lights_punctual"],
"extensions":{"KHR_lights_punctual":{"lights":[{"type":"point","intensity":0.01}]}},
"buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AACAvwAAgL8AAAAAAACAPwAAgL8AAAAAAAAAAAAAgD8AAAAA"}],
"bufferViews":[{"buffer":0,"byteLength":36}],
"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[-1,-1,0],"max":[1,1,0]}],
"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
"nodes":[{"mesh":0},{"translation":[0,0,30],"extensions":{"KHR_lights_punctual":{"light":0}}}],
"scenes":[{"nodes":[0,1]}],"scene":0}"#;
    let dir = scratch_dir("light-rig");
    let model = dir.join("dim.gltf");
    std::fs::write(&model, gltf).unwrap();
    let render = |extra: &[&str]| {
        let out = dir.join(format!("rig-{}.png", extra.len()));
        let mut args = small_render_args(path_str(&out), extra);
        args.insert(1, path_str(&model));
        let run = relief(&args);
        assert_success(&run);
        let image = open_rgb(&out);
        let centre = image.get_pixel(32, 24).0;
        (run.stdout, centre.iter().map(|&c| u32::from(c)).sum::<u32>())
    };
    let (own, dim) = render(&[]);
    let (both, bright) = render(&["--light-rig"]);
    assert!(own.contains("1 lights"), "{own}");
    assert!(both.contains("3 lights"), "{both}");
    assert!(bright > dim + 60, "the rig lights the triangle: {dim} then {bright}");
}

/// The README's first command on a headless machine (no `XDG_RUNTIME_DIR`, no Wayland) prints
/// its one line and no `error:`: Mesa's Vulkan device-select layer used to ask Wayland for the
/// default GPU there and libwayland printed `error: XDG_RUNTIME_DIR is invalid or not set in the
/// environment.` twice before a correct image (`crates/relief/src/quiet.rs`). Where lavapipe is
/// installed (CI) this fails without the fix; on GL alone it passes either way.
#[test]
fn a_headless_render_prints_no_error_line() {
    let dir = scratch_dir("headless");
    let out = dir.join("demo.png");
    let mut command = Command::new(env!("CARGO_BIN_EXE_relief"));
    command
        .args(["render", "--width", "160", "--height", "90", "--out", path_str(&out)])
        .env_remove("WGPU_BACKEND")
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("NODEVICE_SELECT");
    let output = command.output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(!stderr.lines().any(|l| l.contains("error:")), "an error line on a successful run:\n{stderr}");
    assert!(String::from_utf8_lossy(&output.stdout).starts_with("wrote "), "{output:?}");
    assert_eq!(image::open(&out).unwrap().into_rgb8().dimensions(), (160, 90));
}
