//! The per-pixel ray-marching baseline: what a game computes without tables (Nishita et al.
//! 1993, as in most real-time "atmosphere shaders"). For each view ray, `N` view samples and,
//! from each, `M` samples towards the sun: single Rayleigh + Mie scattering with ozone
//! absorption, on a spherical planet, from the same [`Atmosphere`] the tables are baked from.
//!
//! ## Quadrature (what a shader does, not what the reference does)
//! The view ray to the ground or the top, of length d, is cut into `N` equal steps and sampled
//! at each step's midpoint tᵢ = (i + ½)·d/N (the midpoint rule). The transmittance from the
//! viewer to tᵢ is exp(−(Σ_{j<i} σⱼ·Δt + σᵢ·Δt/2)): the optical depth accumulated over the
//! previous steps plus half of the current one. From each sample the sun ray (sun centre below
//! the geometric horizon: the grazing ray, as in the reference) is cut into `M` equal steps to
//! the top, also midpoint. The sun's visible fraction is Bruneton's smoothstep, like the
//! reference's, so the ray march converges to [`crate::reference::sky_sample`] as N, M grow
//! (error O(Δt²) for smooth densities; the ozone tent's kinks and the shadow edge converge at
//! O(Δt²) too, with a larger constant). No Simpson, no splitting at the perigee or at kinks.
//!
//! ## f32, on purpose
//! All arithmetic is `f32`, in the same order as `runtime/shaders/raymarch.wgsl`, so this is the CPU
//! twin of the shader a game would run (the GPU test compares them to f32 rounding) and its
//! cost is that of f32 code a CPU-side implementation would write. Radii (~6.4·10⁶ m) carry
//! 0.5 m of rounding in f32, so altitudes are computed from the exactly known viewer altitude
//! with `altitude_along_ray_from` (no r − R cancellation), as the GPU bake does. The f32
//! rounding floor (≈10⁻⁶ relative for N·M up to 10⁵ terms) is far below the discretization
//! error at any (N, M) a game can afford, measured in `tests/tests/raymarch.rs`.
//!
//! Units and conventions are those of [`skylut::Luts::sample`]: radiance W m⁻² sr⁻¹ nm⁻¹, phase
//! functions applied, sun disk excluded; the ray runs to the ground or the top; heights are
//! clamped to [0, top − bottom].

use crate::accuracy::{lut_sample, relative_errors, ErrorStats, Query};
use skylut::atmosphere::AtmosphereUniforms;
use skylut::glam::Vec3;
use skylut::{Atmosphere, Luts, MiePhase, RaySample};
use std::time::Instant;

const PI: f32 = std::f32::consts::PI;

/// Sample counts of the ray march: `view` midpoints along the view ray, `sun` midpoints along
/// each sun ray (so a pixel costs view × (sun + 1) density evaluations).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RaymarchSteps {
    pub view: u32,
    pub sun: u32,
}

impl RaymarchSteps {
    /// The largest count the GPU driver accepts per ray (a fragment loop longer than this is
    /// no real-time baseline, and would risk a driver timeout).
    pub const MAX: u32 = 4096;

    pub const fn new(view: u32, sun: u32) -> RaymarchSteps {
        RaymarchSteps { view, sun }
    }

    /// Checks both counts are in 1..=[`RaymarchSteps::MAX`], naming the bad one.
    pub fn validate(&self) -> Result<(), String> {
        for (name, n) in [("view", self.view), ("sun", self.sun)] {
            if n == 0 || n > Self::MAX {
                return Err(format!("ray-march {name} steps = {n}: must be in 1..={}", Self::MAX));
            }
        }
        Ok(())
    }
}

impl std::fmt::Display for RaymarchSteps {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.view, self.sun)
    }
}

/// The atmosphere in the f32 form the ray march (CPU and WGSL) evaluates: the GPU passes'
/// [`AtmosphereUniforms`] packing (model switches folded into the coefficients: Mie off zeroes
/// the Mie coefficients, ozone off the absorption) plus the phase and sun settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RaymarchAtmosphere {
    pub uniforms: AtmosphereUniforms,
    /// Mie asymmetry g.
    pub mie_g: f32,
    pub mie_phase: MiePhase,
    /// Whether sunlight is attenuated before the scattering point (false: the paper's eq. 5).
    pub sun_attenuation: bool,
    /// Ground albedo (for the lit ground of [`RaymarchAtmosphere::view_radiance`]).
    pub ground_albedo: [f32; 3],
}

