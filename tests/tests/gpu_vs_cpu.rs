//! GPU bake vs CPU bake of the same config: the WGSL passes and the float64 code run the same
//! quadrature, so they differ only by f32 rounding. They must agree to 10⁻³ relative wherever
//! the value is above 10⁻⁶ of the table's maximum (below that, f32 cancellation in the geometry
//! dominates and the values do not matter for the image). The inscatter tables are compared as
//! the single scattering S they decode to (stored ratio × the normalization model N of the
//! texel's ray, the same N for both): the stored ratio S/N is O(1) even on rays almost wholly
//! in the Earth's shadow, where S is 10⁻¹⁵ of the day sky's and N's f32 evaluation is
//! ill-conditioned, so comparing ratios would weigh black texels like lit ones. For the
//! inscatter the floor is 10⁻⁵ of the table's maximum: below it are rays lit only by sunlight
//! grazing the ground, whose transmittance e^{−τ} (τ up to ~40 in blue) turns the optical-depth
//! tables' f32 agreement of 10⁻⁴ into ~τ·10⁻⁴ (measured 1.07·10⁻³ at 2·10⁻⁶ of the maximum).

use skylut::{Atmosphere, IrradianceSizes, LutDomain, LutSizes, MultipleMethod, MultipleSizes, Parameterization, Precision};
use skylut_baker::bake::MultipleOptions;
use skylut_baker::{bake_cpu, bake_gpu, BakeOptions, Samples};

/// The tables' stored inscatter decoded with the CPU's normalization of each texel's ray (the
/// Rayleigh or the Mie table's).
fn decoded(luts: &skylut::Luts, stored: &[[f32; 3]], mie: bool) -> Vec<[f32; 3]> {
    let planet = luts.planet();
    let model = luts.normalization_model();
    let [w, h, _] = luts.sizes().inscatter_extent();
    stored
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let i = i as u32;
            let t = skylut::mapping::inscatter_texel(&planet, [i % w, (i / w) % h, i / (w * h)], &luts.sizes());
            let n = skylut::normalization::inscatter_normalization(&model, &|r, mu| luts.optical_depth_to_top(r, mu), t.r, t.mu, t.mu_s, t.nu, t.ray_hits_ground, t.ray_length);
            let n = if mie { n.mie } else { n.rayleigh };
            std::array::from_fn(|c| (v[c] as f64 * n[c]) as f32)
        })
        .collect()
}

fn compare(name: &str, gpu: &[[f32; 3]], cpu: &[[f32; 3]]) -> f64 {
    compare_above(name, gpu, cpu, 1e-6)
}

fn compare_above(name: &str, gpu: &[[f32; 3]], cpu: &[[f32; 3]], floor: f64) -> f64 {
    compare_where(name, gpu, cpu, floor, |_| true)
}

/// [`compare_above`] over the texels `keep` accepts (all are checked finite and ≥ 0).
fn compare_where(name: &str, gpu: &[[f32; 3]], cpu: &[[f32; 3]], floor: f64, keep: impl Fn(usize) -> bool) -> f64 {
    assert_eq!(gpu.len(), cpu.len());
    let max = cpu.iter().flatten().fold(0.0f32, |m, v| m.max(*v)) as f64;
    let mut worst = 0.0f64;
    let mut worst_at = 0;
    for (i, (g, c)) in gpu.iter().zip(cpu).enumerate() {
        for k in 0..3 {
            let (g, c) = (g[k] as f64, c[k] as f64);
            assert!(g.is_finite() && g >= 0.0, "{name}[{i}] = {g} on the GPU");
            if c > floor * max && keep(i) {
                let rel = (g - c).abs() / c;
                if rel > worst {
                    worst = rel;
                    worst_at = i;
                }
            }
        }
    }
    println!("{name}: max relative difference {worst:.2e} at texel {worst_at} (gpu {:?}, cpu {:?})", gpu[worst_at], cpu[worst_at]);
    assert!(worst < 1e-3, "{name}: GPU and CPU bakes differ by {worst:.3e} relative at texel {worst_at}");
    worst
}

const SIZES: LutSizes = LutSizes {
    optical_depth_mu: 64,
    optical_depth_r: 16,
    inscatter_nu: 4,
    inscatter_mu_s: 8,
    inscatter_mu: 32,
    inscatter_r: 8,
};

fn check(atmosphere: &Atmosphere) {
    check_with(atmosphere, SIZES, LutDomain::default());
}

fn check_with(atmosphere: &Atmosphere, sizes: LutSizes, domain: LutDomain) {
    let Some(gpu) = skylut_baker::gpu::gpu_for_tests() else { return };
    let options = BakeOptions { sizes, precision: Precision::Float, samples: Samples::BAKE, domain, ..BakeOptions::default() };
    let (g, report) = bake_gpu(&gpu, atmosphere, &options).expect("GPU bake");
    println!("GPU: {}; {domain:?}", report.device);
    let (c, _) = bake_cpu(atmosphere, &options);
    assert_eq!((g.domain(), c.domain()), (domain, domain));
    compare("optical_depth", &g.optical_depth(), &c.optical_depth());
    // Views within 0.8° of the sun axis with the sun below the horizon are left out, as in
    // wgsl_normalization.rs: there the shadow's crossing of the ray moves by kilometres per f32
    // ulp of ν, and f32 vs f64 decide differently how much of the ray is lit (measured up to
    // 2.5·10⁻³ on such texels, 4·10⁻⁴ of it in the normalization alone).
    let planet = c.planet();
    let [w, h, _] = c.sizes().inscatter_extent();
    let off_axis = |i: usize| {
        let i = i as u32;
        let t = skylut::mapping::inscatter_texel(&planet, [i % w, (i / w) % h, i / (w * h)], &c.sizes());
        t.mu_s >= 0.0 || 1.0 - t.nu * t.nu >= 2e-4
    };
    compare_where("rayleigh", &decoded(&c, &g.rayleigh(), false), &decoded(&c, &c.rayleigh(), false), 1e-5, off_axis);
    assert_eq!(g.has_mie(), atmosphere.mie_enabled);
    assert_eq!(c.has_mie(), atmosphere.mie_enabled);
    if atmosphere.mie_enabled {
        compare_where("mie", &decoded(&c, &g.mie(), true), &decoded(&c, &c.mie(), true), 1e-5, off_axis);
    }
}

