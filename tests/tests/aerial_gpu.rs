//! The aerial-perspective GPU pass (runtime/src/gpu/aerial_gpu.rs, runtime/shaders/aerial.wgsl,
//! runtime/shaders/aerial_pass.wgsl) against its CPU twin: per pixel, the CPU side is
//! `skylut::aerial::aerial_perspective` (f64) for the view direction of
//! `skylut::render::pixel_direction`, applied as T·L₀ + L_in (`skylut::aerial_gpu::apply_cpu`).
//!
//! GPU tests follow `skylut_baker::gpu::gpu_for_tests()`: without an adapter they print
//! `skipping` and pass, except with `CI=true`, where they fail.
//!
//! **Tolerance.** Both sides evaluate the same formulas on the same table texels with the same
//! manual filtering, the GPU in f32 and the CPU in f64 (see tests/tests/render.rs for the f32
//! budget of a lookup: ≲ 10⁻⁵ relative in the mapped coordinates, ~10⁻⁶ absolute in τ). The
//! aerial modes add differences of two lookups — S(x) − T·S(p) and τ(x) − τ(p) — whose f32
//! error is amplified by their conditioning κ = (S(x) + T·S(p))/(S(x) − T·S(p)); the Lut mode
//! gives such segments (short ones) to the closed form, so κ stays ≲ 10² where the difference
//! keeps weight. We allow, per channel, |gpu − cpu| ≤ 10⁻³·|cpu| + 10⁻⁵·max (the sky
//! renderer's tolerance), `max` the largest CPU value of the image (T·L₀ + L_in, and L_in
//! alone in a second image with L₀ = 0), and print the measured worst relative error and
//! worst err/allowed per image and mode (measured on lavapipe: worst relative 2.6·10⁻⁵ Paper,
//! 1.4·10⁻⁴ Exponential, 4.8·10⁻⁴ Lut — the Lut mode's within 0.5° of the horizon; at most
//! 0.44 of the allowance). Excluded, and counted: pixels whose ray is within 10⁻³ rad of the
//! horizon (f32 and f64 may disagree on whether it hits the ground, which changes the
//! segment's length, and the tables are steepest there) — none in the panoramas, 84 of each
//! horizon-straddling image (0.04° pixels).

use skylut::aerial::{AerialMode, HORIZON_BAND, EXPONENTIAL_PIECES};
use skylut::aerial_gpu::{apply_cpu, AerialRenderer, AERIAL_WGSL};
use skylut::render::glam::Vec3;
use skylut::render::{pixel_direction, HeadlessGpu, Projection, SkyView};
use skylut::Sky;
use std::time::Instant;

/// 10⁻³ rad: see the module docs.
const HORIZON_EXCLUSION: f64 = 1e-3;

fn gpu() -> Option<HeadlessGpu> {
    let _policy = skylut_baker::gpu::gpu_for_tests()?;
    let gpu = HeadlessGpu::new().expect("gpu_for_tests found an adapter, so must HeadlessGpu");
    println!("adapter {}", gpu.describe());
    Some(gpu)
}

fn sun_dir(zenith_deg: f32, azimuth_deg: f32) -> Vec3 {
    let (z, a) = (zenith_deg.to_radians(), azimuth_deg.to_radians());
    Vec3::new(z.sin() * a.sin(), z.sin() * a.cos(), z.cos())
}

fn panorama(height_m: f32, sun_zenith_deg: f32) -> SkyView {
    SkyView {
        projection: Projection::Panorama,
        width: 48,
        height: 24,
        height_m,
        orientation: skylut::render::glam::Quat::IDENTITY,
        sun_direction: sun_dir(sun_zenith_deg, 40.0),
        exposure: 1.0,
    }
}

/// What a pixel's distance is: 0, +∞, 10³⁰ (sky), or log-spaced over [min, max] m.
fn distances(view: &SkyView, min: f32, max: f32) -> Vec<f32> {
    let mut out = Vec::new();
    for y in 0..view.height {
        for x in 0..view.width {
            let k = (x * 7 + y * 3) % 23;
            out.push(match k {
                0 => 0.0,
                1 => f32::INFINITY,
                2 => 1e30,
                _ => min * (max / min).powf((k - 3) as f32 / 19.0),
            });
        }
    }
    out
}

