//! Checks of the float64 reference integrator (`skylut_baker::reference`) against closed forms
//! and against itself at doubled sample counts. Every LUT error is measured against this
//! integrator, so it has to be right on its own terms first.
//!
//! Each tolerance is derived in a comment next to it, from the physics (asymptotic-series
//! remainders, truncation of the atmosphere at its top, optically-thin corrections) or from
//! the numerics (Simpson's error term for the node mapping t = t* ± L·x² the integrator uses).
//!
//! Quadrature error used below: composite Simpson with n intervals on [0, 1] has error
//! h⁴/180·max|g⁗| (h = 1/n). A vertical exponential layer of scale height H over a length L
//! becomes, in x, g(x) = 2Lx·e^{−a x²} with a = L/H, whose integral is ≈ L/a; with
//! y = √a·x, g⁗ = 2L·a^{3/2}·p(y) where max|p| = max|(y e^{−y²})⁗| ≈ 16.4, so the relative
//! error is ≤ h⁴/180 · 2·16.4·a^{5/2}:  ≈ 4·10⁻¹¹ for a = 83 (Mie over 100 km) at n = 4096,
//! ≈ 4·10⁻¹³ for a = 12.5 (Rayleigh), and ≈ 10⁻⁸ for a = 83 at n = 1024.
//!
//! Run with `--nocapture` to see the measured numbers.

use rayon::prelude::*;
use skylut::geometry::{distance_to_top, horizon_mu, view_sun_cosine};
use skylut::{Atmosphere, DensityProfile};
use skylut_baker::reference::{
    optical_depth, optical_depth_to_top, ray_length, single_scattering, single_scattering_reference, sun_transmittance, sun_visible_fraction,
    transmittance,
};
use skylut_baker::Samples;

const N_OD: u32 = Samples::REFERENCE.optical_depth;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Earth with Rayleigh only (Mie and ozone switched off).
fn rayleigh_only() -> Atmosphere {
    Atmosphere { mie_enabled: false, ozone_enabled: false, ..Atmosphere::earth() }
}

/// Earth with Mie only (Rayleigh coefficients zeroed, ozone off).
fn mie_only() -> Atmosphere {
    Atmosphere { rayleigh_scattering: [0.0; 3], ozone_enabled: false, ..Atmosphere::earth() }
}

/// Earth with the ozone tent only.
fn ozone_only() -> Atmosphere {
    Atmosphere { rayleigh_scattering: [0.0; 3], mie_enabled: false, ..Atmosphere::earth() }
}

fn scale_height(profile: &DensityProfile) -> f64 {
    match *profile {
        DensityProfile::Exponential { scale_height } => scale_height,
        ref other => panic!("expected an exponential profile, got {other:?}"),
    }
}

/// β·∫_{h0}^{h1} e^{−h/H} dh = β·H·e^{−h0/H}·(1 − e^{−(h1−h0)/H}), written with expm1 so that
/// the closed form itself carries no cancellation.
fn exponential_column(beta: f64, h: f64, h0: f64, h1: f64) -> f64 {
    -beta * h * (-h0 / h).exp() * (-(h1 - h0) / h).exp_m1()
}

// ---------------------------------------------------------------------------------------------
// 1. Vertical optical depth of an exponential layer.
// ---------------------------------------------------------------------------------------------

/// (h0, h1) pairs in metres, including the full column 0 → top (100 km).
const VERTICAL_PAIRS: [(f64, f64); 7] = [
    (0.0, 100_000.0),
    (0.0, 1_000.0),
    (0.0, 10_000.0),
    (5_000.0, 30_000.0),
    (20_000.0, 100_000.0),
    (50_000.0, 99_000.0),
    (99_000.0, 100_000.0),
];

