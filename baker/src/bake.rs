//! The bake: fills the optical-depth and inscatter tables of an [`Atmosphere`], on the GPU
//! (wgpu compute passes whose WGSL lives in `shaders/`) or on the CPU (the float64 reference
//! integrator at the same sample counts, parallel with rayon).

use crate::gpu::{Gpu, GpuError};
use crate::reference::{self, Samples};
use half::f16;
use rayon::prelude::*;
use skylut::geometry::distance_to_top;
use skylut::lut::{planet_for, planet_of};
use skylut::mapping::{inscatter_texel, optical_depth_r_mu, wgsl_linear_mapping_constant, LutDomain, LutSizes};
use skylut::atmosphere::AtmosphereUniforms;
use skylut::{Atmosphere, Luts, Precision};
use std::time::{Duration, Instant};

/// What to bake.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BakeOptions {
    pub sizes: LutSizes,
    /// Storage of the inscatter table (the optical depth is always float32).
    pub precision: Precision,
    pub samples: Samples,
    /// Parameterization and covered view heights of the inscatter table (the optical-depth
    /// table always covers the whole atmosphere, horizon-aware).
    pub domain: LutDomain,
}

impl Default for BakeOptions {
    fn default() -> Self {
        BakeOptions { sizes: LutSizes::default(), precision: Precision::Half, samples: Samples::BAKE, domain: LutDomain::default() }
    }
}

impl BakeOptions {
    /// Checks the sizes and the domain against `atmosphere`; the error names the bad value.
    /// [`bake_cpu`] and [`bake_gpu`] expect options that pass.
    pub fn validate(&self, atmosphere: &Atmosphere) -> Result<(), String> {
        self.sizes.validate()?;
        self.domain.validate(atmosphere.bottom_radius, atmosphere.top_radius)
    }
}

/// How a bake went: the device and each pass's time.
#[derive(Clone, Debug)]
pub struct BakeReport {
    /// "cpu (2 threads)" or the adapter description.
    pub device: String,
    /// (pass name, wall time) in order.
    pub passes: Vec<(&'static str, Duration)>,
    /// Notices worth printing (e.g. a half table stored as float because it overflowed).
    pub notices: Vec<String>,
}

/// The full WGSL of a bake pass: the shared files followed by the pass itself.
pub fn bake_shader(pass: &str) -> String {
    [
        include_str!("../../shaders/atmosphere.wgsl"),
        include_str!("../../shaders/geometry.wgsl"),
        include_str!("../../shaders/mapping.wgsl"),
        include_str!("../../shaders/integrate.wgsl"),
        include_str!("../../shaders/bake_common.wgsl"),
        pass,
    ]
    .join("\n")
}

/// Bakes on the CPU with the float64 integrator. With `mie_enabled` off the Mie table is not
/// kept (its integrand is zero and shares the Rayleigh quadrature nodes, so nothing is saved
/// by skipping it in the integrator).
pub fn bake_cpu(atmosphere: &Atmosphere, options: &BakeOptions) -> (Luts, BakeReport) {
    // The optical-depth table: always horizon-aware over the whole atmosphere.
    let planet = planet_of(atmosphere);
    let s = options.sizes;
    let samples = options.samples;

    let start = Instant::now();
    let (w, h) = (s.optical_depth_mu, s.optical_depth_r);
    let (optical_depth, rayleigh_column): (Vec<[f32; 3]>, Vec<f32>) = (0..w * h)
        .into_par_iter()
        .map(|i| {
            let uv = [((i % w) as f64 + 0.5) / w as f64, ((i / w) as f64 + 0.5) / h as f64];
            let (r, mu) = optical_depth_r_mu(&planet, uv, &s);
            let d = distance_to_top(r, mu, atmosphere.top_radius);
            (
                reference::optical_depth(atmosphere, r, mu, d, samples.optical_depth).map(|v| v as f32),
                reference::rayleigh_column(atmosphere, r, mu, d, samples.optical_depth) as f32,
            )
        })
        .unzip();
    let optical_depth_time = start.elapsed();
    let reference_column = rayleigh_column[0] as f64;

    let start = Instant::now();
    let [w, h, d] = s.inscatter_extent();
    let inscatter_planet = planet_for(atmosphere, &options.domain);
    let texels: Vec<([f32; 3], [f32; 3])> = (0..w * h * d)
        .into_par_iter()
        .map(|i| {
            let texel = [i % w, (i / w) % h, i / (w * h)];
            let t = inscatter_texel(&inscatter_planet, texel, &s);
            let (rayleigh, mie) = reference::inscatter_texel_value(atmosphere, &inscatter_planet, &t, reference_column, samples);
            (rayleigh.map(|v| v as f32), mie.map(|v| v as f32))
        })
        .collect();
    let inscatter_time = start.elapsed();
    let (rayleigh, mie) = texels.into_iter().unzip();
    let report = BakeReport {
        device: format!("cpu ({} threads)", rayon::current_num_threads()),
        passes: vec![("optical_depth", optical_depth_time), ("inscatter", inscatter_time)],
        notices: Vec::new(),
    };
    finish(atmosphere, options, (optical_depth, rayleigh_column), rayleigh, mie, report)
}

/// The uniform block of `shaders/bake_common.wgsl`, laid out as WGSL expects.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct BakeUniforms {
    atmosphere: AtmosphereUniforms,
    optical_depth_size: [u32; 4],
    inscatter_size: [u32; 4],
    samples: [u32; 4],
    /// x: vertical Rayleigh column (m); y: the inscatter table's max view height (m).
    reference_column: [f32; 4],
}

