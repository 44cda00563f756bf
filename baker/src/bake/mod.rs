//! The bake: fills the optical-depth and inscatter tables of an [`Atmosphere`], on the GPU
//! (wgpu compute passes whose WGSL lives in `runtime/shaders/`) or on the CPU (the float64 reference
//! integrator at the same sample counts, parallel with rayon).

pub mod gpu;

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
        include_str!("../../../runtime/shaders/atmosphere.wgsl"),
        include_str!("../../../runtime/shaders/geometry.wgsl"),
        include_str!("../../../runtime/shaders/mapping.wgsl"),
        include_str!("../../../runtime/shaders/integrate.wgsl"),
        include_str!("../../../runtime/shaders/bake_common.wgsl"),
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

/// The uniform block of `runtime/shaders/bake_common.wgsl`, laid out as WGSL expects.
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

/// The bytes of the `Bake` uniform block (`runtime/shaders/bake_common.wgsl`) for this bake: the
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
/// (`SKYLUT_LINEAR_MAPPING` of `runtime/shaders/mapping.wgsl`): the parameterization is chosen when
/// the pipeline is built, not per texel.
pub fn bake_constants(options: &BakeOptions) -> [(&'static str, f64); 1] {
    [wgsl_linear_mapping_constant(options.domain.parameterization)]
}

/// Bakes with wgpu compute passes on `gpu`.
pub fn bake_gpu(gpu: &Gpu, atmosphere: &Atmosphere, options: &BakeOptions) -> Result<(Luts, BakeReport), GpuError> {
    let s = options.sizes;

    let start = Instant::now();
    let shader = bake_shader(include_str!("../../../runtime/shaders/bake_optical_depth.wgsl"));
    let bytes = bake_uniform_bytes(atmosphere, options, 0.0);
    let out = gpu.run_compute(&shader, "bake_optical_depth", &bytes, [s.optical_depth_mu, s.optical_depth_r, 1], 1)?;
    let optical_depth = out[0].iter().map(|t| [t[0], t[1], t[2]]).collect();
    let rayleigh_column: Vec<f32> = out[0].iter().map(|t| t[3]).collect();
    let optical_depth_time = start.elapsed();

    let start = Instant::now();
    let shader = bake_shader(include_str!("../../../runtime/shaders/bake_inscatter.wgsl"));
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
/// saved ones; half tables follow [`half_storage`]'s policy, which either picks a storage scale
/// or falls back to float, and every fallback or imprecise value is reported in
/// `report.notices` (the CLI prints them) — never a silent Inf or banding.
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
        let values: Vec<f32> = rayleigh.iter().chain(&mie).flatten().copied().collect();
        let plan = half_storage(&values);
        report.notices.extend(plan.notice.clone());
        match plan.scale {
            None => precision = Precision::Float,
            Some(scale) => {
                storage_scale = scale;
                for v in rayleigh.iter_mut().chain(mie.iter_mut()).flatten() {
                    *v = f16::from_f32(*v * storage_scale).to_f32() / storage_scale;
                }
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

/// Values further below the table's largest than this factor, 2⁻³⁰ ≈ 9.3·10⁻¹⁰, do not matter
/// for half storage: 2³⁰ is f16's whole normal dynamic range (6.1·10⁻⁵ to 65 504), so no scale
/// can keep them next to the maximum anyway, and for a sky they are below the natural night-sky
/// background (airglow and starlight, ~10⁻⁸ of the daytime sky) that single scattering leaves
/// out. Such values may round to f16 subnormals or to 0.
pub const HALF_NEGLIGIBLE: f32 = 1.0 / (1u64 << 30) as f32;

/// Largest relative rounding error half storage may give a value that matters:
/// 2⁻⁷ ≈ 0.8 %, under the ~1 % luminance step the eye starts to see as banding. Normal f16
/// values are within 2⁻¹¹; a subnormal v (scaled) within 2⁻²⁵/v, so this allows scaled values
/// down to 2⁻¹⁸. With the scale below every value that matters is at least 2⁻¹⁷ scaled.
pub const HALF_MAX_RELATIVE_ERROR: f32 = 1.0 / 128.0;

/// Share of the values that matter allowed to exceed [`HALF_MAX_RELATIVE_ERROR`] before the
/// table is stored as float instead (1 %); below it the table stays half and a notice says how
/// many values round coarsely.
pub const HALF_BANDED_LIMIT: f64 = 0.01;

/// How a half-float inscatter table is stored: see [`half_storage`].
#[derive(Clone, Debug, PartialEq)]
pub struct HalfStorage {
    /// The power of two the samples are multiplied by in the file, or `None`: store as float.
    pub scale: Option<f32>,
    /// What the bake report says about it, if anything.
    pub notice: Option<String>,
}

/// The half-storage policy for the inscatter samples `values` (W m⁻² nm⁻¹, normalized):
/// - the scale is the power of two (within f32's normal exponents, 2⁻¹²⁶..2¹²⁷) that brings
///   the largest value into (2¹³, 2¹⁴]: 4× headroom below f16's maximum 65 504 and every value
///   that matters (≥ max·[`HALF_NEGLIGIBLE`]) at ≥ 2⁻¹⁷, where its rounding error is at most
///   2⁻⁸ relative even when subnormal;
/// - a non-finite or negative value cannot be stored in half: float, with a notice (a finite
///   value never exceeds 65 504 after the scale: f32's largest, < 2¹²⁸, scales to ≤ 2¹⁴);
/// - values that matter but would round with a relative error above
///   [`HALF_MAX_RELATIVE_ERROR`] (f16 subnormals below 2⁻¹⁸, possible only when the exponent
///   clamps: tables whose largest value is under ~10⁻³⁴): float with a notice when they are
///   more than [`HALF_BANDED_LIMIT`] of the values that matter, else half with a notice.
pub fn half_storage(values: &[f32]) -> HalfStorage {
    let invalid = values.iter().filter(|v| !(v.is_finite() && **v >= 0.0)).count();
    if invalid > 0 {
        return HalfStorage {
            scale: None,
            notice: Some(format!(
                "inscatter has {invalid} non-finite or negative values, which half floats cannot hold: stored as float instead"
            )),
        };
    }
    let max = values.iter().fold(0.0f32, |m, v| m.max(*v));
    let scale = half_storage_scale(max);
    // f32 tops out at 2¹²⁸, so the scale (≥ 2⁻¹¹⁴ for any finite max) never leaves a finite
    // value above 65 504; the check stays as the guard of that reasoning.
    let overflow = values.iter().filter(|v| **v * scale > f16::MAX.to_f32()).count();
    if overflow > 0 {
        return HalfStorage {
            scale: None,
            notice: Some(format!(
                "inscatter reaches {max:e}: {overflow} values exceed half-float range (65504) even scaled by {scale:e}: stored as float instead"
            )),
        };
    }
    // A scaled value v rounds to a multiple of 2⁻²⁴ below f16::MIN_POSITIVE: error ≤ 2⁻²⁵/v.
    let coarse_below = f32::powi(2.0, -25) / HALF_MAX_RELATIVE_ERROR;
    let matter = values.iter().filter(|v| **v > 0.0 && **v >= max * HALF_NEGLIGIBLE);
    let (mut count, mut banded) = (0usize, 0usize);
    for v in matter {
        count += 1;
        if *v * scale < coarse_below {
            banded += 1;
        }
    }
    if banded == 0 {
        return HalfStorage { scale: Some(scale), notice: None };
    }
    let share = banded as f64 / count as f64;
    let what = format!(
        "{banded} of {count} inscatter values that matter ({:.2} %) would be half-float subnormals with > {:.1} % rounding error (table max {max:e}, scale {scale:e})",
        100.0 * share,
        100.0 * HALF_MAX_RELATIVE_ERROR
    );
    if share > HALF_BANDED_LIMIT {
        HalfStorage { scale: None, notice: Some(format!("{what}: stored as float instead")) }
    } else {
        HalfStorage { scale: Some(scale), notice: Some(format!("{what}: kept as half")) }
    }
}

/// The power of two that brings `max` into (2¹³, 2¹⁴] (see [`half_storage`]), its exponent
/// clamped to f32's normal range; 1 for an all-zero table.
fn half_storage_scale(max: f32) -> f32 {
    if !(max > 0.0) {
        return 1.0;
    }
    let exponent = (16384.0 / max as f64).log2().floor().clamp(-126.0, 127.0) as i32;
    2f32.powi(exponent)
}
