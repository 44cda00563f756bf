//! The LUT parameterization: how (view height, view zenith, sun zenith, view–sun angle) map
//! to texture coordinates and back. This is Bruneton 2017's distance-based, horizon-aware
//! mapping with texel-centre remapping; `docs/FORMAT.md` explains it and
//! `runtime/shaders/mapping.wgsl` is its WGSL twin (the two are tested against each other).
//!
//! The inscatter table's domain is configurable ([`LutDomain`]): its parameterization
//! ([`Parameterization::HorizonAware`], the default, or a naive [`Parameterization::Linear`]
//! one for accuracy studies) and the highest view height it covers (`max_view_height`). The
//! optical-depth table always uses the horizon-aware mapping over the whole atmosphere: sun
//! transmittance is needed at every scattering point, whatever the viewer's height.
//!
//! Notation: `r` is the distance from the planet centre (m), `mu` the cosine of the view
//! zenith angle, `mu_s` the cosine of the sun zenith angle, `nu` the cosine of the angle
//! between view and sun directions. Texture coordinates are in [0, 1].

use crate::geometry::distance_to_top;
use serde::{Deserialize, Serialize};

/// Table sizes. The optical-depth table is `optical_depth_mu × optical_depth_r`; the inscatter
/// table is a 3D texture of `inscatter_nu·inscatter_mu_s × inscatter_mu × inscatter_r` texels
/// (the ν axis packed into x).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LutSizes {
    /// Optical-depth table: samples over the view zenith (x axis).
    pub optical_depth_mu: u32,
    /// Optical-depth table: samples over the view height (y axis).
    pub optical_depth_r: u32,
    /// Inscatter: samples over the view–sun angle ν (1 = the pure 3D table).
    pub inscatter_nu: u32,
    /// Inscatter: samples over the sun zenith.
    pub inscatter_mu_s: u32,
    /// Inscatter: samples over the view zenith; even, half for rays that hit the ground.
    pub inscatter_mu: u32,
    /// Inscatter: samples over the view height (1 = a single row at height 0, for scenes
    /// viewed from the ground only).
    pub inscatter_r: u32,
}

impl Default for LutSizes {
    /// The defaults chosen from the size study in the README ("Default sizes and accuracy"):
    /// the smallest tables measured that keep the daytime sky radiance RMS error at a third of
    /// the 1 % target with the whole set under 4 MiB (2.9 MB in half): 8 ν slices (1 slice —
    /// the pure 3D table — is 19× worse), 32 sun zeniths (16 is 2.5× worse in twilight),
    /// 96 view zeniths and 24 heights.
    fn default() -> Self {
        LutSizes {
            optical_depth_mu: 256,
            optical_depth_r: 64,
            inscatter_nu: 8,
            inscatter_mu_s: 32,
            inscatter_mu: 96,
            inscatter_r: 24,
        }
    }
}

impl LutSizes {
    /// Width, height and depth of the inscatter 3D texture.
    pub fn inscatter_extent(&self) -> [u32; 3] {
        [self.inscatter_nu * self.inscatter_mu_s, self.inscatter_mu, self.inscatter_r]
    }

    /// Checks that every axis is usable; the error names the axis and its value.
    pub fn validate(&self) -> Result<(), String> {
        let axes = [
            ("optical_depth_mu", self.optical_depth_mu, 2),
            ("optical_depth_r", self.optical_depth_r, 2),
            ("inscatter_nu", self.inscatter_nu, 1),
            ("inscatter_mu_s", self.inscatter_mu_s, 2),
            ("inscatter_mu", self.inscatter_mu, 4),
            ("inscatter_r", self.inscatter_r, 1),
        ];
        for (name, value, min) in axes {
            if value < min || value > 4096 {
                return Err(format!("size {name} = {value}: must be in {min}..=4096"));
            }
        }
        if self.inscatter_mu % 2 != 0 {
            return Err(format!("size inscatter_mu = {}: must be even (half the rows are ground rays)", self.inscatter_mu));
        }
        if self.inscatter_nu * self.inscatter_mu_s > 16384 {
            return Err(format!(
                "sizes inscatter_nu × inscatter_mu_s = {}: must be at most 16384",
                self.inscatter_nu * self.inscatter_mu_s
            ));
        }
        Ok(())
    }
}

/// How the inscatter table's axes are spread over (r, μ, μs). The optical-depth table is
/// always [`Parameterization::HorizonAware`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Parameterization {
    /// Bruneton 2017's distance-based mapping: height even in ρ = √(r² − R²), view zenith
    /// split at the horizon into a ground half and a sky half that are never filtered across,
    /// sun zenith crowded near the horizon. The default.
    #[default]
    HorizonAware,
    /// The naive mapping, for accuracy studies: height linear over [0, max_view_height],
    /// `u_μ = (μ + 1)/2` over one axis with no ground/sky split (so filtering mixes ground and
    /// sky rays across the horizon), μs linear over [μs_min, 1]. ν as in the default.
    Linear,
}

impl Parameterization {
    /// The name used in files, configs and on the command line: "horizon-aware" or "linear".
    pub fn name(self) -> &'static str {
        match self {
            Parameterization::HorizonAware => "horizon-aware",
            Parameterization::Linear => "linear",
        }
    }

    /// Parses [`Parameterization::name`]; the error names the unknown value.
    pub fn from_name(name: &str) -> Result<Parameterization, String> {
        match name {
            "horizon-aware" => Ok(Parameterization::HorizonAware),
            "linear" => Ok(Parameterization::Linear),
            other => Err(format!("unknown parameterization {other:?} (known: horizon-aware, linear)")),
        }
    }
}

