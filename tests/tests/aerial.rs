//! Aerial perspective (`skylut::aerial`): the exact limits of the seed paper's eq. 9 in the
//! Paper and Exponential modes, the Exponential mode's closed-form optical depth, vacuum and
//! bad inputs, continuity across the horizon in Lut mode, and the accuracy of every mode
//! against the float64 reference over distances 10 m – 200 km (the table in `docs/AERIAL.md`
//! comes from `accuracy_against_the_reference`, run with `--nocapture`).

use rayon::prelude::*;
use skylut::aerial::{aerial_perspective, AerialError, AerialMode, AerialPerspective};
use skylut::geometry::{horizon_mu, view_sun_cosine};
use skylut::phase::{mie_phase, rayleigh_phase};
use skylut::{Atmosphere, LutSizes, Luts, Precision};
use skylut_baker::accuracy::{relative_errors, ErrorStats};
use skylut_baker::reference::sky_sample;
use skylut_baker::{bake_cpu, BakeOptions, Samples};
use std::path::Path;

/// A small bake: enough for tests whose answers do not depend on the tables' resolution.
fn small_luts(atmosphere: &Atmosphere) -> Luts {
    let options = BakeOptions {
        sizes: LutSizes { optical_depth_mu: 32, optical_depth_r: 8, inscatter_nu: 2, inscatter_mu_s: 8, inscatter_mu: 16, inscatter_r: 4 },
        precision: Precision::Float,
        samples: Samples { optical_depth: 64, view: 16, sun: 16 },
        ..BakeOptions::default()
    };
    bake_cpu(atmosphere, &options).0
}

/// The default Earth tables' single scattering: the committed `runtime/luts/earth` (the default
/// bake) without its multiple-scattering tables — the reference segment integral is single
/// scattering (the multiple scattering is measured against the path tracer in
/// `multiple_scattering.rs`) — else a fresh single-scattering bake.
fn earth_luts() -> Luts {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../runtime/luts/earth");
    match skylut::load_luts(&dir) {
        Ok(mut luts) if luts.atmosphere == Atmosphere::earth() && luts.sizes == LutSizes::default() => {
            luts.multiple = None;
            luts
        }
        other => {
            println!("runtime/luts/earth unusable ({:?}); baking the default tables on the CPU", other.err());
            bake_cpu(&Atmosphere::earth(), &BakeOptions::default()).0
        }
    }
}

/// Every coefficient of `a` times `k`: an atmosphere so dense that a horizontal ray through it
/// is opaque (β·d ≥ 5000 over the horizontal ray from the viewer to the top), where eq. 9's S → ∞ limit
/// is reached inside the atmosphere.
fn dense(a: Atmosphere, k: f64) -> Atmosphere {
    let scale = |v: [f64; 3]| v.map(|x| x * k);
    Atmosphere {
        rayleigh_scattering: scale(a.rayleigh_scattering),
        mie_scattering: scale(a.mie_scattering),
        mie_extinction: scale(a.mie_extinction),
        absorption_extinction: scale(a.absorption_extinction),
        ..a
    }
}

fn vacuum() -> Atmosphere {
    Atmosphere {
        rayleigh_scattering: [0.0; 3],
        mie_scattering: [0.0; 3],
        mie_extinction: [0.0; 3],
        absorption_extinction: [0.0; 3],
        ..Atmosphere::earth()
    }
}

fn cosines(view_zenith_deg: f64, sun_zenith_deg: f64, azimuth_deg: f64) -> (f64, f64, f64) {
    let mu = view_zenith_deg.to_radians().cos();
    let mu_s = sun_zenith_deg.to_radians().cos();
    (mu, mu_s, view_sun_cosine(mu, mu_s, azimuth_deg.to_radians()))
}

