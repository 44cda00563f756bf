//! The float64 reference integrator: optical depth, transmittance and single scattering on a
//! spherical planet with exact ray–sphere geometry. Every LUT error is measured against it,
//! and the bakes take their optical-depth table from its `optical_depth` quadrature.
//!
//! ## Quadrature
//! A ray segment [0, d] is split at its lowest point t* (the perigee, or an end), where the
//! density peaks. Each piece is integrated by composite Simpson in x ∈ [0, 1] with
//! t = t* ± L·x²: nodes crowd where the air is densest, and the Jacobian 2Lx vanishes at t*,
//! so the two pieces share that node with weight 0. Transmittance from the viewer to each node
//! is accumulated interval by interval with Simpson's rule on that interval (one extra density
//! per interval), so a view ray costs O(N) for its own attenuation and O(N·M) with the sun's.
//! `runtime/shaders/integrate.wgsl` is the f32 twin used by the GPU bake.

use skylut::geometry::{altitude_along_ray, distance_to_bottom, distance_to_top, horizon_mu, radius_along_ray, ray_hits_ground, sun_mu_along_ray};
use skylut::Atmosphere;

pub mod path_traced_cache;
pub mod path_tracer;

/// Sample counts: Simpson intervals per ray piece (even numbers; odd ones are rounded up).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Samples {
    /// For the optical depth of a view ray to the top (the optical-depth table).
    pub optical_depth: u32,
    /// Along the view ray, for inscatter.
    pub view: u32,
    /// Along the sun ray from each scattering point.
    pub sun: u32,
}

impl Samples {
    /// The bake defaults (`docs/ACCURACY.md` has the study behind them): 256 Simpson intervals
    /// per piece of an optical-depth ray, 10 Gauss–Legendre nodes per piece of a view ray (the
    /// bake's own quadrature, `skylut_baker::bake::quadrature`: since the view ray's
    /// transmittance comes from its integrated profile, 10 nodes are as accurate as 12 were and
    /// bake ~9 % faster; 8 break the sunset max), and 32 Simpson intervals per sun-ray piece for
    /// the opt-in nested bake only.
    pub const BAKE: Samples = Samples { optical_depth: 256, view: 10, sun: 32 };
    /// Converged reference counts: doubling them changes results by < 10⁻⁶ relative, by day
    /// and in twilight (`tests/tests/reference.rs`; measured ≤ 1.2·10⁻⁷), given the reference's
    /// splits of view and sun rays at the shadow edges and at the density profiles' kinks.
    pub const REFERENCE: Samples = Samples { optical_depth: 4096, view: 1024, sun: 512 };

    /// Every count doubled (for convergence checks).
    pub fn doubled(self) -> Samples {
        Samples { optical_depth: self.optical_depth * 2, view: self.view * 2, sun: self.sun * 2 }
    }
}

/// Distance to the lowest point of the segment [0, d] of ray (r, μ): −rμ clamped to [0, d].
fn lowest_point(r: f64, mu: f64, d: f64) -> f64 {
    // max: a ray length a rounding below zero (e.g. a texel-centre remap of −1e-16) is 0.
    (-r * mu).clamp(0.0, d.max(0.0))
}

/// Simpson's coefficient of node i of n intervals: 1, 4, 2, 4, …, 4, 1.
fn simpson_coefficient(i: u32, n: u32) -> f64 {
    if i == 0 || i == n { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 }
}

/// The quadrature nodes (t, weight) of the segment [0, d] of ray (r, μ), in increasing t,
/// with `n` Simpson intervals per piece. See the module doc.
pub fn ray_nodes(r: f64, mu: f64, d: f64, n: u32) -> Vec<(f64, f64)> {
    let mut nodes = Vec::with_capacity(2 * n as usize + 4);
    segment_nodes(r, mu, 0.0, d, n, &mut nodes);
    if nodes.is_empty() {
        nodes.push((0.0, 0.0));
    }
    nodes
}

#[cfg(test)]
mod node_tests {
    /// A ray length a rounding below zero (seen: −1.7·10⁻¹⁰ m for a grazing texel of a
    /// 48-row table) integrates to nothing instead of panicking in a clamp.
    #[test]
    fn negative_rounding_lengths_give_an_empty_ray() {
        let nodes = super::ray_nodes(6_360_000.0, -0.01, -1.7e-10, 16);
        assert!(nodes.iter().all(|&(t, w)| t == 0.0 && w == 0.0), "{nodes:?}");
    }
}

