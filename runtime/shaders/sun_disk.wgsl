// The sun disk: the one WGSL home of the visible fraction of the disk above the horizon and
// of its limb darkening. Twin of runtime/src/model/sun_disk.rs. Needs geometry.wgsl.

// Linear limb-darkening coefficient: I(μ)/I(1) = 1 − u(1 − μ).
const SUN_DISK_LIMB_U: f32 = 0.6;

// Fraction of the sun disk (angular radius `angular_radius`, rad) above the horizon at radius
// r, altitude h = r − bottom (given separately: f32 cannot hold it inside r), for a sun at
// zenith cosine mu_s: Bruneton's smoothstep of μs over ±(bottom/r)·α around the horizon cosine.
fn sun_disk_visible_fraction(r: f32, h: f32, mu_s: f32, bottom: f32, angular_radius: f32) -> f32 {
    let half_width = min(bottom / r, 1.0) * angular_radius;
    let x = clamp((mu_s - horizon_mu_at_altitude(h, bottom) + half_width) / (2.0 * half_width), 0.0, 1.0);
    return x * x * (3.0 - 2.0 * x);
}

// Limb darkening normalized to mean 1 over the disk at x = angular distance from the centre /
// angular radius (0 outside): (1 − u(1 − μ)) / (1 − u/3), μ = √(1 − x²).
fn sun_disk_limb_darkening(x: f32) -> f32 {
    if (x > 1.0) {
        return 0.0;
    }
    let mu = sqrt(max(1.0 - x * x, 0.0));
    return (1.0 - SUN_DISK_LIMB_U * (1.0 - mu)) / (1.0 - SUN_DISK_LIMB_U / 3.0);
}
