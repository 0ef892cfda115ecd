//! `relief view` end to end under a virtual X display (Xvfb): the viewer opens on the demo and on
//! a script, keys and a drag are sent with xdotool, and screenshots are taken through the viewer's
//! own key (P) and through the X server (`xwd`, what the window really shows). Checks: an orbit
//! drag moves the view; normal maps off changes the right cube and leaves the left one; the
//! window shows the frame P writes; the panel draws and hides; a script's `on_key` sees the keys
//! sent; a saved edit is drawn, and a broken one shows its error in the window while the last good
//! scene keeps being drawn. Without Xvfb, xdotool or xwd the tests say so loudly, and under CI
//! that is a failure.
#![allow(clippy::unwrap_used)]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

use relief_core::test_support::{ci, skipped};

/// Long enough for a debug build's first frame on llvmpipe with other builds sharing the cores.
const WAIT: Duration = Duration::from_secs(120);

fn have(tool: &str) -> bool {
    Command::new("sh").args(["-c", &format!("command -v {tool}")]).output().is_ok_and(|o| o.status.success())
}

/// One viewer at a time: each runs llvmpipe or lavapipe on every core, and several at once on a
/// busy 2-core machine slow the X server and the swap chains past what the tests wait for.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// The turn to run, when the tools are here; otherwise reports the skip (a failure under CI).
fn tools(test: &str) -> Option<std::sync::MutexGuard<'static, ()>> {
    let missing: Vec<_> = ["Xvfb", "xdotool", "xwd"].into_iter().filter(|t| !have(t)).collect();
    if missing.is_empty() {
        return Some(SERIAL.lock().unwrap_or_else(|e| e.into_inner()));
    }
    let why = format!("{} not installed (apt-get install -y xvfb xdotool x11-apps)", missing.join(", "));
    assert!(!ci(), "{test}: {why}");
    skipped(test, &why);
    None
}

/// A virtual display, ended on drop.
struct Display {
    server: Child,
    name: String,
}

impl Display {
    fn start(number: u32) -> Self {
        Self::start_with_screen(number, "800x600x24")
    }