fn assert_sane(what: &str, ap: &AerialPerspective) {
    for c in 0..3 {
        assert!(ap.inscatter[c].is_finite() && ap.inscatter[c] >= 0.0, "{what}: inscatter {:?}", ap.inscatter);
        assert!(
            ap.transmittance[c].is_finite() && (0.0..=1.0).contains(&ap.transmittance[c]),
            "{what}: transmittance {:?}",
            ap.transmittance
        );
    }
}

/// Relative difference, with both sides 0 counting as equal.
fn relative(a: f64, b: f64) -> f64 {
    if a == b { 0.0 } else { (a - b).abs() / b.abs().max(a.abs()) }
}

#[test]
fn mode_names_parse_and_bad_ones_are_named() {
    for mode in AerialMode::ALL {
        assert_eq!(mode.to_string().parse::<AerialMode>(), Ok(mode));
    }
    assert_eq!(" Exponential ".parse::<AerialMode>(), Ok(AerialMode::Exponential));
    assert_eq!("LUT".parse::<AerialMode>(), Ok(AerialMode::Lut));
    let err = "bruneton".parse::<AerialMode>().unwrap_err();
    assert_eq!(err, AerialError::UnknownMode("bruneton".into()));
    assert!(err.to_string().contains("\"bruneton\""), "{err}");
}

#[test]
fn bad_inputs_are_refused_and_infinity_is_the_whole_ray() {
    let luts = small_luts(&Atmosphere::earth());
    let (mu, mu_s, nu) = cosines(80.0, 40.0, 30.0);
    for mode in AerialMode::ALL {
        for bad in [-1.0, -1e-300, f64::NAN, f64::NEG_INFINITY] {
            let err = aerial_perspective(&luts, mode, 100.0, mu, mu_s, nu, bad).unwrap_err();
            assert!(matches!(err, AerialError::InvalidDistance(d) if d.is_nan() == bad.is_nan()), "{mode} {bad}: {err:?}");
            assert!(err.to_string().contains(&format!("{bad}")), "{err}");
        }
        let err = aerial_perspective(&luts, mode, f64::NAN, mu, mu_s, nu, 10.0).unwrap_err();
        assert!(matches!(err, AerialError::InvalidInput { name: "height_m", .. }), "{err:?}");
        assert!(err.to_string().contains("height_m = NaN"), "{err}");
        for (i, name) in ["mu", "mu_s", "nu"].into_iter().enumerate() {
            let mut v = [mu, mu_s, nu];
            v[i] = f64::NAN;
            let err = aerial_perspective(&luts, mode, 10.0, v[0], v[1], v[2], 10.0).unwrap_err();
            assert!(matches!(err, AerialError::InvalidInput { name: n, .. } if n == name), "{err:?}");
        }
        // +∞ is the whole ray, cut at the top (this ray) — the same as any longer distance.
        let whole = aerial_perspective(&luts, mode, 100.0, mu, mu_s, nu, f64::INFINITY).unwrap();
        assert_eq!(whole, aerial_perspective(&luts, mode, 100.0, mu, mu_s, nu, 1e12).unwrap());
        assert_sane(&format!("{mode} whole ray"), &whole);
    }
    // Lut mode's transmittance over the whole ray is the tables' (`Luts::sample`): for a ray
    // 500 km long the flat-Earth closed form is off by kilometres in altitude and its blend
    // weight is < 10⁻⁶, so they agree within 10⁻⁶ relative.
    let whole = aerial_perspective(&luts, AerialMode::Lut, 100.0, mu, mu_s, nu, f64::INFINITY).unwrap();
    let tables = luts.sample(100.0, mu, mu_s, nu, None).transmittance;
    for c in 0..3 {
        assert!(relative(whole.transmittance[c], tables[c]) < 1e-6, "{:?} vs {tables:?}", whole.transmittance);
    }
}

