//! The world under threads: writers contending while frames are taken, structure changes seen
//! whole, closures that call back into the world, and a snapshot waiting for a batch.

#![allow(clippy::unwrap_used)]

use std::sync::Arc;
use std::sync::Barrier;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread;
use std::time::Duration;

use glam::Vec3;
use relief_core::Material;
use relief_core::primitives;
use relief_core::property::Value;
use relief_core::world::{EntityKind, World, WorldError, props};

/// Runs `f` on its own thread and fails the test if it has not finished within `limit`: a deadlock
/// fails here instead of hanging CI.
fn within<T: Send + 'static>(limit: Duration, what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    let worker = thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(limit) {
        Ok(v) => {
            worker.join().expect("the worker panicked after sending");
            v
        }
        Err(std::sync::mpsc::RecvTimeoutError::Timeout) => panic!("{what}: not done after {limit:?} (deadlock?)"),
        // The sender is gone without a value: the worker panicked; show its panic.
        Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => match worker.join() {
            Err(panic) => std::panic::resume_unwind(panic),
            Ok(()) => unreachable!("the worker sends before it returns"),
        },
    }
}

/// Eight writers contend on the same four entities — read-modify-write increments, transforms
/// written as a pair, and two entities moved together in a batch — while a frame thread takes
/// snapshots. Each frame must show whole transforms and the batched pair at one value; the
/// increments must all land; the last state must be what the frames end on.
#[test]
fn writers_contend_on_shared_entities_while_frames_are_taken() {
    const THREADS: usize = 8;
    const SHARED: usize = 4;
    const MIN_UPDATES: i64 = 5_000;
    const MIN_FRAMES: u64 = 50;
    let (updates, frames, distinct_pairs) = within(Duration::from_secs(120), "contended writes", || {
        let world = World::new();
        let mesh = world.add_mesh(primitives::cube(1.0));
        let material = world.add_material(Material::default());
        let shared: Vec<_> = (0..SHARED)
            .map(|s| world.spawn_model(world.root(), &format!("shared {s}"), mesh, material).unwrap())
            .collect();
        for &id in &shared {
            world.set(id, "count", Value::Int(0)).unwrap();
        }
        let pair = [
            world.spawn_model(world.root(), "left", mesh, material).unwrap(),
            world.spawn_model(world.root(), "right", mesh, material).unwrap(),
        ];
        let start = Arc::new(Barrier::new(THREADS + 2));
        let frames_taken = Arc::new(AtomicU64::new(0));
        // Set when the frame thread ends, even by a failed assertion, so the writers stop too.
        let reader_gone = Arc::new(AtomicBool::new(false));
        struct SetOnDrop(Arc<AtomicBool>);
        impl Drop for SetOnDrop {
            fn drop(&mut self) {
                self.0.store(true, Ordering::Release);
            }
        }

        let reader = {
            let (world, start, frames_taken, shared) =
                (world.clone(), start.clone(), frames_taken.clone(), shared.clone());
            let gone = SetOnDrop(reader_gone.clone());
            thread::spawn(move || {
                let _gone = gone;
                start.wait();
                let mut pairs = std::collections::BTreeSet::new();
                let mut last_count = [0i64; SHARED];
                loop {
                    let scene = world.snapshot();
                    assert_eq!(scene.objects.len(), SHARED + 2);
                    for object in &scene.objects[..SHARED] {
                        // Position (v, v, v) and scale v + 1 are written in one with_properties.
                        let (scale, _, t) = object.world_from_local.to_scale_rotation_translation();
                        assert!(t.x == t.y && t.y == t.z, "torn position {t}");
                        assert!((scale.x - (t.x + 1.0)).abs() < 1e-3, "half-applied transform: {scale} / {t}");
                    }
                    // The pair is written in one batch: a frame sees both moves or neither.
                    let (l, r) = (scene.objects[SHARED].world_from_local, scene.objects[SHARED + 1].world_from_local);
                    let (lx, rx) = (l.w_axis.x, r.w_axis.x);
                    assert_eq!(lx, -rx, "a frame saw half of a batch: left at {lx}, right at {rx}");
                    pairs.insert(lx.to_bits());
                    for (s, &id) in shared.iter().enumerate() {
                        let count = world.get_as::<i64>(id, "count").unwrap();
                        assert!(
                            count >= last_count[s],
                            "shared {s}: count went back from {} to {count}",
                            last_count[s]
                        );
                        last_count[s] = count;
                    }
                    let n = frames_taken.fetch_add(1, Ordering::AcqRel) + 1;
                    // Two holders left (this thread and the test's): every writer has finished.
                    if n >= MIN_FRAMES && Arc::strong_count(&frames_taken) == 2 {
                        return (n, pairs.len());
                    }
                }
            })
        };

        let writers: Vec<_> = (0..THREADS)
            .map(|t| {
                let (world, shared, start, frames_taken) =
                    (world.clone(), shared.clone(), start.clone(), frames_taken.clone());
                let reader_gone = reader_gone.clone();
                thread::spawn(move || {
                    start.wait();
                    let mut i = 0i64;
                    // Write until the frames have been taken alongside, and at least MIN_UPDATES.
                    while (i < MIN_UPDATES || frames_taken.load(Ordering::Acquire) < MIN_FRAMES)
                        && !reader_gone.load(Ordering::Acquire)
                    {
                        let id = shared[(t + i as usize) % SHARED];
                        let v = ((t as i64 * 7919 + i) % 1000) as f32;
                        world
                            .with_properties(id, |p| {
                                p.set(props::POSITION, Value::Vec3(Vec3::splat(v))).unwrap();
                                p.set(props::SCALE, Value::Vec3(Vec3::splat(v + 1.0))).unwrap();
                                let count = p.get_as::<i64>("count").unwrap();
                                p.set("count", Value::Int(count + 1)).unwrap();
                            })
                            .unwrap();
                        if i % 8 == 0 {
                            world
                                .batch(|w| {
                                    w.set(pair[0], props::POSITION, Value::Vec3(Vec3::new(v, 0.0, 0.0))).unwrap();
                                    // Something between the two halves, so a missing batch shows.
                                    thread::yield_now();
                                    w.set(pair[1], props::POSITION, Value::Vec3(Vec3::new(-v, 0.0, 0.0))).unwrap();
                                })
                                .unwrap();
                        }
                        i += 1;
                    }
                    drop(frames_taken);
                    i
                })
            })
            .collect();
        start.wait();
        let updates: Vec<i64> = writers.into_iter().map(|w| w.join().expect("a writer panicked")).collect();
        let (frames, distinct_pairs) = reader.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic));

        // Every read-modify-write landed: with_properties is atomic against the other writers.
        let total: i64 = shared.iter().map(|&id| world.get_as::<i64>(id, "count").unwrap()).sum();
        assert_eq!(total, updates.iter().sum::<i64>(), "increments were lost");
        // The frame after the writers shows the last written state.
        let scene = world.snapshot();
        for (object, &id) in scene.objects.iter().zip(&shared) {
            assert!(object.world_from_local.abs_diff_eq(world.world_transform(id).unwrap(), 0.0));
        }
        (updates, frames, distinct_pairs)
    });
    eprintln!("writers made {updates:?} updates alongside {frames} frames, which saw {distinct_pairs} batch states");
    assert!(
        distinct_pairs >= 2,
        "the frames saw the batched pair in only {distinct_pairs} state(s): writes and frames did not overlap"
    );
}