fn check_vertical_exponential(atmosphere: &Atmosphere, beta: [f64; 3], h: f64, label: &str) {
    let bottom = atmosphere.bottom_radius;
    // Tolerance: the integrand e^{−h/H} is smooth (analytic) along a vertical ray, and every
    // pair has a = (h1 − h0)/H ≤ 83, so Simpson at 4096 intervals is within 4·10⁻¹¹ relative
    // (module doc); the altitudes along a vertical ray are exact to ~10⁻¹¹ m (≪ H·10⁻⁹), and
    // summing ~4000 positive terms loses ≲ 10⁻¹³. 10⁻⁹ leaves a 25× margin over the bound,
    // while a wrong scale height, a missing Jacobian or a dropped end node is off by ≥ 10⁻⁴.
    let tolerance = 1e-9;
    let mut worst = 0.0f64;
    for &(h0, h1) in &VERTICAL_PAIRS {
        let expected: [f64; 3] = std::array::from_fn(|c| exponential_column(beta[c], h, h0, h1));
        let up = optical_depth(atmosphere, bottom + h0, 1.0, h1 - h0, N_OD);
        // The same segment walked straight down from h1 (μ = −1): the lowest point is now the
        // far end, so this exercises the integrator's other piece.
        let down = optical_depth(atmosphere, bottom + h1, -1.0, h1 - h0, N_OD);
        for c in 0..3 {
            if expected[c] == 0.0 {
                assert_eq!((up[c], down[c]), (0.0, 0.0));
                continue;
            }
            let (e_up, e_down) = (rel(up[c], expected[c]), rel(down[c], expected[c]));
            worst = worst.max(e_up).max(e_down);
            assert!(e_up < tolerance, "{label} up {h0}..{h1} m channel {c}: {} vs {} (rel {e_up:e})", up[c], expected[c]);
            assert!(
                e_down < tolerance,
                "{label} down {h1}..{h0} m channel {c}: {} vs {} (rel {e_down:e})",
                down[c],
                expected[c]
            );
        }
    }
    // The whole column through `optical_depth_to_top`, the function the tables use.
    let expected: [f64; 3] = std::array::from_fn(|c| exponential_column(beta[c], h, 0.0, 100_000.0));
    let to_top = optical_depth_to_top(atmosphere, bottom, 1.0, N_OD);
    for c in 0..3 {
        if expected[c] > 0.0 {
            assert!(rel(to_top[c], expected[c]) < tolerance, "{label} to top channel {c}: {} vs {}", to_top[c], expected[c]);
        }
    }
    println!("{label}: worst relative error of the vertical optical depth {worst:.3e}");
}

#[test]
fn vertical_optical_depth_of_rayleigh_layer() {
    let a = rayleigh_only();
    check_vertical_exponential(&a, a.rayleigh_scattering, scale_height(&a.rayleigh_density), "Rayleigh");
}

#[test]
fn vertical_optical_depth_of_mie_layer() {
    let a = mie_only();
    check_vertical_exponential(&a, a.mie_extinction, scale_height(&a.mie_density), "Mie");
}

/// Simpson's error bound for the ozone tent on a vertical ray from the ground, relative to
/// nothing (an absolute optical depth per unit β): see `vertical_optical_depth_of_ozone_tent`.
fn tent_kink_bound(bottom: f64, peak: f64, top: f64, length: f64, n: u32) -> f64 {
    // In x (t = L·x²) the integrand is g(x) = β·2Lx·ρ(Lx²): a cubic in x on each linear piece
    // of the tent, which Simpson integrates exactly. The only error comes from the kinks at
    // h_k ∈ {bottom, peak, top}, where g′ jumps by Δ_k = β·4L·h_k·|Δρ′_k|. A kink of slope jump
    // Δ inside a Simpson panel of two intervals of width h costs at most Δ·h²/6 (the error of
    // Simpson on Δ·(x − x_k)₊, worst with the kink on the middle node).
    let up = 1.0 / (peak - bottom);
    let down = 1.0 / (top - peak);
    let h = 1.0 / n as f64;
    let jumps = bottom * up + peak * (up + down) + top * down;
    4.0 * length * jumps * h * h / 6.0
}