/// One clamped density layer (exp_term, exp_scale, linear_term, constant_term) at altitude h.
fn layer_density(layer: [f32; 4], h: f32) -> f32 {
    (layer[0] * (layer[1] * h).exp() + layer[2] * h + layer[3]).clamp(0.0, 1.0)
}

/// Relative density (0..1) of a packed profile [lower, upper, (width, …)] at altitude h (m).
fn profile_density(profile: &[[f32; 4]; 3], h: f32) -> f32 {
    if h < profile[2][0] { layer_density(profile[0], h) } else { layer_density(profile[1], h) }
}

fn distance_to_top(r: f32, mu: f32, top: f32) -> f32 {
    let discriminant = (r * mu) * (r * mu) + (top - r) * (top + r);
    if discriminant < 0.0 {
        return 0.0;
    }
    (-r * mu + discriminant.sqrt()).max(0.0)
}

fn distance_to_bottom(r: f32, mu: f32, bottom: f32) -> f32 {
    if mu >= 0.0 {
        return 0.0;
    }
    let discriminant = (r * mu) * (r * mu) - (r - bottom) * (r + bottom);
    ((r - bottom) * (r + bottom) / (-r * mu + discriminant.max(0.0).sqrt())).max(0.0)
}

fn ray_hits_ground(r: f32, mu: f32, bottom: f32) -> bool {
    mu < 0.0 && (r * mu) * (r * mu) - (r - bottom) * (r + bottom) >= 0.0
}

fn horizon_mu_at_altitude(h: f32, bottom: f32) -> f32 {
    let h = h.max(0.0);
    -(h * (2.0 * bottom + h)).sqrt() / (bottom + h)
}

fn radius_along_ray(r: f32, mu: f32, t: f32) -> f32 {
    (r * r + t * (t + 2.0 * r * mu)).max(0.0).sqrt()
}

/// Altitude (m) at distance t along the ray (r, μ) that starts at altitude h0 (known exactly).
fn altitude_along_ray_from(r: f32, h0: f32, mu: f32, t: f32, bottom: f32) -> f32 {
    let rt = radius_along_ray(r, mu, t);
    (h0 * (2.0 * bottom + h0) + t * (t + 2.0 * r * mu)) / (rt + bottom)
}

fn sun_mu_along_ray(r: f32, mu_s: f32, nu: f32, t: f32, r_t: f32) -> f32 {
    if r_t <= 0.0 { mu_s } else { ((r * mu_s + t * nu) / r_t).clamp(-1.0, 1.0) }
}

fn rayleigh_phase(nu: f32) -> f32 {
    3.0 / (16.0 * PI) * (1.0 + nu * nu)
}

fn mie_phase(model: MiePhase, g: f32, nu: f32) -> f32 {
    let denominator = (1.0 + g * g - 2.0 * g * nu).max(1e-12);
    match model {
        MiePhase::HenyeyGreenstein => (1.0 - g * g) / (4.0 * PI * denominator * denominator.sqrt()),
        MiePhase::CornetteShanks => {
            let k = 3.0 / (8.0 * PI) * (1.0 - g * g) / (2.0 + g * g);
            k * (1.0 + nu * nu) / (denominator * denominator.sqrt())
        }
    }
}

/// Limb darkening of mean 1 over the disk (u = 0.6), as `skylut::render::limb_darkening`.
fn limb_darkening(x: f32) -> f32 {
    if x > 1.0 {
        return 0.0;
    }
    let mu = (1.0 - x * x).max(0.0).sqrt();
    const U: f32 = skylut::render::LIMB_DARKENING_U as f32;
    (1.0 - U * (1.0 - mu)) / (1.0 - U / 3.0)
}

/// Where a view ray enters the atmosphere (f32, the twin of `sky_enter` in sky.wgsl).
struct Entry {
    height: f32,
    mu: f32,
    mu_s: f32,
    nu: f32,
}

impl RaymarchAtmosphere {
    pub fn new(a: &Atmosphere) -> RaymarchAtmosphere {
        RaymarchAtmosphere {
            uniforms: AtmosphereUniforms::new(a),
            mie_g: a.mie_g as f32,
            mie_phase: a.mie_phase,
            sun_attenuation: a.sun_attenuation,
            ground_albedo: a.ground_albedo.map(|v| v as f32),
        }
    }

    fn bottom(&self) -> f32 {
        self.uniforms.bottom_radius
    }

