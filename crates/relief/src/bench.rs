//! `relief bench`: median frame times of the demo with and without normal mapping, on both
//! normal-mapping paths, GPU work included (each frame waits for the device before the clock stops).

use std::time::Instant;

use relief_core::demo::{self, DemoOptions};
use relief_render::{FrameOptions, NormalPath, Pipeline, RenderTarget, Renderer};

use crate::{GpuArgs, open_target};

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    #[command(flatten)]
    pub gpu: GpuArgs,
    /// Timed frames per configuration (after warm-up); the median is reported.
    #[arg(long, default_value_t = 40, value_parser = clap::value_parser!(u32).range(3..=100_000))]
    pub frames: u32,
    /// Extra coloured point lights beside the demo's one (a second table row set uses 7 more).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=4096))]
    pub extra_lights: u32,
    /// Which measurement: `normal-mapping` (the demo: diffuse only vs both normal-mapping paths),
    /// `lights` (the many-lights room at 1 to 16,384 lights: forward without culling, forward+,
    /// deferred; MSAA is forced to 1 there, as deferred needs) or `models` (load time to first
    /// frame of FlightHelmet, DamagedHelmet and the 100k dragon, and tangent generation alone).
    #[arg(long, default_value = "normal-mapping", value_parser = ["normal-mapping", "lights", "models"])]
    pub suite: String,
    /// The asset corpus, for `--suite models`.
    #[arg(long, env = "RELIEF_ASSETS", default_value = "../shared/assets")]
    pub assets: std::path::PathBuf,
    /// Timed loads per model for `--suite models` (after one cold run, reported apart).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub runs: u32,
    /// Light counts for `--suite lights`, comma-separated.
    #[arg(long, default_value = "1,16,256,1024,4096,16384", value_delimiter = ',')]
    pub lights: Vec<u32>,
    /// About how many lights reach each point of the lights room (`--suite lights`).
    #[arg(long, default_value_t = 8.0)]
    pub reach: f32,
    /// Forward rendering without culling is skipped above this many lights (it becomes unbearable).
    #[arg(long, default_value_t = 256)]
    pub unculled_max: u32,
}

struct Case {
    name: &'static str,
    normal_mapped: bool,
    path: NormalPath,
}

const CASES: [Case; 3] = [
    Case { name: "(a) diffuse only", normal_mapped: false, path: NormalPath::WorldSpace },
    Case { name: "(b) normal-mapped, tangent-space path", normal_mapped: true, path: NormalPath::TangentSpace },
    Case { name: "(c) normal-mapped, world-space path", normal_mapped: true, path: NormalPath::WorldSpace },
];

