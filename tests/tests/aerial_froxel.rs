//! The aerial-perspective froxel volume (runtime/src/sample/aerial_froxel.rs, its CPU twin;
//! runtime/shaders/aerial_froxel*.wgsl, the GPU pass of `AerialRenderer` with
//! `AerialMethod::Froxels`): GPU vs CPU twin, both vs the per-pixel `lut` mode and the float64
//! reference, finite everywhere (a viewer in space, zero distance, a sun below the horizon).

use rayon::prelude::*;
use skylut::aerial_froxel::{apply_cpu_froxel, FroxelConfig, FroxelVolume};
use skylut::aerial_gpu::{AerialMethod, AerialRenderer};
use skylut::glam::Vec3;
use skylut::render::{pixel_direction, HeadlessGpu, Projection, SkyView};
use skylut::{aerial_perspective, AerialMode, Sky};
use skylut_baker::reference::{sky_sample, Samples};

fn sun_dir(zenith_deg: f32, azimuth_deg: f32) -> Vec3 {
    let (z, a) = (zenith_deg.to_radians(), azimuth_deg.to_radians());
    Vec3::new(z.sin() * a.sin(), z.sin() * a.cos(), z.cos())
}

/// A 60° perspective view looking north, `pitch_deg` above the horizontal.
fn view(width: u32, height: u32, height_m: f32, pitch_deg: f32, sun: Vec3) -> SkyView {
    SkyView {
        projection: Projection::Perspective { vertical_fov_rad: 60f32.to_radians() },
        width,
        height,
        height_m,
        orientation: SkyView::look_orientation(Vec3::new(0.0, pitch_deg.to_radians().cos(), pitch_deg.to_radians().sin()), Vec3::Z),
        sun_direction: sun,
        exposure: 1.0,
    }
}

/// Per pixel a distance: 0, sky (10³⁰), or log-spaced over 50 m … `max` m, capped at the ray's
/// ground distance so that the point is a scene point.
fn distances(sky: &Sky, view: &SkyView, max: f32) -> Vec<f32> {
    let a = sky.atmosphere();
    let mut out = Vec::new();
    for y in 0..view.height {
        for x in 0..view.width {
            let k = (x * 7 + y * 3) % 23;
            let d = match k {
                0 => 0.0,
                1 => 1e30,
                _ => 50.0 * (max / 50.0).powf((k - 2) as f32 / 20.0),
            };
            let dir = pixel_direction(view, x, y).unwrap().as_dvec3().normalize();
            let r = a.bottom_radius + view.height_m.max(0.0) as f64;
            let ground = if skylut::geometry::ray_hits_ground(r, dir.z, a.bottom_radius) { skylut::geometry::distance_to_bottom(r, dir.z, a.bottom_radius) } else { f64::INFINITY };
            out.push(if d > 0.0 && d < 1e30 { d.min(ground as f32) } else { d });
        }
    }
    out
}

