//! Aerial perspective: what the air between a viewer and a scene point does to the point's
//! light. A point of radiance L₀ at distance S along a view ray is seen as `T·L₀ + L_in`,
//! with T the transmittance of the segment and L_in the single-scattered sunlight the segment
//! adds ([`AerialPerspective::apply`]). Three ways to compute them, by cost
//! ([`AerialMode`]); `docs/AERIAL.md` has the measured accuracy of each against the float64
//! reference and when to pick which.
//!
//! Units: heights and distances in metres, cosines dimensionless, transmittance
//! dimensionless, radiance in W m⁻² sr⁻¹ nm⁻¹ per RGB channel (680, 550, 440 nm).
//!
//! The segment: a viewer at height h (m, clamped to [0, top − bottom] like
//! [`Luts::sample`]) looks along view zenith cosine μ (clamped to [−1, 1]); the segment is
//! the first S metres of that ray, cut where the ray meets the ground or leaves the top of
//! the atmosphere (S = +∞ means "to the end of the ray"). The sun is at zenith cosine μs with
//! view–sun cosine ν (both clamped to [−1, 1]).
//!
//! ```no_run
//! use skylut::aerial::{aerial_perspective, AerialMode};
//! let luts = skylut::load_luts(std::path::Path::new("runtime/luts/earth")).unwrap();
//! let mu = 88f64.to_radians().cos();
//! let mu_s = 60f64.to_radians().cos();
//! let nu = skylut::geometry::view_sun_cosine(mu, mu_s, 0.5);
//! // A mountain 20 km away seen from 300 m.
//! let ap = aerial_perspective(&luts, AerialMode::Lut, 300.0, mu, mu_s, nu, 20_000.0).unwrap();
//! let seen = ap.apply([0.01, 0.012, 0.015]);
//! # let _ = seen;
//! ```

use crate::atmosphere::{Atmosphere, DensityProfile};
#[cfg(test)]
use crate::atmosphere::DensityLayer;
use crate::geometry::{distance_to_bottom, distance_to_top, horizon_mu, radius_along_ray, ray_hits_ground, sun_mu_along_ray};
use crate::lut::Luts;
use crate::phase::{mie_phase, rayleigh_phase};
use std::fmt;
use std::str::FromStr;

/// How to compute the aerial perspective of a segment, cheapest first. See `docs/AERIAL.md`
/// for the cost and the measured error of each.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AerialMode {
    /// The seed paper's eq. 9: the air has the density of the viewer's altitude all along the
    /// segment, and the sunlight reaching it is the sunlight at the viewer:
    /// `T = e^{−βS}`, `L_in = E_s·β(θ)·(1 − e^{−βS})/β`. One optical-depth lookup (the sun's)
    /// and about a dozen exponentials.
    Paper,
    /// Exponential density per constituent along the paper's flat-Earth altitude h + y·μ,
    /// integrated in closed form, with the sunlight re-evaluated on a few pieces of the
    /// segment. Four pieces: 4 optical-depth lookups and about 56 exponentials.
    Exponential,
    /// The baked tables, made safe: the optical depth from two optical-depth lookups and the
    /// inscatter from the difference of two inscatter lookups, S(x) − T·S(p) (Bruneton 2017;
    /// what [`Luts::sample`] does with a distance), interpolated across a band around the
    /// horizon so that it is continuous there ([`HORIZON_BAND`]), and blended with the
    /// Exponential closed form where that is the more accurate of the two — short segments,
    /// where the difference is ill-conditioned. The most accurate mode at every distance;
    /// about twice the cost of [`Luts::sample`].
    Lut,
}

impl AerialMode {
    /// Every mode, cheapest first.
    pub const ALL: [AerialMode; 3] = [AerialMode::Paper, AerialMode::Exponential, AerialMode::Lut];

    /// The mode's name as [`FromStr`] reads it: `paper`, `exponential` or `lut`.
    pub fn name(self) -> &'static str {
        match self {
            AerialMode::Paper => "paper",
            AerialMode::Exponential => "exponential",
            AerialMode::Lut => "lut",
        }
    }
}

impl fmt::Display for AerialMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for AerialMode {
    type Err = AerialError;

    /// `paper`, `exponential` or `lut` (ASCII case ignored, surrounding spaces trimmed).
    fn from_str(s: &str) -> Result<AerialMode, AerialError> {
        let t = s.trim();
        AerialMode::ALL
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(t))
            .ok_or_else(|| AerialError::UnknownMode(s.to_string()))
    }
}

/// Why an aerial-perspective query was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum AerialError {
    /// The distance (m) is negative or NaN (+∞ is allowed: the whole ray).
    InvalidDistance(f64),
    /// Another input is NaN: the name of the parameter and its value.
    InvalidInput { name: &'static str, value: f64 },
    /// A mode name that is none of `paper`, `exponential`, `lut`.
    UnknownMode(String),
}

impl fmt::Display for AerialError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AerialError::InvalidDistance(d) => {
                write!(f, "invalid aerial-perspective distance {d} m: must be >= 0 (or +inf for the whole ray)")
            }
            AerialError::InvalidInput { name, value } => {
                write!(f, "invalid aerial-perspective input {name} = {value}: must not be NaN")
            }
            AerialError::UnknownMode(s) => {
                write!(f, "unknown aerial-perspective mode {s:?}: expected \"paper\", \"exponential\" or \"lut\"")
            }
        }
    }
}

