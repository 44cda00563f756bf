//! What the inscatter table stores: the phase-free single scattering S of a ray divided by a
//! cheap model N of it that the runtime evaluates exactly at the query, so that the stored
//! ratio S/N is smooth enough to interpolate linearly (one encode, [`encode_inscatter`], used by
//! every bake; one decode, [`decode_inscatter`], used by every lookup). The WGSL twin is
//! `runtime/shaders/normalization.wgsl`, tested against this file.
//!
//! ## The model N (per channel, W m⁻² nm⁻¹ per unit of stored value)
//!
//! N = Σ over the sunlit pieces [a, b] of the ray of w·(e^{−k·m(a)} − e^{−k·m(b)})/k, times the
//! sunlight transmittance at the viewer for rays that end on the ground, where
//! - m(t) is the Rayleigh column from the viewer to distance t of a model atmosphere (exponential,
//!   scale height H = the vertical Rayleigh column c₀, floored by
//!   [`crate::mapping::model_scale_height`]), in units of c₀;
//! - k = β_R·c₀ is the vertical Rayleigh optical depth of the channel: the closed form is the
//!   integral of e^{−k·m} dm, the shape of the seed paper's eq. 9 (S ∝ 1 − e^{−τ});
//! - the pieces are cut where the ray crosses the planet's **umbra** (no part of the sun disk
//!   visible, weight 0) and **penumbra** (part of it, weighted by the mean visible fraction of
//!   the disk over the piece) — both cones along the sun direction, solved in closed form by
//!   [`shadow_cone_interval`]; N is kept at least [`MIN_SHADOW_FRACTION`] of the uncut model,
//!   so a ray the model calls dark but that catches light at a penumbra's edge cannot store
//!   an outlier that would take the half-float storage scale with it. By day no piece is cut and N
//!   is the model of earlier versions; at sunset and in twilight N follows the Earth's shadow
//!   as it sweeps over the ray, which is what made S vary by orders of magnitude within one
//!   texel of the sun axis;
//! - ground rays also carry the sunlight transmittance to the viewer (from the optical-depth
//!   table), which varies exponentially with the sun zenith near sunset;
//! - with [`InscatterEncoding::sun_model`] (the default since format version 4) the sunlight
//!   along the ray is attenuated too and the Mie table gets a model of its own: each piece
//!   integrates f(t)·e^{−τ(t)} dm over 9 nodes on each side of its lowest point
//!   ([`model_sunlit_piece`]), with m the view ray's Rayleigh column (the Mie table: its Mie
//!   column, scale height c_M), τ the model's Rayleigh + Mie extinction along the view ray plus
//!   the sunlight's optical depth to the node read from the set's own optical-depth table
//!   ([`model_sun_optical_depth`]: Rayleigh, Mie and ozone, along the grazing ray when the sun
//!   is below the node's horizon; format version 5, where version 4 used a Chapman-function
//!   column of the Rayleigh and Mie model) and f the sun disk's visible fraction at the node;
//!   so N follows the grazing sunlight that makes S vary by orders of magnitude within one
//!   sun-zenith texel at sunset and in twilight, the ozone layer's green and red absorption
//!   of that light, and the Mie table's 1.2 km scale height near the limb. Ground rays need no
//!   factor of their own (the model's sunlight at the viewer is the table's). Used where the
//!   atmosphere's vertical optical depth is ≤ 1 ([`sun_model_suits`]). It costs the lookup 18
//!   optical-depth lookups on top of the plain model's work; `docs/ACCURACY.md` has what it
//!   buys at each sun zenith.
//!
//! Sets baked without the shadow model ([`InscatterEncoding::shadow_model`] = false) treat the
//! whole ray as sunlit (the model of format version 1, for the accuracy study).

use crate::geometry::{altitude_along_ray, radius_along_ray, sun_mu_along_ray};
use crate::mapping::{model_scale_height, Parameterization, Planet};
use serde::{Deserialize, Serialize};

/// How the stored inscatter values are encoded and interpolated along the sun axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InscatterEncoding {
    /// Cut the normalization model at the planet's umbra and penumbra (default true).
    pub shadow_model: bool,
    /// Interpolate between the two nearest sun-zenith texels geometrically, a^{1−f}·b^f,
    /// instead of linearly (default true): the stored ratio still varies close to
    /// exponentially with the sun zenith in twilight (sunlight grazing the ground).
    pub geometric_sun: bool,
    /// Attenuate the model's sunlight along the ray by the sun optical depth at each of its
    /// nodes ([`model_sun_optical_depth`], read from the set's optical-depth table since format
    /// version 5; default true since format version 4): at
    /// sunset and in twilight the light a ray scatters comes through long grazing sun paths
    /// whose transmittance varies by orders of magnitude within one sun-zenith texel.
    /// Sets of format versions 2 and 3 were baked without it.
    pub sun_model: bool,
}

impl Default for InscatterEncoding {
    fn default() -> Self {
        InscatterEncoding { shadow_model: true, geometric_sun: true, sun_model: true }
    }
}