/// Every mode, heights from the ground to the top, views over the sphere, sun from the zenith
/// to below the covered range, distances 0 to ∞: finite, non-negative, T in [0, 1]; S = 0 is
/// exactly nothing.
#[test]
fn every_mode_is_sane_and_zero_distance_is_exactly_nothing() {
    for atmosphere in [Atmosphere::earth(), Atmosphere::paper()] {
        let luts = small_luts(&atmosphere);
        let top = atmosphere.top_radius - atmosphere.bottom_radius;
        for mode in AerialMode::ALL {
            for height in [-5.0, 0.0, 1e-3, 10.0, 2000.0, top - 1e-3, top, 2.0 * top, f64::INFINITY] {
                for view_zenith in [0.0, 45.0, 89.999, 90.0, 90.001, 90.1, 91.0, 95.0, 135.0, 180.0] {
                    for sun_zenith in [0.0, 60.0, 90.0, 95.0, 110.0, 180.0] {
                        for azimuth in [0.0, 90.0, 180.0] {
                            let (mu, mu_s, nu) = cosines(view_zenith, sun_zenith, azimuth);
                            let what = format!("{mode} h {height} view {view_zenith} sun {sun_zenith} az {azimuth}");
                            let none = aerial_perspective(&luts, mode, height, mu, mu_s, nu, 0.0).unwrap();
                            assert_eq!(none, AerialPerspective::NONE, "{what}");
                            for distance in [1e-9, 1.0, 100.0, 10_000.0, 1e6, f64::INFINITY] {
                                let ap = aerial_perspective(&luts, mode, height, mu, mu_s, nu, distance).unwrap();
                                assert_sane(&format!("{what} d {distance}"), &ap);
                            }
                        }
                    }
                }
            }
        }
    }
}

/// With no scattering and no absorption nothing happens to the light, in every mode, and no
/// division 0/0 leaks a NaN (Paper and Exponential use (1 − e^{−x})/x → 1; Lut mode's blend
/// weight treats an empty difference as "use the closed form").
#[test]
fn vacuum_is_transparent() {
    let luts = small_luts(&vacuum());
    for mode in AerialMode::ALL {
        for height in [0.0, 10.0, 2000.0, 50_000.0] {
            for view_zenith in [0.0, 60.0, 89.5, 90.0, 90.5, 95.0, 180.0] {
                let (mu, mu_s, nu) = cosines(view_zenith, 30.0, 45.0);
                for distance in [0.0, 10.0, 1e4, 1e6, f64::INFINITY] {
                    let ap = aerial_perspective(&luts, mode, height, mu, mu_s, nu, distance).unwrap();
                    assert_eq!(ap, AerialPerspective::NONE, "{mode} h {height} view {view_zenith} d {distance}");
                }
            }
        }
    }
}

