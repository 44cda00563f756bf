//! Extremes of the input domain give finite, non-negative values from both the tables and the
//! reference: viewer exactly on the ground and exactly at the top, in space (1 000 km and
//! 100 000 km up) and below the ground (clamped to it); view straight up, exactly horizontal,
//! straight down and within 10⁻⁶ of the horizon cosine at the viewer's height on both sides;
//! sun at the zenith, exactly at the horizon and beyond the covered range (where the tables
//! give exactly 0); segments of zero and huge length; and the limits of the seed paper's eq. 9
//! (S → 0, S → ∞, β → 0) in every aerial-perspective mode. `stability.rs` covers the rest of
//! the domain with property tests.
//!
//! Where heights are clamped (checked here):
//! - `Luts::sample`, `reference::sky_sample`, `aerial_perspective` and `skylut sample`: the
//!   height to [0, top − bottom] — a viewer above the top is treated as being at the top,
//!   looking along the same zenith angle;
//! - the `Sky` API: below the ground to the ground; a viewer above the top is moved along its
//!   ray to where it enters the atmosphere (a ray that misses it sees radiance 0,
//!   transmittance 1), and `sun_irradiance` is unattenuated above the top.

mod extreme_atmospheres;

use extreme_atmospheres::{all, assert_sample, small_luts as shared_small_luts, SMALL_SAMPLES};
use skylut::geometry::{horizon_mu, view_sun_cosine};
use skylut::glam::Vec3;
use skylut::phase::{mie_phase, rayleigh_phase};
use skylut::{aerial_perspective, AerialMode, Atmosphere, Luts, RaySample, Sky};
use skylut_baker::reference::sky_sample;
use skylut_baker::Samples;

fn small_luts(atmosphere: &Atmosphere) -> Luts {
    shared_small_luts(atmosphere)
}

fn assert_sane(what: &str, s: &RaySample) {
    for c in 0..3 {
        assert!(s.radiance[c].is_finite() && s.radiance[c] >= 0.0, "{what}: radiance {:?}", s.radiance);
        assert!(
            s.transmittance[c].is_finite() && (0.0..=1.0).contains(&s.transmittance[c]),
            "{what}: transmittance {:?}",
            s.transmittance
        );
    }
}

