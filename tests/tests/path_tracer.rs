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
use skylut_baker::reference::sky_sample;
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

/// The standard error falls as 1/√N: over 8 seeds, the mean SE at N paths is twice that at
/// 4N. Tolerance: the ratio of two means of 8 SE estimates each, with the spread of those SE
/// estimates (their sample standard deviation over seeds, sd/√8 for each mean) propagated to
/// the ratio, ±4σ (module doc). The seeds' scatter of the means themselves must match the
/// reported SE too (a χ² check: the sample variance of 8 means over SE² has 7 degrees of freedom,
/// and lies in [0.1, 3.0] except with probability < 0.2 %), so the SE is an honest one.
#[test]
fn standard_error_falls_as_one_over_root_n() {
    let atmosphere = Atmosphere::earth();
    let (mu, mu_s, nu) = cosines(80.0, 70.0, 60.0);
    let seeds = 8;
    let run = |paths: u64| -> Vec<(f64, f64)> {
        (0..seeds)
            .map(|s| {
                let t = path_traced_sample(&atmosphere, 500.0, mu, mu_s, nu, PathTracerSettings::new(paths, 1000 + s));
                (t.total.mean[2], t.total.standard_error[2])
            })
            .collect()
    };
    let mean_sd = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (m, (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt())
    };
    let small = run(4096);
    let large = run(4 * 4096);
    let (se_small, sd_small) = mean_sd(&small.iter().map(|x| x.1).collect::<Vec<_>>());
    let (se_large, sd_large) = mean_sd(&large.iter().map(|x| x.1).collect::<Vec<_>>());
    let ratio = se_small / se_large;
    let sigma = ratio * ((sd_small / se_small).powi(2) / seeds as f64 + (sd_large / se_large).powi(2) / seeds as f64).sqrt();
    println!("SE ratio for 4x paths: {ratio:.3} ± {sigma:.3} (expected 2)");
    assert!((ratio - 2.0).abs() < 4.0 * sigma.max(0.01), "ratio {ratio} ± {sigma}");
    for (runs, se) in [(&small, se_small), (&large, se_large)] {
        let (_, sd_means) = mean_sd(&runs.iter().map(|x| x.0).collect::<Vec<_>>());
        let chi = (sd_means / se).powi(2);
        println!("scatter of the means / reported SE: variance ratio {chi:.2}");
        assert!((0.1..3.0).contains(&chi), "variance ratio {chi}");
    }
}

/// The atmosphere of the energy check: no absorption (ozone off, Mie extinction = its
/// scattering) over a white ground, on a planet 1000× the Earth's radius with the same 100 km
/// atmosphere, so that it is plane-parallel to ~10⁻⁴ over the ~1000 km a path wanders.
fn white_plane_parallel() -> Atmosphere {
    let earth = Atmosphere::earth();
    Atmosphere {
        bottom_radius: earth.bottom_radius * 1000.0,
        top_radius: earth.bottom_radius * 1000.0 + 100_000.0,
        mie_extinction: earth.mie_scattering,
        ozone_enabled: false,
        ground_albedo: [1.0; 3],
        ..earth
    }
}

/// Energy conservation: nothing absorbs, so all the sunlight entering the top, μs·E_sun per
/// unit area, leaves it again: the upward flux at the top, π·E[L] over cosine-weighted
/// downward directions with the ground's own radiance included, equals μs·E_sun within 4 SE.
#[test]
fn energy_is_conserved_without_absorption() {
    let atmosphere = white_plane_parallel();
    let top = atmosphere.top_radius - atmosphere.bottom_radius;
    for (i, sun_zenith) in [0.0f64, 60.0].into_iter().enumerate() {
        let mu_s = sun_zenith.to_radians().cos();
        let settings = PathTracerSettings { include_ground_radiance: true, ..PathTracerSettings::new(30_000, 40 + i as u64) };
        let (up, _) = hemisphere_flux(&atmosphere, top, false, mu_s, settings, None);
        for c in 0..3 {
            let incident = mu_s * atmosphere.solar_irradiance[c];
            let z = (up.mean[c] - incident) / up.standard_error[c];
            println!(
                "sun {sun_zenith}° c{c}: upward flux {:.5} ± {:.5} vs incident {incident:.5} (ratio {:.4}, z = {z:+.2})",
                up.mean[c],
                up.standard_error[c],
                up.mean[c] / incident
            );
            assert!(z.abs() < 4.0 && up.relative_error(c) < 0.01, "sun {sun_zenith}° channel {c}: z = {z}");
        }
    }
}

/// In a vacuum nothing scatters: zero sky radiance with zero error, and the direct
/// irradiance is μs·E_sun times the visible fraction of the disk (a half at the horizon).
#[test]
fn vacuum_has_no_sky_and_the_bare_sun() {
    let earth = Atmosphere::earth();
    let vacuum = Atmosphere { rayleigh_scattering: [0.0; 3], mie_enabled: false, ozone_enabled: false, ..earth };
    let (mu, mu_s, nu) = cosines(70.0, 40.0, 30.0);
    let sky = path_traced_sample(&vacuum, 100.0, mu, mu_s, nu, PathTracerSettings::new(2048, 1));
    assert_eq!(sky.total.mean, [0.0; 3]);
    assert_eq!(sky.total.standard_error, [0.0; 3]);
    for (sun_zenith, fraction) in [(0.0f64, 1.0), (60.0, 1.0), (90.0, 0.5)] {
        let mu_s = sun_zenith.to_radians().cos();
        let e = path_traced_irradiance(&vacuum, 0.0, mu_s, PathTracerSettings::new(2048, 2), None);
        assert_eq!(e.sky.mean, [0.0; 3]);
        for c in 0..3 {
            let expected = mu_s.max(0.0) * fraction * vacuum.solar_irradiance[c];
            assert!((e.direct.mean[c] - expected).abs() <= 1e-12, "sun {sun_zenith}°: {} vs {expected}", e.direct.mean[c]);
        }
    }
    // The sun on the horizon: half the disk, at the ground, by the smoothstep (exactly 1/2).
    let half = direct_irradiance(&vacuum, vacuum.bottom_radius, 1e-3, 32)[0] / (1e-3 * vacuum.solar_irradiance[0]);
    assert!(half > 0.5 && half < 1.0, "{half}");
}

