//! (b) CPU sampling throughput of the tables: `Luts::sample` for the whole ray and with a
//! distance (the two-lookup difference), and `aerial_perspective` in each mode, over the
//! daytime standard queries (one thread; criterion reports time per query batch and
//! elements/s).

mod common;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use skylut::{aerial_perspective, AerialMode, Sky};
use std::hint::black_box;

fn bench_sampling(c: &mut Criterion) {
    let sky = Sky::earth();
    let luts = sky.luts();
    let queries = common::day_queries(600);
    let mut group = c.benchmark_group("cpu_sampling");
    group.throughput(Throughput::Elements(queries.len() as u64));
    group.bench_function("luts_sample/whole_ray", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for &(h, mu, mu_s, nu) in &queries {
                sum += luts.sample(black_box(h), mu, mu_s, nu, None).radiance[1];
            }
            sum
        })
    });
    group.bench_function("luts_sample/distance_20km", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for &(h, mu, mu_s, nu) in &queries {
                sum += luts.sample(black_box(h), mu, mu_s, nu, Some(20_000.0)).radiance[1];
            }
            sum
        })
    });
    for (name, mode) in [("paper", AerialMode::Paper), ("exponential", AerialMode::Exponential), ("lut", AerialMode::Lut)] {
        group.bench_with_input(BenchmarkId::new("aerial_perspective_20km", name), &mode, |b, &mode| {
            b.iter(|| {
                let mut sum = 0.0;
                for &(h, mu, mu_s, nu) in &queries {
                    sum += aerial_perspective(luts, mode, black_box(h), mu, mu_s, nu, 20_000.0).expect("valid query").transmittance[1];
                }
                sum
            })
        });
    }
    group.finish();
}

criterion_group! { name = benches; config = common::quick(); targets = bench_sampling }
criterion_main!(benches);
