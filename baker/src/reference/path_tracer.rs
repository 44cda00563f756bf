//! A float64 Monte Carlo path tracer: the truth for all orders of scattering, which the
//! multiple-scattering tables are measured against.
//!
//! ## What it estimates
//! The same atmosphere as [`super::sky_sample`] (Rayleigh, Mie with its absorption, ozone as
//! absorption, the `mie_enabled` / `ozone_enabled` switches, a spherical planet) over a
//! Lambertian ground of albedo `ground_albedo`. A query's radiance is the light scattered in
//! along the view ray (W m⁻² sr⁻¹ nm⁻¹, the sun disk excluded): by default *without* the
//! ground's own surface radiance where the view ray meets the ground (the tables' inscatter),
//! optionally with it ([`PathTracerSettings::include_ground_radiance`], for energy checks).
//! It is split into the single-scattering part (sunlight scattered once, at the first vertex
//! of the view ray: directly comparable with [`super::sky_sample`]) and orders ≥ 2 (every
//! longer path, ground reflections included, a ground reflection counting as one order).
//!
//! ## How (every step unbiased)
//! One path carries the three channels together, with a throughput per channel.
//! - **Free paths.** Along a segment [0, d] from a vertex (to the ground or the top) the next
//!   vertex is drawn *inside* the segment from a known piecewise-constant density p(t) over
//!   bins that follow the air's density (a proposal; any p > 0 where σs > 0 is unbiased), and
//!   the transmittance T(0, t) is estimated without bias by *residual ratio tracking*
//!   (Novák, Selle & Jarosz 2014): a control extinction σ_c (the extinction at the proposal's
//!   nodes, interpolated log-linearly) whose optical depth is known in closed form, times
//!   ∏(1 − (σₜ − σ_c)(xᵢ)/μ) over the points of a Poisson process of rate μ; since
//!   E[∏(1 − f(xᵢ)/μ)] = exp(−∫f) for any μ > 0, the estimate is exact in expectation, and
//!   the control keeps it quiet. (Plain ratio tracking with the majorant
//!   σ̄ = maxᶜ(βᴿ + βᴹₑₓₜ + βᴼ), which bounds σₜ at every altitude since every density is
//!   clamped to [0, 1] — the ozone tent's 25 km peak included — is kept for segments without
//!   a proposal and checked in the unit tests.) The throughput takes
//!   T̂(0, t)/p(t), so absorption (Mie's and ozone's) is carried by weight. On a ray that
//!   meets the ground the ground is chosen instead with a known probability 1 − Pₘ (its
//!   throughput T̂(0, d)/(1 − Pₘ)). The proposal mixes the next-event integrand σs·p·T·T_sun
//!   (so vertices fall where the air is sunlit: in twilight most of it is in the planet's
//!   shadow), σs·T and a uniform floor; for the view ray, whose segment is the same for every
//!   path of a query, it is built once per query on ~200 bins, for the later segments on 16
//!   (its T_sun then from a coarse 4-interval quadrature: it is only a proposal).
//! - **Collision.** Rayleigh or Mie lobe chosen with a channel-independent probability
//!   qᴿ = Σβᴿ/Σ(βᴿ + βᴹ); the new direction is sampled exactly from the chosen phase function
//!   (Rayleigh by inverting its cubic CDF, Henyey–Greenstein by inversion, Cornette–Shanks by
//!   rejection from Henyey–Greenstein with acceptance (1 + ν²)/2), and each channel's
//!   throughput takes (βᴿ pᴿ + βᴹ pᴹ)/(qᴿ pᴿ + (1 − qᴿ) pᴹ): the one-sample mixture estimator.
//! - **Ground.** Lambertian: cosine-weighted new direction, throughput × albedo.
//! - **Next-event estimation** towards the sun at every vertex: E_sun·T_sun (with the
//!   visible fraction of the disk and the planet's shadow: [`super::sun_transmittance`] at
//!   [`PathTracerSettings::sun_samples`] Simpson intervals per piece, the sun ray split at the
//!   density profiles' kinks as the reference does: a deterministic quadrature whose error,
//!   ≤ 3.6·10⁻⁶ relative at the default 32 intervals, is checked to be ≪ the noise) × the
//!   phase mix at a scattering vertex, or
//!   albedo/π·max(μs, 0) at the ground (the direct irradiance convention of
//!   `skylut::Luts::sun_irradiance`).
//! - **Russian roulette** from the second vertex on: survival probability min(1, max throughput
//!   / max throughput after the first vertex), the survivors' throughput divided by it.
//!
//! ## Determinism
//! Paths are traced in fixed chunks of [`CHUNK`] paths; chunk k's generator (SplitMix64) is
//! seeded from (seed, k), and the chunks' sums are added in chunk order, so the result depends
//! on the seed and the path count only, never on the number of threads (rayon).

use super::{kink_altitudes, ray_length, ray_nodes, sun_transmittance, sun_transmittance_split};
use rayon::prelude::*;
use skylut::geometry::{altitude_along_ray, distance_to_bottom, distance_to_top, ray_hits_ground};
use skylut::glam::DVec3;
use skylut::phase::{mie_phase, rayleigh_phase};
use skylut::{Atmosphere, MiePhase};
use std::f64::consts::PI;

pub use super::path_traced_cache::{load_path_traced, load_path_traced_irradiance, PathTracedIrradianceRow, PathTracedRow};

/// Paths per chunk: the unit of work and of seeding.
pub const CHUNK: u64 = 1024;

/// How many paths, which seed, and what to count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathTracerSettings {
    /// Number of paths (≥ 2 for a standard error).
    pub paths: u64,
    /// Seed of the random numbers (with the path count, it fixes the result).
    pub seed: u64,
    /// Simpson intervals per piece of each next-event sun ray ([`super::sun_transmittance`]).
    pub sun_samples: u32,
    /// Whether a view ray that meets the ground also counts the ground's own surface radiance
    /// (reflected sun and sky light), which lands in `multiple`. Off: the tables' inscatter.
    pub include_ground_radiance: bool,
    /// The highest order traced (1: single scattering only; `u32::MAX`: all).
    pub max_order: u32,
}

