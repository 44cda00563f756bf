//! A built-in synthetic scene for `skylut render --scene`: four ranges of procedural mountains
//! receding from 3 km to 80 km, so that aerial perspective is visible. Each pixel gets the
//! scene radiance L0 (W m⁻² sr⁻¹ nm⁻¹, before the atmosphere between it and the viewer) and
//! its distance along the view ray (m; +∞ where the ray sees sky).

use skylut::glam::Vec3;
use skylut::render::{pixel_direction, SkyView};
use skylut::Sky;

/// Distance (m), base height (m) and albedo of each range, nearest first.
const RANGES: [(f32, f32, [f32; 3]); 4] = [
    (3_000.0, 250.0, [0.08, 0.10, 0.06]),
    (10_000.0, 900.0, [0.10, 0.11, 0.09]),
    (30_000.0, 2_200.0, [0.12, 0.12, 0.12]),
    (80_000.0, 4_500.0, [0.30, 0.30, 0.32]),
];

/// Height (m) of range `k` at compass azimuth `azimuth` (rad): a fixed sum of sines.
fn ridge_height(k: usize, azimuth: f32) -> f32 {
    let base = RANGES[k].1;
    let phase = k as f32 * 1.7;
    let shape = 0.55
        + 0.25 * (3.0 * azimuth + phase).sin()
        + 0.15 * (7.0 * azimuth + 2.0 * phase).sin()
        + 0.05 * (19.0 * azimuth + 3.0 * phase).sin();
    base * shape
}

/// Scene radiance and distance for each pixel of `view`.
pub fn synthetic_scene(sky: &Sky, view: &SkyView) -> (Vec<[f32; 4]>, Vec<f32>) {
    let bottom = sky.atmosphere().bottom_radius as f32;
    let sun = view.sun_direction.normalize_or(Vec3::Z);
    let mut colour = vec![[0.0f32; 4]; (view.width * view.height) as usize];
    let mut depth = vec![f32::INFINITY; colour.len()];
    for y in 0..view.height {
        for x in 0..view.width {
            let Some(d) = pixel_direction(view, x, y) else { continue };
            let d = d.normalize();
            let horizontal = (d.x * d.x + d.y * d.y).sqrt();
            if horizontal < 1e-6 {
                continue;
            }
            let azimuth = d.x.atan2(d.y);
            let tan_elevation = d.z / horizontal;
            for (k, (distance, _, albedo)) in RANGES.iter().enumerate() {
                // The ridge's top seen from the viewer, with the planet's curvature drop D²/2R.
                let top = ridge_height(k, azimuth) - distance * distance / (2.0 * bottom) - view.height_m;
                if tan_elevation * distance < top {
                    let slant = distance / horizontal;
                    let point_height = (view.height_m + tan_elevation * distance).max(0.0);
                    // Lambertian slope facing the viewer, tilted 45° up.
                    let normal = (Vec3::new(-d.x, -d.y, 0.0).normalize_or(Vec3::Z) + Vec3::Z).normalize();
                    let cosine = normal.dot(sun).max(0.0);
                    let light = sky.sun_irradiance(point_height, sun) * cosine;
                    let l0 = Vec3::from_array(*albedo) * light / std::f32::consts::PI;
                    let i = (y * view.width + x) as usize;
                    colour[i] = [l0.x, l0.y, l0.z, 1.0];
                    depth[i] = slant;
                    break;
                }
            }
        }
    }
    (colour, depth)
}
