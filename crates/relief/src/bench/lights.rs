//! `relief bench --suite lights`: frame times of the many-lights room, forward without culling,
//! forward+ and deferred, at each light count.

use std::time::Instant;

use relief_core::demo;
use relief_render::{FrameOptions, NormalPath, Pipeline, RenderTarget, Renderer};

use super::args::BenchArgs;
use super::stats::median;
use crate::gpu::{GpuArgs, Msaa, open_target};

/// Frame times of the many-lights room: forward without culling, forward+ and deferred, per count.
pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    if let Some(&zero) = args.lights.iter().find(|&&n| n == 0 || n > 1 << 20) {
        anyhow::bail!("--lights {zero}: each count must be between 1 and 1048576");
    }
    if !(0.1..=1000.0).contains(&args.reach) {
        anyhow::bail!("--reach {}: must be between 0.1 and 1000", args.reach);
    }
    let gpu = GpuArgs { msaa: Some(Msaa::Off), ..args.gpu.clone() };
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
