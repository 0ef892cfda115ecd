//! `relief bench --suite models`: load time to first frame of real assets, split into its phases,
//! and tangent generation alone: `bevy_mikktspace` against Relief's own MikkTSpace on one thread,
//! the engine's path (parallel across primitives, and within primitives large enough to split)
//! and, built with `--features meshopt`, meshoptimizer's `generateTangents`, on the corpus models
//! and a synthetic 2M-triangle sphere.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::Context;
use relief_core::Mesh;
use relief_core::parallel::{available_threads, run_jobs};
use relief_core::tangents::{TangentMethod, generate_tangents_with_threads, parallel_split_at};
use relief_render::{FrameOptions, Pipeline, RenderTarget, Renderer};

use super::args::BenchArgs;
use super::stats::{median, ms};
use crate::gpu::open_target;

/// The assets the issue names, relative to the corpus folder.
const MODELS: [(&str, &str); 3] = [
    ("FlightHelmet", "gltf/FlightHelmet/glTF-512px/FlightHelmet.gltf"),
    ("DamagedHelmet", "gltf/DamagedHelmet/glTF/DamagedHelmet.gltf"),
    ("dragon 100k", "meshes/dragon_100k_vcg.ply"),
];

#[derive(Default)]
struct LoadRun {
    total: f64,
    import: f64,
    parse: f64,
    decode: f64,
    mips: f64,
    geometry: f64,
    tangents: f64,
    upload: f64,
    frame: f64,
}

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    let assets = &args.assets;
    if !assets.join("MANIFEST.md").is_file() {
        anyhow::bail!("--assets {}: not the asset corpus (there is no MANIFEST.md in it)", assets.display());
    }
    let (ctx, target) = open_target(&args.gpu, Pipeline::Forward)?;
    let mut renderer = Renderer::new(&ctx, target.format(), target.sample_count());
    let threads = available_threads();
    println!(
        "relief bench --suite models: {} runs per model after one cold run, {threads} threads, first frame {}×{} MSAA {}, {}",
        args.runs,
        args.gpu.width,
        args.gpu.height,
        args.gpu.samples(Pipeline::Forward),
        ctx.describe()
    );
    println!("\nLoad to first frame (ms, medians; the phases are wall time inside the import):");
    println!(
        "| model | triangles | cold first run | total | import | of which read+parse | image decode | mipmaps | geometry+tangents | tangent thread time | upload | first frame |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut tangent_inputs = Vec::new();
    let mut memory_rows = Vec::new();
    for (name, relative) in MODELS {
        let path = assets.join(relative);
        if path.extension().is_some_and(|e| e == "ply") && !cfg!(feature = "assimp") {
            println!(
                "| {name} | — | skipped: PLY is read through Assimp; build with `--features assimp` | | | | | | | | | |"
            );
            continue;
        }
        let mut runs = Vec::new();
        let mut last = None;
        for _ in 0..=args.runs {
            let (run, imported) = load_to_first_frame(&path, &ctx, &mut renderer, &target)?;
            runs.push(run);
            last = Some(imported);
        }
        let Some(imported) = last else { continue };
        let triangles: usize = imported.meshes.iter().map(|m| m.mesh.indices.len() / 3).sum();
        let cold = runs.remove(0).total;
        let med = |f: fn(&LoadRun) -> f64| median(runs.iter().map(f).collect());
        let phases_known = path.extension().is_some_and(|e| e == "gltf" || e == "glb");
        let phase = |f: fn(&LoadRun) -> f64| if phases_known { format!("{:.1}", med(f)) } else { "—".into() };
        println!(
            "| {name} | {triangles} | {cold:.1} | {:.1} | {:.1} | {} | {} | {:.1} | {} | {} | {:.1} | {:.1} |",
            med(|r| r.total),
            med(|r| r.import),
            phase(|r| r.parse),
            phase(|r| r.decode),
            med(|r| r.mips),
            phase(|r| r.geometry),
            phase(|r| r.tangents),
            med(|r| r.upload),
            med(|r| r.frame),
        );
        memory_rows.push((name, path.clone(), super::memory::decoded_bytes(&imported)));
        tangent_inputs.push((name, tangent_input(&imported)));
    }

    print_peak_memory(args, &memory_rows)?;

    tangent_inputs.push((SPHERE, (vec![relief_core::primitives::uv_sphere(1.0, 1000, 1001)], false)));

    println!(
        "\nTangent generation alone (ms, medians of {} runs; speed-ups are medians of the per-run ratios):",
        args.runs.max(3)
    );
    println!(
        "| model | primitives | triangles | bevy_mikktspace, 1 thread | Relief MikkTSpace, 1 thread | Relief vs bevy | Relief, engine path, {threads} threads | meshoptimizer generateTangents, 1 thread | per-triangle (eq. 23), 1 thread | Relief = bevy_mikktspace | threads = 1 thread |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|");
    for (name, (meshes, planar)) in tangent_inputs {
        let triangles: usize = meshes.iter().map(|m| m.indices.len() / 3).sum();
        let meshopt = MeshoptInput::new(&meshes);
        let (mut bevy, mut single, mut engine, mut optimizer, mut eq23, mut speedups) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let (mut same_as_bevy, mut same_threaded) = (true, true);
        for _ in 0..args.runs.max(3) {
            // Interleaved, so a noisy moment on a shared machine hits all of them alike.
            let (reference, reference_out) = timed(meshes.clone(), |mut m, _| {
                relief_core::tangents::reference::generate_tangents_bevy(&mut m).map(|()| m)
            })?;
            let (ours, single_out) = timed(meshes.clone(), |mut m, _| {
                generate_tangents_with_threads(&mut m, TangentMethod::MikkTSpace, 1).map(|()| m)
            })?;
            let (threaded, engine_out) = timed_parallel(meshes.clone(), threads)?;
            let (per_triangle, _) = timed(meshes.clone(), |mut m, _| {
                generate_tangents_with_threads(&mut m, TangentMethod::PerTriangle, 1).map(|()| m)
            })?;
            if let Some(d) = meshopt.time() {
                optimizer.push(ms(d));
            }
            same_as_bevy &= agree(&single_out, &reference_out);
            same_threaded &= agree(&single_out, &engine_out);
            bevy.push(ms(reference));
            single.push(ms(ours));
            engine.push(ms(threaded));
            eq23.push(ms(per_triangle));
            speedups.push(reference.as_secs_f64() / ours.as_secs_f64());
        }
        let optimizer = if optimizer.is_empty() {
            "— (build with `--features meshopt`)".into()
        } else {
            format!("{:.1}", median(optimizer))
        };
        let verdict = |same: bool| if same { "identical" } else { "DIFFERENT" };
        println!(
            "| {name}{} | {} | {triangles} | {:.1} | {:.1} | {:.2}× | {:.1} | {optimizer} | {:.1} | {} | {} |",
            if planar { " (planar UVs added)" } else { "" },
            meshes.len(),
            median(bevy),
            median(single),
            median(speedups),
            median(engine),
            median(eq23),
            verdict(same_as_bevy),
            verdict(same_threaded),
        );
    }
    Ok(())
}

