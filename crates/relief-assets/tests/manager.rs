//! Behaviour of the asset manager: sharing, parallel loading, idle unloading with a fake clock,
//! hot reload of a rewritten file (and of a model's images and material libraries), placeholders by
//! texture use, failures and concurrent use.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant, SystemTime};

use relief_assets::manager::{AssetManager, AssetState, Clock, LoadProgress, LoadStatus, TextureLoader, TextureUse};
use relief_core::heightmap::decode_normal_rgba8;
use relief_core::texture::{ColorSpace, Texture};

const WAIT: Duration = Duration::from_secs(20);

/// A clock that only moves when told to, so idle unloading is tested without sleeping.
#[derive(Debug, Default)]
struct FakeClock {
    nanos: AtomicU64,
}

impl FakeClock {
    fn new() -> Self {
        Self::default()
    }

    /// Moves the clock forward by `by`; every thread sees the new time at once.
    fn advance(&self, by: Duration) {
        self.nanos.fetch_add(u64::try_from(by.as_nanos()).unwrap_or(u64::MAX), Ordering::SeqCst);
    }
}

impl Clock for FakeClock {
    fn now(&self) -> Duration {
        Duration::from_nanos(self.nanos.load(Ordering::SeqCst))
    }
}

fn texture(width: u32, rgba: [u8; 4], color_space: ColorSpace) -> Texture {
    let texels = (0..width).flat_map(|_| rgba).collect();
    Texture::new(width, 1, texels, color_space).expect("valid texture")
}