/// Appends the nodes of the sub-segment [a, b] of ray (r, μ): split at its lowest point
/// t* ∈ [a, b], t = t* ∓ L·x² on each side, `n` Simpson intervals per piece.
fn segment_nodes(r: f64, mu: f64, a: f64, b: f64, n: u32, nodes: &mut Vec<(f64, f64)>) {
    let n = (n.max(2) + 1) & !1;
    let t_low = lowest_point(r, mu, b).max(a);
    let h = 1.0 / n as f64;
    // Piece before t*: t = t* − (t* − a)·x², visited from x = 1 down to 0 (increasing t).
    let before = t_low - a;
    if before > 0.0 {
        for i in (0..=n).rev() {
            let x = i as f64 * h;
            nodes.push((t_low - before * x * x, h / 3.0 * simpson_coefficient(i, n) * 2.0 * before * x));
        }
    }
    // Piece after t*: t = t* + (b − t*)·x².
    let after = b - t_low;
    if after > 0.0 {
        for i in 0..=n {
            let x = i as f64 * h;
            if i == 0 && before > 0.0 {
                continue; // t* is already the last node of the first piece (weight 0 in both)
            }
            nodes.push((t_low + after * x * x, h / 3.0 * simpson_coefficient(i, n) * 2.0 * after * x));
        }
    }
}

/// Where the view ray (r, μ) over [0, d] crosses the edges of the planet's shadow, for a sun at
/// μs, ν: the points where μs(t) − cos θ_h(t) equals 0 or ±(R/r)·α_sun, at which the sun's
/// visible fraction (a smoothstep) and the grazing clamp of the sun ray have kinks. Found by
/// scanning 512 points and bisecting each sign change to machine precision.
fn shadow_crossings(atmosphere: &Atmosphere, r: f64, mu: f64, mu_s: f64, nu: f64, d: f64) -> Vec<f64> {
    let bottom = atmosphere.bottom_radius;
    let edge = |t: f64, k: f64| {
        let r_t = radius_along_ray(r, mu, t).max(bottom);
        let mu_s_t = sun_mu_along_ray(r, mu_s, nu, t, r_t);
        mu_s_t - horizon_mu(r_t, bottom) - k * (bottom / r_t).min(1.0) * atmosphere.sun_angular_radius
    };
    let mut crossings = Vec::new();
    const SCAN: usize = 512;
    for k in [-1.0, 0.0, 1.0] {
        let mut t0 = 0.0;
        let mut g0 = edge(0.0, k);
        for i in 1..=SCAN {
            let t1 = d * i as f64 / SCAN as f64;
            let g1 = edge(t1, k);
            if (g0 < 0.0) != (g1 < 0.0) {
                let (mut lo, mut hi) = (t0, t1);
                for _ in 0..80 {
                    let mid = 0.5 * (lo + hi);
                    if (edge(mid, k) < 0.0) == (g0 < 0.0) { lo = mid } else { hi = mid }
                }
                crossings.push(0.5 * (lo + hi));
            }
            t0 = t1;
            g0 = g1;
        }
    }
    crossings.retain(|t| *t > 0.0 && *t < d);
    crossings.sort_by(f64::total_cmp);
    crossings
}

/// Extinction optical depth (dimensionless, RGB) of the segment [0, d] (m) of the ray (r, μ).
pub fn optical_depth(atmosphere: &Atmosphere, r: f64, mu: f64, d: f64, n: u32) -> [f64; 3] {
    let mut tau = [0.0; 3];
    for (t, w) in ray_nodes(r, mu, d, n) {
        let sigma = atmosphere.extinction_at(altitude_along_ray(r, mu, t, atmosphere.bottom_radius));
        for c in 0..3 {
            tau[c] += w * sigma[c];
        }
    }
    tau
}

/// Rayleigh column (m): ∫ ρ_R dt over the segment [0, d] of the ray (r, μ), the Rayleigh
/// optical depth per unit scattering coefficient. The inscatter table's normalization uses it.
pub fn rayleigh_column(atmosphere: &Atmosphere, r: f64, mu: f64, d: f64, n: u32) -> f64 {
    ray_nodes(r, mu, d, n)
        .into_iter()
        .map(|(t, w)| w * atmosphere.rayleigh_density.density(altitude_along_ray(r, mu, t, atmosphere.bottom_radius)))
        .sum()
}