impl PathTracerSettings {
    /// All orders, `paths` paths, seed `seed`, 32 Simpson intervals per sun-ray piece (its
    /// error, < 4·10⁻⁶ relative where T_sun > 10⁻⁴, is ≪ the noise: `tests/tests/path_tracer.rs`),
    /// no ground surface radiance.
    pub fn new(paths: u64, seed: u64) -> PathTracerSettings {
        PathTracerSettings { paths, seed, sun_samples: 32, include_ground_radiance: false, max_order: u32::MAX }
    }
}

/// A Monte Carlo estimate per channel with its standard error (same units).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Estimate {
    pub mean: [f64; 3],
    pub standard_error: [f64; 3],
}

impl Estimate {
    /// Relative standard error of channel `c` (SE / mean; infinite for a zero mean with noise).
    pub fn relative_error(&self, c: usize) -> f64 {
        if self.mean[c] == 0.0 && self.standard_error[c] == 0.0 { 0.0 } else { self.standard_error[c] / self.mean[c].abs() }
    }
}

/// A path-traced sky radiance (W m⁻² sr⁻¹ nm⁻¹): total = single + multiple.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PathTracedRadiance {
    pub total: Estimate,
    /// Single scattering: the sun's light scattered once, at the view ray's first vertex.
    pub single: Estimate,
    /// Orders ≥ 2, ground reflections included (and the ground's surface radiance when
    /// [`PathTracerSettings::include_ground_radiance`] is on).
    pub multiple: Estimate,
    pub paths: u64,
}

/// Irradiance (W m⁻² nm⁻¹) on a horizontal surface facing up.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PathTracedIrradiance {
    /// The direct sun: E_sun·T_sun·(visible fraction)·max(μs, 0), deterministic (its standard
    /// error is 0; the quadrature is [`super::sun_transmittance`]'s).
    pub direct: Estimate,
    /// The sky's light, all orders, path traced: π·E[L] over cosine-weighted directions.
    pub sky: Estimate,
    pub paths: u64,
}

/// A small fast generator: SplitMix64 (Steele, Lea & Flood 2014), which passes BigCrush.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// The generator of chunk `stream` for `seed`.
    pub fn for_chunk(seed: u64, stream: u64) -> SplitMix64 {
        let mut g = SplitMix64(seed);
        let a = g.next_u64();
        SplitMix64(a ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03).rotate_left(17)).warmed()
    }

    fn warmed(mut self) -> SplitMix64 {
        self.next_u64();
        self
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in (0, 1] (for logarithms).
    fn open_uniform(&mut self) -> f64 {
        1.0 - self.uniform()
    }
}

/// Scattering and extinction coefficients (m⁻¹, RGB) at one altitude.
#[derive(Clone, Copy, Debug)]
struct Medium {
    rayleigh: [f64; 3],
    mie: [f64; 3],
    extinction: [f64; 3],
}

/// The coefficients at altitude `h` (m), each density profile evaluated once.
fn medium_at(atmosphere: &Atmosphere, h: f64) -> Medium {
    let a = atmosphere;
    let rho_r = a.rayleigh_density.density(h);
    let rho_m = if a.mie_enabled { a.mie_density.density(h) } else { 0.0 };
    let rho_o = if a.ozone_enabled { a.absorption_density.density(h) } else { 0.0 };
    Medium {
        rayleigh: std::array::from_fn(|c| a.rayleigh_scattering[c] * rho_r),
        mie: std::array::from_fn(|c| a.mie_scattering[c] * rho_m),
        extinction: std::array::from_fn(|c| {
            a.rayleigh_scattering[c] * rho_r + a.mie_extinction[c] * rho_m + a.absorption_extinction[c] * rho_o
        }),
    }
}

/// Majorant of the extinction (m⁻¹) over all altitudes and channels: every density is ≤ 1.
pub fn extinction_majorant(atmosphere: &Atmosphere) -> f64 {
    let a = atmosphere;
    let mie = if a.mie_enabled { 1.0 } else { 0.0 };
    let ozone = if a.ozone_enabled { 1.0 } else { 0.0 };
    (0..3)
        .map(|c| a.rayleigh_scattering[c] + mie * a.mie_extinction[c].max(0.0) + ozone * a.absorption_extinction[c].max(0.0))
        .fold(0.0, f64::max)
}

/// Direct sunlight on a horizontal surface at radius `r` (m), sun at zenith cosine `mu_s`
/// (W m⁻² nm⁻¹): E_sun·T_sun·(visible fraction)·max(μs, 0).
pub fn direct_irradiance(atmosphere: &Atmosphere, r: f64, mu_s: f64, sun_samples: u32) -> [f64; 3] {
    let t = sun_transmittance_split(atmosphere, r, mu_s, sun_samples, &kink_altitudes(atmosphere));
    std::array::from_fn(|c| atmosphere.solar_irradiance[c] * t[c] * mu_s.max(0.0))
}

/// The sun's transmittance (with the visible fraction and the planet's shadow) that the
/// next-event estimates use: [`super::sun_transmittance`] with the sun ray split at the
/// density profiles' kinks, `n` Simpson intervals per piece.
pub fn next_event_sun_transmittance(atmosphere: &Atmosphere, r: f64, mu_s: f64, n: u32) -> [f64; 3] {
    sun_transmittance_split(atmosphere, r, mu_s, n, &kink_altitudes(atmosphere))
}

/// The scattering phase of a vertex per channel: βᴿ pᴿ(ν) + βᴹ pᴹ(ν) (m⁻¹ sr⁻¹).
fn scattering_phase(atmosphere: &Atmosphere, m: &Medium, nu: f64) -> [f64; 3] {
    let p_r = rayleigh_phase(nu);
    let p_m = mie_phase(atmosphere.mie_phase, atmosphere.mie_g, nu);
    std::array::from_fn(|c| m.rayleigh[c] * p_r + m.mie[c] * p_m)
}

/// A cosine ν drawn from the Rayleigh phase function (pdf ∝ 1 + ν²), by inverting its CDF:
/// ν³ + 3ν = 8ξ − 4, solved by Cardano's formula.
pub fn sample_rayleigh_cosine(xi: f64) -> f64 {
    let z = 4.0 * xi - 2.0;
    let u = (z + (z * z + 1.0).sqrt()).cbrt();
    (u - 1.0 / u).clamp(-1.0, 1.0)
}