#[test]
fn gpu_matches_the_cpu_twin() {
    let Some(_policy) = skylut_baker::gpu::gpu_for_tests() else { return };
    let gpu = HeadlessGpu::new().expect("adapter");
    let sky = Sky::earth();
    let luts = sky.luts();
    let config = FroxelConfig::default();
    let renderer = AerialRenderer::new(&gpu.device, &gpu.queue, luts, AerialMethod::Froxels(config), skylut::wgpu::TextureFormat::Rgba32Float).expect("renderer");
    assert_eq!(renderer.mode(), AerialMethod::Froxels(config));
    // Tolerance: both sides blend the same f16 texels; the GPU marches in f32 (~10⁻⁵ per step)
    // and a texel near an f16 rounding midpoint may land one ulp (≤ 2⁻¹⁰ ≈ 9.8·10⁻⁴ relative)
    // apart; hardware filtering weights (8-bit fractions on many GPUs) add ≤ 2⁻⁹ of the
    // difference between neighbouring texels, which near the viewer (slice 0 holds L = 0) is
    // the value itself. 3·10⁻³ relative + 10⁻⁴ of the image's largest value covers them.
    let space = FroxelConfig { max_distance_m: 1_000_000.0, ..config };
    let space_renderer = AerialRenderer::new(&gpu.device, &gpu.queue, luts, AerialMethod::Froxels(space), skylut::wgpu::TextureFormat::Rgba32Float).expect("renderer");
    for (height_m, pitch, sun_zenith) in [(2.0f32, -2.0f32, 60.0f32), (1500.0, -10.0, 88.0), (300.0, 5.0, 95.0), (400_000.0, -60.0, 40.0)] {
        let v = view(64, 36, height_m, pitch, sun_dir(sun_zenith, 30.0));
        // From space, a volume that reaches the ground (1000 km).
        let (renderer, config) = if height_m > 100_000.0 { (&space_renderer, space) } else { (&renderer, config) };
        let colour: Vec<[f32; 4]> = (0..v.width * v.height).map(|i| [0.02 + 0.001 * (i % 7) as f32, 0.03, 0.04, 0.5]).collect();
        let distance = if height_m > 100_000.0 {
            // From space: the ground (or the far limb) along each ray, 0 for every fifth pixel.
            let mut d = distances(&sky, &v, 2.0e6);
            for (i, x) in d.iter_mut().enumerate() {
                if i % 5 == 0 { *x = 0.0 } else if *x < 1e30 { *x = x.max(300_000.0) }
            }
            d
        } else {
            // Past the default 32 km reach too, where the last slice is used.
            distances(&sky, &v, 40_000.0)
        };
        let got = renderer.apply_to_image(&gpu, &v, &colour, &distance).expect("apply");
        let want = apply_cpu_froxel(luts, config, &v, &colour, &distance).expect("cpu twin");
        let max = want.iter().flat_map(|p| p[..3].iter().copied()).fold(0.0f32, f32::max) as f64;
        let mut worst = 0.0f64;
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            assert!(g.iter().all(|x| x.is_finite()), "height {height_m}: pixel {i} = {g:?}");
            if distance[i] == 0.0 || distance[i] >= 1e30 {
                assert_eq!(g, &colour[i], "height {height_m}: pixel {i} at distance {} must keep its colour", distance[i]);
                continue;
            }
            for c in 0..4 {
                let (g, w) = (g[c] as f64, w[c] as f64);
                assert!((g - w).abs() <= 3e-3 * w.abs() + 1e-4 * max, "height {height_m}: pixel {i} channel {c}: GPU {g:e} vs CPU {w:e}");
                if w.abs() > 1e-3 * max {
                    worst = worst.max((g - w).abs() / w.abs());
                }
            }
        }
        println!("froxels at {height_m} m, pitch {pitch}°, sun {sun_zenith}°: worst relative GPU vs CPU {worst:.2e}");
    }
}