#[test]
fn vertical_optical_depth_of_ozone_tent() {
    let a = ozone_only();
    let DensityProfile::Tent { bottom, peak, top } = a.absorption_density else { panic!("earth ozone is a tent") };
    let length = a.top_radius - a.bottom_radius;
    // The tent lies wholly below the top (40 km < 100 km): its column is its area (top − bottom)/2.
    let area = (top - bottom) / 2.0;
    // Tolerance: 4·L·Σ h_k|Δρ′_k|·h²/6 = 0.026 m per unit β at n = 4096, i.e. 1.8·10⁻⁶ of the
    // 15 km column (the tent's kinks make the quadrature O(h²), not O(h⁴)); plus 10⁻¹² for
    // rounding.
    let bound = tent_kink_bound(bottom, peak, top, length, N_OD);
    let tau = optical_depth_to_top(&a, a.bottom_radius, 1.0, N_OD);
    let mut worst = 0.0f64;
    for c in 0..3 {
        let expected = a.absorption_extinction[c] * area;
        let error = (tau[c] - expected).abs();
        let allowed = a.absorption_extinction[c] * bound + 1e-12 * expected;
        worst = worst.max(error / expected);
        assert!(error <= allowed, "ozone channel {c}: {} vs {expected} (error {error:e}, bound {allowed:e})", tau[c]);
    }
    println!("ozone tent: worst relative error {worst:.3e} (Simpson kink bound {:.3e})", bound / area);
}

// ---------------------------------------------------------------------------------------------
// 2. Horizontal ray from the ground: the grazing Chapman function.
// ---------------------------------------------------------------------------------------------

/// The one-way column density ∫₀^∞ e^{−(√(R²+t²)−R)/H} dt of a ray leaving the tangent point
/// (the ground, μ = 0) horizontally. With t = R·sinh u it is exactly R·e^{x}·K₁(x), x = R/H
/// (the grazing Chapman function Ch(x, 90°) = x·e^{x}·K₁(x)), whose asymptotic series is
/// H·√(πx/2)·(1 + 3/(8x) − 15/(128x²) + …) (Hankel's series of K₁, with 4ν² = 4: the
/// coefficients are (4ν²−1)/8 = 3/8 and (4ν²−1)(4ν²−9)/128 = −15/128). Laplace's method
/// confirms the first correction: √(1+s²) − 1 = s²/2 − s⁴/8 + …, and x·⟨s⁴⟩/8 = 3/(8x).
fn chapman_two_terms(h: f64, x: f64) -> f64 {
    h * (std::f64::consts::PI * x / 2.0).sqrt() * (1.0 + 3.0 / (8.0 * x))
}

/// Checks β·(two-term grazing Chapman) against the integrator and returns the relative error.
fn check_horizontal(atmosphere: &Atmosphere, beta: f64, h: f64, channel: usize, label: &str) -> f64 {
    let (bottom, top) = (atmosphere.bottom_radius, atmosphere.top_radius);
    let x = bottom / h;
    let tau = optical_depth_to_top(atmosphere, bottom, 0.0, N_OD)[channel];
    let expected = beta * chapman_two_terms(h, x);
    let error = rel(tau, expected);
    // Tolerance, from the physics:
    //  * the series remainder after two terms is bounded by the first omitted term,
    //    15/(128x²) (DLMF 10.40(ii): for real x and ν = 1 the remainder after n ≥ ν − ½ terms
    //    is bounded by the next term);
    //  * the atmosphere stops at `top`: h(t) is convex with h′(t) = t/r, so the missing tail is
    //    at most e^{−(top−R)/H}·H·top/L (L = √(top² − R²) the ray length), relative to the
    //    leading term H√(πx/2);
    //  * 10⁻⁸ for the quadrature and rounding (the integrand x·e^{−a x⁴}, a ≤ 84, is smooth;
    //    cf. the ≤ 4·10⁻¹¹ Simpson bound of the vertical case).
    let length = ((top - bottom) * (top + bottom)).sqrt();
    let leading = (std::f64::consts::PI * x / 2.0).sqrt();
    let series = 15.0 / (128.0 * x * x);
    let truncation = (-(top - bottom) / h).exp() * top / length / leading;
    let tolerance = series + truncation + 1e-8;
    println!(
        "{label}: x = R/H = {x:.1}, τ = {tau:.9e}, two-term Chapman {expected:.9e}, rel {error:.3e} \
         (bound {tolerance:.3e}: series {series:.1e} + truncation {truncation:.1e})"
    );
    // The requirement, 0.1 %, is far looser than the bound; assert both.
    assert!(error < 1e-3, "{label}: {tau} vs {expected} (rel {error:e}) misses 0.1 %");
    assert!(error < tolerance, "{label}: {tau} vs {expected} (rel {error:e} > {tolerance:e})");
    error
}