/// Same seed, same result, bit for bit, whatever the number of threads; another seed differs;
/// an adaptive run equals a plain run of the path count it chose.
#[test]
fn results_are_deterministic() {
    let atmosphere = Atmosphere::earth();
    let (mu, mu_s, nu) = cosines(95.0, 85.0, 20.0);
    let settings = PathTracerSettings::new(5000, 77);
    let run = |threads: usize, settings: PathTracerSettings| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| path_traced_sample(&atmosphere, 2000.0, mu, mu_s, nu, settings))
    };
    let one = run(1, settings);
    assert_eq!(one, run(2, settings));
    assert_eq!(one, run(3, settings));
    assert_ne!(one.total.mean, run(2, PathTracerSettings { seed: 78, ..settings }).total.mean);
    let target = skylut_baker::reference::path_tracer::Adaptive { relative_error: 0.004, max_paths: 40_000 };
    let adaptive =
        skylut_baker::reference::path_tracer::path_traced_sample_adaptive(&atmosphere, 2000.0, mu, mu_s, nu, PathTracerSettings::new(4096, 77), target);
    println!("adaptive: {} paths", adaptive.paths);
    assert!(adaptive.paths > 4096, "the pilot's SE is above the target, so the run is extended");
    assert_eq!(adaptive, path_traced_sample(&atmosphere, 2000.0, mu, mu_s, nu, PathTracerSettings::new(adaptive.paths, 77)));
}

/// The next-event sun rays' quadrature (32 Simpson intervals per piece, split at the density
/// kinks) is within 5·10⁻⁶ relative of 4096 intervals wherever the sunlight is above 10⁻⁴ of
/// the top's — 50× below the 0.25 % noise the cached answers reach.
#[test]
fn next_event_sun_quadrature_is_converged() {
    let atmosphere = Atmosphere::earth();
    let sun = skylut_baker::reference::path_tracer::next_event_sun_transmittance;
    let mut worst: f64 = 0.0;
    for h in [0.0, 500.0, 3000.0, 10_000.0, 25_000.0, 60_000.0] {
        for sun_zenith in [0.0, 45.0, 80.0, 88.0, 90.0, 91.0, 94.0, 98.0] {
            let (r, mu_s) = (atmosphere.bottom_radius + h, f64::cos(f64::to_radians(sun_zenith)));
            let coarse = sun(&atmosphere, r, mu_s, 32);
            let fine = sun(&atmosphere, r, mu_s, 4096);
            for c in 0..3 {
                if fine[c] > 1e-4 {
                    worst = worst.max((coarse[c] / fine[c] - 1.0).abs());
                }
            }
        }
    }
    println!("worst relative error of the 32-interval sun rays: {worst:.2e}");
    assert!(worst < 5e-6, "{worst}");
}


/// The committed cache (`docs/accuracy/path_traced.csv`, written by `skylut path-trace`) is
/// the current code's answer: it is for the Earth preset, its rows are the eval's queries, and
/// a row recomputed from its seed and path count is bit-identical (a change to the tracer or
/// the atmosphere that would make the cache stale fails here).
#[test]
fn committed_cache_is_reproducible() {
    use skylut_baker::reference::path_traced_cache::{path_traced_config_hash, path_traced_queries};
    use skylut_baker::reference::path_tracer::{load_path_traced, load_path_traced_irradiance};
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/accuracy");
    let atmosphere = Atmosphere::earth();
    assert_eq!(path_traced_config_hash(dir.join("path_traced.csv")).unwrap(), atmosphere.config_hash());
    let rows = load_path_traced(dir.join("path_traced.csv")).unwrap();
    let queries = path_traced_queries(60, atmosphere.bottom_radius);
    assert_eq!(rows.len(), queries.len());
    for (row, (set, index, group, query)) in rows.iter().zip(&queries) {
        assert_eq!((row.set.as_str(), row.index, row.group.as_str(), row.query), (*set, *index, *group, *query));
    }
    // The cheapest lit rows of the day and twilight groups, recomputed.
    for group in ["day", "twilight"] {
        let row = rows.iter().filter(|r| r.group == group && r.total.mean[1] > 0.0).min_by_key(|r| r.paths).unwrap();
        let (mu, mu_s, nu) = row.query.cosines();
        let again = path_traced_sample(&atmosphere, row.query.height_m, mu, mu_s, nu, PathTracerSettings::new(row.paths, row.seed));
        assert_eq!((again.total, again.single, again.multiple), (row.total, row.single, row.multiple), "{group} {}[{}]", row.set, row.index);
    }
    let irradiance = load_path_traced_irradiance(dir.join("path_traced_irradiance.csv")).unwrap();
    assert_eq!(irradiance.len(), 21);
}