/// Spawns, despawns, reparenting and camera changes, each done in a batch, while frames are taken:
/// no frame shows a model before its transform is set, a child anywhere but under a parent it had,
/// or a camera that is not one of the world's.
#[test]
fn structure_changes_during_snapshots_are_seen_whole() {
    const ROUNDS: usize = 400;
    let (frames, models_seen) = within(Duration::from_secs(120), "structure changes", || {
        let world = World::new();
        let mesh = world.add_mesh(primitives::cube(1.0));
        let material = world.add_material(Material::default());
        // Two parents far apart on x; a child sits 1 above whichever holds it.
        let parents = [
            world.spawn(world.root(), EntityKind::Entity, "west").unwrap(),
            world.spawn(world.root(), EntityKind::Entity, "east").unwrap(),
        ];
        world.set(parents[0], props::POSITION, Value::Vec3(Vec3::new(-100.0, 0.0, 0.0))).unwrap();
        world.set(parents[1], props::POSITION, Value::Vec3(Vec3::new(100.0, 0.0, 0.0))).unwrap();
        let done = Arc::new(AtomicBool::new(false));
        let models_seen = Arc::new(AtomicU64::new(0));
        let reader = {
            let (world, done, models_seen) = (world.clone(), done.clone(), models_seen.clone());
            thread::spawn(move || {
                let (mut frames, mut models) = (0u64, 0usize);
                while !done.load(Ordering::Acquire) {
                    let scene = world.snapshot();
                    for object in &scene.objects {
                        let t = object.world_from_local.w_axis.truncate();
                        let under_a_parent = (t.x.abs() - 100.0).abs() < 1e-3;
                        assert!(
                            under_a_parent && (t.y - 1.0).abs() < 1e-3,
                            "a model seen half set up or half moved: {t}"
                        );
                        models += 1;
                        models_seen.fetch_add(1, Ordering::Relaxed);
                    }
                    let c = scene.camera.position;
                    // Cameras sit at (k, 50, 0); before the first one, the default camera.
                    assert!(
                        scene.camera == relief_core::Camera::default() || (c.y == 50.0 && c.z == 0.0),
                        "a frame looked through a camera that is not set up: {c}"
                    );
                    frames += 1;
                }
                (frames, models)
            })
        };
        let mut alive = Vec::new();
        let mut cameras = Vec::new();
        // At least ROUNDS rounds, and on until the frames have checked models mid-change.
        let mut round = 0;
        while (round < ROUNDS || models_seen.load(Ordering::Relaxed) < 1000) && !reader.is_finished() {
            round += 1;
            world
                .batch(|w| {
                    let child = w.spawn_model(parents[round % 2], &format!("child {round}"), mesh, material).unwrap();
                    // Something between spawn and placement, so a missing batch shows: the
                    // default position would put the child at its parent's origin, y = 0.
                    thread::yield_now();
                    w.set(child, props::POSITION, Value::Vec3(Vec3::Y)).unwrap();
                    alive.push(child);
                })
                .unwrap();
            if round % 3 == 0 && alive.len() > 1 {
                let moved = alive[round % alive.len()];
                let to = parents[(round / 3) % 2];
                world.batch(|w| w.reparent(moved, to).unwrap()).unwrap();
            }
            if (round % 5 == 0 && alive.len() > 4) || alive.len() > 40 {
                let gone = alive.remove(0);
                world.despawn(gone).unwrap();
            }
            if round % 7 == 0 {
                world
                    .batch(|w| {
                        let cam = w.spawn(w.root(), EntityKind::Camera, &format!("camera {round}")).unwrap();
                        w.set(cam, props::POSITION, Value::Vec3(Vec3::new(round as f32, 50.0, 0.0))).unwrap();
                        w.set_active_camera(cam).unwrap();
                        cameras.push(cam);
                    })
                    .unwrap();
                if cameras.len() > 3 {
                    world.despawn(cameras.remove(0)).unwrap();
                }
            }
            if round % 50 == 0 {
                // Let the frame thread run on a machine with fewer cores than threads.
                thread::yield_now();
            }
        }
        done.store(true, Ordering::Release);
        let seen = reader.join().expect("the frame thread panicked");
        // The last frame has exactly the models still alive, each at its parent's x and 1 above.
        let scene = world.snapshot();
        assert_eq!(scene.objects.len(), alive.len());
        for &child in &alive {
            let parent = world.parent(child).unwrap().unwrap();
            let px = world.get_as::<Vec3>(parent, props::POSITION).unwrap().x;
            let t = world.world_transform(child).unwrap().w_axis.truncate();
            assert_eq!(t, Vec3::new(px, 1.0, 0.0), "{}", world.name(child).unwrap());
        }
        let last_camera = *cameras.last().unwrap();
        assert_eq!(world.active_camera(), Some(last_camera));
        assert_eq!(scene.camera.position, world.get_as::<Vec3>(last_camera, props::POSITION).unwrap());
        seen
    });
    eprintln!("{frames} frames saw {models_seen} models during {ROUNDS} rounds of structure changes");
    assert!(models_seen >= 1000, "frames checked only {models_seen} models during the changes");
}

