//! The LUT parameterization is written twice, in Rust (runtime/src/table/mapping.rs) and in WGSL
//! (runtime/shaders/mapping.wgsl). This runs the WGSL on the GPU over every texel of a table and
//! compares with the Rust, both ways (texel → (r, μ, μs, ν) and back to coordinates).
//! Tolerances: f32 carries ~7 digits; the mapping's worst conditioning is μ near the
//! horizon, where it stays within 10⁻⁵ absolute, and heights within 0.5 m (an f32 ulp of r).
//! Run for the default domain and for the other inscatter domains (linear parameterization,
//! a restricted view-height range, a single height row), each with the pipeline constant the
//! bake uses (`skylut_baker::bake::gpu_bake::run_probe` builds the pipeline as the bake does).

use skylut::lut::{planet_for, planet_of};
use skylut::mapping::{inscatter_texel, inscatter_uvwz, InscatterTexel, optical_depth_r_mu, optical_depth_uv, LutDomain, LutSizes, Parameterization};
use skylut::{Atmosphere, Precision};
use skylut_baker::bake::gpu_bake::run_probe;
use skylut_baker::{BakeOptions, Samples};

const ENTRY: &str = r#"
@group(1) @binding(1) var texel_out: texture_storage_3d<rgba32float, write>;
@group(1) @binding(2) var coords_out: texture_storage_3d<rgba32float, write>;
@group(1) @binding(3) var optical_out: texture_storage_3d<rgba32float, write>;

@compute @workgroup_size(8, 8, 1)
fn probe(@builtin(global_invocation_id) id: vec3<u32>) {
    let s = bake.sizes.inscatter;
    if (id.x >= s.x * s.y || id.y >= s.z || id.z >= s.w) {
        return;
    }
    let p = bake_planet();
    let t = inscatter_texel(p, id, bake.sizes);
    textureStore(texel_out, id, vec4<f32>(t.r - p.bottom_radius, t.mu, t.mu_s, t.nu));
    let u = inscatter_uvwz(p, t.r, t.mu, t.mu_s, t.nu, t.hits_ground, bake.sizes);
    textureStore(coords_out, id, vec4<f32>(u.yzw, select(0.0, 1.0, t.hits_ground)));
    // Optical-depth mapping on a grid of the same x/y extent.
    let uv = (vec2<f32>(id.xy) + 0.5) / vec2<f32>(f32(s.x * s.y), f32(s.z));
    let r_mu = optical_depth_r_mu(p, uv, bake.sizes);
    let back = optical_depth_uv(p, r_mu.x, r_mu.y, bake.sizes);
    textureStore(optical_out, id, vec4<f32>(r_mu.x - p.bottom_radius, r_mu.y, back));
}
"#;

const SIZES: LutSizes = LutSizes { optical_depth_mu: 64, optical_depth_r: 16, inscatter_nu: 4, inscatter_mu_s: 8, inscatter_mu: 32, inscatter_r: 8 };

#[test]
fn wgsl_mapping_matches_rust() {
    let Some(gpu) = skylut_baker::gpu::gpu_for_tests() else { return };
    check(&gpu, SIZES, LutDomain::default());
}

#[test]
fn wgsl_linear_mapping_matches_rust() {
    let Some(gpu) = skylut_baker::gpu::gpu_for_tests() else { return };
    check(&gpu, SIZES, LutDomain { parameterization: Parameterization::Linear, max_view_height: None });
    check(&gpu, SIZES, LutDomain { parameterization: Parameterization::Linear, max_view_height: Some(20_000.0) });
}

#[test]
fn wgsl_restricted_and_single_row_mappings_match_rust() {
    let Some(gpu) = skylut_baker::gpu::gpu_for_tests() else { return };
    let restricted = LutDomain { parameterization: Parameterization::HorizonAware, max_view_height: Some(20_000.0) };
    check(&gpu, LutSizes { inscatter_r: 4, ..SIZES }, restricted);
    for parameterization in [Parameterization::HorizonAware, Parameterization::Linear] {
        check(&gpu, LutSizes { inscatter_r: 1, ..SIZES }, LutDomain { parameterization, max_view_height: Some(10.0) });
    }
}

