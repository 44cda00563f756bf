//! Shared bench settings: short measurements (the machine this was written on has 2 cores
//! shared with other builds), and the query set every CPU bench cycles through.

#![allow(dead_code)]

use criterion::Criterion;
use std::time::Duration;

/// Criterion with 10 samples, 0.5 s warm-up and 2 s measurement per bench (criterion extends
/// the measurement, with a warning, when 10 iterations take longer).
pub fn quick() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .without_plots()
}

/// Whether the slow default-size / full-frame variants were asked for (`SKYLUT_BENCH_FULL=1`).
pub fn full() -> bool {
    std::env::var("SKYLUT_BENCH_FULL").as_deref() == Ok("1")
}

/// (height m, μ, μs, ν) of the daytime (sun zenith ≤ 90°) standard queries, as f64.
pub fn day_queries(count: usize) -> Vec<(f64, f64, f64, f64)> {
    skylut_baker::accuracy::standard_queries(count, skylut::Atmosphere::earth().bottom_radius)
        .into_iter()
        .filter(|q| q.sun_zenith_deg <= 90.0)
        .map(|q| {
            let (mu, mu_s, nu) = q.cosines();
            (q.height_m, mu, mu_s, nu)
        })
        .collect()
}
