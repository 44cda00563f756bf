//! Aerial perspective from a froxel volume (Hillaire 2020's "camera volume"): once per frame a
//! small 3D table over the view's image and its distances — for each of `size[0] × size[1]`
//! view rays spread over the image and each of `size[2]` distances along them, the
//! transmittance and the phase-free Rayleigh and Mie inscatter of the segment from the viewer
//! — is filled by marching the rays once ([`FroxelVolume::new`], the CPU twin of the compute
//! pass `fill_froxels` of `runtime/shaders/aerial_froxel_pass.wgsl`; the march is
//! `runtime/shaders/aerial_froxel.wgsl`'s), and each pixel then costs three trilinear fetches
//! and its own phase functions ([`FroxelVolume::aerial_perspective`]; on the GPU
//! [`crate::aerial_gpu::AerialRenderer::with_froxels`]). Beside the per-pixel
//! [`crate::AerialMode`]s; `docs/AERIAL.md` has its measured error and cost.
//!
//! **Layout.** Column (i, j) is the view ray through the image point
//! (i/(w − 1)·width, j/(h − 1)·height) (pixels, from the top left; [`crate::view::image_direction`]),
//! so the outer columns lie on the image's edges and every pixel centre falls between four
//! columns. Slice k lies at distance `max_distance_m`·(k/(d − 1))² from the viewer (slice 0 at
//! distance 0 holds T = 1, L = 0 exactly; slices crowd near the viewer where the segment changes
//! fastest relative to its value). A pixel at distance S interpolates linearly in S between the
//! two slices around it (the trilinear fetch at a depth coordinate computed from S), bilinearly
//! between the columns; beyond `max_distance_m` it gets the last slice (the volume's reach is a
//! choice of the application: its far plane for aerial perspective).
//!
//! **March.** Per column, from the viewer (moved to where the ray enters the atmosphere if it is
//! above the top: [`crate::sky::atmosphere_entry`]), [`FROXEL_STEPS_PER_SLICE`] equal segments
//! per slice interval, each with the extinction and scattering at its midpoint, the sunlight
//! there ([`crate::aerial::sun_irradiance`]: the optical-depth table along the sun's ray, times
//! the visible fraction of the disk) and the analytic integral of the attenuation over the
//! segment, as the sky-view march does. Past the ground a ray goes on through air of the
//! ground's density (a smooth continuation for the interpolation: a scene point lies on or
//! before the ground); past the top of the atmosphere there is no air. With a
//! multiple-scattering table, each slice adds the segment's multiple scattering as the `lut`
//! mode does ([`crate::multiple::multiple_segment`] of the table's ratios at the viewer and at
//! the slice's point, the point clamped to the ground), divided by the Rayleigh phase of the
//! column's ray into the Rayleigh part (so the pixel's P_R(ν)·rayleigh restores it).
//!
//! **Texels** are rounded to f16 as the GPU's rgba16float volume (filterable: hardware
//! trilinear) stores them: a 3D texture `3·size[0] × size[1] × size[2]`, each row the Rayleigh
//! part, then the Mie part, then the transmittance.

use crate::aerial::{sun_irradiance, AerialPerspective};
use crate::geometry::{distance_to_bottom, distance_to_top, radius_along_ray, ray_hits_ground, sun_mu_along_ray};
use crate::lut::Luts;
use crate::phase::{mie_phase, rayleigh_phase};
use crate::sky::atmosphere_entry;
use crate::view::{image_direction, SkyView};
use glam::{DVec3, Vec3};

/// Size and reach of a froxel volume.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FroxelConfig {
    /// Columns across the image (x, y) and distance slices (z); each at least 2.
    pub size: [u32; 3],
    /// Distance of the last slice from the viewer (m; finite, > 0).
    pub max_distance_m: f32,
}

impl Default for FroxelConfig {
    /// 32 × 32 columns, 32 slices up to 32 km (Hillaire 2020's 32³ over 32 km).
    fn default() -> Self {
        FroxelConfig { size: [32, 32, 32], max_distance_m: 32_000.0 }
    }
}

