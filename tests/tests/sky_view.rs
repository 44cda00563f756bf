//! The per-frame sky-view path (runtime/src/sample/sky_view.rs, its CPU twin of the GPU pass) against
//! the float64 reference and against the 4D-table path, by day, at sunset and in twilight;
//! finite everywhere, space viewers included. (GPU vs this CPU twin: tests/tests/render_record.rs.)
//!
//! Metric: per view direction above the horizon (the reference has no ground term) and per
//! channel, |L − L_ref| / L_ref where L_ref > 10⁻⁴ of the case's largest L_ref; RMS and max
//! over a grid of view zenith × azimuth to the sun.

use rayon::prelude::*;
use skylut::glam::Vec3;
use skylut::Sky;
use skylut_baker::accuracy::{error_stats_above_peak, sky_view_case_views, ErrorStats, SKY_VIEW_CASES};
use skylut_baker::reference::{sky_sample, Samples};

/// The metric's floor: channels whose reference is above this fraction of the case's largest.
const PEAK_FRACTION: f64 = 1e-4;

/// Converged well below the errors measured here (~10⁻³ and up): the reference's own error at
/// these counts is ≲ 10⁻⁵ (tests/tests/reference.rs studies its convergence).
const SAMPLES: Samples = Samples { optical_depth: 1024, view: 256, sun: 128 };

/// (4D path, sky-view path) errors vs the reference for a viewer at `height` and the sun at
/// `sun_zenith_deg`, over the case's views (`skylut_baker::accuracy::sky_view_case_views`).
fn case(sky: &Sky, height: f32, sun_zenith_deg: f64) -> (ErrorStats, ErrorStats) {
    let a = sky.atmosphere();
    let sz = sun_zenith_deg.to_radians();
    let sun = Vec3::new(sz.sin() as f32, 0.0, sz.cos() as f32);
    let lut = sky.for_sun(height, sun);
    let pairs: Vec<_> = sky_view_case_views(a, height as f64, sun)
        .par_iter()
        .map(|&view| {
            let (mu, mu_s, nu) = (view.z as f64, sun.z as f64, view.as_dvec3().dot(sun.as_dvec3()));
            let reference = sky_sample(a, height as f64, mu, mu_s, nu, None, SAMPLES).radiance;
            let lut4d = sky.sky_radiance(height, view, sun).as_dvec3().to_array();
            let sky_view = lut.radiance(sky, view).as_dvec3().to_array();
            ((lut4d, reference), (sky_view, reference))
        })
        .collect();
    let (a4, sv): (Vec<_>, Vec<_>) = pairs.into_iter().unzip();
    (error_stats_above_peak(&a4, PEAK_FRACTION), error_stats_above_peak(&sv, PEAK_FRACTION))
}