impl std::error::Error for AerialError {}

/// The effect of one segment of air on the light crossing it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AerialPerspective {
    /// Transmittance of the segment, per channel (dimensionless, in [0, 1]).
    pub transmittance: [f64; 3],
    /// Single-scattered sunlight the segment sends to the viewer, phase applied, sun disk
    /// excluded (W m⁻² sr⁻¹ nm⁻¹).
    pub inscatter: [f64; 3],
}

impl AerialPerspective {
    /// The empty segment: T = 1, L_in = 0.
    pub const NONE: AerialPerspective = AerialPerspective { transmittance: [1.0; 3], inscatter: [0.0; 3] };

    /// What the viewer sees of a scene point of radiance `scene_radiance`
    /// (W m⁻² sr⁻¹ nm⁻¹) at the segment's end: `T·L₀ + L_in` (same units).
    pub fn apply(&self, scene_radiance: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|c| self.transmittance[c] * scene_radiance[c] + self.inscatter[c])
    }
}

/// Transmittance and inscatter of the segment of length `distance_m` (m) of the view ray from
/// a viewer at `height_m` (m above the ground, clamped to [0, top − bottom]) along view
/// zenith cosine `mu` (clamped to [−1, 1]), with the sun at zenith cosine `mu_s` and view–sun
/// cosine `nu` (both clamped to [−1, 1]).
///
/// The segment is cut where the ray meets the ground or leaves the atmosphere;
/// `distance_m = f64::INFINITY` means the whole ray. `distance_m = 0` gives exactly T = 1 and
/// L_in = 0 in every mode. Errors: a negative or NaN distance ([`AerialError::InvalidDistance`]),
/// a NaN height or cosine ([`AerialError::InvalidInput`]).
///
/// The sunlight is the solar irradiance of the atmosphere times the sun's transmittance to
/// the scattering point (the optical-depth table, sun raised to the geometric horizon when
/// below it) times the visible fraction of the sun disk (0 below the horizon); with
/// `sun_attenuation` off only the visible fraction. `Lut` mode gives no inscatter for a
/// sun lower than the tables cover (`max_sun_zenith_deg`), like [`Luts::sample`].
pub fn aerial_perspective(
    luts: &Luts,
    mode: AerialMode,
    height_m: f64,
    mu: f64,
    mu_s: f64,
    nu: f64,
    distance_m: f64,
) -> Result<AerialPerspective, AerialError> {
    if distance_m.is_nan() || distance_m < 0.0 {
        return Err(AerialError::InvalidDistance(distance_m));
    }
    for (name, value) in [("height_m", height_m), ("mu", mu), ("mu_s", mu_s), ("nu", nu)] {
        if value.is_nan() {
            return Err(AerialError::InvalidInput { name, value });
        }
    }
    let segment = Segment::new(&luts.atmosphere, height_m, mu, mu_s, nu, distance_m);
    if segment.length <= 0.0 {
        return Ok(AerialPerspective::NONE);
    }
    Ok(match mode {
        AerialMode::Paper => paper(luts, &segment),
        AerialMode::Exponential => exponential(luts, &segment, EXPONENTIAL_PIECES),
        AerialMode::Lut => lut(luts, &segment),
    })
}

/// Scene distances at or above this (m) are sky: the aerial-perspective passes keep their colour.
pub const SKY_DISTANCE: f32 = 1e30;

/// Pieces of the segment in [`AerialMode::Exponential`]: each has its own sunlight (see
/// `docs/AERIAL.md` for the study behind 4).
pub const EXPONENTIAL_PIECES: usize = 4;

/// A segment of a view ray, clamped and cut as documented on [`aerial_perspective`].
#[derive(Clone, Copy, Debug)]
struct Segment {
    /// Viewer's distance from the planet centre (m).
    r: f64,
    /// Viewer's height above the ground (m).
    height: f64,
    mu: f64,
    mu_s: f64,
    nu: f64,
    /// The distance asked for (m, may be +∞).
    requested: f64,
    /// Length of the segment after the cut (m).
    length: f64,
    /// Whether the ray ends on the ground.
    hits_ground: bool,
}

impl Segment {
    fn new(a: &Atmosphere, height_m: f64, mu: f64, mu_s: f64, nu: f64, distance_m: f64) -> Segment {
        let height = height_m.clamp(0.0, a.top_radius - a.bottom_radius);
        let r = (a.bottom_radius + height).min(a.top_radius);
        let mu = mu.clamp(-1.0, 1.0);
        let hits_ground = ray_hits_ground(r, mu, a.bottom_radius);
        let full_length =
            if hits_ground { distance_to_bottom(r, mu, a.bottom_radius) } else { distance_to_top(r, mu, a.top_radius) };
        Segment {
            r,
            height,
            mu,
            mu_s: mu_s.clamp(-1.0, 1.0),
            nu: nu.clamp(-1.0, 1.0),
            requested: distance_m,
            length: distance_m.min(full_length),
            hits_ground,
        }
    }
}