/// The froxel volume's segments against the per-pixel `lut` mode and the float64 reference
/// (single-scattering tables: the reference is single scattering), per pixel and channel,
/// |x − ref|/ref for L_in (where ref > 10⁻³ of the case's largest) and |T − T_ref|.
#[test]
fn froxels_vs_the_lut_mode_and_the_reference() {
    let mut luts = Sky::earth().luts().clone();
    luts.set_multiple(None);
    let samples = Samples { optical_depth: 256, view: 128, sun: 64 };
    let config = FroxelConfig::default();
    println!("case                      | froxel L rms / max   T max   | lut L rms / max   T max");
    for (name, height_m, pitch, sun_zenith) in [
        ("day, 2 m, looking down 3°", 2.0f32, -3.0f32, 45.0f32),
        ("day, 1 km, looking down 10°", 1000.0, -10.0, 30.0),
        ("sunset, 2 m, at the horizon", 2.0, 0.0, 88.0),
    ] {
        let v = view(32, 18, height_m, pitch, sun_dir(sun_zenith, 25.0));
        let sky = Sky::new(luts.clone());
        let volume = FroxelVolume::new(&luts, &v, config).expect("volume");
        // Within the reach (beyond it the last slice stands in: docs/AERIAL.md).
        let distance = distances(&sky, &v, config.max_distance_m);
        let sun = v.sun_direction.normalize().as_dvec3();
        let rows: Vec<_> = (0..v.width * v.height)
            .into_par_iter()
            .filter_map(|i| {
                let (x, y) = (i % v.width, i / v.width);
                let d = distance[i as usize];
                let froxel = volume.aerial_perspective(&luts, x, y, d)?;
                let dir = pixel_direction(&v, x, y).unwrap().as_dvec3().normalize();
                let (mu, mu_s, nu) = (dir.z, sun.z, dir.dot(sun));
                let lut = aerial_perspective(&luts, AerialMode::Lut, height_m as f64, mu, mu_s, nu, d as f64).unwrap();
                let reference = sky_sample(luts.atmosphere(), height_m as f64, mu, mu_s, nu, Some(d as f64), samples);
                Some((froxel, lut, reference))
            })
            .collect();
        let peak = rows.iter().flat_map(|r| r.2.radiance).fold(0.0, f64::max);
        let stats = |pick: &dyn Fn(&(skylut::AerialPerspective, skylut::AerialPerspective, skylut::RaySample)) -> skylut::AerialPerspective| {
            let (mut sum, mut n, mut max, mut t_max) = (0.0, 0, 0.0f64, 0.0f64);
            for row in &rows {
                let ap = pick(row);
                for c in 0..3 {
                    let (l, l_ref) = (ap.inscatter[c], row.2.radiance[c]);
                    if l_ref > 1e-3 * peak {
                        let e = (l - l_ref).abs() / l_ref;
                        sum += e * e;
                        n += 1;
                        max = max.max(e);
                    }
                    t_max = t_max.max((ap.transmittance[c] - row.2.transmittance[c]).abs());
                }
            }
            ((sum / n.max(1) as f64).sqrt(), max, t_max)
        };
        let (f_rms, f_max, f_t) = stats(&|r| r.0);
        let (l_rms, l_max, l_t) = stats(&|r| r.1);
        println!("{name:26}| {f_rms:.2e} / {f_max:.2e}  {f_t:.1e} | {l_rms:.2e} / {l_max:.2e}  {l_t:.1e}");
        // Measured (rms / max of L_in, max |ΔT|; 32³ to 32 km, 2 segments per slice; tables of
        // main 8956429):
        //   day, 2 m, looking down 3°   | froxel 9.4e-4 / 3.9e-3  5.6e-4 | lut 6.7e-4 / 3.7e-3  1.8e-4
        //   day, 1 km, looking down 10° | froxel 4.2e-4 / 1.7e-3  8.1e-4 | lut 4.2e-4 / 3.9e-3  4.4e-4
        //   sunset, 2 m, at the horizon | froxel 9.7e-4 / 8.8e-3  1.4e-3 | lut 4.4e-3 / 2.2e-2  2.2e-4
        // The volume's own error, reasoned: linear interpolation in S between slices k and k+1
        // (ΔS = (2k + 1)·S_max/(n − 1)²) of L(S) ≈ L∞(1 − e^{−S/ℓ}) is off by ≲ ΔS²/(8ℓS) ≈
        // S_max/(2(n − 1)²ℓ) ≈ 8·10⁻⁴ relative for the extinction length ℓ ≈ 20 km near the
        // ground (T alike, absolute); bilinear interpolation over columns 1.9° × 3° apart adds
        // the curvature of L_in and T across a column, largest for grazing rays and the Mie part
        // (the altitude of a ray 1 km out changes by ~40 m per column); the march (1 km
        // segments at the far end) ~10⁻⁴; the sunlight shares the optical-depth table's error
        // with the `lut` mode. Bounds ≈ 3× the measured: the froxel mode must stay as accurate
        // as the per-pixel `lut` mode within its reach.
        assert!(f_rms < 3e-3 && f_max < 2.5e-2 && f_t < 4e-3, "{name}: froxel error rms {f_rms:.2e} max {f_max:.2e} T {f_t:.1e}");
    }
}