/// A cosine drawn from Henyey–Greenstein with asymmetry `g`, by inversion.
pub fn sample_henyey_greenstein_cosine(g: f64, xi: f64) -> f64 {
    if g.abs() < 1e-9 {
        return 2.0 * xi - 1.0;
    }
    let s = (1.0 - g * g) / (1.0 - g + 2.0 * g * xi);
    ((1.0 + g * g - s * s) / (2.0 * g)).clamp(-1.0, 1.0)
}

/// A cosine drawn from the Mie phase function of the chosen model (Cornette–Shanks by
/// rejection from Henyey–Greenstein: CS/HG ∝ 1 + ν², accepted with probability (1 + ν²)/2).
pub fn sample_mie_cosine(model: MiePhase, g: f64, rng: &mut SplitMix64) -> f64 {
    loop {
        let nu = sample_henyey_greenstein_cosine(g, rng.uniform());
        match model {
            MiePhase::HenyeyGreenstein => return nu,
            MiePhase::CornetteShanks => {
                if 2.0 * rng.uniform() < 1.0 + nu * nu {
                    return nu;
                }
            }
        }
    }
}

/// The unit vector at cosine `cos_theta` from `axis`, at azimuth `phi` around it.
fn rotate_about(axis: DVec3, cos_theta: f64, phi: f64) -> DVec3 {
    let (t, b) = axis.any_orthonormal_pair();
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    (axis * cos_theta + (t * phi.cos() + b * phi.sin()) * sin_theta).normalize()
}

/// A piecewise-constant density over bins [bounds[k], bounds[k+1]] of a segment, with its
/// cumulative masses (cdf[0] = 0, last = 1); every bin of positive width has positive mass.
#[derive(Clone, Debug)]
struct SegmentPdf {
    bounds: Vec<f64>,
    cdf: Vec<f64>,
}

impl SegmentPdf {
    /// From node values f ≥ 0 at `bounds` (trapezoid masses), mixed with `uniform` of the
    /// uniform density so that no bin is left out.
    fn from_values(bounds: Vec<f64>, f: &[f64], uniform: f64) -> SegmentPdf {
        let d = bounds[bounds.len() - 1] - bounds[0];
        let masses: Vec<f64> = bounds.windows(2).enumerate().map(|(k, w)| 0.5 * (f[k] + f[k + 1]) * (w[1] - w[0])).collect();
        let total: f64 = masses.iter().sum();
        let mut cdf = Vec::with_capacity(bounds.len());
        cdf.push(0.0);
        let mut acc = 0.0;
        for (k, m) in masses.iter().enumerate() {
            let width = (bounds[k + 1] - bounds[k]) / d;
            acc += if total > 0.0 && total.is_finite() { (1.0 - uniform) * m / total + uniform * width } else { width };
            cdf.push(acc);
        }
        let last = acc;
        for c in cdf.iter_mut() {
            *c /= last;
        }
        SegmentPdf { bounds, cdf }
    }

    /// A distance t and its density p(t) (m⁻¹).
    fn sample(&self, rng: &mut SplitMix64) -> (f64, f64) {
        let u = rng.uniform();
        // First k with cdf[k + 1] > u.
        let k = self.cdf.partition_point(|&c| c <= u).clamp(1, self.cdf.len() - 1) - 1;
        let mass = self.cdf[k + 1] - self.cdf[k];
        let width = self.bounds[k + 1] - self.bounds[k];
        let x = ((u - self.cdf[k]) / mass).clamp(0.0, 1.0);
        (self.bounds[k] + x * width, mass / width)
    }
}

/// Increasing distinct node positions of [0, d] on ray (r, μ), crowded at its lowest point
/// (the reference's quadratic mapping), `n` intervals per piece.
fn segment_bounds(r: f64, mu: f64, d: f64, n: u32) -> Vec<f64> {
    let mut t: Vec<f64> = ray_nodes(r, mu, d, n).into_iter().map(|(t, _)| t).collect();
    t.dedup_by(|a, b| *a <= *b);
    if t.len() < 2 || t[0] > 0.0 {
        t.insert(0, 0.0);
    }
    if t.len() < 2 {
        t.push(d);
    }
    t
}

/// The control extinction of a segment for residual ratio tracking (Novák, Selle & Jarosz
/// 2014): the extinction at the proposal's nodes, interpolated log-linearly in t within each
/// bin (linearly where a node's extinction is 0), whose optical depth is known in closed form.
/// The transmittance estimate is T_c(0, t)·∏ᵢ(1 − (σₜ(xᵢ) − σ_c(xᵢ))/μ) over the points xᵢ of a
/// Poisson process of rate μ on [0, t]: for any μ > 0, E[∏(1 − f(xᵢ)/μ)] = exp(−∫f), so it is
/// unbiased whatever the control; the control only makes it quiet (μ is twice the largest
/// residual seen at the bins' midpoints, so the factors stay near 1 and few points are drawn).
#[derive(Clone, Debug)]
struct Control {
    r: f64,
    mu: f64,
    bounds: Vec<f64>,
    sigma: Vec<[f64; 3]>,
    /// Control optical depth from 0 to each node.
    tau: Vec<[f64; 3]>,
    /// Rate μ (m⁻¹) of the residual's Poisson process.
    rate: f64,
}

/// ∫₀ˢ of the interpolant between extinctions s0 and s1 over a bin of width w.
fn control_integral(s0: f64, s1: f64, w: f64, s: f64) -> f64 {
    if s0 > 0.0 && s1 > 0.0 {
        let lambda = (s1 / s0).ln() / w;
        let x = lambda * s;
        if x.abs() < 1e-6 { s0 * s * (1.0 + 0.5 * x + x * x / 6.0) } else { s0 * x.exp_m1() / lambda }
    } else {
        s0 * s + 0.5 * (s1 - s0) * s * s / w
    }
}

/// The interpolant between s0 and s1 at s ∈ [0, w].
fn control_sigma(s0: f64, s1: f64, w: f64, s: f64) -> f64 {
    if s0 > 0.0 && s1 > 0.0 { s0 * ((s1 / s0).ln() * s / w).exp() } else { s0 + (s1 - s0) * s / w }
}