/// Optical depth of the ray (r, μ) to the top of the atmosphere. Meaningful for rays that do not
/// hit the ground (others pass through the planet, where the density is clamped to its ground value).
pub fn optical_depth_to_top(atmosphere: &Atmosphere, r: f64, mu: f64, n: u32) -> [f64; 3] {
    optical_depth(atmosphere, r, mu, distance_to_top(r, mu, atmosphere.top_radius), n)
}

/// Transmittance of the ray (r, μ) over the segment [0, d].
pub fn transmittance(atmosphere: &Atmosphere, r: f64, mu: f64, d: f64, n: u32) -> [f64; 3] {
    optical_depth(atmosphere, r, mu, d, n).map(|t| (-t).exp())
}

/// Fraction of the sun disk above the horizon at radius `r` for a sun at zenith cosine `mu_s`:
/// Bruneton's smoothstep of μs over ±(bottom/r)·α_sun around the horizon cosine there.
pub fn sun_visible_fraction(atmosphere: &Atmosphere, r: f64, mu_s: f64) -> f64 {
    skylut::geometry::sun_visible_fraction(r, mu_s, atmosphere.bottom_radius, atmosphere.sun_angular_radius)
}

/// Transmittance of sunlight to a point at radius `r` with the sun at zenith cosine `mu_s`,
/// times the visible fraction of the sun disk. With `sun_attenuation` off (the seed paper's
/// eq. 5) only the visible fraction remains. A sun centre below the geometric horizon uses the
/// grazing ray's optical depth.
pub fn sun_transmittance(atmosphere: &Atmosphere, r: f64, mu_s: f64, n: u32) -> [f64; 3] {
    sun_transmittance_split(atmosphere, r, mu_s, n, &[])
}

/// Altitudes (m) where a density profile has a kink: a tent's bottom, peak and top, the
/// boundary between two layers. Exponential profiles have none.
fn kink_altitudes(atmosphere: &Atmosphere) -> Vec<f64> {
    let mut kinks = Vec::new();
    let profiles = [
        (&atmosphere.rayleigh_density, true),
        (&atmosphere.mie_density, atmosphere.mie_enabled),
        (&atmosphere.absorption_density, atmosphere.ozone_enabled),
    ];
    for (profile, on) in profiles {
        match profile {
            _ if !on => {}
            skylut::DensityProfile::Exponential { .. } => {}
            skylut::DensityProfile::Tent { bottom, peak, top } => kinks.extend([*bottom, *peak, *top]),
            skylut::DensityProfile::Layers { layers } => kinks.extend(layers.iter().take(1).map(|l| l.width)),
        }
    }
    kinks.retain(|h| *h > 0.0);
    kinks
}

/// Distances t ∈ (0, d) where the ray (r, μ) crosses the altitudes `kinks`:
/// the roots of r² + t² + 2rμt = (R + h)².
fn kink_crossings(atmosphere: &Atmosphere, r: f64, mu: f64, d: f64, kinks: &[f64]) -> Vec<f64> {
    let mut crossings = Vec::new();
    for h in kinks {
        let rk = atmosphere.bottom_radius + h;
        let discriminant = (r * mu) * (r * mu) - (r - rk) * (r + rk);
        if discriminant < 0.0 {
            continue;
        }
        for t in [-r * mu - discriminant.sqrt(), -r * mu + discriminant.sqrt()] {
            if t > 0.0 && t < d {
                crossings.push(t);
            }
        }
    }
    crossings
}

/// Nodes of [0, d] split at the given interior points (each piece as in [`ray_nodes`]).
fn split_nodes(r: f64, mu: f64, d: f64, n: u32, mut splits: Vec<f64>) -> Vec<(f64, f64)> {
    splits.retain(|t| *t > 0.0 && *t < d);
    splits.sort_by(f64::total_cmp);
    let mut bounds = vec![0.0];
    bounds.extend(splits);
    bounds.push(d);
    let mut nodes = Vec::new();
    for pair in bounds.windows(2) {
        segment_nodes(r, mu, pair[0], pair[1], n, &mut nodes);
    }
    if nodes.is_empty() {
        nodes.push((0.0, 0.0));
    }
    nodes
}