    fn top(&self) -> f32 {
        self.uniforms.top_radius
    }

    /// Relative Rayleigh and Mie densities at altitude h (m).
    fn densities(&self, h: f32) -> (f32, f32, f32) {
        let d = &self.uniforms.densities;
        (profile_density(&d[0], h), profile_density(&d[1], h), profile_density(&d[2], h))
    }

    /// Extinction coefficient (m⁻¹, RGB) at altitude h (m).
    pub fn extinction_at(&self, h: f32) -> [f32; 3] {
        let (rayleigh, mie, ozone) = self.densities(h);
        let u = &self.uniforms;
        std::array::from_fn(|c| u.rayleigh_scattering[c] * rayleigh + u.mie_extinction[c] * mie + u.absorption_extinction[c] * ozone)
    }

    /// Fraction of the sun disk above the horizon at altitude h (radius r), sun zenith cosine
    /// μs: the smoothstep of `skylut::geometry::sun_visible_fraction`.
    pub fn sun_visible_fraction(&self, r: f32, h: f32, mu_s: f32) -> f32 {
        let half_width = (self.bottom() / r).min(1.0) * self.uniforms.sun_angular_radius;
        let x = ((mu_s - horizon_mu_at_altitude(h, self.bottom()) + half_width) / (2.0 * half_width)).clamp(0.0, 1.0);
        x * x * (3.0 - 2.0 * x)
    }

    /// Transmittance (RGB) of the sun ray from altitude h (radius r) along zenith cosine μ to
    /// the top, by `steps` midpoints; μ below the horizon uses the grazing ray.
    pub fn transmittance_to_top(&self, r: f32, h: f32, mu: f32, steps: u32) -> [f32; 3] {
        let mu = mu.max(horizon_mu_at_altitude(h, self.bottom()));
        let dt = distance_to_top(r, mu, self.top()) / steps as f32;
        let mut tau = [0.0f32; 3];
        for j in 0..steps {
            let t = (j as f32 + 0.5) * dt;
            let sigma = self.extinction_at(altitude_along_ray_from(r, h, mu, t, self.bottom()));
            for c in 0..3 {
                tau[c] += sigma[c] * dt;
            }
        }
        tau.map(|t| (-t).exp())
    }

    /// Sunlight reaching altitude h (radius r) with the sun at zenith cosine μs, per unit solar
    /// irradiance: visible fraction × transmittance to the top (`steps` midpoints), or the
    /// fraction alone with sun attenuation off.
    pub fn sun_transmittance(&self, r: f32, h: f32, mu_s: f32, steps: u32) -> [f32; 3] {
        let fraction = self.sun_visible_fraction(r, h, mu_s);
        if fraction <= 0.0 {
            return [0.0; 3];
        }
        if !self.sun_attenuation {
            return [fraction; 3];
        }
        self.transmittance_to_top(r, h, mu_s, steps).map(|t| fraction * t)
    }

    /// Sky radiance (W m⁻² sr⁻¹ nm⁻¹, phase applied, sun disk excluded) and transmittance of the
    /// whole view ray from `height` (m, clamped to [0, top − bottom]) along view zenith cosine
    /// `mu`, sun at zenith cosine `mu_s`, view–sun cosine `nu`: the counterpart of
    /// [`skylut::Luts::sample`] with `distance` = None. f32 arithmetic (see the module doc).
    pub fn sample(&self, height: f32, mu: f32, mu_s: f32, nu: f32, steps: RaymarchSteps) -> ([f32; 3], [f32; 3]) {
        let (bottom, top) = (self.bottom(), self.top());
        let h0 = height.clamp(0.0, top - bottom);
        let r = bottom + h0;
        let mu = mu.clamp(-1.0, 1.0);
        let d = if ray_hits_ground(r, mu, bottom) { distance_to_bottom(r, mu, bottom) } else { distance_to_top(r, mu, top) };
        let dt = d / steps.view.max(1) as f32;
        let mut tau = [0.0f32; 3];
        let mut rayleigh = [0.0f32; 3];
        let mut mie = [0.0f32; 3];
        for i in 0..steps.view.max(1) {
            let t = (i as f32 + 0.5) * dt;
            let h = altitude_along_ray_from(r, h0, mu, t, bottom).max(0.0);
            let r_t = radius_along_ray(r, mu, t).max(bottom);
            let mu_s_t = sun_mu_along_ray(r, mu_s, nu, t, r_t);
            let (rho_r, rho_m, rho_o) = self.densities(h);
            let u = &self.uniforms;
            let sigma: [f32; 3] = std::array::from_fn(|c| u.rayleigh_scattering[c] * rho_r + u.mie_extinction[c] * rho_m + u.absorption_extinction[c] * rho_o);
            let sun = self.sun_transmittance(r_t, h, mu_s_t, steps.sun.max(1));
            for c in 0..3 {
                let common = (-(tau[c] + 0.5 * sigma[c] * dt)).exp() * sun[c] * dt;
                rayleigh[c] += common * rho_r;
                mie[c] += common * rho_m;
                tau[c] += sigma[c] * dt;
            }
        }
        let u = &self.uniforms;
        let (p_r, p_m) = (rayleigh_phase(nu), mie_phase(self.mie_phase, self.mie_g, nu));
        let radiance = std::array::from_fn(|c| {
            u.solar_irradiance[c] * (u.rayleigh_scattering[c] * rayleigh[c] * p_r + u.mie_scattering[c] * mie[c] * p_m)
        });
        (radiance, tau.map(|t| (-t).exp()))
    }