/// How closely an f32 GPU lookup of the multiple-scattering table agrees with the f64 CPU one,
/// relative to the value (measured ~10⁻⁴: coordinates rounded to f32, weights in f32). The
/// lut mode adds a segment's multiple scattering as M(x) − T·M(p), a difference of two
/// whole-ray lookups not blended with any closed form, so for a short segment near the
/// ground (25 m: the difference is 1/500 of each lookup) the GPU and CPU may differ by this
/// fraction of M(x) + T·M(p).
const MULTIPLE_LOOKUP_AGREEMENT: f64 = 2e-4;

/// M(x) + M(p) of the pixel's segment of `distance` m (W m⁻² sr⁻¹ nm⁻¹; 0 for a viewer above
/// the atmosphere, whose segments start far away), per channel.
fn multiple_magnitude(sky: &Sky, view: &SkyView, x: u32, y: u32, distance: f64) -> [f64; 3] {
    use skylut::geometry::{distance_to_bottom, distance_to_top, radius_along_ray, ray_hits_ground, sun_mu_along_ray};
    let (luts, a) = (sky.luts(), sky.atmosphere());
    let Some(dir) = pixel_direction(view, x, y) else { return [0.0; 3] };
    let r = a.bottom_radius + view.height_m as f64;
    if r >= a.top_radius {
        return [0.0; 3];
    }
    let (v, s) = (dir.as_dvec3().normalize(), view.sun_direction.as_dvec3().normalize());
    let (mu, mu_s, nu) = (v.z, s.z, v.dot(s).clamp(-1.0, 1.0));
    let hits = ray_hits_ground(r, mu, a.bottom_radius);
    let full = if hits { distance_to_bottom(r, mu, a.bottom_radius) } else { distance_to_top(r, mu, a.top_radius) };
    let d = distance.min(full);
    let r_p = radius_along_ray(r, mu, d);
    let (mu_p, mu_s_p) = (((r * mu + d) / r_p).clamp(-1.0, 1.0), sun_mu_along_ray(r, mu_s, nu, d, r_p));
    let (m_x, m_p) = (luts.multiple_radiance(r, mu, mu_s, nu, hits), luts.multiple_radiance(r_p, mu_p, mu_s_p, nu, hits));
    std::array::from_fn(|c| m_x[c] + m_p[c])
}

/// Rays within HORIZON_EXCLUSION (rad) of the horizon: the excluded pixels.
fn near_horizon(sky: &Sky, view: &SkyView, x: u32, y: u32) -> bool {
    let a = sky.atmosphere();
    let Some(dir) = pixel_direction(view, x, y) else { return false };
    let r = a.bottom_radius + view.height_m as f64;
    let mu_h = -((r - a.bottom_radius) * (r + a.bottom_radius)).max(0.0).sqrt() / r;
    let mu = dir.as_dvec3().normalize().z;
    (mu.acos() - mu_h.acos()).abs() < HORIZON_EXCLUSION
}

#[derive(Default)]
struct Stats {
    compared: usize,
    excluded: usize,
    worst_relative: f64,
    worst_scaled: f64,
    worst_pixel: String,
}

/// Compares one GPU image with its CPU twin; returns the stats and panics past the tolerance.
#[allow(clippy::too_many_arguments)]
fn compare(sky: &Sky, view: &SkyView, what: &str, gpu: &[[f32; 4]], cpu: &[[f32; 4]], colour: &[[f32; 4]], distance: &[f32], mode: AerialMode) -> Stats {
    let lut_mode = mode == AerialMode::Lut;
    let max = cpu.iter().flat_map(|p| p[..3].iter()).fold(0f32, |m, &v| m.max(v)) as f64;
    let mut stats = Stats::default();
    for y in 0..view.height {
        for x in 0..view.width {
            let i = (y * view.width + x) as usize;
            let (g, c) = (gpu[i], cpu[i]);
            assert!(g.iter().all(|v| v.is_finite() && *v >= 0.0), "{what}: pixel ({x}, {y}) = {g:?}");
            let d = distance[i];
            if d == 0.0 || d >= 1e30 {
                assert_eq!(g, colour[i], "{what}: pixel ({x}, {y}) of distance {d} must keep its colour");
                continue;
            }
            if near_horizon(sky, view, x, y) {
                stats.excluded += 1;
                continue;
            }
            stats.compared += 1;
            let multiple = if lut_mode { multiple_magnitude(sky, view, x, y, d as f64) } else { [0.0; 3] };
            for k in 0..4 {
                let (g, c) = (g[k] as f64, c[k] as f64);
                let err = (g - c).abs();
                let allowed = 1e-3 * c.abs() + 1e-5 * max + if k < 3 { MULTIPLE_LOOKUP_AGREEMENT * multiple[k] } else { 0.0 };
                if c.abs() > 1e-3 * max {
                    stats.worst_relative = stats.worst_relative.max(err / c.abs());
                }
                if err / allowed > stats.worst_scaled {
                    stats.worst_scaled = err / allowed;
                    stats.worst_pixel = format!("({x}, {y}) d {d} m ch {k}: gpu {g:.6e} cpu {c:.6e}");
                }
                assert!(
                    err <= allowed,
                    "{what}: pixel ({x}, {y}) distance {d} m dir {:?} channel {k}: gpu {g} cpu {c} (err {err:.3e}, allowed {allowed:.3e})",
                    pixel_direction(view, x, y)
                );
            }
        }
    }
    stats
}