/// [`sun_transmittance`] with the sun ray split where it crosses the altitudes `kinks` (the
/// density profiles' kinks, e.g. the ozone tent's 10, 25 and 40 km), so Simpson's rule
/// converges at its O(h⁴) rate there: the reference passes them, the bake none.
fn sun_transmittance_split(atmosphere: &Atmosphere, r: f64, mu_s: f64, n: u32, kinks: &[f64]) -> [f64; 3] {
    let fraction = sun_visible_fraction(atmosphere, r, mu_s);
    if fraction <= 0.0 {
        return [0.0; 3];
    }
    if !atmosphere.sun_attenuation {
        return [fraction; 3];
    }
    let mu = mu_s.max(horizon_mu(r, atmosphere.bottom_radius));
    let d = distance_to_top(r, mu, atmosphere.top_radius);
    let mut tau = [0.0; 3];
    for (t, w) in split_nodes(r, mu, d, n, kink_crossings(atmosphere, r, mu, d, kinks)) {
        let sigma = atmosphere.extinction_at(altitude_along_ray(r, mu, t, atmosphere.bottom_radius));
        for c in 0..3 {
            tau[c] += w * sigma[c];
        }
    }
    tau.map(|t| fraction * (-t).exp())
}

/// Phase-free single scattering (W m⁻² nm⁻¹) along the segment [0, d] of the view ray (r, μ),
/// sun at zenith cosine `mu_s`, view–sun cosine `nu`: E_sun·β·∫ T(x→p) T_sun(p) ρ(p) dt,
/// Rayleigh and Mie apart. Multiply by the phase functions (sr⁻¹) for radiance.
pub fn single_scattering(
    atmosphere: &Atmosphere,
    r: f64,
    mu: f64,
    mu_s: f64,
    nu: f64,
    d: f64,
    samples: Samples,
) -> ([f64; 3], [f64; 3]) {
    single_scattering_over(atmosphere, r, mu, mu_s, nu, ray_nodes(r, mu, d, samples.view), samples, &[])
}

/// [`single_scattering`] with the view ray also split where it crosses the edges of the
/// planet's shadow (see `shadow_crossings`), each piece getting `samples.view` intervals.
/// Without the split, Simpson's rule converges only slowly across those kinks in twilight;
/// this is what the reference uses. (The bakes use the plain split, which the WGSL mirrors.)
pub fn single_scattering_reference(
    atmosphere: &Atmosphere,
    r: f64,
    mu: f64,
    mu_s: f64,
    nu: f64,
    d: f64,
    samples: Samples,
) -> ([f64; 3], [f64; 3]) {
    let kinks = kink_altitudes(atmosphere);
    let mut splits = shadow_crossings(atmosphere, r, mu, mu_s, nu, d);
    splits.extend(kink_crossings(atmosphere, r, mu, d, &kinks));
    let nodes = split_nodes(r, mu, d, samples.view, splits);
    single_scattering_over(atmosphere, r, mu, mu_s, nu, nodes, samples, &kinks)
}