#[test]
fn sky_view_vs_reference_and_the_4d_tables() {
    // The reference is single scattering: compare the single-scattering tables (the multiple
    // scattering is measured against the path tracer, tests/tests/multiple_scattering.rs).
    let mut luts = Sky::earth().luts().clone();
    luts.set_multiple(None);
    let sky = Sky::new(luts);
    println!("case                      | 4D rms   4D max   | sky-view rms  max");
    let mut results = Vec::new();
    for (name, height, sun_zenith) in SKY_VIEW_CASES {
        let (lut4d, sky_view) = case(&sky, height, sun_zenith);
        println!(
            "{name:25} | {:.2e} {:.2e} | {:.2e} {:.2e}",
            lut4d.rms, lut4d.max, sky_view.rms, sky_view.max
        );
        results.push((name, lut4d, sky_view));
    }
    // Measured, RMS / max: the former sky-view table (64 × 144 texels, horizon at v = ½,
    // 64-segment midpoint march, f16 texels) and the current one (64 × 288, horizon at v = ⅔,
    // 48-interval Simpson march, f16 value + residual), against the default 4D tables as
    // baked with 12 view nodes per piece (main 5b79141) and as committed now (10 nodes: the
    // 4D path loses 1.5–1.7× in RMS and up to 4× in max on these views, still 10⁻⁴-level):
    //                             | 4D, 12 nodes      | 4D, 10 nodes      | sky-view, before  | sky-view, now
    //   day, ground, sun 45°      | 1.25e-4 / 2.86e-4 | 1.91e-4 / 1.20e-3 | 4.27e-4 / 2.37e-3 | 5.31e-5 / 1.12e-4
    //   day, 5 km, sun 30°        | 1.45e-4 / 4.12e-4 | 1.76e-4 / 6.39e-4 | 4.05e-4 / 1.45e-3 | 5.71e-5 / 1.66e-4
    //   day, 5 km, sun 45°        | 1.54e-4 / 3.68e-4 | 1.87e-4 / 6.88e-4 | 3.9e-4 / 1.3e-3   | 5.69e-5 / 1.69e-4
    //   sunset, ground, sun 88°   | 3.20e-4 / 1.36e-3 | 5.35e-4 / 1.66e-3 | 1.06e-3 / 6.53e-3 | 1.24e-4 / 9.18e-4
    //   sunset, ground, sun 90°   | 2.30e-3 / 7.68e-3 | 2.96e-3 / 8.79e-3 | 4.06e-3 / 4.83e-2 | 5.58e-4 / 5.29e-3
    //   twilight, ground, sun 94° | 2.43e-2 / 4.19e-1 | 2.45e-2 / 4.16e-1 | 9.93e-3 / 1.18e-1 | 7.23e-3 / 1.19e-1
    // (baker/examples/sky_view_study.rs has where the error comes from and the curve behind the
    // size and the intervals.) The claims, asserted:
    let by_name = |n: &str| results.iter().find(|r| r.0.starts_with(n)).unwrap();
    // By day no worse than the 4D tables, RMS and max (the claim; measured 2.4–2.7×
    // better in RMS, 2.2–2.6× in max against the 12-node tables, 3.1–3.6× and 3.8–11× against
    // the committed ones; the absolute bounds below catch a regression short of
    // parity).
    for name in ["day, ground", "day, 5 km, sun 30", "day, 5 km, sun 45"] {
        let (_, lut4d, sky_view) = by_name(name);
        assert!(sky_view.rms <= lut4d.rms && sky_view.max <= lut4d.max, "{name}: sky-view rms {:.2e} max {:.2e} vs 4D {:.2e} {:.2e}", sky_view.rms, sky_view.max, lut4d.rms, lut4d.max);
    }
    // Better at sunset, RMS and max: measured 2.6× (88°) and 4.1× (90°) in RMS, 1.5× in max
    // at both (the max sits on the rows nearest the horizon, where the interpolation over the
    // table's 192 sky rows is coarsest). "Better" asserted as ≤ 0.8 of the 4D path's (measured
    // 0.24–0.39 in RMS, 0.67–0.69 in max), so that a tie does not count as better.
    for name in ["sunset, ground, sun 88", "sunset, ground, sun 90"] {
        let (_, lut4d, sky_view) = by_name(name);
        assert!(sky_view.rms <= 0.8 * lut4d.rms && sky_view.max <= 0.8 * lut4d.max, "{name}: sky-view rms {:.2e} max {:.2e} vs 4D {:.2e} {:.2e}", sky_view.rms, sky_view.max, lut4d.rms, lut4d.max);
    }
    // Better in twilight by at least 2× in RMS and max (measured 3.4× and 3.5×).
    let (_, lut4d, sky_view) = by_name("twilight");
    assert!(sky_view.rms < 0.5 * lut4d.rms && sky_view.max < 0.5 * lut4d.max, "twilight: sky-view not clearly better");
    // And absolute bounds, with ~2× margin over the measured values above.
    let bound = [(1e-4, 2.5e-4), (1.2e-4, 3.5e-4), (1.2e-4, 3.5e-4), (2.5e-4, 2e-3), (1.2e-3, 1.1e-2), (1.5e-2, 0.25)];
    for ((name, _, sky_view), (rms, max)) in results.iter().zip(bound) {
        assert!(sky_view.rms <= rms && sky_view.max <= max, "{name}: sky-view rms {:.2e} max {:.2e}", sky_view.rms, sky_view.max);
    }
}

#[test]
fn sky_view_is_finite_for_every_viewer() {
    let sky = Sky::earth();
    let small = [24, 16];
    // Every viewer and sun on a small table (16 rows: row 10 lies on the horizon, v = ⅔, a
    // grazing ray), and the default size for a ground, a top and two space viewers.
    let mut tables: Vec<(f32, f32, [u32; 2])> = Vec::new();
    for height in [0.0, 2.0, 10_000.0, 99_999.0, 100_000.0, 400_000.0, 1e7] {
        for sun_zenith in [0.0f32, 60.0, 89.9, 90.0, 96.0, 120.0, 180.0] {
            tables.push((height, sun_zenith, small));
        }
    }
    for height in [0.0, 100_000.0, 400_000.0, 1e7] {
        tables.push((height, 90.0, skylut::sky_view::SKY_VIEW_SIZE));
    }
    tables.par_iter().for_each(|&(height, sun_zenith, size)| {
        let s = sun_zenith.to_radians();
        let lut = skylut::sky_view::SkyViewLut::new(&sky, height, Vec3::new(s.sin(), 0.0, s.cos()), size);
        // Every stored f16 finite; every texel's value (value + residual quarters) ≥ 0
        // (a residual quarter alone is signed).
        for (i, t) in lut.texels().iter().enumerate() {
            assert!(t.iter().all(|v| v.is_finite()), "height {height}, sun {sun_zenith}°: texel {i} = {t:?}");
        }
        let [w, h] = lut.size();
        for (i, j) in (0..h).flat_map(|j| (0..w).map(move |i| (i, j))) {
            let parts = lut.parts(i, j);
            assert!(parts.iter().all(|p| p.is_finite() && p.min_element() >= 0.0), "height {height}, sun {sun_zenith}°: texel ({i}, {j}) = {parts:?}");
        }
        for view in [Vec3::Z, -Vec3::Z, Vec3::X, Vec3::new(0.3, -0.2, 0.01), Vec3::new(0.0, 1.0, -0.3)] {
            let l = lut.view_radiance(&sky, view);
            assert!(l.is_finite() && l.min_element() >= 0.0, "height {height}, sun {sun_zenith}°, view {view}: {l}");
        }
    });
}
