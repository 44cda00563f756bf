//! The per-pixel ray-marching baseline (`skylut_baker::raymarch`, `runtime/shaders/raymarch.wgsl`):
//! it converges to the float64 reference as its step counts grow, its WGSL twin draws the same
//! pixels as the CPU code, and the matched-error study is deterministic and picks what it says.

use skylut::glam::Vec3;
use skylut::render::HeadlessGpu;
use skylut::{Atmosphere, Projection, SkyView};
use skylut_baker::accuracy::{reference_samples, standard_queries};
use skylut_baker::raymarch::{matched_error_study_with, raymarch_sample, RaymarchAtmosphere, RaymarchSteps};
use skylut_baker::raymarch_gpu::{self, RaymarchRenderer};
use skylut_baker::reference::sky_sample;
use skylut_baker::Samples;

/// (height m, view zenith °, sun zenith °, azimuth °): daytime rays up, oblique, to the ground,
/// near the horizon, from the mesosphere, and with the paper's model.
const RAYS: [(f64, f64, f64, f64); 6] = [
    (0.0, 0.0, 30.0, 0.0),
    (1000.0, 60.0, 60.0, 90.0),
    (10_000.0, 120.0, 45.0, 45.0),
    (200.0, 80.0, 70.0, 150.0),
    (50_000.0, 95.0, 20.0, 10.0),
    (3000.0, 45.0, 85.0, 170.0),
];

fn cosines(&(_, zenith, sun_zenith, azimuth): &(f64, f64, f64, f64)) -> (f64, f64, f64) {
    let mu = zenith.to_radians().cos();
    let mu_s = sun_zenith.to_radians().cos();
    (mu, mu_s, skylut::geometry::view_sun_cosine(mu, mu_s, azimuth.to_radians()))
}

fn max_relative(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|c| (a[c] - b[c]).abs() / b[c]).fold(0.0, f64::max)
}

/// The midpoint rule's error is O(Δt²): from 32 × 8 on (at 8 × 2 the steps, 12–200 km, are
/// longer than the densities' scale lengths along these rays, the asymptotic regime has not
/// begun, and the first refinement gains only 5–11×), each 4× refinement of both counts must
/// cut the error at least 8× (16× in theory, measured 13–34×; a first-order bug — e.g. the transmittance
/// taken at a step's start instead of its midpoint, O(Δt) — would give 4×), until the error
/// reaches the f32 floor (3·10⁻⁵ covers ~N·ε accumulated over 2048 terms, ε = 6·10⁻⁸, with the
/// exp of optical depths up to ~1). At 2048 × 512 the error bound: the midpoint rule's relative
/// error for an exponential of scale length L along the ray over steps Δt is (Δt/L)²/24; the
/// worst case here is the 80° ray (~700 km, Δt ≈ 340 m) through the Mie layer, whose scale
/// length along that ray is H_M/cos 80° ≈ 1.2 km / 0.17 ≈ 7 km: 10⁻⁴, so 5·10⁻⁴ with margin
/// for the ozone tent's kinks and the sun rays.
#[test]
fn cpu_ray_march_converges_to_the_reference() {
    for atmosphere in [Atmosphere::earth(), Atmosphere::paper()] {
        for ray in &RAYS {
            let (mu, mu_s, nu) = cosines(ray);
            let want = sky_sample(&atmosphere, ray.0, mu, mu_s, nu, None, Samples::REFERENCE);
            let ladder = [(32, 8), (128, 32), (512, 128), (2048, 512)];
            let errors: Vec<f64> = ladder
                .iter()
                .map(|&(n, m)| max_relative(raymarch_sample(&atmosphere, ray.0, mu, mu_s, nu, RaymarchSteps::new(n, m)).radiance, want.radiance))
                .collect();
            println!("{ray:?}: {}", errors.iter().map(|e| format!("{e:.2e}")).collect::<Vec<_>>().join(" "));
            for (k, pair) in errors.windows(2).enumerate() {
                // Once at the f32 floor (≤ 3·10⁻⁵) the error no longer has to fall.
                assert!(pair[1] <= pair[0] / 8.0 || pair[1] < 3e-5, "{ray:?}: error {:.3e} at {:?} -> {:.3e} at {:?}", pair[0], ladder[k], pair[1], ladder[k + 1]);
            }
            assert!(errors[errors.len() - 1] < 5e-4, "{ray:?}: error {:.3e} at 2048 x 512", errors[errors.len() - 1]);
            // Transmittance of the view ray: the same midpoint sum of the extinction.
            let t = raymarch_sample(&atmosphere, ray.0, mu, mu_s, nu, RaymarchSteps::new(2048, 1)).transmittance;
            assert!(max_relative(t, want.transmittance) < 1e-3, "{ray:?}: transmittance {t:?} vs {:?}", want.transmittance);
        }
    }
}

/// A 96 × 64 perspective view looking 5° above the horizon towards the sun (sky, the sun disk,
/// ground below the horizon), 16 × 8 steps.
fn test_view() -> SkyView {
    SkyView {
        projection: Projection::Perspective { vertical_fov_rad: 60f32.to_radians() },
        width: 96,
        height: 64,
        height_m: 500.0,
        orientation: SkyView::look_towards(0.3, 5f32.to_radians()),
        sun_direction: Vec3::new(0.3f32.sin() * 0.9, 0.3f32.cos() * 0.9, 0.2),
        exposure: 1.0,
    }
}