    /// A display whose one screen is `screen` (WIDTHxHEIGHTxDEPTH).
    fn start_with_screen(number: u32, screen: &str) -> Self {
        let name = format!(":{number}");
        // A server killed earlier leaves its lock and socket behind; Xvfb then refuses the
        // number while the stale socket looks like a live server.
        let lock = PathBuf::from(format!("/tmp/.X{number}-lock"));
        let socket = PathBuf::from(format!("/tmp/.X11-unix/X{number}"));
        if let Ok(text) = std::fs::read_to_string(&lock) {
            let alive = text.trim().parse::<u32>().is_ok_and(|pid| Path::new(&format!("/proc/{pid}")).exists());
            if !alive {
                let _ = std::fs::remove_file(&lock);
                let _ = std::fs::remove_file(&socket);
            }
        }
        let mut server = Command::new("Xvfb")
            .args([&name, "-screen", "0", screen, "-nolisten", "tcp"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // Ready once a client can connect, not once the socket file exists.
        let until = Instant::now() + Duration::from_secs(20);
        loop {
            assert!(server.try_wait().unwrap().is_none(), "Xvfb {name} exited (is the display number taken?)");
            let probe = Command::new("xdotool").arg("getdisplaygeometry").env("DISPLAY", &name).output();
            if probe.is_ok_and(|o| o.status.success()) {
                break;
            }
            assert!(Instant::now() < until, "Xvfb {name} did not start");
            std::thread::sleep(Duration::from_millis(50));
        }
        Self { server, name }
    }
}

impl Drop for Display {
    fn drop(&mut self) {
        // SIGTERM, so the server removes its lock and socket.
        let _ = Command::new("kill").arg(self.server.id().to_string()).status();
        if !matches!(self.server.wait_timeout_or_kill(), Ok(())) {
            let _ = self.server.kill();
        }
        let _ = self.server.wait();
    }
}

trait WaitOrKill {
    fn wait_timeout_or_kill(&mut self) -> std::io::Result<()>;
}

impl WaitOrKill for Child {
    /// Waits up to 5 s for the child to end; kills it after that.
    fn wait_timeout_or_kill(&mut self) -> std::io::Result<()> {
        let until = Instant::now() + Duration::from_secs(5);
        while self.try_wait()?.is_none() {
            if Instant::now() > until {
                return self.kill();
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        Ok(())
    }
}

/// A running viewer and the lines it prints.
struct Viewer {
    child: Child,
    lines: Receiver<String>,
    display: String,
    window: String,
    shots: u32,
    /// What P's screenshots measure.
    shot_size: (u32, u32),
}

impl Viewer {
    /// A 320×240 viewer without its panel (so pictures are the scene alone).
    fn start(display: &Display, dir: &Path, args: &[&str]) -> Self {
        Self::start_sized(display, dir, args, (320, 240), false)
    }

    fn start_sized(display: &Display, dir: &Path, args: &[&str], (w, h): (u32, u32), panel: bool) -> Self {
        let size = ["--width".to_string(), w.to_string(), "--height".to_string(), h.to_string()];
        Self::start_with(display, dir, args, &size, (w, h), panel)
    }

    /// A viewer started with `size_args` (none: the size it picks), whose P screenshots measure
    /// `shot_size`.
    fn start_with(
        display: &Display,
        dir: &Path,
        args: &[&str],
        size_args: &[String],
        shot_size: (u32, u32),
        panel: bool,
    ) -> Self {
        let mut child = Command::new(env!("CARGO_BIN_EXE_relief"))
            .arg("view")
            .args(args)
            .args(if panel { &[][..] } else { &["--no-panel"][..] })
            .args(size_args)
            .arg("--screenshot-dir")
            .arg(dir)
            .env("DISPLAY", &display.name)
            .env_remove("WAYLAND_DISPLAY")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let (tx, lines) = channel();
        // Both streams feed one channel: results are printed to stdout, warnings and reload
        // errors to stderr.
        let stdout = child.stdout.take().unwrap();
        let stderr = child.stderr.take().unwrap();
        let tx_err = tx.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                eprintln!("viewer: {line}");
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                eprintln!("viewer (stderr): {line}");
                if tx_err.send(line).is_err() {
                    break;
                }
            }
        });
        let mut v = Self { child, lines, display: display.name.clone(), window: String::new(), shots: 0, shot_size };
        v.wait_for("relief view:");
        let out = v.xdotool(&["search", "--sync", "--name", "relief view"]);
        v.window = out.lines().next().unwrap().trim().to_string();
        // With no window manager, focus is given by hand; xdotool then sends real (XTest) key
        // events, which winit reads through XInput2, where synthetic ones are not seen.
        v.xdotool(&["windowfocus", "--sync", &v.window]);
        v
    }

    fn wait_for(&mut self, prefix: &str) -> String {
        let until = Instant::now() + WAIT;
        loop {
            let left = until.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) if line.starts_with(prefix) => return line,
                Ok(_) => {}
                Err(_) => {
                    let status = self.child.try_wait().unwrap();
                    panic!("the viewer never printed `{prefix}` (exit: {status:?})");
                }
            }
        }
    }

    fn xdotool(&self, args: &[&str]) -> String {
        let out = Command::new("xdotool").args(args).env("DISPLAY", &self.display).output().unwrap();
        assert!(out.status.success(), "xdotool {args:?}: {}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    fn key(&self, key: &str) {
        self.xdotool(&["key", key]);
    }

    /// Presses P and reads the PNG the viewer writes.
    fn screenshot(&mut self) -> image::RgbaImage {
        self.key("p");
        self.shots += 1;
        let line = self.wait_for("wrote ");
        let path = line.trim_start_matches("wrote ").split(" (").next().unwrap().to_string();
        assert!(path.ends_with(&format!("relief-view-{:04}.png", self.shots)), "{line}");
        let image = image::open(&path).unwrap().to_rgba8();
        assert_eq!(image.dimensions(), self.shot_size, "a screenshot is the window's size or --screenshot-size");
        image
    }

    /// What the X server shows in the window, through `xwd`, once a P screenshot has been taken
    /// (P is handled after the frame that saw every earlier event, and the window showed that
    /// frame before it, so a key just sent has reached the picture).
    fn window_image(&mut self) -> image::RgbaImage {
        self.window_and_shot().0
    }

    /// [`window_image`](Self::window_image), and the P screenshot taken just before it.
    fn window_and_shot(&mut self) -> (image::RgbaImage, image::RgbaImage) {
        let shot = self.screenshot();
        let out =
            Command::new("xwd").args(["-id", &self.window, "-silent"]).env("DISPLAY", &self.display).output().unwrap();
        assert!(out.status.success(), "xwd: {}", String::from_utf8_lossy(&out.stderr));
        (from_xwd(&out.stdout), shot)
    }

    /// Stops the scene's clock (F8), so pictures taken apart in time differ only by what the test
    /// changes.
    fn pause(&mut self) {
        self.key("F8");
        self.wait_for("relief view: paused");
        // Presentation may lag a frame or two behind (a swap chain of several images): frames
        // drawn after the pause push out those drawn before it.
        for _ in 0..3 {
            let _ = self.screenshot();
        }
    }

    /// [`window_image`](Self::window_image) once two captures in a row agree, so what the X
    /// server shows has settled.
    fn settled_window_image(&mut self) -> image::RgbaImage {
        let mut last = self.window_image();
        for _ in 0..10 {
            let next = self.window_image();
            if mean_difference(&last, &next, 0, last.width()) < 0.01 {
                return next;
            }
            last = next;
        }
        last
    }

    /// [`window_image`](Self::window_image) once `shows` accepts it, for a change a lagging swap
    /// chain may take a frame or two to show; the last try is returned either way.
    fn window_image_showing(&mut self, shows: impl Fn(&image::RgbaImage) -> bool) -> image::RgbaImage {
        let mut image = self.window_image();
        for _ in 0..10 {
            if shows(&image) {
                break;
            }
            image = self.window_image();
        }
        image
    }

    /// A left-button drag from (x0, y0) to (x1, y1) in window pixels, in steps so the viewer sees motion.
    fn drag(&self, (x0, y0): (i32, i32), (x1, y1): (i32, i32)) {
        let w = self.window.as_str();
        self.xdotool(&["mousemove", "--window", w, &x0.to_string(), &y0.to_string()]);
        self.xdotool(&["mousedown", "1"]);
        for i in 1..=8 {
            let (x, y) = (x0 + (x1 - x0) * i / 8, y0 + (y1 - y0) * i / 8);
            self.xdotool(&["mousemove", "--window", w, &x.to_string(), &y.to_string()]);
            std::thread::sleep(Duration::from_millis(60));
        }
        self.xdotool(&["mouseup", "1"]);
    }
}

