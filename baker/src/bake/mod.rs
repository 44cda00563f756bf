//! The bake: fills the optical-depth and inscatter tables of an [`Atmosphere`], on the GPU
//! ([`gpu_bake`]: a chain of wgpu compute passes whose inputs stay on the GPU, WGSL in
//! `runtime/shaders/`) or on the CPU ([`cpu`], the same quadrature in float64, parallel with
//! rayon).
//!
//! Both bake the same passes:
//! 1. **optical depth** τ(r, μ) to the top (and the Rayleigh column) over the optical-depth
//!    table, by the reference quadrature at `samples.optical_depth` intervals per piece;
//! 2. **single scattering** over the inscatter table: per texel, the view ray is cut at its
//!    lowest point and at the planet's umbra and penumbra ([`quadrature`]), each piece
//!    integrated by Gauss–Legendre at `samples.view` nodes, with the sun's transmittance to
//!    every node read from the optical-depth table of pass 1 through the runtime's own
//!    interpolation (not integrated again per node) and the view ray's from the ray's
//!    [`quadrature::ViewProfile`] (its extinction integrated once per (μ, r) row, shared by
//!    the row's sun texels; on the GPU pass 2a), then encoded with
//!    `skylut::normalization::encode_inscatter`.
//!
//! 3. **multiple scattering** (when [`BakeOptions::multiple`] asks for it; [`multiple`] on the
//!    CPU, [`gpu_multiple`] on the GPU, twins): the sky irradiance of single scattering E₁,
//!    then for each order n = 2..=N the incoming radiance per (r, μs) pair and direction →
//!    the scattering density → the order-n radiance along each texel's ray (added to the
//!    multiple table) → its irradiance E_n (added to the irradiance table, kept for the
//!    ground bounce of order n + 2); or Hillaire's Ψ table → the ray integral of σ_s·Ψ → its
//!    irradiance.
//!
//! On the GPU the passes form one chain ([`graph::Chain`]): optical depth → single scattering
//! in one submission, then the optical-depth table is read back (the multiple passes decode
//! the single scattering with sky.wgsl, whose uniforms carry its Rayleigh column c₀), then
//! every multiple-scattering pass in one submission (Hillaire's Ψ pass in its own, to time
//! it alone): `bake_ray_nodes` (what every order's ray integral needs that does not depend on
//! the sun), `bake_irradiance` (E₁), then per order `bake_incoming` → `bake_scattering_density`
//! → `bake_multiple_order_edges` → `bake_multiple_order` → `bake_irradiance`; or `bake_psi_rays`
//! → `bake_psi_ms`, then `bake_ray_nodes` → `bake_multiple_lut` → `bake_irradiance` ×2. Each pipeline compiles once per device ([`gpu::Gpu`]). Their textures and
//! storage buffers stay on the GPU; the inscatter, multiple and irradiance tables are read
//! back at the end.

pub mod cpu;
pub mod gpu;
pub mod gpu_bake;
pub mod gpu_multiple;
pub mod graph;
pub mod half;
pub mod multiple;
pub mod quadrature;

pub use cpu::{bake_cpu, bake_cpu_reporting};
pub use gpu_bake::{bake_gpu, bake_gpu_reporting};
pub use multiple::MultipleOptions;
pub use half::{half_storage, HalfStorage, HALF_BANDED_LIMIT, HALF_MAX_RELATIVE_ERROR, HALF_NEGLIGIBLE};

use crate::reference::Samples;
use ::half::f16;
use skylut::mapping::{LutDomain, LutSizes};
use skylut::{Atmosphere, InscatterEncoding, LutParts, Luts, Precision};
use std::time::Duration;

/// What to bake.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BakeOptions {
    pub sizes: LutSizes,
    /// Storage of the inscatter table (the optical depth is always float32).
    pub precision: Precision,
    /// `optical_depth`: Simpson intervals per piece of the optical-depth rays; `view`:
    /// Gauss–Legendre nodes per piece of the view rays (at most [`quadrature::MAX_NODES`]);
    /// `sun`: Simpson intervals per piece of the sun rays, used only by the opt-in
    /// [`BakeOptions::nested_sun`] CPU bake.
    pub samples: Samples,
    /// Parameterization and covered view heights of the inscatter table (the optical-depth
    /// table always covers the whole atmosphere, horizon-aware).
    pub domain: LutDomain,
    /// Normalization and sun-axis interpolation of the stored inscatter.
    pub encoding: InscatterEncoding,
    /// Integrate each node's sunlight transmittance along its sun ray (the float64 reference's
    /// nested integral, O(N·M) per texel) instead of reading it from the optical-depth table.
    /// CPU only; for the accuracy study (`skylut eval`'s `nested-sun` configuration).
    pub nested_sun: bool,
    /// Multiple scattering (orders ≥ 2 and the sky irradiance): method, table sizes.
    pub multiple: MultipleOptions,
}

