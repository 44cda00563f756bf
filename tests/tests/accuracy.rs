//! LUT sampling against the float64 reference with the default bake, over the eval's query
//! set (the standard 2 000 queries, sun zeniths 0–102°, then the dense low-sun 1 200, sun
//! zeniths 80–102° with a third of the views within ±1° of the horizon), whose reference
//! answers are committed in `docs/accuracy/reference.csv` (`skylut eval` writes them; they are
//! recomputed here only if the file does not match the atmosphere or the query counts).
//! Each group of `skylut_baker::eval::group_errors` is checked on its own.
//!
//! Bounds and why:
//! - transmittance (view zenith ≤ 85°) within 2·10⁻⁴ relative: the optical-depth table is
//!   smooth there and its 256 × 64 texels, linear in μ and quadratic over the three nearest r
//!   rows, leave a measured 5·10⁻⁵; margin without hiding a broken mapping;
//! - day (sun zenith ≤ 80°) RMS ≤ 0.25 % — issue 8's target, "no worse than before" (format 1
//!   measured 0.246 % on the standard queries) — and p99 ≤ 1 %, the just-noticeable luminance
//!   step;
//! - day max ≤ 2 %: issue 8's target (format 5 measures 1.27 %, at the limb seen from high up);
//! - sunset (80–90°), horizon band included: issue 8's targets, RMS ≤ 1 %, p99 ≤ 3 %,
//!   max ≤ 5 % (format 5 measures 0.12 %, 0.55 %, 1.5 %; format 4: 0.25 %, 0.97 %, 4.2 %;
//!   format 3: 1.06 %, 5.1 %, 11.5 %);
//! - twilight (90–102°, reference ≥ 10⁻⁶): issue 8's targets, RMS ≤ 3 %, p99 ≤ 10 % (format 5
//!   measures 2.7 % and 5.4 %, its RMS made mostly by two rays at 50–63 %: a ground viewer
//!   looking 0.4° above the horizon away from a sun 0.7° down, and a 25 km viewer looking
//!   down past its own terminator; format 4: 3.1 %, 11.8 %; format 3: 32 %, 62 %).

use skylut::{Atmosphere, Precision};
use skylut_baker::accuracy::{lut_sample, relative_errors, ErrorStats};
use skylut_baker::eval::{group_errors, reference_set_read_only, LOW_SUN_QUERIES, STANDARD_QUERIES};
use skylut_baker::{bake_cpu, BakeOptions};
use std::path::Path;

#[test]
fn default_tables_match_the_reference_by_group() {
    let atmosphere = Atmosphere::earth();
    let cache = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/accuracy/reference.csv");
    // Read only: a stale cache is recomputed in memory (slow) rather than rewritten by a test.
    let (queries, reference) = reference_set_read_only(&atmosphere, STANDARD_QUERIES, LOW_SUN_QUERIES, &cache).expect("reference set");
    let options = BakeOptions { precision: Precision::Half, ..BakeOptions::default() };
    let (luts, _) = bake_cpu(&atmosphere, &options);

    let mut transmittance = Vec::new();
    for (q, want) in queries.iter().zip(&reference) {
        let got = lut_sample(&luts, q);
        for c in 0..3 {
            assert!(got.radiance[c].is_finite() && got.radiance[c] >= 0.0, "{q:?}: radiance {:?}", got.radiance);
            assert!(got.transmittance[c].is_finite() && (0.0..=1.0).contains(&got.transmittance[c]));
        }
        if q.view_zenith_deg <= 85.0 {
            transmittance.extend(relative_errors(got.transmittance, want.transmittance, 0.0));
        }
    }
    let t = ErrorStats::of(&transmittance);
    let e = group_errors(&luts, &queries, &reference);
    println!("transmittance, view zenith <= 85°: {t}");
    println!("day (sun <= 80°): {}", e.sky.all);
    println!("day horizon band: {}", e.horizon.all);
    println!("sunset (80–90°): {}", e.sunset.all);
    println!("sunset horizon band: {}", e.sunset_horizon.all);
    println!("twilight (90–102°, reference >= 1e-6): {}", e.twilight.all);
    assert!(t.max < 2e-4, "transmittance error {t}");
    assert!(e.sky.all.rms <= 0.0025 && e.sky.all.p99 <= 0.01 && e.sky.all.max <= 0.02, "day {}", e.sky.all);
    assert!(e.sunset.all.rms <= 0.01 && e.sunset.all.p99 <= 0.03 && e.sunset.all.max <= 0.05, "sunset {}", e.sunset.all);
    assert!(e.sunset_horizon.all.rms <= 0.01 && e.sunset_horizon.all.max <= 0.05, "sunset horizon band {}", e.sunset_horizon.all);
    assert!(e.twilight.all.rms <= 0.03 && e.twilight.all.p99 <= 0.10, "twilight {}", e.twilight.all);
}