#[test]
fn horizontal_optical_depth_of_rayleigh_layer_is_grazing_chapman() {
    let a = rayleigh_only();
    let h = scale_height(&a.rayleigh_density);
    for c in 0..3 {
        check_horizontal(&a, a.rayleigh_scattering[c], h, c, &format!("Rayleigh horizontal, channel {c}"));
    }
}

#[test]
fn horizontal_optical_depth_of_mie_layer_is_grazing_chapman() {
    let a = mie_only();
    let h = scale_height(&a.mie_density);
    check_horizontal(&a, a.mie_extinction[1], h, 1, "Mie horizontal");
}

#[test]
fn horizontal_optical_depth_on_small_planet_needs_curvature_correction() {
    // R = 1000 km, H = 8 km: x = 125, where the 3/(8x) = 0.3 % correction exceeds the 0.1 %
    // requirement, so the test can tell the right coefficient from a missing or wrong one.
    let a = Atmosphere { bottom_radius: 1.0e6, top_radius: 1.1e6, ..rayleigh_only() };
    let h = scale_height(&a.rayleigh_density);
    let x = a.bottom_radius / h;
    let beta = a.rayleigh_scattering[1];
    check_horizontal(&a, beta, h, 1, "small planet horizontal");
    let tau = optical_depth_to_top(&a, a.bottom_radius, 0.0, N_OD)[1];
    let flat = beta * h * (std::f64::consts::PI * x / 2.0).sqrt();
    let one_eighth = flat * (1.0 + 1.0 / (8.0 * x));
    println!(
        "small planet: without the correction rel {:.3e}, with 1 + 1/(8x) rel {:.3e}",
        rel(tau, flat),
        rel(tau, one_eighth)
    );
    assert!(rel(tau, flat) > 1e-3, "the leading term alone should miss by > 0.1 % at x = {x}");
    assert!(rel(tau, one_eighth) > 1e-3, "a 1/(8x) correction should miss by > 0.1 % at x = {x}");
}

// ---------------------------------------------------------------------------------------------
// 3. Zenith transmittance at sea level.
// ---------------------------------------------------------------------------------------------