/// Eq. 9 in Paper mode: T = e^{−βS}, L = E_s·β(θ)·(1 − e^{−βS})/β, with β, β(θ) at the viewer
/// and E_s the sunlight there (top-of-atmosphere irradiance times e^{−τ_sun} from the
/// optical-depth table; the sun is 20° high, so its disk is whole). Checked (a) against the
/// formula evaluated here, within 1e-12 (a few roundings of O(1) quantities), and (b) at the
/// S → ∞ limit in an atmosphere 1000× Earth's, where the horizontal ray is opaque long before
/// the top (β·d ≥ 5000, e^{−βd} underflows to 0): T = 0 exactly and L = E_s·β(θ)/β within 1e-12.
#[test]
fn paper_mode_is_eq_9_and_reaches_its_limits() {
    for (atmosphere, distances) in [
        (Atmosphere::earth(), vec![1.0, 100.0, 5000.0, 80_000.0]),
        (dense(Atmosphere::earth(), 1000.0), vec![1e12, f64::INFINITY]),
    ] {
        let luts = small_luts(&atmosphere);
        let opaque = distances[0] > 1e6;
        for height in [10.0, 2000.0] {
            let r = atmosphere.bottom_radius + height;
            let (mu, mu_s, nu) = cosines(90.0, 20.0, 60.0);
            let beta = atmosphere.extinction_at(height);
            let (rayleigh, mie) = (atmosphere.rayleigh_scattering_at(height), atmosphere.mie_scattering_at(height));
            let angular: [f64; 3] = std::array::from_fn(|c| {
                rayleigh[c] * rayleigh_phase(nu) + mie[c] * mie_phase(atmosphere.mie_phase, atmosphere.mie_g, nu)
            });
            let tau_sun = luts.optical_depth_to_top(r, mu_s);
            let sun: [f64; 3] = std::array::from_fn(|c| atmosphere.solar_irradiance[c] * (-tau_sun[c]).exp());
            for &distance in &distances {
                let ap = aerial_perspective(&luts, AerialMode::Paper, height, mu, mu_s, nu, distance).unwrap();
                for c in 0..3 {
                    let limit = sun[c] * angular[c] / beta[c];
                    let (t, l) = if opaque {
                        (0.0, limit)
                    } else {
                        // This segment stays inside the atmosphere (the horizontal ray from 10 m is 1130 km long).
                        let t = (-beta[c] * distance).exp();
                        (t, limit * (1.0 - t))
                    };
                    if opaque {
                        assert_eq!(ap.transmittance[c], 0.0, "h {height} d {distance} c {c}");
                    } else {
                        assert!(relative(ap.transmittance[c], t) < 1e-12, "h {height} d {distance} c {c}: T {:?} vs {t}", ap.transmittance);
                    }
                    // For tiny β·S, 1 − e^{−βS} here loses digits the stable form keeps: allow 1e-9 there.
                    let tolerance = if beta[c] * distance < 1e-3 { 1e-9 } else { 1e-12 };
                    assert!(relative(ap.inscatter[c], l) < tolerance, "h {height} d {distance} c {c}: L {:?} vs {l}", ap.inscatter);
                }
            }
        }
    }
}

/// The Exponential mode's S → ∞ limit along a horizontal ray equals eq. 9's: the flat-Earth
/// altitude stays the viewer's, so the density is constant and the closed form telescopes to
/// E·β(θ)/β·(1 − T). Checked where the sunlight is the same at every point (the paper preset:
/// no attenuation before the scattering point, sun 20° high so the disk is whole everywhere)
/// in an atmosphere 1000× the paper's, where the ray is opaque: T = 0 and L = E·β(θ)/β within
/// 1e-12 (a sum of 4 pieces: a few roundings).
#[test]
fn exponential_mode_reaches_eq_9s_limit_horizontally() {
    let atmosphere = dense(Atmosphere::paper(), 1000.0);
    let luts = small_luts(&atmosphere);
    let (mu, mu_s, nu) = cosines(90.0, 20.0, 120.0);
    for height in [10.0, 3000.0] {
        let beta = atmosphere.extinction_at(height);
        let (rayleigh, mie) = (atmosphere.rayleigh_scattering_at(height), atmosphere.mie_scattering_at(height));
        for distance in [1e12, f64::INFINITY] {
            let ap = aerial_perspective(&luts, AerialMode::Exponential, height, mu, mu_s, nu, distance).unwrap();
            for c in 0..3 {
                let angular = rayleigh[c] * rayleigh_phase(nu) + mie[c] * mie_phase(atmosphere.mie_phase, atmosphere.mie_g, nu);
                let limit = atmosphere.solar_irradiance[c] * angular / beta[c];
                assert_eq!(ap.transmittance[c], 0.0);
                assert!(relative(ap.inscatter[c], limit) < 1e-12, "h {height} c {c}: {:?} vs {limit}", ap.inscatter);
            }
        }
    }
}

