//! The CPU twin of the sky render pass ([`render_cpu`], [`view_radiance`]): the same pixels
//! as `skylut::render::render_to_image`, through the CPU API [`Sky`] (f64 inside). Part of the
//! CPU core: no GPU needed.

use crate::geometry::{distance_to_bottom, ray_hits_ground};
use crate::sky::Sky;
use crate::view::{pixel_direction, SkyView};
use glam::{DVec3, Vec3};

pub use crate::sun_disk::{limb_darkening, LIMB_DARKENING_U};

/// Everything seen along one view ray (W m⁻² sr⁻¹ nm⁻¹): sky, or lit ground, or black space,
/// plus the limb-darkened sun disk when the view is within the sun's angular radius and the ray
/// misses the ground. The CPU twin of `sky_view_radiance` in sky.wgsl.
pub fn view_radiance(sky: &Sky, height: f32, view: Vec3, sun: Vec3) -> Vec3 {
    let a = sky.atmosphere();
    let view = view.normalize_or(Vec3::Z);
    let sun = sun.normalize_or(Vec3::Z);
    let sample = sky.sample(height, view, sun, None);
    let mut radiance = DVec3::from_array(sample.radiance);
    let hits_ground = sky.view_hits_ground(height, view);
    if hits_ground {
        // The ground point: the (entered) ray's end. Sky::enter's geometry, in f64.
        let (bottom, top) = (a.bottom_radius, a.top_radius);
        let (v, s) = (view.as_dvec3().normalize(), sun.as_dvec3().normalize());
        let nu = v.dot(s).clamp(-1.0, 1.0);
        let mut r = bottom + (height as f64).max(0.0);
        let (mut mu, mut mu_s) = (v.z, s.z);
        if r > top {
            let disc = (r * mu) * (r * mu) - (r - top) * (r + top);
            let root = disc.max(0.0).sqrt();
            let t = (-r * mu - root).max(0.0);
            mu_s = ((r * mu_s + t * nu) / top).clamp(-1.0, 1.0);
            mu = ((r * mu + t) / top).clamp(-1.0, 1.0);
            r = top;
        }
        if ray_hits_ground(r, mu, bottom) {
            let d = distance_to_bottom(r, mu, bottom);
            let mu_s_ground = ((r * mu_s + d * nu) / bottom).clamp(-1.0, 1.0);
            // Lambertian ground lit by the sun and by the sky light (sky_ground_radiance's twin).
            let sky_light = sky.luts().sky_irradiance(bottom, mu_s_ground);
            let tau = sky.luts().optical_depth_to_top(bottom, mu_s_ground);
            let lit: [f64; 3] = std::array::from_fn(|c| {
                let sun = if mu_s_ground > 0.0 { a.solar_irradiance[c] * (-tau[c]).exp() * mu_s_ground } else { 0.0 };
                a.ground_albedo[c] / std::f64::consts::PI * (sun + sky_light[c]) * sample.transmittance[c]
            });
            radiance += DVec3::from_array(lit);
        }
    } else {
        radiance += sun_disk_radiance(sky, height, view, sun);
    }
    radiance.max(DVec3::ZERO).as_vec3()
}

/// The limb-darkened sun disk seen along `view` (unit) towards `sun` (unit) from `height`
/// (W m⁻² sr⁻¹ nm⁻¹; 0 outside the disk). The caller checks that the ray misses the ground.
pub fn sun_disk_radiance(sky: &Sky, height: f32, view: Vec3, sun: Vec3) -> DVec3 {
    let x = small_angle(view.as_dvec3(), sun.as_dvec3()) / sky.atmosphere().sun_angular_radius;
    if x <= 1.0 {
        sky.sun_radiance(height, sun).as_dvec3() * limb_darkening(x)
    } else {
        DVec3::ZERO
    }
}

/// Angle between two unit vectors, accurate for small angles: 2·asin(|a − b|/2).
fn small_angle(a: DVec3, b: DVec3) -> f64 {
    2.0 * (0.5 * (a - b).length()).clamp(0.0, 1.0).asin()
}

/// The CPU twin of [`render_to_image`]: the same pixels, through the CPU API ([`Sky`], f64
/// inside), for comparing GPU and CPU images.
pub fn render_cpu(sky: &Sky, view: &SkyView) -> Vec<[f32; 4]> {
    let sun = view.sun_direction.normalize_or(Vec3::Z);
    let mut out = Vec::with_capacity((view.width * view.height) as usize);
    for y in 0..view.height {
        for x in 0..view.width {
            out.push(match pixel_direction(view, x, y) {
                None => [0.0; 4],
                Some(dir) => {
                    let l = view_radiance(sky, view.height_m, dir, sun) * view.exposure;
                    [l.x, l.y, l.z, 1.0]
                }
            });
        }
    }
    out
}
