//! `relief bench`: median frame times of the demo with and without normal mapping, on both
//! normal-mapping paths, GPU work included (each frame waits for the device before the clock stops).

use std::time::Instant;

use relief_core::demo::{self, DemoOptions};
use relief_render::{FrameOptions, NormalPath, RenderTarget, Renderer};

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

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 }
}

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    let (ctx, target) = open_target(&args.gpu)?;
    let mut renderer = Renderer::new(&ctx, target.format(), target.sample_count());
    println!(
        "relief bench: demo at {}×{}, MSAA {}, {} timed frames per case, {}",
        args.gpu.width,
        args.gpu.height,
        args.gpu.msaa,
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
                Ok((scene, gpu_scene, FrameOptions { normal_path: case.path, ..FrameOptions::default() }))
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