/// Name of the WGSL pipeline-overridable constant for [`InscatterEncoding::shadow_model`]
/// (`runtime/shaders/normalization.wgsl`).
pub const WGSL_SHADOW_MODEL: &str = "SKYLUT_SHADOW_MODEL";
/// Name of the WGSL constant for [`InscatterEncoding::geometric_sun`].
pub const WGSL_GEOMETRIC_SUN: &str = "SKYLUT_GEOMETRIC_SUN";
/// Name of the WGSL constant for [`InscatterEncoding::sun_model`].
pub const WGSL_SUN_MODEL: &str = "SKYLUT_SUN_MODEL";

/// What [`inscatter_normalization`] needs besides the ray: the set's constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalizationModel {
    /// The inscatter table's planet (its parameterization: linear tables store S itself).
    pub planet: Planet,
    /// Vertical Rayleigh column from the ground c₀ (m); 0 = no Rayleigh (N = 1 for sky rays).
    pub reference_column: f64,
    /// Rayleigh scattering at the ground β_R (m⁻¹).
    pub rayleigh_scattering: [f64; 3],
    /// Angular radius of the sun (rad): the umbra and penumbra cones open by it.
    pub sun_angular_radius: f64,
    /// Vertical Mie column from the ground c_M (m; [`mie_vertical_column`]); 0 = no Mie. The
    /// sun-attenuated model's Mie density has this scale height (floored by
    /// [`model_mie_scale_height`]).
    pub mie_column: f64,
    /// Mie extinction at density 1 (m⁻¹; 0 without Mie): the sun-attenuated model attenuates
    /// the view ray and the sunlight by it too.
    pub mie_extinction: [f64; 3],
    /// Whether the atmosphere attenuates sunlight before it scatters
    /// ([`crate::Atmosphere::sun_attenuation`]); without it the model's sunlight is not
    /// attenuated either.
    pub sun_attenuation: bool,
    pub encoding: InscatterEncoding,
}

/// The normalization model's value for one ray: one per inscatter table (W m⁻² nm⁻¹ per unit
/// of stored value, per channel). Without the sun-attenuated model both are the same.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InscatterNorm {
    pub rayleigh: [f64; 3],
    pub mie: [f64; 3],
}

/// The vertical column ∫ ρ_M dh (m) of the Mie density profile from the ground to the top
/// (Simpson, 512 intervals): the scale height of an exponential profile (1200 m for Earth)
/// up to the top's cut-off.
pub fn mie_vertical_column(atmosphere: &crate::Atmosphere) -> f64 {
    if !atmosphere.mie_enabled {
        return 0.0;
    }
    vertical_column(&atmosphere.mie_density, atmosphere.top_radius - atmosphere.bottom_radius)
}

/// ∫₀^top ρ(h) dh (m) of a density profile, by Simpson over 512 intervals.
fn vertical_column(profile: &crate::atmosphere::DensityProfile, top: f64) -> f64 {
    let n = 512;
    let step = top / n as f64;
    (0..=n)
        .map(|i| {
            let w = if i == 0 || i == n { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 };
            w * profile.density(i as f64 * step)
        })
        .sum::<f64>()
        * step
        / 3.0
}

/// Most scale heights the model's Mie density spans from the ground to the top (85: e^{−85} ≈
/// 10⁻³⁷ stays a normal f32). Earth's 1200 m (83 scale heights under a 100 km top) is
/// unaffected.
pub const MODEL_MAX_MIE_SCALE_HEIGHTS: f64 = 85.0;

/// The scale height (m) the sun-attenuated model uses for the Mie density of vertical column
/// `mie_column`: at least (top − bottom)/[`MODEL_MAX_MIE_SCALE_HEIGHTS`].
pub fn model_mie_scale_height(planet: &Planet, mie_column: f64) -> f64 {
    mie_column.max((planet.top_radius - planet.bottom_radius) / MODEL_MAX_MIE_SCALE_HEIGHTS)
}

/// The shadow-aware model N is kept at least this share of the model without the shadow
/// (the same ray wholly sunlit): the stored ratio S/N then stays below ~10⁶ of its daytime
/// size, inside half floats' 2³⁰ with room, where an unbounded one (measured 3·10⁹ on a ground
/// ray in the Earth's shadow at 64 sun zeniths) flushed the rest of the table to zero.
pub const MIN_SHADOW_FRACTION: f64 = 1e-6;

/// Below this |1 − (1 + α²)ν²| the cone intersection is solved as linear in t: the quadratic
/// term is then negligible along an atmosphere-sized ray, and in f32 (the WGSL twin) 1 − ν²
/// itself has no significant digit left (ν carries ~6·10⁻⁸), so both languages take the same
/// branch.
pub const NEAR_AXIS: f64 = 1e-5;

/// Shortest ray length (m) the encoding evaluates: texels whose ray has length 0 (the ground
/// row looking straight down, the top row looking up) store the ratio S/N of a 1 m ray, its
/// d → 0 limit to ~10⁻⁴ relative (both S and N are linear in d there).
pub const MIN_RAY_LENGTH: f64 = 1.0;