impl FroxelConfig {
    /// Checks the sizes (each in 2..=`max_dimension`, the x side three parts wide) and the
    /// distance, naming the bad value.
    pub fn validate(&self, max_dimension: u32) -> Result<(), String> {
        let [w, h, d] = self.size;
        if w < 2 || h < 2 || d < 2 || 3 * w as u64 > max_dimension as u64 || h > max_dimension || d > max_dimension {
            return Err(format!("froxel size {:?}: each side must be at least 2, 3·x, y and z at most {max_dimension}", self.size));
        }
        if !(self.max_distance_m.is_finite() && self.max_distance_m > 0.0) {
            return Err(format!("froxel max_distance_m = {}: must be finite and > 0", self.max_distance_m));
        }
        Ok(())
    }

    /// Distance of slice `k` from the viewer (m): max_distance·(k/(d − 1))².
    pub fn slice_distance(&self, k: u32) -> f64 {
        let x = k as f64 / (self.size[2] - 1) as f64;
        self.max_distance_m as f64 * x * x
    }

    /// The two slices around distance `s` (m) and the weight of the second, linear in s
    /// (s ≥ max_distance: the last slice, weight 1).
    pub fn slice_pair(&self, s: f64) -> (u32, f64) {
        let n = self.size[2];
        let x = (s.max(0.0) / self.max_distance_m as f64).sqrt() * (n - 1) as f64;
        let k0 = (x.floor() as u32).min(n - 2);
        let (d0, d1) = (self.slice_distance(k0), self.slice_distance(k0 + 1));
        (k0, ((s - d0) / (d1 - d0)).clamp(0.0, 1.0))
    }
}

/// Equal march segments per slice interval (the default volume's last interval, 2 km, in 1 km
/// segments). Measured against the float64 reference (`tests/tests/aerial_froxel.rs`, ground
/// viewer by day): L_in RMS 9.61·10⁻⁴ with 1 segment, 9.41·10⁻⁴ with 2, 9.38·10⁻⁴ with 4, the
/// maxima and T unchanged — the interpolation between slices and columns dominates.
pub const FROXEL_STEPS_PER_SLICE: u32 = 2;

/// One froxel's parts: phase-free Rayleigh (+ multiple / P_R) and Mie inscatter
/// (W m⁻² sr⁻¹ nm⁻¹ per unit phase), transmittance.
type Froxel = [[f64; 3]; 3];

const NONE: Froxel = [[0.0; 3], [0.0; 3], [1.0; 3]];

/// The march of one column: viewer at `height_m` (m), unit `view` and `sun`, every slice of
/// `config` (the module doc's march). The CPU twin of `froxel_march` in aerial_froxel.wgsl.
pub fn froxel_column(luts: &Luts, height_m: f64, view: DVec3, sun: DVec3, config: &FroxelConfig) -> Vec<Froxel> {
    let a = &luts.atmosphere;
    let n = config.size[2] as usize;
    let mut out = vec![NONE; n];
    let Some(e) = atmosphere_entry(a, height_m, view, sun) else { return out };
    let bottom = a.bottom_radius;
    let r = bottom + e.height;
    let hits_ground = ray_hits_ground(r, e.mu, bottom);
    // Past the top there is no air (a ray that hits the ground never leaves).
    let exit = if hits_ground { f64::INFINITY } else { distance_to_top(r, e.mu, a.top_radius) };
    let ground = if hits_ground { distance_to_bottom(r, e.mu, bottom) } else { f64::INFINITY };
    let phase_r = rayleigh_phase(e.nu);
    let ratio_x = luts.multiple.as_ref().map(|_| luts.multiple_ratio(r, e.mu, e.mu_s, e.nu, hits_ground));
    let (mut rayleigh, mut mie, mut transmittance) = ([0.0f64; 3], [0.0f64; 3], [1.0f64; 3]);
    let mut t = 0.0f64; // distance marched from the entry
    for k in 1..n {
        let end = (config.slice_distance(k as u32) - e.advanced).max(0.0).min(exit);
        let dt = (end - t) / FROXEL_STEPS_PER_SLICE as f64;
        if dt > 0.0 {
            for s in 0..FROXEL_STEPS_PER_SLICE {
                let t_mid = t + (s as f64 + 0.5) * dt;
                let r_t = radius_along_ray(r, e.mu, t_mid).max(bottom);
                let h = r_t - bottom;
                let extinction = a.extinction_at(h);
                let (beta_r, beta_m) = (a.rayleigh_scattering_at(h), a.mie_scattering_at(h));
                let sunlight = sun_irradiance(luts, r_t, sun_mu_along_ray(r, e.mu_s, e.nu, t_mid, r_t).clamp(-1.0, 1.0));
                for c in 0..3 {
                    let step = (-extinction[c] * dt).exp();
                    let integral = if extinction[c] > 0.0 { (1.0 - step) / extinction[c] } else { dt };
                    let weight = transmittance[c] * sunlight[c] * integral;
                    rayleigh[c] += weight * beta_r[c];
                    mie[c] += weight * beta_m[c];
                    transmittance[c] *= step;
                }
            }
            t = end;
        }
        let mut froxel = [rayleigh, mie, transmittance];
        if let Some(ratio_x) = ratio_x {
            if t > 0.0 {
                // The segment's multiple scattering, its end clamped to the ground.
                let d = t.min(ground);
                let r_p = radius_along_ray(r, e.mu, d).clamp(bottom, a.top_radius);
                let mu_p = ((r * e.mu + d) / r_p).clamp(-1.0, 1.0);
                let mu_s_p = sun_mu_along_ray(r, e.mu_s, e.nu, d, r_p).clamp(-1.0, 1.0);
                let whole = d >= exit.min(ground) * (1.0 - 1e-9);
                let (ratio_p, tau_p) = if whole {
                    ([0.0; 3], [0.0; 3])
                } else {
                    (luts.multiple_ratio(r_p, mu_p, mu_s_p, e.nu, hits_ground), luts.whole_ray_optical_depth(r_p, mu_p, hits_ground))
                };
                let multiple = crate::multiple::multiple_segment(ratio_x, ratio_p, transmittance, tau_p);
                for c in 0..3 {
                    froxel[0][c] += multiple[c] / phase_r;
                }
            }
        }
        out[k] = froxel;
    }
    out
}