impl Control {
    fn new(atmosphere: &Atmosphere, r: f64, mu: f64, bounds: Vec<f64>, media: &[Medium]) -> Control {
        let bottom = atmosphere.bottom_radius;
        let sigma: Vec<[f64; 3]> = media.iter().map(|m| m.extinction).collect();
        let mut tau = Vec::with_capacity(bounds.len());
        tau.push([0.0; 3]);
        let mut residual: f64 = 0.0;
        let mut largest: f64 = 0.0;
        for k in 1..bounds.len() {
            let w = bounds[k] - bounds[k - 1];
            let mid = medium_at(atmosphere, altitude_along_ray(r, mu, bounds[k - 1] + 0.5 * w, bottom)).extinction;
            let mut next = tau[k - 1];
            for c in 0..3 {
                next[c] += control_integral(sigma[k - 1][c], sigma[k][c], w, w);
                residual = residual.max((mid[c] - control_sigma(sigma[k - 1][c], sigma[k][c], w, 0.5 * w)).abs());
                largest = largest.max(sigma[k][c]).max(mid[c]);
            }
            tau.push(next);
        }
        Control { r, mu, bounds, sigma, tau, rate: (2.0 * residual).max(1e-3 * largest) }
    }

    /// The bin holding t and the control optical depth (RGB) from 0 to t.
    fn depth(&self, t: f64) -> (usize, [f64; 3]) {
        let k = self.bounds.partition_point(|&b| b <= t).clamp(1, self.bounds.len() - 1) - 1;
        let w = self.bounds[k + 1] - self.bounds[k];
        let s = (t - self.bounds[k]).clamp(0.0, w);
        (k, std::array::from_fn(|c| self.tau[k][c] + control_integral(self.sigma[k][c], self.sigma[k + 1][c], w, s)))
    }

    /// The control transmittance at each node.
    fn node_transmittance(&self) -> Vec<[f64; 3]> {
        self.tau.iter().map(|t| t.map(|x| (-x).exp())).collect()
    }

    /// The unbiased estimate of the transmittance over [0, t] (RGB; a factor may be negative
    /// where the residual exceeds the rate, which keeps it unbiased).
    fn transmittance(&self, atmosphere: &Atmosphere, t: f64, rng: &mut SplitMix64) -> [f64; 3] {
        let (_, depth) = self.depth(t);
        let mut estimate = depth.map(|x| (-x).exp());
        if self.rate <= 0.0 {
            return estimate;
        }
        let mut x = 0.0;
        loop {
            x += -rng.open_uniform().ln() / self.rate;
            if x >= t {
                return estimate;
            }
            let k = self.bounds.partition_point(|&b| b <= x).clamp(1, self.bounds.len() - 1) - 1;
            let w = self.bounds[k + 1] - self.bounds[k];
            let sigma = medium_at(atmosphere, altitude_along_ray(self.r, self.mu, x, atmosphere.bottom_radius)).extinction;
            for c in 0..3 {
                let control = control_sigma(self.sigma[k][c], self.sigma[k + 1][c], w, x - self.bounds[k]);
                estimate[c] *= 1.0 - (sigma[c] - control) / self.rate;
            }
        }
    }
}

/// The media at the nodes of a segment and its control.
fn segment_control(atmosphere: &Atmosphere, r: f64, mu: f64, bounds: &[f64]) -> (Control, Vec<Medium>) {
    let bottom = atmosphere.bottom_radius;
    let media: Vec<Medium> = bounds.iter().map(|&t| medium_at(atmosphere, altitude_along_ray(r, mu, t, bottom))).collect();
    (Control::new(atmosphere, r, mu, bounds.to_vec(), &media), media)
}

/// Node values that average the channels after normalising each by its integral (so each
/// channel gets a fair share of the samples). `values[k][c]`.
fn channel_balanced(bounds: &[f64], values: &[[f64; 3]]) -> Vec<f64> {
    let mut integral = [0.0; 3];
    for k in 1..bounds.len() {
        for c in 0..3 {
            integral[c] += 0.5 * (values[k - 1][c] + values[k][c]) * (bounds[k] - bounds[k - 1]);
        }
    }
    let live: Vec<usize> = (0..3).filter(|&c| integral[c] > 0.0 && integral[c].is_finite()).collect();
    values
        .iter()
        .map(|v| if live.is_empty() { 0.0 } else { live.iter().map(|&c| v[c] / integral[c]).sum::<f64>() / live.len() as f64 })
        .collect()
}

/// A segment from a vertex: start radius, zenith cosine, length, whether it ends on the ground.
#[derive(Clone, Copy, Debug)]
struct Segment {
    r: f64,
    mu: f64,
    length: f64,
    hits_ground: bool,
}

fn segment_from(atmosphere: &Atmosphere, position: DVec3, direction: DVec3) -> Segment {
    let r = position.length();
    let mu = (position.dot(direction) / r).clamp(-1.0, 1.0);
    let hits_ground = ray_hits_ground(r, mu, atmosphere.bottom_radius);
    let length = if hits_ground {
        distance_to_bottom(r, mu, atmosphere.bottom_radius)
    } else {
        distance_to_top(r, mu, atmosphere.top_radius)
    };
    Segment { r, mu, length, hits_ground }
}

/// How a segment's next vertex is drawn: the proposal over the medium, and the probability
/// Pₘ of a medium vertex (1 − Pₘ: the ground).
#[derive(Clone, Debug)]
struct SegmentPlan {
    pdf: Option<SegmentPdf>,
    control: Option<Control>,
    medium_probability: f64,
}

/// The per-atmosphere constants of the tracer.
struct Tracer<'a> {
    atmosphere: &'a Atmosphere,
    settings: PathTracerSettings,
    majorant: f64,
    scatters: bool,
    ground_reflects: bool,
    sun: DVec3,
    /// The density profiles' kink altitudes, where the sun rays are split.
    kinks: Vec<f64>,
}

/// Per-path accumulators: single-scattering and everything else.
#[derive(Clone, Copy, Default)]
struct PathResult {
    single: [f64; 3],
    rest: [f64; 3],
}

/// Sums over paths: first and second moments of total, single, multiple.
#[derive(Clone, Copy, Default, Debug)]
struct Sums {
    n: u64,
    sum: [[f64; 3]; 3],
    sum_sq: [[f64; 3]; 3],
}

impl Sums {
    fn add(&mut self, p: &PathResult) {
        self.n += 1;
        for c in 0..3 {
            let values = [p.single[c] + p.rest[c], p.single[c], p.rest[c]];
            for (k, v) in values.iter().enumerate() {
                self.sum[k][c] += v;
                self.sum_sq[k][c] += v * v;
            }
        }
    }

