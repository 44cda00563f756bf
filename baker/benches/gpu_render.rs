//! (c) GPU sky render: `SkyRenderer` (the tables) vs the ray-march shader
//! (`runtime/shaders/raymarch.wgsl`) drawing the same frame — a 1920×1080 perspective view (60°
//! vertical field of view, 10° above the horizon, viewer at 500 m, sun 20° high, in view) —
//! timed as one render call plus waiting for the device to finish (no readback). Skipped with a
//! message without an adapter.
//!
//! On a software adapter (lavapipe) a ray-marched 1080p frame at the matched (N, M) takes
//! minutes, so by default the ray march is timed at 1080p only for its cheapest steps and at
//! 240×135 (1/64 of the pixels) for all; the LUT render is timed at both sizes so the
//! per-pixel ratio can be read at the same size. `SKYLUT_BENCH_FULL=1` times every (N, M) at
//! 1080p (for a real GPU).

mod common;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use skylut::glam::Vec3;
use skylut::render::HeadlessGpu;
use skylut::{Projection, Sky, SkyRenderer, SkyView};
use skylut_baker::raymarch::RaymarchSteps;
use skylut_baker::raymarch_gpu::{render_target, RaymarchRenderer};

fn frame(width: u32, height: u32) -> SkyView {
    SkyView {
        projection: Projection::Perspective { vertical_fov_rad: 60f32.to_radians() },
        width,
        height,
        height_m: 500.0,
        orientation: SkyView::look_towards(0.5, 10f32.to_radians()),
        sun_direction: Vec3::new(0.4f32.sin() * 0.94, 0.4f32.cos() * 0.94, 0.342),
        exposure: 1.0,
    }
}

/// The steps timed: the cheapest rungs everywhere, the study's matched rung and its
/// neighbours (docs/BENCHMARKS.md) at the small size unless SKYLUT_BENCH_FULL=1.
const CHEAP: [RaymarchSteps; 3] = [RaymarchSteps::new(4, 2), RaymarchSteps::new(8, 4), RaymarchSteps::new(16, 8)];
const COSTLY: [RaymarchSteps; 4] = [RaymarchSteps::new(64, 16), RaymarchSteps::new(96, 24), RaymarchSteps::new(128, 32), RaymarchSteps::new(256, 32)];

fn wait(gpu: &HeadlessGpu) {
    gpu.device.poll(wgpu::PollType::wait_indefinitely()).expect("device poll");
}

fn bench_gpu(c: &mut Criterion) {
    let gpu = match HeadlessGpu::new() {
        Ok(gpu) => gpu,
        Err(e) => {
            println!("gpu_render: skipped: {e}");
            return;
        }
    };
    println!("gpu_render: {}", gpu.describe());
    let sky = Sky::earth();
    let format = wgpu::TextureFormat::Rgba32Float;
    let lut = SkyRenderer::new(&gpu.device, &gpu.queue, sky.luts(), format).expect("sky renderer");
    let march = RaymarchRenderer::new(&gpu.device, sky.atmosphere(), format).expect("ray-march renderer");
    let mut group = c.benchmark_group("gpu_render");
    for (width, height) in [(1920u32, 1080u32), (240, 135)] {
        let view = frame(width, height);
        let texture = render_target(&gpu.device, width, height);
        let target = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let size = format!("{width}x{height}");
        group.throughput(Throughput::Elements((width * height) as u64));
        group.bench_function(BenchmarkId::new("lut", &size), |b| {
            b.iter(|| {
                lut.render(&gpu.device, &gpu.queue, &target, &view).expect("render");
                wait(&gpu);
            })
        });
        let small = width < 1920;
        for steps in CHEAP.iter().chain(COSTLY.iter().filter(|_| small || common::full())) {
            group.bench_function(BenchmarkId::new(format!("raymarch_{steps}"), &size), |b| {
                b.iter(|| {
                    march.render(&gpu.device, &gpu.queue, &target, &view, *steps).expect("render");
                    wait(&gpu);
                })
            });
        }
    }
    group.finish();
}

criterion_group! { name = benches; config = common::quick(); targets = bench_gpu }
criterion_main!(benches);
