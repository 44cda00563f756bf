//! Numerical stability over the whole input domain: property tests (proptest) that every
//! runtime and baker function returns finite, non-negative values — transmittance in [0, 1],
//! texture coordinates in [0, 1], cosines in [−1, 1] — for viewers from 1 km below the ground
//! to 10⁸ m, any view and sun angle with a consistent ν, any distance in [0, 10¹²] m and +∞, on
//! every atmosphere of `extreme_atmospheres` (Earth, the paper's, vacuum, Mars-like,
//! 10× and 100× dense, a 1 km and a 70 000 km planet, 10 m scale heights).
//!
//! Then, per atmosphere: validation, a small CPU and a small GPU bake with finite non-negative
//! tables, exact zeros in vacuum, and a loose comparison with the reference where it is cheap.
//! The fixed edge cases (exact ground, top, horizon…) are in `extremes.rs`.

mod extreme_atmospheres;

use extreme_atmospheres::*;
use proptest::prelude::*;
use skylut::geometry::{
    altitude_along_ray, distance_to_bottom, distance_to_top, horizon_mu, horizon_mu_at_altitude, radius_along_ray,
    ray_hits_ground, sun_mu_along_ray, sun_visible_fraction, view_sun_cosine,
};
use skylut::glam::Vec3;
use skylut::mapping::{inscatter_uvwz, optical_depth_uv};
use skylut::phase::{cornette_shanks_phase, henyey_greenstein_phase, mie_phase, rayleigh_phase};
use skylut::{aerial_perspective, AerialMode, Atmosphere, Luts, MultipleMethod, Precision, Sky};
use skylut_baker::reference::sky_sample;
use std::f64::consts::PI;
use std::sync::OnceLock;