#[test]
fn zenith_transmittance_at_sea_level() {
    let a = Atmosphere::earth();
    let (r, length) = (a.bottom_radius, a.top_radius - a.bottom_radius);
    let DensityProfile::Tent { bottom, peak, top } = a.absorption_density else { panic!("earth ozone is a tent") };
    let (h_r, h_m) = (scale_height(&a.rayleigh_density), scale_height(&a.mie_density));
    let d = distance_to_top(r, 1.0, a.top_radius);
    assert!((d - length).abs() < 1e-6);
    let kink = tent_kink_bound(bottom, peak, top, length, N_OD);
    let t = transmittance(&a, r, 1.0, d, N_OD);
    // The sun at the zenith is wholly above the horizon: its transmittance is the same number.
    let t_sun = sun_transmittance(&a, r, 1.0, N_OD);
    let mut worst = 0.0f64;
    for c in 0..3 {
        // Rayleigh and Mie columns truncated at 100 km (the factors 1 − e^{−100/8} and
        // 1 − e^{−100/1.2}), and the whole ozone tent, of area (40 − 10)/2 km = 15 km.
        let tau = exponential_column(a.rayleigh_scattering[c], h_r, 0.0, length)
            + exponential_column(a.mie_extinction[c], h_m, 0.0, length)
            + a.absorption_extinction[c] * (top - bottom) / 2.0;
        let expected = (-tau).exp();
        // Tolerance: T = e^{−τ}, so a relative error of T is the absolute error of τ: the
        // ozone tent's kink bound (β_O·0.026 m ≤ 5·10⁻⁸), plus 10⁻⁹·τ for the smooth
        // exponential parts (Simpson bound 4·10⁻¹¹, see the module doc). Well inside the
        // required 10⁻⁶.
        let tolerance = a.absorption_extinction[c] * kink + 1e-9 * tau;
        assert!(tolerance < 1e-6);
        let error = rel(t[c], expected);
        worst = worst.max(error);
        assert!(error < tolerance, "channel {c}: T = {} vs e^-τ = {expected} (rel {error:e} > {tolerance:e})", t[c]);
        assert!(rel(t_sun[c], expected) < tolerance, "sun channel {c}: {} vs {expected}", t_sun[c]);
    }
    println!("zenith transmittance {t:?}: worst relative error {worst:.3e}");
}

// ---------------------------------------------------------------------------------------------
// 4. Convergence of the reference sample counts.
// ---------------------------------------------------------------------------------------------

const HEIGHTS: [f64; 5] = [0.0, 1_000.0, 10_000.0, 50_000.0, 99_000.0];
const VIEW_ZENITHS_DEG: [f64; 7] = [0.0, 60.0, 89.0, 90.0, 91.0, 120.0, 180.0];
const AZIMUTHS_DEG: [f64; 3] = [0.0, 90.0, 180.0];

#[derive(Clone, Copy, Debug)]
struct Query {
    height: f64,
    view_zenith_deg: f64,
    sun_zenith_deg: f64,
    azimuth_deg: f64,
}

/// Every height × every view zenith (35 queries), the sun zenith and azimuth cycling so that
/// each height sees every sun zenith and each view zenith several azimuths.
fn queries(sun_zeniths_deg: &[f64]) -> Vec<Query> {
    let mut out = Vec::new();
    for (i, &height) in HEIGHTS.iter().enumerate() {
        for (j, &view_zenith_deg) in VIEW_ZENITHS_DEG.iter().enumerate() {
            out.push(Query {
                height,
                view_zenith_deg,
                sun_zenith_deg: sun_zeniths_deg[(i + j) % sun_zeniths_deg.len()],
                azimuth_deg: AZIMUTHS_DEG[(i + 2 * j) % AZIMUTHS_DEG.len()],
            });
        }
    }
    out
}

/// Values this small (W m⁻² nm⁻¹) are left out of relative comparisons: they are rays of
/// (near) zero length, e.g. looking down from the ground.
const NEGLIGIBLE: f64 = 1e-12;

/// Largest relative change, over channels and Rayleigh/Mie, between the reference counts and
/// the doubled counts, for one query (None when every value is negligible).
fn single_scattering_change(a: &Atmosphere, q: &Query) -> Option<f64> {
    let r = a.bottom_radius + q.height;
    let mu = q.view_zenith_deg.to_radians().cos();
    let mu_s = q.sun_zenith_deg.to_radians().cos();
    let nu = view_sun_cosine(mu, mu_s, q.azimuth_deg.to_radians());
    let d = ray_length(a, r, mu);
    let (r1, m1) = single_scattering_reference(a, r, mu, mu_s, nu, d, Samples::REFERENCE);
    let (r2, m2) = single_scattering_reference(a, r, mu, mu_s, nu, d, Samples::REFERENCE.doubled());
    let mut worst: Option<f64> = None;
    for (x, y) in r1.iter().chain(&m1).zip(r2.iter().chain(&m2)) {
        if x.abs().max(y.abs()) > NEGLIGIBLE {
            let change = rel(*x, *y);
            worst = Some(worst.map_or(change, |w| w.max(change)));
        }
    }
    worst
}

