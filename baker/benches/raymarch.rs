//! (d) CPU ray march vs CPU table lookup, per sky sample (whole view ray, daytime standard
//! queries, one thread, f32 ray march vs the tables' f64 lookup): `Luts::sample` against
//! `RaymarchAtmosphere::sample` at every (N, M) of the matched-error study's ladder. The
//! ratio of the two times at the matched (N, M) is the CPU speed-up of the tables at equal
//! accuracy (docs/BENCHMARKS.md).
//!
//! `SKYLUT_STUDY=1` first runs the matched-error study itself (600 queries; the float64
//! reference takes about a minute on 2 cores) and prints its table.

mod common;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use skylut::{Atmosphere, Sky};
use skylut_baker::raymarch::{matched_error_study, RaymarchAtmosphere, STUDY_LADDER};
use std::hint::black_box;

fn bench_cpu(c: &mut Criterion) {
    let sky = Sky::earth();
    if std::env::var("SKYLUT_STUDY").as_deref() == Ok("1") {
        let study = matched_error_study(&Atmosphere::earth(), sky.luts(), 600);
        println!("matched-error study (600 standard queries, daytime radiance):\n{}", study.to_markdown());
        match study.matched {
            Some(r) => println!("matched: {} x {}", r.n, r.m),
            None => println!("matched: none of the ladder reaches the tables' RMS and p99"),
        }
    }
    let luts = sky.luts();
    let marcher = RaymarchAtmosphere::new(&Atmosphere::earth());
    let queries = common::day_queries(600);
    // The ray march's costly rungs get a subset (every 8th query) to keep each iteration short.
    let subset: Vec<_> = queries.iter().copied().step_by(8).collect();
    let mut group = c.benchmark_group("cpu_lut_vs_raymarch");
    group.throughput(Throughput::Elements(queries.len() as u64));
    group.bench_function("lut", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for &(h, mu, mu_s, nu) in &queries {
                sum += luts.sample(black_box(h), mu, mu_s, nu, None).radiance[1];
            }
            sum
        })
    });
    for steps in STUDY_LADDER {
        let qs = if steps.view * steps.sun >= 2048 { &subset } else { &queries };
        group.throughput(Throughput::Elements(qs.len() as u64));
        group.bench_with_input(BenchmarkId::new("raymarch", steps), &steps, |b, &steps| {
            b.iter(|| {
                let mut sum = 0.0f32;
                for &(h, mu, mu_s, nu) in qs {
                    sum += marcher.sample(black_box(h as f32), mu as f32, mu_s as f32, nu as f32, steps).0[1];
                }
                sum
            })
        });
    }
    group.finish();
}

criterion_group! { name = benches; config = common::quick(); targets = bench_cpu }
criterion_main!(benches);