/// The small CPU bakes of every atmosphere, made once for all the property tests.
fn baked() -> &'static [(&'static str, Luts)] {
    static LUTS: OnceLock<Vec<(&'static str, Luts)>> = OnceLock::new();
    LUTS.get_or_init(|| {
        all().into_iter().map(|(name, a)| (name, small_luts(&a))).collect()
    })
}

/// A height (m) from a selector and a unit draw: below the ground (−1 km..0), anywhere in the
/// atmosphere, log-uniform from 1 mm to 10⁸ m, or exactly 0 / the top.
fn height_of(a: &Atmosphere, kind: u8, x: f64) -> f64 {
    let top = a.top_radius - a.bottom_radius;
    match kind {
        0 => -1000.0 * x,
        1 => top * x,
        2 => 10f64.powf(-3.0 + 11.0 * x),
        3 => 0.0,
        _ => top,
    }
}

/// A view zenith cosine from a selector and a draw: any angle, straight up or down, exactly
/// horizontal, or within 10⁻⁶ of the horizon cosine at that height (either side).
fn view_mu_of(a: &Atmosphere, height: f64, kind: u8, x: f64) -> f64 {
    let r = a.bottom_radius + height.clamp(0.0, a.top_radius - a.bottom_radius);
    match kind {
        0 => (PI * x).cos(),
        1 => 1.0,
        2 => -1.0,
        3 => 0.0,
        _ => (horizon_mu(r, a.bottom_radius) + 2e-6 * (x - 0.5)).clamp(-1.0, 1.0),
    }
}

/// A segment length: none (the whole ray), 0, +∞, or log-uniform in [10⁻³, 10¹²] m.
fn distance_of(kind: u8, x: f64) -> Option<f64> {
    match kind {
        0 => None,
        1 => Some(0.0),
        2 => Some(f64::INFINITY),
        3 => Some(1e12),
        _ => Some(10f64.powf(-3.0 + 15.0 * x)),
    }
}

/// One query of the domain, drawn from unit values and selectors.
#[derive(Clone, Copy, Debug)]
struct Query {
    atmosphere: usize,
    height: f64,
    mu: f64,
    mu_s: f64,
    nu: f64,
    /// Azimuth between view and sun (rad), from which ν was derived.
    azimuth: f64,
    distance: Option<f64>,
}

fn query(atmosphere: usize, sel: (u8, u8, u8), x: (f64, f64, f64, f64, f64)) -> Query {
    let a = &baked()[atmosphere].1.atmosphere();
    let height = height_of(a, sel.0, x.0);
    let mu = view_mu_of(a, height, sel.1, x.1);
    // The sun anywhere, with extra weight on the horizon band and beyond the covered range.
    let mu_s = if x.2 < 0.2 { (x.2 - 0.1) * 0.02 } else { (PI * x.2).cos() };
    let azimuth = 2.0 * PI * x.3;
    let nu = view_sun_cosine(mu, mu_s, azimuth);
    Query { atmosphere, height, mu, mu_s, nu, azimuth, distance: distance_of(sel.2, x.4) }
}

prop_compose! {
    fn any_query()(
        atmosphere in 0..ATMOSPHERES,
        sel in (0..5u8, 0..5u8, 0..5u8),
        x in (0.0..=1.0f64, 0.0..=1.0f64, 0.0..=1.0f64, 0.0..=1.0f64, 0.0..=1.0f64),
    ) -> Query {
        query(atmosphere, sel, x)
    }
}

/// A unit direction (z up) from a zenith cosine and an azimuth.
fn direction(mu: f64, azimuth: f64) -> Vec3 {
    let s = (1.0 - mu * mu).max(0.0).sqrt();
    Vec3::new((s * azimuth.sin()) as f32, (s * azimuth.cos()) as f32, mu as f32)
}

fn finite_vec3(what: &str, v: Vec3) -> Result<(), TestCaseError> {
    prop_assert!(v.is_finite() && v.min_element() >= 0.0, "{}: {}", what, v);
    Ok(())
}

proptest! {
    // ~2 s for all of them in release on 2 cores: the lookups cost microseconds.
    #![proptest_config(ProptestConfig { cases: 4096, failure_persistence: None, ..ProptestConfig::default() })]

    /// `Luts::sample`, with and without a distance.
    #[test]
    fn luts_sample_is_finite_everywhere(q in any_query()) {
        let luts = &baked()[q.atmosphere].1;
        let s = luts.sample(q.height, q.mu, q.mu_s, q.nu, q.distance);
        check_sample(&format!("{q:?}"), &s).map_err(TestCaseError::fail)?;
    }

    /// The `Sky` API, viewers in space included (heights to 10⁸ m).
    #[test]
    fn sky_api_is_finite_everywhere(q in any_query(), view_az in 0.0..(2.0 * PI), d in 0.0..1.0f64) {
        let sky = Sky::new(baked()[q.atmosphere].1.clone());
        let view = direction(q.mu, view_az);
        let sun = direction(q.mu_s, view_az + q.azimuth);
        let h = q.height as f32;
        let what = format!("{q:?}");
        finite_vec3(&what, sky.sky_radiance(h, view, sun))?;
        let t = sky.transmittance(h, view, q.distance.map(|d| d as f32));
        finite_vec3(&what, t)?;
        prop_assert!(t.max_element() <= 1.0, "{}: transmittance {}", what, t);
        finite_vec3(&what, sky.sun_irradiance(h, sun))?;
        finite_vec3(&what, sky.sun_radiance(h, sun))?;
        let s = sky.sample(h, view, sun, Some(10f32.powf(-3.0 + 15.0 * d as f32)));
        check_sample(&what, &s).map_err(TestCaseError::fail)?;
        let _ = sky.view_hits_ground(h, view);
    }

    /// `aerial_perspective` in every mode; an infinite distance is the whole ray.
    #[test]
    fn aerial_perspective_is_finite_everywhere(q in any_query()) {
        let luts = &baked()[q.atmosphere].1;
        let distance = q.distance.unwrap_or(f64::INFINITY);
        for mode in AerialMode::ALL {
            let ap = aerial_perspective(luts, mode, q.height, q.mu, q.mu_s, q.nu, distance)
                .map_err(|e| TestCaseError::fail(format!("{q:?} {mode}: {e}")))?;
            let s = skylut::RaySample { radiance: ap.inscatter, transmittance: ap.transmittance };
            check_sample(&format!("{q:?} {mode}"), &s).map_err(TestCaseError::fail)?;
        }
    }

    /// Ray geometry: distances finite and ≥ 0, cosines in [−1, 1], radii ≥ 0, from the ground
    /// to 10⁸ m above it, on every planet.
    #[test]
    fn geometry_is_finite_everywhere(q in any_query(), t in 0.0..1.0f64) {
        let a = &baked()[q.atmosphere].1.atmosphere();
        let (bottom, top) = (a.bottom_radius, a.top_radius);
        let r = bottom + q.height.max(0.0);
        let t = 10f64.powf(-3.0 + 15.0 * t);
        let what = format!("{q:?} t {t}");
        let values = [
            distance_to_top(r, q.mu, top),
            distance_to_bottom(r, q.mu, bottom),
            radius_along_ray(r, q.mu, t),
            sun_visible_fraction(r, q.mu_s, bottom, a.sun_angular_radius),
        ];
        check_non_negative(&what, &values).map_err(TestCaseError::fail)?;
        prop_assert!(values[3] <= 1.0, "{}: visible fraction {}", what, values[3]);
        for mu in [horizon_mu(r, bottom), horizon_mu_at_altitude(q.height, bottom), view_sun_cosine(q.mu, q.mu_s, t)] {
            prop_assert!(mu.is_finite() && (-1.0..=1.0).contains(&mu), "{}: cosine {}", what, mu);
        }
        let r_t = radius_along_ray(r, q.mu, t);
        let mu_s_t = sun_mu_along_ray(r, q.mu_s, q.nu, t, r_t);
        prop_assert!(mu_s_t.is_finite() && (-1.0..=1.0).contains(&mu_s_t), "{}: sun cosine {}", what, mu_s_t);
        prop_assert!(altitude_along_ray(r, q.mu, t, bottom).is_finite(), "{}", what);
        if ray_hits_ground(r, q.mu, bottom) {
            // The ground hit is no further than the horizon's tangent point.
            let rho = ((r - bottom) * (r + bottom)).sqrt();
            prop_assert!(distance_to_bottom(r, q.mu, bottom) <= rho * (1.0 + 1e-12) + 1e-9, "{}", what);
        }
    }

    /// The mapping: finite coordinates in [0, 1] for every (r, μ, μs, ν) the lookups pass it
    /// (r clamped to [bottom, top] as `Luts` does).
    #[test]
    fn mapping_coordinates_are_in_the_unit_square(q in any_query()) {
        let luts = &baked()[q.atmosphere].1;
        let planet = luts.planet();
        let r = (planet.bottom_radius + q.height.max(0.0)).min(planet.top_radius);
        let ground = ray_hits_ground(r, q.mu, planet.bottom_radius);
        let what = format!("{q:?}");
        let od = optical_depth_uv(&planet, r, q.mu, &luts.sizes());
        for u in od.into_iter().chain(inscatter_uvwz(&planet, r, q.mu, q.mu_s, q.nu, ground, &luts.sizes())) {
            prop_assert!(u.is_finite() && (0.0..=1.0).contains(&u), "{}: coordinate {}", what, u);
        }
        for both in [true, false] {
            for u in inscatter_uvwz(&planet, r, q.mu, q.mu_s, q.nu, both, &luts.sizes()) {
                prop_assert!(u.is_finite() && (0.0..=1.0).contains(&u), "{} ground={}: coordinate {}", what, both, u);
            }
        }
    }

    /// The inverse mappings: every texture coordinate in [0, 1]² gives a finite (r, μ) with r in
    /// [bottom, top] and μ in [−1, 1]; every texel of the inscatter table a finite ray and sun
    /// (cosines in [−1, 1], length ≥ 0).
    #[test]
    fn inverse_mappings_are_finite(atmosphere in 0..ATMOSPHERES, u in 0.0..=1.0f64, v in 0.0..=1.0f64, texel in (0..16u32, 0..16u32, 0..4u32)) {
        use skylut::mapping::{inscatter_texel, optical_depth_r_mu};
        let luts = &baked()[atmosphere].1;
        let planet = luts.planet();
        let (r, mu) = optical_depth_r_mu(&planet, [u, v], &luts.sizes());
        prop_assert!(r.is_finite() && r >= planet.bottom_radius && r <= planet.top_radius, "{} {} {}: r {}", atmosphere, u, v, r);
        prop_assert!(mu.is_finite() && (-1.0..=1.0).contains(&mu), "{} {} {}: mu {}", atmosphere, u, v, mu);
        let t = inscatter_texel(&planet, [texel.0, texel.1, texel.2], &luts.sizes());
        prop_assert!(t.r.is_finite() && t.r >= planet.bottom_radius && t.r <= planet.top_radius, "{:?}", t);
        for c in [t.mu, t.mu_s, t.nu] {
            prop_assert!(c.is_finite() && (-1.0..=1.0).contains(&c), "{:?}", t);
        }
        prop_assert!(t.ray_length.is_finite() && t.ray_length >= 0.0, "{:?}", t);
    }

    /// Phase functions: finite and ≥ 0 for every ν ∈ [−1, 1] and g ∈ (−1, 1), up to
    /// |g| = 1 − 10⁻⁹.
    #[test]
    fn phase_functions_are_finite_and_non_negative(nu in -1.0..=1.0f64, g in -(1.0 - 1e-9)..=(1.0 - 1e-9)) {
        let values = [rayleigh_phase(nu), henyey_greenstein_phase(g, nu), cornette_shanks_phase(g, nu)];
        check_non_negative(&format!("nu {nu} g {g}"), &values).map_err(TestCaseError::fail)?;
        for model in [skylut::MiePhase::HenyeyGreenstein, skylut::MiePhase::CornetteShanks] {
            let p = mie_phase(model, g, nu);
            prop_assert!(p.is_finite() && p >= 0.0);
        }
    }
}

/// The hot path's bound against the f64 path, per channel: 10⁻⁵ relative, the target
/// (what its f32 arithmetic keeps: the ray geometry and texel choice are the f64 path's own
/// operations, the table sums, model column and exponentials f32 to a few ulp), plus 10⁻³⁰
/// absolute (W m⁻² sr⁻¹ nm⁻¹ or dimensionless): values near f32's smallest normal (1.2·10⁻³⁸),
/// such as e^{−τ} through 100× dense air, where the f32 exponential flushes to 0 below e^{−87}.
fn hot_path_close(what: &str, fast: Vec3, full: [f64; 3]) -> Result<(), TestCaseError> {
    for c in 0..3 {
        let (a, b) = (fast[c] as f64, full[c] as f32 as f64);
        prop_assert!((a - b).abs() <= 1e-5 * b.abs() + 1e-30, "{}: channel {}: hot path {} vs f64 path {} ({:e} relative)", what, c, a, b, (a - b).abs() / b.abs());
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4096, failure_persistence: None, ..ProptestConfig::default() })]

    /// The f32 hot path (`Sky::sky_radiance`, `Sky::transmittance`, their batches) equals the
    /// f64 path (`Sky::sample`) over the whole domain, every atmosphere, viewers in space
    /// included; on the small bakes and, for the default Earth tables, the committed set.
    #[test]
    fn hot_path_matches_the_f64_path(q in any_query(), view_az in 0.0..(2.0 * PI), committed in proptest::bool::ANY) {
        static EARTH: OnceLock<Sky> = OnceLock::new();
        let small;
        let sky = if committed && q.atmosphere == 0 {
            EARTH.get_or_init(Sky::earth)
        } else {
            small = Sky::new(baked()[q.atmosphere].1.clone());
            &small
        };
        let view = direction(q.mu, view_az);
        let sun = direction(q.mu_s, view_az + q.azimuth);
        let h = q.height as f32;
        let what = format!("{q:?} committed {committed}");
        let full = sky.sample(h, view, sun, None);
        hot_path_close(&format!("{what} radiance"), sky.sky_radiance(h, view, sun), full.radiance)?;
        hot_path_close(&format!("{what} transmittance"), sky.transmittance(h, view, None), full.transmittance)?;
        let d = q.distance.map(|d| d as f32);
        hot_path_close(&format!("{what} transmittance over {d:?}"), sky.transmittance(h, view, d), sky.sample(h, view, sun, d).transmittance)?;
        // Batches of views around this one: each equals its scalar call exactly.
        let views: Vec<Vec3> = (0..5).map(|i| direction((q.mu - 0.3 * i as f64).clamp(-1.0, 1.0), view_az + i as f64)).collect();
        let mut out = vec![Vec3::ZERO; views.len()];
        sky.sky_radiance_batch(h, &views, sun, &mut out);
        for (v, o) in views.iter().zip(&out) {
            prop_assert_eq!(*o, sky.sky_radiance(h, *v, sun), "{} radiance batch", what);
        }
        sky.transmittance_batch(h, &views, &mut out);
        for (v, o) in views.iter().zip(&out) {
            prop_assert_eq!(*o, sky.transmittance(h, *v, None), "{} transmittance batch", what);
        }
    }
}