fn check(gpu: &skylut_baker::gpu::Gpu, sizes: LutSizes, domain: LutDomain) {
    println!("{domain:?}, inscatter_r = {}", sizes.inscatter_r);
    let atmosphere = Atmosphere::earth();
    let options = BakeOptions { sizes, precision: Precision::Float, samples: Samples::BAKE, domain, ..BakeOptions::default() };
    let extent = sizes.inscatter_extent();
    let out = run_probe(gpu, &atmosphere, &options, ENTRY, "probe", extent, 3).expect("probe shader");
    let planet = planet_for(&atmosphere, &domain);
    let linear = domain.parameterization == Parameterization::Linear;
    let [w, h, _] = extent;
    let mut worst_mu: f64 = 0.0;
    for (i, (texel, coords)) in out[0].iter().zip(&out[1]).enumerate() {
        let i = i as u32;
        let id = [i % w, (i / w) % h, i / (w * h)];
        let InscatterTexel { r, mu, mu_s, nu, ray_hits_ground: ground, .. } = inscatter_texel(&planet, id, &sizes);
        let height = r - planet.bottom_radius;
        assert!((texel[0] as f64 - height).abs() < 0.5 + 1e-6 * height, "texel {id:?}: height {} vs {height}", texel[0]);
        worst_mu = worst_mu.max((texel[1] as f64 - mu).abs());
        assert!((texel[1] as f64 - mu).abs() < 1e-5, "texel {id:?}: mu {} vs {mu}", texel[1]);
        assert!((texel[2] as f64 - mu_s).abs() < 1e-5, "texel {id:?}: mu_s {} vs {mu_s}", texel[2]);
        assert!((texel[3] as f64 - nu).abs() < 1e-5, "texel {id:?}: nu {} vs {nu}", texel[3]);
        assert_eq!(coords[3] == 1.0, ground, "texel {id:?}: ground flag");
        let u = inscatter_uvwz(&planet, r, mu, mu_s, nu, ground, &sizes);
        for k in 0..3 {
            // Coordinates are compared in texels of their axis; 10⁻³ texel is invisible.
            let n = [sizes.inscatter_mu_s, sizes.inscatter_mu, sizes.inscatter_r][k] as f64;
            // The ground half of the horizon-aware table collapses at r = bottom.
            let skip = !linear && k == 1 && id[2] == 0 && ground;
            // The rows of rays that exactly graze the ground (y = 0 and y = MU − 1): there the
            // distance is √(discriminant) with discriminant → 0, so an f32 ulp of r (0.5 m)
            // moves the coordinate by up to ~0.2 texel. Lookups near the horizon are exact
            // rays, not this degenerate one, so allow 0.25 texel there.
            // Next to them the same √ makes the μ coordinate's f32 error fall off only slowly
            // (measured 1.2·10⁻³ texel one row in); 10⁻² texel there, 10⁻³ on the other axes.
            // (The linear μ coordinate has no such √: 10⁻³ texel everywhere.)
            let grazing = !linear && k == 1 && (id[1] == 0 || id[1] == sizes.inscatter_mu - 1);
            let tolerance = if grazing { 0.25 } else if k == 1 && !linear { 1e-2 } else { 1e-3 };
            if !skip {
                assert!(((coords[k] as f64 - u[k + 1]) * n).abs() < tolerance, "texel {id:?}: coord {k}: {} vs {}", coords[k], u[k + 1]);
            }
        }
    }
    // The optical-depth table is horizon-aware over the whole atmosphere whatever the domain.
    let planet = planet_of(&atmosphere);
    for (i, od) in out[2].iter().enumerate() {
        let i = i as u32;
        let uv = [((i % w) as f64 + 0.5) / w as f64, (((i / w) % h) as f64 + 0.5) / h as f64];
        let (r, mu) = optical_depth_r_mu(&planet, uv, &sizes);
        assert!((od[0] as f64 - (r - planet.bottom_radius)).abs() < 0.5 + 1e-6 * r, "optical depth texel {i}: height");
        assert!((od[1] as f64 - mu).abs() < 1e-5, "optical depth texel {i}: mu {} vs {mu}", od[1]);
        let back = optical_depth_uv(&planet, r, mu, &sizes);
        assert!(((od[2] as f64 - back[0]) * sizes.optical_depth_mu as f64).abs() < 1e-2);
        assert!(((od[3] as f64 - back[1]) * sizes.optical_depth_r as f64).abs() < 1e-3);
    }
    println!("worst |Δμ| = {worst_mu:.2e}");
}

/// The multiple-scattering table's mapping (format 6: ground rows by `multiple_ground_unit`),
/// WGSL `multiple_texel_of` / `multiple_texel_at` / `multiple_uvwz_at` against Rust's
/// `multiple_texel` / `multiple_texel_at` / `multiple_uvwz`: each texel of the table, and the
/// bottom row's ground rays lifted 1 m as the bake lifts them.
const MULTIPLE_ENTRY: &str = r#"
@group(1) @binding(1) var texel_out: texture_storage_3d<rgba32float, write>;
@group(1) @binding(2) var coords_out: texture_storage_3d<rgba32float, write>;
@group(1) @binding(3) var lifted_out: texture_storage_3d<rgba32float, write>;

