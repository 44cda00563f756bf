//! The quadrature of the inscatter bake along a view ray (the WGSL twin is the node loop of
//! `bake_single_scattering` and `bake_view_profile` in `runtime/shaders/bake_inscatter.wgsl`).
//!
//! The ray [0, d] is cut at its lowest point t* (where the density peaks) and where it
//! enters or leaves the planet's umbra and penumbra (`skylut::normalization::shadow_cone_interval`,
//! closed form): within each piece the integrand — density × view transmittance × sunlight
//! transmittance × visible fraction of the sun disk — is smooth, so a Gauss–Legendre rule
//! converges fast. Each piece [a, b] is integrated in x ∈ [0, 1] with t = a + (b − a)·x²
//! (nodes crowd at the end nearer t*, where the air is densest, t = b − (b − a)·x² on the side
//! before t*), Jacobian 2(b − a)·x. The pieces inside the umbra are skipped: no node there
//! sees any of the sun (tested: `sun_visible_fraction` is 0 inside the cone). The default is
//! 10 nodes per piece (`Samples::BAKE`): `skylut eval`'s bake-samples configurations measure
//! 8, 10, 12, 16 and 24 against the float64 reference, and `tests/tests/accuracy.rs` asserts
//! the default's errors.
//!
//! The sunlight's transmittance to each node comes from the optical-depth table; the view
//! ray's, the same for every sun texel of one (μ, r) row, from the row's [`ViewProfile`]: the
//! extinction integrated along the ray once (Simpson, 256 intervals on each side of t*) and
//! read back linearly at the nodes. Reading it from the table instead (two table lookups per
//! node) cost the GPU pass ~25 % more and was less accurate: the table's interpolation in r
//! and μ was most of the default set's daytime error (RMS 0.111 → 0.061 %, max 1.27 → 1.18 %
//! against the reference).

use skylut::normalization::shadow_cone_interval;

/// Most pieces a view ray is cut into: t*, and two ends each of the umbra and penumbra.
pub const MAX_PIECES: usize = 6;

/// Most Gauss–Legendre nodes per piece (the GPU bake's uniform block holds this many).
pub const MAX_NODES: u32 = 32;

/// Nodes x ∈ (0, 1) and weights (summing to 1) of the `n`-point Gauss–Legendre rule on [0, 1],
/// by Newton's iteration on the Legendre polynomial (to 1e-15).
pub fn gauss_legendre(n: u32) -> Vec<(f64, f64)> {
    let n = n.max(1) as usize;
    (0..n)
        .map(|i| {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut derivative = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                derivative = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let step = p1 / derivative;
                x -= step;
                if step.abs() < 1e-15 {
                    break;
                }
            }
            (0.5 * (1.0 - x), 1.0 / ((1.0 - x * x) * derivative * derivative))
        })
        .collect()
}