pub(crate) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 }
}

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    if args.suite == "lights" {
        return run_lights(args);
    }
    if args.suite == "models" {
        return crate::bench_models::run(args);
    }
    let (ctx, target) = open_target(&args.gpu, Pipeline::Forward)?;
    let mut renderer = Renderer::new(&ctx, target.format(), target.sample_count());
    println!(
        "relief bench: demo at {}×{}, MSAA {}, {} timed frames per case, {}",
        args.gpu.width,
        args.gpu.height,
        args.gpu.samples(Pipeline::Forward),
        args.frames,
        ctx.describe()
    );
    let light_sets = if args.extra_lights == 0 { vec![0, 7] } else { vec![args.extra_lights] };
    for extra in light_sets {
        let mut prepared = CASES
            .iter()
            .map(|case| {
                let scene = demo::demo_scene(&DemoOptions {
                    normal_mapped: (case.normal_mapped, case.normal_mapped),
                    extra_lights: extra,
                    ..DemoOptions::default()
                });
                let gpu_scene = renderer.upload(&ctx, &scene)?;
                // Unculled, so the tangent-space path moves its lights per vertex as the thesis does
                // (with culling, light lists vary per cluster and are moved per fragment instead).
                let options = FrameOptions { normal_path: case.path, culling: false, ..FrameOptions::default() };
                Ok((scene, gpu_scene, options))
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        // Round-robin over the cases, so a slow spell on a shared machine hits all of them alike
        // and the ratios stay meaningful.
        let mut times = vec![Vec::new(); CASES.len()];
        for round in 0..args.frames + 3 {
            for (i, (scene, gpu_scene, options)) in prepared.iter_mut().enumerate() {
                let start = Instant::now();
                renderer.render(&ctx, gpu_scene, scene, &target, options)?;
                ctx.wait_idle();
                if round >= 3 {
                    times[i].push(start.elapsed().as_secs_f64() * 1000.0);
                }
            }
        }
        println!("\n{} light(s):", extra + 1);
        println!("| case | median frame (ms) | min (ms) |");
        println!("|---|---:|---:|");
        let mut medians = Vec::new();
        for (case, t) in CASES.iter().zip(times) {
            let min = t.iter().copied().fold(f64::MAX, f64::min);
            let m = median(t);
            println!("| {} | {m:.2} | {min:.2} |", case.name);
            medians.push(m);
        }
        println!("ratio b/a (cost of normal mapping, tangent path): {:.3}", medians[1] / medians[0]);
        println!("ratio c/b (world-space path vs tangent-space path): {:.3}", medians[2] / medians[1]);
    }
    Ok(())
}

/// Frame times of the many-lights room: forward without culling, forward+ and deferred, per count.
fn run_lights(args: &BenchArgs) -> anyhow::Result<()> {
    if let Some(&zero) = args.lights.iter().find(|&&n| n == 0 || n > 1 << 20) {
        anyhow::bail!("--lights {zero}: each count must be between 1 and 1048576");
    }
    if !(0.1..=1000.0).contains(&args.reach) {
        anyhow::bail!("--reach {}: must be between 0.1 and 1000", args.reach);
    }
    let gpu = GpuArgs { msaa: Some(1), ..args.gpu.clone() };
    let (ctx, target) = open_target(&gpu, Pipeline::Deferred)?;
    let mut renderer = Renderer::new(&ctx, target.format(), target.sample_count());
    println!(
        "relief bench --suite lights: {}×{}, MSAA 1, about {} lights reaching each point, {} timed frames per cell (fewer above 4096 lights), {}",
        gpu.width,
        gpu.height,
        args.reach,
        args.frames,
        ctx.describe()
    );
    let modes = [
        ("forward, no culling", Pipeline::Forward, false),
        ("forward+ (clustered)", Pipeline::Forward, true),
        ("deferred (clustered)", Pipeline::Deferred, true),
    ];
    let mut rows: Vec<(u32, Vec<Option<f64>>)> = Vec::new();
    for &n in &args.lights {
        let scene = demo::lights_scene(&demo::LightsOptions { lights: n, time: 0.5, reach: args.reach });
        let mut gpu_scene = renderer.upload(&ctx, &scene)?;
        let frames = if n > 4096 { (args.frames / 4).max(3) } else { args.frames };
        let mut times: Vec<Vec<f64>> = vec![Vec::new(); modes.len()];
        let active: Vec<bool> = modes.iter().map(|&(_, _, culled)| culled || n <= args.unculled_max).collect();
        for round in 0..frames + 2 {
            for (m, &(_, pipeline, culling)) in modes.iter().enumerate() {
                // Seconds per frame without culling at hundreds of lights: three timed frames do.
                let enough = !culling && n >= 256 && round >= 5;
                if !active[m] || enough {
                    continue;
                }
                let options =
                    FrameOptions { pipeline, culling, normal_path: NormalPath::WorldSpace, ..FrameOptions::default() };
                let start = Instant::now();
                renderer.render(&ctx, &mut gpu_scene, &scene, &target, &options)?;
                ctx.wait_idle();
                if round >= 2 {
                    times[m].push(start.elapsed().as_secs_f64() * 1000.0);
                }
            }
        }
        rows.push((n, times.into_iter().map(|t| (!t.is_empty()).then(|| median(t))).collect()));
    }
    println!();
    println!(
        "| lights | {} |",
        modes.iter().map(|m| format!("{} ms (× 1-light)", m.0)).collect::<Vec<_>>().join(" | ")
    );
    println!("|---:|{}", "---:|".repeat(modes.len()));
    let base: Vec<Option<f64>> = rows.first().map(|r| r.1.clone()).unwrap_or_default();
    for (n, cells) in &rows {
        let cells: Vec<String> = cells
            .iter()
            .zip(&base)
            .map(|(c, b)| match (c, b) {
                (Some(c), Some(b)) => format!("{c:.2} ({:.2}×)", c / b),
                (Some(c), None) => format!("{c:.2}"),
                _ => "skipped".into(),
            })
            .collect();
        println!("| {n} | {} |", cells.join(" | "));
    }
    Ok(())
}