/// Runs the queries in parallel, prints each change and returns (query, change) sorted worst first.
fn convergence_report(a: &Atmosphere, qs: &[Query], label: &str) -> Vec<(Query, f64)> {
    let mut results: Vec<(Query, f64)> =
        qs.par_iter().filter_map(|q| single_scattering_change(a, q).map(|c| (*q, c))).collect();
    results.sort_by(|x, y| y.1.total_cmp(&x.1));
    for (q, c) in &results {
        println!(
            "{label}: h = {:>6} m, view {:>5}°, sun {:>5}°, azimuth {:>5}°: relative change {c:.3e}",
            q.height, q.view_zenith_deg, q.sun_zenith_deg, q.azimuth_deg
        );
    }
    if let Some((q, c)) = results.first() {
        println!("{label}: worst relative change {c:.3e} at {q:?} ({} queries compared)", results.len());
    }
    results
}

#[test]
fn single_scattering_reference_is_converged_by_day() {
    // Tolerance: the Samples::REFERENCE contract ("doubling changes results by < 10⁻⁶
    // relative"), which is what lets the reference measure LUT errors down to ~10⁻⁵.
    let a = Atmosphere::earth();
    let results = convergence_report(&a, &queries(&[0.0, 45.0, 80.0, 89.0]), "day");
    assert!(results.len() >= 25, "too few non-negligible queries: {}", results.len());
    let failing: Vec<_> = results.iter().filter(|(_, c)| *c >= 1e-6).collect();
    assert!(failing.is_empty(), "not converged to 1e-6 when doubling the samples: {failing:?}");
}

#[test]
fn single_scattering_reference_convergence_in_twilight() {
    // Twilight (sun zenith > 90°): the view ray crosses the planet's shadow, where the sun's
    // visible fraction is a smoothstep a few 10⁻³ wide in μs, only C¹ at its edges, and the
    // sun rays graze the ground and cross the ozone tent's kinks. `single_scattering_reference`
    // splits view rays at the shadow edges and view and sun rays at the kinks, so each piece is
    // smooth and Simpson's O(h⁴) rate holds: twilight is held to the same 10⁻⁶ contract
    // (measured ≤ 1.2·10⁻⁷).
    let a = Atmosphere::earth();
    let results = convergence_report(&a, &queries(&[90.0, 92.0, 96.0, 100.0]), "twilight");
    assert!(!results.is_empty());
    let failing: Vec<_> = results.iter().filter(|(_, c)| *c >= 1e-6).collect();
    assert!(failing.is_empty(), "twilight not converged to 1e-6: {failing:?}");
}