/// Closures the World runs under a lock may call back into it: what could deadlock is refused
/// with an error, the rest works, and nothing hangs.
#[test]
fn calls_back_into_the_world_from_its_closures_are_errors_or_work_never_deadlocks() {
    within(Duration::from_secs(30), "re-entrant calls", || {
        let world = World::new();
        let a = world.spawn(world.root(), EntityKind::Entity, "a").unwrap();
        let b = world.spawn(world.root(), EntityKind::Entity, "b").unwrap();
        let material = world.add_material(Material::default());
        let reentrant = |call: &'static str, callback: &'static str| Some(WorldError::Reentrant { call, callback });

        let inner = world
            .with_properties(a, |p| {
                p.set("x", Value::Float(1.0)).unwrap();
                (
                    world.get(a, "x"),
                    world.set(b, "y", Value::Float(2.0)).map(|_| ()),
                    world.with_properties(b, |_| ()),
                    world.try_snapshot().map(|_| ()),
                    world.batch(|_| ()),
                    world.update_material(material, |_| ()),
                    world.name(a),
                    // Calls that take no entity lock work.
                    world.spawn(a, EntityKind::Entity, "made inside"),
                    world.exists(b),
                )
            })
            .unwrap();
        assert_eq!(inner.0.err(), reentrant("World::get", "World::with_properties"));
        assert_eq!(inner.1.err(), reentrant("World::set", "World::with_properties"));
        assert_eq!(inner.2.err(), reentrant("World::with_properties", "World::with_properties"));
        assert_eq!(inner.3.err(), reentrant("World::snapshot", "World::with_properties"));
        assert_eq!(inner.4.err(), reentrant("World::batch", "World::with_properties"));
        assert_eq!(inner.5.err(), reentrant("World::update_material", "World::with_properties"));
        assert_eq!(inner.6.err(), reentrant("World::name", "World::with_properties"));
        let made = inner.7.unwrap();
        assert!(inner.8);
        assert_eq!(world.children(a), Ok(vec![made]));
        assert_eq!(world.get_as::<f32>(a, "x"), Ok(1.0), "the closure's own write stayed");
        let text = WorldError::Reentrant { call: "World::get", callback: "World::with_properties" }.to_string();
        assert!(text.contains("World::get") && text.contains("World::with_properties closure"), "{text}");

        // Inside a material edit: reading, snapshots and property writes work; another edit does not.
        let seen = world
            .update_material(material, |m| {
                m.shininess = 77.0;
                let scene = world.snapshot();
                let inside = world.update_material(material, |_| ());
                world.set(a, "x", Value::Float(3.0)).unwrap();
                (scene.materials.len(), world.material(material).unwrap().shininess, inside, world.batch(|_| ()))
            })
            .unwrap();
        assert_eq!(seen.0, 1);
        assert_ne!(seen.1, 77.0, "readers see the material unchanged until the edit returns");
        assert_eq!(seen.2.err(), reentrant("World::update_material", "World::update_material"));
        assert_eq!(seen.3.err(), reentrant("World::batch", "World::update_material"));
        assert_eq!(world.material(material).unwrap().shininess, 77.0);
        assert_eq!(world.get_as::<f32>(a, "x"), Ok(3.0));

        // A batch may do anything, including snapshots (which see its writes so far) and batches.
        let (nested, x_in_frame) = world
            .batch(|w| {
                w.set(a, props::POSITION, Value::Vec3(Vec3::X)).unwrap();
                let nested = w.batch(|w| w.with_properties(a, |p| p.set("z", Value::Int(1)).is_ok()));
                let frame = w.snapshot();
                (nested, frame.objects.len())
            })
            .unwrap();
        assert_eq!(nested, Ok(Ok(true)));
        assert_eq!(x_in_frame, 0, "no models in this world");
        assert_eq!(world.get_as::<Vec3>(a, props::POSITION), Ok(Vec3::X));

        // The panicking form says what happened instead of hanging.
        let panic = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let _ = world.with_properties(a, |_| world.snapshot());
        }))
        .unwrap_err();
        let message = panic.downcast_ref::<String>().cloned().unwrap_or_default();
        assert!(message.contains("World::snapshot"), "{message}");
        // And the world still works after it: the lock was released by the unwind.
        assert_eq!(world.get_as::<f32>(a, "x"), Ok(3.0));
        assert!(world.try_snapshot().is_ok());
    });
}