    fn merge(&mut self, o: &Sums) {
        self.n += o.n;
        for k in 0..3 {
            for c in 0..3 {
                self.sum[k][c] += o.sum[k][c];
                self.sum_sq[k][c] += o.sum_sq[k][c];
            }
        }
    }

    /// The estimate of quantity k (0 total, 1 single, 2 multiple), scaled by `scale`.
    fn estimate(&self, k: usize, scale: f64) -> Estimate {
        let n = self.n.max(1) as f64;
        let mut e = Estimate::default();
        for c in 0..3 {
            let mean = self.sum[k][c] / n;
            let variance = if self.n > 1 { ((self.sum_sq[k][c] - self.sum[k][c] * mean) / (n - 1.0)).max(0.0) } else { 0.0 };
            e.mean[c] = scale * mean;
            e.standard_error[c] = scale * (variance / n).sqrt();
        }
        e
    }
}

impl<'a> Tracer<'a> {
    fn new(atmosphere: &'a Atmosphere, mu_s: f64, settings: PathTracerSettings) -> Tracer<'a> {
        let a = atmosphere;
        let mie = if a.mie_enabled { 1.0 } else { 0.0 };
        let scatters = (0..3).any(|c| a.rayleigh_scattering[c] > 0.0 || mie * a.mie_scattering[c] > 0.0);
        let ground_reflects = a.ground_albedo.iter().any(|&x| x > 0.0);
        let mu_s = mu_s.clamp(-1.0, 1.0);
        // The sun in the x–z plane; a view direction is then placed by its azimuth from it.
        let sun = DVec3::new((1.0 - mu_s * mu_s).max(0.0).sqrt(), 0.0, mu_s);
        Tracer { atmosphere, settings, majorant: extinction_majorant(a), scatters, ground_reflects, sun, kinks: kink_altitudes(a) }
    }

    /// The proposal of a segment that is not the view ray's: 16 bins, 60 % following the
    /// next-event integrand σs·p·T·T_sun (T_sun by a coarse 4-interval quadrature: only a
    /// proposal), 30 % σs·T, 10 % uniform. The sunlit share matters in twilight, where most
    /// of the air a path crosses is in the planet's shadow.
    fn generic_plan(&self, seg: &Segment, position: DVec3, direction: DVec3, ground_allowed: bool) -> SegmentPlan {
        let ground = ground_allowed && seg.hits_ground && self.ground_reflects;
        if !self.scatters || seg.length <= 0.0 {
            return SegmentPlan { pdf: None, control: None, medium_probability: 0.0 };
        }
        let a = self.atmosphere;
        let bounds = segment_bounds(seg.r, seg.mu, seg.length, 8);
        let (control, media) = segment_control(a, seg.r, seg.mu, &bounds);
        let trans = control.node_transmittance();
        let nu = direction.dot(self.sun).clamp(-1.0, 1.0);
        let mut lit = Vec::with_capacity(bounds.len());
        let mut scattered = Vec::with_capacity(bounds.len());
        for (k, &t) in bounds.iter().enumerate() {
            let p = position + direction * t;
            let r = p.length();
            let sun = sun_transmittance(a, r.max(a.bottom_radius), (p.dot(self.sun) / r).clamp(-1.0, 1.0), 4);
            let phase = scattering_phase(a, &media[k], nu);
            lit.push(std::array::from_fn(|c| phase[c] * trans[k][c] * sun[c]));
            scattered.push(std::array::from_fn(|c| (media[k].rayleigh[c] + media[k].mie[c]) * trans[k][c]));
        }
        let f_lit = channel_balanced(&bounds, &lit);
        let f_scattered = channel_balanced(&bounds, &scattered);
        let f: Vec<f64> = f_lit.iter().zip(&f_scattered).map(|(l, s)| (0.6 * l + 0.3 * s) / 0.9).collect();
        let end = trans[trans.len() - 1];
        let medium_probability = if ground { (1.0 - (end[0] + end[1] + end[2]) / 3.0).clamp(0.2, 0.8) } else { 1.0 };
        SegmentPlan { pdf: Some(SegmentPdf::from_values(bounds, &f, 0.1)), control: Some(control), medium_probability }
    }

    /// The view ray's proposal, built once per query: 70 % following the first-order
    /// integrand σs·p·T·T_sun, 20 % σs·T (for the shadowed air's multiple scattering), 10 %
    /// uniform.
    fn view_plan(&self, seg: &Segment, nu: f64, ground_allowed: bool) -> SegmentPlan {
        let ground = ground_allowed && seg.hits_ground && self.ground_reflects;
        if !self.scatters || seg.length <= 0.0 {
            return SegmentPlan { pdf: None, control: None, medium_probability: 0.0 };
        }
        let a = self.atmosphere;
        let bounds = segment_bounds(seg.r, seg.mu, seg.length, 96);
        let (control, media) = segment_control(a, seg.r, seg.mu, &bounds);
        let trans = control.node_transmittance();
        let origin = DVec3::new(0.0, 0.0, seg.r);
        let direction = self.view_direction(seg.mu, nu);
        let mut lit = Vec::with_capacity(bounds.len());
        let mut scattered = Vec::with_capacity(bounds.len());
        for (k, &t) in bounds.iter().enumerate() {
            let p = origin + direction * t;
            let r = p.length().max(a.bottom_radius);
            let sun = sun_transmittance(a, r, (p.dot(self.sun) / p.length()).clamp(-1.0, 1.0), 16);
            let phase = scattering_phase(a, &media[k], nu);
            lit.push(std::array::from_fn(|c| phase[c] * trans[k][c] * sun[c]));
            scattered.push(std::array::from_fn(|c| (media[k].rayleigh[c] + media[k].mie[c]) * trans[k][c]));
        }
        let f_lit = channel_balanced(&bounds, &lit);
        let f_scattered = channel_balanced(&bounds, &scattered);
        let f: Vec<f64> = f_lit.iter().zip(&f_scattered).map(|(l, s)| (0.7 * l + 0.2 * s) / 0.9).collect();
        let end = trans[trans.len() - 1];
        let medium_probability = if ground { (1.0 - (end[0] + end[1] + end[2]) / 3.0).clamp(0.2, 0.8) } else { 1.0 };
        SegmentPlan { pdf: Some(SegmentPdf::from_values(bounds, &f, 0.1)), control: Some(control), medium_probability }
    }

    /// The view direction of zenith cosine μ at view–sun cosine ν (viewer on the z axis).
    fn view_direction(&self, mu: f64, nu: f64) -> DVec3 {
        let sin_view = (1.0 - mu * mu).max(0.0).sqrt();
        let sin_sun = self.sun.x;
        // ν = μ μs + sin_v sin_s cos φ.
        let cos_phi = if sin_view * sin_sun > 1e-12 { ((nu - mu * self.sun.z) / (sin_view * sin_sun)).clamp(-1.0, 1.0) } else { 1.0 };
        let sin_phi = (1.0 - cos_phi * cos_phi).max(0.0).sqrt();
        DVec3::new(sin_view * cos_phi, sin_view * sin_phi, mu).normalize()
    }

    /// The unbiased transmittance estimate over [0, t] of a segment: residual ratio tracking
    /// against the plan's control, or plain ratio tracking without one.
    fn segment_transmittance(&self, plan: &SegmentPlan, seg: &Segment, t: f64, rng: &mut SplitMix64) -> [f64; 3] {
        match &plan.control {
            Some(control) => control.transmittance(self.atmosphere, t, rng),
            None => self.ratio_tracking(seg.r, seg.mu, t, rng),
        }
    }

    /// Ratio-tracking estimate of the transmittance over [0, t] of the ray (r, μ) (RGB).
    fn ratio_tracking(&self, r: f64, mu: f64, t: f64, rng: &mut SplitMix64) -> [f64; 3] {
        let mut estimate = [1.0; 3];
        if self.majorant <= 0.0 || t <= 0.0 {
            return estimate;
        }
        let mut x = 0.0;
        loop {
            x += -rng.open_uniform().ln() / self.majorant;
            if x >= t {
                return estimate;
            }
            let m = medium_at(self.atmosphere, altitude_along_ray(r, mu, x, self.atmosphere.bottom_radius));
            for c in 0..3 {
                estimate[c] *= (1.0 - m.extinction[c] / self.majorant).max(0.0);
            }
            if estimate.iter().all(|&e| e == 0.0) {
                return estimate;
            }
        }
    }

    /// Radiance estimate of one path that leaves `position` along `direction`, whose first
    /// segment is drawn with `first_plan`. Single = NEE at the first vertex if it is in the air.
    fn trace(&self, mut position: DVec3, mut direction: DVec3, first_plan: &SegmentPlan, rng: &mut SplitMix64) -> PathResult {
        let a = self.atmosphere;
        let s = &self.settings;
        let mut result = PathResult::default();
        let mut beta = [1.0f64; 3];
        let mut order = 0u32;
        // The largest throughput after the first vertex: Russian roulette compares with it.
        let mut first_throughput = 0.0f64;
        loop {
            let seg = segment_from(a, position, direction);
            let generic;
            let plan = if order == 0 {
                first_plan
            } else {
                generic = self.generic_plan(&seg, position, direction, true);
                &generic
            };
            let p_medium = if plan.pdf.is_some() { plan.medium_probability } else { 0.0 };
            let ground_possible = seg.hits_ground && self.ground_reflects && (order > 0 || s.include_ground_radiance);
            let u = rng.uniform();
            if u < p_medium {
                let pdf = plan.pdf.as_ref().expect("medium probability > 0 has a proposal");
                let (t, density) = pdf.sample(rng);
                let transmittance = self.segment_transmittance(plan, &seg, t, rng);
                for c in 0..3 {
                    beta[c] *= transmittance[c] / (p_medium * density);
                }
                let h = altitude_along_ray(seg.r, seg.mu, t, a.bottom_radius);
                position += direction * t;
                // Keep the vertex inside the shell despite rounding at a segment's end.
                position = position.normalize() * position.length().clamp(a.bottom_radius, a.top_radius);
                order += 1;
                if beta.iter().all(|&b| b == 0.0) {
                    break;
                }
                let m = medium_at(a, h);
                // Next-event estimation towards the sun.
                let r = position.length().max(a.bottom_radius);
                let mu_s = (position.dot(self.sun) / position.length()).clamp(-1.0, 1.0);
                let sun = sun_transmittance_split(a, r, mu_s, s.sun_samples, &self.kinks);
                let phase = scattering_phase(a, &m, direction.dot(self.sun).clamp(-1.0, 1.0));
                let target = if order == 1 { &mut result.single } else { &mut result.rest };
                for c in 0..3 {
                    target[c] += beta[c] * phase[c] * a.solar_irradiance[c] * sun[c];
                }
                if order >= s.max_order {
                    break;
                }
                // Scatter: lobe by a channel-independent probability, exact phase sampling.
                let sum_r: f64 = m.rayleigh.iter().sum();
                let sum_m: f64 = m.mie.iter().sum();
                if sum_r + sum_m <= 0.0 {
                    break;
                }
                let q_r = sum_r / (sum_r + sum_m);
                let cos = if rng.uniform() < q_r {
                    sample_rayleigh_cosine(rng.uniform())
                } else {
                    sample_mie_cosine(a.mie_phase, a.mie_g, rng)
                };
                let p_r = rayleigh_phase(cos);
                let p_m = mie_phase(a.mie_phase, a.mie_g, cos);
                let pdf_direction = q_r * p_r + (1.0 - q_r) * p_m;
                for c in 0..3 {
                    beta[c] *= (m.rayleigh[c] * p_r + m.mie[c] * p_m) / pdf_direction;
                }
                direction = rotate_about(direction, cos, 2.0 * PI * rng.uniform());
            } else if ground_possible {
                let p_ground = 1.0 - p_medium;
                let transmittance = self.segment_transmittance(plan, &seg, seg.length, rng);
                for c in 0..3 {
                    beta[c] *= transmittance[c] / p_ground;
                }
                position = (position + direction * seg.length).normalize() * a.bottom_radius;
                order += 1;
                let normal = position / a.bottom_radius;
                let mu_s = normal.dot(self.sun).clamp(-1.0, 1.0);
                let sun = sun_transmittance_split(a, a.bottom_radius, mu_s, s.sun_samples, &self.kinks);
                let direct: [f64; 3] = std::array::from_fn(|c| a.solar_irradiance[c] * sun[c] * mu_s.max(0.0));
                for c in 0..3 {
                    result.rest[c] += beta[c] * a.ground_albedo[c] / PI * direct[c];
                }
                if order >= s.max_order {
                    break;
                }
                // Lambertian: cosine-weighted direction, throughput × albedo.
                let cos = rng.uniform().sqrt();
                direction = rotate_about(normal, cos, 2.0 * PI * rng.uniform());
                for c in 0..3 {
                    beta[c] *= a.ground_albedo[c];
                }
            } else {
                break; // escaped (or nothing to hit)
            }
            // Russian roulette from the second vertex on, against the throughput the path had
            // after its first vertex (an absolute threshold would kill nearly every path whose
            // first vertex lies in thin air, e.g. a viewer at 99 km, and leave a heavy tail).
            let largest = beta.iter().map(|b| b.abs()).fold(0.0, f64::max);
            if order == 1 {
                first_throughput = largest;
            } else if order >= 2 {
                let survival = if first_throughput > 0.0 { (largest / first_throughput).min(1.0) } else { 0.0 };
                if survival <= 0.0 || rng.uniform() >= survival {
                    break;
                }
                for b in beta.iter_mut() {
                    *b /= survival;
                }
            }
        }
        result
    }
}

/// Runs chunks `first..last` of a run of `settings.paths` paths on rayon's pool and merges
/// their sums into `total` in chunk order (so a run extended chunk by chunk is bit-identical
/// to one run of all its paths).
fn run_chunks(settings: &PathTracerSettings, first: u64, total: &mut Sums, path: &(impl Fn(&mut SplitMix64) -> PathResult + Sync)) {
    let last = settings.paths.div_ceil(CHUNK);
    let partial: Vec<Sums> = (first..last)
        .into_par_iter()
        .map(|k| {
            let mut rng = SplitMix64::for_chunk(settings.seed, k);
            let mut sums = Sums::default();
            let n = CHUNK.min(settings.paths - k * CHUNK);
            for _ in 0..n {
                sums.add(&path(&mut rng));
            }
            sums
        })
        .collect();
    for p in &partial {
        total.merge(p);
    }
}

/// A run of `settings.paths` paths.
fn run(settings: &PathTracerSettings, path: impl Fn(&mut SplitMix64) -> PathResult + Sync) -> Sums {
    let mut total = Sums::default();
    run_chunks(settings, 0, &mut total, &path);
    total
}

/// How many paths an adaptive run may take: it starts with `settings.paths` (rounded up to
/// whole chunks) and extends the run to the count that its pilot predicts brings the worst
/// channel's relative standard error of the total to `relative_error`, within
/// [`settings.paths`, `max_paths`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adaptive {
    pub relative_error: f64,
    pub max_paths: u64,
}

