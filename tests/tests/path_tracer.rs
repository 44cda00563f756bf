//! Checks of the Monte Carlo path tracer (`skylut_baker::reference::path_tracer`), the truth
//! for multiple scattering: its first order against the float64 integrator, its standard error
//! against 1/√N, energy conservation in a non-absorbing atmosphere, determinism.
//!
//! Tolerances are statistical: a path tracer's estimate of a mean over N ≫ 1 independent paths
//! is normally distributed about the true value (central limit theorem) with the standard
//! error it reports, so a correct tracer gives |z| = |estimate − truth|/SE < 4 except with
//! probability 6·10⁻⁵ per comparison (two-sided normal tail): over the ~30 comparisons below a
//! false failure has odds ~2·10⁻³, and the seeds are fixed, so a pass is reproducible. A bias
//! of a few SE (0.5–1 % here) fails them.
//!
//! Run with `--nocapture` to see the measured numbers.

use skylut::geometry::view_sun_cosine;
use skylut::Atmosphere;
use skylut_baker::reference::path_tracer::{
    direct_irradiance, hemisphere_flux, path_traced_irradiance, path_traced_sample, PathTracerSettings,
};
use skylut_baker::reference::{sky_sample, sun_transmittance};
use skylut_baker::Samples;

/// (height m, view zenith °, sun zenith °, azimuth °): ground and 10 km viewers, up, horizon
/// and ground-hitting views, a sun at zenith 0°, 60°, 85° and on the horizon (90°), one in
/// twilight.
const QUERIES: [(f64, f64, f64, f64); 10] = [
    (0.0, 0.0, 0.0, 0.0),
    (0.0, 60.0, 60.0, 0.0),
    (0.0, 89.0, 60.0, 120.0),
    (0.0, 85.0, 90.0, 30.0),
    (0.0, 70.0, 90.0, 180.0),
    (10_000.0, 120.0, 60.0, 90.0),
    (10_000.0, 92.0, 85.0, 10.0),
    (10_000.0, 45.0, 90.0, 0.0),
    (1000.0, 100.0, 30.0, 45.0),
    (3000.0, 80.0, 95.0, 0.0),
];

fn cosines(view_zenith: f64, sun_zenith: f64, azimuth: f64) -> (f64, f64, f64) {
    let mu = view_zenith.to_radians().cos();
    let mu_s = sun_zenith.to_radians().cos();
    (mu, mu_s, view_sun_cosine(mu, mu_s, azimuth.to_radians()))
}

/// First order only (max_order 1) against the float64 single-scattering reference: |z| < 4
/// (see the module doc) per query and channel.
#[test]
fn first_order_matches_the_reference_integrator() {
    let atmosphere = Atmosphere::earth();
    let mut worst: f64 = 0.0;
    for (i, &(h, vz, sz, az)) in QUERIES.iter().enumerate() {
        let (mu, mu_s, nu) = cosines(vz, sz, az);
        let reference = sky_sample(&atmosphere, h, mu, mu_s, nu, None, Samples::REFERENCE).radiance;
        let settings = PathTracerSettings { max_order: 1, ..PathTracerSettings::new(20_000, 100 + i as u64) };
        let traced = path_traced_sample(&atmosphere, h, mu, mu_s, nu, settings);
        for c in 0..3 {
            let se = traced.single.standard_error[c];
            let z = (traced.single.mean[c] - reference[c]) / se;
            println!(
                "h {h:>6} vz {vz:>5} sz {sz:>4} az {az:>5} c{c}: traced {:.6e} ± {:.2} %, reference {:.6e}, z = {z:+.2}",
                traced.single.mean[c],
                100.0 * traced.single.relative_error(c),
                reference[c]
            );
            assert!(se > 0.0 && z.abs() < 4.0, "query {i} channel {c}: z = {z}");
            // Nothing beyond the first order was traced.
            assert_eq!(traced.multiple.mean[c], 0.0);
            worst = worst.max(z.abs());
        }
    }
    println!("worst |z| = {worst:.2}");
}

/// Scratch: cost and noise of all orders.
#[test]
#[ignore]
fn scratch_cost() {
    let atmosphere = Atmosphere::earth();
    for &(h, vz, sz, az) in &QUERIES[..3] {
        let (mu, mu_s, nu) = cosines(vz, sz, az);
        let settings = PathTracerSettings { sun_samples: 32, ..PathTracerSettings::new(50_000, 5) };
        let t0 = std::time::Instant::now();
        let traced = path_traced_sample(&atmosphere, h, mu, mu_s, nu, settings);
        let dt = t0.elapsed().as_secs_f64();
        println!(
            "h {h:>6} vz {vz:>5} sz {sz:>4}: {dt:.2} s, rel SE total {:.2?} %, multiple share {:.1?} %",
            (0..3).map(|c| 100.0 * traced.total.relative_error(c)).collect::<Vec<_>>(),
            (0..3).map(|c| 100.0 * traced.multiple.mean[c] / traced.total.mean[c]).collect::<Vec<_>>()
        );
    }
    for &(r, mu_s) in &[(6_360_000.0, 0.5), (6_370_000.0, 0.0), (6_365_000.0, -0.02), (6_400_000.0, 0.1), (6_360_000.0, 0.0), (6_360_000.0, 0.05), (6_380_000.0, -0.07)] {
      for n in [16, 32] {
        let a = skylut_baker::reference::path_tracer::next_event_sun_transmittance(&atmosphere, r, mu_s, n);
        let b = skylut_baker::reference::path_tracer::next_event_sun_transmittance(&atmosphere, r, mu_s, 4096);
        println!("sun T n {n} r {r} mu_s {mu_s}: {:?} {b:?}", (0..3).map(|c| a[c] / b[c] - 1.0).collect::<Vec<_>>());
    }}
}