/// What the inscatter table covers and how: its [`Parameterization`] and the highest view
/// height it holds. `Default` is the full horizon-aware table of earlier versions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LutDomain {
    /// Mapping of the inscatter axes.
    pub parameterization: Parameterization,
    /// Highest viewer height the inscatter table covers (m above the ground); `None` = the
    /// whole atmosphere (top − bottom). Must be > 0 and ≤ top − bottom. The height axis spans
    /// [0, max_view_height]; lookups from higher viewers read its top row (see
    /// [`crate::Luts::sample`]).
    pub max_view_height: Option<f64>,
}

impl LutDomain {
    /// Whether this is the default domain (full atmosphere, horizon-aware).
    pub fn is_default(&self) -> bool {
        *self == LutDomain::default()
    }

    /// Checks `max_view_height` against the atmosphere's thickness `top − bottom` (m); the
    /// error names the value.
    pub fn validate(&self, bottom_radius: f64, top_radius: f64) -> Result<(), String> {
        if let Some(h) = self.max_view_height {
            let thickness = top_radius - bottom_radius;
            if !(h.is_finite() && h > 0.0 && h <= thickness) {
                return Err(format!(
                    "max_view_height = {h} m: must be > 0 and at most the atmosphere's thickness top − bottom = {thickness} m"
                ));
            }
        }
        Ok(())
    }

    /// The covered view-height range (m): `max_view_height`, or top − bottom when `None`.
    pub fn view_height_range(&self, bottom_radius: f64, top_radius: f64) -> f64 {
        self.max_view_height.unwrap_or(top_radius - bottom_radius)
    }
}

/// Names of the WGSL pipeline-overridable constants that select the shader paths a baked set
/// needs (declared in `runtime/shaders/mapping.wgsl` and `runtime/shaders/sky.wgsl`).
pub const WGSL_LINEAR_MAPPING: &str = "SKYLUT_LINEAR_MAPPING";
/// See [`WGSL_LINEAR_MAPPING`]; false when the set has no Mie table.
pub const WGSL_HAS_MIE: &str = "SKYLUT_HAS_MIE";

/// The value of `SKYLUT_LINEAR_MAPPING` (as wgpu's pipeline constants take it: 1.0 = true).
pub fn wgsl_linear_mapping_constant(parameterization: Parameterization) -> (&'static str, f64) {
    (WGSL_LINEAR_MAPPING, if parameterization == Parameterization::Linear { 1.0 } else { 0.0 })
}

/// The planet geometry the mapping needs (m), the lowest covered sun zenith cosine and the
/// inscatter table's domain (see [`LutDomain`]; `crate::lut::planet_of` gives the default).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Planet {
    pub bottom_radius: f64,
    pub top_radius: f64,
    pub mu_s_min: f64,
    /// Highest view height the inscatter table covers (m), in (0, top − bottom].
    pub max_view_height: f64,
    /// Mapping of the inscatter table (the optical-depth table ignores it).
    pub parameterization: Parameterization,
}

impl Planet {
    /// ρ at the top of the inscatter table's height range, √(h·(2R + h)) with h =
    /// `max_view_height` (= [`Planet::horizon_length`] for the full range, to the bit).
    pub fn inscatter_rho_max(&self) -> f64 {
        let h = self.max_view_height;
        (h * (2.0 * self.bottom_radius + h)).sqrt()
    }

    /// The inscatter height axis' unit coordinate of radius r, clamped to [0, 1] (heights
    /// above `max_view_height` clamp to the top row): ρ/ρ_max horizon-aware, h/max_view_height
    /// linear.
    pub fn inscatter_unit_r(&self, r: f64) -> f64 {
        let x = match self.parameterization {
            Parameterization::HorizonAware => self.rho(r) / self.inscatter_rho_max(),
            Parameterization::Linear => (r - self.bottom_radius) / self.max_view_height,
        };
        x.clamp(0.0, 1.0)
    }

    /// Inverse of [`Planet::inscatter_unit_r`]: the radius (m) at unit coordinate x.
    pub fn inscatter_radius_from_unit(&self, x: f64) -> f64 {
        match self.parameterization {
            Parameterization::HorizonAware => self.radius_from_rho(self.inscatter_rho_max() * x),
            Parameterization::Linear => (self.bottom_radius + self.max_view_height * x).min(self.top_radius),
        }
    }

    /// Distance from the ground to the top along the horizontal ray at the ground (m):
    /// √(top² − bottom²), written H in Bruneton's paper.
    pub fn horizon_length(&self) -> f64 {
        ((self.top_radius - self.bottom_radius) * (self.top_radius + self.bottom_radius)).sqrt()
    }

    /// Inverse of [`Planet::rho`], clamped to the top: bottom + ρ²/(√(ρ² + bottom²) + bottom),
    /// a form that keeps small heights exact in f32 too.
    pub fn radius_from_rho(&self, rho: f64) -> f64 {
        let h0 = rho * rho / ((rho * rho + self.bottom_radius * self.bottom_radius).sqrt() + self.bottom_radius);
        (self.bottom_radius + h0).min(self.top_radius)
    }

