//! The inscatter normalization is written twice, in Rust (runtime/src/table/normalization.rs) and in
//! WGSL (runtime/shaders/normalization.wgsl). This evaluates the WGSL on the GPU for the ray of
//! every texel of a table (day, sunset and twilight suns, ground and sky rays, every height)
//! and compares it with the Rust. Tolerance: 10⁻³ relative where the model is above 10⁻⁶ of
//! its largest value over the same channel — the bakes' GPU-vs-CPU agreement target, which an
//! f32 evaluation of the same closed form (sums of 16-node Simpson columns, a quadratic for each
//! shadow cone, the sun-attenuated model's table reads) meets with margin; smaller values are rays almost wholly in the umbra, where
//! a 1 m shift of the cone's end (an f32 ulp of r) changes the model by its own size and the
//! stored ratio is 0 anyway. Views within 0.8° of the sun axis are left out, as in the cone
//! test below: the shadow's crossing is ill-conditioned there (kilometres per f32 ulp of ν).

use skylut::lut::planet_for;
use skylut::mapping::{inscatter_texel, InscatterTexel, LutSizes};
use skylut::normalization::{inscatter_normalization, mie_vertical_column, InscatterEncoding, InscatterNorm};
use skylut::{Atmosphere, Precision};
use skylut_baker::bake::gpu_bake::run_probe;
use skylut_baker::BakeOptions;

const ENTRY: &str = r#"
@group(1) @binding(1) var norm_out: texture_storage_3d<rgba32float, write>;
@group(1) @binding(2) var mie_out: texture_storage_3d<rgba32float, write>;

@compute @workgroup_size(8, 8, 1)
fn probe(@builtin(global_invocation_id) id: vec3<u32>) {
    let s = bake.sizes.inscatter;
    if (id.x >= s.x * s.y || id.y >= s.z || id.z >= s.w) {
        return;
    }
    let p = bake_planet();
    let t = inscatter_texel(p, id, bake.sizes);
    // Both models take their sunlight from the table (the plain one at the viewer of ground
    // rays, the sun-attenuated one at its nodes).
    let c0 = 8000.0;
    let model = bake_normalization_model(c0);
    let n = inscatter_normalization(p, model, t.r, t.h0, t.mu, t.mu_s, t.nu, t.hits_ground, t.ray_length);
    textureStore(norm_out, id, vec4<f32>(n.rayleigh, 0.0));
    textureStore(mie_out, id, vec4<f32>(n.mie, 0.0));
}
"#;

/// Bound for the few rays (at most 1 in 10⁴ values) beyond 10⁻³: the sun-attenuated model's
/// 9 nodes per side do not resolve a piece that ends in the dense air at the ground (Mie scale
/// height 1.2 km), so its value moves with the piece's end; the cone test below lets f32 place
/// a penumbra's end 5·10⁻⁵·d + 2 m (24 m on a 450 km ray) from f64's, which moves the end
/// node's integrand by e^{24·|μ|/1200} − 1 ≈ 0.4 % for |μ| = 0.2 and the other nodes' spacing
/// with it. Measured: 9.2·10⁻³ on one ground ray ending in the penumbra 4° from the sun axis
/// (2 of 60 541 values beyond 10⁻³). 2 %: about twice that, still far below the 10–60 %
/// twilight errors the sun-attenuated model removed.
const CUT_PLACEMENT_BOUND: f64 = 2e-2;

const SIZES: LutSizes = LutSizes { optical_depth_mu: 64, optical_depth_r: 16, inscatter_nu: 4, inscatter_mu_s: 16, inscatter_mu: 32, inscatter_r: 8 };