@compute @workgroup_size(8, 8, 1)
fn probe(@builtin(global_invocation_id) id: vec3<u32>) {
    let s = bake.sizes.inscatter;
    if (id.x >= s.x * s.y || id.y >= s.z || id.z >= s.w) {
        return;
    }
    let p = bake_planet();
    let t = multiple_texel_of(p, id, bake.sizes);
    textureStore(texel_out, id, vec4<f32>(t.h0, t.mu, t.ray_length, t.nu));
    let u = multiple_uvwz_at(p, t.r, t.h0, t.mu, t.mu_s, t.nu, t.hits_ground, bake.sizes);
    textureStore(coords_out, id, vec4<f32>(u.yzw, select(0.0, 1.0, t.hits_ground)));
    let rho = sqrt(2.0 * p.bottom_radius + 1.0);
    let l = multiple_texel_at(p, id, bake.sizes, p.bottom_radius + 1.0, 1.0, rho / inscatter_rho_max(p));
    let ul = multiple_uvwz_at(p, l.r, 1.0, l.mu, l.mu_s, l.nu, l.hits_ground, bake.sizes);
    textureStore(lifted_out, id, vec4<f32>(l.mu, l.ray_length, ul.z, l.nu));
}
"#;

#[test]
fn wgsl_multiple_mapping_matches_rust() {
    let Some(gpu) = skylut_baker::gpu::gpu_for_tests() else { return };
    use skylut::mapping::{multiple_texel, multiple_texel_at, multiple_uvwz};
    let atmosphere = Atmosphere::earth();
    let sizes = SIZES;
    let options = BakeOptions { sizes, precision: Precision::Float, samples: Samples::BAKE, ..BakeOptions::default() };
    let extent = sizes.inscatter_extent();
    let out = run_probe(&gpu, &atmosphere, &options, MULTIPLE_ENTRY, "probe", extent, 3).expect("probe shader");
    let planet = planet_of(&atmosphere);
    let [w, h, _] = extent;
    let lifted = planet.bottom_radius + 1.0;
    let (mut worst_mu, mut worst_length, mut worst_coord) = (0.0f64, 0.0f64, 0.0f64);
    for (i, ((texel, coords), lift)) in out[0].iter().zip(&out[1]).zip(&out[2]).enumerate() {
        let i = i as u32;
        let id = [i % w, (i / w) % h, i / (w * h)];
        let t = multiple_texel(&planet, id, &sizes);
        let l = multiple_texel_at(&planet, id, &sizes, lifted, planet.rho(lifted) / planet.inscatter_rho_max());
        assert_eq!(coords[3] == 1.0, t.ray_hits_ground, "texel {id:?}: ground flag");
        // μ within 10⁻⁵ as inscatter_texel's; the length within 10⁻⁵ relative plus 1 mm (f32's
        // exp of the bisection's s, and for sky rays its distance).
        for (got, want) in [(texel[1] as f64, t.mu), (lift[0] as f64, l.mu), (texel[3] as f64, t.nu), (lift[3] as f64, l.nu)] {
            worst_mu = worst_mu.max((got - want).abs());
            assert!((got - want).abs() < 1e-5, "texel {id:?}: μ or ν {got} vs {want}");
        }
        for (got, want) in [(texel[2] as f64, t.ray_length), (lift[1] as f64, l.ray_length)] {
            let rel = (got - want).abs() / (want.abs() + 1e-3);
            worst_length = worst_length.max(rel);
            assert!(rel < 1e-4, "texel {id:?}: ray length {got} vs {want}");
        }
        // Back to coordinates (in texels of the μ axis): the rows of rays that exactly graze
        // the ground (y = 0 and y = MU − 1) as in `check` (0.25 texel: √ of a vanishing
        // discriminant), 10⁻² texel elsewhere. The degenerate ground half at r = bottom is
        // skipped, as there.
        let u = multiple_uvwz(&planet, t.r, t.mu, t.mu_s, t.nu, t.ray_hits_ground, &sizes);
        let ul = multiple_uvwz(&planet, l.r, l.mu, l.mu_s, l.nu, l.ray_hits_ground, &sizes);
        let grazing = id[1] == 0 || id[1] == sizes.inscatter_mu - 1;
        let tolerance = if grazing { 0.25 } else { 1e-2 };
        let n = sizes.inscatter_mu as f64;
        if !(id[2] == 0 && t.ray_hits_ground) {
            worst_coord = worst_coord.max(((coords[1] as f64 - u[2]) * n).abs());
            assert!(((coords[1] as f64 - u[2]) * n).abs() < tolerance, "texel {id:?}: μ coordinate {} vs {}", coords[1], u[2]);
        }
        if l.ray_hits_ground {
            assert!(((lift[2] as f64 - ul[2]) * n).abs() < tolerance, "lifted texel {id:?}: μ coordinate {} vs {}", lift[2], ul[2]);
        }
    }
    println!("multiple mapping: worst |Δμ| {worst_mu:.2e}, ray length {worst_length:.2e} relative, μ coordinate {worst_coord:.2e} texel");
}