/// `v` rounded to the nearest f16, as an rgba16float texel stores it.
fn half_texel(v: f64) -> f32 {
    half::f16::from_f64(v).to_f32()
}

/// A froxel volume for one view (its image, camera, viewer height and sun) and one
/// [`FroxelConfig`]: the CPU twin of the GPU volume, texels f16-rounded.
#[derive(Clone, Debug)]
pub struct FroxelVolume {
    config: FroxelConfig,
    view: SkyView,
    /// x-major rows of 3·w texels (Rayleigh, Mie, transmittance parts), then y, then z.
    texels: Vec<[f32; 3]>,
}

impl FroxelVolume {
    /// Fills the volume of `config` for `view` over the tables `luts`. A config that fails
    /// [`FroxelConfig::validate`] (at the WebGPU default 3D limit, 2048) or a view that fails
    /// [`SkyView::validate`] is an error naming the bad value.
    pub fn new(luts: &Luts, view: &SkyView, config: FroxelConfig) -> Result<FroxelVolume, String> {
        config.validate(2048)?;
        view.validate().map_err(|e| e.to_string())?;
        let [w, h, d] = config.size;
        let sun = view.sun_direction.normalize_or(Vec3::Z).as_dvec3();
        let mut texels = vec![[1.0f32; 3]; (3 * w * h * d) as usize];
        for j in 0..h {
            for i in 0..w {
                let (px, py) = (i as f32 / (w - 1) as f32 * view.width as f32, j as f32 / (h - 1) as f32 * view.height as f32);
                let column = match image_direction(view, px, py) {
                    Some(dir) => froxel_column(luts, view.height_m as f64, dir.as_dvec3().normalize(), sun, &config),
                    None => vec![NONE; d as usize],
                };
                for (k, froxel) in column.iter().enumerate() {
                    for part in 0..3 {
                        texels[Self::index(&config, part * w + i, j, k as u32)] = froxel[part as usize].map(half_texel);
                    }
                }
            }
        }
        Ok(FroxelVolume { config, view: *view, texels })
    }

    fn index(config: &FroxelConfig, x: u32, y: u32, z: u32) -> usize {
        let [w, h, _] = config.size;
        ((z * h + y) * 3 * w + x) as usize
    }

    /// The config it was filled for.
    pub fn config(&self) -> FroxelConfig {
        self.config
    }

    /// The texels: x fastest over `3·size[0]` (Rayleigh, Mie, transmittance parts), then y,
    /// then z.
    pub fn texels(&self) -> &[[f32; 3]] {
        &self.texels
    }

