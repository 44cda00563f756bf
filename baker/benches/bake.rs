//! (a) Bake time per pass at reduced sizes, side by side in one run: the CPU backend's optical
//! depth and single scattering through the optical-depth table, the same single scattering
//! with the nested sun-ray integral (`BakeOptions::nested_sun`, the approach of format 1, for
//! the ratio), and the GPU backend's chain (both passes in one submission, shader compilation
//! included, as a `skylut bake` does; skipped with a message without an adapter). With
//! `SKYLUT_BENCH_FULL=1` the default sizes are also baked once per backend and each pass's
//! time printed. Each pass is timed from the bake's own report (`BakeReport::passes`).

mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use skylut::{Atmosphere, LutSizes};
use skylut_baker::{bake_cpu, bake_gpu, BakeOptions, BakeReport};
use std::time::Duration;

/// 64×16 optical depth, 4×8×32×8 inscatter: 1/72 of the default inscatter texels.
const SMALL: LutSizes = LutSizes { optical_depth_mu: 64, optical_depth_r: 16, inscatter_nu: 4, inscatter_mu_s: 8, inscatter_mu: 32, inscatter_r: 8 };

fn pass_time(report: &BakeReport, pass: &str) -> Duration {
    report.passes.iter().find(|(name, _)| *name == pass).map(|(_, t)| *t).expect("the bake reports each pass")
}

fn bench_bakes(c: &mut Criterion) {
    let atmosphere = Atmosphere::earth();
    let gpu = match skylut_baker::gpu::Gpu::new() {
        Ok(gpu) => {
            println!("bake: GPU backend on {}", gpu.describe());
            Some(gpu)
        }
        Err(e) => {
            println!("bake: GPU backend skipped: {e}");
            None
        }
    };
    if common::full() {
        let options = BakeOptions::default();
        let (_, report) = bake_cpu(&atmosphere, &options);
        println!("bake: default sizes, {}: {:?}", report.device, report.passes);
        if let Some(gpu) = &gpu {
            let (_, report) = bake_gpu(gpu, &atmosphere, &options).expect("GPU bake");
            println!("bake: default sizes, {}: {:?}", report.device, report.passes);
        }
    } else {
        println!("bake: default sizes skipped (set SKYLUT_BENCH_FULL=1)");
    }
    let mut group = c.benchmark_group("bake");
    for (label, sizes) in [("small", SMALL)] {
        let options = BakeOptions { sizes, ..BakeOptions::default() };
        let nested = BakeOptions { nested_sun: true, ..options };
        for pass in ["optical_depth", "single_scattering"] {
            group.bench_function(format!("cpu/{label}/{pass}"), |b| {
                b.iter_custom(|iters| (0..iters).map(|_| pass_time(&bake_cpu(&atmosphere, &options).1, pass)).sum())
            });
        }
        group.bench_function(format!("cpu/{label}/single_scattering_nested_sun"), |b| {
            b.iter_custom(|iters| (0..iters).map(|_| pass_time(&bake_cpu(&atmosphere, &nested).1, "single_scattering")).sum())
        });
        if let Some(gpu) = &gpu {
            group.bench_function(format!("gpu/{label}/optical_depth+single_scattering"), |b| {
                b.iter_custom(|iters| {
                    (0..iters)
                        .map(|_| pass_time(&bake_gpu(gpu, &atmosphere, &options).expect("GPU bake").1, "optical_depth + single_scattering"))
                        .sum()
                })
            });
        }
    }
    group.finish();
}

criterion_group! { name = benches; config = common::quick(); targets = bench_bakes }
criterion_main!(benches);