#[test]
fn optical_depth_reference_is_converged() {
    // Tolerance: the same < 10⁻⁶ contract for the optical-depth count. Rays that do not hit
    // the ground go to the top (`optical_depth_to_top`); ground-hitting rays stop at the ground.
    let a = Atmosphere::earth();
    let mut rays = Vec::new();
    for &height in &HEIGHTS {
        for &zenith in &VIEW_ZENITHS_DEG {
            rays.push((height, zenith));
        }
    }
    let mut results: Vec<((f64, f64), f64)> = rays
        .par_iter()
        .filter_map(|&(height, zenith)| {
            let r = a.bottom_radius + height;
            let mu = f64::to_radians(zenith).cos();
            let (t1, t2) = if mu >= horizon_mu(r, a.bottom_radius) {
                (optical_depth_to_top(&a, r, mu, N_OD), optical_depth_to_top(&a, r, mu, 2 * N_OD))
            } else {
                let d = ray_length(&a, r, mu);
                (optical_depth(&a, r, mu, d, N_OD), optical_depth(&a, r, mu, d, 2 * N_OD))
            };
            (0..3)
                .filter(|&c| t1[c].max(t2[c]) > NEGLIGIBLE)
                .map(|c| rel(t1[c], t2[c]))
                .reduce(f64::max)
                .map(|change| ((height, zenith), change))
        })
        .collect();
    results.sort_by(|x, y| y.1.total_cmp(&x.1));
    for ((height, zenith), change) in &results {
        println!("optical depth: h = {height:>6} m, view {zenith:>5}°: relative change {change:.3e}");
    }
    let ((height, zenith), worst) = results[0];
    println!("optical depth: worst relative change {worst:.3e} at h = {height} m, view {zenith}°");
    let failing: Vec<_> = results.iter().filter(|(_, c)| *c >= 1e-6).collect();
    assert!(failing.is_empty(), "optical depth not converged to 1e-6: {failing:?}");
}

// ---------------------------------------------------------------------------------------------
// 5. Optically thin single scattering.
// ---------------------------------------------------------------------------------------------

#[test]
fn single_scattering_optically_thin_zenith() {
    // Every coefficient scaled by 10⁻⁶ and the sun unattenuated: inscatter from the ground
    // looking up with the sun at the zenith is E·β·∫₀^{100 km} e^{−τ(t)}·ρ(t) dt, and with
    // τ ≤ τ_column ~ 3·10⁻⁷ this is E·β·H·(1 − e^{−100 km/H})·(1 − O(τ)).
    let earth = Atmosphere::earth();
    let k = 1e-6;
    let a = Atmosphere {
        rayleigh_scattering: earth.rayleigh_scattering.map(|b| b * k),
        mie_scattering: earth.mie_scattering.map(|b| b * k),
        mie_extinction: earth.mie_extinction.map(|b| b * k),
        absorption_extinction: earth.absorption_extinction.map(|b| b * k),
        sun_attenuation: false,
        ..earth
    };
    let (r, length) = (a.bottom_radius, a.top_radius - a.bottom_radius);
    let (h_r, h_m) = (scale_height(&a.rayleigh_density), scale_height(&a.mie_density));
    let (rayleigh, mie) = single_scattering(&a, r, 1.0, 1.0, 1.0, length, Samples::REFERENCE);
    let column = optical_depth_to_top(&a, r, 1.0, N_OD);
    let mut worst = 0.0f64;
    for c in 0..3 {
        let e = a.solar_irradiance[c];
        let expected_r = e * exponential_column(a.rayleigh_scattering[c], h_r, 0.0, length);
        let expected_m = e * exponential_column(a.mie_scattering[c], h_m, 0.0, length);
        // Tolerance: e^{−τ(t)} ∈ [1 − τ_column, 1], so the ratio to the closed form lies in
        // [1 − τ_column, 1] up to the quadrature error; at 1024 view intervals Simpson is within
        // 10⁻¹⁰ (Rayleigh) and 10⁻⁸ (Mie, a = 83) relative (module doc), so 2·10⁻⁸ of slack.
        // τ_column ≤ 3·10⁻⁷, inside the 10⁻⁵ the issue asks for.
        let slack = 2e-8;
        assert!(column[c] + slack < 1e-5);
        for (got, expected, what) in [(rayleigh[c], expected_r, "Rayleigh"), (mie[c], expected_m, "Mie")] {
            let ratio = got / expected;
            worst = worst.max((ratio - 1.0).abs());
            assert!(
                ratio <= 1.0 + slack && ratio >= 1.0 - column[c] - slack,
                "{what} channel {c}: {got:e} vs {expected:e} (ratio − 1 = {:e}, τ_column = {:e})",
                ratio - 1.0,
                column[c]
            );
        }
    }
    println!("optically thin inscatter: worst |ratio − 1| {worst:.3e} (column τ {column:?})");
}

