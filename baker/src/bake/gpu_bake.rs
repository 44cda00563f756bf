//! The GPU bake: the passes of [`crate::bake`] as one [`Chain`] — optical depth into a 2D
//! texture, then single scattering reading it in place, then (when asked for) the
//! multiple-scattering passes of [`super::gpu_multiple`] reading both in place — and one
//! readback of every table.

use super::graph::{Binding, Chain, Pass};
use super::quadrature::{gauss_legendre, MAX_NODES, VIEW_PROFILE_INTERVALS};
use super::{finish, optical_depth_luts, BakeOptions, BakeReport};
use crate::gpu::{Gpu, GpuError};
use skylut::atmosphere::AtmosphereUniforms;
use skylut::render::SkyUniforms;
use skylut::{Atmosphere, LutParts, Luts};
use std::time::Instant;

/// The `Bake` uniform block of `runtime/shaders/bake_common.wgsl` (group 1, binding 0).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BakeUniforms {
    pub atmosphere: AtmosphereUniforms,
    /// optical_depth_mu, optical_depth_r, 0, 0
    pub optical_depth_sizes: [u32; 4],
    /// inscatter_nu, inscatter_mu_s, inscatter_mu, inscatter_r
    pub inscatter_sizes: [u32; 4],
    /// Simpson intervals per piece of an optical-depth ray.
    pub optical_depth_intervals: u32,
    /// Gauss–Legendre nodes per piece of a view ray.
    pub view_nodes: u32,
    /// 1 when sunlight is attenuated before the scattering point.
    pub sun_attenuation: u32,
    pub _pad0: u32,
    /// The inscatter table's max view height (m).
    pub max_view_height: f32,
    pub _pad1: [f32; 3],
    /// (node x in (0, 1), weight, 0, 0) of the Gauss–Legendre rule on [0, 1].
    pub gauss_legendre: [[f32; 4]; MAX_NODES as usize],
}

impl BakeUniforms {
    pub fn new(atmosphere: &Atmosphere, options: &BakeOptions) -> BakeUniforms {
        let s = options.sizes;
        let mut rule = [[0.0f32; 4]; MAX_NODES as usize];
        for (slot, (x, w)) in rule.iter_mut().zip(gauss_legendre(options.samples.view.min(MAX_NODES))) {
            *slot = [x as f32, w as f32, 0.0, 0.0];
        }
        BakeUniforms {
            atmosphere: AtmosphereUniforms::new(atmosphere),
            optical_depth_sizes: [s.optical_depth_mu, s.optical_depth_r, 0, 0],
            inscatter_sizes: [s.inscatter_nu, s.inscatter_mu_s, s.inscatter_mu, s.inscatter_r],
            optical_depth_intervals: options.samples.optical_depth,
            view_nodes: options.samples.view.min(MAX_NODES),
            sun_attenuation: atmosphere.sun_attenuation as u32,
            _pad0: 0,
            max_view_height: options.domain.view_height_range(atmosphere.bottom_radius, atmosphere.top_radius) as f32,
            _pad1: [0.0; 3],
            gauss_legendre: rule,
        }
    }
}

/// The WGSL module of pass 1 (`bake_optical_depth`), composed from its declared
/// dependencies (`skylut::shaders`).
pub fn optical_depth_shader() -> String {
    skylut::shaders::compose_for_bake(&["bake_optical_depth.wgsl"])
}

/// The WGSL module of pass 2 (`bake_single_scattering`), composed from its declared
/// dependencies.
pub fn single_scattering_shader() -> String {
    skylut::shaders::compose_for_bake(&["bake_inscatter.wgsl"])
}

/// The set being baked before it has tables: what pass 2's uniforms and pipeline constants
/// are made from (its sky.wgsl lookups read only the planet and the sizes; c₀ is read from the
/// optical-depth texture itself).
fn stub(atmosphere: &Atmosphere, options: &BakeOptions) -> Luts {
    optical_depth_luts(atmosphere, options, Vec::new(), vec![0.0])
}

/// Bakes with wgpu compute passes on `gpu`. The report's passes are the chain's submissions
/// (optical depth + single scattering; with multiple scattering `multiple_scattering`, after
/// `psi_ms` for Hillaire's LUT), pipeline creation included, and the readback.
pub fn bake_gpu(gpu: &Gpu, atmosphere: &Atmosphere, options: &BakeOptions) -> Result<(Luts, BakeReport), GpuError> {
    bake_gpu_reporting(gpu, atmosphere, options, &|_| {})
}