#[test]
fn wgsl_constants_match_the_rust_ones() {
    assert!(AERIAL_WGSL.contains(&format!("const AERIAL_EXPONENTIAL_PIECES: u32 = {EXPONENTIAL_PIECES}u;")));
    assert!(AERIAL_WGSL.contains(&format!("const AERIAL_HORIZON_BAND: f32 = {HORIZON_BAND};")));
}

#[test]
fn gpu_matches_cpu_for_every_mode() {
    let Some(gpu) = gpu() else { return };
    let sky = Sky::earth();
    let luts = sky.luts();
    let mut views = Vec::new();
    for height in [10.0f32, 2000.0] {
        for sun_zenith in [30.0f32, 85.0] {
            views.push((panorama(height, sun_zenith), distances(&panorama(height, sun_zenith), 1.0, 200e3)));
        }
    }
    // Around the horizon: a 1° camera centred on the horizon's dip, 0.04° per pixel, so that
    // rows fall inside the Lut mode's horizon band (±0.23°) and on both sides of the horizon.
    for height in [10.0f32, 2000.0] {
        for sun_zenith in [30.0f32, 85.0] {
            let dip = (6360e3f32 / (6360e3 + height)).acos();
            let view = SkyView {
                projection: Projection::Perspective { vertical_fov_rad: 1f32.to_radians() },
                orientation: SkyView::look_towards(0.5, -dip),
                ..panorama(height, sun_zenith)
            };
            views.push((view, distances(&view, 1.0, 200e3)));
        }
    }
    // A viewer in space (300 km): distances long enough to reach into the atmosphere.
    let space = panorama(300e3, 60.0);
    views.push((space, distances(&space, 1e3, 3e6)));
    for mode in AerialMode::ALL {
        let t = Instant::now();
        let renderer = AerialRenderer::new(&gpu.device, &gpu.queue, luts, mode, wgpu::TextureFormat::Rgba32Float)
            .expect("build the aerial renderer");
        println!("{mode}: renderer built in {:.2} s", t.elapsed().as_secs_f64());
        let mut total = Stats::default();
        for (view, distance) in &views {
            let n = distance.len();
            for (label, colour) in [("T·L0 + L_in", vec![[0.05f32, 0.04, 0.03, 1.0]; n]), ("L_in", vec![[0.0f32, 0.0, 0.0, 0.5]; n])] {
                let g = renderer.apply_to_image(&gpu, view, &colour, distance).expect("apply");
                let c = apply_cpu(luts, mode, view, &colour, distance);
                let what = format!("{mode} h {} m sun {:?} {label}", view.height_m, view.sun_direction);
                let s = compare(&sky, view, &what, &g, &c, &colour, distance, mode);
                println!(
                    "  {what}: {} compared, {} excluded (horizon), worst relative {:.2e}, worst err/allowed {:.3} at {}",
                    s.compared, s.excluded, s.worst_relative, s.worst_scaled, s.worst_pixel
                );
                total.compared += s.compared;
                total.excluded += s.excluded;
                total.worst_relative = total.worst_relative.max(s.worst_relative);
                total.worst_scaled = total.worst_scaled.max(s.worst_scaled);
            }
        }
        println!(
            "{mode}: {} pixel-images compared, {} excluded, worst relative {:.2e}, worst err/allowed {:.3}",
            total.compared, total.excluded, total.worst_relative, total.worst_scaled
        );
    }
}