    /// Moves a viewer above the top along its ray to where it enters the atmosphere.
    fn enter(&self, height: f32, view: Vec3, sun: Vec3) -> Option<Entry> {
        let (bottom, top) = (self.bottom(), self.top());
        let height = height.max(0.0);
        let nu = view.dot(sun).clamp(-1.0, 1.0);
        if height <= top - bottom {
            return Some(Entry { height, mu: view.z, mu_s: sun.z, nu });
        }
        let r = bottom + height;
        let mu = view.z;
        let discriminant = (r * mu) * (r * mu) - (r - top) * (r + top);
        if mu >= 0.0 || discriminant < 0.0 {
            return None;
        }
        let root = discriminant.sqrt();
        let t = (-r * mu - root).max(0.0);
        Some(Entry {
            height: top - bottom,
            mu: (-root / top).clamp(-1.0, 1.0),
            mu_s: ((r * sun.z + t * nu) / top).clamp(-1.0, 1.0),
            nu,
        })
    }

    /// Everything seen along one view ray, ray-marched (W m⁻² sr⁻¹ nm⁻¹): the CPU twin of
    /// `rm_view_radiance` in `runtime/shaders/raymarch.wgsl`, and the ray-marched counterpart of
    /// `skylut::render::view_radiance`: sky, or the lit ground (albedo/π·E·T_sun·μs·T_view +
    /// inscatter) below the horizon, plus the limb-darkened sun disk where the view is within
    /// the sun's radius and misses the ground. Viewer anywhere (above the top: entered).
    pub fn view_radiance(&self, height: f32, view: Vec3, sun: Vec3, steps: RaymarchSteps) -> [f32; 3] {
        let view = view.normalize_or(Vec3::Z);
        let sun = sun.normalize_or(Vec3::Z);
        let bottom = self.bottom();
        let mut radiance = [0.0f32; 3];
        let mut hits_ground = false;
        if let Some(e) = self.enter(height, view, sun) {
            let (sky, transmittance) = self.sample(e.height, e.mu, e.mu_s, e.nu, steps);
            radiance = sky;
            let r = bottom + e.height;
            hits_ground = ray_hits_ground(r, e.mu, bottom);
            if hits_ground {
                let d = distance_to_bottom(r, e.mu, bottom);
                let mu_s_ground = ((r * e.mu_s + d * e.nu) / bottom).clamp(-1.0, 1.0);
                if mu_s_ground > 0.0 {
                    let sun_t = self.sun_transmittance(bottom, 0.0, mu_s_ground, steps.sun.max(1));
                    for c in 0..3 {
                        let lit = self.ground_albedo[c] / PI * self.uniforms.solar_irradiance[c] * sun_t[c] * mu_s_ground;
                        radiance[c] += lit * transmittance[c];
                    }
                }
            }
        }
        if !hits_ground {
            let alpha = self.uniforms.sun_angular_radius;
            let x = 2.0 * (0.5 * (view - sun).length()).clamp(0.0, 1.0).asin() / alpha;
            if x <= 1.0 {
                let irradiance = self.sun_irradiance(height, sun, steps.sun.max(1));
                for c in 0..3 {
                    radiance[c] += irradiance[c] / (PI * alpha * alpha) * limb_darkening(x);
                }
            }
        }
        radiance.map(|v| v.max(0.0))
    }