#[test]
fn wgsl_normalization_matches_rust() {
    let Some(gpu) = skylut_baker::gpu::gpu_for_tests() else { return };
    let atmosphere = Atmosphere::earth();
    let encodings = [
        InscatterEncoding::default(),
        InscatterEncoding { sun_model: false, ..InscatterEncoding::default() },
        InscatterEncoding { shadow_model: false, geometric_sun: true, sun_model: false },
    ];
    for encoding in encodings {
        let options = BakeOptions { sizes: SIZES, precision: Precision::Float, encoding, ..BakeOptions::default() };
        let extent = SIZES.inscatter_extent();
        let out = run_probe(&gpu, &atmosphere, &options, ENTRY, "probe", extent, 2).expect("probe shader");
        let planet = planet_for(&atmosphere, &options.domain);
        let model = skylut::normalization::NormalizationModel {
            planet,
            reference_column: 8000.0,
            rayleigh_scattering: atmosphere.rayleigh_scattering,
            sun_angular_radius: atmosphere.sun_angular_radius,
            mie_column: mie_vertical_column(&atmosphere),
            mie_extinction: atmosphere.mie_extinction,
            sun_attenuation: atmosphere.sun_attenuation,
            encoding,
        };
        // The sun-attenuated model reads the optical-depth table: the probe's is the GPU's pass
        // 1, and so is the Rust side's (a GPU bake of the same options: the same shader on the
        // same device). The CPU bake's table differs from it by ~10⁻⁴ of a grazing sun ray's
        // optical depth of ~40 in blue: 10⁻² of N there, the bakes' difference, not the model's.
        let (tables, _) = skylut_baker::bake_gpu(&gpu, &atmosphere, &options).expect("GPU bake");
        let optical_depth_to_top = |r: f64, mu: f64| tables.optical_depth_to_top(r, mu);
        let [w, h, _] = extent;
        let norm_at = |r: f64, mu: f64, mu_s: f64, nu: f64, t: &InscatterTexel| {
            inscatter_normalization(&model, &optical_depth_to_top, r, mu, mu_s, nu, t.ray_hits_ground, t.ray_length)
        };
        let want: Vec<InscatterNorm> = (0..out[0].len() as u32)
            .map(|i| {
                let t = inscatter_texel(&planet, [i % w, (i / w) % h, i / (w * h)], &SIZES);
                norm_at(t.r, t.mu, t.mu_s, t.nu, &t)
            })
            .collect();
        let (mut worst, mut compared, mut outside) = (0.0f64, 0, 0);
        let mut failures = Vec::new();
        for (table, got_table) in out.iter().enumerate() {
            let value = |n: &InscatterNorm| if table == 0 { n.rayleigh } else { n.mie };
            let largest: [f64; 3] = std::array::from_fn(|c| want.iter().map(|v| value(v)[c]).fold(0.0, f64::max));
            for (i, (got, want)) in got_table.iter().zip(&want).enumerate() {
                let want = value(want);
                let t = inscatter_texel(&planet, [i as u32 % w, (i as u32 / w) % h, i as u32 / (w * h)], &SIZES);
                if 1.0 - t.nu * t.nu < 2e-4 {
                    continue;
                }
                for c in 0..3 {
                    if want[c] < 1e-6 * largest[c] {
                        continue;
                    }
                    let e = (got[c] as f64 - want[c]).abs() / want[c];
                    compared += 1;
                    worst = worst.max(e);
                    if e >= 1e-3 {
                        outside += 1;
                    }
                    if e >= CUT_PLACEMENT_BOUND {
                        failures.push(format!("table {table} texel {i} channel {c}: WGSL {} vs Rust {} ({t:?})", got[c], want[c]));
                    }
                }
            }
        }
        println!("{encoding:?}: {compared} values, worst relative difference {worst:.2e}, {outside} beyond 1e-3");
        assert!(failures.is_empty(), "{encoding:?}: {} of {compared} values differ by ≥ {CUT_PLACEMENT_BOUND}:\n{}", failures.len(), failures[..failures.len().min(12)].join("\n"));
        assert!(outside * 10_000 <= compared, "{encoding:?}: {outside} of {compared} values differ by ≥ 1e-3 (at most 1 in 10⁴ may)");
        assert!(compared > 20_000);
    }
}

const CONES: &str = r#"
@group(1) @binding(1) var umbra_out: texture_storage_3d<rgba32float, write>;
@group(1) @binding(2) var penumbra_out: texture_storage_3d<rgba32float, write>;