/// The WGSL ray march against its f32 CPU twin, pixel by pixel (sky, sun disk, ground). Both
/// evaluate the same f32 formulas in the same order; they differ by the GPU's exp/sqrt/asin
/// (Vulkan allows exp 3 + 2|x| ULP, so a few 10⁻⁶ relative for the optical depths here) and
/// by fused multiply-adds, accumulated over N·(M + 1) = 144 terms: 10⁻⁴ relative bounds that
/// with margin. Pixels whose ray lies within 10⁻³ rad of the horizon or of the sun disk's edge
/// are skipped: there one ULP of the direction flips ground/sky or disk/no disk.
#[test]
fn gpu_ray_march_matches_the_cpu_ray_march() {
    let Some(gpu) = skylut_baker::gpu::gpu_for_tests() else { return };
    let gpu = HeadlessGpu { device: gpu.device, queue: gpu.queue, adapter_info: gpu.adapter_info };
    for atmosphere in [Atmosphere::earth(), Atmosphere::paper()] {
        let renderer = RaymarchRenderer::new(&gpu.device, &atmosphere, wgpu::TextureFormat::Rgba32Float).unwrap();
        let sun = test_view().sun_direction.normalize();
        // A 2° view centred on the sun: its disk (0.27° in radius) covers ~10 pixels across.
        let sun_view = SkyView {
            projection: Projection::Perspective { vertical_fov_rad: 2f32.to_radians() },
            width: 32,
            height: 32,
            orientation: SkyView::look_orientation(sun, Vec3::Z),
            ..test_view()
        };
        let fisheye = SkyView { projection: Projection::Fisheye, width: 48, height: 48, orientation: SkyView::look_up(), ..test_view() };
        for view in [test_view(), fisheye, sun_view] {
            let steps = RaymarchSteps::new(16, 8);
            let got = raymarch_gpu::render_to_image(&gpu, &renderer, &view, steps).unwrap();
            let want = raymarch_gpu::render_cpu(&atmosphere, &view, steps);
            let alpha = atmosphere.sun_angular_radius as f32;
            let (mut worst, mut compared) = (0.0f64, 0);
            for y in 0..view.height {
                for x in 0..view.width {
                    let i = (y * view.width + x) as usize;
                    assert_eq!(got[i][3], want[i][3], "pixel ({x}, {y}) alpha");
                    let Some(dir) = skylut::render::pixel_direction(&view, x, y) else { continue };
                    let horizon = skylut::geometry::horizon_mu(atmosphere.bottom_radius + view.height_m as f64, atmosphere.bottom_radius);
                    let off_horizon = (dir.z as f64 - horizon).abs() > 1e-3;
                    let off_disk = (dir.angle_between(sun) - alpha).abs() > 1e-3;
                    if !(off_horizon && off_disk) {
                        continue;
                    }
                    for c in 0..3 {
                        let (g, w) = (got[i][c] as f64, want[i][c] as f64);
                        assert!(g.is_finite() && g >= 0.0, "pixel ({x}, {y}) = {g}");
                        let e = (g - w).abs() / w.max(1e-30);
                        worst = worst.max(e);
                        assert!(e < 1e-4, "pixel ({x}, {y}) channel {c}: gpu {g:e} cpu {w:e}");
                    }
                    compared += 1;
                }
            }
            println!("{:?}: {compared} pixels, max relative difference {worst:.2e}", view.projection);
            assert!(compared > view.width * view.height / 2, "too few pixels compared: {compared}");
        }
    }
}

#[test]
fn bad_steps_are_errors_naming_the_value() {
    assert!(RaymarchSteps::new(0, 4).validate().unwrap_err().contains("view steps = 0"));
    assert!(RaymarchSteps::new(4, 5000).validate().unwrap_err().contains("sun steps = 5000"));
    assert!(RaymarchSteps::new(4096, 1).validate().is_ok());
    let Some(gpu) = skylut_baker::gpu::gpu_for_tests() else { return };
    let gpu = HeadlessGpu { device: gpu.device, queue: gpu.queue, adapter_info: gpu.adapter_info };
    let renderer = RaymarchRenderer::new(&gpu.device, &Atmosphere::earth(), wgpu::TextureFormat::Rgba32Float).unwrap();
    let e = raymarch_gpu::render_to_image(&gpu, &renderer, &test_view(), RaymarchSteps::new(16, 0)).unwrap_err();
    assert!(e.to_string().contains("sun steps = 0"), "{e}");
    let e = raymarch_gpu::render_to_image(&gpu, &renderer, &SkyView { width: 0, ..test_view() }, RaymarchSteps::new(4, 2)).unwrap_err();
    assert!(e.to_string().contains("0x64"), "{e}");
}

