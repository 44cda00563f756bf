//! Measuring a baked set against the float64 reference over a fixed, documented query set.
//!
//! The query set ([`standard_queries`]) is deterministic: a fixed-seed generator draws view
//! heights (half from the fixed levels 0, 10, 100, 1 000, 3 000, 10 000, 20 000, 50 000 and
//! 99 000 m, half uniform in 0–100 km), view zeniths (30 % within ±1° of the local horizon,
//! the rest uniform over 0–180°), sun zeniths uniform over 0–102° and azimuths uniform over
//! 0–180°. Errors are relative, per channel, against [`reference::sky_sample`] at
//! [`Samples::REFERENCE`].

use crate::reference::{self, Samples};
use rayon::prelude::*;
use skylut::geometry::view_sun_cosine;
use skylut::{Atmosphere, Luts, RaySample};

/// One query: viewer height, view zenith, sun zenith, view–sun azimuth (all degrees but height, m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Query {
    pub height_m: f64,
    pub view_zenith_deg: f64,
    pub sun_zenith_deg: f64,
    pub azimuth_deg: f64,
}

impl Query {
    /// (μ, μs, ν) of the query.
    pub fn cosines(&self) -> (f64, f64, f64) {
        let mu = self.view_zenith_deg.to_radians().cos();
        let mu_s = self.sun_zenith_deg.to_radians().cos();
        (mu, mu_s, view_sun_cosine(mu, mu_s, self.azimuth_deg.to_radians()))
    }

    /// Zenith angle of the local horizon seen from this height (degrees).
    pub fn horizon_zenith_deg(&self, bottom_radius: f64) -> f64 {
        90.0 + (bottom_radius / (bottom_radius + self.height_m.max(0.0))).acos().to_degrees()
    }
}

/// A small fixed-seed generator (SplitMix64), so the query set is the same everywhere.
struct SplitMix(u64);

impl SplitMix {
    fn next_unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The standard query set of `n` queries for a planet of radius `bottom_radius` (see the
/// module doc). Heights stay inside 0–100 km.
pub fn standard_queries(n: usize, bottom_radius: f64) -> Vec<Query> {
    const LEVELS: [f64; 9] = [0.0, 10.0, 100.0, 1000.0, 3000.0, 10_000.0, 20_000.0, 50_000.0, 99_000.0];
    let mut rng = SplitMix(0x5eed_2013);
    (0..n)
        .map(|i| {
            let height_m = if i % 2 == 1 {
                LEVELS[(rng.next_unit() * LEVELS.len() as f64) as usize % LEVELS.len()]
            } else {
                rng.next_unit() * 100_000.0
            };
            let probe = Query { height_m, view_zenith_deg: 0.0, sun_zenith_deg: 0.0, azimuth_deg: 0.0 };
            let view_zenith_deg = if rng.next_unit() < 0.3 {
                (probe.horizon_zenith_deg(bottom_radius) + (2.0 * rng.next_unit() - 1.0)).clamp(0.0, 180.0)
            } else {
                rng.next_unit() * 180.0
            };
            Query { height_m, view_zenith_deg, sun_zenith_deg: rng.next_unit() * 102.0, azimuth_deg: rng.next_unit() * 180.0 }
        })
        .collect()
}

/// The dense low-sun query set of `n` queries (issue 8's sunset/twilight groups; the
/// standard set draws sun zeniths over 0–102°, so sunset is ~10 % of it and the horizon band
/// at sunset ~3 %): sun zeniths uniform over 80–102°, a third of the views within ±1° of the
/// local horizon (the rest uniform over 0–180°), heights half from the fixed levels of
/// [`standard_queries`] with the ground twice as likely (ground viewers are most of the
/// users) and half uniform in 0–100 km, azimuths uniform over 0–180°. Its own seed, so it
/// shares no draws with the standard set.
pub fn low_sun_queries(n: usize, bottom_radius: f64) -> Vec<Query> {
    const LEVELS: [f64; 10] = [0.0, 0.0, 10.0, 100.0, 1000.0, 3000.0, 10_000.0, 20_000.0, 50_000.0, 99_000.0];
    let mut rng = SplitMix(0x5005_e7_2026);
    (0..n)
        .map(|i| {
            let height_m = if i % 2 == 1 {
                LEVELS[(rng.next_unit() * LEVELS.len() as f64) as usize % LEVELS.len()]
            } else {
                rng.next_unit() * 100_000.0
            };
            let probe = Query { height_m, view_zenith_deg: 0.0, sun_zenith_deg: 0.0, azimuth_deg: 0.0 };
            let view_zenith_deg = if i % 3 == 0 {
                (probe.horizon_zenith_deg(bottom_radius) + (2.0 * rng.next_unit() - 1.0)).clamp(0.0, 180.0)
            } else {
                rng.next_unit() * 180.0
            };
            Query { height_m, view_zenith_deg, sun_zenith_deg: 80.0 + 22.0 * rng.next_unit(), azimuth_deg: rng.next_unit() * 180.0 }
        })
        .collect()
}

/// The tables' single-scattering answer to a query (no distance: the whole ray), what the
/// float64 single-scattering reference is compared with; a set's multiple scattering is
/// measured against the path tracer instead (`crate::multiple_study`).
pub fn lut_sample(luts: &Luts, q: &Query) -> RaySample {
    let (mu, mu_s, nu) = q.cosines();
    luts.sample_single(q.height_m, mu, mu_s, nu, None)
}

/// The reference answer to each query, in parallel.
pub fn reference_samples(atmosphere: &Atmosphere, queries: &[Query], samples: Samples) -> Vec<RaySample> {
    queries
        .par_iter()
        .map(|q| {
            let (mu, mu_s, nu) = q.cosines();
            reference::sky_sample(atmosphere, q.height_m, mu, mu_s, nu, None, samples)
        })
        .collect()
}

/// RMS, 99th percentile and maximum of a set of relative errors.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ErrorStats {
    pub count: usize,
    pub rms: f64,
    pub p99: f64,
    pub max: f64,
}

impl ErrorStats {
    pub fn of(errors: &[f64]) -> ErrorStats {
        if errors.is_empty() {
            return ErrorStats::default();
        }
        let mut sorted = errors.to_vec();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        ErrorStats {
            count: n,
            rms: (sorted.iter().map(|e| e * e).sum::<f64>() / n as f64).sqrt(),
            p99: sorted[((0.99 * n as f64) as usize).min(n - 1)],
            max: sorted[n - 1],
        }
    }
}

impl std::fmt::Display for ErrorStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "n = {}, RMS {:.3} %, p99 {:.3} %, max {:.3} %", self.count, 100.0 * self.rms, 100.0 * self.p99, 100.0 * self.max)
    }
}