/// A fake loader that never touches the disk: counts its calls and sleeps `delay` in each.
fn counting_loader(delay: Duration) -> (TextureLoader, Arc<AtomicUsize>) {
    let calls = Arc::new(AtomicUsize::new(0));
    let counter = Arc::clone(&calls);
    let loader: TextureLoader = Arc::new(move |_path: &Path, color_space| {
        counter.fetch_add(1, Ordering::SeqCst);
        std::thread::sleep(delay);
        Ok(texture(1, [255, 255, 255, 255], color_space))
    });
    (loader, calls)
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("relief-manager-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

#[test]
fn same_path_gives_same_asset() {
    let (loader, calls) = counting_loader(Duration::ZERO);
    let manager = AssetManager::builder().texture_loader(loader).build().expect("manager");
    let dir = temp_dir("same");
    // Canonicalising resolves `..` only through paths that exist; the fake loader ignores the bytes.
    std::fs::create_dir_all(dir.join("sub")).expect("create sub");
    std::fs::write(dir.join("brick.png"), b"").expect("write file");
    let a = manager.load_texture(dir.join("brick.png"), ColorSpace::Srgb);
    // A different spelling of the same path is the same asset.
    let b = manager.load_texture(dir.join("sub/../brick.png"), ColorSpace::Srgb);
    let linear = manager.load_texture(dir.join("brick.png"), ColorSpace::Linear);
    assert!(a.ptr_eq(&b));
    assert!(!a.ptr_eq(&linear), "the other colour space is a separate asset");
    let (ra, rb) = (a.wait(WAIT), b.wait(WAIT));
    let (ra, rb) = (ra.ready().expect("a ready"), rb.ready().expect("b ready"));
    assert!(Arc::ptr_eq(ra, rb));
    linear.wait(WAIT);
    assert_eq!(calls.load(Ordering::SeqCst), 2, "one load per (path, colour space)");
    assert_eq!(manager.entry_count(), 2);
}

#[test]
fn loads_run_in_parallel_with_placeholder_meanwhile() {
    const N: usize = 4;
    // Each load waits (up to 10 s) until all N are inside the loader at once: only true concurrency
    // lets every one of them see the rendezvous.
    let arrived = Arc::new((Mutex::new(0usize), Condvar::new()));
    let met = Arc::new(AtomicUsize::new(0));
    let (arrived2, met2) = (Arc::clone(&arrived), Arc::clone(&met));
    let loader: TextureLoader = Arc::new(move |_path: &Path, color_space| {
        let (count, cvar) = &*arrived2;
        let mut count = count.lock().expect("lock");
        *count += 1;
        cvar.notify_all();
        let (count, timeout) = cvar.wait_timeout_while(count, Duration::from_secs(10), |c| *c < N).expect("lock");
        if !timeout.timed_out() && *count >= N {
            met2.fetch_add(1, Ordering::SeqCst);
        }
        drop(count);
        std::thread::sleep(Duration::from_millis(300));
        Ok(texture(2, [0, 255, 0, 255], color_space))
    });
    let manager = AssetManager::builder().threads(N).texture_loader(loader).build().expect("manager");
    let started = Instant::now();
    let handles: Vec<_> = (0..N).map(|i| manager.load_texture(format!("slow-{i}.png"), ColorSpace::Srgb)).collect();
    assert!(started.elapsed() < Duration::from_millis(250), "load_texture must return at once");
    for handle in &handles {
        match handle.get() {
            AssetState::Loading(placeholder) => assert_eq!((placeholder.width, placeholder.height), (1, 1)),
            other => panic!("expected Loading, got {other:?}"),
        }
    }
    let progress = manager.progress();
    assert_eq!((progress.loaded, progress.total), (0, N as u64));
    for handle in &handles {
        assert!(handle.wait(WAIT).ready().is_some());
    }
    let elapsed = started.elapsed();
    assert_eq!(met.load(Ordering::SeqCst), N, "all loads were inside the loader at the same time");
    // Serially this would take N × 300 ms = 1.2 s.
    assert!(elapsed < Duration::from_millis(1100), "took {elapsed:?}");
    let progress = manager.progress();
    assert_eq!((progress.loaded, progress.total), (N as u64, N as u64));
    assert!(!progress.is_loading(), "nothing is loading");
}

#[test]
fn idle_assets_unload_and_reload_on_next_get() {
    let clock = Arc::new(FakeClock::new());
    let (loader, calls) = counting_loader(Duration::from_millis(200));
    let manager = AssetManager::builder()
        .clock(clock.clone())
        .idle_timeout(Duration::from_secs(10))
        .texture_loader(loader)
        .build()
        .expect("manager");
    let handle = manager.load_texture("idle.png", ColorSpace::Srgb);
    assert_eq!(handle.wait(WAIT).ready().map(|t| t.width), Some(1)); // marks it used at t = 0
    assert_eq!(handle.generation(), 1);

    clock.advance(Duration::from_secs(9));
    assert_eq!(manager.collect_idle(), 0, "not idle before the timeout");
    assert_eq!(handle.status(), LoadStatus::Ready);

    // Someone still holding the asset keeps it loaded: unloading would free nothing.
    let held = handle.get(); // used at t = 9 s
    clock.advance(Duration::from_secs(11));
    assert_eq!(manager.collect_idle(), 0);
    drop(held);

    assert_eq!(manager.collect_idle(), 1, "unused for 11 s with a 10 s timeout");
    assert_eq!(handle.status(), LoadStatus::Unloaded);
    assert_eq!(calls.load(Ordering::SeqCst), 1);

    // The next get queues a reload and returns the placeholder meanwhile.
    match handle.get() {
        AssetState::Loading(placeholder) => assert_eq!(placeholder.rgba8, [128, 128, 128, 255]),
        other => panic!("expected the placeholder, got {other:?}"),
    }
    assert!(handle.wait(WAIT).ready().is_some());
    assert_eq!(calls.load(Ordering::SeqCst), 2);
    assert_eq!(handle.generation(), 2);
    assert_eq!(manager.collect_idle(), 0, "just reloaded and used");

    // With no handle left, an idle entry is forgotten by the cache altogether.
    drop(handle);
    clock.advance(Duration::from_secs(11));
    assert_eq!(manager.collect_idle(), 1);
    // The loader thread may still be dropping its reference to the finished job's slot, which then
    // goes at the next collection.
    let deadline = Instant::now() + Duration::from_secs(5);
    while manager.entry_count() != 0 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(5));
        manager.collect_idle();
    }
    assert_eq!(manager.entry_count(), 0);
}