impl Drop for Viewer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// An `xwd` dump (ZPixmap, 24 or 32 bits per pixel, either byte order) as an image.
fn from_xwd(bytes: &[u8]) -> image::RgbaImage {
    let field = |i: usize| u32::from_be_bytes(bytes[i * 4..i * 4 + 4].try_into().unwrap());
    let (header_size, format, width, height) = (field(0) as usize, field(2), field(4), field(5));
    let (byte_order, bits_per_pixel, bytes_per_line) = (field(7), field(11), field(12) as usize);
    let masks = [field(14), field(15), field(16)];
    let colours = field(19) as usize;
    assert_eq!(format, 2, "xwd wrote a ZPixmap");
    assert!(bits_per_pixel == 32 || bits_per_pixel == 24, "{bits_per_pixel} bits per pixel");
    let data = &bytes[header_size + colours * 12..];
    let step = bits_per_pixel as usize / 8;
    image::RgbaImage::from_fn(width, height, |x, y| {
        let at = y as usize * bytes_per_line + x as usize * step;
        let mut px = [0u8; 4];
        px[..step].copy_from_slice(&data[at..at + step]);
        let value =
            if byte_order == 0 { u32::from_le_bytes(px) } else { u32::from_be_bytes(px) >> (32 - bits_per_pixel) };
        let channel = |mask: u32| ((value & mask) >> mask.trailing_zeros()) as u8;
        image::Rgba([channel(masks[0]), channel(masks[1]), channel(masks[2]), 255])
    })
}