/// Peak resident memory of `relief render` on each model, above the demo's, against the data the
/// model brings (each a median of three fresh processes).
fn print_peak_memory(args: &BenchArgs, rows: &[(&str, std::path::PathBuf, (u64, u64))]) -> anyhow::Result<()> {
    const RUNS: u32 = 3;
    let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
    let demo = super::memory::peak_of_render(None, &args.gpu, RUNS)?;
    println!(
        "\nPeak resident memory of `relief render MODEL` at {}×{} (MiB, medians of {RUNS} processes; the demo's, the baseline, {:.0}):",
        args.gpu.width,
        args.gpu.height,
        mib(demo)
    );
    println!("| model | decoded textures + mips | meshes | peak | above the demo | above the demo ÷ decoded data |");
    println!("|---|---:|---:|---:|---:|---:|");
    for (name, path, (textures, meshes)) in rows {
        let peak = super::memory::peak_of_render(Some(path), &args.gpu, RUNS)?;
        let above = peak.saturating_sub(demo);
        println!(
            "| {name} | {:.1} | {:.1} | {:.0} | {:.0} | {:.2}× |",
            mib(*textures),
            mib(*meshes),
            mib(peak),
            mib(above),
            above as f64 / (*textures + *meshes).max(1) as f64
        );
    }
    Ok(())
}

/// The synthetic row: the 2M triangles the figures are quoted for.
const SPHERE: &str = "UV sphere 1000×1001 (synthetic)";

/// meshoptimizer's inputs, laid out before the clock starts as its C interface wants them (v
/// flipped as for MikkTSpace), so only `meshopt_generateTangents` itself is timed.
struct MeshoptInput {
    #[cfg(feature = "meshopt")]
    meshes: Vec<MeshoptMesh>,
}

/// One mesh's index buffer and attribute arrays.
#[cfg(feature = "meshopt")]
struct MeshoptMesh {
    indices: Vec<u32>,
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    uvs: Vec<[f32; 2]>,
}