fn write_png(path: &Path, width: u32, rgba: [u8; 4], modified: SystemTime) {
    let image = image::RgbaImage::from_pixel(width, 1, image::Rgba(rgba));
    image.save(path).expect("write png");
    // Set the time explicitly: two writes within a second can share a modification time.
    let file = std::fs::File::options().write(true).open(path).expect("open png");
    file.set_modified(modified).expect("set mtime");
}

#[test]
fn changed_file_is_hot_reloaded_in_place() {
    let dir = temp_dir("hot");
    let path = dir.join("hot.png");
    let t0 = SystemTime::now() - Duration::from_secs(100);
    write_png(&path, 1, [255, 0, 0, 255], t0);
    let manager = AssetManager::new().expect("manager");
    let handle = manager.load_texture(&path, ColorSpace::Srgb);
    let first = handle.wait(WAIT).ready().cloned().expect("first version loads");
    assert_eq!((first.width, first.texel(0, 0)), (1, [255, 0, 0, 255]));
    assert_eq!(manager.poll_changes(), 0, "unchanged file");

    write_png(&path, 2, [0, 255, 0, 255], t0 + Duration::from_secs(10));
    assert_eq!(manager.poll_changes(), 1);
    let second = handle.wait(WAIT).ready().cloned().expect("second version loads");
    assert_eq!((second.width, second.texel(1, 0)), (2, [0, 255, 0, 255]));
    assert!(!Arc::ptr_eq(&first, &second));
    assert_eq!(handle.generation(), 2);
    assert!(manager.load_texture(&path, ColorSpace::Srgb).ptr_eq(&handle), "replaced in place");
    assert_eq!(manager.poll_changes(), 0, "seen once");

    // A broken rewrite keeps the last good version.
    std::fs::write(&path, b"not a png").expect("write garbage");
    assert_eq!(manager.poll_changes(), 1);
    let after = handle.wait(WAIT).ready().cloned().expect("still ready");
    assert!(Arc::ptr_eq(&after, &second));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn real_model_loads() {
    let dir = temp_dir("model");
    let path = dir.join("tri.obj");
    std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n").expect("write obj");
    let manager = AssetManager::new().expect("manager");
    let handle = manager.load_model(&path);
    let state = handle.wait(WAIT);
    let model = state.ready().expect("obj loads");
    assert_eq!(model.meshes.len(), 1);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn missing_file_fails_cleanly_naming_it() {
    let manager = AssetManager::new().expect("manager");
    let dir = temp_dir("missing");
    let texture = manager.load_texture(dir.join("no-such-texture.png"), ColorSpace::Srgb);
    let model = manager.load_model(dir.join("no-such-model.gltf"));
    let texture_error = texture.wait(WAIT).error().map(str::to_owned).expect("texture fails");
    let model_error = model.wait(WAIT).error().map(str::to_owned).expect("model fails");
    assert!(texture_error.contains("no-such-texture.png"), "{texture_error}");
    assert!(model_error.contains("no-such-model.gltf"), "{model_error}");
    assert_eq!(texture.status(), LoadStatus::Failed);
}

#[test]
fn panicking_loader_is_a_failure() {
    let loader: TextureLoader = Arc::new(|_path: &Path, _| panic!("decoder bug"));
    let manager = AssetManager::builder().threads(1).texture_loader(loader).build().expect("manager");
    let a = manager.load_texture("a.png", ColorSpace::Srgb);
    assert!(a.wait(WAIT).error().is_some_and(|e| e.contains("a.png")));
    // The loader thread survived and still serves the queue.
    let b = manager.load_texture("b.png", ColorSpace::Srgb);
    assert!(b.wait(WAIT).error().is_some());
}

#[test]
fn concurrent_load_and_get_share_assets() {
    let (loader, calls) = counting_loader(Duration::from_millis(5));
    let manager = AssetManager::builder().texture_loader(loader).build().expect("manager");
    let names = ["x.png", "y.png", "z.png"];
    let threads: Vec<_> = (0..8)
        .map(|_| {
            let manager = manager.clone();
            std::thread::spawn(move || {
                let mut handles = Vec::new();
                for round in 0..50 {
                    let handle = manager.load_texture(names[round % names.len()], ColorSpace::Srgb);
                    let _ = handle.get();
                    manager.poll_changes();
                    manager.collect_idle();
                    handles.push(handle);
                }
                handles
            })
        })
        .collect();
    let all: Vec<_> = threads.into_iter().flat_map(|t| t.join().expect("thread")).collect();
    for handle in &all {
        let same = manager.load_texture(handle.path(), ColorSpace::Srgb);
        assert!(same.ptr_eq(handle));
        assert!(handle.wait(WAIT).ready().is_some());
    }
    assert_eq!(calls.load(Ordering::SeqCst), names.len(), "each path loaded once");
}

/// What a loading bar reads: the current burst's counts and time on the manager's clock, which
/// stands still once the burst is over; the next burst counts from zero.
#[test]
fn progress_counts_and_times_the_current_burst() {
    let clock = Arc::new(FakeClock::new());
    let (loader, _calls) = counting_loader(Duration::from_millis(400));
    let manager = AssetManager::builder().clock(clock.clone()).texture_loader(loader).build().expect("manager");
    clock.advance(Duration::from_secs(5));
    assert_eq!(manager.progress(), LoadProgress::default(), "nothing loaded yet");
    let handle = manager.load_texture("slow.png", ColorSpace::Srgb);
    clock.advance(Duration::from_secs(2));
    let loading = manager.progress();
    assert_eq!((loading.loaded, loading.total, loading.elapsed), (0, 1, Duration::from_secs(2)));
    assert!(loading.is_loading() && loading.fraction() == 0.0, "{loading:?}");
    assert!(handle.wait(WAIT).ready().is_some());
    clock.advance(Duration::from_secs(10));
    let done = manager.progress();
    assert_eq!((done.loaded, done.total, done.elapsed), (1, 1, Duration::from_secs(2)), "the burst took 2 s");
    assert!(!done.is_loading() && done.fraction() == 1.0, "{done:?}");
    let _second = manager.load_texture("second.png", ColorSpace::Srgb);
    let next = manager.progress();
    assert_eq!((next.loaded, next.total, next.elapsed), (0, 1, Duration::ZERO));
}

/// Copies the textured-triangle glTF fixture (its image is `texture.png` beside it) into `dir`.
fn textured_triangle(dir: &Path) -> PathBuf {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/textured-triangle.gltf");
    let path = dir.join("triangle.gltf");
    std::fs::copy(fixture, &path).expect("copy fixture");
    path
}

fn base_color(model: &relief_assets::Imported) -> &Texture {
    let index = model.materials[0].diffuse_texture.expect("a base colour texture");
    &model.textures[index]
}

#[test]
fn rewriting_a_gltf_image_reloads_the_model() {
    let dir = temp_dir("gltf-image");
    let path = textured_triangle(&dir);
    let t0 = SystemTime::now() - Duration::from_secs(100);
    write_png(&dir.join("texture.png"), 1, [255, 0, 0, 255], t0);
    let manager = AssetManager::new().expect("manager");
    let handle = manager.load_model(&path);
    let first = handle.wait(WAIT).ready().cloned().expect("model loads");
    assert_eq!(base_color(&first).texel(0, 0), [255, 0, 0, 255]);
    assert_eq!(handle.generation(), 1);
    assert_eq!(manager.poll_changes(), 0, "nothing changed");

    // Only the image changes; the .gltf keeps its stamp.
    write_png(&dir.join("texture.png"), 2, [0, 0, 255, 255], t0 + Duration::from_secs(10));
    assert_eq!(manager.poll_changes(), 1);
    let second = handle.wait(WAIT).ready().cloned().expect("reloaded");
    assert_eq!(handle.generation(), 2);
    assert!(!Arc::ptr_eq(&first, &second));
    let texture = base_color(&second);
    assert_eq!((texture.width, texture.texel(1, 0)), (2, [0, 0, 255, 255]));
    assert!(manager.load_model(&path).ptr_eq(&handle), "replaced in place");
    assert_eq!(manager.poll_changes(), 0, "the reload stamped the image afresh");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn editing_an_obj_material_library_reloads_the_model() {
    let dir = temp_dir("obj-mtl");
    let obj = dir.join("tri.obj");
    std::fs::write(&obj, "mtllib tri.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl paint\nf 1 2 3\n").expect("write obj");
    let mtl = dir.join("tri.mtl");
    let write_mtl = |kd: &str, modified: SystemTime| {
        std::fs::write(&mtl, format!("newmtl paint\nKd {kd}\n")).expect("write mtl");
        std::fs::File::options().write(true).open(&mtl).expect("open mtl").set_modified(modified).expect("set mtime");
    };
    let t0 = SystemTime::now() - Duration::from_secs(100);
    write_mtl("1 0 0", t0);
    let manager = AssetManager::new().expect("manager");
    let handle = manager.load_model(&obj);
    let first = handle.wait(WAIT).ready().cloned().expect("obj loads");
    assert_eq!(first.materials[0].diffuse, glam::Vec3::X);
    assert_eq!(manager.poll_changes(), 0);

    // Same length, so only the modification time tells the edit apart.
    write_mtl("0 1 0", t0 + Duration::from_secs(10));
    assert_eq!(manager.poll_changes(), 1);
    let second = handle.wait(WAIT).ready().cloned().expect("reloaded");
    assert_eq!(second.materials[0].diffuse, glam::Vec3::Y);
    assert_eq!(handle.generation(), 2);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_missing_texture_that_appears_later_is_picked_up() {
    let dir = temp_dir("late-texture");
    let path = textured_triangle(&dir);
    let manager = AssetManager::new().expect("manager");
    let handle = manager.load_model(&path);
    let first = handle.wait(WAIT).ready().cloned().expect("loads with a stand-in texture");
    assert!(first.warnings.iter().any(|w| w.contains("texture.png")), "{:?}", first.warnings);
    assert_eq!(manager.poll_changes(), 0, "still missing");

    write_png(&dir.join("texture.png"), 1, [0, 255, 0, 255], SystemTime::now());
    assert_eq!(manager.poll_changes(), 1, "a dependency that appears is a change");
    let second = handle.wait(WAIT).ready().cloned().expect("reloaded");
    assert!(second.warnings.is_empty(), "{:?}", second.warnings);
    assert_eq!(base_color(&second).texel(0, 0), [0, 255, 0, 255]);
    assert_eq!(handle.generation(), 2);

    // And one that disappears again: the reload fails over to the checker with a warning, which
    // is still a successful import, so it replaces the textured version.
    std::fs::remove_file(dir.join("texture.png")).expect("remove texture");
    assert_eq!(manager.poll_changes(), 1, "a dependency that disappears is a change");
    let third = handle.wait(WAIT).ready().cloned().expect("reloaded");
    assert!(third.warnings.iter().any(|w| w.contains("texture.png")), "{:?}", third.warnings);
    assert_eq!(handle.generation(), 3);
    std::fs::remove_dir_all(&dir).ok();
}

/// A loader that holds every load until `release` is set, so placeholders can be looked at.
fn gated_loader() -> (TextureLoader, Arc<(Mutex<bool>, Condvar)>) {
    let gate = Arc::new((Mutex::new(false), Condvar::new()));
    let inner = Arc::clone(&gate);
    let loader: TextureLoader = Arc::new(move |_path: &Path, color_space| {
        let (open, cvar) = &*inner;
        let open = open.lock().expect("lock");
        let _open = cvar.wait_timeout_while(open, Duration::from_secs(10), |open| !*open).expect("lock");
        Ok(texture(1, [9, 9, 9, 255], color_space))
    });
    (loader, gate)
}

#[test]
fn placeholders_read_as_neutral_for_their_use() {
    let (loader, gate) = gated_loader();
    let manager = AssetManager::builder().threads(4).texture_loader(loader).build().expect("manager");
    let color = manager.load_texture_for("albedo.png", TextureUse::Color);
    let normal = manager.load_normal_map("normal.png");
    let data = manager.load_texture_for("orm.png", TextureUse::Data);
    let placeholder = |handle: &relief_assets::Handle<Texture>| match handle.get() {
        AssetState::Loading(texture) => {
            assert!(Arc::ptr_eq(&texture, &handle.placeholder()));
            assert_eq!((texture.width, texture.height), (1, 1));
            texture
        }
        other => panic!("expected the placeholder, got {other:?}"),
    };

    let c = placeholder(&color);
    assert_eq!((c.texel(0, 0), c.color_space), ([128, 128, 128, 255], ColorSpace::Srgb), "documented mid-grey");
    let n = placeholder(&normal);
    assert_eq!(n.color_space, ColorSpace::Linear);
    let decoded = decode_normal_rgba8(n.texel(0, 0));
    assert!((decoded - glam::Vec3::Z).abs().max_element() <= 1.0 / 127.0, "flat normal, got {decoded}");
    let d = placeholder(&data);
    assert_eq!((d.texel(0, 0), d.color_space), ([255, 255, 255, 255], ColorSpace::Linear), "white leaves factors");

    // The colour-space API keeps its meaning: sRGB is colour, linear is data.
    assert!(manager.load_texture("albedo.png", ColorSpace::Srgb).ptr_eq(&color));
    assert!(manager.load_texture("orm.png", ColorSpace::Linear).ptr_eq(&data));
    // A normal map and a data texture of one file are separate assets (their placeholders differ).
    assert!(!manager.load_texture("normal.png", ColorSpace::Linear).ptr_eq(&normal));
    for texture_use in TextureUse::ALL {
        let expected = match texture_use {
            TextureUse::Color => ColorSpace::Srgb,
            TextureUse::NormalMap | TextureUse::Data => ColorSpace::Linear,
        };
        assert_eq!(texture_use.color_space(), expected);
    }

    *gate.0.lock().expect("lock") = true;
    gate.1.notify_all();
    let ready = normal.wait(WAIT).ready().cloned().expect("loads once released");
    assert_eq!((ready.texel(0, 0), ready.color_space), ([9, 9, 9, 255], ColorSpace::Linear), "decoded as linear");
}

#[test]
fn a_failed_texture_still_has_its_use_placeholder() {
    let manager = AssetManager::new().expect("manager");
    let dir = temp_dir("failed-placeholder");
    let normal = manager.load_normal_map(dir.join("no-such-normal.png"));
    assert!(normal.wait(WAIT).error().is_some());
    assert_eq!(normal.placeholder().texel(0, 0), TextureUse::NormalMap.placeholder_texel());
}

#[test]
fn a_model_that_failed_for_a_missing_buffer_loads_when_the_buffer_appears() {
    let dir = temp_dir("late-buffer");
    let fixture = std::fs::read_to_string(textured_triangle(&dir)).expect("fixture");
    // The fixture's one buffer as an external file, which does not exist yet.
    let (before, rest) = fixture.split_once("data:application/octet-stream;base64,").expect("a data URI buffer");
    let (payload, after) = rest.split_once('"').expect("the URI's end");
    let path = dir.join("late.gltf");
    std::fs::write(&path, format!("{before}late.bin\"{after}")).expect("write model");
    let bin: Vec<u8> = {
        let alphabet = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let sextets: Vec<u32> = payload
            .bytes()
            .filter(|&c| c != b'=')
            .map(|c| alphabet.iter().position(|&a| a == c).expect("base64") as u32)
            .collect();
        sextets
            .chunks(4)
            .flat_map(|c| {
                let n = c.iter().fold(0u32, |acc, &s| acc << 6 | s) << (6 * (4 - c.len()));
                n.to_be_bytes()[1..c.len()].to_vec()
            })
            .collect()
    };
    write_png(&dir.join("texture.png"), 1, [0, 0, 255, 255], SystemTime::now());
    let manager = AssetManager::new().expect("manager");
    let handle = manager.load_model(&path);
    let failure = handle.wait(WAIT);
    assert!(failure.error().is_some_and(|e| e.contains("late.bin")), "fails naming the buffer");
    assert_eq!(manager.poll_changes(), 0, "nothing changed yet");

    std::fs::write(dir.join("late.bin"), &bin).expect("write buffer");
    assert_eq!(manager.poll_changes(), 1, "the buffer the file names appeared");
    let model = handle.wait(WAIT).ready().cloned().expect("loads now");
    assert_eq!(model.meshes[0].mesh.positions.len(), 3);
    assert!(model.dependencies.contains(&dir.join("late.bin")));
    std::fs::remove_dir_all(&dir).ok();
}
