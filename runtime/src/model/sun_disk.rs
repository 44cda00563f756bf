//! The sun disk: the one Rust home of the visible fraction of the disk above the horizon and
//! of its limb darkening. Twin of `runtime/shaders/sun_disk.wgsl` (`sun_disk_visible_fraction`,
//! `sun_disk_limb_darkening`, `SUN_DISK_LIMB_U`).

use crate::geometry::horizon_mu;

/// Fraction of the sun disk (angular radius `sun_angular_radius`, rad) above the horizon at
/// radius `r` for a sun at zenith cosine `mu_s`: Bruneton's approximation, a smoothstep of μs
/// over ±(bottom/r)·α around the horizon cosine there.
pub fn sun_visible_fraction(r: f64, mu_s: f64, bottom: f64, sun_angular_radius: f64) -> f64 {
    let half_width = (bottom / r).min(1.0) * sun_angular_radius;
    let x = ((mu_s - horizon_mu(r, bottom) + half_width) / (2.0 * half_width)).clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// Linear limb-darkening coefficient of the sun disk: I(μ)/I(1) = 1 − u(1 − μ).
pub const LIMB_DARKENING_U: f64 = 0.6;

/// Limb darkening normalized to mean 1 over the disk, at `x` = angular distance from the
/// disk centre / angular radius (0 outside): (1 − u(1 − μ)) / (1 − u/3), μ = √(1 − x²).
pub fn limb_darkening(x: f64) -> f64 {
    if x > 1.0 {
        return 0.0;
    }
    let mu = (1.0 - x * x).max(0.0).sqrt();
    (1.0 - LIMB_DARKENING_U * (1.0 - mu)) / (1.0 - LIMB_DARKENING_U / 3.0)
}