/// Mean absolute difference per channel over `x0..x1` of two images of one size.
fn mean_difference(a: &image::RgbaImage, b: &image::RgbaImage, x0: u32, x1: u32) -> f64 {
    let (mut sum, mut n) = (0u64, 0u64);
    for y in 0..a.height() {
        for x in x0..x1 {
            let (p, q) = (a.get_pixel(x, y).0, b.get_pixel(x, y).0);
            sum += (0..3).map(|c| u64::from(p[c].abs_diff(q[c]))).sum::<u64>();
            n += 3;
        }
    }
    sum as f64 / n as f64
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("relief-view-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Which pixels are the scene rather than the clear colour: the silhouette, which the demo's
/// moving light does not change but the camera does.
fn coverage(image: &image::RgbaImage) -> Vec<bool> {
    // The corner is background in the demo; a pixel within a level or two of it is too.
    let clear = image.get_pixel(0, 0).0;
    image.pixels().map(|p| p.0[..3].iter().zip(&clear).any(|(&c, &k)| c.abs_diff(k) > 2)).collect()
}

fn differing(a: &[bool], b: &[bool]) -> usize {
    a.iter().zip(b).filter(|(x, y)| x != y).count()
}

/// Display numbers per test, away from a desktop's :0 and from each other.
fn display_number(offset: u32) -> u32 {
    200 + (std::process::id() % 200) * 16 + offset
}

fn orbit_drag_moves_the_view(backend: &str, offset: u32) {
    let test = &format!("view::orbit_drag_moves_the_view ({backend})");
    let Some(_turn) = tools(test) else { return };
    let display = Display::start(display_number(offset));
    let dir = temp_dir(&format!("orbit-{backend}"));
    let mut viewer = Viewer::start(&display, &dir, &["--backend", backend]);
    let first = coverage(&viewer.screenshot());
    let still = coverage(&viewer.screenshot());
    viewer.drag((100, 120), (220, 150));
    let moved = coverage(&viewer.screenshot());
    let total = first.len();
    let covered = first.iter().filter(|&&c| c).count();
    assert!(covered > total / 10 && covered < total * 9 / 10, "the demo's cubes cover {covered} of {total} pixels");
    // Without input the silhouette stays (the light moves, the camera does not).
    assert!(differing(&first, &still) < total / 200, "{} pixels changed without input", differing(&first, &still));
    let changed = differing(&still, &moved);
    assert!(changed > total / 50, "the drag changed only {changed} of {total} pixels");
}

#[test]
fn orbit_drag_moves_the_view_gl() {
    orbit_drag_moves_the_view("gl", 0);
}

#[test]
fn orbit_drag_moves_the_view_vulkan() {
    orbit_drag_moves_the_view("vulkan", 1);
}

const KEY_SCRIPT: &str = r#"
relief.model{ mesh = relief.mesh.quad(4, 4), material = relief.material{ diffuse = rgb(1, 1, 1) } }
relief.camera{ position = vec3(0, 0, 3), target = vec3(0, 0, 0), fov = math.rad(60) }
local sun = relief.directional_light{ direction = vec3(0, 0, -1), color = rgb(1, 0, 0) }
keys = ""
function on_key(key, pressed)
  if pressed then keys = keys .. key end
  if key == "g" and pressed then sun.color = rgb(0, 1, 0) end
  if key == "b" and pressed and relief.input.key_down("b") then sun.color = rgb(0, 0, 1) end
end
"#;

fn centre(image: &image::RgbaImage) -> [u8; 3] {
    let p = image.get_pixel(160, 120).0;
    [p[0], p[1], p[2]]
}

#[test]
fn a_scripts_on_key_sees_the_keys_sent() {
    let test = "view::a_scripts_on_key_sees_the_keys_sent";
    let Some(_turn) = tools(test) else { return };
    let display = Display::start(display_number(2));
    let dir = temp_dir("keys");
    let script = dir.join("keys.lua");
    std::fs::write(&script, KEY_SCRIPT).unwrap();
    let mut viewer = Viewer::start(&display, &dir, &[script.to_str().unwrap(), "--backend", "gl"]);
    let [r, g, b] = centre(&viewer.screenshot());
    assert!(r > 100 && g < 30 && b < 30, "red light first: {:?}", [r, g, b]);
    viewer.key("g");
    let [r, g, b] = centre(&viewer.screenshot());
    assert!(g > 100 && r < 30 && b < 30, "on_key(\"g\", true) made the light green: {:?}", [r, g, b]);
    // The event comes with the polled state already down.
    viewer.xdotool(&["keydown", "b"]);
    let [r, g, b] = centre(&viewer.screenshot());
    viewer.xdotool(&["keyup", "b"]);
    assert!(b > 100 && r < 30 && g < 30, "relief.input.key_down(\"b\") inside on_key: {:?}", [r, g, b]);
}

fn lit_quad(colour: &str) -> String {
    format!(
        "relief.model{{ mesh = relief.mesh.quad(4, 4), material = relief.material{{ diffuse = rgb(1, 1, 1) }} }}\n\
         relief.camera{{ position = vec3(0, 0, 3), target = vec3(0, 0, 0), fov = math.rad(60) }}\n\
         relief.directional_light{{ direction = vec3(0, 0, -1), color = {colour} }}\n"
    )
}

/// Saving the script re-runs it and the next screenshot shows the edit; saving a broken script
/// prints its error with the file and line, and the last good version keeps being drawn.
#[test]
fn saving_the_script_reloads_it_and_a_broken_edit_keeps_the_last_good_one() {
    let test = "view::saving_the_script_reloads_it_and_a_broken_edit_keeps_the_last_good_one";
    let Some(_turn) = tools(test) else { return };
    let display = Display::start(display_number(3));
    let dir = temp_dir("reload");
    let script = dir.join("scene.lua");
    std::fs::write(&script, lit_quad("rgb(1, 0, 0)")).unwrap();
    let mut viewer = Viewer::start(&display, &dir, &[script.to_str().unwrap(), "--backend", "gl"]);
    let [r, g, b] = centre(&viewer.screenshot());
    assert!(r > 100 && g < 30 && b < 30, "red first: {:?}", [r, g, b]);

    std::fs::write(&script, lit_quad("rgb(0, 1, 0)")).unwrap();
    viewer.wait_for("relief view: reloaded");
    let [r, g, b] = centre(&viewer.screenshot());
    assert!(g > 100 && r < 30 && b < 30, "the saved edit is drawn: {:?}", [r, g, b]);

    // Line 3 is broken: the error names it, and the green scene stays.
    let broken = lit_quad("rgb(0, 1, 0)").replace("relief.directional_light{", "relief.directional_light{{ oops");
    let before = viewer.window_image();
    std::fs::write(&script, broken).unwrap();
    let error = viewer.wait_for("relief: reload of");
    assert!(error.contains("scene.lua:3") && error.contains("last good version keeps running"), "{error}");
    let [r, g, b] = centre(&viewer.screenshot());
    assert!(g > 100 && r < 30 && b < 30, "the last good scene keeps being drawn: {:?}", [r, g, b]);
    // The window shows the error: its dark red banner along the bottom, and the scene above it.
    let banner = |image: &image::RgbaImage| {
        image.pixels().filter(|p| p.0[0] > 60 && p.0[0] < 130 && p.0[1] < 30 && p.0[2] < 30).count()
    };
    // egui lays a new area out in the frame it first appears and shows it from the next one.
    let after = viewer.window_image_showing(|image| banner(image) > 800);
    assert!(banner(&before) < 50, "no banner before the broken edit: {}", banner(&before));
    assert!(banner(&after) > 800, "the error banner is shown: {} dark red pixels", banner(&after));
    let [r, g, b] = after.get_pixel(160, 60).0[..3].try_into().unwrap();
    assert!(g > 100 && r < 30 && b < 30, "the window keeps drawing the scene: {:?}", [r, g, b]);
}

fn tint(channel: &str) -> String {
    format!("fn custom_shade(color: vec4<f32>, c: CustomInput) -> vec4<f32> {{ return vec4<f32>({channel}, 1.0); }}\n")
}

/// Saving a WGSL file the script loaded (`relief.shader.load`) rebuilds the material's pipeline;
/// a shader that does not compile shows its error in the window and the last good one keeps
/// being drawn; fixing it again takes.
#[test]
fn saving_a_loaded_shader_rebuilds_it_and_a_broken_one_keeps_the_last_good_one() {
    let test = "view::saving_a_loaded_shader_rebuilds_it_and_a_broken_one_keeps_the_last_good_one";
    let Some(_turn) = tools(test) else { return };
    let display = Display::start(display_number(8));
    let dir = temp_dir("shader");
    let (script, shader) = (dir.join("scene.lua"), dir.join("tint.wgsl"));
    std::fs::write(&shader, tint("color.r, 0.0, 0.0")).unwrap();
    let scene = lit_quad("rgb(1, 1, 1)").replace(
        "material = relief.material{ diffuse = rgb(1, 1, 1) }",
        "material = relief.material{ diffuse = rgb(1, 1, 1), shader = relief.shader.load('tint.wgsl') }",
    );
    assert!(scene.contains("shader.load"), "{scene}");
    std::fs::write(&script, scene).unwrap();
    let mut viewer = Viewer::start(&display, &dir, &[script.to_str().unwrap(), "--backend", "gl"]);
    let [r, g, b] = centre(&viewer.screenshot());
    assert!(r > 100 && g < 30 && b < 30, "the red tint first: {:?}", [r, g, b]);

    std::fs::write(&shader, tint("0.0, color.g, 0.0")).unwrap();
    viewer.wait_for("relief view: reloaded");
    let [r, g, b] = centre(&viewer.screenshot());
    assert!(g > 100 && r < 30 && b < 30, "the saved shader is drawn: {:?}", [r, g, b]);

    std::fs::write(&shader, "fn custom_shade(color: vec4<f32>, c: CustomInput) -> vec4<f32> { return oops; }\n")
        .unwrap();
    let error = viewer.wait_for("relief: error (the last good version keeps running):");
    assert!(error.contains("`oops`") && error.contains("line 1, column 73 of the shader"), "{error}");
    let [r, g, b] = centre(&viewer.screenshot());
    assert!(g > 100 && r < 30 && b < 30, "the last good shader keeps being drawn: {:?}", [r, g, b]);

    std::fs::write(&shader, tint("0.0, 0.0, color.b")).unwrap();
    viewer.wait_for("relief view: reloaded");
    let [r, g, b] = centre(&viewer.screenshot());
    assert!(b > 100 && r < 30 && g < 30, "the fixed shader is drawn: {:?}", [r, g, b]);
}

/// `--dev DIR` reads the engine's WGSL from DIR (here a copy of relief-render's `src`): a saved
/// edit rebuilds the pipelines, a broken one shows its error and the last good shaders keep
/// drawing.
#[test]
fn dev_mode_rebuilds_the_engine_shaders_on_save_and_keeps_the_last_good_ones() {
    let test = "view::dev_mode_rebuilds_the_engine_shaders_on_save_and_keeps_the_last_good_ones";
    let Some(_turn) = tools(test) else { return };
    let display = Display::start(display_number(9));
    let dir = temp_dir("dev");
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../relief-render/src");
    let copy = dir.join("src");
    for folder in ["shader", "forward", "deferred", "cull"] {
        std::fs::create_dir_all(copy.join(folder)).unwrap();
        for entry in std::fs::read_dir(src.join(folder)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "wgsl") {
                std::fs::copy(&path, copy.join(folder).join(path.file_name().unwrap())).unwrap();
            }
        }
    }
    let custom = copy.join("forward/custom.wgsl");
    let original = std::fs::read_to_string(&custom).unwrap();
    let shade = "return custom_shade(color, c);";
    assert!(original.contains(shade), "forward/custom.wgsl still ends in custom_shade");
    let mut viewer = Viewer::start(&display, &dir, &["--backend", "gl", "--dev", copy.to_str().unwrap()]);
    viewer.pause();
    let before = viewer.screenshot();
    let covered: Vec<_> = coverage(&before).into_iter().enumerate().filter(|(_, c)| *c).map(|(i, _)| i).collect();
    let redder = covered.iter().filter(|&&i| before.as_raw()[i * 4] > before.as_raw()[i * 4 + 2]).count();
    assert!(redder > covered.len() / 2, "the demo's bricks are red first: {redder} of {}", covered.len());

    std::fs::write(&custom, original.replace(shade, "return vec4<f32>(0.0, 0.0, 1.0, 1.0);")).unwrap();
    viewer.wait_for("relief view: engine shaders rebuilt");
    let blue = viewer.screenshot();
    let all_blue = covered.iter().filter(|&&i| blue.as_raw()[i * 4..i * 4 + 3] == [0, 0, 255]).count();
    assert!(
        all_blue > covered.len() * 9 / 10,
        "the saved shader paints the cubes blue: {all_blue} of {}",
        covered.len()
    );

    std::fs::write(&custom, original.replace(shade, "return oops;")).unwrap();
    let error = viewer.wait_for("relief: error (the last good version keeps running):");
    assert!(error.contains("engine's shaders"), "{error}");
    let kept = viewer.screenshot();
    let same = covered.iter().filter(|&&i| kept.as_raw()[i * 4..i * 4 + 3] == [0, 0, 255]).count();
    assert_eq!(same, all_blue, "the last good shaders keep drawing");
}

/// F2 turns normal maps off: in what the X server shows, the right (normal-mapped) cube changes
/// and the left (diffuse-only) one does not; and the window shows what P writes.
fn normal_maps_key_changes_the_right_cube_only(backend: &str, offset: u32) {
    let test = &format!("view::normal_maps_key_changes_the_right_cube_only ({backend})");
    let Some(_turn) = tools(test) else { return };
    let display = Display::start(display_number(offset));
    let dir = temp_dir(&format!("normals-{backend}"));
    let mut viewer = Viewer::start(&display, &dir, &["--backend", backend]);
    viewer.pause();
    let _ = viewer.settled_window_image();
    let (on, shot) = viewer.window_and_shot();
    assert_eq!(on.dimensions(), (320, 240));
    let window_vs_shot = mean_difference(&on, &shot, 0, 320);
    assert!(window_vs_shot < 1.0, "the window shows the frame P writes: mean difference {window_vs_shot:.3}");
    viewer.key("F2");
    viewer.wait_for("relief view: normal maps off");
    let off = viewer.window_image_showing(|off| mean_difference(&on, off, 170, 320) > 1.0);
    let (left, right) = (mean_difference(&on, &off, 0, 150), mean_difference(&on, &off, 170, 320));
    assert!(left < 0.05, "the left cube has no normal map and must not change: {left:.3}");
    assert!(right > 1.0 && right > left * 10.0, "the right cube's normal map is off: {right:.3} (left {left:.3})");
    viewer.key("F2");
    viewer.wait_for("relief view: normal maps on");
    let back = viewer.window_image_showing(|back| mean_difference(&on, back, 0, 320) < 0.05);
    let again = mean_difference(&on, &back, 0, 320);
    assert!(again < 0.05, "on again is as before: {again:.3}");
}

#[test]
fn normal_maps_key_changes_the_right_cube_only_gl() {
    normal_maps_key_changes_the_right_cube_only("gl", 5);
}

#[test]
fn normal_maps_key_changes_the_right_cube_only_vulkan() {
    normal_maps_key_changes_the_right_cube_only("vulkan", 6);
}

/// The panel is drawn over the scene in the window and in P's screenshot, and Tab hides it; a
/// `--screenshot-size` screenshot is rendered at that size, without the panel.
#[test]
fn the_panel_draws_over_the_scene_and_tab_hides_it() {
    let test = "view::the_panel_draws_over_the_scene_and_tab_hides_it";
    let Some(_turn) = tools(test) else { return };
    let display = Display::start(display_number(7));
    let dir = temp_dir("panel");
    let mut viewer = Viewer::start_sized(&display, &dir, &["--backend", "gl"], (640, 480), true);
    viewer.pause();
    let (with_panel, shot) = viewer.window_and_shot();
    viewer.key("Tab");
    let _ = viewer.window_image_showing(|image| mean_difference(&with_panel, image, 0, 200) > 5.0);
    let (without, shot_without) = viewer.window_and_shot();
    let (panel_w, width) = (200, 640);
    // The panel covers the top left in the window and in P's screenshot alike, and nothing else
    // changes; its frame-time text changes every frame, so the two are not compared inside it.
    for (what, a, b) in [("the window", &with_panel, &without), ("P's screenshot", &shot, &shot_without)] {
        let under_panel = mean_difference(a, b, 0, panel_w);
        let beside = mean_difference(a, b, 560, width);
        assert!(under_panel > 5.0, "hiding the panel changes the top left of {what}: {under_panel:.3}");
        assert!(beside < 0.05, "and not the far right: {beside:.3}");
    }
    let beside = mean_difference(&with_panel, &shot, 400, width);
    assert!(beside < 1.0, "beside the panel, the window shows what P writes: {beside:.3}");
    drop(viewer);

    let mut viewer =
        Viewer::start_sized(&display, &dir, &["--backend", "gl", "--screenshot-size", "800x600"], (320, 240), true);
    viewer.shot_size = (800, 600);
    let big = viewer.screenshot();
    let covered = coverage(&big).iter().filter(|&&c| c).count();
    assert!(covered > 800 * 600 / 10, "the large screenshot shows the scene: {covered} pixels");
    // Without the panel: its corner is the clear colour, as in the window without the panel.
    let corner = big.get_pixel(40, 40).0;
    let clear = big.get_pixel(0, 0).0;
    assert!(corner[..3].iter().zip(&clear).all(|(&a, &b)| a.abs_diff(b) <= 2), "{corner:?} vs {clear:?}");
}

/// `--time-frames` times the window against offscreen frames of the same scene and size, prints
/// both and their ratio, and quits by itself.
#[test]
fn time_frames_compares_the_window_with_offscreen_and_quits() {
    let test = "view::time_frames_compares_the_window_with_offscreen_and_quits";
    let Some(_turn) = tools(test) else { return };
    let display = Display::start(display_number(4));
    let dir = temp_dir("timing");
    let mut child = Command::new(env!("CARGO_BIN_EXE_relief"))
        .args(["view", "--backend", "gl", "--no-vsync", "--time-frames", "3", "--width", "160", "--height", "120"])
        .arg("--screenshot-dir")
        .arg(&dir)
        .env("DISPLAY", &display.name)
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let until = Instant::now() + WAIT;
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        assert!(Instant::now() < until, "the viewer did not quit after timing its frames");
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut stdout = String::new();
    std::io::Read::read_to_string(&mut child.stdout.take().unwrap(), &mut stdout).unwrap();
    assert!(status.success(), "{status:?}: {stdout}");
    let line = stdout.lines().find(|l| l.contains("window / offscreen")).unwrap_or_else(|| panic!("{stdout}"));
    assert!(line.contains("at 160×120 over 3 frames"), "{line}");
    let ratio: f64 = line.rsplit(' ').next().unwrap().parse().unwrap();
    assert!(ratio.is_finite() && ratio > 0.0, "{line}");
}

/// Without --width and --height the window fits a 1280×800 screen: 1920×1080 scaled to 90 % of it
/// (1152×648, the model framed in it whole); sizes given stay as given, even past the screen.
#[test]
fn the_window_fits_a_small_screen_unless_its_size_is_given() {
    let test = "view::the_window_fits_a_small_screen_unless_its_size_is_given";
    let Some(_turn) = tools(test) else { return };
    let display = Display::start_with_screen(display_number(10), "1280x800x24");
    let dir = temp_dir("fits");
    let mut viewer = Viewer::start_with(&display, &dir, &["--backend", "gl"], &[], (1152, 648), false);
    let fitted = viewer.screenshot();
    let geometry = viewer.xdotool(&["getwindowgeometry", &viewer.window]);
    assert!(geometry.contains("Geometry: 1152x648"), "{geometry}");
    // The demo's cubes are inside the picture: its border is the clear colour all round.
    let clear = fitted.get_pixel(0, 0).0;
    let (w, h) = fitted.dimensions();
    let border = (0..w).flat_map(|x| [(x, 0), (x, h - 1)]).chain((0..h).flat_map(|y| [(0, y), (w - 1, y)]));
    let off =
        border.filter(|&(x, y)| fitted.get_pixel(x, y).0[..3].iter().zip(&clear).any(|(&c, &k)| c.abs_diff(k) > 2));
    assert_eq!(off.count(), 0, "the framed scene reaches the window's edge");
    drop(viewer);
    let size = ["--width", "1400", "--height", "300"].map(String::from);
    let mut viewer = Viewer::start_with(&display, &dir, &["--backend", "gl"], &size, (1400, 300), false);
    let _ = viewer.screenshot();
}

/// winit loads libxkbcommon-x11 when it makes the event loop and panics where it is missing; the
/// viewer says which package to install instead. The library is hidden by binding /dev/null over
/// it in a mount namespace of the viewer's own (`unshare`), where it cannot be loaded.
#[test]
fn a_missing_xkbcommon_x11_library_is_an_error_naming_its_package() {
    let test = "view::a_missing_xkbcommon_x11_library_is_an_error_naming_its_package";
    let Some(_turn) = tools(test) else { return };
    let ldconfig = Command::new("ldconfig").arg("-p").output().map(|o| String::from_utf8_lossy(&o.stdout).into_owned());
    let installed = ldconfig
        .unwrap_or_default()
        .lines()
        .find(|l| l.trim_start().starts_with("libxkbcommon-x11.so.0 "))
        .and_then(|l| l.split(" => ").nth(1))
        .map(|p| std::fs::canonicalize(p.trim()).unwrap());
    let relief = env!("CARGO_BIN_EXE_relief");
    let mut command = match &installed {
        Some(library) => {
            if !Command::new("unshare").args(["-rm", "true"]).status().is_ok_and(|s| s.success()) {
                skipped(test, "unshare -rm (a user and mount namespace) is not allowed here");
                return;
            }
            let mut c = Command::new("unshare");
            c.args(["-rm", "sh", "-c", "mount --bind /dev/null \"$0\" && exec \"$@\""]).arg(library).arg(relief);
            c
        }
        // Missing here for real.
        None => Command::new(relief),
    };
    // A display the viewer could open, so only the library stands in the way.
    let display = Display::start(display_number(11));
    let mut child = command
        .args(["view", "--backend", "gl", "--width", "64", "--height", "48"])
        .env("DISPLAY", &display.name)
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let until = Instant::now() + WAIT;
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > until {
            let _ = child.kill();
            panic!("the viewer kept running without libxkbcommon-x11");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the viewer ran without libxkbcommon-x11: {stderr}");
    assert!(!stderr.contains("panicked"), "a panic, not an error: {stderr}");
    assert!(
        stderr.contains("relief: error:")
            && stderr.contains("libxkbcommon-x11.so.0")
            && stderr.contains("package libxkbcommon-x11-0"),
        "{stderr}"
    );
}