/// The cuts of the view ray [0, d] (r, μ) for a sun at μs, ν: 0, t*, the umbra's and the
/// penumbra's ends, d — sorted, without duplicates.
pub fn view_ray_cuts(r: f64, mu: f64, mu_s: f64, nu: f64, d: f64, bottom: f64, sun_angular_radius: f64) -> Vec<f64> {
    let mut cuts = vec![0.0, (-r * mu).clamp(0.0, d), d];
    for alpha in [sun_angular_radius, -sun_angular_radius] {
        if let Some((a, b)) = shadow_cone_interval(r, mu, mu_s, nu, bottom, d, alpha) {
            cuts.extend([a, b]);
        }
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    cuts
}

/// The nodes (t, weight) of the view ray [0, d], `rule` being [`gauss_legendre`]'s output,
/// on each piece between consecutive `cuts` except those inside `skip` (the single-scattering
/// bake's umbra: no node there sees any of the sun; the WGSL twin steps over the same pieces).
pub fn view_ray_nodes(cuts: &[f64], t_low: f64, rule: &[(f64, f64)], skip: Option<(f64, f64)>) -> Vec<(f64, f64)> {
    let mut nodes = Vec::with_capacity(rule.len() * (cuts.len().max(1) - 1));
    for piece in cuts.windows(2) {
        let (a, b) = (piece[0], piece[1]);
        let length = b - a;
        if length <= 0.0 || skip.is_some_and(|(lo, hi)| a >= lo && b <= hi) {
            continue;
        }
        for &(x, w) in rule {
            let t = if b <= t_low { b - length * x * x } else { a + length * x * x };
            nodes.push((t, w * 2.0 * length * x));
        }
    }
    nodes
}

/// Intervals per side of the lowest point of a [`ViewProfile`] (the WGSL override
/// `VIEW_PROFILE_INTERVALS` of `runtime/shaders/bake_inscatter.wgsl` is set from it; even).
pub const VIEW_PROFILE_INTERVALS: usize = 256;

/// The optical depth (per channel, dimensionless) from the viewer to distance t along one view
/// ray of the inscatter table, integrated once per ray for all its sun texels: samples at
/// t = t* − t*·x² before the ray's lowest point t* and t = t* + (d − t*)·x² after it, for
/// x = k / [`VIEW_PROFILE_INTERVALS`], the extinction integrated along the ray by Simpson's
/// rule over them (at odd samples its one-interval form Δx/12·(5f₀ + 8f₁ − f₂)), from the
/// viewer to t* and on to d; between samples linear in x (the nodes of [`view_ray_nodes`]
/// crowd toward t* the same way). The WGSL twin is `bake_view_profile` /
/// `view_optical_depth` in `runtime/shaders/bake_inscatter.wgsl`.
pub struct ViewProfile {
    /// The ray's length, at least `MIN_RAY_LENGTH` (m).
    pub d: f64,
    /// The ray's lowest point t* (m), clamped to [0, d].
    pub t_low: f64,
    /// Samples before t* (index k at x = k/n) and after it.
    sides: [Vec<[f64; 3]>; 2],
}

impl ViewProfile {
    /// The profile of the ray (r, μ) of length `ray_length` (m) in `atmosphere`.
    pub fn new(atmosphere: &skylut::Atmosphere, r: f64, mu: f64, ray_length: f64) -> ViewProfile {
        use skylut::geometry::altitude_along_ray;
        let bottom = atmosphere.bottom_radius;
        let d = ray_length.max(skylut::normalization::MIN_RAY_LENGTH);
        let t_low = (-r * mu).clamp(0.0, d);
        let n = VIEW_PROFILE_INTERVALS;
        let dx = 1.0 / n as f64;
        // dτ/dx at sample k of a side (t = t* ∓ L·x², dt/dx = 2L·x).
        let extinction_dx = |side: usize, k: usize| -> [f64; 3] {
            let x = k as f64 * dx;
            let (length, t) = if side == 0 { (t_low, t_low - t_low * x * x) } else { (d - t_low, t_low + (d - t_low) * x * x) };
            let e = atmosphere.extinction_at(altitude_along_ray(r, mu, t, bottom).max(0.0));
            e.map(|v| v * 2.0 * length * x)
        };
        let mut sides = [vec![[0.0; 3]; n + 1], vec![[0.0; 3]; n + 1]];
        let mut tau = [0.0; 3];
        for (side, samples) in sides.iter_mut().enumerate() {
            // Sample j of the walk is k = n − j on side 0 (walked from the viewer), k = j on side 1.
            let k = |j: usize| if side == 0 { n - j } else { j };
            samples[k(0)] = tau;
            let mut f0 = extinction_dx(side, k(0));
            for j in (1..n).step_by(2) {
                let (f1, f2) = (extinction_dx(side, k(j)), extinction_dx(side, k(j + 1)));
                samples[k(j)] = std::array::from_fn(|c| tau[c] + dx / 12.0 * (5.0 * f0[c] + 8.0 * f1[c] - f2[c]));
                tau = std::array::from_fn(|c| tau[c] + dx / 3.0 * (f0[c] + 4.0 * f1[c] + f2[c]));
                samples[k(j + 1)] = tau;
                f0 = f2;
            }
        }
        ViewProfile { d, t_low, sides }
    }

    /// The optical depth from the viewer to distance t (m) along the ray.
    pub fn optical_depth(&self, t: f64) -> [f64; 3] {
        let (side, s) = if t < self.t_low {
            (0, (self.t_low - t) / self.t_low)
        } else if self.d > self.t_low {
            (1, (t - self.t_low) / (self.d - self.t_low))
        } else {
            (1, 0.0)
        };
        let n = VIEW_PROFILE_INTERVALS;
        let x = s.clamp(0.0, 1.0).sqrt() * n as f64;
        let i = (x as usize).min(n - 1);
        let f = x - i as f64;
        let (a, b) = (self.sides[side][i], self.sides[side][i + 1]);
        std::array::from_fn(|c| a[c] + f * (b[c] - a[c]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_is_exact_for_degree_2n_minus_1() {
        for n in [1u32, 4, 8, 12, 16, 32] {
            let rule = gauss_legendre(n);
            assert_eq!(rule.len(), n as usize);
            for degree in 0..(2 * n) {
                let integral: f64 = rule.iter().map(|(x, w)| w * x.powi(degree as i32)).sum();
                let exact = 1.0 / (degree as f64 + 1.0);
                assert!((integral - exact).abs() < 1e-12, "n {n} degree {degree}: {integral} vs {exact}");
            }
        }
    }

    #[test]
    fn view_profile_is_the_optical_depth_along_the_ray() {
        use skylut::geometry::{distance_to_bottom, distance_to_top, ray_hits_ground};
        let a = skylut::Atmosphere::earth();
        let bottom = a.bottom_radius;
        let mut worst = 0.0f64;
        // (height m, μ): straight up, a limb ray from 80 km, a grazing ray 1 m up, a ground
        // ray 2 km up, straight down from the top.
        for (h, mu) in [(0.0, 1.0), (80_000.0, -0.155), (1.0, -0.0001), (2_000.0, -0.03), (100_000.0, -1.0)] {
            let r = bottom + h;
            let d = if ray_hits_ground(r, mu, bottom) { distance_to_bottom(r, mu, bottom) } else { distance_to_top(r, mu, a.top_radius) };
            let profile = ViewProfile::new(&a, r, mu, d);
            for f in [0.0, 0.01, 0.3, 0.5, 0.77, 0.999, 1.0] {
                let t = f * d;
                let want = crate::reference::optical_depth(&a, r, mu, t, 4096);
                let got = profile.optical_depth(t);
                for c in 0..3 {
                    // What the bake needs is τ's absolute error (e^{−τ} is off by that much,
                    // relative). Simpson over 256 intervals per side is converged to ~10⁻⁸ of
                    // τ; linear interpolation in x between samples 1/256 apart is off by at
                    // most (1/256)²/8·max|τ''(x)|, with τ'' ≈ 2L·β(h*) at the ray's lowest
                    // point (L its length there): ≤ ~120 for the 1 m grazing ray (1 100 km
                    // through sea-level air, blue), so 2.3·10⁻⁴.
                    let e = (got[c] - want[c]).abs();
                    worst = worst.max(e);
                    assert!(e < 2.5e-4 + 1e-7 * want[c], "h {h} μ {mu} t {t}: profile {got:?} vs reference {want:?}");
                }
            }
        }
        println!("view profile vs reference: worst {worst:.2e}");
    }

    #[test]
    fn no_point_of_the_umbra_sees_the_sun() {
        // The bake skips the umbra's pieces, so the sun disk's visible fraction
        // (`sun_visible_fraction`, a smoothstep in μs about the local horizon) must vanish
        // inside the cone (`shadow_cone_interval`, a different closed form of the same
        // shadow). Anything left there must stay far below the half-float storage's 5·10⁻⁴
        // relative step: 10⁻⁶ of the full sun.
        use skylut::geometry::{radius_along_ray, sun_mu_along_ray, sun_visible_fraction};
        let (bottom, alpha) = (6_360_000.0, 0.004675);
        let (mut worst, mut umbras) = (0.0f64, 0);
        for i in 0..4000 {
            let f = |k: u32| ((i as f64 + 0.5) * (0.618_033_988_75 * k as f64 + 0.1)).fract();
            let r = bottom + 100_000.0 * f(1) * f(1);
            let mu = 2.0 * f(2) - 1.0;
            let mu_s = -0.25 * f(3);
            let nu_max = ((1.0 - mu * mu) * (1.0 - mu_s * mu_s)).sqrt();
            let nu = mu * mu_s + nu_max * (2.0 * f(4) - 1.0);
            let d = if skylut::geometry::ray_hits_ground(r, mu, bottom) {
                skylut::geometry::distance_to_bottom(r, mu, bottom)
            } else {
                skylut::geometry::distance_to_top(r, mu, bottom + 100_000.0)
            };
            if let Some((lo, hi)) = shadow_cone_interval(r, mu, mu_s, nu, bottom, d, alpha) {
                umbras += 1;
                for k in 0..=64 {
                    let t = lo + (hi - lo) * k as f64 / 64.0;
                    let r_t = radius_along_ray(r, mu, t).max(bottom);
                    worst = worst.max(sun_visible_fraction(r_t, sun_mu_along_ray(r, mu_s, nu, t, r_t), bottom, alpha));
                }
            }
        }
        println!("umbra: {umbras} rays, largest visible fraction {worst:.2e}");
        assert!(umbras > 1000, "{umbras} rays met the umbra");
        assert!(worst < 1e-6, "a point of the umbra sees {worst} of the sun");
    }

    #[test]
    fn nodes_integrate_the_ray_length_and_stay_on_it() {
        let rule = gauss_legendre(12);
        let mut umbras = 0;
        for (r, mu, mu_s, nu, d) in [
            (6_360_010.0, 0.01, -0.02, -0.9, 1_100_000.0),
            (6_400_000.0, -0.2, 0.5, 0.1, 300_000.0),
            (6_360_000.0, 1.0, 0.2, 0.2, 100_000.0),
        ] {
            let cuts = view_ray_cuts(r, mu, mu_s, nu, d, 6_360_000.0, 0.004675);
            let t_low = (-r * mu).clamp(0.0, d);
            let nodes = view_ray_nodes(&cuts, t_low, &rule, None);
            let length: f64 = nodes.iter().map(|n| n.1).sum();
            assert!((length / d - 1.0).abs() < 1e-12, "{length} vs {d}");
            assert!(nodes.iter().all(|&(t, w)| t > 0.0 && t < d && w > 0.0));
            // Skipping the umbra removes exactly its length and leaves no node inside it.
            let umbra = shadow_cone_interval(r, mu, mu_s, nu, 6_360_000.0, d, 0.004675);
            let lit = view_ray_nodes(&cuts, t_low, &rule, umbra);
            let (lo, hi) = umbra.unwrap_or((0.0, 0.0));
            let lit_length: f64 = lit.iter().map(|n| n.1).sum();
            assert!((lit_length / (d - (hi - lo)) - 1.0).abs() < 1e-12, "{lit_length} vs {d} minus the umbra [{lo}, {hi}]");
            assert!(lit.iter().all(|&(t, _)| t <= lo || t >= hi));
            umbras += usize::from(umbra.is_some());
        }
        assert!(umbras > 0, "no case meets the umbra");
    }
}
