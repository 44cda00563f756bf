//! (a) Bake time per pass at reduced sizes, side by side in one run: the CPU backend's optical
//! depth and single scattering through the optical-depth table, the same single scattering
//! with the nested sun-ray integral (`BakeOptions::nested_sun`, the approach of format 1, for
//! the ratio), and the GPU backend's chain (both passes in one submission; its pipelines are
//! compiled once per device, by the first iteration, as a `skylut bake` compiles them once;
//! skipped with a message without an adapter). With
//! `SKYLUT_BENCH_FULL=1` the default sizes are also baked once per backend and each pass's
//! time printed. Each pass is timed from the bake's own report (`BakeReport::passes`).
//!
//! (c), first, before anything else builds pipelines on the device (skipped by `-- --test`
//! and without an adapter): Bruneton 2017's first order side by side with this repo's bake
//! without multiple scattering at the default sizes (`skylut_baker::bruneton`): his
//! transmittance + single-scattering passes against our optical depth + single scattering,
//! the same span of device work, alternated 5 times after a first run each (which builds the
//! pipelines: printed apart), the fastest of each and their ratio; then both methods'
//! single-scattering errors against the float64 reference on the eval's queries
//! (`docs/accuracy/reference.csv`, read only), by the eval's groups, his tables in half (his
//! demo's storage) and in float. His passes are timed twice: the transmittance read with four
//! `textureLoad`s of the float table (as our passes read theirs) and through a linear sampler
//! on a half-float copy (the texture unit, as his GL code does). `cargo bench -p skylut-baker --bench bake -- bruneton` runs
//! only this part.
//!
//! (b) Multiple scattering at the default sizes (a few bakes per configuration and backend,
//! each takes seconds; skipped by `-- --test`): the GPU chain's `multiple_scattering`
//! submission (every pass of 4 orders; pipelines compiled by an earlier bake on the device,
//! the first bake's time with their creation printed apart) against the CPU backend's
//! `bake_multiple_cpu` on the same single-scattering tables, and Hillaire's Ψ table alone
//! (`psi_ms`: the GPU submission of `bake_psi_rays` and `bake_psi_ms` against
//! `multiple::psi_ms`), printed with their ratios. With
//! `SKYLUT_BENCH_FULL=1` also the knobs that trade the passes' cost for accuracy: coarser
//! gathering spheres (8 and 4 zenith bands: 128 and 32 directions instead of the default 12
//! bands' 288) and a multiple table of half the default axes (4 × 16 × 32 × 8, 1/16 of the
//! texels).

mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use skylut::{Atmosphere, LutSizes, MultipleMethod, MultipleSizes, Precision};
use skylut_baker::bake::multiple::{bake_multiple_cpu, psi_ms, MultipleOptions, DEFAULT_DIRECTIONS};
use skylut_baker::bake::quadrature::gauss_legendre;
use skylut_baker::{bake_cpu, bake_gpu, BakeOptions, BakeReport};
use std::time::{Duration, Instant};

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
    if std::env::args().any(|a| a == "--test") {
        println!("bruneton: skipped in --test mode");
    } else if let Some(gpu) = &gpu {
        bruneton_side_by_side(&atmosphere, gpu);
    }
    if std::env::args().skip(1).any(|a| a == "bruneton") {
        return;
    }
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
    if std::env::args().any(|a| a == "--test") {
        println!("multiple: default sizes skipped in --test mode");
    } else {
        multiple_at_default_sizes(&atmosphere, gpu.as_ref());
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

/// Part (c) of the module doc.
fn bruneton_side_by_side(atmosphere: &Atmosphere, gpu: &skylut_baker::gpu::Gpu) {
    use skylut_baker::bruneton::{accuracy_table, bake_bruneton, group_errors, time_side_by_side};
    use skylut_baker::eval::{reference_set_read_only, LOW_SUN_QUERIES, STANDARD_QUERIES};
    let (times, half_tables, sampled_tables, ours) = time_side_by_side(gpu, atmosphere, 5).expect("GPU bakes");
    println!("bruneton: {times}");
    let (float_tables, _) = bake_bruneton(gpu, atmosphere, Precision::Float).expect("Bruneton's passes");
    let cache = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/accuracy/reference.csv");
    let (queries, reference) = reference_set_read_only(atmosphere, STANDARD_QUERIES, LOW_SUN_QUERIES, &cache).expect("reference set");
    let table = accuracy_table(&[
        ("Bruneton 2017 (half)", group_errors(&half_tables, &queries, &reference)),
        ("Bruneton 2017 (float)", group_errors(&float_tables, &queries, &reference)),
        ("Bruneton 2017 (half, sampler)", group_errors(&sampled_tables, &queries, &reference)),
        ("ours (default, single)", skylut_baker::eval::group_errors(&ours, &queries, &reference)),
    ]);
    println!("bruneton: single scattering against the float64 reference, all channels pooled:\n{table}");
    // The same without the rays to the ground from below his second r row (≈ 105 m), where
    // his r axis alone is off by up to 3×.
    let (queries, reference): (Vec<_>, Vec<_>) = queries.iter().zip(&reference).filter(|(q, _)| !half_tables.low_ray_to_ground(q)).unzip();
    let table = accuracy_table(&[
        ("Bruneton 2017 (half)", group_errors(&half_tables, &queries, &reference)),
        ("ours (default, single)", skylut_baker::eval::group_errors(&ours, &queries, &reference)),
    ]);
    println!("bruneton: the same without rays to the ground from below 105 m:\n{table}");
}

/// Part (b) of the module doc: a few bakes per backend and configuration, the fastest of each
/// printed (the machine is shared: the minimum is the least disturbed run). The GPU's first
/// multiple-scattering bake also compiles its pipelines (once per device): printed apart as
/// "first".
fn multiple_at_default_sizes(atmosphere: &Atmosphere, gpu: Option<&skylut_baker::gpu::Gpu>) {
    const RUNS: usize = 3;
    // The single-scattering tables the CPU passes read, baked once (float, as in a bake).
    let base = BakeOptions { precision: Precision::Float, ..BakeOptions::default() };
    let (luts, _) = bake_cpu(atmosphere, &base);
    let ms = |d: Duration| 1e3 * d.as_secs_f64();
    let default_sizes = MultipleSizes::default();
    let half_axes = MultipleSizes { nu: 4, mu_s: 16, mu: 32, r: 8 };
    let configurations: &[(u32, MultipleSizes)] =
        if common::full() { &[(DEFAULT_DIRECTIONS, default_sizes), (8, default_sizes), (4, default_sizes), (DEFAULT_DIRECTIONS, half_axes)] } else { &[(DEFAULT_DIRECTIONS, default_sizes)] };
    for &(directions, sizes) in configurations {
        for method in [MultipleMethod::Orders(4), MultipleMethod::Lut] {
            let multiple = MultipleOptions { method: Some(method), directions, sizes, ..MultipleOptions::default() };
            let options = BakeOptions { multiple, ..base };
            let m = options.multiple;
            let what = format!("{}, table {}×{}×{}×{}, {} directions", method.name(), sizes.nu, sizes.mu_s, sizes.mu, sizes.r, 2 * directions * directions);
            let rule = gauss_legendre(options.samples.view);
            // The GPU's multiple-scattering time of one bake: every submission after single
            // scattering (psi_ms too for the LUT).
            let gpu_times = |report: &BakeReport| {
                let psi = if method == MultipleMethod::Lut { pass_time(report, "psi_ms") } else { Duration::ZERO };
                (pass_time(report, "multiple_scattering") + psi, psi)
            };
            // CPU and GPU runs alternate, so that the load of the shared machine falls on both.
            let (mut cpu_all, mut cpu_psi) = (Duration::MAX, Duration::MAX);
            let mut runs: Vec<(Duration, Duration)> = Vec::new();
            for _ in 0..RUNS {
                let start = Instant::now();
                assert!(bake_multiple_cpu(&luts, &options, &|_| {}).is_some());
                cpu_all = cpu_all.min(start.elapsed());
                if method == MultipleMethod::Lut {
                    let start = Instant::now();
                    let psi = psi_ms(&luts, m.psi_size, m.directions, &rule);
                    cpu_psi = cpu_psi.min(start.elapsed());
                    assert_eq!(psi.values.len(), (m.psi_size * m.psi_size) as usize);
                }
                if let Some(gpu) = gpu {
                    runs.push(gpu_times(&bake_gpu(gpu, atmosphere, &options).expect("GPU bake").1));
                }
            }
            if gpu.is_none() {
                println!("multiple: {what}: cpu {:.0} ms (GPU skipped)", ms(cpu_all));
                continue;
            }
            let first = runs.remove(0);
            let (gpu_all, gpu_psi) = runs.iter().fold((Duration::MAX, Duration::MAX), |(a, p), (x, y)| (a.min(*x), p.min(*y)));
            println!(
                "multiple: {what}: gpu {:.0} ms (first bake {:.0} ms), cpu {:.0} ms, gpu/cpu {:.2}",
                ms(gpu_all),
                ms(first.0),
                ms(cpu_all),
                gpu_all.as_secs_f64() / cpu_all.as_secs_f64()
            );
            if method == MultipleMethod::Lut {
                println!(
                    "multiple: psi_ms {0}×{0}, {1} directions: gpu {2:.1} ms (first bake {3:.1} ms), cpu {4:.1} ms, gpu/cpu {5:.2}",
                    m.psi_size,
                    2 * directions * directions,
                    ms(gpu_psi),
                    ms(first.1),
                    ms(cpu_psi),
                    gpu_psi.as_secs_f64() / cpu_psi.as_secs_f64()
                );
            }
        }
    }
}

criterion_group! { name = benches; config = common::quick(); targets = bench_bakes }
criterion_main!(benches);