@compute @workgroup_size(8, 8, 1)
fn probe(@builtin(global_invocation_id) id: vec3<u32>) {
    let s = bake.sizes.inscatter;
    if (id.x >= s.x * s.y || id.y >= s.z || id.z >= s.w) {
        return;
    }
    let p = bake_planet();
    let t = inscatter_texel(p, id, bake.sizes);
    let d = max(t.ray_length, MIN_RAY_LENGTH);
    let alpha = bake.atmosphere.sun_angular_radius;
    textureStore(umbra_out, id, vec4<f32>(shadow_cone_interval(t.r, t.h0, t.mu, t.mu_s, t.nu, p.bottom_radius, d, alpha), d));
    textureStore(penumbra_out, id, vec4<f32>(shadow_cone_interval(t.r, t.h0, t.mu, t.mu_s, t.nu, p.bottom_radius, d, -alpha), d));
}
"#;

/// The umbra and penumbra intervals of every texel's ray: the same pieces in both languages
/// (the bakes cut their quadrature there, so a missing cut on one side shows as a quadrature
/// difference). Ends within 5·10⁻⁵ of the ray length + 2 m (f32 of distances up to 2 000 km;
/// the rays grazing the ground, whose perigee f32 places within metres, reach 4·10⁻⁵), or
/// both sides empty; an interval shorter than that tolerance may be missing on one side.
/// Views within 0.8° of the sun axis (1 − ν² < 2·10⁻⁴) are left out: there the ray meets the
/// cone's side at a grazing angle and its crossing moves by ~t·δν/(1 − ν²) — kilometres for
/// the 10⁻⁷ by which f32 holds ν — on both sides of a boundary the sunlight crosses gradually.
#[test]
fn wgsl_shadow_cones_match_rust() {
    let Some(gpu) = skylut_baker::gpu::gpu_for_tests() else { return };
    // This file's grid and the GPU-vs-CPU bake test's (tests/tests/gpu_vs_cpu.rs).
    for sizes in [SIZES, LutSizes { inscatter_mu_s: 8, inscatter_r: 8, ..SIZES }] {
        check_cones(&gpu, sizes);
    }
}

fn check_cones(gpu: &skylut_baker::gpu::Gpu, sizes: LutSizes) {
    let atmosphere = Atmosphere::earth();
    let options = BakeOptions { sizes, precision: Precision::Float, ..BakeOptions::default() };
    let extent = sizes.inscatter_extent();
    let out = run_probe(gpu, &atmosphere, &options, CONES, "probe", extent, 2).expect("probe shader");
    let planet = planet_for(&atmosphere, &options.domain);
    let [w, h, _] = extent;
    let mut failures = Vec::new();
    let mut non_empty = 0;
    for i in 0..out[0].len() as u32 {
        let t = inscatter_texel(&planet, [i % w, (i / w) % h, i / (w * h)], &sizes);
        let d = t.ray_length.max(skylut::normalization::MIN_RAY_LENGTH);
        if 1.0 - t.nu * t.nu < 2e-4 {
            continue;
        }
        for (k, alpha) in [atmosphere.sun_angular_radius, -atmosphere.sun_angular_radius].into_iter().enumerate() {
            let want = skylut::normalization::shadow_cone_interval(t.r, t.mu, t.mu_s, t.nu, atmosphere.bottom_radius, d, alpha);
            let g = out[k][i as usize];
            let got = (g[2] > 0.0).then_some((g[0] as f64, g[1] as f64));
            let tolerance = 5e-5 * d + 2.0;
            let ok = match (got, want) {
                (None, None) => true,
                (Some((a, b)), Some((x, y))) => (a - x).abs() < tolerance && (b - y).abs() < tolerance,
                (Some((a, b)), None) | (None, Some((a, b))) => b - a < tolerance,
            };
            non_empty += want.is_some() as usize;
            if !ok {
                failures.push(format!("texel {i} cone {k}: WGSL {got:?} vs Rust {want:?} ({t:?})"));
            }
        }
    }
    assert!(non_empty > 1000, "{non_empty}");
    assert!(failures.is_empty(), "{} of {} cones differ:\n{}", failures.len(), 2 * out[0].len(), failures[..failures.len().min(10)].join("\n"));
}