/// The interval of distances t ∈ [0, d] along the ray (r, μ) (viewer at radius r, view–sun
/// cosine ν, sun zenith cosine μs) inside the cone behind the planet (radius `bottom`) whose
/// radius shrinks by `alpha` per metre behind it: the umbra for `alpha` = the sun's angular
/// radius, the outer edge of the penumbra for `alpha` = −(angular radius). A point p is inside
/// when p·s < 0 and |p − (p·s)s| < R + α·(p·s) (to first order in α this is where Bruneton's
/// visible-fraction smoothstep is 0, resp. below 1), a quadratic in t solved in closed form.
pub fn shadow_cone_interval(r: f64, mu: f64, mu_s: f64, nu: f64, bottom: f64, d: f64, alpha: f64) -> Option<(f64, f64)> {
    // The valid range: behind the planet (p·s = r μs + t ν < 0) and, for the umbra, before the
    // cone's tip (R + α p·s > 0).
    let (mut lo, mut hi) = (0.0f64, d);
    let mut bound = |q0: f64| {
        // r μs + t ν < q0
        if nu > 0.0 {
            hi = hi.min((q0 - r * mu_s) / nu);
        } else if nu < 0.0 {
            lo = lo.max((q0 - r * mu_s) / nu);
        } else if r * mu_s >= q0 {
            hi = f64::NEG_INFINITY;
        }
    };
    bound(0.0);
    if alpha > 0.0 {
        // R + α q > 0  ⇔  −q < R/α  ⇔  q > −R/α: the same with the sign of ν flipped.
        let q_tip = -bottom / alpha;
        if nu > 0.0 {
            lo = lo.max((q_tip - r * mu_s) / nu);
        } else if nu < 0.0 {
            hi = hi.min((q_tip - r * mu_s) / nu);
        } else if r * mu_s <= q_tip {
            hi = f64::NEG_INFINITY;
        }
    }
    if hi <= lo {
        return None;
    }
    // Inside the (double) cone: |p|² − (p·s)² − (R + α p·s)² = A t² + 2B t + C < 0.
    let k = 1.0 + alpha * alpha;
    let a = 1.0 - k * nu * nu;
    let b = r * mu - k * r * mu_s * nu - alpha * bottom * nu;
    let c = (r - bottom) * (r + bottom) - k * (r * mu_s) * (r * mu_s) - 2.0 * alpha * bottom * r * mu_s;
    let clip = |a0: f64, b0: f64| {
        let (x, y) = (a0.max(lo), b0.min(hi));
        (y > x).then_some((x, y))
    };
    if a.abs() < NEAR_AXIS {
        // The view within ~0.3° of the shadow axis (or along the cone's side): linear in t.
        return if b.abs() < 1e-30 {
            if c < 0.0 { clip(lo, hi) } else { None }
        } else if b > 0.0 {
            clip(f64::NEG_INFINITY, -c / (2.0 * b))
        } else {
            clip(-c / (2.0 * b), f64::INFINITY)
        };
    }
    let discriminant = b * b - a * c;
    if discriminant <= 0.0 {
        // No real root: inside everywhere (A < 0) or nowhere (A > 0).
        return if a < 0.0 { clip(lo, hi) } else { None };
    }
    let root = discriminant.sqrt();
    // The conjugate form of one root keeps it accurate when b·b ≫ a·c.
    let q = -(b + b.signum() * root);
    let (t1, t2) = if q != 0.0 { (q / a, c / q) } else { (-root / a, root / a) };
    let (t1, t2) = (t1.min(t2), t1.max(t2));
    if a > 0.0 {
        clip(t1, t2)
    } else {
        // A < 0 (the view within α of the axis): inside outside the roots; the valid range
        // holds one of the two sides.
        clip(f64::NEG_INFINITY, t1).or_else(|| clip(t2, f64::INFINITY))
    }
}