/// The bytes of the `Bake` uniform block (`shaders/bake_common.wgsl`) for this bake: the
/// atmosphere (model switches folded into the coefficients), sizes and sample counts.
/// `reference_column` is the vertical Rayleigh column the inscatter pass normalizes by (texel 0
/// of the optical-depth pass's alpha; unused by that pass itself).
pub fn bake_uniform_bytes(atmosphere: &Atmosphere, options: &BakeOptions, reference_column: f32) -> Vec<u8> {
    bytemuck::bytes_of(&uniforms(atmosphere, options, reference_column)).to_vec()
}

fn uniforms(atmosphere: &Atmosphere, options: &BakeOptions, reference_column: f32) -> BakeUniforms {
    let a = atmosphere;
    let s = options.sizes;
    BakeUniforms {
        atmosphere: AtmosphereUniforms::new(a),
        optical_depth_size: [s.optical_depth_mu, s.optical_depth_r, 0, 0],
        inscatter_size: [s.inscatter_nu, s.inscatter_mu_s, s.inscatter_mu, s.inscatter_r],
        samples: [options.samples.optical_depth, options.samples.view, options.samples.sun, a.sun_attenuation as u32],
        reference_column: [
            reference_column,
            options.domain.view_height_range(a.bottom_radius, a.top_radius) as f32,
            0.0,
            0.0,
        ],
    }
}

/// The pipeline-overridable constants of the bake passes for `options`
/// (`SKYLUT_LINEAR_MAPPING` of `shaders/mapping.wgsl`): the parameterization is chosen when
/// the pipeline is built, not per texel.
pub fn bake_constants(options: &BakeOptions) -> [(&'static str, f64); 1] {
    [wgsl_linear_mapping_constant(options.domain.parameterization)]
}

/// Bakes with wgpu compute passes on `gpu`.
pub fn bake_gpu(gpu: &Gpu, atmosphere: &Atmosphere, options: &BakeOptions) -> Result<(Luts, BakeReport), GpuError> {
    let s = options.sizes;

    let start = Instant::now();
    let shader = bake_shader(include_str!("../../shaders/bake_optical_depth.wgsl"));
    let bytes = bake_uniform_bytes(atmosphere, options, 0.0);
    let out = gpu.run_compute(&shader, "bake_optical_depth", &bytes, [s.optical_depth_mu, s.optical_depth_r, 1], 1)?;
    let optical_depth = out[0].iter().map(|t| [t[0], t[1], t[2]]).collect();
    let rayleigh_column: Vec<f32> = out[0].iter().map(|t| t[3]).collect();
    let optical_depth_time = start.elapsed();

    let start = Instant::now();
    let shader = bake_shader(include_str!("../../shaders/bake_inscatter.wgsl"));
    let bytes = bake_uniform_bytes(atmosphere, options, rayleigh_column[0]);
    let out = gpu.run_compute_with_constants(&shader, "bake_inscatter", &bytes, s.inscatter_extent(), 2, &bake_constants(options))?;
    let rgb = |v: &Vec<[f32; 4]>| v.iter().map(|t| [t[0], t[1], t[2]]).collect::<Vec<_>>();
    let (rayleigh, mie) = (rgb(&out[0]), rgb(&out[1]));
    let inscatter_time = start.elapsed();
    let report = BakeReport {
        device: gpu.describe(),
        passes: vec![("optical_depth", optical_depth_time), ("inscatter", inscatter_time)],
        notices: Vec::new(),
    };
    Ok(finish(atmosphere, options, (optical_depth, rayleigh_column), rayleigh, mie, report))
}

/// Rounds the inscatter table to the storage precision, so the in-memory tables equal the
/// saved ones. Half tables are stored scaled by a power of two chosen so that the largest value
/// lands near 2¹⁴: that keeps small values (twilight, high altitude) out of f16's subnormal
/// range (< 6.1·10⁻⁵, where it keeps only an absolute 6·10⁻⁸) while leaving 4× headroom
/// below its maximum 65 504; the scale is exact and undone on load. A table whose dynamic
/// range still cannot fit (largest value beyond 65 504 even unscaled, or non-finite) is kept
/// as float and a notice says so, rather than storing Inf.
fn finish(
    atmosphere: &Atmosphere,
    options: &BakeOptions,
    (optical_depth, rayleigh_column): (Vec<[f32; 3]>, Vec<f32>),
    mut rayleigh: Vec<[f32; 3]>,
    mut mie: Vec<[f32; 3]>,
    mut report: BakeReport,
) -> (Luts, BakeReport) {
    if !atmosphere.mie_enabled {
        mie = Vec::new();
    }
    let mut precision = options.precision;
    let mut storage_scale = 1.0f32;
    if precision == Precision::Half {
        let max = rayleigh.iter().chain(&mie).flatten().fold(0.0f32, |m, v| m.max(*v));
        if !max.is_finite() || max > 1e30 {
            report.notices.push(format!("inscatter reaches {max:e}, beyond half-float range even scaled: stored as float instead"));
            precision = Precision::Float;
        } else {
            storage_scale = half_storage_scale(max);
            for v in rayleigh.iter_mut().chain(mie.iter_mut()).flatten() {
                *v = f16::from_f32(*v * storage_scale).to_f32() / storage_scale;
            }
        }
    }
    let luts = Luts {
        atmosphere: atmosphere.clone(),
        sizes: options.sizes,
        domain: options.domain,
        precision,
        storage_scale,
        optical_depth,
        rayleigh_column,
        rayleigh,
        mie,
    };
    (luts, report)
}

/// The power of two that brings `max` near 2¹⁴ (see [`finish`]); 1 for an all-zero table.
fn half_storage_scale(max: f32) -> f32 {
    if max <= 0.0 {
        return 1.0;
    }
    let exponent = (16384.0 / max as f64).log2().floor().clamp(-100.0, 100.0) as i32;
    2f32.powi(exponent)
}