/// The path count a pilot's sums predict for `target` (whole chunks, within the bounds).
fn adaptive_paths(pilot: &Sums, pilot_paths: u64, target: Adaptive) -> u64 {
    let e = pilot.estimate(0, 1.0);
    let worst = (0..3).filter(|&c| e.mean[c] > 0.0).map(|c| e.relative_error(c)).fold(0.0, f64::max);
    let wanted = (pilot_paths as f64 * (worst / target.relative_error).powi(2)).ceil();
    let wanted = if wanted.is_finite() { wanted as u64 } else { target.max_paths };
    wanted.div_ceil(CHUNK).saturating_mul(CHUNK).clamp(pilot_paths, target.max_paths.max(pilot_paths))
}

/// A pilot run, then its extension to the adaptive path count; returns the sums and the count.
fn run_adaptive(settings: &PathTracerSettings, target: Adaptive, path: impl Fn(&mut SplitMix64) -> PathResult + Sync) -> Sums {
    let pilot_paths = settings.paths.div_ceil(CHUNK) * CHUNK;
    let pilot_settings = PathTracerSettings { paths: pilot_paths, ..*settings };
    let mut total = Sums::default();
    run_chunks(&pilot_settings, 0, &mut total, &path);
    let paths = adaptive_paths(&total, pilot_paths, target);
    if paths > pilot_paths {
        run_chunks(&PathTracerSettings { paths, ..*settings }, pilot_paths / CHUNK, &mut total, &path);
    }
    total
}

