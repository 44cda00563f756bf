//! Ray geometry on a spherical planet, in the (r, μ) form Bruneton 2017 uses: a ray starts at
//! distance `r` (m) from the planet centre with zenith cosine `mu`.
//!
//! The discriminants are written as `(r·μ)² − (r − R)(r + R)` instead of `r²(μ² − 1) + R²`,
//! which keeps them accurate in f32 near the horizon (no cancellation between two ~4·10¹³ m²
//! terms). The WGSL twin is `runtime/shaders/geometry.wgsl`.

/// Distance (m) from a point at radius `r` along zenith cosine `mu` to the sphere of radius
/// `top` (the top of the atmosphere), or 0 when the ray never reaches it.
pub fn distance_to_top(r: f64, mu: f64, top: f64) -> f64 {
    let discriminant = (r * mu) * (r * mu) + (top - r) * (top + r);
    if discriminant < 0.0 {
        return 0.0;
    }
    (-r * mu + discriminant.sqrt()).max(0.0)
}

/// Distance (m) from a point at radius `r` along zenith cosine `mu` to the ground sphere of
/// radius `bottom`; only meaningful when [`ray_hits_ground`] is true.
/// Written as (r − R)(r + R)/(−rμ + √disc), the conjugate of −rμ − √disc, which does not
/// cancel for short ground rays (the WGSL twin needs that in f32).
pub fn distance_to_bottom(r: f64, mu: f64, bottom: f64) -> f64 {
    if mu >= 0.0 {
        return 0.0;
    }
    let discriminant = (r * mu) * (r * mu) - (r - bottom) * (r + bottom);
    ((r - bottom) * (r + bottom) / (-r * mu + discriminant.max(0.0).sqrt())).max(0.0)
}

/// Whether the ray (r, μ) meets the ground sphere of radius `bottom` (r ≥ bottom).
pub fn ray_hits_ground(r: f64, mu: f64, bottom: f64) -> bool {
    mu < 0.0 && (r * mu) * (r * mu) - (r - bottom) * (r + bottom) >= 0.0
}

/// Zenith cosine of the geometric horizon seen from radius `r`: −√(1 − (bottom/r)²).
pub fn horizon_mu(r: f64, bottom: f64) -> f64 {
    -((r - bottom) * (r + bottom)).max(0.0).sqrt() / r
}

/// The sun disk's visible fraction lives with the disk's other formula in [`crate::sun_disk`].
pub use crate::sun_disk::sun_visible_fraction;

/// [`horizon_mu`] from the altitude `h` (m) above the ground: −√(h(2R + h))/(R + h), the form
/// the f32 shaders use (r − R would lose half a metre there).
pub fn horizon_mu_at_altitude(h: f64, bottom: f64) -> f64 {
    let h = h.max(0.0);
    -(h * (2.0 * bottom + h)).sqrt() / (bottom + h)
}

/// Altitude (m) above a planet of radius `bottom` of the point at distance `t` along the ray
/// (r, μ), written to stay accurate when `t` and the altitude are small against `r`.
pub fn altitude_along_ray(r: f64, mu: f64, t: f64, bottom: f64) -> f64 {
    let h0 = r - bottom;
    let rt = radius_along_ray(r, mu, t);
    // r_t² − R² = h0(2R + h0) + t(t + 2rμ), divided by r_t + R.
    (h0 * (2.0 * bottom + h0) + t * (t + 2.0 * r * mu)) / (rt + bottom)
}

/// Distance (m) from the planet centre of the point at distance `t` along the ray (r, μ).
pub fn radius_along_ray(r: f64, mu: f64, t: f64) -> f64 {
    (r * r + t * (t + 2.0 * r * mu)).max(0.0).sqrt()
}

/// Zenith cosine of the view-to-sun direction geometry: the sun zenith cosine seen from the
/// point at distance `t` along the ray (r, μ), for a sun at zenith cosine `mu_s` and
/// view–sun cosine `nu` at the ray's origin.
pub fn sun_mu_along_ray(r: f64, mu_s: f64, nu: f64, t: f64, r_t: f64) -> f64 {
    if r_t <= 0.0 { mu_s } else { ((r * mu_s + t * nu) / r_t).clamp(-1.0, 1.0) }
}

/// The view–sun cosine ν for view zenith cosine `mu`, sun zenith cosine `mu_s` and
/// azimuth `azimuth` (rad) between the view and sun directions.
pub fn view_sun_cosine(mu: f64, mu_s: f64, azimuth: f64) -> f64 {
    let sin_view = (1.0 - mu * mu).max(0.0).sqrt();
    let sin_sun = (1.0 - mu_s * mu_s).max(0.0).sqrt();
    (mu * mu_s + sin_view * sin_sun * azimuth.cos()).clamp(-1.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    const R: f64 = 6_360_000.0;
    const TOP: f64 = 6_460_000.0;

    #[test]
    fn vertical_and_horizontal_distances() {
        assert!((distance_to_top(R, 1.0, TOP) - 100_000.0).abs() < 1e-6);
        assert!((distance_to_top(R, 0.0, TOP) - (TOP * TOP - R * R).sqrt()).abs() < 1e-6);
        assert!((distance_to_bottom(R + 1000.0, -1.0, R) - 1000.0).abs() < 1e-9);
        assert!(ray_hits_ground(R + 1000.0, -0.5, R));
        assert!(!ray_hits_ground(R + 1000.0, 0.0, R));
        let mu_h = horizon_mu(R + 1000.0, R);
        assert!(ray_hits_ground(R + 1000.0, mu_h - 1e-9, R));
        assert!(!ray_hits_ground(R + 1000.0, mu_h + 1e-9, R));
        // From space looking away from the atmosphere: no intersection.
        assert_eq!(distance_to_top(TOP + 1e6, 1.0, TOP), 0.0);
    }

    #[test]
    fn altitude_matches_naive_form() {
        for &(h0, mu, t) in &[(0.0, 0.3, 5000.0), (1000.0, -0.01, 80_000.0), (50_000.0, 1.0, 10.0)] {
            let r = R + h0;
            let naive = (r * r + t * t + 2.0 * r * mu * t).sqrt() - R;
            assert!((altitude_along_ray(r, mu, t, R) - naive).abs() < 1e-6);
        }
    }
}