#[test]
fn aerial_perspective_dims_and_brightens_with_distance() {
    // Physics sanity through the pass: a black scene gains inscatter with distance, a bright
    // one loses light; both grow monotonically along a ray in the Lut mode.
    let Some(gpu) = gpu() else { return };
    let sky = Sky::earth();
    // A 10×1 strip of a narrow camera (0.1 mrad): every pixel looks 60° up, towards azimuth
    // 0.3 rad, at distances 100 m·2^i (to 51 km, where the ray is still inside the air).
    let view = SkyView {
        projection: Projection::Perspective { vertical_fov_rad: 1e-4 },
        width: 10,
        height: 1,
        orientation: SkyView::look_towards(0.3, 60f32.to_radians()),
        ..panorama(10.0, 45.0)
    };
    let renderer = AerialRenderer::new(&gpu.device, &gpu.queue, sky.luts(), AerialMode::Lut, wgpu::TextureFormat::Rgba32Float).unwrap();
    let n = 10;
    let distance: Vec<f32> = (0..n).map(|i| 100.0 * 2f32.powi(i as i32)).collect();
    let black = renderer.apply_to_image(&gpu, &view, &vec![[0.0, 0.0, 0.0, 1.0]; n], &distance).unwrap();
    let bright = renderer.apply_to_image(&gpu, &view, &vec![[10.0, 10.0, 10.0, 1.0]; n], &distance).unwrap();
    for i in 1..n {
        for k in 0..3 {
            assert!(black[i][k] > black[i - 1][k], "inscatter grows with distance: {:?} then {:?}", black[i - 1], black[i]);
            assert!(bright[i][k] < bright[i - 1][k], "a bright scene dims with distance");
        }
    }
    // Blue scatters more: a distant black scene turns blue.
    assert!(black[n - 1][2] > black[n - 1][0], "{:?}", black[n - 1]);
}