#[test]
fn extreme_queries_are_finite_and_non_negative() {
    for atmosphere in [Atmosphere::earth(), Atmosphere::paper()] {
        let luts = small_luts(&atmosphere);
        let top = atmosphere.top_radius - atmosphere.bottom_radius;
        let samples = Samples { optical_depth: 128, view: 32, sun: 32 };
        for height in [0.0, 1e-3, top - 1e-3, top] {
            for view_zenith in [0.0, 45.0, 89.999, 90.0, 90.001, 95.0, 135.0, 180.0] {
                for sun_zenith in [0.0, 60.0, 90.0, 95.0, 102.0, 110.0, 180.0] {
                    for azimuth in [0.0, 90.0, 180.0] {
                        let mu = f64::cos(f64::to_radians(view_zenith));
                        let mu_s = f64::cos(f64::to_radians(sun_zenith));
                        let nu = skylut::geometry::view_sun_cosine(mu, mu_s, f64::to_radians(azimuth));
                        let what = format!("h {height} view {view_zenith} sun {sun_zenith} az {azimuth}");
                        let lut = luts.sample(height, mu, mu_s, nu, None);
                        assert_sane(&format!("lut {what}"), &lut);
                        if sun_zenith > atmosphere.max_sun_zenith_deg {
                            assert_eq!(lut.radiance, [0.0; 3], "{what}: beyond the covered sun range the tables give 0");
                        }
                        for distance in [None, Some(0.0), Some(1.0), Some(1e12)] {
                            assert_sane(&format!("lut {what} d {distance:?}"), &luts.sample(height, mu, mu_s, nu, distance));
                        }
                        if azimuth == 0.0 {
                            assert_sane(&format!("reference {what}"), &sky_sample(&atmosphere, height, mu, mu_s, nu, None, samples));
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn zero_distance_gives_no_inscatter_and_full_transmittance() {
    let atmosphere = Atmosphere::earth();
    let luts = small_luts(&atmosphere);
    let (mu, mu_s) = (0.3, 0.7);
    let s = luts.sample(1000.0, mu, mu_s, mu * mu_s, Some(0.0));
    assert_eq!(s.transmittance, [1.0; 3]);
    assert_eq!(s.radiance, [0.0; 3]);
    let r = sky_sample(&atmosphere, 1000.0, mu, mu_s, mu * mu_s, Some(0.0), Samples::BAKE);
    assert_eq!(r.transmittance, [1.0; 3]);
    assert_eq!(r.radiance, [0.0; 3]);
}

#[test]
fn heights_outside_the_atmosphere_are_clamped() {
    let atmosphere = Atmosphere::earth();
    let luts = small_luts(&atmosphere);
    let top = atmosphere.top_radius - atmosphere.bottom_radius;
    let (mu, mu_s, nu) = (-0.2, 0.5, 0.1);
    assert_eq!(luts.sample(-50.0, mu, mu_s, nu, None), luts.sample(0.0, mu, mu_s, nu, None));
    assert_eq!(luts.sample(top + 5e5, mu, mu_s, nu, None), luts.sample(top, mu, mu_s, nu, None));
}

/// A unit direction (z up) from a zenith cosine and an azimuth (rad).
fn direction(mu: f64, azimuth: f64) -> Vec3 {
    let s = (1.0 - mu * mu).max(0.0).sqrt();
    Vec3::new((s * azimuth.sin()) as f32, (s * azimuth.cos()) as f32, mu as f32)
}

fn assert_vec3(what: &str, v: Vec3) {
    assert!(v.is_finite() && v.min_element() >= 0.0, "{what}: {v}");
}

/// The view zenith cosines of the fixed cases at radius r: straight up and down, exactly
/// horizontal, and 10⁻⁶ either side of the horizon cosine there (not just of 90°).
fn fixed_views(r: f64, bottom: f64) -> Vec<(&'static str, f64)> {
    let mu_h = horizon_mu(r, bottom);
    vec![
        ("up", 1.0),
        ("down", -1.0),
        ("horizontal", 0.0),
        ("horizon", mu_h),
        ("horizon+1e-6", (mu_h + 1e-6).min(1.0)),
        ("horizon-1e-6", (mu_h - 1e-6).max(-1.0)),
    ]
}

/// The sun zenith cosines of the fixed cases at radius r: zenith, exactly at 90°, exactly at the
/// geometric horizon at r, just above and just below the lowest covered angle, and the nadir.
fn fixed_suns(a: &Atmosphere, r: f64) -> Vec<(&'static str, f64)> {
    let mu_s_min = a.mu_s_min();
    vec![
        ("zenith", 1.0),
        ("90°", 0.0),
        ("horizon", horizon_mu(r, a.bottom_radius)),
        ("lowest covered", mu_s_min),
        ("below covered", mu_s_min - 1e-6),
        ("nadir", -1.0),
    ]
}

/// Every atmosphere of `stability.rs`, viewers on the ground, at the top, in space and below the
/// ground, the fixed views and suns: `Luts::sample` (whole ray and segments), every aerial mode,
/// the whole `Sky` API and the reference are finite and non-negative with T ∈ [0, 1]; a sun
/// below the covered range gives exactly no table inscatter.
#[test]
fn fixed_edge_cases_on_every_atmosphere() {
    for (name, a) in all() {
        let luts = shared_small_luts(&a);
        let sky = Sky::new(luts.clone());
        let top = a.top_radius - a.bottom_radius;
        for (where_, height) in [("below", -1000.0), ("ground", 0.0), ("top", top), ("1000 km", 1e6), ("100000 km", 1e8)] {
            // The fixed views are about the horizon at the viewer's clamped position (what the
            // tables see) and at its true one (what the Sky API sees from space).
            let r_clamped = a.bottom_radius + height.clamp(0.0, top);
            let r_true = a.bottom_radius + height.max(0.0);
            let mut views = fixed_views(r_clamped, a.bottom_radius);
            views.extend(fixed_views(r_true, a.bottom_radius));
            for (view_name, mu) in views {
                for (sun_name, mu_s) in fixed_suns(&a, r_clamped) {
                    for azimuth in [0.0, 1.0, std::f64::consts::PI] {
                        let nu = view_sun_cosine(mu, mu_s, azimuth);
                        let what = format!("{name}: {where_} view {view_name} ({mu}) sun {sun_name} ({mu_s}) az {azimuth}");
                        let whole = luts.sample(height, mu, mu_s, nu, None);
                        assert_sample(&what, &whole);
                        if mu_s < a.mu_s_min() {
                            assert_eq!(whole.radiance, [0.0; 3], "{what}: below the covered sun range the tables give 0");
                        }
                        for distance in [0.0, 1e-6, 1.0, 1e5, 1e12, f64::INFINITY] {
                            assert_sample(&format!("{what} d {distance}"), &luts.sample(height, mu, mu_s, nu, Some(distance)));
                            for mode in AerialMode::ALL {
                                let ap = aerial_perspective(&luts, mode, height, mu, mu_s, nu, distance).unwrap();
                                let s = RaySample { radiance: ap.inscatter, transmittance: ap.transmittance };
                                assert_sample(&format!("{what} {mode} d {distance}"), &s);
                            }
                        }
                        let (view, sun) = (direction(mu, 0.0), direction(mu_s, azimuth));
                        let h = height as f32;
                        assert_vec3(&what, sky.sky_radiance(h, view, sun));
                        assert_vec3(&what, sky.sun_irradiance(h, sun));
                        assert_vec3(&what, sky.sun_radiance(h, sun));
                        for distance in [None, Some(1.0), Some(1e12)] {
                            let t = sky.transmittance(h, view, distance);
                            assert!(t.is_finite() && t.min_element() >= 0.0 && t.max_element() <= 1.0, "{what} {distance:?}: {t}");
                            assert_sample(&format!("{what} Sky::sample {distance:?}"), &sky.sample(h, view, sun, distance));
                        }
                        if azimuth == 0.0 {
                            assert_sample(&format!("reference {what}"), &sky_sample(&a, height, mu, mu_s, nu, None, SMALL_SAMPLES));
                        }
                    }
                }
            }
        }
    }
}

/// The clamps, where they happen: `Luts::sample`, the reference and `aerial_perspective` treat a
/// viewer below the ground as on it and one above the top as at the top (same zenith angle);
/// the `Sky` API treats below the ground as on it, moves a viewer in space along its ray to the
/// top (so looking straight down from 1 000 km or 100 000 km is looking down from the top), and
/// a ray from space that misses the atmosphere sees nothing (radiance 0, transmittance 1).
#[test]
fn clamps_happen_where_documented() {
    let a = Atmosphere::earth();
    let luts = shared_small_luts(&a);
    let sky = Sky::new(luts.clone());
    let top = a.top_radius - a.bottom_radius;
    let (mu, mu_s) = (-0.3, 0.6);
    let nu = view_sun_cosine(mu, mu_s, 0.4);
    for below in [-1e-3, -1000.0] {
        assert_eq!(luts.sample(below, mu, mu_s, nu, None), luts.sample(0.0, mu, mu_s, nu, None));
        assert_eq!(sky_sample(&a, below, mu, mu_s, nu, None, SMALL_SAMPLES), sky_sample(&a, 0.0, mu, mu_s, nu, None, SMALL_SAMPLES));
        for mode in AerialMode::ALL {
            assert_eq!(
                aerial_perspective(&luts, mode, below, mu, mu_s, nu, 5000.0),
                aerial_perspective(&luts, mode, 0.0, mu, mu_s, nu, 5000.0),
                "{mode}"
            );
        }
        let (view, sun) = (direction(mu, 0.0), direction(mu_s, 0.4));
        assert_eq!(sky.sample(below as f32, view, sun, None), sky.sample(0.0, view, sun, None));
        assert_eq!(sky.sun_irradiance(below as f32, sun), sky.sun_irradiance(0.0, sun));
    }
    for above in [1e6, 1e8] {
        assert_eq!(luts.sample(above, mu, mu_s, nu, None), luts.sample(top, mu, mu_s, nu, None));
        assert_eq!(sky_sample(&a, above, mu, mu_s, nu, None, SMALL_SAMPLES), sky_sample(&a, top, mu, mu_s, nu, None, SMALL_SAMPLES));
        for mode in AerialMode::ALL {
            assert_eq!(
                aerial_perspective(&luts, mode, above, mu, mu_s, nu, f64::INFINITY),
                aerial_perspective(&luts, mode, top, mu, mu_s, nu, f64::INFINITY),
                "{mode}"
            );
        }
        let sun = direction(mu_s, 0.4);
        // Straight down from space is straight down from the top (the entry point), with the
        // sun's zenith cosine unchanged along the vertical (ν = μs·μ there).
        let down = sky.sample(above as f32, -Vec3::Z, sun, None);
        let from_top = sky.sample(top as f32, -Vec3::Z, sun, None);
        for c in 0..3 {
            assert!((down.radiance[c] - from_top.radiance[c]).abs() <= 1e-6 * from_top.radiance[c], "{above}: {down:?} vs {from_top:?}");
            assert!((down.transmittance[c] - from_top.transmittance[c]).abs() <= 1e-6, "{above}: {down:?} vs {from_top:?}");
        }
        // Looking up or horizontally from space misses the atmosphere.
        for view in [Vec3::Z, Vec3::X] {
            assert_eq!(sky.sample(above as f32, view, sun, None), RaySample { radiance: [0.0; 3], transmittance: [1.0; 3] });
        }
        // Sunlight above the top is the top-of-atmosphere irradiance.
        let e = sky.sun_irradiance(above as f32, Vec3::Z);
        for c in 0..3 {
            assert!((e[c] as f64 / a.solar_irradiance[c] - 1.0).abs() < 1e-6, "{above}: {e}");
        }
    }
}

/// Eq. 9's three limits in every aerial mode (`aerial.rs` checks Paper's formula exactly, the
/// opaque limit of Paper and Exponential, and vacuum):
/// - S → 0: T → 1 − β·S and L → E_s·β_s(θ)·S, both at the viewer. With S = 1 mm from 1 km up
///   the density changes by S/H ≲ 10⁻⁶ along the segment and βS ≈ 10⁻⁸, so Paper and
///   Exponential agree with the first-order limit to 10⁻⁶ relative (T to 10⁻¹² absolute). Lut
///   mode blends the two-lookup difference (ill-conditioned here) with the Exponential form by
///   inverse variance: it departs from the closed form by at most about its assumed error
///   floor (5·10⁻⁴) — allow 2·10⁻³.
/// - S → ∞: S = 10¹² m is cut at the ray's end, so it gives exactly what S = +∞ gives; in an
///   atmosphere 1000× the paper's (no sun attenuation: E_s = E everywhere) the horizontal ray is
///   opaque within ~30 m, so T = 0 exactly and L → E·β_s(θ)/β at the viewer for Paper and
///   Exponential to 10⁻¹² (a sum of 4 pieces). Lut mode's limit is the tables' whole-ray
///   inscatter (`Luts::sample` without a distance: its blend weight is 1 − 10⁻⁶ or closer for
///   the whole ray, κ = 1), to 10⁻¹². Not against eq. 9's value: the bake's quadrature (nodes
///   t = L·x², the first at L/N² ≈ 4 km along a 1 130 km horizontal ray with 16 intervals,
///   0.5 km with the bake's 48) does not resolve a medium opaque within 30 m, so in such
///   atmospheres the tables (and the reference at bake counts) are quadrature-limited; they stay
///   finite and non-negative, which `stability.rs` checks.
/// - β → 0: Earth's coefficients × 10⁻¹², a horizontal 1 km segment from 1 km up: the medium is
///   optically thin (βS ≈ 10⁻¹⁴), the flat-Earth altitude (Paper, Exponential) is constant, the
///   true one drops by S²/2r ≈ 0.08 m (10⁻⁵ of Mie's scale height) and the sunlight is E·(1 −
///   10⁻¹²) all along: T = e^{−βS} to 10⁻¹², L → E_s·β_s(θ)·S to 10⁻⁶ (Lut mode 2·10⁻³ as above).
#[test]
fn eq_9_limits_in_every_mode() {
    let relative = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-300);
    let angular = |a: &Atmosphere, h: f64, nu: f64| -> [f64; 3] {
        let (rayleigh, mie) = (a.rayleigh_scattering_at(h), a.mie_scattering_at(h));
        std::array::from_fn(|c| rayleigh[c] * rayleigh_phase(nu) + mie[c] * mie_phase(a.mie_phase, a.mie_g, nu))
    };
    let (mu, mu_s) = (0.3, 30f64.to_radians().cos());
    let nu = view_sun_cosine(mu, mu_s, 0.5);

    // S → 0 and β → 0.
    let faint = Atmosphere {
        rayleigh_scattering: Atmosphere::earth().rayleigh_scattering.map(|b| b * 1e-12),
        mie_scattering: Atmosphere::earth().mie_scattering.map(|b| b * 1e-12),
        mie_extinction: Atmosphere::earth().mie_extinction.map(|b| b * 1e-12),
        absorption_extinction: Atmosphere::earth().absorption_extinction.map(|b| b * 1e-12),
        ..Atmosphere::earth()
    };
    for (a, mu, distance, label) in [(Atmosphere::earth(), mu, 1e-3, "S → 0"), (faint, 0.0, 1000.0, "β → 0")] {
        let nu = view_sun_cosine(mu, mu_s, 0.5);
        let luts = shared_small_luts(&a);
        let height = 1000.0;
        let r = a.bottom_radius + height;
        let beta = a.extinction_at(height);
        let sun = skylut::aerial::sun_irradiance(&luts, r, mu_s);
        let scattering = angular(&a, height, nu);
        for mode in AerialMode::ALL {
            let ap = aerial_perspective(&luts, mode, height, mu, mu_s, nu, distance).unwrap();
            let tolerance = if mode == AerialMode::Lut { 2e-3 } else { 1e-6 };
            for c in 0..3 {
                let t = (-beta[c] * distance).exp();
                assert!((ap.transmittance[c] - t).abs() < 1e-12, "{label} {mode} c {c}: T {:?} vs {t}", ap.transmittance);
                let l = sun[c] * scattering[c] * distance;
                assert!(relative(ap.inscatter[c], l) < tolerance, "{label} {mode} c {c}: L {:?} vs {l}", ap.inscatter);
            }
        }
    }

    // S → ∞.
    let paper = Atmosphere::paper();
    let opaque = Atmosphere {
        rayleigh_scattering: paper.rayleigh_scattering.map(|b| b * 1000.0),
        mie_scattering: paper.mie_scattering.map(|b| b * 1000.0),
        mie_extinction: paper.mie_extinction.map(|b| b * 1000.0),
        ..paper
    };
    for a in [Atmosphere::earth(), opaque.clone()] {
        let luts = shared_small_luts(&a);
        for mode in AerialMode::ALL {
            for (height, mu) in [(10.0, 0.0), (1000.0, -0.2), (1000.0, 0.5)] {
                let far = aerial_perspective(&luts, mode, height, mu, mu_s, nu, 1e12).unwrap();
                let whole = aerial_perspective(&luts, mode, height, mu, mu_s, nu, f64::INFINITY).unwrap();
                assert_eq!(far, whole, "{mode} h {height} mu {mu}: S = 1e12 is the whole ray");
            }
        }
    }
    let luts = shared_small_luts(&opaque);
    let height = 10.0;
    let nu = view_sun_cosine(0.0, mu_s, 2.0);
    let beta = opaque.extinction_at(height);
    let scattering = angular(&opaque, height, nu);
    for mode in AerialMode::ALL {
        let ap = aerial_perspective(&luts, mode, height, 0.0, mu_s, nu, f64::INFINITY).unwrap();
        let whole_ray = luts.sample(height, 0.0, mu_s, nu, None).radiance;
        for c in 0..3 {
            let limit = opaque.solar_irradiance[c] * scattering[c] / beta[c];
            assert_eq!(ap.transmittance[c], 0.0, "{mode} c {c}");
            let want = if mode == AerialMode::Lut { whole_ray[c] } else { limit };
            assert!(relative(ap.inscatter[c], want) < 1e-12, "S → ∞ {mode} c {c}: L {:?} vs {want}", ap.inscatter);
        }
    }
}
