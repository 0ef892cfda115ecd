//! `relief bench --suite normal-mapping`: median frame times of the demo with and without normal
//! mapping, on both normal-mapping paths, GPU work included (each frame waits for the device before
//! the clock stops).

use std::time::Instant;

use relief_core::demo::{self, DemoOptions};
use relief_render::{FrameOptions, GpuContext, NormalPath, OffscreenTarget, Pipeline, RenderTarget, Renderer};

use super::args::BenchArgs;
use super::stats::median;
use crate::gpu::open_target;

struct Case {
    name: &'static str,
    normal_mapped: bool,
    path: NormalPath,
}

/// The small frame of the fixed-cost row: a tenth of 1920×1080 each way, so per-pixel work is a
/// hundredth and what remains is per frame (submission, uniforms, passes, readiness waits).
const SMALL: (u32, u32) = (192, 108);

const CASES: [Case; 3] = [
    Case { name: "(a) diffuse only", normal_mapped: false, path: NormalPath::WorldSpace },
    Case { name: "(b) normal-mapped, tangent-space path", normal_mapped: true, path: NormalPath::TangentSpace },
    Case { name: "(c) normal-mapped, world-space path", normal_mapped: true, path: NormalPath::WorldSpace },
];

/// Diffuse only vs normal-mapped on both paths, at one light and at eight (or `--extra-lights`).
pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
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
        // Like with like: (a) is drawn on the world-space path too, so c/a is normal mapping's own
        // cost, with the path held fixed.
        println!("ratio c/a (cost of normal mapping, world-space path, same path): {:.3}", medians[2] / medians[0]);
    }
    small_frame_row(args, &ctx)?;
    Ok(())
}

/// Case (a) with one light at [`SMALL`]: the frame's fixed cost, beside the per-pixel cost above.
fn small_frame_row(args: &BenchArgs, ctx: &GpuContext) -> anyhow::Result<()> {
    let target = OffscreenTarget::new(ctx, SMALL.0, SMALL.1, args.gpu.samples(Pipeline::Forward))?;
    let mut renderer = Renderer::new(ctx, target.format(), target.sample_count());
    let scene = demo::demo_scene(&DemoOptions { normal_mapped: (false, false), ..DemoOptions::default() });
    let mut gpu_scene = renderer.upload(ctx, &scene)?;
    let options = FrameOptions { normal_path: NormalPath::WorldSpace, culling: false, ..FrameOptions::default() };
    let mut times = Vec::new();
    for round in 0..args.frames + 3 {
        let start = Instant::now();
        renderer.render(ctx, &mut gpu_scene, &scene, &target, &options)?;
        ctx.wait_idle();
        if round >= 3 {
            times.push(start.elapsed().as_secs_f64() * 1000.0);
        }
    }
    let min = times.iter().copied().fold(f64::MAX, f64::min);
    println!("\nfixed cost: {}×{} (a hundredth of the pixels), 1 light:", SMALL.0, SMALL.1);
    println!("| case | median frame (ms) | min (ms) |");
    println!("|---|---:|---:|");
    println!("| (a) diffuse only, {}×{} | {:.2} | {min:.2} |", SMALL.0, SMALL.1, median(times));
    Ok(())
}