/// The path-traced counterpart of [`super::sky_sample`] (same arguments, same clamping of the
/// height, the whole ray): sky radiance (W m⁻² sr⁻¹ nm⁻¹) at a viewer at `height` (m) looking
/// along view zenith cosine `mu`, sun at zenith cosine `mu_s`, view–sun cosine `nu`.
pub fn path_traced_sample(atmosphere: &Atmosphere, height: f64, mu: f64, mu_s: f64, nu: f64, settings: PathTracerSettings) -> PathTracedRadiance {
    sample_with(atmosphere, height, mu, mu_s, nu, settings, None)
}

/// [`path_traced_sample`] with as many paths as `target` asks for: the result equals
/// [`path_traced_sample`] at the returned `paths` bit for bit.
pub fn path_traced_sample_adaptive(
    atmosphere: &Atmosphere,
    height: f64,
    mu: f64,
    mu_s: f64,
    nu: f64,
    settings: PathTracerSettings,
    target: Adaptive,
) -> PathTracedRadiance {
    sample_with(atmosphere, height, mu, mu_s, nu, settings, Some(target))
}

fn sample_with(
    atmosphere: &Atmosphere,
    height: f64,
    mu: f64,
    mu_s: f64,
    nu: f64,
    settings: PathTracerSettings,
    target: Option<Adaptive>,
) -> PathTracedRadiance {
    let tracer = Tracer::new(atmosphere, mu_s, settings);
    let r = (atmosphere.bottom_radius + height.max(0.0)).min(atmosphere.top_radius);
    let mu = mu.clamp(-1.0, 1.0);
    let origin = DVec3::new(0.0, 0.0, r);
    let direction = tracer.view_direction(mu, nu);
    let seg = Segment { r, mu, length: ray_length(atmosphere, r, mu), hits_ground: ray_hits_ground(r, mu, atmosphere.bottom_radius) };
    let plan = tracer.view_plan(&seg, direction.dot(tracer.sun), settings.include_ground_radiance);
    let path = |rng: &mut SplitMix64| tracer.trace(origin, direction, &plan, rng);
    let sums = match target {
        Some(t) => run_adaptive(&settings, t, path),
        None => run(&settings, path),
    };
    PathTracedRadiance { total: sums.estimate(0, 1.0), single: sums.estimate(1, 1.0), multiple: sums.estimate(2, 1.0), paths: sums.n }
}

