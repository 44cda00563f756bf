// Ray geometry on a spherical planet: the WGSL twin of runtime/src/model/geometry.rs. A ray starts
// at distance r (m) from the centre with zenith cosine mu. Discriminants are written as
// (r·μ)² ± (R − r)(R + r) to stay accurate in f32 near the horizon.

fn distance_to_top(r: f32, mu: f32, top: f32) -> f32 {
    let discriminant = (r * mu) * (r * mu) + (top - r) * (top + r);
    if (discriminant < 0.0) {
        return 0.0;
    }
    return max(-r * mu + sqrt(discriminant), 0.0);
}

// Written as (r − R)(r + R)/(−rμ + √disc), the conjugate of −rμ − √disc, which cancels in f32
// for short ground rays from low viewers (0.5 m on a 13 m ray seen from 10 m).
fn distance_to_bottom(r: f32, mu: f32, bottom: f32) -> f32 {
    if (mu >= 0.0) {
        return 0.0;
    }
    let discriminant = (r * mu) * (r * mu) - (r - bottom) * (r + bottom);
    return max((r - bottom) * (r + bottom) / (-r * mu + sqrt(max(discriminant, 0.0))), 0.0);
}

// The same from the ray's altitude h0 (m), given exactly (f32 cannot hold it inside r: its ulp
// there is 0.5 m): h0(2R + h0) / (−rμ + √disc), f32's relative precision for a viewer a metre
// up. For a ray that hits the ground.
fn distance_to_bottom_from(r: f32, h0: f32, mu: f32, bottom: f32) -> f32 {
    let c = h0 * (2.0 * bottom + h0);
    let q = -r * mu + sqrt(max((r * mu) * (r * mu) - c, 0.0));
    if (!(q > 0.0)) {
        return 0.0;
    }
    return max(c / q, 0.0);
}

fn ray_hits_ground(r: f32, mu: f32, bottom: f32) -> bool {
    return mu < 0.0 && (r * mu) * (r * mu) - (r - bottom) * (r + bottom) >= 0.0;
}

fn horizon_mu(r: f32, bottom: f32) -> f32 {
    return -sqrt(max((r - bottom) * (r + bottom), 0.0)) / r;
}

// The same from the altitude h (m): −√(h(2R + h))/(R + h). In f32 r − R loses half a metre,
// which near the ground is a large relative error in the horizon's dip; h keeps its digits.
fn horizon_mu_at_altitude(h: f32, bottom: f32) -> f32 {
    let h_clamped = max(h, 0.0);
    return -sqrt(h_clamped * (2.0 * bottom + h_clamped)) / (bottom + h_clamped);
}

fn radius_along_ray(r: f32, mu: f32, t: f32) -> f32 {
    return sqrt(max(r * r + t * (t + 2.0 * r * mu), 0.0));
}

// Altitude (m) of the point at distance t along the ray (r, μ), without the cancellation of
// r_t − R: (r_t² − R²) / (r_t + R) with r_t² − R² = h0(2R + h0) + t(t + 2rμ).
fn altitude_along_ray(r: f32, mu: f32, t: f32, bottom: f32) -> f32 {
    return altitude_along_ray_from(r, r - bottom, mu, t, bottom);
}

// The same with the ray's starting altitude h0 given exactly (f32 cannot hold it inside r).
fn altitude_along_ray_from(r: f32, h0: f32, mu: f32, t: f32, bottom: f32) -> f32 {
    let rt = radius_along_ray(r, mu, t);
    return (h0 * (2.0 * bottom + h0) + t * (t + 2.0 * r * mu)) / (rt + bottom);
}

fn sun_mu_along_ray(r: f32, mu_s: f32, nu: f32, t: f32, r_t: f32) -> f32 {
    if (r_t <= 0.0) {
        return mu_s;
    }
    return clamp((r * mu_s + t * nu) / r_t, -1.0, 1.0);
}