/// The distances 0, d and the umbra's and penumbra's ends on the ray [0, d], sorted and without
/// repeats, with the two cone intervals ([`shadow_cone_interval`]): the pieces' ends of
/// [`model_pieces`] and of the sun-attenuated model (which takes the visible fraction per node
/// and needs no piece weights).
fn model_cuts(r: f64, mu: f64, mu_s: f64, nu: f64, d: f64, bottom: f64, sun_angular_radius: f64) -> (Vec<f64>, Option<(f64, f64)>, Option<(f64, f64)>) {
    let umbra = shadow_cone_interval(r, mu, mu_s, nu, bottom, d, sun_angular_radius);
    let penumbra = shadow_cone_interval(r, mu, mu_s, nu, bottom, d, -sun_angular_radius);
    let mut cuts = vec![0.0, d];
    for (a, b) in [umbra, penumbra].into_iter().flatten() {
        cuts.extend([a, b]);
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    (cuts, umbra, penumbra)
}

/// The ray [0, d] cut at the umbra's and the penumbra's ends into consecutive pieces [a, b]
/// with their model weight: 1 in full sun, the sun disk's visible fraction at the piece's
/// piece in the penumbra (Simpson's mean of its ends and middle), 0 in the umbra. At most 5
/// pieces.
pub fn model_pieces(r: f64, mu: f64, mu_s: f64, nu: f64, d: f64, bottom: f64, sun_angular_radius: f64) -> Vec<(f64, f64, f64)> {
    let (cuts, umbra, penumbra) = model_cuts(r, mu, mu_s, nu, d, bottom, sun_angular_radius);
    let inside = |interval: Option<(f64, f64)>, t: f64| interval.is_some_and(|(a, b)| t > a && t < b);
    cuts.windows(2)
        .filter(|p| p[1] > p[0])
        .filter_map(|p| {
            let middle = 0.5 * (p[0] + p[1]);
            let weight = if inside(umbra, middle) {
                0.0
            } else if inside(penumbra, middle) {
                // Simpson's mean of the visible fraction over the piece (ends and middle): a
                // long grazing piece can be dark in the middle and lit at one end.
                let fraction = |t: f64| {
                    let r_t = crate::geometry::radius_along_ray(r, mu, t);
                    crate::geometry::sun_visible_fraction(r_t, crate::geometry::sun_mu_along_ray(r, mu_s, nu, t, r_t), bottom, sun_angular_radius)
                };
                (fraction(p[0]) + 4.0 * fraction(middle) + fraction(p[1])) / 6.0
            } else {
                1.0
            };
            Some((p[0], p[1], weight))
        })
        .collect()
}

/// Simpson intervals per piece of [`model_column`].
pub const MODEL_COLUMN_INTERVALS: u32 = 8;

/// Column ∫ e^{−h/H} dt (m) of the exponential model atmosphere of scale height H (m) over the
/// segment [t0, t1] of the ray (r, μ): split at the segment's lowest point, each piece by
/// 8-interval Simpson in x with t = t* ± L·x² (nodes crowd where the air is densest). Only a
/// normalization: smooth in its arguments, not a converged value.
pub fn model_column(planet: &Planet, r: f64, mu: f64, t0: f64, t1: f64, scale_height: f64) -> f64 {
    if t1 <= t0 {
        return 0.0;
    }
    let t_low = (-r * mu).clamp(t0, t1);
    let n = MODEL_COLUMN_INTERVALS;
    let step = 1.0 / n as f64;
    let mut column = 0.0;
    for (length, sign) in [(t_low - t0, -1.0), (t1 - t_low, 1.0)] {
        if length <= 0.0 {
            continue;
        }
        for i in 1..=n {
            let x = i as f64 * step;
            let coefficient = if i == n { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 };
            let t = t_low + sign * length * x * x;
            let h = altitude_along_ray(r, mu, t, planet.bottom_radius);
            column += step / 3.0 * coefficient * 2.0 * length * x * (-h / scale_height).exp();
        }
    }
    column
}

/// The sun-attenuated model is used only where the model atmosphere's vertical optical depth
/// (β_R·c₀ + β_M·c_M, the largest channel) is at most this: its 9 nodes per side resolve the
/// view ray's attenuation only while a grazing ray's first node interval (~2 vertical columns)
/// stays within a few e-folds. Earth's blue is 0.27; denser atmospheres (the stability suite's
/// 10× and 100×, opaque ones) are baked with the plain model, whose closed form has no such
/// limit ([`sun_model_suits`]; the baker records the choice in the set's encoding).
pub const SUN_MODEL_MAX_VERTICAL_DEPTH: f64 = 1.0;

/// Whether the sun-attenuated model suits an atmosphere: its vertical Rayleigh + Mie optical
/// depth (its view-ray model's; ozone is not in it) is at most [`SUN_MODEL_MAX_VERTICAL_DEPTH`]
/// in every channel.
pub fn sun_model_suits(atmosphere: &crate::Atmosphere) -> bool {
    let top = atmosphere.top_radius - atmosphere.bottom_radius;
    let rayleigh = vertical_column(&atmosphere.rayleigh_density, top);
    let mie = mie_vertical_column(atmosphere);
    (0..3).all(|c| atmosphere.rayleigh_scattering[c] * rayleigh + atmosphere.mie_extinction[c] * mie <= SUN_MODEL_MAX_VERTICAL_DEPTH)
}

/// Intervals per side of the ray's lowest point of [`model_sunlit_piece`] (Simpson; even).
pub const MODEL_SUN_INTERVALS: u32 = 8;

/// Optical depth (dimensionless, per channel) from radius r (m) to the top of the atmosphere
/// along zenith cosine μ, as the set's optical-depth table gives it
/// ([`crate::Luts::optical_depth_to_top`]): what the sun-attenuated model reads for the
/// sunlight at each of its nodes (sky.wgsl's `sky_optical_depth_to_top` in the WGSL twin).
pub type OpticalDepthToTop<'a> = &'a dyn Fn(f64, f64) -> [f64; 3];

/// The model's sunlight optical depth at radius `r` (m) for a sun at zenith cosine `mu_s`: the
/// table's along the sun ray, or, for a sun below the local horizon, along the grazing ray
/// (the light that still reaches the penumbra comes over the limb), as the bake's own sunlight
/// ([`crate::Luts::sun_transmittance`]). The table holds Rayleigh, Mie and ozone, so the model's
/// sunlight is the table's wherever the sun is visible.
pub fn model_sun_optical_depth(optical_depth_to_top: OpticalDepthToTop, r: f64, mu_s: f64, bottom: f64) -> [f64; 3] {
    optical_depth_to_top(r, mu_s.max(crate::geometry::horizon_mu(r, bottom)))
}

/// One piece [a, b] of the ray (r, μ) in the sun-attenuated model
/// ([`InscatterEncoding::sun_model`]): per channel, for the Rayleigh table
/// ∫ f(t)·e^{−τ(t)} dm_R(t) and for the Mie table ∫ f(t)·e^{−τ(t)} dm_M(t) (f the sun disk's
/// visible fraction at t with the shadow model, else 1), where m_R, m_M are the view
/// ray's model columns from the viewer (units of c₀ and c_M; `m_a` holds both at a) and
/// τ(t) = β_R·c₀·m_R + β_M·c_M·m_M + τ_sun(t), τ_sun the sunlight's optical depth to the node
/// from the set's table ([`model_sun_optical_depth`]; zero without sun attenuation). Split at
/// the ray's lowest point, each side by Simpson with [`MODEL_SUN_INTERVALS`] in x with
/// t = t* − L·(1 − x)² before it and t* + L·x² after it (nodes crowd where the air is densest;
/// they run in increasing t, and the columns accumulate by Simpson's rule over node pairs).
/// Returns the two integrals, the same without f (the shadow floor's reference) and the
/// columns at b.
#[allow(clippy::too_many_arguments)]
pub fn model_sunlit_piece(
    model: &NormalizationModel,
    optical_depth_to_top: OpticalDepthToTop,
    r: f64, mu: f64, mu_s: f64, nu: f64, (a, b): (f64, f64), m_a: [f64; 2]) -> (InscatterNorm, InscatterNorm, [f64; 2]) {
    let planet = &model.planet;
    let bottom = planet.bottom_radius;
    let c0 = model.reference_column;
    let c_m = model.mie_column;
    let has_mie = c_m > 0.0;
    let heights = [model_scale_height(planet, c0), model_mie_scale_height(planet, c_m.max(0.0))];
    let columns = [c0, if has_mie { c_m } else { 1.0 }];
    let beta = [model.rayleigh_scattering, if has_mie { model.mie_extinction } else { [0.0; 3] }];
    let t_low = (-r * mu).clamp(a, b);
    const N: usize = MODEL_SUN_INTERVALS as usize;
    let dx = 1.0 / N as f64;
    let mut norm = InscatterNorm { rayleigh: [0.0; 3], mie: [0.0; 3] };
    let mut whole = norm;
    let mut m = m_a;
    for (before, length) in [(true, t_low - a), (false, b - t_low)] {
        if length <= 0.0 {
            continue;
        }
        // Per node: dm/dx and the sun column of both constituents; then the columns at each
        // node by Simpson's rule over node pairs (its one-interval form Δx/12·(5f₀ + 8f₁ − f₂)
        // at the odd nodes).
        let mut dm_dx = [[0.0; 2]; N + 1];
        let mut sun_tau = [[0.0; 3]; N + 1];
        let mut visible = [1.0; N + 1];
        for i in 0..=N {
            let x = i as f64 * dx;
            let (t, dt_dx) = if before {
                (t_low - length * (1.0 - x) * (1.0 - x), 2.0 * length * (1.0 - x))
            } else {
                (t_low + length * x * x, 2.0 * length * x)
            };
            let h = altitude_along_ray(r, mu, t, bottom);
            let r_t = radius_along_ray(r, mu, t).max(bottom);
            let mu_t = sun_mu_along_ray(r, mu_s, nu, t, r_t);
            if model.encoding.shadow_model {
                visible[i] = crate::geometry::sun_visible_fraction(r_t, mu_t, bottom, model.sun_angular_radius);
            }
            for k in 0..2 {
                dm_dx[i][k] = (-h / heights[k]).exp() * dt_dx / columns[k];
            }
            if model.sun_attenuation {
                sun_tau[i] = model_sun_optical_depth(optical_depth_to_top, r_t, mu_t, bottom);
            }
        }
        let mut m_even = m; // the columns at the last even node
        for i in 0..=N {
            for k in 0..2 {
                if i % 2 == 1 {
                    m[k] = m_even[k] + dx / 12.0 * (5.0 * dm_dx[i - 1][k] + 8.0 * dm_dx[i][k] - dm_dx[i + 1][k]);
                } else if i > 0 {
                    m[k] = m_even[k] + dx / 3.0 * (dm_dx[i - 2][k] + 4.0 * dm_dx[i - 1][k] + dm_dx[i][k]);
                }
            }
            if i % 2 == 0 {
                m_even = m;
            }
            let simpson = if i == 0 || i == N { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 };
            for c in 0..3 {
                let tau = beta[0][c] * c0 * m[0] + beta[1][c] * columns[1] * m[1] + sun_tau[i][c];
                let attenuation = simpson * dx / 3.0 * (-tau).exp();
                whole.rayleigh[c] += attenuation * dm_dx[i][0];
                whole.mie[c] += attenuation * dm_dx[i][1];
                norm.rayleigh[c] += visible[i] * attenuation * dm_dx[i][0];
                norm.mie[c] += visible[i] * attenuation * dm_dx[i][1];
            }
        }
    }
    if !has_mie {
        norm.mie = norm.rayleigh;
        whole.mie = whole.rayleigh;
    }
    (norm, whole, m)
}

/// The model N (see the module doc) of the ray (r, μ) of length `ray_length` (m) for a sun at
/// zenith cosine μs and view–sun cosine ν; `optical_depth_to_top` is the set's optical-depth
/// table (the sun-attenuated model's sunlight, and the plain model's sunlight at the viewer
/// for ground rays, [`model_sun_optical_depth`] at r). Linear tables store S itself (N = 1).
#[allow(clippy::too_many_arguments)]
pub fn inscatter_normalization(
    model: &NormalizationModel,
    optical_depth_to_top: OpticalDepthToTop,
    r: f64,
    mu: f64,
    mu_s: f64,
    nu: f64,
    ray_hits_ground: bool,
    ray_length: f64,
) -> InscatterNorm {
    let planet = &model.planet;
    if planet.parameterization == Parameterization::Linear || model.reference_column <= 0.0 {
        return InscatterNorm { rayleigh: [1.0; 3], mie: [1.0; 3] };
    }
    let d = ray_length.max(MIN_RAY_LENGTH);
    let c0 = model.reference_column;
    let scale_height = model_scale_height(planet, c0);
    if model.encoding.sun_model {
        // The visible fraction is taken at each node: the pieces need only their ends.
        let cuts = if model.encoding.shadow_model {
            model_cuts(r, mu, mu_s, nu, d, planet.bottom_radius, model.sun_angular_radius).0
        } else {
            vec![0.0, d]
        };
        let (mut m, mut lit, mut whole) = ([0.0; 2], [[0.0; 3]; 2], [[0.0; 3]; 2]);
        for piece in cuts.windows(2).filter(|p| p[1] > p[0]) {
            let (piece, unshadowed, m_b) = model_sunlit_piece(model, optical_depth_to_top, r, mu, mu_s, nu, (piece[0], piece[1]), m);
            m = m_b;
            for c in 0..3 {
                lit[0][c] += piece.rayleigh[c];
                lit[1][c] += piece.mie[c];
                whole[0][c] += unshadowed.rayleigh[c];
                whole[1][c] += unshadowed.mie[c];
            }
        }
        // Ground rays need no factor of their own: the model's sunlight at the viewer is
        // already the table's.
        let norm = |k: usize| -> [f64; 3] { std::array::from_fn(|c| lit[k][c].max(MIN_SHADOW_FRACTION * whole[k][c])) };
        return InscatterNorm { rayleigh: norm(0), mie: norm(1) };
    }
    let pieces = if model.encoding.shadow_model {
        model_pieces(r, mu, mu_s, nu, d, planet.bottom_radius, model.sun_angular_radius)
    } else {
        vec![(0.0, d, 1.0)]
    };
    // Columns (in units of c₀) from the viewer to each piece's ends, accumulated piece by
    // piece (umbra pieces included: the view ray is attenuated there too).
    let mut m_a = 0.0;
    let ends: Vec<(f64, f64, f64)> = pieces
        .iter()
        .map(|&(a, b, w)| {
            let m_b = m_a + model_column(planet, r, mu, a, b, scale_height) / c0;
            let end = (m_a, m_b, w);
            m_a = m_b;
            end
        })
        .collect();
    // Ground rays carry the sunlight at the viewer (Luts::sun_transmittance's value).
    let sun_at_viewer = if ray_hits_ground && model.sun_attenuation {
        model_sun_optical_depth(optical_depth_to_top, r, mu_s, planet.bottom_radius).map(|t| (-t).exp())
    } else {
        [1.0; 3]
    };
    let norm = std::array::from_fn(|c| {
        let k = model.rayleigh_scattering[c] * c0;
        let piece = |m_a: f64, m_b: f64| if k > 0.0 { -(-k * m_a).exp() * (-k * (m_b - m_a)).exp_m1() } else { m_b - m_a };
        let (lit, whole) = ends.iter().fold((0.0, 0.0), |(lit, whole), &(m_a, m_b, w)| {
            let p = piece(m_a, m_b);
            (lit + w * p, whole + p)
        });
        let column = lit.max(MIN_SHADOW_FRACTION * whole);
        let n = if k > 0.0 { column / k } else { column };
        if ray_hits_ground { n * sun_at_viewer[c].max(MIN_SUN_TRANSMITTANCE) } else { n }
    });
    InscatterNorm { rayleigh: norm, mie: norm }
}

/// Floor of the sun transmittance in the ground-ray normalization, so that dense atmospheres
/// (where it underflows) never divide by zero.
pub const MIN_SUN_TRANSMITTANCE: f64 = 1e-30;

/// The stored value of a ray whose single scattering is S (per channel) and whose model is
/// `norm` ([`inscatter_normalization`]): S/N, and 0 where N is 0 (a ray wholly in the umbra,
/// where S is 0 too).
pub fn encode_inscatter(scattering: [f64; 3], norm: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|c| if norm[c] > 0.0 { scattering[c] / norm[c] } else { 0.0 })
}

