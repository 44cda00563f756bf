//! The CPU API `Sky` on one thread: `sky_radiance`, `transmittance` (whole ray),
//! `sun_irradiance`, their batch forms, and the per-sun precomputation `Sky::for_sun`
//! (`SkyViewLut::radiance`, one bilinear lookup per part and view, each texel an f16 value plus
//! its residual), beside the f64 path they
//! replace (`Sky::sample`, `f64_*`). 1000 view directions over the sphere from 300 m, sun 60°
//! from the zenith (day), 88° (sunset: the Earth's shadow cuts the longest rays away from the
//! sun) and 93° (twilight); criterion reports elements/s.

mod common;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use skylut::glam::Vec3;
use skylut::Sky;
use std::hint::black_box;

fn views(n: usize) -> Vec<Vec3> {
    // A Fibonacci sphere: even coverage, sky and ground.
    let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f32 + 0.5) / n as f32;
            let r = (1.0 - z * z).sqrt();
            let a = golden * i as f32;
            Vec3::new(r * a.cos(), r * a.sin(), z)
        })
        .collect()
}

fn bench_cpu_api(c: &mut Criterion) {
    let sky = Sky::earth();
    let views = views(1000);
    let sun = Vec3::new(0.0, 60f32.to_radians().sin(), 60f32.to_radians().cos());
    let height = 300.0;
    let mut group = c.benchmark_group("cpu_api");
    group.throughput(Throughput::Elements(views.len() as u64));
    group.bench_function("f64_sky_radiance", |b| {
        b.iter(|| views.iter().map(|&v| sky.sample(black_box(height), v, sun, None).radiance[1] as f32).sum::<f32>())
    });
    group.bench_function("f64_transmittance", |b| {
        b.iter(|| views.iter().map(|&v| sky.sample(black_box(height), v, sun, None).transmittance[1] as f32).sum::<f32>())
    });
    group.bench_function("sky_radiance", |b| {
        b.iter(|| views.iter().map(|&v| sky.sky_radiance(black_box(height), v, sun).y).sum::<f32>())
    });
    group.bench_function("transmittance", |b| {
        b.iter(|| views.iter().map(|&v| sky.transmittance(black_box(height), v, None).y).sum::<f32>())
    });
    group.bench_function("sun_irradiance", |b| {
        b.iter(|| views.iter().map(|&v| sky.sun_irradiance(black_box(height), v).y).sum::<f32>())
    });
    let mut out = vec![Vec3::ZERO; views.len()];
    group.bench_function("sky_radiance_batch", |b| b.iter(|| sky.sky_radiance_batch(black_box(height), &views, sun, &mut out)));
    group.bench_function("transmittance_batch", |b| b.iter(|| sky.transmittance_batch(black_box(height), &views, &mut out)));
    // The f64 path, the hot path and its batch with the sun low: sunset (88°) and twilight (93°).
    for (label, sun_zenith) in [("sunset", 88f32), ("twilight", 93f32)] {
        let low_sun = Vec3::new(0.0, sun_zenith.to_radians().sin(), sun_zenith.to_radians().cos());
        group.bench_function(format!("f64_sky_radiance_{label}"), |b| {
            b.iter(|| views.iter().map(|&v| sky.sample(black_box(height), v, low_sun, None).radiance[1] as f32).sum::<f32>())
        });
        group.bench_function(format!("sky_radiance_{label}"), |b| {
            b.iter(|| views.iter().map(|&v| sky.sky_radiance(black_box(height), v, low_sun).y).sum::<f32>())
        });
        group.bench_function(format!("sky_radiance_batch_{label}"), |b| b.iter(|| sky.sky_radiance_batch(black_box(height), &views, low_sun, &mut out)));
    }
    let lut = sky.for_sun(height, sun);
    group.bench_function("for_sun_radiance", |b| b.iter(|| views.iter().map(|&v| lut.radiance(&sky, black_box(v)).y).sum::<f32>()));
    group.finish();
    let mut once = c.benchmark_group("cpu_api_once");
    once.bench_function("for_sun_table_64x288", |b| b.iter(|| sky.for_sun(black_box(height), sun)));
    once.finish();
}

criterion_group! { name = benches; config = common::quick(); targets = bench_cpu_api }
criterion_main!(benches);