    /// Distance from the ground sphere along its tangent to the point at radius r:
    /// ρ = √(r² − bottom²) (m).
    pub fn rho(&self, r: f64) -> f64 {
        ((r - self.bottom_radius) * (r + self.bottom_radius)).max(0.0).sqrt()
    }
}

/// Maps x ∈ [0, 1] to a texture coordinate so that x = 0 and x = 1 fall on the centres of the
/// first and last of `n` texels.
pub fn texel_centre_from_unit(x: f64, n: u32) -> f64 {
    0.5 / n as f64 + x * (1.0 - 1.0 / n as f64)
}

/// Inverse of [`texel_centre_from_unit`]. A single texel (`n` = 1) stands for x = 0.
pub fn unit_from_texel_centre(u: f64, n: u32) -> f64 {
    if n <= 1 {
        return 0.0;
    }
    (u - 0.5 / n as f64) / (1.0 - 1.0 / n as f64)
}

/// Optical-depth table coordinates (u over μ, v over r) of the ray (r, μ), which must not hit
/// the ground. u spreads the texels over the distance to the top, between its smallest value
/// (straight up) and its largest (the horizon ray), so the horizon gets as many as the zenith.
pub fn optical_depth_uv(planet: &Planet, r: f64, mu: f64, sizes: &LutSizes) -> [f64; 2] {
    let h = planet.horizon_length();
    let rho = planet.rho(r);
    let d = distance_to_top(r, mu, planet.top_radius);
    let d_min = planet.top_radius - r;
    let d_max = rho + h;
    let x_mu = if d_max > d_min { (d - d_min) / (d_max - d_min) } else { 0.0 };
    let x_r = rho / h;
    [
        texel_centre_from_unit(x_mu.clamp(0.0, 1.0), sizes.optical_depth_mu),
        texel_centre_from_unit(x_r.clamp(0.0, 1.0), sizes.optical_depth_r),
    ]
}

/// Inverse of [`optical_depth_uv`]: the (r, μ) at texture coordinates (u, v).
pub fn optical_depth_r_mu(planet: &Planet, uv: [f64; 2], sizes: &LutSizes) -> (f64, f64) {
    let h = planet.horizon_length();
    let x_mu = unit_from_texel_centre(uv[0], sizes.optical_depth_mu);
    let x_r = unit_from_texel_centre(uv[1], sizes.optical_depth_r);
    let rho = h * x_r;
    let r = planet.radius_from_rho(rho);
    let d_min = planet.top_radius - r;
    let d_max = rho + h;
    let d = d_min + x_mu * (d_max - d_min);
    let mu = if d <= 0.0 { 1.0 } else { ((h * h - rho * rho - d * d) / (2.0 * r * d)).clamp(-1.0, 1.0) };
    (r, mu)
}

/// Inscatter table coordinates of (r, μ, μs, ν): `[u_nu, u_mu_s, u_mu, u_r]`, each in [0, 1],
/// in the planet's [`Parameterization`]. The height coordinate clamps at `max_view_height`.
///
/// Horizon-aware: `u_mu` < 0.5 holds rays that hit the ground and `u_mu` ≥ 0.5 rays that do
/// not; each half is texel-centre remapped on its own, so filtering never mixes the two across
/// the horizon. `ray_hits_ground` must be the caller's decision for this ray (pass the same
/// value the geometry uses, so a ray exactly at the horizon is looked up in one half
/// consistently). Linear: `u_mu` = (μ + 1)/2 texel-centre remapped over the whole axis and
/// `ray_hits_ground` is not used by the coordinates.
pub fn inscatter_uvwz(
    planet: &Planet,
    r: f64,
    mu: f64,
    mu_s: f64,
    nu: f64,
    ray_hits_ground: bool,
    sizes: &LutSizes,
) -> [f64; 4] {
    uvwz_with(planet, r, mu, mu_s, nu, ray_hits_ground, sizes, GroundRows::Length)
}

/// [`inscatter_uvwz`] of the multiple-scattering table: the same, except that horizon-aware
/// ground rays are spaced by [`multiple_ground_unit`] (their length's logarithm blended with
/// the length) instead of linearly in the length.
pub fn multiple_uvwz(planet: &Planet, r: f64, mu: f64, mu_s: f64, nu: f64, ray_hits_ground: bool, sizes: &LutSizes) -> [f64; 4] {
    uvwz_with(planet, r, mu, mu_s, nu, ray_hits_ground, sizes, GroundRows::LogLength)
}

/// How the ground half of the view-zenith axis spaces its rows (horizon-aware only).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum GroundRows {
    /// Linear in the ray's length d (the inscatter table).
    Length,
    /// [`multiple_ground_unit`] (the multiple-scattering table).
    LogLength,
}