// ---------------------------------------------------------------------------------------------
// 6. Visible fraction of the sun disk.
// ---------------------------------------------------------------------------------------------

const FRACTION_HEIGHTS: [f64; 4] = [0.0, 1_000.0, 10_000.0, 100_000.0];

#[test]
fn sun_visible_fraction_well_above_and_below_horizon() {
    let a = Atmosphere::earth();
    let alpha = a.sun_angular_radius;
    for &height in &FRACTION_HEIGHTS {
        let r = a.bottom_radius + height;
        // The geometric horizon's zenith angle there: θ_h = acos(horizon cosine) ≥ 90°.
        let theta_h = horizon_mu(r, a.bottom_radius).acos();
        // A disk of angular radius α whose centre is 2α above (below) the horizon is wholly
        // visible (hidden): exactly 1 (0), not merely close.
        for theta in [0.0, 0.5, 1.0, theta_h - 0.1, theta_h - 2.0 * alpha] {
            assert_eq!(sun_visible_fraction(&a, r, theta.cos()), 1.0, "h = {height}, sun zenith {theta} rad");
        }
        for theta in [theta_h + 2.0 * alpha, theta_h + 0.1, 2.5, std::f64::consts::PI] {
            assert_eq!(sun_visible_fraction(&a, r, theta.cos()), 0.0, "h = {height}, sun zenith {theta} rad");
        }
    }
}

#[test]
fn sun_visible_fraction_is_half_at_geometric_horizon() {
    // With its centre on the geometric horizon, half of the disk is above it (by symmetry).
    let a = Atmosphere::earth();
    for &height in &FRACTION_HEIGHTS {
        let r = a.bottom_radius + height;
        let mu_h = horizon_mu(r, a.bottom_radius);
        assert_eq!(sun_visible_fraction(&a, r, mu_h), 0.5, "h = {height}");
    }
}

#[test]
fn sun_visible_fraction_is_monotone_and_symmetric_across_horizon() {
    let a = Atmosphere::earth();
    let alpha = a.sun_angular_radius;
    let steps = 400;
    for &height in &FRACTION_HEIGHTS {
        let r = a.bottom_radius + height;
        let theta_h = horizon_mu(r, a.bottom_radius).acos();
        let mut previous = 0.0;
        for i in 0..=steps {
            // Sun zenith from θ_h + 1.5α (hidden) to θ_h − 1.5α (visible): μs increases.
            let theta = theta_h + 1.5 * alpha * (1.0 - 2.0 * i as f64 / steps as f64);
            let f = sun_visible_fraction(&a, r, theta.cos());
            assert!((0.0..=1.0).contains(&f), "h = {height}: fraction {f}");
            assert!(f >= previous, "h = {height}: fraction fell from {previous} to {f} at sun zenith {theta}");
            // Strictly rising while the disk straddles the horizon (centre within ±0.9α).
            let offset = (theta - theta_h).abs();
            if i > 0 && offset < 0.9 * alpha {
                assert!(f > previous, "h = {height}: fraction flat at {f} inside the disk crossing");
            }
            previous = f;
        }
        assert_eq!(previous, 1.0);
        // The part of the disk above the horizon with its centre δ above it equals the part below
        // with its centre δ below: f(μh + δ) + f(μh − δ) = 1 in the horizon cosine offset.
        let mu_h = horizon_mu(r, a.bottom_radius);
        for k in 1..10 {
            let delta = alpha * (a.bottom_radius / r) * k as f64 / 10.0;
            let sum = sun_visible_fraction(&a, r, mu_h + delta) + sun_visible_fraction(&a, r, mu_h - delta);
            assert!((sum - 1.0).abs() < 1e-12, "h = {height}, δ = {delta}: f(+δ) + f(−δ) = {sum}");
        }
    }
}