/// The Exponential mode's optical depth is Σ β_i·H_i·ρ_i(h)·(1 − e^{−Sμ/H_i})/μ per constituent
/// (the ozone tent by its exact antiderivative). At μ = 0 it must be exactly the limit S·β(h)
/// (1e-13: the sum of 4 pieces); at μ = ±1e-9 it must differ from that limit by the first-order
/// term only, |Δτ/τ| ≤ S·|μ|/(2·H_Mie) ≈ 4·10⁻⁹ (so within 1e-8: continuity, no 0/0 blow-up);
/// at μ ≥ 1e-3, where the naive form is well conditioned (S·μ/H ≥ 8·10⁻³, cancellation
/// ≤ 10⁻¹⁴), it must match that form within 1e-11.
#[test]
fn exponential_optical_depth_is_its_closed_form() {
    let atmosphere = Atmosphere::earth();
    let luts = small_luts(&atmosphere);
    let (height, distance) = (10.0, 10_000.0);
    let tau_of = |mu: f64| -> [f64; 3] {
        let ap = aerial_perspective(&luts, AerialMode::Exponential, height, mu, 0.5, 0.3, distance).unwrap();
        ap.transmittance.map(|t| -t.ln())
    };
    let beta = atmosphere.extinction_at(height);
    let limit = beta.map(|b| b * distance);
    let at_zero = tau_of(0.0);
    for c in 0..3 {
        assert!(relative(at_zero[c], limit[c]) < 1e-13, "μ = 0: {at_zero:?} vs {limit:?}");
    }
    for mu in [1e-9, -1e-9] {
        let tau = tau_of(mu);
        for c in 0..3 {
            assert!(relative(tau[c], limit[c]) < 1e-8, "μ = {mu}: {tau:?} vs {limit:?}");
        }
    }
    let scale_height = |p: &skylut::DensityProfile| match *p {
        skylut::DensityProfile::Exponential { scale_height } => scale_height,
        _ => unreachable!("Earth's Rayleigh and Mie profiles are exponential"),
    };
    let (h_r, h_m) = (scale_height(&atmosphere.rayleigh_density), scale_height(&atmosphere.mie_density));
    for mu in [1e-3, -1e-3, 0.1, 0.5, 0.99] {
        // 10 km from 10 m climbs at most to 9.91 km: below the ozone layer, which adds nothing.
        let column = |h: f64| h * (-height / h).exp() * (1.0 - (-distance * mu / h).exp()) / mu;
        let want: [f64; 3] = std::array::from_fn(|c| {
            atmosphere.rayleigh_scattering[c] * column(h_r) + atmosphere.mie_extinction[c] * column(h_m)
        });
        let tau = tau_of(mu);
        for c in 0..3 {
            assert!(relative(tau[c], want[c]) < 1e-11, "μ = {mu}: {tau:?} vs {want:?}");
        }
    }
    // Through the ozone tent (20 → 30 km and 30 → 20 km): the closed form against Simpson's rule
    // with 20 000 intervals (exact on each linear piece; the kink at 25 km costs ~1e-9).
    for (h0, mu) in [(20_000.0, 0.5), (30_000.0, -0.5), (24_000.0, 0.05)] {
        let ap = aerial_perspective(&luts, AerialMode::Exponential, h0, mu, 0.5, 0.3, 20_000.0).unwrap();
        let n = 20_000;
        let step = 20_000.0 / n as f64;
        let mut want = [0.0; 3];
        for i in 0..=n {
            let w = if i == 0 || i == n { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 };
            // Flat-Earth altitude, and exponentials continued (the profiles clamp only below 0).
            let sigma = atmosphere.extinction_at(h0 + i as f64 * step * mu);
            for c in 0..3 {
                want[c] += w * step / 3.0 * sigma[c];
            }
        }
        for (t, want) in ap.transmittance.iter().zip(want) {
            let tau = -t.ln();
            assert!(relative(tau, want) < 1e-8, "h {h0} μ {mu}: τ {tau} vs {want}");
        }
    }
}