#[test]
fn rgba16float_inputs_and_targets_work() {
    let Some(gpu) = gpu() else { return };
    let sky = Sky::earth();
    let view = panorama(10.0, 30.0);
    let (w, h) = (view.width, view.height);
    let renderer = AerialRenderer::new(&gpu.device, &gpu.queue, sky.luts(), AerialMode::Exponential, wgpu::TextureFormat::Rgba16Float).unwrap();
    let make = |format, usage| {
        gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let input = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST;
    let colour = make(wgpu::TextureFormat::Rgba16Float, input);
    let depth = make(wgpu::TextureFormat::R32Float, input);
    let target = make(wgpu::TextureFormat::Rgba16Float, wgpu::TextureUsages::RENDER_ATTACHMENT);
    let v = |t: &wgpu::Texture| t.create_view(&wgpu::TextureViewDescriptor::default());
    renderer.apply(&gpu.device, &gpu.queue, &v(&colour), &v(&depth), &v(&target), &view).expect("rgba16float works");
    // A wrong format or size is refused, not a panic.
    let wrong = make(wgpu::TextureFormat::Rgba32Float, wgpu::TextureUsages::RENDER_ATTACHMENT);
    assert!(renderer.apply(&gpu.device, &gpu.queue, &v(&colour), &v(&depth), &v(&wrong), &view).is_err());
    let small = SkyView { width: w - 1, ..view };
    assert!(renderer.apply(&gpu.device, &gpu.queue, &v(&colour), &v(&depth), &v(&target), &small).is_err());
}

/// 1920×1080 timing per mode, one warm call each (GPU work only: inputs already uploaded).
/// `cargo test --release -p skylut-tests --test aerial_gpu -- --ignored --nocapture`.
#[test]
#[ignore]
fn time_1080p() {
    let Some(gpu) = gpu() else { return };
    let sky = Sky::earth();
    let view = SkyView {
        projection: Projection::Perspective { vertical_fov_rad: 60f32.to_radians() },
        width: 1920,
        height: 1080,
        height_m: 300.0,
        orientation: SkyView::look_towards(0.3, -0.05),
        sun_direction: sun_dir(60.0, 0.0),
        exposure: 1.0,
    };
    let (w, h) = (view.width, view.height);
    let n = (w * h) as usize;
    // Distances from 10 m to 100 km over the image, the top quarter sky.
    let distance: Vec<f32> = (0..n)
        .map(|i| {
            let (x, y) = ((i as u32 % w) as f32, (i as u32 / w) as f32);
            if y < h as f32 / 4.0 { f32::INFINITY } else { 10.0 * 1e4f32.powf(((x + y) / (w + h) as f32).fract()) }
        })
        .collect();
    let colour = vec![[0.05f32, 0.04, 0.03, 1.0]; n];
    let make = |format, usage| {
        gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let input = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST;
    let colour_tex = make(wgpu::TextureFormat::Rgba32Float, input);
    let depth_tex = make(wgpu::TextureFormat::R32Float, input);
    let target_tex = make(wgpu::TextureFormat::Rgba32Float, wgpu::TextureUsages::RENDER_ATTACHMENT);
    let write = |t: &wgpu::Texture, bytes: &[u8], texel: u32| {
        gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo { texture: t, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            bytes,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(w * texel), rows_per_image: Some(h) },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
    };
    write(&colour_tex, &bytes(colour.iter().flatten().copied()), 16);
    write(&depth_tex, &bytes(distance.iter().copied()), 4);
    let v = |t: &wgpu::Texture| t.create_view(&wgpu::TextureViewDescriptor::default());
    let (cv, dv, tv) = (v(&colour_tex), v(&depth_tex), v(&target_tex));
    for mode in AerialMode::ALL {
        let renderer = AerialRenderer::new(&gpu.device, &gpu.queue, sky.luts(), mode, wgpu::TextureFormat::Rgba32Float).unwrap();
        let run = || {
            let t = Instant::now();
            renderer.apply(&gpu.device, &gpu.queue, &cv, &dv, &tv, &view).unwrap();
            gpu.device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
            t.elapsed().as_secs_f64()
        };
        let cold = run();
        let warm = run();
        println!("{mode}: 1920x1080 apply {:.1} ms warm ({:.1} ms first call)", warm * 1e3, cold * 1e3);
    }
}

fn bytes(v: impl IntoIterator<Item = f32>) -> Vec<u8> {
    v.into_iter().flat_map(f32::to_ne_bytes).collect()
}


/// The aerial pass is built with the shader paths of the baked set (`SKYLUT_HAS_MIE`,
/// `SKYLUT_LINEAR_MAPPING`, see skylut::render): a Mie-less set and a linear one give the CPU
/// twin's pixels in every mode, with the tolerance of the module doc. Small tables.
#[test]
fn sets_without_mie_or_with_the_linear_mapping_match_cpu() {
    use skylut::{Atmosphere, LutDomain, LutSizes, Parameterization, Precision};
    use skylut_baker::{bake_cpu, BakeOptions, Samples};
    let Some(gpu) = gpu() else { return };
    let earth = Atmosphere::earth();
    let no_mie = Atmosphere { mie_enabled: false, ..earth.clone() };
    let linear = LutDomain { parameterization: Parameterization::Linear, max_view_height: None };
    for (label, atmosphere, domain) in [("no Mie", &no_mie, LutDomain::default()), ("linear", &earth, linear)] {
        let options = BakeOptions {
            sizes: LutSizes { optical_depth_mu: 64, optical_depth_r: 16, inscatter_nu: 4, inscatter_mu_s: 8, inscatter_mu: 32, inscatter_r: 8 },
            precision: Precision::Float,
            samples: Samples { optical_depth: 64, view: 16, sun: 16 },
            domain,
            ..BakeOptions::default()
        };
        let sky = Sky::new(bake_cpu(atmosphere, &options).0);
        let view = panorama(2000.0, 60.0);
        let distance = distances(&view, 1.0, 200e3);
        let colour = vec![[0.05f32, 0.04, 0.03, 1.0]; distance.len()];
        for mode in AerialMode::ALL {
            let renderer = AerialRenderer::new(&gpu.device, &gpu.queue, sky.luts(), mode, wgpu::TextureFormat::Rgba32Float)
                .expect("build the aerial renderer");
            let g = renderer.apply_to_image(&gpu, &view, &colour, &distance).expect("apply");
            let c = apply_cpu(sky.luts(), mode, &view, &colour, &distance);
            let s = compare(&sky, &view, &format!("{label} {mode}"), &g, &c, &colour, &distance, mode);
            println!("{label} {mode}: {} compared, worst relative {:.2e}, worst err/allowed {:.3} at {}", s.compared, s.worst_relative, s.worst_scaled, s.worst_pixel);
            assert!(s.compared > 0);
        }
    }
}