/// (1 − e^{−x})/x, 1 at x = 0, accurate for every x (including x < 0 and tiny |x|).
fn one_minus_exp_over(x: f64) -> f64 {
    if x == 0.0 { 1.0 } else { -(-x).exp_m1() / x }
}

/// Rayleigh and Mie phase functions at ν (sr⁻¹).
fn phases(a: &Atmosphere, nu: f64) -> (f64, f64) {
    (rayleigh_phase(nu), mie_phase(a.mie_phase, a.mie_g, nu))
}

/// Fraction of the sun disk above the geometric horizon at radius `r` (m) for a sun at zenith
/// cosine `mu_s`: the smoothstep over ±(bottom/r)·α_sun of the reference integrator
/// (`skylut_baker::reference::sun_visible_fraction`).
pub fn sun_visible_fraction(a: &Atmosphere, r: f64, mu_s: f64) -> f64 {
    let sin_h = (a.bottom_radius / r).min(1.0);
    let half_width = sin_h * a.sun_angular_radius;
    let t = ((mu_s - horizon_mu(r, a.bottom_radius) + half_width) / (2.0 * half_width)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Solar irradiance reaching a point at radius `r` (m) with the sun at zenith cosine `mu_s`
/// (W m⁻² nm⁻¹): the top-of-atmosphere irradiance times the sun's transmittance from the
/// optical-depth table (sun raised to the geometric horizon when below it) times
/// [`sun_visible_fraction`]; without `sun_attenuation`, only the fraction. 0 below the horizon.
pub fn sun_irradiance(luts: &Luts, r: f64, mu_s: f64) -> [f64; 3] {
    let a = &luts.atmosphere;
    let fraction = sun_visible_fraction(a, r, mu_s);
    if fraction <= 0.0 {
        return [0.0; 3];
    }
    let transmittance = if a.sun_attenuation {
        let mu = mu_s.max(horizon_mu(r, a.bottom_radius));
        luts.optical_depth_to_top(r, mu).map(|t| (-t).exp())
    } else {
        [1.0; 3]
    };
    std::array::from_fn(|c| a.solar_irradiance[c] * fraction * transmittance[c])
}

/// The seed paper's eq. 9 with the medium of the viewer's altitude.
fn paper(luts: &Luts, s: &Segment) -> AerialPerspective {
    let a = &luts.atmosphere;
    let extinction = a.extinction_at(s.height);
    let (rayleigh, mie) = (a.rayleigh_scattering_at(s.height), a.mie_scattering_at(s.height));
    let (p_r, p_m) = phases(a, s.nu);
    let sun = sun_irradiance(luts, s.r, s.mu_s);
    let mut out = AerialPerspective::NONE;
    for c in 0..3 {
        let x = extinction[c] * s.length;
        out.transmittance[c] = (-x).exp();
        // E_s·β(θ)·(1 − e^{−βS})/β, written S·(1 − e^{−x})/x: S at β = 0, 1/β as S → ∞.
        out.inscatter[c] = sun[c] * (rayleigh[c] * p_r + mie[c] * p_m) * s.length * one_minus_exp_over(x);
    }
    out
}

/// ∫₀^length ρ(h₀ + y·μ) dy (m): the column of `profile` along the flat-Earth line from altitude
/// `h0` (m) with slope μ. Exact for exponential profiles (the closed form, stable for μ → 0)
/// and tents (the piecewise-quadratic antiderivative); general layers use Simpson's rule
/// with 4 intervals in altitude.
fn flat_column(profile: &DensityProfile, h0: f64, mu: f64, length: f64) -> f64 {
    match *profile {
        DensityProfile::Exponential { scale_height } => {
            // H·ρ(h₀)·(1 − e^{−Lμ/H})/μ = L·ρ(h₀)·(1 − e^{−x})/x with x = Lμ/H, written from the
            // line's lower end, L·ρ(h_low)·(1 − e^{−|x|})/|x|: the same value, but for a
            // descending line the original form multiplied e^{−h₀/H} (0 once h₀/H > 745) by
            // (e^{|x|} − 1)/|x| (∞ once |x| > 709), 0·∞ = NaN (50 km up, 95° view zenith, a
            // 100 m scale height). The exponent is capped at MAX_COLUMN_EXPONENT so the column
            // stays finite where the flat-Earth altitude falls far below the ground (its
            // transmittance is 0 long before).
            let (h_low, x) = if mu >= 0.0 { (h0, length * mu / scale_height) } else { (h0 + length * mu, -length * mu / scale_height) };
            length * (-h_low / scale_height).min(MAX_COLUMN_EXPONENT).exp() * one_minus_exp_over(x)
        }
        DensityProfile::Tent { bottom, peak, top } => {
            let h1 = h0 + length * mu;
            if (h1 - h0).abs() < 1e-3 {
                // The midpoint rule is exact on a linear piece; over < 1 mm a kink costs nothing.
                length * profile.density(0.5 * (h0 + h1))
            } else {
                let antiderivative = |h: f64| {
                    if h <= bottom {
                        0.0
                    } else if h <= peak {
                        (h - bottom) * (h - bottom) / (2.0 * (peak - bottom))
                    } else if h <= top {
                        let u = h - peak;
                        0.5 * (peak - bottom) + u - u * u / (2.0 * (top - peak))
                    } else {
                        0.5 * (top - bottom)
                    }
                };
                length * (antiderivative(h1) - antiderivative(h0)) / (h1 - h0)
            }
        }
        DensityProfile::Layers { .. } => {
            let dh = length * mu;
            let f = |k: f64| profile.density(h0 + dh * k / 4.0);
            length * (f(0.0) + 4.0 * f(1.0) + 2.0 * f(2.0) + 4.0 * f(3.0) + f(4.0)) / 12.0
        }
    }
}

/// Largest exponent of e in [`flat_column`]'s density (e⁶⁰⁰ ≈ 4·10²⁶⁰: times any length and
/// coefficient it stays finite in f64).
const MAX_COLUMN_EXPONENT: f64 = 600.0;

/// Where, as a fraction of a piece, the attenuation-weighted middle of the piece lies when
/// its optical depth `x` grows linearly along it: the mean of y under e^{−x·y} on [0, 1],
/// 1/x − 1/(eˣ − 1) (½ for a thin piece, 1/x for a thick one).
fn attenuation_centroid(x: f64) -> f64 {
    if x < 1e-4 { 0.5 - x / 12.0 } else { 1.0 / x - 1.0 / x.exp_m1() }
}

/// Closed-form exponential atmosphere along the flat-Earth altitude, `pieces` pieces.
///
/// Split the segment at y_k = S·(k/K)² (short pieces near the viewer, where the attenuation
/// weights most). On piece k, with the sunlight E_k taken constant, the inscatter is
/// E_k·∫ β_s(θ) e^{−τ} dy; writing β_s(θ) = ω·β_e with ω the phase-weighted single-scattering
/// albedo and taking ω as its column average over the piece, ω̄ = ∫β_s(θ)dy / Δτ, gives
/// E_k·T_k·ω̄·(1 − e^{−Δτ}) = E_k·T_k·∫β_s(θ)dy·(1 − e^{−Δτ})/Δτ — exact when ω is constant
/// (one constituent, or a horizontal ray) and exact to first order in Δτ for a thin piece
/// whatever ω does. E_k is the sunlight at the piece's attenuation centroid (green channel),
/// from the optical-depth table along the exact (spherical) sun ray there.
fn exponential(luts: &Luts, s: &Segment, pieces: usize) -> AerialPerspective {
    let (transmittance, _, inscatter) = exponential_parts(luts, s, pieces);
    AerialPerspective { transmittance, inscatter }
}

/// [`exponential`]'s transmittance, optical depth and inscatter.
fn exponential_parts(luts: &Luts, s: &Segment, pieces: usize) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let a = &luts.atmosphere;
    let (p_r, p_m) = phases(a, s.nu);
    let mut tau = [0.0f64; 3];
    let mut transmittance = [1.0f64; 3];
    let mut inscatter = [0.0f64; 3];
    let mut y0 = 0.0;
    for k in 1..=pieces {
        let f = k as f64 / pieces as f64;
        let y1 = if k == pieces { s.length } else { s.length * f * f };
        let length = y1 - y0;
        let h0 = s.height + y0 * s.mu;
        let rayleigh = flat_column(&a.rayleigh_density, h0, s.mu, length);
        let mie = if a.mie_enabled { flat_column(&a.mie_density, h0, s.mu, length) } else { 0.0 };
        let ozone = if a.ozone_enabled { flat_column(&a.absorption_density, h0, s.mu, length) } else { 0.0 };
        let dtau: [f64; 3] = std::array::from_fn(|c| {
            a.rayleigh_scattering[c] * rayleigh + a.mie_extinction[c] * mie + a.absorption_extinction[c] * ozone
        });
        let y_sun = y0 + length * attenuation_centroid(dtau[1]);
        let r_sun = radius_along_ray(s.r, s.mu, y_sun);
        let sun = sun_irradiance(luts, r_sun, sun_mu_along_ray(s.r, s.mu_s, s.nu, y_sun, r_sun));
        for c in 0..3 {
            let scattering = a.rayleigh_scattering[c] * rayleigh * p_r + a.mie_scattering[c] * mie * p_m;
            inscatter[c] += transmittance[c] * sun[c] * scattering * one_minus_exp_over(dtau[c]);
            tau[c] += dtau[c];
            transmittance[c] = (-tau[c]).exp();
        }
        y0 = y1;
    }
    (transmittance, tau, inscatter)
}


/// Half-width, in view zenith cosine, of the band around the horizon where
/// [`AerialMode::Lut`] interpolates between a ground ray and a sky ray (0.004, ≈ 0.23°, the
/// value of Bruneton 2008's implementation); narrowed where the segment would reach the
/// ground inside it (see `docs/AERIAL.md`).
pub const HORIZON_BAND: f64 = 0.004;

/// Relative error of one inscatter lookup that the [`AerialMode::Lut`] blend assumes for a
/// well-conditioned difference (the tables' measured daytime RMS is 0.34 %, p99 1.3 %).
const LOOKUP_ERROR: f64 = 0.005;

/// Absolute error of a segment's optical depth from two optical-depth lookups that the blend
/// assumes. The table's rows are linear in ρ = √(r² − R²) (17.9 km apart by default) while τ is
/// nearly linear in the height h = ρ²/2R; linear interpolation over the rows was off by up to
/// Δρ²/(8R) = 6.3 m of height (2·10⁻³ at 85° near the ground), the quadratic one of
/// `Luts::optical_depth_texels` by ~10⁻⁴. The value is kept from the linear tables (retuning
/// the blend is a separate change).
const OPTICAL_DEPTH_ERROR: f64 = 1e-3;

/// Error floor the blend assumes for [`AerialMode::Exponential`]'s inscatter: its sunlight
/// comes from the optical-depth table (off by up to 2·10⁻³ for a low sun seen from near the
/// ground with the former linear interpolation over r, ~10⁻⁴ with the quadratic one; the value
/// is kept from the former).
const EXPONENTIAL_FLOOR: f64 = 5e-4;

/// Coefficient of the slant term of the Exponential mode's inscatter error model
/// (see [`blend_weights`]).
const EXPONENTIAL_SLANT: f64 = 0.004;

/// One evaluation of Bruneton 2017's two-lookup difference for a segment.
#[derive(Clone, Copy, Debug)]
struct Difference {
    /// τ(x) − τ(p) per channel (dimensionless).
    optical_depth: [f64; 3],
    /// S(x) − T·S(p), phase applied (W m⁻² sr⁻¹ nm⁻¹).
    inscatter: [f64; 3],
    /// S(x) + T·S(p), phase applied: with `inscatter`, the conditioning of the difference.
    magnitude: [f64; 3],
    /// The multiple-scattering table's ratios at x and p and the optical depth of the whole ray
    /// from p (zeros without a table; ratio_p and τ_p zero for a segment that is the whole
    /// ray): the segment's multiple scattering is `multiple::multiple_segment` of them with
    /// the segment's final (blended) transmittance, added after the blend with the closed
    /// form, which has single scattering only.
    multiple: [[f64; 3]; 3],
}

impl Difference {
    fn lerp(a: &Difference, b: &Difference, t: f64) -> Difference {
        let mix = |x: [f64; 3], y: [f64; 3]| std::array::from_fn(|c| x[c] + (y[c] - x[c]) * t);
        Difference {
            optical_depth: mix(a.optical_depth, b.optical_depth),
            inscatter: mix(a.inscatter, b.inscatter),
            magnitude: mix(a.magnitude, b.magnitude),
            multiple: [mix(a.multiple[0], b.multiple[0]), mix(a.multiple[1], b.multiple[1]), mix(a.multiple[2], b.multiple[2])],
        }
    }
}

/// The difference of two lookups for the first `distance` m of the ray (r, μ), both lookups
/// in the half of the table `hits_ground` names (what [`Luts::sample`] does with a distance).
fn lut_difference(luts: &Luts, r: f64, mu: f64, mu_s: f64, nu: f64, distance: f64, hits_ground: bool) -> Difference {
    let a = &luts.atmosphere;
    let full = if hits_ground { distance_to_bottom(r, mu, a.bottom_radius) } else { distance_to_top(r, mu, a.top_radius) };
    let d = distance.min(full);
    let optical_depth = luts.optical_depth_segment(r, mu, d, hits_ground);
    let (p_r, p_m) = phases(a, nu);
    let (rayleigh, mie) = luts.inscatter(r, mu, mu_s, nu, hits_ground);
    let ratio_x = luts.multiple_ratio(r, mu, mu_s, nu, hits_ground);
    if d >= full {
        let l = std::array::from_fn(|c| rayleigh[c] * p_r + mie[c] * p_m);
        return Difference { optical_depth, inscatter: l, magnitude: l, multiple: [ratio_x, [0.0; 3], [0.0; 3]] };
    }
    let transmittance = optical_depth.map(|t| (-t).exp());
    let r_p = radius_along_ray(r, mu, d);
    let mu_p = ((r * mu + d) / r_p).clamp(-1.0, 1.0);
    let mu_s_p = sun_mu_along_ray(r, mu_s, nu, d, r_p);
    let (rayleigh_p, mie_p) = luts.inscatter(r_p, mu_p, mu_s_p, nu, hits_ground);
    Difference {
        multiple: [
            ratio_x,
            luts.multiple_ratio(r_p, mu_p, mu_s_p, nu, hits_ground),
            luts.whole_ray_optical_depth(r_p.clamp(a.bottom_radius, a.top_radius), mu_p, hits_ground),
        ],
        optical_depth,
        inscatter: std::array::from_fn(|c| {
            (rayleigh[c] - transmittance[c] * rayleigh_p[c]).max(0.0) * p_r + (mie[c] - transmittance[c] * mie_p[c]).max(0.0) * p_m
        }),
        magnitude: std::array::from_fn(|c| {
            (rayleigh[c] + transmittance[c] * rayleigh_p[c]) * p_r + (mie[c] + transmittance[c] * mie_p[c]) * p_m
        }),
    }
}

/// The two-lookup difference with the horizon handled explicitly (Bruneton 2008's scheme,
/// made safe for segments that reach the ground).
///
/// A segment shorter than ρ = √(r² − R²), the distance to the horizon's tangent point, ends in
/// the air for every ray above μ_cut = −(ρ² + S²)/(2rS), i.e. down to
/// ε_cut = μ_h − μ_cut = (ρ − S)²/(2rS) below the horizon cosine μ_h: across the horizon its
/// inscatter and transmittance are smooth, but the two halves of the table (ground rays,
/// sky rays) disagree there — near the horizon the full rays behind both lookups are long and
/// their difference is ill-conditioned, and the two halves have different errors, which
/// makes a step at the horizon. For |μ − μ_h| < ε = min([`HORIZON_BAND`], ε_cut) the result
/// is the linear interpolation in μ between the difference for the ground ray μ_h − ε and
/// the one for the sky ray μ_h + ε (same S, each with its own half for both of its lookups),
/// so it is continuous across the horizon. Segments of S ≥ ρ really do change at the horizon
/// (below it they stop at the ground) and keep the plain difference.
fn lut_segment(luts: &Luts, s: &Segment) -> Difference {
    let a = &luts.atmosphere;
    let rho = ((s.r - a.bottom_radius) * (s.r + a.bottom_radius)).max(0.0).sqrt();
    if s.requested < rho {
        let mu_h = horizon_mu(s.r, a.bottom_radius);
        let d = s.requested;
        let epsilon = HORIZON_BAND.min((rho - d) * (rho - d) / (2.0 * s.r * d));
        if epsilon > 0.0 && (s.mu - mu_h).abs() < epsilon {
            let below = lut_difference(luts, s.r, mu_h - epsilon, s.mu_s, s.nu, d, true);
            let above = lut_difference(luts, s.r, mu_h + epsilon, s.mu_s, s.nu, d, false);
            let mut blended = Difference::lerp(&below, &above, (s.mu - (mu_h - epsilon)) / (2.0 * epsilon));
            // The multiple scattering has no step at the horizon to hide, and its segment form is
            // not linear in the ground ray's and the sky ray's parts: the query ray's own.
            if luts.multiple.is_some() {
                blended.multiple = lut_difference(luts, s.r, s.mu, s.mu_s, s.nu, s.length, s.hits_ground).multiple;
            }
            return blended;
        }
    }
    lut_difference(luts, s.r, s.mu, s.mu_s, s.nu, s.length, s.hits_ground)
}

/// The smallest scale height (m) of the atmosphere's exponential constituents (Rayleigh and,
/// when enabled, Mie); the vertical Rayleigh column c₀ when none is exponential.
pub(crate) fn smallest_scale_height(luts: &Luts) -> f64 {
    let a = &luts.atmosphere;
    let of = |p: &DensityProfile| match *p {
        DensityProfile::Exponential { scale_height } => Some(scale_height),
        DensityProfile::Layers { .. } => {
            let layer = p.layers()[1];
            (layer.exp_term > 0.0 && layer.exp_scale < 0.0).then(|| -1.0 / layer.exp_scale)
        }
        DensityProfile::Tent { .. } => None,
    };
    let mie = if a.mie_enabled { of(&a.mie_density) } else { None };
    [of(&a.rayleigh_density), mie].into_iter().flatten().fold(None, |m: Option<f64>, h| Some(m.map_or(h, |m| m.min(h)))).unwrap_or_else(|| vertical_column(luts))
}

/// The vertical Rayleigh column from the ground c₀ (m; its scale height for an exponential
/// profile), or the atmosphere's thickness where the tables hold none.
pub(crate) fn vertical_column(luts: &Luts) -> f64 {
    let c0 = luts.reference_column();
    if c0.is_finite() && c0 > 0.0 { c0 } else { luts.atmosphere.top_radius - luts.atmosphere.bottom_radius }
}

/// Weights of the two-lookup difference against the Exponential mode's closed form, per
/// channel, for the inscatter and for the optical depth, from a model of each one's error
/// (inverse-variance weighting: w = e_exp² / (e_exp² + e_lut²)).
///
/// With δ = S²(1 − μ²)/(2r) how far the flat-Earth altitude h + y·μ falls below the true one
/// at the segment's end (m), c₀ the vertical Rayleigh column (m) and H the smallest scale
/// height:
/// - inscatter: e_lut = 0.5 %·√κ with κ = (S(x) + T·S(p)) / (S(x) − T·S(p)) the conditioning
///   of the difference (κ = 1 for a segment that is the whole ray; the √κ growth is fitted to
///   the measured error of the plain difference over the grid of `tests/tests/aerial.rs`);
///   e_exp = 5·10⁻⁴ + δ/(2c₀) + 0.004·(S·|μ|/c₀)²: its floor (the sunlight's table), the
///   altitude error against the air's scale height, and the pieces' error over a long climb
///   or descent. It overestimates the measured error for long segments (where the difference
///   is well-conditioned anyway) and does not underestimate it for short ones.
/// - optical depth (absolute): e_lut = 10⁻³ ([`OPTICAL_DEPTH_ERROR`]); e_exp = τ·δ/(3H), the
///   relative density error at the mean squared distance S²/3 of the segment (the closed-form
///   columns are exact in flat geometry, so the curvature is its only error).
fn blend_weights(luts: &Luts, s: &Segment, difference: &Difference, tau_closed: Option<[f64; 3]>) -> ([f64; 3], [f64; 3]) {
    let c0 = vertical_column(luts);
    let d = s.length;
    let drop = d * d * (1.0 - s.mu * s.mu) / (2.0 * s.r);
    let climb = d * s.mu.abs() / c0;
    let e_exp = EXPONENTIAL_FLOOR + drop / (2.0 * c0) + EXPONENTIAL_SLANT * climb * climb;
    let inscatter = std::array::from_fn(|c| {
        let (l, m) = (difference.inscatter[c], difference.magnitude[c]);
        if !(l > 0.0 && m.is_finite()) {
            return 0.0;
        }
        let e_lut = LOOKUP_ERROR * (m / l).max(1.0).sqrt();
        inverse_variance_weight(e_exp, e_lut)
    });
    // Before the closed form is evaluated, bound its optical depth by the tables' (the two
    // agree to a few per cent wherever the weight is not already 1).
    let tau = tau_closed.unwrap_or(difference.optical_depth);
    let relative = drop / (3.0 * smallest_scale_height(luts));
    let optical_depth = std::array::from_fn(|c| {
        inverse_variance_weight(tau[c] * relative, OPTICAL_DEPTH_ERROR)
    });
    (inscatter, optical_depth)
}

/// Weight e_exp²/(e_exp² + e_lut²) of the estimate with error `e_lut` against the one with
/// error `e_exp` (`e_lut` > 0), written 1/(1 + (e_lut/e_exp)²) so that a huge e_exp (the
/// closed form's optical depth through a flat-Earth line far below the ground) gives 1, not
/// ∞/∞ = NaN, and e_exp = 0 gives 0.
fn inverse_variance_weight(e_exp: f64, e_lut: f64) -> f64 {
    if e_exp <= 0.0 {
        return 0.0;
    }
    let ratio = e_lut / e_exp;
    1.0 / (1.0 + ratio * ratio)
}

/// [`AerialMode::Lut`]: the horizon-safe two-lookup difference for the inscatter and the
/// optical depth, blended with the Exponential closed form where the tables are the less
/// accurate of the two (short segments: an ill-conditioned inscatter difference, and the
/// optical-depth table's interpolation error near the ground).
fn lut(luts: &Luts, s: &Segment) -> AerialPerspective {
    let difference = lut_segment(luts, s);
    let (w_l, w_t) = blend_weights(luts, s, &difference, None);
    let pure = |w: &[f64; 3]| w.iter().all(|&w| w >= 1.0 - 1e-6);
    if pure(&w_l) && pure(&w_t) {
        let transmittance = difference.optical_depth.map(|t| (-t).exp());
        let [ratio_x, ratio_p, tau_p] = difference.multiple;
        let multiple = crate::multiple::multiple_segment(ratio_x, ratio_p, transmittance, tau_p);
        return AerialPerspective { transmittance, inscatter: std::array::from_fn(|c| difference.inscatter[c] + multiple[c]) };
    }
    let (_, tau_closed, inscatter_closed) = exponential_parts(luts, s, EXPONENTIAL_PIECES);
    let (w_l, w_t) = blend_weights(luts, s, &difference, Some(tau_closed));
    let transmittance = std::array::from_fn(|c| (-(w_t[c] * difference.optical_depth[c] + (1.0 - w_t[c]) * tau_closed[c])).exp());
    let [ratio_x, ratio_p, tau_p] = difference.multiple;
    let multiple = crate::multiple::multiple_segment(ratio_x, ratio_p, transmittance, tau_p);
    AerialPerspective {
        transmittance,
        inscatter: std::array::from_fn(|c| w_l[c] * difference.inscatter[c] + (1.0 - w_l[c]) * inscatter_closed[c] + multiple[c]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_minus_exp_over_x_is_stable() {
        assert_eq!(one_minus_exp_over(0.0), 1.0);
        assert_eq!(one_minus_exp_over(1e-300), 1.0);
        for x in [1e-12f64, 1e-8, 1e-4, 0.5, 1.0, 30.0, -1e-8, -1.0, -30.0] {
            // Reference: the series for small |x|, the direct form otherwise (well-conditioned there).
            let want = if x.abs() < 1e-3 { 1.0 - x / 2.0 + x * x / 6.0 - x * x * x / 24.0 + x * x * x * x / 120.0 } else { (1.0 - (-x).exp()) / x };
            assert!((one_minus_exp_over(x) / want - 1.0).abs() < 1e-14, "x {x}");
        }
        assert!((one_minus_exp_over(1e9) * 1e9 - 1.0).abs() < 1e-15);
    }

    /// A descending line through an atmosphere of 10 m scale height from 50 km up: the closed
    /// form once gave 0·∞ = NaN (e^{−5000} times (e^{8700} − 1)/8700). Now finite, and equal to
    /// the same column written from the lower end; an ascending line is unchanged.
    #[test]
    fn flat_columns_are_finite_for_steep_profiles() {
        let steep = DensityProfile::Exponential { scale_height: 10.0 };
        let column = flat_column(&steep, 50_000.0, -0.087, 1e6);
        assert!(column.is_finite() && column > 0.0, "{column}");
        // Where nothing under- or overflows both forms agree: L·ρ(h₁)·(1 − e^{−|x|})/|x|.
        let moderate = DensityProfile::Exponential { scale_height: 1000.0 };
        let (h0, mu, l) = (5000.0, -0.1, 20_000.0);
        let direct = l * (-h0 / 1000.0f64).exp() * one_minus_exp_over(l * mu / 1000.0);
        assert!((flat_column(&moderate, h0, mu, l) / direct - 1.0).abs() < 1e-13);
        assert_eq!(flat_column(&moderate, h0, 0.1, l), l * (-h0 / 1000.0f64).exp() * one_minus_exp_over(l * 0.1 / 1000.0));
        assert_eq!(inverse_variance_weight(f64::INFINITY, 1e-3), 1.0);
        assert_eq!(inverse_variance_weight(0.0, 1e-3), 0.0);
    }

    #[test]
    fn attenuation_centroid_is_continuous_and_has_its_limits() {
        // The two branches meet at x = 1e-4: the series' next term is x²/720 ≈ 1.4·10⁻¹¹.
        let x: f64 = 1e-4;
        assert!((0.5 - x / 12.0 - (1.0 / x - 1.0 / x.exp_m1())).abs() < 1e-11);
        assert_eq!(attenuation_centroid(0.0), 0.5);
        assert!((attenuation_centroid(1000.0) - 1e-3).abs() < 1e-15);
        let mut previous = 0.5;
        for k in 1..200 {
            let c = attenuation_centroid(k as f64 * 0.1);
            assert!(c < previous && c > 0.0);
            previous = c;
        }
    }

    #[test]
    fn flat_columns_integrate_the_profiles() {
        let simpson = |p: &DensityProfile, h0: f64, mu: f64, length: f64| {
            let n = 20_000;
            let step = length / n as f64;
            (0..=n)
                .map(|i| {
                    let w = if i == 0 || i == n { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 };
                    w * step / 3.0 * p.density(h0 + i as f64 * step * mu)
                })
                .sum::<f64>()
        };
        let tent = DensityProfile::Tent { bottom: 10_000.0, peak: 25_000.0, top: 40_000.0 };
        let exponential = DensityProfile::Exponential { scale_height: 1200.0 };
        let layers = DensityProfile::Layers { layers: vec![DensityLayer { width: 0.0, exp_term: 1.0, exp_scale: -1.0 / 8000.0, linear_term: 0.0, constant_term: 0.0 }] };
        for (h0, mu, length) in [(5_000.0, 0.5, 30_000.0), (38_000.0, -0.3, 50_000.0), (24_999.0, 1e-7, 1e4), (12_000.0, 0.0, 1e5)] {
            let got = flat_column(&tent, h0, mu, length);
            let want = simpson(&tent, h0, mu, length);
            assert!((got - want).abs() <= 1e-7 * want.max(1.0), "tent {h0} {mu}: {got} vs {want}");
        }
        for (h0, mu, length) in [(10.0, 0.5, 10_000.0), (2000.0, -0.1, 15_000.0), (10.0, 0.0, 1e5)] {
            let got = flat_column(&exponential, h0, mu, length);
            let want = simpson(&exponential, h0, mu, length);
            assert!((got / want - 1.0).abs() < 1e-9, "exponential {h0} {mu}: {got} vs {want}");
            // Simpson's rule with 4 intervals on an exponential over 0.6 scale heights: < 1e-5.
            let got = flat_column(&layers, h0, mu, length);
            let want = simpson(&layers, h0, mu, length);
            assert!((got / want - 1.0).abs() < 1e-5, "layers {h0} {mu}: {got} vs {want}");
        }
    }

    #[test]
    fn the_sun_disk_sets_smoothly_at_the_horizon() {
        let a = Atmosphere::earth();
        let r = a.bottom_radius + 1000.0;
        let mu_h = horizon_mu(r, a.bottom_radius);
        assert_eq!(sun_visible_fraction(&a, r, mu_h + 0.01), 1.0);
        assert_eq!(sun_visible_fraction(&a, r, mu_h - 0.01), 0.0);
        assert!((sun_visible_fraction(&a, r, mu_h) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn segments_are_clamped_and_cut() {
        let a = Atmosphere::earth();
        let top = a.top_radius - a.bottom_radius;
        let s = Segment::new(&a, -3.0, 1.5, 2.0, -2.0, f64::INFINITY);
        assert_eq!((s.height, s.mu, s.mu_s, s.nu), (0.0, 1.0, 1.0, -1.0));
        assert!((s.length - top).abs() < 1e-6, "straight up from the ground: {}", s.length);
        let s = Segment::new(&a, 1000.0, -1.0, 0.5, 0.0, 5000.0);
        assert!(s.hits_ground && (s.length - 1000.0).abs() < 1e-9);
        let s = Segment::new(&a, f64::INFINITY, 1.0, 0.5, 0.0, 10.0);
        assert_eq!((s.height, s.length), (top, 0.0));
    }
}