/// Near the horizon, a segment shorter than the distance to the horizon's tangent point ends
/// in the air whether the ray is just above or just below the horizon, so its inscatter and
/// transmittance are continuous there (the reference integrator agrees to 10⁻⁵, see
/// `docs/AERIAL.md`). The two halves of the inscatter table (ground rays, sky rays) do not
/// agree there, and the plain two-lookup difference (`Luts::sample`) steps by up to ~10 %;
/// Lut mode interpolates across a band around the horizon and must step by less than 10⁻⁵
/// for a change of 2·10⁻⁹ in μ (its slope there is ≲ 1 per unit of μ: ~1 % over the band's
/// width 0.008). Segments longer than that distance really do stop at the ground below the
/// horizon, and the step is then physical.
#[test]
fn lut_mode_is_continuous_across_the_horizon() {
    let luts = earth_luts();
    let bottom = luts.atmosphere.bottom_radius;
    let mut worst_plain = (0.0f64, String::new());
    for height in [10.0, 300.0, 2000.0, 10_000.0] {
        let r = bottom + height;
        let mu_h = horizon_mu(r, bottom);
        let tangent = ((r - bottom) * (r + bottom)).sqrt();
        for distance in [100.0, 1000.0, 10_000.0, 50_000.0, 150_000.0] {
            if distance >= tangent {
                continue;
            }
            for (sun_zenith, azimuth) in [(20.0, 0.0), (60.0, 90.0), (85.0, 0.0), (85.0, 180.0)] {
                let (_, mu_s, _) = cosines(0.0, sun_zenith, 0.0);
                let side = |mu: f64| {
                    let nu = view_sun_cosine(mu, mu_s, f64::to_radians(azimuth));
                    let ap = aerial_perspective(&luts, AerialMode::Lut, height, mu, mu_s, nu, distance).unwrap();
                    (ap, luts.sample(height, mu, mu_s, nu, Some(distance)))
                };
                let (above, plain_above) = side(mu_h + 1e-9);
                let (below, plain_below) = side(mu_h - 1e-9);
                for c in 0..3 {
                    let step = relative(above.inscatter[c], below.inscatter[c]);
                    let t_step = relative(above.transmittance[c], below.transmittance[c]);
                    assert!(
                        step < 1e-5 && t_step < 1e-5,
                        "h {height} d {distance} sun {sun_zenith} az {azimuth}: L {:?} / {:?}, T {:?} / {:?}",
                        above.inscatter,
                        below.inscatter,
                        above.transmittance,
                        below.transmittance
                    );
                    let plain_step = relative(plain_above.radiance[c], plain_below.radiance[c]);
                    if plain_step > worst_plain.0 {
                        worst_plain = (plain_step, format!("h {height} m, S {distance} m, sun zenith {sun_zenith}°, azimuth {azimuth}°, channel {c}"));
                    }
                }
            }
        }
    }
    println!("largest step across the horizon of the plain two-lookup difference: {:.2} % ({})", 100.0 * worst_plain.0, worst_plain.1);
    // The reference integrator itself is continuous there (which is what the above relies on):
    // within 10⁻⁵ (its quadrature splits the ray at different points on the two sides).
    let atmosphere = luts.atmosphere.clone();
    for (height, distance) in [(10.0, 1000.0), (10.0, 10_000.0), (2000.0, 50_000.0)] {
        let r = bottom + height;
        let mu_h = horizon_mu(r, bottom);
        let (_, mu_s, _) = cosines(0.0, 60.0, 0.0);
        let at = |mu: f64| {
            let nu = view_sun_cosine(mu, mu_s, f64::to_radians(90.0));
            sky_sample(&atmosphere, height, mu, mu_s, nu, Some(distance), Samples::REFERENCE)
        };
        let (above, below) = (at(mu_h + 1e-9), at(mu_h - 1e-9));
        for c in 0..3 {
            assert!(relative(above.radiance[c], below.radiance[c]) < 1e-5, "reference h {height} d {distance}: {above:?} / {below:?}");
            assert!(relative(above.transmittance[c], below.transmittance[c]) < 1e-5);
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct Query {
    height: f64,
    view_zenith: f64,
    sun_zenith: f64,
    azimuth: f64,
    distance: f64,
}

const DISTANCES: [f64; 6] = [10.0, 100.0, 1000.0, 10_000.0, 50_000.0, 200_000.0];

fn grid() -> Vec<Query> {
    let mut queries = Vec::new();
    for height in [10.0, 2000.0, 10_000.0] {
        for distance in DISTANCES {
            for view_zenith in [0.0, 60.0, 85.0, 89.5, 90.0, 90.5, 95.0] {
                for sun_zenith in [20.0, 60.0, 85.0] {
                    for azimuth in [0.0, 90.0, 180.0] {
                        queries.push(Query { height, view_zenith, sun_zenith, azimuth, distance });
                    }
                }
            }
        }
    }
    queries
}

/// Accuracy of each mode against the float64 reference (`sky_sample` with a distance, at
/// `Samples::REFERENCE`) with the default Earth tables, over distances 10 m – 200 km × view
/// zeniths 0°, 60°, 85°, 89.5°, 90°, 90.5°, 95° × sun zeniths 20°, 60°, 85° × azimuths 0°,
/// 90°, 180° × heights 10 m, 2 km, 10 km (1134 segments). Prints the table of
/// `docs/AERIAL.md`; "plain" is `Luts::sample(…, Some(S))`, the difference of two lookups
/// without horizon or conditioning handling, for comparison.
#[test]
fn accuracy_against_the_reference() {
    let luts = earth_luts();
    let atmosphere = luts.atmosphere.clone();
    let queries = grid();
    let start = std::time::Instant::now();
    let reference: Vec<_> = queries
        .par_iter()
        .map(|q| {
            let (mu, mu_s, nu) = cosines(q.view_zenith, q.sun_zenith, q.azimuth);
            sky_sample(&atmosphere, q.height, mu, mu_s, nu, Some(q.distance), Samples::REFERENCE)
        })
        .collect();
    println!("reference: {} segments in {:.1} s", queries.len(), start.elapsed().as_secs_f64());

    type Evaluate<'a> = Box<dyn Fn(&Query) -> AerialPerspective + 'a>;
    let mut modes: Vec<(&str, Evaluate)> = Vec::new();
    for mode in AerialMode::ALL {
        let luts = &luts;
        modes.push((mode.name(), Box::new(move |q: &Query| {
            let (mu, mu_s, nu) = cosines(q.view_zenith, q.sun_zenith, q.azimuth);
            aerial_perspective(luts, mode, q.height, mu, mu_s, nu, q.distance).unwrap()
        })));
    }
    modes.push(("plain", Box::new(|q: &Query| {
        let (mu, mu_s, nu) = cosines(q.view_zenith, q.sun_zenith, q.azimuth);
        let s = luts.sample(q.height, mu, mu_s, nu, Some(q.distance));
        AerialPerspective { transmittance: s.transmittance, inscatter: s.radiance }
    })));

    let horizon = |q: &Query| (89.5..=90.5).contains(&q.view_zenith);
    let pct = |e: f64| format!("{:.3}", 100.0 * e);
    println!("| mode | S | T RMS % | T max % | L RMS % | L max % | horizon L RMS % | horizon L max % | 60° L RMS % |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (name, evaluate) in &modes {
        for distance in DISTANCES {
            let (mut t, mut l, mut l_horizon, mut l_60, mut t_85) = (vec![], vec![], vec![], vec![], vec![]);
            for (q, want) in queries.iter().zip(&reference) {
                if q.distance != distance {
                    continue;
                }
                let got = evaluate(q);
                assert_sane(&format!("{name} {q:?}"), &got);
                let te: Vec<f64> = relative_errors(got.transmittance, want.transmittance, 0.0).collect();
                let le: Vec<f64> = relative_errors(got.inscatter, want.radiance, 0.0).collect();
                if q.view_zenith <= 85.0 {
                    t_85.extend(&te);
                }
                if horizon(q) {
                    l_horizon.extend(&le);
                }
                if q.view_zenith == 60.0 {
                    l_60.extend(&le);
                }
                t.extend(te);
                l.extend(le);
            }
            let (t, l, lh, l60, t85) =
                (ErrorStats::of(&t), ErrorStats::of(&l), ErrorStats::of(&l_horizon), ErrorStats::of(&l_60), ErrorStats::of(&t_85));
            println!(
                "| {name} | {distance} | {} | {} | {} | {} | {} | {} | {} |",
                pct(t.rms),
                pct(t.max),
                pct(l.rms),
                pct(l.max),
                pct(lh.rms),
                pct(lh.max),
                pct(l60.rms)
            );
            match *name {
                "lut" => {
                    // The tables' own daytime radiance RMS is 0.34 % (README); a segment is a
                    // difference of two lookups blended with the closed form where that
                    // difference is ill-conditioned, so a few times that — 2 % — at any distance.
                    assert!(l.rms <= 0.02, "lut S {distance}: L {l}");
                    // Transmittance away from the horizon: short segments take the closed form's
                    // (exact but for the curvature), long ones two optical-depth lookups. Those
                    // interpolate quadratically over the three nearest rows in ρ = √(r² − R²),
                    // exact for τ linear in the height h ≈ ρ²/2R (linear interpolation left up
                    // to Δρ²/(8R) = 6.3 m of height, 2.2·10⁻³ at 85°): measured ≤ 1.2·10⁻⁴, so
                    // 10⁻³, the tables' own transmittance requirement (tests/accuracy.rs).
                    assert!(t85.max <= 1e-3, "lut S {distance}: T (view zenith <= 85°) {t85}");
                    // The horizon handling: near the horizon no worse than 10× the error at 60°,
                    // that error floored at 0.1 % — half the tables' own day RMS (accuracy.rs):
                    // where the 60° segments are better than that (0.04 % since format 4), the
                    // horizon band is bounded by the whole-ray lookups' own horizon-band error
                    // (~0.3 % RMS in docs/ACCURACY.md), not by the segments.
                    assert!(lh.rms <= 10.0 * l60.rms.max(0.001), "lut S {distance}: horizon {lh} vs 60° {l60}");
                }
                "paper" if distance <= 100.0 => {
                    // Over 100 m the Mie density (H = 1.2 km) changes by at most 8 % straight up,
                    // so the segment's mean density is within ~4 % of the viewer's; the sunlight
                    // at the viewer is within 0.01 % (optical-depth table): 5 %.
                    assert!(l.max <= 0.05, "paper S {distance}: L {l}");
                    assert!(t.max <= 1e-4, "paper S {distance}: T {t}");
                }
                "exponential" if distance <= 1000.0 => {
                    // Within 1 km the flat-Earth altitude is off by < 8 cm and the densities are
                    // integrated exactly; what is left is the sunlight, from the optical-depth
                    // table (≤ 10⁻⁴ with its quadratic interpolation over r) and held constant
                    // on each of the 4 pieces: measured ≤ 0.008 % to 100 m, 0.033 % at 1 km;
                    // 0.1 %.
                    assert!(l.max <= 0.001, "exponential S {distance}: L {l}");
                    assert!(t.max <= 1e-6, "exponential S {distance}: T {t}");
                }
                _ => {}
            }
        }
    }

    // Cost: mean time per call over the grid (single thread, this machine).
    for (name, evaluate) in &modes {
        let start = std::time::Instant::now();
        let rounds = 20;
        let mut sink = 0.0;
        for _ in 0..rounds {
            for q in &queries {
                sink += evaluate(q).inscatter[1];
            }
        }
        let ns = start.elapsed().as_nanos() as f64 / (rounds * queries.len()) as f64;
        println!("cost {name}: {ns:.0} ns per call (checksum {sink:.3e})");
    }
}