#[test]
fn gpu_matches_cpu_earth() {
    check(&Atmosphere::earth());
}

#[test]
fn gpu_matches_cpu_paper() {
    check(&Atmosphere::paper());
}

#[test]
fn gpu_matches_cpu_linear() {
    check_with(&Atmosphere::earth(), SIZES, LutDomain { parameterization: Parameterization::Linear, max_view_height: None });
}

#[test]
fn gpu_matches_cpu_restricted_heights() {
    let domain = LutDomain { parameterization: Parameterization::HorizonAware, max_view_height: Some(20_000.0) };
    check_with(&Atmosphere::earth(), LutSizes { inscatter_r: 4, ..SIZES }, domain);
}

#[test]
fn gpu_matches_cpu_without_mie() {
    check_with(&Atmosphere { mie_enabled: false, ..Atmosphere::earth() }, SIZES, LutDomain::default());
}

// ---------------------------------------------------------------------------------------------
// Multiple scattering: the GPU passes (runtime/shaders/bake_multiple.wgsl and one file per pass)
// against their float64 twins (baker/src/bake/multiple.rs), on small tables.

/// Small multiple-scattering tables and an 8-band gathering sphere (× 16 azimuths; the
/// default has 12 bands).
fn multiple_options(method: MultipleMethod) -> MultipleOptions {
    MultipleOptions {
        method: Some(method),
        sizes: MultipleSizes { nu: 4, mu_s: 8, mu: 16, r: 4 },
        irradiance_sizes: IrradianceSizes { mu_s: 16, r: 4 },
        directions: 8,
        psi_size: 16,
    }
}

fn check_multiple(atmosphere: &Atmosphere, method: MultipleMethod) {
    let Some(gpu) = skylut_baker::gpu::gpu_for_tests() else { return };
    let options = BakeOptions { sizes: SIZES, precision: Precision::Float, multiple: multiple_options(method), ..BakeOptions::default() };
    let (g, report) = bake_gpu(&gpu, atmosphere, &options).expect("GPU bake");
    println!("GPU: {}; {:?}", report.device, report.passes);
    let (c, _) = bake_cpu(atmosphere, &options);
    let (g, c) = (g.multiple().expect("GPU multiple tables"), c.multiple().expect("CPU multiple tables"));
    assert_eq!((g.method, c.method), (method, method));
    // Every texel, the bottom row's 1 m ground rays included: their opacity 1 − T ≈ τ was the
    // difference of two optical depths from the table (1 − T ≈ 10⁻⁵ from two depths of ~0.3,
    // ~2 digits left in f32: 1.3·10⁻³ apart, so rays under 500 m were left out of this test)
    // until format 7 took the τ of ground rays under 1 km from the model's sum instead
    // (`multiple::short_ray_optical_depth`): measured since, 6.3·10⁻⁴ worst over all texels.
    compare_above(&format!("{} radiance", method.name()), &g.radiance, &c.radiance, MULTIPLE_FLOOR);
    compare_above(&format!("{} irradiance", method.name()), &g.irradiance, &c.irradiance, MULTIPLE_FLOOR);
}

/// Floor (fraction of the table's maximum) above which the multiple-scattering tables are
/// compared to 10⁻³ (the radiance as stored, divided by the ray's opacity 1 − T: the same
/// factor in both bakes' texel, so the same relative difference as the radiance's). Measured
/// on these sizes (worst relative difference per decade below the maximum): the radiance of
/// 2 and 4 orders and of the LUT within 6.3·10⁻⁴ down to 10⁻⁷ of the maximum (8.6·10⁻⁴ on
/// the bottom row's ground rays of 100 m and more, baked 1 m up, where f32 geometry is
/// coarsest), the irradiance within 1.2·10⁻⁴ everywhere. Below 10⁻⁵ lie texels lit only by a sun below the horizon
/// through grazing paths, where the optical depths (τ up to ~40 in blue) turn the f32
/// geometry's and the optical-depth tables' 10⁻⁴ into ~τ·10⁻⁴ (1.3·10⁻³ at 10⁻⁸ of the
/// maximum, 4 orders), and the sun-zenith column at exactly the lowest covered μs, where f32
/// and f64 can disagree on whether the sun is inside the covered range: values that do not
/// matter for an image.
const MULTIPLE_FLOOR: f64 = 1e-5;

#[test]
fn gpu_matches_cpu_two_orders() {
    check_multiple(&Atmosphere::earth(), MultipleMethod::Orders(2));
}

#[test]
fn gpu_matches_cpu_four_orders() {
    check_multiple(&Atmosphere::earth(), MultipleMethod::Orders(4));
}

#[test]
fn gpu_matches_cpu_hillaire_lut() {
    check_multiple(&Atmosphere::earth(), MultipleMethod::Lut);
}