    /// Solar irradiance (W m⁻² nm⁻¹) reaching a viewer at `height` towards unit `sun`, as
    /// `skylut::Sky::sun_irradiance` but ray-marched.
    fn sun_irradiance(&self, height: f32, sun: Vec3, steps: u32) -> [f32; 3] {
        let (bottom, top) = (self.bottom(), self.top());
        let height = height.max(0.0);
        let r = bottom + height;
        let fraction = self.sun_visible_fraction(r, height, sun.z);
        if fraction <= 0.0 {
            return [0.0; 3];
        }
        let mut transmittance = [1.0f32; 3];
        if self.sun_attenuation && !(r >= top && sun.z >= 0.0) {
            if let Some(e) = self.enter(height, sun, sun) {
                transmittance = self.transmittance_to_top(bottom + e.height, e.height, e.mu, steps);
            }
        }
        std::array::from_fn(|c| self.uniforms.solar_irradiance[c] * transmittance[c] * fraction)
    }
}

/// One ray-marched sample with the sample conventions of [`skylut::Luts::sample`] (whole ray):
/// a convenience over [`RaymarchAtmosphere::sample`] (build the [`RaymarchAtmosphere`] once
/// when sampling many rays).
pub fn raymarch_sample(atmosphere: &Atmosphere, height: f64, mu: f64, mu_s: f64, nu: f64, steps: RaymarchSteps) -> RaySample {
    let (radiance, transmittance) =
        RaymarchAtmosphere::new(atmosphere).sample(height as f32, mu as f32, mu_s as f32, nu as f32, steps);
    RaySample { radiance: radiance.map(f64::from), transmittance: transmittance.map(f64::from) }
}

/// The (N, M) ladder of the matched-error study: from what a mobile game might afford to what
/// no real-time renderer would.
pub const STUDY_LADDER: [RaymarchSteps; 9] = [
    RaymarchSteps::new(4, 2),
    RaymarchSteps::new(8, 4),
    RaymarchSteps::new(16, 8),
    RaymarchSteps::new(32, 8),
    RaymarchSteps::new(64, 16),
    RaymarchSteps::new(96, 24),
    RaymarchSteps::new(128, 32),
    RaymarchSteps::new(256, 32),
    RaymarchSteps::new(512, 64),
];

/// One row of the matched-error study: the ray march's daytime sky-radiance error at (n, m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RaymarchRow {
    /// View steps N.
    pub n: u32,
    /// Sun steps M.
    pub m: u32,
    /// Relative error statistics (fractions, not %) over the daytime query values.
    pub rms: f64,
    pub p99: f64,
    pub max: f64,
    /// Mean CPU time of one ray-marched sample (ns, one thread, f32). The only field that is
    /// not deterministic: it is a wall-clock measurement.
    pub cpu_ns_per_sample: f64,
}

/// The matched-error study: the tables' error and cost, the ladder's, and the smallest ladder
/// entry whose RMS and p99 are both ≤ the tables'.
#[derive(Clone, Debug, PartialEq)]
pub struct MatchedErrorStudy {
    /// The tables' daytime sky-radiance error over the same query values.
    pub lut: ErrorStats,
    /// Mean CPU time of one `Luts::sample` (ns, one thread).
    pub lut_cpu_ns_per_sample: f64,
    pub rows: Vec<RaymarchRow>,
    /// The first row (ladder order, increasing cost) with rms ≤ lut.rms and p99 ≤ lut.p99.
    pub matched: Option<RaymarchRow>,
}

impl MatchedErrorStudy {
    /// The study as a Markdown table (errors in %, CPU cost and its ratio to the tables').
    pub fn to_markdown(&self) -> String {
        let mut s = String::from("| N × M | RMS | p99 | max | CPU ns/sample | × LUT cost |\n|---|---|---|---|---|---|\n");
        s += &format!(
            "| LUT (default) | {:.3} % | {:.2} % | {:.2} % | {:.0} | 1 |\n",
            100.0 * self.lut.rms,
            100.0 * self.lut.p99,
            100.0 * self.lut.max,
            self.lut_cpu_ns_per_sample
        );
        for r in &self.rows {
            let star = if Some(*r) == self.matched { " (matched)" } else { "" };
            s += &format!(
                "| {} × {}{star} | {:.3} % | {:.2} % | {:.2} % | {:.0} | {:.1} |\n",
                r.n,
                r.m,
                100.0 * r.rms,
                100.0 * r.p99,
                100.0 * r.max,
                r.cpu_ns_per_sample,
                r.cpu_ns_per_sample / self.lut_cpu_ns_per_sample
            );
        }
        s
    }
}