/// [`ErrorStats`] of the relative errors of (value, reference) pairs, per channel, where the
/// reference is above `fraction` of the largest reference value among the pairs.
pub fn error_stats_above_peak(pairs: &[([f64; 3], [f64; 3])], fraction: f64) -> ErrorStats {
    let peak = pairs.iter().flat_map(|(_, r)| r.iter().copied()).fold(0.0, f64::max);
    let errors: Vec<f64> = pairs.iter().flat_map(|&(value, reference)| relative_errors(value, reference, fraction * peak)).collect();
    ErrorStats::of(&errors)
}

/// The cases of the sky-view comparison (`tests/tests/sky_view.rs`, which asserts on them, and
/// `baker/examples/sky_view_study.rs`, which measures variants on them): name, viewer height
/// (m) and sun zenith (degrees).
pub const SKY_VIEW_CASES: [(&str, f32, f64); 6] = [
    ("day, ground, sun 45°", 2.0, 45.0),
    ("day, 5 km, sun 30°", 5000.0, 30.0),
    ("day, 5 km, sun 45°", 5000.0, 45.0),
    ("sunset, ground, sun 88°", 2.0, 88.0),
    ("sunset, ground, sun 90°", 2.0, 90.0),
    ("twilight, ground, sun 94°", 2.0, 94.0),
];

/// The view directions of a sky-view case for a viewer at `height` (m) and the sun towards
/// `sun`: 18 zenith angles from the zenith to 1° above the horizon (denser towards it) × 13
/// azimuths over 0–180°, without those within 3 sun radii of the sun (the reference excludes
/// the disk).
pub fn sky_view_case_views(atmosphere: &Atmosphere, height: f64, sun: skylut::glam::Vec3) -> Vec<skylut::glam::Vec3> {
    use skylut::glam::Vec3;
    let horizon = skylut::geometry::horizon_mu(atmosphere.bottom_radius + height, atmosphere.bottom_radius).acos();
    let mut views = Vec::new();
    for i in 0..18 {
        let x = i as f64 / 17.0;
        let zenith = (horizon - 1f64.to_radians()) * (1.0 - (1.0 - x) * (1.0 - x));
        for j in 0..13 {
            let azimuth = std::f64::consts::PI * j as f64 / 12.0;
            let view = Vec3::new((zenith.sin() * azimuth.cos()) as f32, (zenith.sin() * azimuth.sin()) as f32, zenith.cos() as f32);
            if view.as_dvec3().angle_between(sun.as_dvec3()) >= 3.0 * atmosphere.sun_angular_radius {
                views.push(view);
            }
        }
    }
    views
}

/// Relative error |a − b| / b per channel, for channels where the reference `b` is above `floor`.
pub fn relative_errors(a: [f64; 3], b: [f64; 3], floor: f64) -> impl Iterator<Item = f64> {
    (0..3).filter(move |&c| b[c] > floor).map(move |c| (a[c] - b[c]).abs() / b[c])
}