    /// The segment of pixel (x, y)'s view ray up to `distance` m (along the ray, from the
    /// viewer): trilinear in the volume (the twin of `froxel_lookup`), the phases of the
    /// pixel's own ν. `None` where the GPU pass keeps the colour: distance ≤ 0, NaN or ≥ 10³⁰
    /// (sky), or a pixel outside the fisheye circle.
    pub fn aerial_perspective(&self, luts: &Luts, x: u32, y: u32, distance: f32) -> Option<AerialPerspective> {
        if !(distance < crate::aerial::SKY_DISTANCE && distance > 0.0) {
            return None;
        }
        let view = &self.view;
        let dir = crate::view::pixel_direction(view, x, y)?.as_dvec3().normalize();
        let sun = view.sun_direction.normalize_or(Vec3::Z).as_dvec3();
        let [w, h, _] = self.config.size;
        let pair = |p: f64, n: u32| {
            let c = (p * (n - 1) as f64).clamp(0.0, (n - 1) as f64);
            let i0 = (c.floor() as u32).min(n - 2);
            (i0, c - i0 as f64)
        };
        let (i0, fx) = pair((x as f64 + 0.5) / view.width as f64, w);
        let (j0, fy) = pair((y as f64 + 0.5) / view.height as f64, h);
        let (k0, fz) = self.config.slice_pair(distance as f64);
        let part = |p: u32| {
            let mut sum = DVec3::ZERO;
            for corner in 0..8u32 {
                let (di, dj, dk) = (corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
                let weight = (if di == 1 { fx } else { 1.0 - fx }) * (if dj == 1 { fy } else { 1.0 - fy }) * (if dk == 1 { fz } else { 1.0 - fz });
                let texel = self.texels[Self::index(&self.config, p * w + i0 + di, j0 + dj, k0 + dk)];
                sum += weight * DVec3::from_array(texel.map(|v| v as f64));
            }
            sum
        };
        let a = &luts.atmosphere;
        let nu = dir.dot(sun).clamp(-1.0, 1.0);
        let inscatter = part(0) * rayleigh_phase(nu) + part(1) * mie_phase(a.mie_phase, a.mie_g, nu);
        Some(AerialPerspective { transmittance: part(2).clamp(DVec3::ZERO, DVec3::ONE).to_array(), inscatter: inscatter.max(DVec3::ZERO).to_array() })
    }
}

/// The CPU twin of the froxel mode of [`crate::aerial_gpu::AerialRenderer::apply_to_image`]:
/// the volume for `view`, then per pixel T·colour + L_in·exposure (colour kept where
/// [`FroxelVolume::aerial_perspective`] is `None`).
pub fn apply_cpu_froxel(luts: &Luts, config: FroxelConfig, view: &SkyView, colour: &[[f32; 4]], distance: &[f32]) -> Result<Vec<[f32; 4]>, String> {
    let volume = FroxelVolume::new(luts, view, config)?;
    let mut out = Vec::with_capacity(colour.len());
    for y in 0..view.height {
        for x in 0..view.width {
            let i = (y * view.width + x) as usize;
            let c = colour[i];
            out.push(match volume.aerial_perspective(luts, x, y, distance[i]) {
                None => c,
                Some(ap) => {
                    let e = view.exposure as f64;
                    let rgb: [f64; 3] = std::array::from_fn(|k| ap.transmittance[k] * c[k] as f64 + ap.inscatter[k] * e);
                    [rgb[0] as f32, rgb[1] as f32, rgb[2] as f32, c[3]]
                }
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slices_pair_linearly_in_distance() {
        let c = FroxelConfig::default();
        assert_eq!(c.slice_distance(0), 0.0);
        assert_eq!(c.slice_distance(31), 32_000.0);
        assert_eq!(c.slice_pair(0.0), (0, 0.0));
        let (k, f) = c.slice_pair(c.slice_distance(5));
        assert!((k == 5 && f.abs() < 1e-12) || (k == 4 && (f - 1.0).abs() < 1e-12), "{k} {f}");
        let mid = 0.5 * (c.slice_distance(7) + c.slice_distance(8));
        let (k, f) = c.slice_pair(mid);
        assert!(k == 7 && (f - 0.5).abs() < 1e-12, "{k} {f}");
        assert_eq!(c.slice_pair(1e9), (30, 1.0));
        assert!(FroxelConfig { size: [1, 32, 32], ..c }.validate(2048).unwrap_err().contains("[1, 32, 32]"));
        assert!(FroxelConfig { max_distance_m: f32::NAN, ..c }.validate(2048).unwrap_err().contains("NaN"));
    }
}