/// Whether a query counts as daytime for the study (sun zenith ≤ 90°), as in
/// `tests/tests/accuracy.rs`.
fn is_day(q: &Query) -> bool {
    q.sun_zenith_deg <= 90.0
}

/// Mean wall time (ns) of `f` over the queries, repeated until at least `min_ns` has passed.
fn time_per_sample(queries: &[Query], min_ns: f64, mut f: impl FnMut(&Query) -> f64) -> f64 {
    let mut sink = 0.0;
    let mut count = 0usize;
    let start = Instant::now();
    loop {
        for q in queries {
            sink += f(q);
        }
        count += queries.len();
        let elapsed = start.elapsed().as_nanos() as f64;
        if elapsed >= min_ns {
            std::hint::black_box(sink);
            return elapsed / count as f64;
        }
    }
}

/// The matched-error study over `queries` with their reference samples `reference` (from
/// [`crate::accuracy::reference_samples`] at [`crate::Samples::REFERENCE`]): for each entry of
/// `ladder`, the relative error of the ray-marched sky radiance per channel over the daytime
/// queries (sun zenith ≤ 90°; every channel, no floor — as the accuracy test measures the
/// tables), and the same for `luts`. Deterministic except the `*_ns_per_sample` timings (one
/// thread, ≥ 20 ms each). Panics if `reference` and `queries` differ in length.
pub fn matched_error_study_with(
    atmosphere: &Atmosphere,
    luts: &Luts,
    queries: &[Query],
    reference: &[RaySample],
    ladder: &[RaymarchSteps],
) -> MatchedErrorStudy {
    assert_eq!(queries.len(), reference.len(), "one reference sample per query");
    let day: Vec<(Query, RaySample)> = queries.iter().copied().zip(reference.iter().copied()).filter(|(q, _)| is_day(q)).collect();
    let day_queries: Vec<Query> = day.iter().map(|(q, _)| *q).collect();
    let mut lut_errors = Vec::new();
    for (q, want) in &day {
        lut_errors.extend(relative_errors(lut_sample(luts, q).radiance, want.radiance, 0.0));
    }
    let lut = ErrorStats::of(&lut_errors);
    let lut_cpu_ns_per_sample = time_per_sample(&day_queries, 2e7, |q| lut_sample(luts, q).radiance[1]);

    let marcher = RaymarchAtmosphere::new(atmosphere);
    let march = |q: &Query, steps: RaymarchSteps| {
        let (mu, mu_s, nu) = q.cosines();
        marcher.sample(q.height_m as f32, mu as f32, mu_s as f32, nu as f32, steps).0
    };
    let rows: Vec<RaymarchRow> = ladder
        .iter()
        .map(|&steps| {
            let mut errors = Vec::new();
            for (q, want) in &day {
                errors.extend(relative_errors(march(q, steps).map(f64::from), want.radiance, 0.0));
            }
            let stats = ErrorStats::of(&errors);
            let cpu_ns_per_sample = time_per_sample(&day_queries, 2e7, |q| march(q, steps)[1] as f64);
            RaymarchRow { n: steps.view, m: steps.sun, rms: stats.rms, p99: stats.p99, max: stats.max, cpu_ns_per_sample }
        })
        .collect();
    let matched = rows.iter().copied().find(|r| r.rms <= lut.rms && r.p99 <= lut.p99);
    MatchedErrorStudy { lut, lut_cpu_ns_per_sample, rows, matched }
}

/// [`matched_error_study_with`] over the first `query_count` standard queries
/// ([`crate::accuracy::standard_queries`]; 600 is the accuracy test's set) and the
/// [`STUDY_LADDER`], computing the reference itself (the slow part: about a minute for 600
/// queries on 2 cores).
pub fn matched_error_study(atmosphere: &Atmosphere, luts: &Luts, query_count: usize) -> MatchedErrorStudy {
    let queries = crate::accuracy::standard_queries(query_count, atmosphere.bottom_radius);
    let reference = crate::accuracy::reference_samples(atmosphere, &queries, crate::Samples::REFERENCE);
    matched_error_study_with(atmosphere, luts, &queries, &reference, &STUDY_LADDER)
}