/// The hot path against the f64 path within [`hot_path_close`]'s bound on a fixed grid of every
/// atmosphere's small bake and the committed Earth set: heights from the ground to space (with
/// extra rows near the ground and the top, where the sun-attenuated model's grazing sunlight
/// and 1 m rays are most sensitive), views over the sphere, suns from the zenith through the
/// twilight band to below the covered range, 5 azimuths. The sets with the sun-attenuated
/// model (the default encoding) take its f32 twin (`runtime/src/sample/sky_f32_sun_model.rs`).
#[test]
fn hot_path_matches_the_f64_path_on_a_grid() {
    let mut skies: Vec<(String, Sky)> = baked().iter().map(|(name, luts)| (name.to_string(), Sky::new(luts.clone()))).collect();
    skies.push(("committed earth".into(), Sky::earth()));
    let mut lit = 0;
    let mut worst = (0.0f64, String::new());
    for (name, sky) in &skies {
        let a = sky.atmosphere();
        let top = (a.top_radius - a.bottom_radius) as f32;
        for height in [0.0, 1.0, 10.0, 300.0, 2000.0, 10_000.0, 0.3 * top, 0.6 * top, 0.85 * top, 0.95 * top, 0.99 * top, top, 10.0 * top] {
            for i in 0..21 {
                let mu = -1.0 + 2.0 * i as f64 / 20.0;
                for j in 0..25 {
                    let mu_s = if j < 12 { -0.2 + 0.25 * j as f64 / 12.0 } else { 0.05 + 0.95 * (j - 12) as f64 / 12.0 };
                    for k in 0..5 {
                        let view_az = 0.7 * (i + j) as f64;
                        let view = direction(mu, view_az);
                        let sun = direction(mu_s, view_az + PI * k as f64 / 4.0);
                        let full = sky.sample(height, view, sun, None);
                        let what = format!("{name}: h {height} view {view} sun {sun}");
                        let fast = sky.sky_radiance(height, view, sun);
                        hot_path_close(&what, fast, full.radiance).unwrap();
                        lit += (full.radiance[1] > 1e-30) as usize;
                        for c in 0..3 {
                            let want = full.radiance[c] as f32 as f64;
                            if want > 1e-25 {
                                let e = (fast[c] as f64 - want).abs() / want;
                                if e > worst.0 {
                                    worst = (e, what.clone());
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    println!("worst relative difference {:.2e} at {}", worst.0, worst.1);
    assert!(lit > 100_000, "{lit} lit rays");
}

/// The whole-ray transmittance of the hot path (`Sky::transmittance` and
/// `Sky::transmittance_batch`, which processes its views in groups of 4 vector lanes and the
/// rest one by one) against the f64 path within [`hot_path_close`]'s bound on every
/// atmosphere's small bake and the committed set: viewers at the ground, in the air, at the
/// top and above the atmosphere; views straight up and down, horizontal, at the horizon
/// cosine and 10⁻⁶ either side of it (where a ray flips between the ground and the top), and
/// over the sphere. Then batches of every length from 0 to 9 views (a group of 4, two, and
/// the remainders): each result equals its scalar call exactly.
#[test]
fn hot_path_transmittance_matches_the_f64_path_on_a_grid() {
    let mut skies: Vec<(String, Sky)> = baked().iter().map(|(name, luts)| (name.to_string(), Sky::new(luts.clone()))).collect();
    skies.push(("committed earth".into(), Sky::earth()));
    let mut ground_rays = 0;
    for (name, sky) in &skies {
        let a = sky.atmosphere();
        let top = (a.top_radius - a.bottom_radius) as f32;
        for height in [0.0, 1.0, 300.0, 10_000.0, 0.5 * top, 0.99 * top, top, 2.0 * top] {
            let r = a.bottom_radius + (height as f64).min(top as f64);
            let horizon = horizon_mu(r, a.bottom_radius);
            let mut mus = vec![-1.0, 0.0, 1.0, horizon, horizon - 1e-6, horizon + 1e-6];
            mus.extend((0..=40).map(|i| -1.0 + 2.0 * i as f64 / 40.0));
            let views: Vec<Vec3> = mus.iter().enumerate().map(|(i, &mu)| direction(mu.clamp(-1.0, 1.0), 0.9 * i as f64)).collect();
            for &view in &views {
                let full = sky.sample(height, view, Vec3::Z, None).transmittance;
                hot_path_close(&format!("{name}: h {height} view {view}"), sky.transmittance(height, view, None), full).unwrap();
                ground_rays += sky.view_hits_ground(height, view) as usize;
            }
            for n in 0..=9 {
                let mut out = vec![Vec3::NAN; n];
                sky.transmittance_batch(height, &views[..n], &mut out);
                for (v, o) in views.iter().zip(&out) {
                    assert_eq!(*o, sky.transmittance(height, *v, None), "{name}: h {height} view {v}: batch of {n}");
                }
            }
            let mut out = vec![Vec3::NAN; views.len()];
            sky.transmittance_batch(height, &views, &mut out);
            for (v, o) in views.iter().zip(&out) {
                assert_eq!(*o, sky.transmittance(height, *v, None), "{name}: h {height} view {v}: batch of {}", views.len());
            }
        }
    }
    // Both kinds of rays were compared (the ground rays take the two-lookup branch).
    assert!(ground_rays > 500, "{ground_rays} ground rays");
}

/// The hot path on a set with multiple scattering (orders ≥ 2 added to the single
/// scattering): equal to the f64 path within [`hot_path_close`]'s bound over a grid of
/// heights (ground to space), views and suns (day, sunset, twilight, below the covered range).
#[test]
fn hot_path_carries_multiple_scattering() {
    use skylut::{IrradianceSizes, MultipleMethod, MultipleSizes};
    let mut options = small_options(Precision::Float);
    options.multiple = skylut_baker::bake::MultipleOptions {
        method: Some(MultipleMethod::Lut),
        sizes: MultipleSizes { nu: 2, mu_s: 8, mu: 16, r: 4 },
        irradiance_sizes: IrradianceSizes { mu_s: 8, r: 4 },
        directions: 4,
        psi_size: 8,
    };
    let luts = skylut_baker::bake_cpu(&Atmosphere::earth(), &options).0;
    assert!(luts.multiple().is_some());
    let sky = Sky::new(luts);
    let mut checked = 0;
    for height in [0.0f32, 1000.0, 60_000.0, 1e6] {
        for sun_zenith in [30.0f64, 89.0, 92.0, 120.0] {
            let sun = direction(sun_zenith.to_radians().cos(), 0.0);
            for i in 0..40 {
                let view = direction((PI * i as f64 / 39.0).cos(), 0.3 * i as f64);
                let full = sky.sample(height, view, sun, None);
                let what = format!("h {height} sun {sun_zenith} view {view}");
                hot_path_close(&what, sky.sky_radiance(height, view, sun), full.radiance).unwrap();
                checked += (full.radiance[1] > 0.0) as usize;
            }
        }
    }
    assert!(checked > 200, "{checked} lit rays");
}

proptest! {
    // The reference integrates every query from scratch: few cases, small sample counts.
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    /// `reference::sky_sample` at reduced sample counts.
    #[test]
    fn reference_sky_sample_is_finite_everywhere(q in any_query()) {
        let a = &baked()[q.atmosphere].1.atmosphere();
        let s = sky_sample(a, q.height, q.mu, q.mu_s, q.nu, q.distance, SMALL_SAMPLES);
        check_sample(&format!("{q:?}"), &s).map_err(TestCaseError::fail)?;
    }
}

/// Per atmosphere: it validates, its small CPU bake and GPU bake have finite non-negative
/// tables, and a grid of lookups through every API is finite and non-negative. Then the same
/// with multiple scattering (3 orders and Hillaire's LUT, CPU and GPU): the
/// multiple radiance and sky-irradiance tables finite and ≥ 0, and the lookups (which add
/// them) too — in 100× Earth's air the transfer f_ms of the LUT is close to 1 and the orders
/// carry light through optical depths beyond 10³.
#[test]
fn every_atmosphere_validates_and_bakes_finite_tables() {
    let gpu = skylut_baker::gpu::gpu_for_tests();
    assert_eq!(all().len(), ATMOSPHERES);
    for (name, a) in all() {
        a.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        let (cpu, report) = skylut_baker::bake_cpu(&a, &small_options(Precision::Half));
        check_tables(&format!("{name} cpu"), &cpu).unwrap();
        println!("{name}: cpu bake {:?}, notices {:?}", cpu.precision(), report.notices);
        if let Some(gpu) = &gpu {
            let (luts, report) = skylut_baker::bake_gpu(gpu, &a, &small_options(Precision::Half))
                .unwrap_or_else(|e| panic!("{name}: gpu bake: {e}"));
            check_tables(&format!("{name} gpu"), &luts).unwrap();
            println!("{name}: gpu bake {:?}, notices {:?}", luts.precision(), report.notices);
            lookup_grid(&format!("{name} gpu"), &luts);
        }
        lookup_grid(&format!("{name} cpu"), &cpu);
        for method in MULTIPLE_METHODS {
            let options = small_multiple_options(Precision::Half, method);
            let what = format!("{name} {}", method.name());
            let (cpu, _) = skylut_baker::bake_cpu(&a, &options);
            assert!(cpu.multiple().is_some(), "{what}: no multiple tables");
            check_tables(&format!("{what} cpu"), &cpu).unwrap();
            lookup_grid(&format!("{what} cpu"), &cpu);
            if let Some(gpu) = &gpu {
                let (luts, _) = skylut_baker::bake_gpu(gpu, &a, &options).unwrap_or_else(|e| panic!("{what}: gpu bake: {e}"));
                assert!(luts.multiple().is_some(), "{what}: no multiple tables on the GPU");
                check_tables(&format!("{what} gpu"), &luts).unwrap();
                lookup_grid(&format!("{what} gpu"), &luts);
            }
        }
    }
}

/// The multiple-scattering methods the stability checks bake: 3 orders run every path of the
/// orders (order 2 gathers single scattering over the sunlit ground, order 3 the previous
/// order over the ground lit by the sky), the LUT its own.
const MULTIPLE_METHODS: [MultipleMethod; 2] = [MultipleMethod::Orders(3), MultipleMethod::Lut];

/// Vacuum scatters nothing at any order: every multiple-scattering table, CPU and GPU, by
/// orders and by the LUT, is exactly zero (σ_s = 0 zeroes the density, the Ψ source and the
/// single scattering the sky irradiance gathers; the direct sun lights the ground, but with
/// no air nothing brings its reflection back into a table).
#[test]
fn vacuum_has_no_multiple_scattering() {
    let gpu = skylut_baker::gpu::gpu_for_tests();
    for method in MULTIPLE_METHODS {
        let options = small_multiple_options(Precision::Half, method);
        let mut bakes = vec![("cpu", skylut_baker::bake_cpu(&vacuum(), &options).0)];
        if let Some(gpu) = &gpu {
            bakes.push(("gpu", skylut_baker::bake_gpu(gpu, &vacuum(), &options).unwrap().0));
        }
        for (backend, luts) in bakes {
            let m = luts.multiple().unwrap_or_else(|| panic!("{backend} {}: no multiple tables", method.name()));
            assert!(m.radiance.iter().all(|t| *t == [0.0; 3]), "{backend} {}: vacuum multiple radiance not all zero", method.name());
            assert!(m.irradiance.iter().all(|t| *t == [0.0; 3]), "{backend} {}: vacuum sky irradiance not all zero", method.name());
        }
    }
}

/// Every lookup API over a coarse grid of the domain: finite, non-negative, T ∈ [0, 1].
fn lookup_grid(what: &str, luts: &Luts) {
    let a = luts.atmosphere();
    let sky = Sky::new(luts.clone());
    for height in [-1000.0, 0.0, 1.0, 0.5 * (a.top_radius - a.bottom_radius), a.top_radius - a.bottom_radius, 1e6, 1e8] {
        for view_zenith in (0..=12).map(|k| k as f64 * 15.0) {
            for sun_zenith in (0..=12).map(|k| k as f64 * 15.0) {
                let (mu, mu_s) = (view_zenith.to_radians().cos(), sun_zenith.to_radians().cos());
                let nu = view_sun_cosine(mu, mu_s, 1.0);
                let q = format!("{what} h {height} view {view_zenith} sun {sun_zenith}");
                for distance in [None, Some(10.0), Some(1e5), Some(f64::INFINITY)] {
                    assert_sample(&format!("{q} d {distance:?}"), &luts.sample(height, mu, mu_s, nu, distance));
                    for mode in AerialMode::ALL {
                        let ap = aerial_perspective(luts, mode, height, mu, mu_s, nu, distance.unwrap_or(f64::INFINITY)).unwrap();
                        assert_sample(&format!("{q} {mode} d {distance:?}"), &skylut::RaySample { radiance: ap.inscatter, transmittance: ap.transmittance });
                    }
                }
                let (view, sun) = (direction(mu, 0.0), direction(mu_s, 1.0));
                for v in [sky.sky_radiance(height as f32, view, sun), sky.transmittance(height as f32, view, None), sky.sun_irradiance(height as f32, sun), sky.sun_radiance(height as f32, sun)] {
                    assert!(v.is_finite() && v.min_element() >= 0.0, "{q}: {v}");
                }
            }
        }
    }
}

/// Vacuum: exactly no inscatter and transmittance exactly 1, from the tables (every API) and
/// from the reference.
#[test]
fn vacuum_scatters_nothing_and_transmits_everything() {
    let luts = &baked()[2].1;
    assert_eq!(baked()[2].0, "vacuum");
    assert!(luts.rayleigh().iter().chain(luts.mie()).all(|t| *t == [0.0; 3]), "vacuum inscatter table not all zero");
    assert!(luts.optical_depth().iter().all(|t| *t == [0.0; 3]), "vacuum optical depth not all zero");
    let sky = Sky::new(luts.clone());
    let top = luts.atmosphere().top_radius - luts.atmosphere().bottom_radius;
    for height in [-10.0, 0.0, 0.5 * top, top, 1e6, 1e8] {
        for view_zenith in [0.0, 60.0, 90.0, 91.0, 120.0, 180.0] {
            for sun_zenith in [0.0, 89.0, 90.0, 95.0, 150.0] {
                let (mu, mu_s) = (f64::to_radians(view_zenith).cos(), f64::to_radians(sun_zenith).cos());
                let nu = view_sun_cosine(mu, mu_s, 0.7);
                let what = format!("h {height} view {view_zenith} sun {sun_zenith}");
                for distance in [None, Some(1.0), Some(5e4), Some(f64::INFINITY)] {
                    let s = luts.sample(height, mu, mu_s, nu, distance);
                    assert_eq!((s.radiance, s.transmittance), ([0.0; 3], [1.0; 3]), "{what} {distance:?}");
                    let r = sky_sample(luts.atmosphere(), height, mu, mu_s, nu, distance, SMALL_SAMPLES);
                    assert_eq!((r.radiance, r.transmittance), ([0.0; 3], [1.0; 3]), "reference {what} {distance:?}");
                }
                for mode in AerialMode::ALL {
                    for distance in [1.0, 5e4, f64::INFINITY] {
                        let ap = aerial_perspective(luts, mode, height, mu, mu_s, nu, distance).unwrap();
                        assert_eq!((ap.inscatter, ap.transmittance), ([0.0; 3], [1.0; 3]), "{mode} {what} {distance}");
                    }
                }
                let view = direction(mu, 0.0);
                let sun = direction(mu_s, 0.7);
                assert_eq!(sky.sky_radiance(height as f32, view, sun), Vec3::ZERO, "{what}");
                assert_eq!(sky.transmittance(height as f32, view, None), Vec3::ONE, "{what}");
                // Unattenuated sunlight wherever the disk is above the horizon.
                let e = sky.sun_irradiance(height as f32, sun);
                if e != Vec3::ZERO {
                    let fraction = e.x as f64 / luts.atmosphere().solar_irradiance[0];
                    assert!(fraction > 0.0 && fraction <= 1.0 + 1e-6, "{what}: {e}");
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Half-float storage of the inscatter table (`skylut_baker::half_storage`, used by the bake's
// `finish`): every branch of the policy.

/// Earth, 100× Earth and Mars bake to half with no notice, and the policy's guarantee holds:
/// every value within 2³⁰ of the table's largest (`HALF_NEGLIGIBLE`) is stored within 2⁻⁸
/// relative of its float value, subnormal or not (the scale puts the max in (2¹³, 2¹⁴], so those
/// values are ≥ 2⁻¹⁷ scaled, where f16's absolute step 2⁻²⁴ is ≤ 2⁻⁷ of them, half of it the
/// rounding error).
#[test]
fn half_tables_keep_every_value_that_matters() {
    use skylut_baker::bake::HALF_NEGLIGIBLE;
    for (name, a) in [("earth", Atmosphere::earth()), ("dense100", dense(100.0)), ("mars", mars())] {
        let (half, report) = skylut_baker::bake_cpu(&a, &small_options(Precision::Half));
        let (float, _) = skylut_baker::bake_cpu(&a, &small_options(Precision::Float));
        assert_eq!(half.precision(), Precision::Half, "{name}");
        // (100× Earth is baked with the plain normalization model, which the bake says: not a
        // storage notice.)
        let storage: Vec<_> = report.notices.iter().filter(|n| !n.contains("normalization model")).collect();
        assert!(storage.is_empty(), "{name}: {storage:?}");
        let pairs = || half.rayleigh().iter().chain(half.mie()).flatten().zip(float.rayleigh().iter().chain(float.mie()).flatten());
        let max = float.rayleigh().iter().chain(float.mie()).flatten().fold(0.0f32, |m, v| m.max(*v));
        let mut subnormal = 0;
        for (&h, &f) in pairs() {
            if f > 0.0 && f >= max * HALF_NEGLIGIBLE {
                assert!(((h - f) / f).abs() <= 1.0 / 256.0, "{name}: {f} stored as {h} (max {max})");
                subnormal += (f * half.storage_scale() < 6.1e-5) as usize;
            }
        }
        println!("{name}: {subnormal} values that matter are f16 subnormals, all within 2^-8");
    }
}

/// A table too faint for any f32 scale (solar irradiance 10⁻⁴²: the largest stored value is
/// 3.0·10⁻⁴³, the default model's ratios peaking at ~0.3 per unit of solar irradiance, and
/// would need a scale beyond 2¹²⁷) would lose most of its values to f16 subnormals (47 % of
/// those that matter): it is stored as float, with a notice, and keeps its values exactly.
#[test]
fn faint_tables_are_stored_as_float_with_a_notice() {
    let a = Atmosphere { solar_irradiance: [1e-42; 3], ..Atmosphere::earth() };
    a.validate().unwrap();
    let (luts, report) = skylut_baker::bake_cpu(&a, &small_options(Precision::Half));
    assert_eq!(luts.precision(), Precision::Float);
    assert_eq!(luts.storage_scale(), 1.0);
    assert!(report.notices.iter().any(|n| n.contains("stored as float")), "{:?}", report.notices);
    check_tables("faint", &luts).unwrap();
    let (float, _) = skylut_baker::bake_cpu(&a, &small_options(Precision::Float));
    assert_eq!(luts.rayleigh(), float.rayleigh());
}

/// The branches on synthetic tables: non-finite or negative values (float), a few coarse
/// subnormals (half, with a notice), many (float), and an all-zero table (half, scale 1).
#[test]
fn half_storage_policy_branches() {
    use skylut_baker::bake::{HALF_BANDED_LIMIT, HALF_NEGLIGIBLE};
    use skylut_baker::half_storage;
    for bad in [f32::INFINITY, f32::NAN, -1.0] {
        let plan = half_storage(&[1.0, bad]);
        assert_eq!(plan.scale, None, "{bad}");
        assert!(plan.notice.unwrap().contains("stored as float"), "{bad}");
    }
    // The largest value 2⁻¹²⁰: the scale clamps at 2¹²⁷, leaving it at 2⁷; a value 2⁻²⁸ below it
    // (it matters: 2⁻²⁸ > HALF_NEGLIGIBLE) lands at 2⁻²¹ scaled, a subnormal with 2⁻⁴ error.
    let max = 2f32.powi(-120);
    let coarse = max * 2f32.powi(-28);
    assert!(coarse >= max * HALF_NEGLIGIBLE);
    let table = |n_coarse: usize| {
        let mut v = vec![max; 1000 - n_coarse];
        v.extend(std::iter::repeat_n(coarse, n_coarse));
        v
    };
    let few = (HALF_BANDED_LIMIT * 1000.0) as usize / 2;
    let plan = half_storage(&table(few));
    assert_eq!(plan.scale, Some(2f32.powi(127)));
    assert!(plan.notice.as_deref().unwrap().contains("kept as half"), "{plan:?}");
    let plan = half_storage(&table(4 * few));
    assert_eq!(plan.scale, None);
    assert!(plan.notice.as_deref().unwrap().contains("stored as float"), "{plan:?}");
    // Values that do not matter (2⁻³¹ below the max) may be subnormal without a notice.
    let mut v = vec![1.0f32; 10];
    v.push(2f32.powi(-31));
    assert_eq!(half_storage(&v).notice, None);
    assert_eq!(half_storage(&[0.0; 4]), skylut_baker::HalfStorage { scale: Some(1.0), notice: None });
    // The largest value lands in (2¹³, 2¹⁴].
    for max in [1e-30f32, 0.5, 16384.0, 3e38] {
        let scaled = max * half_storage(&[max]).scale.unwrap();
        assert!(scaled > 8192.0 && scaled <= 16384.0, "{max}: {scaled}");
    }
}

// ---------------------------------------------------------------------------------------------
// Tables against the reference in the extreme atmospheres.

/// Dense, thin (Mars), tiny, huge and steep atmospheres: at the tables' texel centres a lookup
/// must return what the bake integrated there, so the tables agree with the reference
/// quadrature run at the bake's counts (for the inscatter the bake's own float64 quadrature,
/// `skylut_baker::bake::cpu::texel_single_scattering`, reading the same optical-depth table): the optical depth to 10⁻⁶
/// relative (f32 storage, 6·10⁻⁸, plus the mapping's f64 round trip), the sky-ray inscatter to
/// 10⁻³ relative (f16 storage rounds by ≤ 2⁻¹² ≈ 2.4·10⁻⁴; the normalization is recomputed
/// from the same (r, μ)) plus 10⁻⁹ of the largest value. This checks the mapping, its inverse,
/// the storage scale and the normalization round trip at those geometries and optical depths
/// (no 0/0, no underflow), without the tables' interpolation error. Not more: away from texel
/// centres the small tables' error depends on their sizes (the sized accuracy study is Earth's,
/// `accuracy.rs` and the README); for 100× Earth, interpolating between texels whose
/// transmittances differ by e⁻⁵⁰ has no meaningful relative tolerance; and in media opaque
/// within a quadrature interval the bake's quadrature itself is unresolved (`extremes.rs`,
/// eq. 9's S → ∞), so agreement with the converged reference is not expected there.
#[test]
fn tables_match_the_reference_at_texel_centres() {
    use skylut::geometry::distance_to_top;
    use skylut::mapping::{inscatter_texel, optical_depth_r_mu};
    use skylut_baker::bake::cpu::texel_single_scattering;
    use skylut_baker::bake::quadrature::{gauss_legendre, ViewProfile};
    use skylut_baker::reference::optical_depth;
    for name in ["mars", "dense10", "dense100", "tiny", "huge", "steep"] {
        let a = &all().into_iter().find(|(n, _)| *n == name).unwrap().1;
        // One ν slice (the pure 3D table, ν = μ·μs at the texels): with several, a texel's ν
        // is clamped to what its μ and μs allow, so a lookup there blends in other slices.
        let options = skylut_baker::BakeOptions { sizes: skylut::LutSizes { inscatter_nu: 1, ..SMALL_SIZES }, ..small_options(Precision::Half) };
        let luts = &skylut_baker::bake_cpu(a, &options).0;
        let planet = luts.planet();
        let s = luts.sizes();
        for (i, j) in [(3, 0), (10, 3), (20, 5), (31, 7)] {
            let uv = [(i as f64 + 0.5) / s.optical_depth_mu as f64, (j as f64 + 0.5) / s.optical_depth_r as f64];
            let (r, mu) = optical_depth_r_mu(&planet, uv, &s);
            let want = optical_depth(a, r, mu, distance_to_top(r, mu, a.top_radius), SMALL_SAMPLES.optical_depth);
            let got = luts.optical_depth_to_top(r, mu);
            for c in 0..3 {
                assert!((got[c] - want[c]).abs() <= 1e-6 * want[c] + 1e-30, "{name} od ({i}, {j}) c {c}: {got:?} vs {want:?}");
            }
        }
        // (got, want, what) for every compared texel and channel.
        let mut pairs = Vec::new();
        for x in [1, s.inscatter_mu_s / 2, s.inscatter_mu_s - 1] {
            for slice in 0..s.inscatter_nu {
                // Sky rays only, away from the grazing row (whose f32/f64 geometry is
                // ill-conditioned, see wgsl_mapping.rs); ground rays are covered by the GPU-vs-CPU
                // and accuracy tests.
                for y in [s.inscatter_mu / 2 + 2, s.inscatter_mu / 2 + 5, s.inscatter_mu - 1] {
                    for z in 0..s.inscatter_r {
                        let t = inscatter_texel(&planet, [slice * s.inscatter_mu_s + x, y, z], &s);
                        let (rayleigh, mie) = luts.inscatter(t.r, t.mu, t.mu_s, t.nu, t.ray_hits_ground);
                        let profile = ViewProfile::new(luts.atmosphere(), t.r, t.mu, t.ray_length);
                        let (want_r, want_m) = texel_single_scattering(luts, &t, &profile, &gauss_legendre(options.samples.view), &options);
                        for c in 0..3 {
                            pairs.push((rayleigh[c], want_r[c], format!("rayleigh texel ({slice}, {x}, {y}, {z}) c {c} {t:?}")));
                            pairs.push((mie[c], want_m[c], format!("mie texel ({slice}, {x}, {y}, {z}) c {c} {t:?}")));
                        }
                    }
                }
            }
        }
        // Absolute floor: values more than 2³⁰ below the largest are outside what f16 keeps
        // next to it, and the mapping's f64 round trip leaves ~10⁻¹⁵ weights on neighbours.
        let floor = 1e-9 * pairs.iter().fold(0.0f64, |m, p| m.max(p.1));
        for (got, want, what) in &pairs {
            assert!((got - want).abs() <= 1e-3 * want + floor, "{name} {what}: {got} vs {want}");
        }
        let compared = pairs.len() / 6;
        assert_eq!(compared, 36, "{name}");
    }
}

// ---------------------------------------------------------------------------------------------
// The GPU runtime passes (WGSL twins of the lookups) on the extreme atmospheres.

/// The sky pass and every aerial-perspective pass on the GPU give finite, non-negative pixels
/// for every extreme atmosphere (the CPU twins are compared with them on Earth in `render.rs`
/// and `aerial_gpu.rs`): panoramas from the ground, 10 m, mid-atmosphere, the top and space,
/// sun high and below the horizon, distances from 0 to 10³⁰ m and +∞.
#[test]
fn gpu_passes_are_finite_on_every_atmosphere() {
    use skylut::aerial_gpu::AerialRenderer;
    use skylut::render::{HeadlessGpu, Projection, SkyRenderer, SkyView};
    if skylut_baker::gpu::gpu_for_tests().is_none() {
        return;
    }
    let gpu = HeadlessGpu::new().expect("gpu_for_tests found an adapter, so must HeadlessGpu");
    // Earth's and the paper's passes are covered there; 10× Earth lies between Earth and 100×.
    for (name, luts) in baked().iter().filter(|(n, _)| !["earth", "paper", "dense10"].contains(n)) {
        let a = luts.atmosphere();
        let top = (a.top_radius - a.bottom_radius) as f32;
        let sky = SkyRenderer::new(&gpu.device, &gpu.queue, luts, wgpu::TextureFormat::Rgba32Float).unwrap();
        let aerial: Vec<AerialRenderer> = AerialMode::ALL
            .into_iter()
            .map(|mode| AerialRenderer::new(&gpu.device, &gpu.queue, luts, mode, wgpu::TextureFormat::Rgba32Float).unwrap())
            .collect();
        for height in [0.0, 10.0, top, 1e6] {
            for sun_zenith in [30.0f32, 95.0] {
                let z = sun_zenith.to_radians();
                let view = SkyView {
                    projection: Projection::Panorama,
                    width: 24,
                    height: 12,
                    height_m: height,
                    orientation: skylut::glam::Quat::IDENTITY,
                    sun_direction: Vec3::new(z.sin() * 0.6, z.sin() * 0.8, z.cos()),
                    exposure: 1.0,
                };
                let what = format!("{name} h {height} sun {sun_zenith}");
                let image = gpu.render_to_image(&sky, &view).unwrap();
                assert!(image.iter().flatten().all(|v| v.is_finite() && *v >= 0.0), "{what}: sky pass");
                let n = (view.width * view.height) as usize;
                let colour = vec![[0.01f32, 0.02, 0.03, 1.0]; n];
                let distance: Vec<f32> = (0..n)
                    .map(|i| match i % 7 {
                        0 => 0.0,
                        1 => f32::INFINITY,
                        2 => 1e30,
                        k => 10f32.powi(k as i32 - 1),
                    })
                    .collect();
                for renderer in &aerial {
                    let out = renderer.apply_to_image(&gpu, &view, &colour, &distance).unwrap();
                    let bad = out.iter().position(|p| !p.iter().all(|v| v.is_finite() && *v >= 0.0));
                    assert!(bad.is_none(), "{what} {}: pixel {:?} = {:?}", renderer.mode(), bad, bad.map(|i| out[i]));
                }
            }
        }
    }
}
