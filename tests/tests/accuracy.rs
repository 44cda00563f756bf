//! LUT sampling against the float64 reference with the default sizes, over the standard
//! query set of `skylut_baker::accuracy` (heights 0–100 km, view zeniths across the sphere
//! with 30 % within 1° of the horizon, sun zeniths 0–102°, all azimuths).
//!
//! Requirements (issue 2): transmittance within 10⁻³ relative for view zenith ≤ 85° — the
//! optical-depth table is smooth there and its 256 × 64 texels, linear in μ and quadratic over
//! the three nearest r rows (exact for τ linear in the height), leave a measured 5·10⁻⁵ (linear
//! in r left 9·10⁻⁴, from rows even in ρ while τ is ~linear in h ∝ ρ²); asserted at 2·10⁻⁴,
//! margin without hiding a broken mapping or a return to linear rows; and
//! sky radiance RMS relative error ≤ 1 % for sun zenith ≤ 90°, the accuracy at which a
//! tone-mapped sky shows no visible difference (≈ 1 % is the just-noticeable luminance step).

use skylut::{Atmosphere, Precision};
use skylut_baker::accuracy::{lut_sample, reference_samples, relative_errors, standard_queries, ErrorStats};
use skylut_baker::{bake_cpu, BakeOptions, Samples};

#[test]
fn default_tables_match_the_reference() {
    let atmosphere = Atmosphere::earth();
    let options = BakeOptions { precision: Precision::Half, ..BakeOptions::default() };
    let (luts, _) = bake_cpu(&atmosphere, &options);
    let queries = standard_queries(600, atmosphere.bottom_radius);
    let reference = reference_samples(&atmosphere, &queries, Samples::REFERENCE);

    let mut transmittance = Vec::new();
    let (mut day, mut horizon, mut twilight) = (Vec::new(), Vec::new(), Vec::new());
    let mut worst: Vec<(f64, String)> = Vec::new();
    for (q, want) in queries.iter().zip(&reference) {
        let got = lut_sample(&luts, q);
        for c in 0..3 {
            assert!(got.radiance[c].is_finite() && got.radiance[c] >= 0.0, "{q:?}: radiance {:?}", got.radiance);
            assert!(got.transmittance[c].is_finite() && (0.0..=1.0).contains(&got.transmittance[c]));
        }
        if q.view_zenith_deg <= 85.0 {
            transmittance.extend(relative_errors(got.transmittance, want.transmittance, 0.0));
        }
        let errors: Vec<f64> = relative_errors(got.radiance, want.radiance, 0.0).collect();
        if q.sun_zenith_deg <= 90.0 {
            day.extend(&errors);
            let e = errors.iter().fold(0.0f64, |m, e| m.max(*e));
            worst.push((e, format!("{q:?}: lut {:?} reference {:?}", got.radiance, want.radiance)));
            if (q.view_zenith_deg - q.horizon_zenith_deg(atmosphere.bottom_radius)).abs() <= 1.0 {
                horizon.extend(&errors);
            }
        } else {
            // Twilight: relative to the brightest channel of the reference sky for this query
            // would hide nothing here; report the plain relative error where the reference
            // is at least 10⁻⁶ W m⁻² sr⁻¹ nm⁻¹ (below that the sky is black to the eye).
            twilight.extend(relative_errors(got.radiance, want.radiance, 1e-6));
        }
    }
    let t = ErrorStats::of(&transmittance);
    let d = ErrorStats::of(&day);
    println!("transmittance, view zenith <= 85°: {t}");
    println!("radiance, sun zenith <= 90°: {d}");
    println!("radiance, horizon band (±1°), sun zenith <= 90°: {}", ErrorStats::of(&horizon));
    println!("radiance, twilight (sun zenith 90–102°, reference >= 1e-6): {}", ErrorStats::of(&twilight));
    worst.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (e, what) in worst.iter().take(5) {
        println!("  {:.2} % at {what}", 100.0 * e);
    }
    assert!(t.max < 2e-4, "transmittance error {t}");
    assert!(d.rms <= 0.01, "radiance error {d}");
}