/// The flux (W m⁻² nm⁻¹) through a horizontal surface at `height` (m) from the hemisphere it
/// faces (up, or down towards the ground), sun at zenith cosine `mu_s`: π·E[L] over
/// cosine-weighted directions, L as in [`path_traced_sample`] (with the ground's surface
/// radiance when the settings include it), the direct sun excluded. Returns it with the
/// number of paths traced (`settings.paths`, or more with a `target`).
pub fn hemisphere_flux(
    atmosphere: &Atmosphere,
    height: f64,
    facing_up: bool,
    mu_s: f64,
    settings: PathTracerSettings,
    target: Option<Adaptive>,
) -> (Estimate, u64) {
    let tracer = Tracer::new(atmosphere, mu_s, settings);
    let r = (atmosphere.bottom_radius + height.max(0.0)).min(atmosphere.top_radius);
    let origin = DVec3::new(0.0, 0.0, r);
    let normal = if facing_up { DVec3::Z } else { -DVec3::Z };
    let path = |rng: &mut SplitMix64| {
        let direction = rotate_about(normal, rng.uniform().sqrt(), 2.0 * PI * rng.uniform());
        let seg = segment_from(atmosphere, origin, direction);
        let plan = tracer.generic_plan(&seg, origin, direction, settings.include_ground_radiance);
        tracer.trace(origin, direction, &plan, rng)
    };
    let sums = match target {
        Some(t) => run_adaptive(&settings, t, path),
        None => run(&settings, path),
    };
    (sums.estimate(0, PI), sums.n)
}

/// Ground irradiance on a horizontal surface at `height` (m), sun at zenith cosine `mu_s`:
/// the direct sun and the sky's light (all orders, path traced), W m⁻² nm⁻¹.
pub fn path_traced_irradiance(atmosphere: &Atmosphere, height: f64, mu_s: f64, settings: PathTracerSettings, target: Option<Adaptive>) -> PathTracedIrradiance {
    let r = (atmosphere.bottom_radius + height.max(0.0)).min(atmosphere.top_radius);
    let direct = Estimate { mean: direct_irradiance(atmosphere, r, mu_s, settings.sun_samples), standard_error: [0.0; 3] };
    let sky_settings = PathTracerSettings { include_ground_radiance: false, ..settings };
    let (sky, paths) = hemisphere_flux(atmosphere, height, true, mu_s, sky_settings, target);
    PathTracedIrradiance { direct, sky, paths }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Histogram of sampled cosines against the density: each of 20 bins' count within 5σ of
    /// its expected count (binomial σ), so a wrong sampler (e.g. HG for CS) fails.
    fn check_sampler(density: impl Fn(f64) -> f64, mut sample: impl FnMut(&mut SplitMix64) -> f64, name: &str) {
        let n = 400_000usize;
        let bins = 20;
        let mut rng = SplitMix64::for_chunk(7, 0);
        let mut counts = vec![0usize; bins];
        for _ in 0..n {
            let nu = sample(&mut rng);
            counts[(((nu + 1.0) / 2.0 * bins as f64) as usize).min(bins - 1)] += 1;
        }
        for (k, &count) in counts.iter().enumerate() {
            // Expected probability: 2π ∫ p dν over the bin (Simpson, 200 intervals).
            let (a, b) = (-1.0 + 2.0 * k as f64 / bins as f64, -1.0 + 2.0 * (k + 1) as f64 / bins as f64);
            let m = 200;
            let h = (b - a) / m as f64;
            let mut s = density(a) + density(b);
            for i in 1..m {
                s += density(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
            }
            let p = 2.0 * PI * s * h / 3.0;
            let expected = p * n as f64;
            let sigma = (n as f64 * p * (1.0 - p)).sqrt();
            assert!((count as f64 - expected).abs() < 5.0 * sigma + 1.0, "{name} bin {k}: {count} vs {expected:.0} ± {sigma:.0}");
        }
    }

    #[test]
    fn phase_samplers_draw_the_phase_functions() {
        check_sampler(rayleigh_phase, |rng| sample_rayleigh_cosine(rng.uniform()), "rayleigh");
        for g in [0.0, 0.76, 0.8, -0.3] {
            check_sampler(|nu| mie_phase(MiePhase::HenyeyGreenstein, g, nu), |rng| sample_mie_cosine(MiePhase::HenyeyGreenstein, g, rng), "hg");
            check_sampler(|nu| mie_phase(MiePhase::CornetteShanks, g, nu), |rng| sample_mie_cosine(MiePhase::CornetteShanks, g, rng), "cs");
        }
    }

    #[test]
    fn segment_pdf_density_matches_its_samples() {
        // The returned density integrates to 1 over the segment and matches the sampled mass.
        let bounds = vec![0.0, 1.0, 3.0, 10.0];
        let pdf = SegmentPdf::from_values(bounds, &[1.0, 5.0, 0.0, 2.0], 0.1);
        let mut rng = SplitMix64::for_chunk(1, 2);
        let n = 100_000;
        let mut mean_inverse = 0.0;
        for _ in 0..n {
            let (t, p) = pdf.sample(&mut rng);
            assert!((0.0..=10.0).contains(&t) && p > 0.0);
            mean_inverse += 1.0 / p / n as f64; // E[1/p] = length of the support
        }
        assert!((mean_inverse - 10.0).abs() < 0.1, "{mean_inverse}");
    }

    #[test]
    fn ratio_tracking_is_unbiased() {
        let a = Atmosphere::earth();
        let tracer = Tracer::new(&a, 0.5, PathTracerSettings::new(1, 1));
        let r = a.bottom_radius + 500.0;
        let (mu, d) = (0.02, 300_000.0);
        let exact = super::super::transmittance(&a, r, mu, d, 4096);
        let mut rng = SplitMix64::for_chunk(3, 0);
        let n = 200_000;
        let mut mean = [0.0; 3];
        let mut sq = [0.0; 3];
        for _ in 0..n {
            let t = tracer.ratio_tracking(r, mu, d, &mut rng);
            for c in 0..3 {
                mean[c] += t[c] / n as f64;
                sq[c] += t[c] * t[c] / n as f64;
            }
        }
        for c in 0..3 {
            let se = ((sq[c] - mean[c] * mean[c]) / n as f64).sqrt();
            assert!((mean[c] - exact[c]).abs() < 5.0 * se + 1e-12, "c{c}: {} vs {} ± {se}", mean[c], exact[c]);
        }
    }
}