impl Default for BakeOptions {
    fn default() -> Self {
        BakeOptions {
            sizes: LutSizes::default(),
            precision: Precision::Half,
            samples: Samples::BAKE,
            domain: LutDomain::default(),
            encoding: InscatterEncoding::default(),
            nested_sun: false,
            multiple: MultipleOptions::default(),
        }
    }
}

impl BakeOptions {
    /// Checks the sizes, sample counts and the domain against `atmosphere`; the error names
    /// the bad value. [`bake_cpu`] and [`bake_gpu`] expect options that pass.
    pub fn validate(&self, atmosphere: &Atmosphere) -> Result<(), String> {
        self.sizes.validate()?;
        let s = self.samples;
        for (name, value, max) in [("optical_depth", s.optical_depth, 65536), ("view", s.view, quadrature::MAX_NODES), ("sun", s.sun, 65536)] {
            if value == 0 || value > max {
                return Err(format!("samples {name} = {value}: must be in 1..={max}"));
            }
        }
        self.multiple.validate()?;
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

/// The baked optical-depth table as a [`Luts`] without inscatter, so that the inscatter pass
/// reads it through the runtime's own lookups (`Luts::optical_depth_to_top`).
/// Its encoding is the options' with the sun-attenuated model switched off where it does not
/// suit the atmosphere ([`skylut::normalization::sun_model_suits`]; [`finish`] says so).
fn optical_depth_luts(atmosphere: &Atmosphere, options: &BakeOptions, optical_depth: Vec<[f32; 3]>, rayleigh_column: Vec<f32>) -> Luts {
    let mut luts = LutParts {
        atmosphere: atmosphere.clone(),
        sizes: options.sizes,
        domain: options.domain,
        encoding: options.encoding,
        precision: Precision::Float,
        storage_scale: 1.0,
        optical_depth,
        rayleigh_column,
        rayleigh: Vec::new(),
        mie: Vec::new(),
        multiple: None,
    };
    if luts.encoding.sun_model && !skylut::normalization::sun_model_suits(atmosphere) {
        luts.encoding.sun_model = false;
    }
    Luts::from_parts(luts)
}

/// Rounds the inscatter table to the storage precision, so the in-memory tables equal the
/// saved ones; half tables follow [`half_storage`]'s policy, which either picks a storage scale
/// or falls back to float, and every fallback or imprecise value is reported in
/// `report.notices` (the CLI prints them) — never a silent Inf or banding.
fn finish(luts: Luts, options: &BakeOptions, mut report: BakeReport) -> (Luts, BakeReport) {
    let mut luts = luts.into_parts();
    if options.encoding.sun_model && !luts.encoding.sun_model {
        report.notices.push(format!(
            "sun-attenuated normalization model off: the atmosphere's vertical optical depth exceeds {} (the plain model is used)",
            skylut::normalization::SUN_MODEL_MAX_VERTICAL_DEPTH
        ));
    }
    if !luts.atmosphere.mie_enabled {
        luts.mie = Vec::new();
    }
    luts.precision = options.precision;
    if options.precision == Precision::Half {
        let multiple: &[[f32; 3]] = luts.multiple.as_ref().map_or(&[], |m| &m.radiance);
        let values: Vec<f32> = luts.rayleigh.iter().chain(&luts.mie).chain(multiple).flatten().copied().collect();
        let plan = half_storage(&values);
        report.notices.extend(plan.notice.clone());
        match plan.scale {
            None => luts.precision = Precision::Float,
            Some(scale) => {
                luts.storage_scale = scale;
                let multiple = luts.multiple.as_mut().map_or(&mut [][..], |m| &mut m.radiance[..]);
                for v in luts.rayleigh.iter_mut().chain(luts.mie.iter_mut()).chain(multiple.iter_mut()).flatten() {
                    *v = f16::from_f32(*v * scale).to_f32() / scale;
                }
            }
        }
    }
    (Luts::from_parts(luts), report)
}