/// Unit coordinate of a ground ray of length `d` in the multiple-scattering table's ground
/// half, between `d_min` = r − bottom (straight down) and `d_max` = ρ (grazing the ground):
/// the mean of the linear coordinate (d − d_min)/(d_max − d_min) and the logarithmic one
/// ln(d/d_min)/ln(d_max/d_min). Near the ground every ground ray but the steepest is nearly
/// horizontal in the linear coordinate (from 10 m up, rays 0–80° from straight down span
/// 0.4 % of it, less than one of 32 rows), yet their multiply-scattered light changes with the
/// direction through the phase functions (the sky is brightest towards the horizon at sunset):
/// the logarithm resolves those directions (at 10 m, 40° from straight down is 0.6 rows up),
/// the linear part keeps half the linear rows' resolution where rays grow long towards the
/// horizon. 0 where the half is degenerate (at the ground).
pub fn multiple_ground_unit(d: f64, d_min: f64, d_max: f64) -> f64 {
    if !(d_min > 0.0 && d_max > d_min) {
        return 0.0;
    }
    let linear = ((d - d_min) / (d_max - d_min)).clamp(0.0, 1.0);
    let log = ((d.max(d_min) / d_min).ln() / (d_max / d_min).ln()).clamp(0.0, 1.0);
    0.5 * (linear + log)
}