/// Inverse of [`encode_inscatter`]: S = N·stored (stored values below 0, from interpolation
/// overshoot, count as 0).
pub fn decode_inscatter(stored: [f64; 3], norm: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|c| norm[c] * stored[c].max(0.0))
}

/// Blend of the two sun-zenith neighbours `a`, `b` at weight `f` of `b`: geometric
/// (a^{1−f}·b^f) when `geometric` and both are positive, else linear.
pub fn sun_axis_blend(a: f64, b: f64, f: f64, geometric: bool) -> f64 {
    if geometric && a > 0.0 && b > 0.0 {
        a * (b / a).powf(f)
    } else {
        a + (b - a) * f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f64 = 6_360_000.0;
    const ALPHA: f64 = 0.004675;

    /// Brute force: is the point at t inside the cone?
    fn inside(r: f64, mu: f64, mu_s: f64, nu: f64, t: f64, alpha: f64) -> bool {
        let p2 = r * r + 2.0 * r * mu * t + t * t;
        let ps = r * mu_s + t * nu;
        let radius = R + alpha * ps;
        ps < 0.0 && radius > 0.0 && p2 - ps * ps < radius * radius
    }

    #[test]
    fn cone_intervals_match_brute_force() {
        let mut checked = 0;
        for h in [0.0, 1000.0, 30_000.0, 100_000.0] {
            for mu in [-0.3, -0.05, 0.0, 0.02, 0.3, 0.9] {
                for mu_s in [-0.2, -0.1, -0.02, 0.0, 0.05] {
                    for nu in [-1.0, -0.7, 0.0, 0.5, 0.99] {
                        // ν must be possible for (μ, μs).
                        let spread = ((1.0 - mu * mu) * (1.0f64 - mu_s * mu_s)).sqrt();
                        let nu = (nu as f64).clamp(mu * mu_s - spread, mu * mu_s + spread);
                        let r = R + h;
                        let d = 2_000_000.0;
                        for alpha in [ALPHA, -ALPHA] {
                            let interval = shadow_cone_interval(r, mu, mu_s, nu, R, d, alpha);
                            for i in 0..=400 {
                                let t = d * i as f64 / 400.0;
                                let got = interval.is_some_and(|(a, b)| t >= a && t <= b);
                                let want = inside(r, mu, mu_s, nu, t, alpha);
                                // Within 10 m of an end either answer is fine.
                                let near_end = interval.is_some_and(|(a, b)| (t - a).abs() < 10.0 || (t - b).abs() < 10.0);
                                if !near_end {
                                    assert_eq!(got, want, "h {h} mu {mu} mu_s {mu_s} nu {nu} alpha {alpha} t {t}: {interval:?}");
                                    checked += 1;
                                }
                            }
                        }
                    }
                }
            }
        }
        assert!(checked > 100_000);
    }

    #[test]
    fn a_daylit_ray_is_one_piece_and_a_night_ray_none() {
        assert_eq!(model_pieces(R + 10.0, 0.5, 0.7, 0.3, 100_000.0, R, ALPHA), vec![(0.0, 100_000.0, 1.0)]);
        // Sun 30° below the horizon, looking down at the ground from 10 m: all in the umbra.
        assert_eq!(model_pieces(R + 10.0, -0.5, -0.5, 0.0, 20.0, R, ALPHA), vec![(0.0, 20.0, 0.0)]);
    }

    /// Earth's Rayleigh model atmosphere (c₀ = 8 km) under a 100 km top, with a Mie model of
    /// vertical column `mie_column` (0: none; Earth's extinction otherwise).
    fn earth_like_model(mie_column: f64, encoding: InscatterEncoding) -> NormalizationModel {
        let planet = Planet {
            bottom_radius: R,
            top_radius: R + 100_000.0,
            mu_s_min: -0.2,
            max_view_height: 100_000.0,
            parameterization: Parameterization::HorizonAware,
        };
        NormalizationModel {
            planet,
            reference_column: 8000.0,
            rayleigh_scattering: [5.8e-6, 13.558e-6, 33.1e-6],
            sun_angular_radius: ALPHA,
            mie_column,
            mie_extinction: if mie_column > 0.0 { [4.44e-6; 3] } else { [0.0; 3] },
            sun_attenuation: true,
            encoding,
        }
    }

    #[test]
    fn closed_form_model_is_the_integral_of_its_integrand() {
        // N = ∫ e^{−k m(t)} dm(t)/… : check against a fine Riemann sum of the same model.
        let model = earth_like_model(0.0, InscatterEncoding { shadow_model: false, geometric_sun: false, sun_model: false });
        let (r, mu, d) = (R + 500.0, 0.05, 900_000.0);
        let n = inscatter_normalization(&model, &|_, _| [0.0; 3], r, mu, 0.5, 0.1, false, d).rayleigh;
        let steps = 200_000;
        for c in 0..3 {
            let beta = model.rayleigh_scattering[c];
            let (mut column, mut sum) = (0.0, 0.0);
            for i in 0..steps {
                let t = d * (i as f64 + 0.5) / steps as f64;
                let rho = (-altitude_along_ray(r, mu, t, R) / 8000.0).exp();
                let dt = d / steps as f64;
                sum += (-beta * (column + 0.5 * rho * dt)).exp() * rho * dt / 8000.0;
                column += rho * dt;
            }
            // Simpson-8 on each side of the perigee: ~1e-3 relative for this 900 km ray.
            assert!((n[c] / sum - 1.0).abs() < 5e-3, "channel {c}: {} vs {sum}", n[c]);
        }
    }

    /// A smooth stand-in for a set's optical-depth table (Rayleigh-like, 8 km scale height,
    /// growing towards the horizon): the model's quadrature is tested, not the table.
    fn stand_in_optical_depth(r: f64, mu: f64) -> [f64; 3] {
        let column = 8000.0 * (-(r - R) / 8000.0).exp() / (mu + 0.12).max(0.02);
        [5.8e-6 * column, 13.558e-6 * column, 33.1e-6 * column]
    }

    #[test]
    fn model_sunlight_is_the_tables_along_the_sun_or_the_grazing_ray() {
        let seen = |r: f64, mu: f64| [r, mu, 0.0];
        // Sun above the local horizon: the table at (r, μs) itself.
        assert_eq!(model_sun_optical_depth(&seen, R + 1000.0, 0.3, R), [R + 1000.0, 0.3, 0.0]);
        // Below it (the penumbra's light comes over the limb): the grazing ray at the horizon.
        let r = R + 20_000.0;
        let got = model_sun_optical_depth(&seen, r, -0.2, R);
        assert_eq!(got[1], crate::geometry::horizon_mu(r, R));
        assert!(got[1] > -0.2 && got[1] < 0.0);
    }

    #[test]
    fn sunlit_piece_is_the_integral_of_its_integrand() {
        // For both tables, ∫ e^{−τ(t)} dm(t) over a 900 km ray grazing 500 m up, by a fine
        // Riemann sum of the same integrand against the model's 9 nodes per side (Simpson):
        // ~1 % for the Rayleigh table and ~5 % for the Mie table on this ray (its integrand
        // falls off 7× faster than Rayleigh's around the ray's lowest point), so 3 % and 7 %:
        // the model needs only to be smooth, not converged; an integral that ignored the
        // sunlight's attenuation would be off by 1 − e^{−βC} ≈ 20–100 % for the low suns
        // checked, one that weighted the Mie table by the Rayleigh density by far more (scale
        // heights 1.2 vs 8 km).
        let model = earth_like_model(1200.0, InscatterEncoding::default());
        let (r, mu, d) = (R + 500.0, 0.05, 900_000.0);
        for (mu_s, nu) in [(1.0, mu), (0.1, 0.8), (0.02, -0.5)] {
            let (_, piece, _) = model_sunlit_piece(&model, &stand_in_optical_depth, r, mu, mu_s, nu, (0.0, d), [0.0; 2]);
            let steps = 200_000;
            let dt = d / steps as f64;
            let (mut m, mut sum) = ([0.0; 2], [[0.0; 3]; 2]);
            for i in 0..steps {
                let t = (i as f64 + 0.5) * dt;
                let h = altitude_along_ray(r, mu, t, R);
                let dm = [(-h / 8000.0).exp() * dt / 8000.0, (-h / 1200.0).exp() * dt / 1200.0];
                let r_t = radius_along_ray(r, mu, t);
                let mu_t = sun_mu_along_ray(r, mu_s, nu, t, r_t);
                let sun = model_sun_optical_depth(&stand_in_optical_depth, r_t, mu_t, R);
                for c in 0..3 {
                    let tau = model.rayleigh_scattering[c] * 8000.0 * (m[0] + 0.5 * dm[0])
                        + model.mie_extinction[c] * 1200.0 * (m[1] + 0.5 * dm[1])
                        + sun[c];
                    sum[0][c] += (-tau).exp() * dm[0];
                    sum[1][c] += (-tau).exp() * dm[1];
                }
                m[0] += dm[0];
                m[1] += dm[1];
            }
            for c in 0..3 {
                assert!((piece.rayleigh[c] / sum[0][c] - 1.0).abs() < 0.03, "mu_s {mu_s} Rayleigh channel {c}: {} vs {}", piece.rayleigh[c], sum[0][c]);
                assert!((piece.mie[c] / sum[1][c] - 1.0).abs() < 0.07, "mu_s {mu_s} Mie channel {c}: {} vs {}", piece.mie[c], sum[1][c]);
            }
        }
    }

    #[test]
    fn encode_and_decode_are_inverse() {
        let norm = [2.0, 0.5, 0.0];
        let s = [3.0, 1.0, 0.0];
        let stored = encode_inscatter(s, norm);
        assert_eq!(decode_inscatter(stored, norm), [3.0, 1.0, 0.0]);
        assert_eq!(sun_axis_blend(1.0, 4.0, 0.5, true), 2.0);
        assert_eq!(sun_axis_blend(1.0, 4.0, 0.5, false), 2.5);
        assert_eq!(sun_axis_blend(0.0, 4.0, 0.5, true), 2.0);
    }
}
