//! Criterion micro-benchmarks of the CPU work that sits on a model's load path or runs every frame
//! on adapters without compute: tangent generation (MikkTSpace on one thread, split across
//! threads, and the thesis's equation 23), smooth normals, and clustered light assignment.
//! `cargo bench -p relief-core --bench cpu`; the GPU frame-time suites are `relief bench`.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use relief_core::clusters::ClusterGrid;
use relief_core::demo::{LightsOptions, lights_scene};
use relief_core::normals::smooth_normals;
use relief_core::parallel::available_threads;
use relief_core::tangents::{TangentMethod, generate_tangents_with_threads};
use relief_core::{Projection, primitives};

fn tangents(c: &mut Criterion) {
    let threads = available_threads();
    let mut group = c.benchmark_group("tangents");
    for (name, mesh) in
        [("torus 40k", primitives::torus(2.0, 0.7, 200, 100)), ("sphere 2k", primitives::uv_sphere(1.0, 32, 32))]
    {
        group.throughput(Throughput::Elements((mesh.indices.len() / 3) as u64));
        let cases = [
            ("mikktspace, 1 thread", TangentMethod::MikkTSpace, 1),
            ("mikktspace, all threads", TangentMethod::MikkTSpace, threads),
            ("equation 23", TangentMethod::PerTriangle, 1),
        ];
        for (case, method, threads) in cases {
            group.bench_with_input(BenchmarkId::new(case, name), &mesh, |b, mesh| {
                b.iter_batched(
                    || mesh.clone(),
                    |mut m| {
                        generate_tangents_with_threads(&mut m, method, threads).expect("a valid primitive");
                        m
                    },
                    criterion::BatchSize::LargeInput,
                );
            });
        }
    }
    group.finish();
}

fn normals(c: &mut Criterion) {
    let mesh = primitives::torus(2.0, 0.7, 200, 100);
    let mut group = c.benchmark_group("smooth normals");
    group.throughput(Throughput::Elements((mesh.indices.len() / 3) as u64));
    group.bench_function("torus 40k", |b| b.iter(|| smooth_normals(black_box(&mesh.positions), &mesh.indices)));
    group.finish();
}

fn clusters(c: &mut Criterion) {
    let mut group = c.benchmark_group("cluster assignment (CPU fallback), 1920x1080");
    for lights in [256u32, 4096] {
        let scene = lights_scene(&LightsOptions { lights, time: 0.5, reach: 8.0 });
        let (near, far) = match scene.camera.projection {
            Projection::Perspective { near, far, .. } | Projection::Orthographic { near, far, .. } => (near, far),
        };
        let grid = ClusterGrid::new(1920, 1080, near, far);
        let (view, clip) = (scene.camera.view_from_world(), scene.camera.clip_from_view(1920.0 / 1080.0));
        group.throughput(Throughput::Elements(u64::from(lights)));
        // What a frame does: the renderer keeps the cluster boxes until the size or projection
        // changes, so only the assignment runs.
        let boxes = grid.cluster_aabbs(clip);
        group.bench_with_input(BenchmarkId::new("per frame (boxes kept)", lights), &scene.lights, |b, l| {
            b.iter(|| grid.assign_with(&boxes, black_box(l), view, clip));
        });
        // The first frame, or one after a resize: the boxes are built too.
        group.bench_with_input(BenchmarkId::new("boxes rebuilt", lights), &scene.lights, |b, l| {
            b.iter(|| grid.assign(black_box(l), view, clip));
        });
    }
    group.finish();
}

criterion_group!(benches, tangents, normals, clusters);
criterion_main!(benches);