/// The ground ray length d (m) whose [`multiple_ground_unit`] is `x`: bisection over
/// s = ln(d/d_min) (the coordinate increases with s); d_min + x·(d_max − d_min) where the half
/// is degenerate.
pub fn multiple_ground_distance(x: f64, d_min: f64, d_max: f64) -> f64 {
    if !(d_min > 0.0 && d_max > d_min) {
        return d_min + x * (d_max - d_min);
    }
    let x = x.clamp(0.0, 1.0);
    let l = (d_max / d_min).ln();
    let unit = |s: f64| 0.5 * ((d_min * s.exp_m1() / (d_max - d_min)).min(1.0) + s / l);
    let (mut lo, mut hi) = (0.0, l);
    for _ in 0..MULTIPLE_GROUND_BISECTIONS {
        let mid = 0.5 * (lo + hi);
        if unit(mid) < x {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (d_min * (0.5 * (lo + hi)).exp()).clamp(d_min, d_max)
}

/// Bisection steps of [`multiple_ground_distance`] (and its WGSL twin): 2⁻⁴⁰ of ln(d_max/d_min).
pub const MULTIPLE_GROUND_BISECTIONS: u32 = 40;

#[allow(clippy::too_many_arguments)]
fn uvwz_with(planet: &Planet, r: f64, mu: f64, mu_s: f64, nu: f64, ray_hits_ground: bool, sizes: &LutSizes, rows: GroundRows) -> [f64; 4] {
    let u_r = texel_centre_from_unit(planet.inscatter_unit_r(r), sizes.inscatter_r);
    let u_nu = ((nu + 1.0) / 2.0).clamp(0.0, 1.0);
    if planet.parameterization == Parameterization::Linear {
        let u_mu = texel_centre_from_unit(((mu + 1.0) / 2.0).clamp(0.0, 1.0), sizes.inscatter_mu);
        let x_mu_s = ((mu_s - planet.mu_s_min) / (1.0 - planet.mu_s_min)).clamp(0.0, 1.0);
        return [u_nu, texel_centre_from_unit(x_mu_s, sizes.inscatter_mu_s), u_mu, u_r];
    }
    let h = planet.horizon_length();
    let rho = planet.rho(r);

    let r_mu = r * mu;
    let discriminant = r_mu * r_mu - (r - planet.bottom_radius) * (r + planet.bottom_radius);
    let half = sizes.inscatter_mu / 2;
    let u_mu = if ray_hits_ground {
        // Distance to the ground, between r − bottom (straight down) and ρ (the horizon).
        let d = -r_mu - discriminant.max(0.0).sqrt();
        let d_min = r - planet.bottom_radius;
        let d_max = rho;
        let x = match rows {
            GroundRows::Length if d_max == d_min => 0.0,
            GroundRows::Length => (d - d_min) / (d_max - d_min),
            GroundRows::LogLength => multiple_ground_unit(d, d_min, d_max),
        };
        0.5 - 0.5 * texel_centre_from_unit(x.clamp(0.0, 1.0), half)
    } else {
        // Distance to the top, between top − r (straight up) and ρ + H (the horizon).
        let d = -r_mu + (discriminant + h * h).max(0.0).sqrt();
        let d_min = planet.top_radius - r;
        let d_max = rho + h;
        let x = if d_max > d_min { (d - d_min) / (d_max - d_min) } else { 0.0 };
        0.5 + 0.5 * texel_centre_from_unit(x.clamp(0.0, 1.0), half)
    };

    let u_mu_s = texel_centre_from_unit(unit_from_mu_s(planet, mu_s), sizes.inscatter_mu_s);
    [u_nu, u_mu_s, u_mu, u_r]
}

/// How much the sun-zenith axis is stretched towards its low end (format version 4):
/// x ↦ x + k·x(1 − x) with k = 0.6 moves texels from the day (sun zenith < 80°, smooth: 11 of
/// the default 32 texels before, 7.5 now) to twilight (90–102°: 10 before, 14 now), where the
/// stored ratio still varies within a texel; sunset keeps its 9.5. Measured on the eval's
/// dense low-sun queries with the sun-attenuated model: twilight p99 28 % → 16 %, sunset max
/// 6.7 % → 4.2 %, the day unchanged.
pub const MU_S_WARP: f64 = 0.6;

/// [`MU_S_WARP`]'s stretch of the unit sun-zenith coordinate, and its inverse.
pub fn warp_mu_s_unit(x: f64) -> f64 {
    x + MU_S_WARP * x * (1.0 - x)
}

fn unwarp_mu_s_unit(w: f64) -> f64 {
    let k = MU_S_WARP;
    // k x² − (1 + k) x + w = 0, the root in [0, 1] in its conjugate (cancellation-free) form.
    2.0 * w / ((1.0 + k) + ((1.0 + k) * (1.0 + k) - 4.0 * k * w).max(0.0).sqrt())
}

/// The sun-zenith axis: Bruneton 2017's x = max(1 − a/A, 0) / (1 + a), with a, A the
/// distances to the top from the ground towards μs and towards μs_min, normalised — more
/// texels near the horizon, 0 at μs_min — stretched by [`warp_mu_s_unit`].
pub fn unit_from_mu_s(planet: &Planet, mu_s: f64) -> f64 {
    let h = planet.horizon_length();
    let d_min = planet.top_radius - planet.bottom_radius;
    let d_max = h;
    let d = distance_to_top(planet.bottom_radius, mu_s, planet.top_radius);
    let a = (d - d_min) / (d_max - d_min);
    let big_d = distance_to_top(planet.bottom_radius, planet.mu_s_min, planet.top_radius);
    let big_a = (big_d - d_min) / (d_max - d_min);
    warp_mu_s_unit(((1.0 - a / big_a).max(0.0) / (1.0 + a)).clamp(0.0, 1.0))
}

fn mu_s_from_unit(planet: &Planet, x: f64) -> f64 {
    let x = unwarp_mu_s_unit(x);
    let h = planet.horizon_length();
    let d_min = planet.top_radius - planet.bottom_radius;
    let d_max = h;
    let big_d = distance_to_top(planet.bottom_radius, planet.mu_s_min, planet.top_radius);
    let big_a = (big_d - d_min) / (d_max - d_min);
    let a = (big_a - x * big_a) / (1.0 + x * big_a);
    let d = d_min + a.min(big_a) * (d_max - d_min);
    if d <= 0.0 { 1.0 } else { ((h * h - d * d) / (2.0 * planet.bottom_radius * d)).clamp(-1.0, 1.0) }
}

/// Most scale heights the model spans from the ground to the top of the atmosphere (50, so
/// the model density stays ≥ e^{−50} ≈ 2·10⁻²² there, far inside f32's normal range).
pub const MODEL_MAX_SCALE_HEIGHTS: f64 = 50.0;

/// The scale height (m) the normalization model uses for a requested `scale_height` (the
/// vertical column c₀): at least (top − bottom)/[`MODEL_MAX_SCALE_HEIGHTS`]. Without the floor
/// an atmosphere much thicker than its Rayleigh scale height (100 m of scale height under a
/// 100 km top) had a model density e^{−1000} = 0 at the top: the bake's d → 0 limit divided
/// 0 by 0 (NaN texels) and the GPU's f32 underflowed already 10 km up. Earth's c₀ (8 km, top
/// 100 km up: 12.5 scale heights) is unaffected; the model is only a normalization, so a
/// larger scale height just leaves more of the height variation to the table.
pub fn model_scale_height(planet: &Planet, scale_height: f64) -> f64 {
    scale_height.max((planet.top_radius - planet.bottom_radius) / MODEL_MAX_SCALE_HEIGHTS)
}

/// The ray and sun that one inscatter texel stands for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InscatterTexel {
    /// Distance of the viewer from the planet centre (m).
    pub r: f64,
    /// View zenith cosine.
    pub mu: f64,
    /// Sun zenith cosine.
    pub mu_s: f64,
    /// View–sun cosine.
    pub nu: f64,
    /// Whether the ray ends on the ground (else at the top of the atmosphere).
    pub ray_hits_ground: bool,
    /// Length of the ray to the ground or the top (m), straight from the mapping. Recomputing it
    /// from (r, μ) would be ill-conditioned for the ray that grazes the ground: there
    /// ∂d/∂r is unbounded (0.25 m in r moves d by ~2 km).
    pub ray_length: f64,
}

/// The ray and sun that texel (x, y, z) of the inscatter table stands for. x runs over ν
/// slices of `inscatter_mu_s` texels each. With `inscatter_nu` = 1 the table is the pure 3D
/// one and ν is taken as μ·μs (sun and view 90° apart in azimuth, the middle of the possible
/// range).
pub fn inscatter_texel(planet: &Planet, texel: [u32; 3], sizes: &LutSizes) -> InscatterTexel {
    let u_r = (texel[2] as f64 + 0.5) / sizes.inscatter_r as f64;
    let x_r = unit_from_texel_centre(u_r, sizes.inscatter_r);
    inscatter_texel_at(planet, texel, sizes, planet.inscatter_radius_from_unit(x_r), x_r)
}

/// [`inscatter_texel`] of the multiple-scattering table ([`multiple_texel_at`]).
pub fn multiple_texel(planet: &Planet, texel: [u32; 3], sizes: &LutSizes) -> InscatterTexel {
    let u_r = (texel[2] as f64 + 0.5) / sizes.inscatter_r as f64;
    let x_r = unit_from_texel_centre(u_r, sizes.inscatter_r);
    multiple_texel_at(planet, texel, sizes, planet.inscatter_radius_from_unit(x_r), x_r)
}

/// [`inscatter_texel`] with the texel's radius given as `r` (and its unit height coordinate
/// `x_r`): the multiple-scattering bake evaluates the ground rays of the bottom row slightly
/// above the ground, where the mapping's ground half is not degenerate (at r = bottom every
/// ground ray has length 0 and points straight down).
pub fn inscatter_texel_at(planet: &Planet, texel: [u32; 3], sizes: &LutSizes, r: f64, x_r: f64) -> InscatterTexel {
    texel_with(planet, texel, sizes, r, x_r, GroundRows::Length)
}

/// [`inscatter_texel_at`] of the multiple-scattering table, whose horizon-aware ground rows
/// are spaced by [`multiple_ground_unit`] ([`multiple_uvwz`] inverts it).
pub fn multiple_texel_at(planet: &Planet, texel: [u32; 3], sizes: &LutSizes, r: f64, x_r: f64) -> InscatterTexel {
    texel_with(planet, texel, sizes, r, x_r, GroundRows::LogLength)
}

fn texel_with(planet: &Planet, texel: [u32; 3], sizes: &LutSizes, r: f64, x_r: f64, rows: GroundRows) -> InscatterTexel {
    let h = planet.horizon_length();
    let nu_index = texel[0] / sizes.inscatter_mu_s;
    let mu_s_index = texel[0] % sizes.inscatter_mu_s;
    let u_mu_s = (mu_s_index as f64 + 0.5) / sizes.inscatter_mu_s as f64;
    let u_mu = (texel[1] as f64 + 0.5) / sizes.inscatter_mu as f64;
    let (mu, sin_view, ray_hits_ground, ray_length, mu_s) = if planet.parameterization == Parameterization::Linear {
        // μ = 2x − 1, so 1 − μ² = 4x(1 − x) exactly; the ray's own μ decides ground or sky.
        let x = unit_from_texel_centre(u_mu, sizes.inscatter_mu);
        let mu = 2.0 * x - 1.0;
        let ground = crate::geometry::ray_hits_ground(r, mu, planet.bottom_radius);
        let length = if ground {
            crate::geometry::distance_to_bottom(r, mu, planet.bottom_radius)
        } else {
            distance_to_top(r, mu, planet.top_radius)
        };
        let x_s = unit_from_texel_centre(u_mu_s, sizes.inscatter_mu_s);
        let mu_s = planet.mu_s_min + x_s * (1.0 - planet.mu_s_min);
        (mu, 2.0 * (x * (1.0 - x)).max(0.0).sqrt(), ground, length, mu_s)
    } else {
        let rho = planet.inscatter_rho_max() * x_r;
        let half = sizes.inscatter_mu / 2;
        // μ from the distance d by the law of cosines, written through 1 ± μ, which stays exact
        // near straight down/up (where μ itself cannot hold the small sine in f32).
        let h0 = r - planet.bottom_radius;
        let (mu, sin_view, ground, length) = if u_mu < 0.5 {
            let d_min = h0;
            let d_max = rho;
            let x = unit_from_texel_centre(1.0 - 2.0 * u_mu, half).clamp(0.0, 1.0);
            let d = match rows {
                GroundRows::Length => d_min + (d_max - d_min) * x,
                GroundRows::LogLength => multiple_ground_distance(x, d_min, d_max),
            };
            // 1 + μ = (R² − (r − d)²) / (2rd) = (d − h0)(2R + h0 − d) / (2rd)
            let one_plus_mu = if d <= 0.0 { 0.0 } else { ((d - d_min) * (2.0 * planet.bottom_radius + h0 - d) / (2.0 * r * d)).clamp(0.0, 2.0) };
            (one_plus_mu - 1.0, (one_plus_mu * (2.0 - one_plus_mu)).sqrt(), true, d)
        } else {
            let d_min = planet.top_radius - r;
            let d_max = rho + h;
            let d = d_min + (d_max - d_min) * unit_from_texel_centre(2.0 * u_mu - 1.0, half).clamp(0.0, 1.0);
            // 1 − μ = ((r + d)² − top²) / (2rd) = (d − d_min)(r + d + top) / (2rd)
            let one_minus_mu = if d <= 0.0 { 0.0 } else { ((d - d_min) * (r + d + planet.top_radius) / (2.0 * r * d)).clamp(0.0, 2.0) };
            (1.0 - one_minus_mu, (one_minus_mu * (2.0 - one_minus_mu)).sqrt(), false, d)
        };
        // The half decides: the outermost ground row is the ray grazing the ground exactly,
        // which the integrator follows to the tangent point whatever rounding says about μ.
        (mu, sin_view, ground, length, mu_s_from_unit(planet, unit_from_texel_centre(u_mu_s, sizes.inscatter_mu_s)))
    };
    let spread = sin_view * (1.0 - mu_s * mu_s).max(0.0).sqrt();
    let nu = if sizes.inscatter_nu == 1 {
        mu * mu_s
    } else {
        let u_nu = nu_index as f64 / (sizes.inscatter_nu - 1) as f64;
        (2.0 * u_nu - 1.0).clamp(mu * mu_s - spread, mu * mu_s + spread)
    };
    InscatterTexel { r, mu, mu_s, nu, ray_hits_ground, ray_length }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::atmosphere::Atmosphere;

    fn earth() -> Planet {
        let a = Atmosphere::earth();
        crate::lut::planet_of(&a)
    }

    #[test]
    fn optical_depth_mapping_round_trips() {
        let p = earth();
        let s = LutSizes::default();
        for &h in &[0.0, 10.0, 1000.0, 30_000.0, 99_999.0] {
            let r = p.bottom_radius + h;
            let mu_h = crate::geometry::horizon_mu(r, p.bottom_radius);
            for &mu in &[1.0, 0.5, 0.01, 0.0, mu_h + 1e-6] {
                if mu < mu_h {
                    continue;
                }
                let uv = optical_depth_uv(&p, r, mu, &s);
                let (r2, mu2) = optical_depth_r_mu(&p, uv, &s);
                assert!((r2 - r).abs() < 1e-3, "r {r} -> {r2}");
                assert!((mu2 - mu).abs() < 1e-6, "h {h} mu {mu} -> {mu2}");
            }
        }
    }

    #[test]
    fn inscatter_mapping_round_trips_at_texel_centres() {
        let p = earth();
        let s = LutSizes { inscatter_nu: 4, inscatter_mu_s: 8, inscatter_mu: 16, inscatter_r: 6, ..LutSizes::default() };
        let [w, hgt, d] = s.inscatter_extent();
        for z in 0..d {
            for y in 0..hgt {
                for x in 0..w {
                    let InscatterTexel { r, mu, mu_s, nu, ray_hits_ground: ground, ray_length } = inscatter_texel(&p, [x, y, z], &s);
                    let geometric = if ground {
                        crate::geometry::distance_to_bottom(r, mu, p.bottom_radius)
                    } else {
                        distance_to_top(r, mu, p.top_radius)
                    };
                    // Within 2 m: the grazing row is ill-conditioned (see InscatterTexel::ray_length).
                    assert!((geometric - ray_length).abs() < 2.0 + 1e-9 * ray_length, "{geometric} vs {ray_length}");
                    let u = inscatter_uvwz(&p, r, mu, mu_s, nu, ground, &s);
                    let expect_mu = (y as f64 + 0.5) / hgt as f64;
                    let expect_mu_s = ((x % 8) as f64 + 0.5) / 8.0;
                    let expect_r = (z as f64 + 0.5) / d as f64;
                    // At r = bottom the ground half collapses to μ = −1, so skip its u_mu.
                    if !(z == 0 && ground) {
                        assert!((u[2] - expect_mu).abs() < 1e-6, "texel {x},{y},{z}: u_mu {} vs {}", u[2], expect_mu);
                    }
                    assert!((u[1] - expect_mu_s).abs() < 1e-6, "u_mu_s {} vs {}", u[1], expect_mu_s);
                    assert!((u[3] - expect_r).abs() < 1e-6);
                    assert!(mu_s >= p.mu_s_min - 1e-12);
                }
            }
        }
    }

    #[test]
    fn horizon_rays_stay_in_their_half() {
        // Ground rays fill texel rows [0, MU/2 − 1] (row 0 = horizon, row MU/2 − 1 = straight
        // down); sky rays fill [MU/2, MU − 1] (straight up to horizon). A lookup stays between
        // the centres of its half's first and last rows, so filtering never mixes the halves.
        let p = earth();
        let s = LutSizes::default();
        let rows = s.inscatter_mu as f64;
        for h in [0.0, 500.0, 20_000.0, 99_000.0] {
            let r = p.bottom_radius + h;
            let mu_h = crate::geometry::horizon_mu(r, p.bottom_radius);
            for k in 0..=200 {
                let mu = -1.0 + 2.0 * k as f64 / 200.0;
                let ground = crate::geometry::ray_hits_ground(r, mu, p.bottom_radius);
                let u = inscatter_uvwz(&p, r, mu, 0.5, 0.0, ground, &s)[2] * rows;
                let (lo, hi) = if ground { (0.5, rows / 2.0 - 0.5) } else { (rows / 2.0 + 0.5, rows - 0.5) };
                assert!(u >= lo - 1e-9 && u <= hi + 1e-9, "h {h} mu {mu}: row {u} outside [{lo}, {hi}]");
            }
            if h > 0.0 {
                let below = inscatter_uvwz(&p, r, mu_h - 1e-9, 0.5, 0.0, true, &s)[2] * rows;
                let above = inscatter_uvwz(&p, r, mu_h + 1e-9, 0.5, 0.0, false, &s)[2] * rows;
                // δμ = 1e-9 moves the ground distance by r·√(2|μ_h|δμ) ≈ 30 m of ρ ≈ 80 km at
                // 500 m: ≈ 0.03 rows; allow 0.05.
                assert!((below - 0.5).abs() < 0.05, "just below the horizon: row {below}");
                assert!((above - (rows - 0.5)).abs() < 0.05, "just above the horizon: row {above}");
            }
        }
    }

    fn planet_with(parameterization: Parameterization, max_view_height: Option<f64>) -> Planet {
        crate::lut::planet_for(&Atmosphere::earth(), &LutDomain { parameterization, max_view_height })
    }

    #[test]
    fn default_domain_is_the_full_horizon_aware_table_to_the_bit() {
        for a in [Atmosphere::earth(), Atmosphere::paper()] {
            let p = crate::lut::planet_of(&a);
            assert_eq!(p.parameterization, Parameterization::HorizonAware);
            assert_eq!(p.max_view_height, a.top_radius - a.bottom_radius);
            assert_eq!(p.inscatter_rho_max().to_bits(), p.horizon_length().to_bits());
        }
    }

    /// Every texel of the linear and the restricted tables maps back to its own centre, and
    /// each texel's ray decides ground or sky from its own (r, μ).
    #[test]
    fn linear_and_restricted_mappings_round_trip_at_texel_centres() {
        let s = LutSizes { inscatter_nu: 3, inscatter_mu_s: 8, inscatter_mu: 16, inscatter_r: 5, ..LutSizes::default() };
        for (param, max_h) in [
            (Parameterization::Linear, None),
            (Parameterization::Linear, Some(20_000.0)),
            (Parameterization::HorizonAware, Some(20_000.0)),
        ] {
            let p = planet_with(param, max_h);
            let [w, hgt, d] = s.inscatter_extent();
            for z in 0..d {
                for y in 0..hgt {
                    for x in 0..w {
                        let t = inscatter_texel(&p, [x, y, z], &s);
                        let height = t.r - p.bottom_radius;
                        assert!(height >= 0.0 && height <= p.max_view_height + 1e-6, "{param:?}: height {height}");
                        if param == Parameterization::Linear {
                            assert_eq!(t.ray_hits_ground, crate::geometry::ray_hits_ground(t.r, t.mu, p.bottom_radius));
                            let expect_h = p.max_view_height * z as f64 / (d - 1) as f64;
                            assert!((height - expect_h).abs() < 1e-6, "linear heights are even: {height} vs {expect_h}");
                        }
                        let u = inscatter_uvwz(&p, t.r, t.mu, t.mu_s, t.nu, t.ray_hits_ground, &s);
                        let expect = [((x % 8) as f64 + 0.5) / 8.0, (y as f64 + 0.5) / hgt as f64, (z as f64 + 0.5) / d as f64];
                        let collapsed = param == Parameterization::HorizonAware && z == 0 && t.ray_hits_ground;
                        for k in 0..3 {
                            if k == 1 && collapsed {
                                continue;
                            }
                            assert!((u[k + 1] - expect[k]).abs() < 1e-6, "{param:?} {max_h:?} texel {x},{y},{z}: coord {k} {} vs {}", u[k + 1], expect[k]);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn heights_above_the_domain_clamp_to_its_top_row() {
        let s = LutSizes { inscatter_r: 4, ..LutSizes::default() };
        for param in [Parameterization::HorizonAware, Parameterization::Linear] {
            let p = planet_with(param, Some(20_000.0));
            for h in [20_000.0, 35_000.0, 100_000.0] {
                let u = inscatter_uvwz(&p, p.bottom_radius + h, 0.3, 0.5, 0.1, false, &s);
                assert!((u[3] - 3.5 / 4.0).abs() < 1e-12, "{param:?} at {h} m: u_r {}", u[3]);
            }
        }
    }

    #[test]
    fn a_single_height_row_sits_at_the_ground_without_nan() {
        let s = LutSizes { inscatter_r: 1, inscatter_mu: 8, inscatter_mu_s: 4, inscatter_nu: 2, ..LutSizes::default() };
        assert!(s.validate().is_ok());
        for param in [Parameterization::HorizonAware, Parameterization::Linear] {
            let p = planet_with(param, Some(10.0));
            for y in 0..8 {
                let t = inscatter_texel(&p, [1, y, 0], &s);
                assert_eq!(t.r, p.bottom_radius, "{param:?}");
                assert!(t.mu.is_finite() && t.mu_s.is_finite() && t.nu.is_finite() && t.ray_length.is_finite());
                let u = inscatter_uvwz(&p, t.r, t.mu, t.mu_s, t.nu, t.ray_hits_ground, &s);
                assert_eq!(u[3], 0.5);
                assert!(u.iter().all(|v| v.is_finite()));
            }
        }
        assert_eq!(unit_from_texel_centre(0.5, 1), 0.0);
    }

    #[test]
    fn domain_validation_names_the_value() {
        let a = Atmosphere::earth();
        let ok = |h: f64| LutDomain { max_view_height: Some(h), ..LutDomain::default() }.validate(a.bottom_radius, a.top_radius);
        assert!(ok(20_000.0).is_ok());
        assert!(ok(a.top_radius - a.bottom_radius).is_ok());
        for bad in [0.0, -5.0, 100_001.0, f64::NAN, f64::INFINITY] {
            let e = ok(bad).unwrap_err();
            assert!(e.contains("max_view_height") && e.contains(&format!("{bad}")), "{e}");
        }
        let e = Parameterization::from_name("log").unwrap_err();
        assert!(e.contains("\"log\""), "{e}");
        for p in [Parameterization::HorizonAware, Parameterization::Linear] {
            assert_eq!(Parameterization::from_name(p.name()), Ok(p));
        }
    }

    #[test]
    fn domain_serde_names() {
        let d: LutDomain = toml::from_str("parameterization = \"linear\"\nmax_view_height = 20000.0").unwrap();
        assert_eq!(d, LutDomain { parameterization: Parameterization::Linear, max_view_height: Some(20_000.0) });
        let d: LutDomain = toml::from_str("parameterization = \"horizon-aware\"").unwrap();
        assert!(d.is_default());
        assert!(toml::from_str::<LutDomain>("parameterization = \"log\"").is_err());
    }
}
