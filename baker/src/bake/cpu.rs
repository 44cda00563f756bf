//! The CPU bake: the passes of [`crate::bake`] in float64, parallel with rayon.

use super::quadrature::{gauss_legendre, view_ray_cuts, view_ray_nodes, ViewProfile};
use super::{finish, optical_depth_luts, BakeOptions, BakeReport};
use crate::reference;
use rayon::prelude::*;
use skylut::geometry::{altitude_along_ray, distance_to_top, radius_along_ray, sun_mu_along_ray, sun_visible_fraction};
use skylut::lut::{planet_for, planet_of};
use skylut::mapping::{inscatter_texel, optical_depth_r_mu, InscatterTexel};
use skylut::normalization::{encode_inscatter, inscatter_normalization, shadow_cone_interval};
use skylut::{Atmosphere, LutParts, Luts};
use std::time::Instant;

/// Bakes on the CPU. With `mie_enabled` off the Mie table is not kept.
pub fn bake_cpu(atmosphere: &Atmosphere, options: &BakeOptions) -> (Luts, BakeReport) {
    bake_cpu_reporting(atmosphere, options, &|_| {})
}

/// [`bake_cpu`], calling `on_pass` with each pass's name as it starts (for progress displays).
pub fn bake_cpu_reporting(atmosphere: &Atmosphere, options: &BakeOptions, on_pass: &dyn Fn(&'static str)) -> (Luts, BakeReport) {
    on_pass("optical_depth");
    let start = Instant::now();
    let (optical_depth, rayleigh_column) = optical_depth_pass(atmosphere, options);
    let optical_depth_time = start.elapsed();

    on_pass("single_scattering");
    let start = Instant::now();
    let luts = optical_depth_luts(atmosphere, options, optical_depth, rayleigh_column);
    let (rayleigh, mie) = single_scattering_pass(&luts, options);
    let mut luts = Luts::from_parts(LutParts { rayleigh, mie, ..luts.into_parts() });
    let mut passes = vec![("optical_depth", optical_depth_time), ("single_scattering", start.elapsed())];
    if options.multiple.method.is_some() {
        let start = Instant::now();
        luts.set_multiple(super::multiple::bake_multiple_cpu(&luts, options, on_pass));
        passes.push(("multiple_scattering", start.elapsed()));
    }
    let report = BakeReport { device: format!("cpu ({} threads)", rayon::current_num_threads()), passes, notices: Vec::new() };
    finish(luts, options, report)
}

/// Pass 1: optical depth (RGB) and Rayleigh column to the top over the optical-depth table
/// (always horizon-aware over the whole atmosphere), by the reference quadrature.
fn optical_depth_pass(atmosphere: &Atmosphere, options: &BakeOptions) -> (Vec<[f32; 3]>, Vec<f32>) {
    let planet = planet_of(atmosphere);
    let s = options.sizes;
    let n = options.samples.optical_depth;
    let (w, h) = (s.optical_depth_mu, s.optical_depth_r);
    (0..w * h)
        .into_par_iter()
        .map(|i| {
            let uv = [((i % w) as f64 + 0.5) / w as f64, ((i / w) as f64 + 0.5) / h as f64];
            let (r, mu) = optical_depth_r_mu(&planet, uv, &s);
            let d = distance_to_top(r, mu, atmosphere.top_radius);
            (
                reference::optical_depth(atmosphere, r, mu, d, n).map(|v| v as f32),
                reference::rayleigh_column(atmosphere, r, mu, d, n) as f32,
            )
        })
        .unzip()
}

/// Pass 2: the encoded single scattering (Rayleigh, Mie) of every inscatter texel, reading
/// transmittances from `tables` (the optical-depth table of pass 1).
fn single_scattering_pass(tables: &Luts, options: &BakeOptions) -> (Vec<[f32; 3]>, Vec<[f32; 3]>) {
    let planet = planet_for(tables.atmosphere(), &options.domain);
    let rule = gauss_legendre(options.samples.view);
    let [w, h, d] = options.sizes.inscatter_extent();
    let model = tables.normalization_model();
    // One view ray per (μ, r) row of w sun texels: its profile is sampled once for the row.
    let rows: Vec<Vec<([f32; 3], [f32; 3])>> = (0..h * d)
        .into_par_iter()
        .map(|row| {
            let ray = inscatter_texel(&planet, [0, row % h, row / h], &options.sizes);
            let profile = ViewProfile::new(tables.atmosphere(), ray.r, ray.mu, ray.ray_length);
            (0..w)
                .map(|x| {
                    let t = inscatter_texel(&planet, [x, row % h, row / h], &options.sizes);
                    let (rayleigh, mie) = texel_single_scattering(tables, &t, &profile, &rule, options);
                    // A ray wholly in the umbra stores 0 whatever its model: skip the model.
                    if rayleigh == [0.0; 3] && mie == [0.0; 3] {
                        return ([0.0; 3], [0.0; 3]);
                    }
                    let norm = inscatter_normalization(&model, &|r, mu| tables.optical_depth_to_top(r, mu), t.r, t.mu, t.mu_s, t.nu, t.ray_hits_ground, t.ray_length);
                    let store = |s: [f64; 3], norm: [f64; 3]| encode_inscatter(s, norm).map(|v| v as f32);
                    (store(rayleigh, norm.rayleigh), store(mie, norm.mie))
                })
                .collect()
        })
        .collect();
    rows.into_iter().flatten().unzip()
}

/// Phase-free single scattering (W m⁻² nm⁻¹; Rayleigh, Mie) of one texel's ray, of length at
/// least [`skylut::normalization::MIN_RAY_LENGTH`] (the encoding's d → 0 limit): E·β·Σ w·ρ(h)·T_view·T_sun·f_disk
/// over the nodes of [`super::quadrature`], T_sun from the optical-depth table, T_view from
/// `profile`, the ray's [`ViewProfile`] (built from the same table).
pub fn texel_single_scattering(tables: &Luts, t: &InscatterTexel, profile: &ViewProfile, rule: &[(f64, f64)], options: &BakeOptions) -> ([f64; 3], [f64; 3]) {
    let a = tables.atmosphere();
    let bottom = a.bottom_radius;
    let (r, mu, mu_s, nu) = (t.r, t.mu, t.mu_s, t.nu);
    // The ray's floored length and lowest point, as its profile has them.
    let (d, t_low) = (profile.d, profile.t_low);
    let cuts = view_ray_cuts(r, mu, mu_s, nu, d, bottom, a.sun_angular_radius);
    // No node in the umbra sees the sun: its pieces are skipped.
    let umbra = shadow_cone_interval(r, mu, mu_s, nu, bottom, d, a.sun_angular_radius);
    let (mut rayleigh, mut mie) = ([0.0; 3], [0.0; 3]);
    for (node, weight) in view_ray_nodes(&cuts, t_low, rule, umbra) {
        let r_t = radius_along_ray(r, mu, node).max(bottom);
        let mu_s_t = sun_mu_along_ray(r, mu_s, nu, node, r_t);
        let fraction = sun_visible_fraction(r_t, mu_s_t, bottom, a.sun_angular_radius);
        if fraction <= 0.0 {
            continue;
        }
        let sun: [f64; 3] = if options.nested_sun && a.sun_attenuation {
            reference::sun_transmittance(a, r_t, mu_s_t, options.samples.sun).map(|v| v / fraction)
        } else {
            tables.sun_transmittance(r_t, mu_s_t)
        };
        let tau_view = profile.optical_depth(node);
        let h = altitude_along_ray(r, mu, node, bottom);
        let rayleigh_density = a.rayleigh_density.density(h);
        let mie_density = if a.mie_enabled { a.mie_density.density(h) } else { 0.0 };
        for c in 0..3 {
            let common = weight * fraction * sun[c] * (-tau_view[c]).exp();
            rayleigh[c] += common * rayleigh_density;
            mie[c] += common * mie_density;
        }
    }
    (
        std::array::from_fn(|c| rayleigh[c] * a.rayleigh_scattering[c] * a.solar_irradiance[c]),
        std::array::from_fn(|c| mie[c] * a.mie_scattering[c] * a.solar_irradiance[c]),
    )
}