impl MeshoptInput {
    #[cfg_attr(not(feature = "meshopt"), expect(unused_variables, reason = "only meshopt reads them"))]
    fn new(meshes: &[Mesh]) -> Self {
        Self {
            #[cfg(feature = "meshopt")]
            meshes: meshes
                .iter()
                .map(|m| MeshoptMesh {
                    indices: m.indices.clone(),
                    positions: m.positions.iter().map(|p| p.to_array()).collect(),
                    normals: m.normals.iter().map(|n| n.to_array()).collect(),
                    uvs: m.uvs.iter().map(|uv| [uv.x, 1.0 - uv.y]).collect(),
                })
                .collect(),
        }
    }

    /// One run over every mesh on this thread, or `None` when meshoptimizer is not built in.
    fn time(&self) -> Option<Duration> {
        #[cfg(feature = "meshopt")]
        {
            let start = Instant::now();
            for m in &self.meshes {
                let out = meshopt::generate_tangents(
                    Some(&m.indices),
                    &m.positions,
                    &m.normals,
                    &m.uvs,
                    meshopt::TangentOptions::None,
                );
                std::hint::black_box(out);
            }
            Some(start.elapsed())
        }
        #[cfg(not(feature = "meshopt"))]
        None
    }
}

/// Same vertices and indices, tangents within 1e-6 (the threaded run sums the same fans; the
/// tolerance only allows for a different summation order).
fn agree(a: &[Mesh], b: &[Mesh]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(a, b)| {
            a.indices == b.indices
                && a.positions == b.positions
                && a.tangents.len() == b.tangents.len()
                && a.tangents.iter().zip(&b.tangents).all(|(s, t)| s.w == t.w && (*s - *t).abs().max_element() <= 1e-6)
        })
}

fn load_to_first_frame(
    path: &Path,
    ctx: &relief_render::GpuContext,
    renderer: &mut Renderer,
    target: &impl RenderTarget,
) -> anyhow::Result<(LoadRun, relief_assets::Imported)> {
    let start = Instant::now();
    let (imported, timings) = relief_assets::import_timed(path).with_context(|| format!("{}", path.display()))?;
    let imported_at = start.elapsed();
    let scene = imported.to_scene();
    let upload_start = Instant::now();
    let mut gpu_scene = renderer.upload(ctx, &scene)?;
    ctx.wait_idle();
    let uploaded = upload_start.elapsed();
    renderer.render(ctx, &mut gpu_scene, &scene, target, &FrameOptions::default())?;
    ctx.wait_idle();
    let run = LoadRun {
        total: ms(start.elapsed()),
        import: ms(imported_at),
        parse: ms(timings.read_and_parse),
        decode: ms(timings.decode),
        mips: ms(timings.mips),
        geometry: ms(timings.geometry),
        tangents: ms(timings.tangents_thread_time),
        upload: ms(uploaded),
        frame: ms(upload_start.elapsed() - uploaded),
    };
    Ok((run, imported))
}

/// The imported meshes with their tangents removed, ready to be generated again. A model without
/// UVs (the dragon) gets planar ones from its bounding box, so MikkTSpace has real work rather than
/// degenerate triangles only; the flag says so.
fn tangent_input(imported: &relief_assets::Imported) -> (Vec<Mesh>, bool) {
    let mut planar = false;
    let meshes = imported
        .meshes
        .iter()
        .map(|m| {
            let mut mesh = m.mesh.clone();
            mesh.tangents.clear();
            if mesh.uvs.iter().all(|uv| *uv == glam::Vec2::ZERO) {
                planar = true;
                let (lo, hi) = mesh
                    .positions
                    .iter()
                    .fold((glam::Vec3::MAX, glam::Vec3::MIN), |(lo, hi), &p| (lo.min(p), hi.max(p)));
                let size = (hi - lo).max(glam::Vec3::splat(1e-6));
                mesh.uvs = mesh.positions.iter().map(|p| ((*p - lo) / size).truncate()).collect();
            }
            mesh
        })
        .collect();
    (meshes, planar)
}

fn timed(
    meshes: Vec<Mesh>,
    work: impl Fn(Mesh, usize) -> Result<Mesh, relief_core::MeshError>,
) -> anyhow::Result<(Duration, Vec<Mesh>)> {
    let start = Instant::now();
    let out = meshes.into_iter().map(|m| work(m, 1)).collect::<Result<Vec<_>, _>>()?;
    Ok((start.elapsed(), out))
}

/// The import's schedule: primitives spread over the threads, large ones split.
fn timed_parallel(meshes: Vec<Mesh>, threads: usize) -> anyhow::Result<(Duration, Vec<Mesh>)> {
    let start = Instant::now();
    let out = run_jobs(
        meshes,
        threads,
        parallel_split_at(threads),
        |m| m.indices.len() / 3,
        |mut m, threads| generate_tangents_with_threads(&mut m, TangentMethod::MikkTSpace, threads).map(|()| m),
    )
    .into_iter()
    .collect::<Result<Vec<_>, _>>()?;
    Ok((start.elapsed(), out))
}
