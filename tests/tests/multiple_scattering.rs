//! Multiple scattering against the path-traced reference (`docs/accuracy/path_traced.csv`,
//! `skylut path-trace`): the committed default tables (what `Sky::earth()` embeds, baked with
//! the default orders of scattering) by day, at sunset and in twilight, the ground irradiance,
//! and the physical limits (a vacuum has none; a dense atmosphere stays finite).

mod extreme_atmospheres;

use skylut::{Atmosphere, Luts, MultipleMethod, Sky};
use skylut_baker::bake::MultipleOptions;
use skylut_baker::multiple_study::{irradiance_errors, total_errors, GroupResult};
use skylut_baker::reference::path_traced_cache::{load_path_traced, load_path_traced_irradiance};
use std::path::Path;

fn docs() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/accuracy"))
}

fn group(results: &[(&'static str, GroupResult)], name: &str) -> GroupResult {
    results.iter().find(|(n, _)| *n == name).map(|(_, r)| *r).unwrap()
}

/// The committed tables against the path tracer, per group. A query's channel counts only where
/// the reference's relative standard error is ≤ ¼ of the group's bound (`multiple_study`), so
/// the reference's noise adds at most √(1 + 1/16) − 1 ≈ 3 % of the bound to an RMS.
///
/// Issue 9's targets, all met by the default set since format 6 (measured on the committed
/// tables: day RMS 0.65 %, p99 1.69 %; sunset RMS 0.86 %, p99 2.5 %; twilight RMS 3.9 %):
/// - day: RMS ≤ 1 %, p99 ≤ 3 %;
/// - sunset: RMS ≤ 2 %, p99 ≤ 5 % (format 5 missed the p99 with 6.4 %: downward rays 10 m up,
///   whose orders ≥ 2 are most of their radiance, were 8–18 % low because the table's ground
///   rows, linear in the ray's length, put every ray 0–80° from straight down within one row
///   of the vertical one; `multiple_ground_unit` resolves their directions);
/// - twilight: RMS ≤ 5 % (format 5: 5.2 % with 8 ν slices; limb rays from high up were
///   15–45 % off, 12 slices resolve the sunlit air towards the sun).
#[test]
fn committed_tables_match_the_path_tracer() {
    let sky = Sky::earth();
    let luts = sky.luts();
    assert!(luts.multiple().is_some(), "the committed default set is baked with multiple scattering");
    let rows = load_path_traced(docs().join("path_traced.csv")).unwrap();
    assert!(rows.len() >= 150, "{} cached queries", rows.len());
    let results = total_errors(luts, &rows);
    let (day, sunset, twilight) = (group(&results, "day"), group(&results, "sunset"), group(&results, "twilight"));
    for (name, g) in [("day", day), ("sunset", sunset), ("twilight", twilight)] {
        println!("{name}: rms {:.3} % p99 {:.3} % max {:.3} % bias {:+.3} % over {} samples (reference SE {:.3} %)", 100.0 * g.all.rms, 100.0 * g.all.p99, 100.0 * g.all.max, 100.0 * g.bias, g.all.count, 100.0 * g.reference_se);
        // Twilight's path-traced answers are noisier (1 % SE asked of the cache): fewer of its
        // channels pass the ¼-of-5 % SE rule.
        let needed = if name == "twilight" { 60 } else { 100 };
        assert!(g.all.count >= needed, "{name}: only {} samples count", g.all.count);
    }
    assert!(day.all.rms <= 0.01 && day.all.p99 <= 0.03, "day {:?}", day.all);
    assert!(sunset.all.rms <= 0.02 && sunset.all.p99 <= 0.05, "sunset {:?}", sunset.all);
    assert!(twilight.all.rms <= 0.05, "twilight {:?}", twilight.all);
}

/// Without multiple scattering the same tables miss a quarter of the daylight (issue 9
/// measured 28 % RMS): the test above can fail.
#[test]
fn single_scattering_alone_misses_the_path_traced_sky() {
    let mut luts: Luts = Sky::earth().luts().clone();
    luts.set_multiple(None);
    let rows = load_path_traced(docs().join("path_traced.csv")).unwrap();
    let day = group(&total_errors(&luts, &rows), "day");
    assert!(day.bias < -0.15 && day.all.rms > 0.15, "{:?} bias {}", day.all, day.bias);
}

/// Ground irradiance (direct sun + sky light on a horizontal surface at 0, 1 and 5 km) against
/// the path tracer for suns up to 90°.
#[test]
fn ground_irradiance_matches_the_path_tracer() {
    let luts = Sky::earth().luts().clone();
    let rows = load_path_traced_irradiance(docs().join("path_traced_irradiance.csv")).unwrap();
    let below: Vec<_> = rows.iter().filter(|r| r.sun_zenith_deg < 90.0).cloned().collect();
    let at_horizon: Vec<_> = rows.iter().filter(|r| r.sun_zenith_deg >= 90.0).cloned().collect();
    let max_of = |e: Vec<f64>| e.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let errors = irradiance_errors(&luts, &below);
    assert!(errors.len() >= 30, "{} irradiance samples", errors.len());
    let (max, horizon_max) = (max_of(errors), max_of(irradiance_errors(&luts, &at_horizon)));
    println!("ground irradiance: max {:.3} % (sun < 90°), {:.3} % (sun at the horizon)", 100.0 * max, 100.0 * horizon_max);
    // Issue 9's target: ≤ 1 % for every sun ≤ 90° (the sky part's SE is ≤ 0.3 % of the total).
    // Measured 0.59 % below the horizon sun and 0.80 % with the sun's centre on the horizon
    // since format 6 sums each order's irradiance over 4/3 of the gathering sphere's bands
    // (`irradiance_bands`): 6 bands over the hemisphere put a horizon sun's sky light 1.1 %
    // high (and, by cancelling the orders' −0.5 to −1 % in blue, the higher suns 0.4 %).
    assert!(max <= 0.01, "ground irradiance off by {:.2} %", 100.0 * max);
    assert!(horizon_max <= 0.01, "ground irradiance at a horizon sun off by {:.2} %", 100.0 * horizon_max);
}

fn small_multiple(atmosphere: &Atmosphere, method: MultipleMethod) -> Luts {
    let mut options = extreme_atmospheres::small_options(skylut::Precision::Half);
    options.multiple = MultipleOptions {
        method: Some(method),
        sizes: skylut::MultipleSizes { nu: 2, mu_s: 8, mu: 8, r: 4 },
        irradiance_sizes: skylut::IrradianceSizes { mu_s: 8, r: 4 },
        directions: 4,
        psi_size: 8,
    };
    skylut_baker::bake_cpu(atmosphere, &options).0
}

/// A vacuum scatters nothing, so it has no multiple scattering and no sky light; every extreme
/// atmosphere of the stability suite (100× density included) gives finite, non-negative tables;
/// both methods.
#[test]
fn vacuum_has_no_multiple_scattering_and_extreme_atmospheres_stay_finite() {
    for method in [MultipleMethod::Orders(3), MultipleMethod::Lut] {
        let luts = small_multiple(&extreme_atmospheres::vacuum(), method);
        let m = luts.multiple().unwrap();
        assert!(m.radiance.iter().chain(&m.irradiance).flatten().all(|&v| v == 0.0), "{method:?}: a vacuum has multiple scattering");
        for (name, atmosphere) in extreme_atmospheres::all() {
            let luts = small_multiple(&atmosphere, method);
            let m = luts.multiple().unwrap();
            assert!(m.radiance.iter().chain(&m.irradiance).flatten().all(|v| v.is_finite() && *v >= 0.0), "{method:?}: {name}");
        }
    }
    let luts = small_multiple(&extreme_atmospheres::dense(100.0), MultipleMethod::Orders(3));
    let m = luts.multiple().unwrap();
    assert!(m.radiance.iter().chain(&m.irradiance).flatten().all(|v| v.is_finite() && *v >= 0.0), "100× density");
    assert!(m.radiance.iter().flatten().any(|&v| v > 0.0), "100× density has no multiple scattering");
}