/// This thread's id as Linux numbers it, from `/proc/thread-self` (a link to `PID/task/TID`).
fn thread_id() -> Option<String> {
    let link = std::fs::read_link("/proc/thread-self").ok()?;
    Some(link.file_name()?.to_string_lossy().into_owned())
}

/// Whether thread `tid` of this process is asleep in the kernel (state `S`, as a thread blocked on
/// a lock is); `None` once it has ended.
fn asleep(tid: &str) -> Option<bool> {
    let stat = std::fs::read_to_string(format!("/proc/self/task/{tid}/stat")).ok()?;
    // The state follows the thread's name, which is in parentheses and may hold anything.
    Some(stat.rsplit_once(')')?.1.trim_start().starts_with('S'))
}

/// A snapshot waits for a batch on another thread, so a batch that moves many entities is never
/// seen half done. Shown by a handshake, not a delay: the batch, half done, stays open until the
/// thread taking the snapshot has said it is calling `snapshot` and is then seen asleep in the
/// kernel, checks in a row, without its `snapshot` having returned; only then does the batch finish.
/// A snapshot that did not wait would return with half the writes while the batch is held open,
/// which fails the test, so it cannot pass without the wait having happened.
#[test]
fn a_snapshot_waits_for_a_batch_in_progress() {
    if thread_id().is_none() {
        relief_core::test_support::skipped(
            "a_snapshot_waits_for_a_batch_in_progress",
            "no /proc/thread-self to see a thread waiting (Linux only)",
        );
        return;
    }
    within(Duration::from_secs(30), "snapshot against a batch", || {
        let world = World::new();
        let mesh = world.add_mesh(primitives::cube(1.0));
        let material = world.add_material(Material::default());
        let models: Vec<_> =
            (0..10).map(|i| world.spawn_model(world.root(), &format!("m{i}"), mesh, material).unwrap()).collect();
        let (half_done_tx, half_done_rx) = std::sync::mpsc::channel();
        let (calling_tx, calling_rx) = std::sync::mpsc::channel();
        let returned = Arc::new(AtomicBool::new(false));
        let snapshotter = {
            let (world, returned) = (world.clone(), returned.clone());
            thread::spawn(move || {
                half_done_rx.recv().unwrap();
                calling_tx.send(thread_id().unwrap()).unwrap();
                // Nothing between the message and this call blocks, so from here on this thread is
                // asleep only where `snapshot` waits.
                let scene = world.snapshot();
                returned.store(true, Ordering::SeqCst);
                scene
            })
        };
        world
            .batch(|w| {
                for (i, &m) in models.iter().enumerate() {
                    w.set(m, props::POSITION, Value::Vec3(Vec3::X)).unwrap();
                    if i == 4 {
                        half_done_tx.send(()).unwrap();
                        let tid = calling_rx.recv().unwrap();
                        let mut asleep_in_a_row = 0;
                        while asleep_in_a_row < 20 {
                            assert!(
                                !returned.load(Ordering::SeqCst),
                                "a snapshot returned while a batch was half done"
                            );
                            match asleep(&tid) {
                                Some(true) => asleep_in_a_row += 1,
                                Some(false) => asleep_in_a_row = 0,
                                None => panic!("the snapshot's thread ended while a batch was half done"),
                            }
                            thread::sleep(Duration::from_millis(1));
                        }
                        assert!(!returned.load(Ordering::SeqCst), "a snapshot returned while a batch was half done");
                    }
                }
            })
            .unwrap();
        let scene = snapshotter.join().unwrap();
        let moved = scene.objects.iter().filter(|o| o.world_from_local.w_axis.x == 1.0).count();
        assert_eq!(moved, 10, "the snapshot saw {moved} of 10 writes of a batch");
        // Outside a batch, the same writes are visible one by one (consistency per entity only).
        world.set(models[0], props::POSITION, Value::Vec3(Vec3::ZERO)).unwrap();
        let partly = world.snapshot().objects.iter().filter(|o| o.world_from_local.w_axis.x == 1.0).count();
        assert_eq!(partly, 9);
    });
}
