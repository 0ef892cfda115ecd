//! Behaviour of the asset manager: sharing, parallel loading, idle unloading with a fake clock,
//! hot reload of a rewritten file, failures and concurrent use.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant, SystemTime};

use relief_assets::manager::{AssetManager, AssetState, FakeClock, LoadStatus, TextureLoader};
use relief_core::texture::{ColorSpace, Texture};

const WAIT: Duration = Duration::from_secs(20);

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
    assert_eq!(manager.progress(), (0, N as u64));
    for handle in &handles {
        assert!(handle.wait(WAIT).ready().is_some());
    }
    let elapsed = started.elapsed();
    assert_eq!(met.load(Ordering::SeqCst), N, "all loads were inside the loader at the same time");
    // Serially this would take N × 300 ms = 1.2 s.
    assert!(elapsed < Duration::from_millis(1100), "took {elapsed:?}");
    assert_eq!(manager.progress(), (N as u64, N as u64));
    assert!(manager.progress_bar().is_none(), "no bar when nothing is loading");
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

#[test]
fn progress_bar_exists_only_while_loading_and_clears_itself() {
    let (loader, _calls) = counting_loader(Duration::from_millis(400));
    let manager = AssetManager::builder().texture_loader(loader).build().expect("manager");
    let handle = manager.load_texture("slow.png", ColorSpace::Srgb);
    let bar = manager.progress_bar().expect("a bar while loading");
    assert_eq!(bar.length(), Some(1));
    assert!(handle.wait(WAIT).ready().is_some());
    let deadline = Instant::now() + Duration::from_secs(5);
    while !bar.is_finished() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(bar.is_finished(), "the updater clears the bar when the queue runs dry");
    assert!(manager.progress_bar().is_none());
}