/// With the default tables' multiple scattering, the froxel volume against the per-pixel `lut`
/// mode (both add the segment's multiple scattering from the same table, the `lut` mode with
/// its blended transmittance, the volume with its march's).
#[test]
fn froxels_carry_the_multiple_scattering_like_the_lut_mode() {
    let sky = Sky::earth();
    let luts = sky.luts();
    assert!(luts.multiple().is_some(), "the default tables have multiple scattering");
    let config = FroxelConfig::default();
    for (height_m, pitch, sun_zenith) in [(2.0f32, -3.0f32, 45.0f32), (1000.0, -10.0, 85.0)] {
        let v = view(32, 18, height_m, pitch, sun_dir(sun_zenith, 25.0));
        let volume = FroxelVolume::new(luts, &v, config).expect("volume");
        let distance = distances(&sky, &v, config.max_distance_m);
        let sun = v.sun_direction.normalize().as_dvec3();
        let (mut worst, mut sum, mut n) = (0.0f64, 0.0, 0);
        for i in 0..v.width * v.height {
            let (x, y) = (i % v.width, i / v.width);
            let d = distance[i as usize];
            let Some(froxel) = volume.aerial_perspective(luts, x, y, d) else { continue };
            let dir = pixel_direction(&v, x, y).unwrap().as_dvec3().normalize();
            let lut = aerial_perspective(luts, AerialMode::Lut, height_m as f64, dir.z, sun.z, dir.dot(sun), d as f64).unwrap();
            for c in 0..3 {
                let e = (froxel.inscatter[c] - lut.inscatter[c]).abs() / lut.inscatter[c].max(1e-12);
                worst = worst.max(e);
                sum += e * e;
                n += 1;
            }
        }
        let rms = (sum / n as f64).sqrt();
        println!("with multiple scattering, {height_m} m, sun {sun_zenith}°: froxel vs lut L_in rms {rms:.2e} max {worst:.2e}");
        // Measured: ground 2 m, sun 45°: rms 3.2e-3, max 2.3e-2; 1 km, sun 85°: 1.7e-3, 9.5e-3.
        // Single scattering alone, both are within ~10⁻³ of the reference (above). The rest is
        // the multiple-scattering table read at the columns' rays instead of the pixel's: its
        // ratio varies fast with the view zenith next to the horizon (ground rays), and the
        // segment's share M(x) − T·M(p) is a difference of two such lookups; the worst are
        // 50–100 m segments 1° below the horizon (blue), where L_in is 10⁻³ of its far value.
        // Bounds ≈ 3× the measured.
        assert!(rms < 1e-2 && worst < 6e-2, "froxel vs lut with multiple scattering: rms {rms:.2e} max {worst:.2e}");
    }
}

#[test]
fn froxels_are_finite_for_every_viewer_and_keep_zero_distance() {
    let sky = Sky::earth();
    let luts = sky.luts();
    let config = FroxelConfig { size: [8, 6, 12], max_distance_m: 50_000.0 };
    for height_m in [0.0f32, 2.0, 20_000.0, 99_999.0, 100_000.0, 400_000.0, 1e7] {
        for sun_zenith in [0.0f32, 60.0, 89.9, 90.0, 96.0, 120.0, 180.0] {
            for pitch in [-89.0f32, -5.0, 0.0, 30.0] {
                let v = view(16, 9, height_m, pitch, sun_dir(sun_zenith, 10.0));
                let volume = FroxelVolume::new(luts, &v, config).expect("volume");
                for (i, t) in volume.texels().iter().enumerate() {
                    assert!(t.iter().all(|x| x.is_finite() && *x >= 0.0), "height {height_m}, sun {sun_zenith}°, pitch {pitch}°: texel {i} = {t:?}");
                }
                for (x, y) in [(0, 0), (15, 8), (7, 4)] {
                    assert_eq!(volume.aerial_perspective(luts, x, y, 0.0), None, "zero distance keeps the colour");
                    assert_eq!(volume.aerial_perspective(luts, x, y, 1e30), None, "sky keeps the colour");
                    for d in [1e-3f32, 10.0, 5000.0, 49_999.0, 1e6, 9e29] {
                        let ap = volume.aerial_perspective(luts, x, y, d).expect("a finite positive distance");
                        assert!(ap.transmittance.iter().chain(&ap.inscatter).all(|v| v.is_finite() && *v >= 0.0), "height {height_m}, sun {sun_zenith}°, d {d}: {ap:?}");
                        assert!(ap.transmittance.iter().all(|t| *t <= 1.0));
                    }
                }
            }
        }
    }
    let bad = FroxelVolume::new(luts, &view(16, 9, 2.0, 0.0, Vec3::Z), FroxelConfig { size: [32, 0, 32], max_distance_m: 1e4 }).unwrap_err();
    assert!(bad.contains("[32, 0, 32]"), "{bad}");
}