/// [`bake_gpu`], calling `on_pass` with each step's name as it starts (for progress displays):
/// each submission, then the readbacks.
pub fn bake_gpu_reporting(
    gpu: &Gpu,
    atmosphere: &Atmosphere,
    options: &BakeOptions,
    on_pass: &dyn Fn(&'static str),
) -> Result<(Luts, BakeReport), GpuError> {
    if options.nested_sun {
        return Err(GpuError::Pipeline("the nested sun-ray integral (nested_sun) is a CPU-only bake: use the CPU backend".into()));
    }
    let s = options.sizes;
    let start = Instant::now();
    let bake = BakeUniforms::new(atmosphere, options);
    let [w, h, d] = s.inscatter_extent();
    let mut chain = Chain::new(gpu);
    chain.texture("rayleigh", [w, h, d])?;
    chain.texture("mie", [w, h, d])?;
    let shader = single_scattering_shader();
    on_pass("optical_depth + single_scattering");
    let profile = Some(ViewProfile { rows: [s.inscatter_mu, s.inscatter_r] });
    // Invocations over (μ, sun texel, r): SIMD lanes across μ (see bake_single_scattering).
    run_after_optical_depth(&mut chain, atmosphere, options, &bake, &shader, "bake_single_scattering", &["rayleigh", "mie"], [h, w, d], profile)?;
    let passes_time = start.elapsed();

    // The optical-depth table first: the multiple-scattering passes decode the single
    // scattering with sky.wgsl, whose uniforms carry its vertical Rayleigh column c₀.
    on_pass("readback");
    let start = Instant::now();
    let optical_depth = chain.read_buffer("optical_depth")?;
    let luts = optical_depth_luts(
        atmosphere,
        options,
        optical_depth.iter().map(|t| [t[0], t[1], t[2]]).collect(),
        optical_depth.iter().map(|t| t[3]).collect(),
    );
    let mut readback_time = start.elapsed();
    let mut passes = vec![("optical_depth + single_scattering", passes_time)];
    if let Some(method) = options.multiple.method {
        on_pass("multiple_scattering");
        let sky = SkyUniforms::new(&luts);
        // The incoming and irradiance passes read the single-scattering tables through
        // sky.wgsl, so its Mie switch is the atmosphere's (`luts` has no Mie table yet).
        let mut constants = stage_constants(&luts);
        constants.push((skylut::mapping::WGSL_HAS_MIE, if atmosphere.mie_enabled { 1.0 } else { 0.0 }));
        passes.extend(super::gpu_multiple::run_multiple(&mut chain, atmosphere, options, method, &bake, bytemuck::bytes_of(&sky), &constants)?);
    }

    on_pass("readback");
    let start = Instant::now();
    let rgb = |v: Vec<[f32; 4]>, n: usize| v.into_iter().take(n).map(|t| [t[0], t[1], t[2]]).collect::<Vec<_>>();
    let n = (w * h * d) as usize;
    let rayleigh = rgb(chain.read("rayleigh")?, n);
    let mie = if atmosphere.mie_enabled { rgb(chain.read("mie")?, n) } else { Vec::new() };
    let mut luts = Luts::from_parts(LutParts { rayleigh, mie, ..luts.into_parts() });
    if let Some(method) = options.multiple.method {
        let m = options.multiple;
        luts.set_multiple(Some(skylut::MultipleScattering {
            method,
            sizes: m.sizes,
            radiance: rgb(chain.read_buffer(super::gpu_multiple::RADIANCE)?, m.sizes.texel_count()),
            irradiance_sizes: m.irradiance_sizes,
            irradiance: rgb(chain.read_buffer(super::gpu_multiple::IRRADIANCE)?, m.irradiance_sizes.texel_count()),
        }));
    }
    readback_time += start.elapsed();
    passes.push(("readback", readback_time));
    let notices = Vec::new();
    let report = BakeReport { device: gpu.describe(), passes, notices };
    Ok(finish(luts, options, report))
}

/// The pipeline constants of pass 2: the mapping and encoding switches of the set being baked
/// (its Mie switch is not declared by the bake shaders).
fn stage_constants(stub: &Luts) -> Vec<(&'static str, f64)> {
    let [_, linear, _, shadow_model, geometric_sun, sun_model] = stub.wgsl_constants();
    vec![linear, shadow_model, geometric_sun, sun_model]
}

/// Pass 2a of the single-scattering bake: `bake_view_profile` of pass 2's module, one
/// invocation per inscatter row (μ, r), into the chain buffer `view_profile` (2 ×
/// (VIEW_PROFILE_INTERVALS + 1) texels a row) bound after pass 2's outputs.
struct ViewProfile {
    rows: [u32; 2],
}

/// Declares the chain's optical-depth texture and runs pass 1 into it, then (with `profile`)
/// pass 2a, then `entry` of `wgsl` with pass 2's bindings: group 0 = sky.wgsl's uniforms and
/// the optical-depth table (read), group 1 = `bake` and `outputs` (declared by the caller) at
/// bindings 1, 2, …, and the view profiles after them.
#[allow(clippy::too_many_arguments)]
fn run_after_optical_depth(
    chain: &mut Chain,
    atmosphere: &Atmosphere,
    options: &BakeOptions,
    bake: &BakeUniforms,
    wgsl: &str,
    entry: &str,
    outputs: &[&str],
    invocations: [u32; 3],
    profile: Option<ViewProfile>,
) -> Result<(), GpuError> {
    let s = options.sizes;
    let stub = stub(atmosphere, options);
    let sky = SkyUniforms::new(&stub);
    let (bake_bytes, sky_bytes) = (bytemuck::bytes_of(bake), bytemuck::bytes_of(&sky));
    chain.buffer("optical_depth", (s.optical_depth_mu * s.optical_depth_r) as usize)?;
    let od_shader = optical_depth_shader();
    let mut constants = stage_constants(&stub);
    if profile.is_some() {
        constants.push(("VIEW_PROFILE_INTERVALS", VIEW_PROFILE_INTERVALS as f64));
    }
    let mut group1 = vec![(0, Binding::Uniform(bake_bytes))];
    for (i, name) in outputs.iter().enumerate() {
        group1.push((i as u32 + 1, Binding::Write(name)));
    }
    let profile_binding = outputs.len() as u32 + 1;
    if let Some(profile) = &profile {
        let [rows, heights] = profile.rows;
        chain.buffer("view_profile", 2 * (VIEW_PROFILE_INTERVALS + 1) * (rows * heights) as usize)?;
        group1.push((profile_binding, Binding::StorageWrite("view_profile")));
    }
    let group0 = || vec![(0, Binding::Uniform(sky_bytes)), (1, Binding::Storage("optical_depth"))];
    let mut passes = vec![Pass {
        label: "bake optical depth",
        wgsl: &od_shader,
        entry: "bake_optical_depth",
        constants: &[],
        groups: vec![vec![], vec![(0, Binding::Uniform(bake_bytes)), (1, Binding::StorageWrite("optical_depth"))]],
        invocations: [s.optical_depth_mu, s.optical_depth_r, 1],
    }];
    if let Some(profile) = &profile {
        passes.push(Pass {
            label: "bake view profile",
            wgsl,
            entry: "bake_view_profile",
            constants: &constants,
            groups: vec![group0(), vec![(0, Binding::Uniform(bake_bytes)), (profile_binding, Binding::StorageWrite("view_profile"))]],
            invocations: [profile.rows[0], profile.rows[1], 1],
        });
    }
    passes.push(Pass {
        label: entry,
        wgsl,
        entry,
        constants: &constants,
        groups: vec![group0(), group1],
        invocations,
    });
    chain.run(&passes)
}

/// Runs a test probe against the bake's WGSL library: the optical-depth pass, then `entry`
/// from `probe_wgsl` (appended to pass 2's library, with its bindings: group 0 = sky.wgsl's
/// uniforms and the optical-depth table, group 1 = `bake` and 3D storage outputs at bindings
/// 1..=`outputs` of size `invocations`). Returns each output's texels. For the twin tests of
/// the WGSL mapping and normalization.
pub fn run_probe(
    gpu: &Gpu,
    atmosphere: &Atmosphere,
    options: &BakeOptions,
    probe_wgsl: &str,
    entry: &str,
    invocations: [u32; 3],
    outputs: usize,
) -> Result<Vec<Vec<[f32; 4]>>, GpuError> {
    let bake = BakeUniforms::new(atmosphere, options);
    let mut chain = Chain::new(gpu);
    let names: Vec<String> = (0..outputs).map(|i| format!("out{i}")).collect();
    for name in &names {
        chain.texture(name, invocations)?;
    }
    let library = skylut::shaders::compose_for_bake(&["bake_common.wgsl", "integrate.wgsl", "normalization.wgsl", "sky.wgsl"]) + "\n" + probe_wgsl;
    let outputs: Vec<&str> = names.iter().map(String::as_str).collect();
    run_after_optical_depth(&mut chain, atmosphere, options, &bake, &library, entry, &outputs, invocations, None)?;
    names.iter().map(|name| chain.read(name)).collect()
}