/// Single scattering over given quadrature nodes (increasing t) of the view ray; sun rays are
/// split at the altitudes `kinks` (the reference; the bake passes none).
#[allow(clippy::too_many_arguments)]
fn single_scattering_over(
    atmosphere: &Atmosphere,
    r: f64,
    mu: f64,
    mu_s: f64,
    nu: f64,
    nodes: Vec<(f64, f64)>,
    samples: Samples,
    kinks: &[f64],
) -> ([f64; 3], [f64; 3]) {
    let bottom = atmosphere.bottom_radius;
    let mut rayleigh = [0.0f64; 3];
    let mut mie = [0.0f64; 3];
    let mut tau_view = [0.0f64; 3];
    let mut previous_t = 0.0;
    let mut previous_sigma = atmosphere.extinction_at(altitude_along_ray(r, mu, 0.0, bottom));
    for (t, w) in nodes {
        let h = altitude_along_ray(r, mu, t, bottom);
        let sigma = atmosphere.extinction_at(h);
        if t > previous_t {
            // Simpson on [previous_t, t] for the viewer-to-node optical depth.
            let mid = atmosphere.extinction_at(altitude_along_ray(r, mu, 0.5 * (previous_t + t), bottom));
            for c in 0..3 {
                tau_view[c] += (t - previous_t) / 6.0 * (previous_sigma[c] + 4.0 * mid[c] + sigma[c]);
            }
        }
        previous_t = t;
        previous_sigma = sigma;
        if w == 0.0 {
            continue;
        }
        let r_t = radius_along_ray(r, mu, t).max(bottom);
        let mu_s_t = sun_mu_along_ray(r, mu_s, nu, t, r_t);
        let sun = sun_transmittance_split(atmosphere, r_t, mu_s_t, samples.sun, kinks);
        let rayleigh_density = atmosphere.rayleigh_density.density(h);
        let mie_density = if atmosphere.mie_enabled { atmosphere.mie_density.density(h) } else { 0.0 };
        for c in 0..3 {
            let common = w * (-tau_view[c]).exp() * sun[c];
            rayleigh[c] += common * rayleigh_density;
            mie[c] += common * mie_density;
        }
    }
    let mie_on = if atmosphere.mie_enabled { 1.0 } else { 0.0 };
    (
        std::array::from_fn(|c| rayleigh[c] * atmosphere.rayleigh_scattering[c] * atmosphere.solar_irradiance[c]),
        std::array::from_fn(|c| mie[c] * atmosphere.mie_scattering[c] * mie_on * atmosphere.solar_irradiance[c]),
    )
}

/// Length (m) of the ray (r, μ) to the ground if it hits it, else to the top.
pub fn ray_length(atmosphere: &Atmosphere, r: f64, mu: f64) -> f64 {
    if ray_hits_ground(r, mu, atmosphere.bottom_radius) {
        distance_to_bottom(r, mu, atmosphere.bottom_radius)
    } else {
        distance_to_top(r, mu, atmosphere.top_radius)
    }
}

/// The reference counterpart of [`skylut::Luts::sample`], with the same clamping: a viewer at
/// `height` (m, clamped to [0, top − bottom]) looking along view zenith cosine `mu`, sun at
/// `mu_s` with view–sun cosine `nu`; the ray runs to the ground or the top, or `distance` m
/// (cut there). Radiance has the phase functions applied and excludes the sun disk. Unlike the
/// tables, the reference has no lowest covered sun angle: it integrates any sun position.
pub fn sky_sample(
    atmosphere: &Atmosphere,
    height: f64,
    mu: f64,
    mu_s: f64,
    nu: f64,
    distance: Option<f64>,
    samples: Samples,
) -> skylut::RaySample {
    use skylut::phase::{mie_phase, rayleigh_phase};
    let r = (atmosphere.bottom_radius + height.max(0.0)).min(atmosphere.top_radius);
    let mu = mu.clamp(-1.0, 1.0);
    let full = ray_length(atmosphere, r, mu);
    let d = distance.map_or(full, |s| s.clamp(0.0, full));
    let transmittance = transmittance(atmosphere, r, mu, d, samples.optical_depth);
    let (rayleigh, mie) = single_scattering_reference(atmosphere, r, mu, mu_s, nu, d, samples);
    let p_r = rayleigh_phase(nu);
    let p_m = mie_phase(atmosphere.mie_phase, atmosphere.mie_g, nu);
    skylut::RaySample { radiance: std::array::from_fn(|c| rayleigh[c] * p_r + mie[c] * p_m), transmittance }
}


#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nodes_integrate_polynomials_exactly() {
        // ∫_0^d t² dt = d³/3 for any split point: Simpson in x of t(x) = t*±Lx² is exact for
        // polynomials of degree ≤ 3 in x, and t² is degree 4, so allow the O(h⁴) error.
        for &(r, mu, d) in &[(6.4e6, 1.0, 1000.0), (6.4e6, -0.1, 200_000.0), (6.4e6, -0.5, 1000.0)] {
            let nodes = ray_nodes(r, mu, d, 64);
            let length: f64 = nodes.iter().map(|(_, w)| w).sum();
            assert!((length - d).abs() < 1e-9 * d, "{length} vs {d}");
            let t2: f64 = nodes.iter().map(|(t, w)| w * t * t).sum();
            assert!((t2 / (d * d * d / 3.0) - 1.0).abs() < 1e-6);
            assert!(nodes.windows(2).all(|p| p[0].0 <= p[1].0));
        }
    }
}