/// The matched-error study on a small query set: its errors are the same on every run, its
/// rows are the relative errors of `raymarch_sample` it claims, and `matched` is the first row
/// with RMS and p99 at most the tables'.
#[test]
fn matched_error_study_is_deterministic_and_consistent() {
    let atmosphere = Atmosphere::earth();
    let sky = skylut::Sky::earth();
    let queries = standard_queries(40, atmosphere.bottom_radius);
    let reference = reference_samples(&atmosphere, &queries, Samples::REFERENCE);
    let ladder = [RaymarchSteps::new(4, 2), RaymarchSteps::new(32, 8), RaymarchSteps::new(256, 32)];
    let a = matched_error_study_with(&atmosphere, sky.luts(), &queries, &reference, &ladder);
    let b = matched_error_study_with(&atmosphere, sky.luts(), &queries, &reference, &ladder);
    println!("{}", a.to_markdown());
    assert_eq!(a.lut, b.lut);
    for (ra, rb) in a.rows.iter().zip(&b.rows) {
        assert_eq!((ra.n, ra.m, ra.rms, ra.p99, ra.max), (rb.n, rb.m, rb.rms, rb.p99, rb.max));
        assert!(ra.cpu_ns_per_sample > 0.0);
    }
    // Row 0's max recomputed independently through raymarch_sample.
    let mut max = 0.0f64;
    for (q, want) in queries.iter().zip(&reference).filter(|(q, _)| q.sun_zenith_deg <= 90.0) {
        let (mu, mu_s, nu) = q.cosines();
        let got = raymarch_sample(&atmosphere, q.height_m, mu, mu_s, nu, ladder[0]).radiance;
        max = max.max(max_relative(got, want.radiance));
    }
    assert_eq!(a.rows[0].max, max);
    let first = a.rows.iter().find(|r| r.rms <= a.lut.rms && r.p99 <= a.lut.p99).copied();
    assert_eq!(a.matched, first);
    // The 4 × 2 march is far worse than the tables (its steps are 25 km long).
    assert!(a.rows[0].rms > a.lut.rms, "{:?} vs {}", a.rows[0], a.lut);
    let _ = RaymarchAtmosphere::new(&atmosphere);
}

/// End to end: the ray-marched frame at 256 × 32 steps against `SkyRenderer`'s frame from the
/// default tables, same `SkyView` (so the shader's projection, orientation, sun, ground and
/// disk conventions are the renderer's). Each differs from the reference by its own error: over
/// the standard queries the tables' daytime sky radiance is off by at most 4.52 % and the
/// 256 × 32 march by at most 1.35 % (docs/BENCHMARKS.md), so the two frames must agree within
/// 6 % per pixel and channel — skipping, as above, pixels within 10⁻³ rad of the horizon or of
/// the sun disk's edge — and their RMS difference must stay below 1 % (the tables' RMS 0.34 %
/// plus the march's 0.16 %, with margin for this view's share of low-sun/horizon pixels).
#[test]
fn ray_marched_frame_matches_the_lut_frame() {
    let Some(gpu) = skylut_baker::gpu::gpu_for_tests() else { return };
    let gpu = HeadlessGpu { device: gpu.device, queue: gpu.queue, adapter_info: gpu.adapter_info };
    // The ray march is single scattering: compare it with the tables' single scattering (the
    // default set's multiple-scattering tables left out).
    let mut luts = skylut::Sky::earth().luts().clone();
    luts.set_multiple(None);
    let sky = skylut::Sky::new(luts);
    let atmosphere = sky.atmosphere();
    let lut = skylut::SkyRenderer::new(&gpu.device, &gpu.queue, sky.luts(), wgpu::TextureFormat::Rgba32Float).unwrap();
    let march = RaymarchRenderer::new(&gpu.device, atmosphere, wgpu::TextureFormat::Rgba32Float).unwrap();
    let view = SkyView { width: 48, height: 32, ..test_view() };
    let want = gpu.render_to_image(&lut, &view).unwrap();
    let got = raymarch_gpu::render_to_image(&gpu, &march, &view, RaymarchSteps::new(256, 32)).unwrap();
    let sun = view.sun_direction.normalize();
    let alpha = atmosphere.sun_angular_radius as f32;
    let horizon = skylut::geometry::horizon_mu(atmosphere.bottom_radius + view.height_m as f64, atmosphere.bottom_radius);
    let mut errors = Vec::new();
    for y in 0..view.height {
        for x in 0..view.width {
            let dir = skylut::render::pixel_direction(&view, x, y).unwrap();
            if (dir.z as f64 - horizon).abs() <= 1e-3 || (dir.angle_between(sun) - alpha).abs() <= 1e-3 {
                continue;
            }
            let i = (y * view.width + x) as usize;
            for c in 0..3 {
                let (g, w) = (got[i][c] as f64, want[i][c] as f64);
                let e = (g - w).abs() / w;
                assert!(e < 0.06, "pixel ({x}, {y}) channel {c}: ray march {g:e}, tables {w:e}");
                errors.push(e);
            }
        }
    }
    let stats = skylut_baker::accuracy::ErrorStats::of(&errors);
    println!("ray march 256 x 32 vs tables, {} values: {stats}", errors.len());
    assert!(stats.rms < 0.01, "{stats}");
}
