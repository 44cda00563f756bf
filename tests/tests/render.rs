//! The sky renderer (runtime/src/gpu/render.rs, runtime/shaders/sky.wgsl, runtime/shaders/render_sky.wgsl): GPU
//! images against their CPU twin `render_cpu`, no NaN or negative pixel, and physics sanity
//! checks that a wrong implementation fails (blue zenith, red sunset, dimmer low sun, the blue
//! limb seen from space).
//!
//! GPU tests follow `skylut_baker::gpu::gpu_for_tests()`: without an adapter they print
//! `skipping` and pass, except with `CI=true`, where they fail.
//!
//! **Tolerance of GPU vs CPU.** Both sides evaluate the same formulas on the same table texels
//! with the same manual filtering (`texel_pair`), the GPU in f32 and the CPU in f64. The f32
//! error budget: radii near 6.4·10⁶ m carry 0.5 m ulps, the view-zenith mapping is within
//! 10⁻⁵ of the f64 one (tests/tests/wgsl_mapping.rs), i.e. ≲ 10⁻³ of a μ texel near the
//! horizon, and τ differences of two lookups keep ~10⁻⁶ absolute. We allow
//! |gpu − cpu| ≤ 10⁻³·|cpu| + 10⁻⁵·max, with `max` the largest CPU radiance of the image
//! outside the sun disk; the measured worst relative error is printed per image. Excluded (and
//! counted): pixels whose ray is within one pixel's angle of the horizon (ground or sky may flip
//! between f32 and f64, and the normalization there is steepest) and pixels within one pixel's
//! angle of the sun disk's edge.

use skylut::render::glam::{Quat, Vec3};
use skylut::render::{pixel_direction, render_cpu, render_to_image, HeadlessGpu, Projection, SkyDome, SkyRenderer, SkyView};
use skylut::Sky;
use std::time::Instant;

/// An open device and a renderer for the default Earth tables, or `None` (skip) per the policy
/// of `gpu_for_tests`.
fn renderer(sky: &Sky) -> Option<(HeadlessGpu, SkyRenderer)> {
    let _policy = skylut_baker::gpu::gpu_for_tests()?;
    let gpu = HeadlessGpu::new().expect("gpu_for_tests found an adapter, so must HeadlessGpu");
    let t = Instant::now();
    let renderer = SkyRenderer::new(&gpu.device, &gpu.queue, sky.luts(), wgpu::TextureFormat::Rgba32Float)
        .expect("build the sky renderer");
    println!("adapter {}; renderer built in {:.2} s", gpu.describe(), t.elapsed().as_secs_f64());
    Some((gpu, renderer))
}

fn sun_dir(zenith_deg: f32, azimuth_deg: f32) -> Vec3 {
    let (z, a) = (zenith_deg.to_radians(), azimuth_deg.to_radians());
    Vec3::new(z.sin() * a.sin(), z.sin() * a.cos(), z.cos())
}

fn assert_finite_nonnegative(image: &[[f32; 4]], what: &str) {
    for (i, p) in image.iter().enumerate() {
        assert!(p.iter().all(|v| v.is_finite() && *v >= 0.0), "{what}: pixel {i} = {p:?}");
    }
}

/// The angular size of one pixel of the view (rad), the largest over the image.
fn pixel_angle(view: &SkyView) -> f32 {
    match view.projection {
        Projection::Perspective { vertical_fov_rad } => vertical_fov_rad / view.height as f32,
        Projection::Fisheye => std::f32::consts::PI / view.width.min(view.height) as f32,
        Projection::Panorama => (std::f32::consts::PI / view.height as f32).max(2.0 * std::f32::consts::PI / view.width as f32),
    }
}

struct Comparison {
    compared: usize,
    excluded_horizon: usize,
    excluded_sun_edge: usize,
    worst_relative: f64,
}

/// GPU vs CPU image of `view`, with the tolerance of the module doc.
fn compare(sky: &Sky, gpu_image: &[[f32; 4]], view: &SkyView, label: &str) -> Comparison {
    let cpu_image = render_cpu(sky, view);
    assert_finite_nonnegative(gpu_image, &format!("{label} GPU"));
    assert_finite_nonnegative(&cpu_image, &format!("{label} CPU"));
    let a = sky.atmosphere();
    let pix = pixel_angle(view) as f64;
    let sun = view.sun_direction.normalize().as_dvec3();
    let r = a.bottom_radius + (view.height_m as f64).max(0.0);
    let horizon_zenith = skylut::geometry::horizon_mu(r, a.bottom_radius).acos();
    let alpha = a.sun_angular_radius;
    let mut classes = Vec::with_capacity(cpu_image.len());
    for y in 0..view.height {
        for x in 0..view.width {
            classes.push(pixel_direction(view, x, y).map(|d| {
                let d = d.as_dvec3().normalize();
                let near_horizon = (d.z.clamp(-1.0, 1.0).acos() - horizon_zenith).abs() < pix;
                let angle = 2.0 * (0.5 * (d - sun).length()).asin();
                let near_sun_edge = (angle - alpha).abs() < pix;
                (near_horizon, near_sun_edge, angle <= alpha + pix)
            }));
        }
    }
    let sky_max = cpu_image
        .iter()
        .zip(&classes)
        .filter(|(_, c)| c.is_some_and(|c| !c.2))
        .flat_map(|(p, _)| p[..3].iter().map(|&v| v as f64))
        .fold(0.0f64, f64::max);
    let mut out = Comparison { compared: 0, excluded_horizon: 0, excluded_sun_edge: 0, worst_relative: 0.0 };
    for (i, ((g, c), class)) in gpu_image.iter().zip(&cpu_image).zip(&classes).enumerate() {
        let Some((near_horizon, near_sun_edge, _)) = *class else {
            assert_eq!(g, &[0.0; 4], "{label}: pixel {i} outside the fisheye");
            assert_eq!(c, &[0.0; 4]);
            continue;
        };
        assert_eq!(g[3], 1.0, "{label}: alpha of pixel {i}");
        if near_horizon {
            out.excluded_horizon += 1;
            continue;
        }
        if near_sun_edge {
            out.excluded_sun_edge += 1;
            continue;
        }
        out.compared += 1;
        for ch in 0..3 {
            let (gv, cv) = (g[ch] as f64, c[ch] as f64);
            let err = (gv - cv).abs();
            let tolerance = 1e-3 * cv.abs() + 1e-5 * sky_max;
            assert!(
                err <= tolerance,
                "{label}: pixel {i} ({}, {}) channel {ch}: GPU {gv:e} vs CPU {cv:e} (tolerance {tolerance:e})",
                i as u32 % view.width,
                i as u32 / view.width
            );
            if cv > 1e-4 * sky_max {
                out.worst_relative = out.worst_relative.max(err / cv);
            }
        }
    }
    println!(
        "{label}: {} pixels compared, worst relative error {:.2e} (where > 1e-4 of max {:.3e}); excluded {} near the horizon, {} near the sun's edge",
        out.compared, out.worst_relative, sky_max, out.excluded_horizon, out.excluded_sun_edge
    );
    out
}

const HEIGHTS: [(f32, &str); 4] = [(0.0, "ground"), (2000.0, "2 km"), (100_000.0, "top"), (1_000_000.0, "1000 km")];
const SUN_ZENITHS: [f32; 3] = [30.0, 85.0, 95.0];

#[test]
fn gpu_matches_cpu_panorama_and_fisheye() {
    let sky = Sky::earth();
    let Some((gpu, renderer)) = renderer(&sky) else { return };
    let mut gpu_time = 0.0;
    let mut cpu_time = 0.0;
    let mut total = Comparison { compared: 0, excluded_horizon: 0, excluded_sun_edge: 0, worst_relative: 0.0 };
    for (height_m, height_name) in HEIGHTS {
        for sun_zenith in SUN_ZENITHS {
            let sun_direction = sun_dir(sun_zenith, 135.0);
            let views = [
                ("panorama 64x32", SkyView { projection: Projection::Panorama, width: 64, height: 32, height_m, orientation: Quat::IDENTITY, sun_direction, exposure: 1.0 }),
                (
                    // From the top and from space, looking down (the camera's −Z is ENU's −z).
                    if height_m < 100_000.0 { "fisheye 48x48 up" } else { "fisheye 48x48 down" },
                    SkyView {
                        projection: Projection::Fisheye,
                        width: 48,
                        height: 48,
                        height_m,
                        orientation: if height_m < 100_000.0 { SkyView::look_up() } else { Quat::IDENTITY },
                        sun_direction,
                        exposure: 1.0,
                    },
                ),
                (
                    "perspective 40x30 at the sun",
                    SkyView {
                        projection: Projection::Perspective { vertical_fov_rad: 30f32.to_radians() },
                        width: 40,
                        height: 30,
                        height_m,
                        orientation: SkyView::look_towards(135f32.to_radians(), (90.0 - sun_zenith).to_radians()),
                        sun_direction,
                        exposure: 1.0,
                    },
                ),
            ];
            for (name, view) in views {
                let t = Instant::now();
                let image = gpu.render_to_image(&renderer, &view).expect("render");
                gpu_time += t.elapsed().as_secs_f64();
                let t = Instant::now();
                let c = compare(&sky, &image, &view, &format!("{name}, {height_name}, sun {sun_zenith}°"));
                cpu_time += t.elapsed().as_secs_f64();
                total.compared += c.compared;
                total.excluded_horizon += c.excluded_horizon;
                total.excluded_sun_edge += c.excluded_sun_edge;
                total.worst_relative = total.worst_relative.max(c.worst_relative);
            }
        }
    }
    println!(
        "all: {} pixels compared, worst relative {:.2e}; excluded {} (horizon) + {} (sun edge); GPU {:.2} s, CPU twin + compare {:.2} s",
        total.compared, total.worst_relative, total.excluded_horizon, total.excluded_sun_edge, gpu_time, cpu_time
    );
}

#[test]
fn render_to_image_convenience_and_timing() {
    let sky = Sky::earth();
    if skylut_baker::gpu::gpu_for_tests().is_none() {
        return;
    }
    let view = SkyView {
        projection: Projection::Panorama,
        width: 256,
        height: 128,
        height_m: 10.0,
        orientation: Quat::IDENTITY,
        sun_direction: sun_dir(60.0, 200.0),
        exposure: 2.0,
    };
    let t = Instant::now();
    let image = render_to_image(sky.luts(), &view).expect("render_to_image");
    println!("render_to_image 256x128 (device + upload + pipeline + draw + readback): {:.2} s", t.elapsed().as_secs_f64());
    assert_eq!(image.len(), 256 * 128);
    assert_finite_nonnegative(&image, "render_to_image");
    let t = Instant::now();
    let cpu = render_cpu(&sky, &view);
    println!("render_cpu 256x128: {:.2} s", t.elapsed().as_secs_f64());
    // Exposure applies: a pixel well above the horizon is exposure × the sky radiance.
    let i = 20 * 256 + 100;
    let dir = pixel_direction(&view, 100, 20).unwrap();
    let l = sky.sky_radiance(10.0, dir, view.sun_direction) * 2.0;
    for c in 0..3 {
        assert!((image[i][c] - l[c]).abs() <= 2e-3 * l[c], "exposure: {:?} vs {l}", image[i]);
        assert!((cpu[i][c] - l[c]).abs() <= 1e-6 * l[c]);
    }

    // Frame time on a warm renderer, at sizes an application would use.
    let Some((gpu, renderer)) = renderer(&sky) else { return };
    for (w, h, projection) in [(512, 256, Projection::Panorama), (512, 512, Projection::Fisheye), (1280, 720, Projection::Perspective { vertical_fov_rad: 1.0 })] {
        let view = SkyView { projection, width: w, height: h, orientation: SkyView::look_towards(3.5, 0.2), ..view };
        gpu.render_to_image(&renderer, &view).expect("warm-up");
        let t = Instant::now();
        let image = gpu.render_to_image(&renderer, &view).expect("render");
        println!("{w}x{h} {projection:?}: {:.3} s per frame incl. readback", t.elapsed().as_secs_f64());
        assert_finite_nonnegative(&image, "timing image");
    }
}

/// B/R of a pixel.
fn blue_over_red(p: [f32; 4]) -> f32 {
    p[2] / p[0]
}

/// The panorama pixel nearest (zenith, azimuth) in degrees for a 180×90 panorama (2° pixels).
fn at(image: &[[f32; 4]], zenith_deg: f32, azimuth_deg: f32) -> [f32; 4] {
    let y = ((zenith_deg / 2.0) as u32).min(89);
    let x = ((azimuth_deg.rem_euclid(360.0) / 2.0) as u32).min(179);
    image[(y * 180 + x) as usize]
}

#[test]
fn physics_blue_noon_red_sunset_dimmer_low_sun() {
    let sky = Sky::earth();
    let Some((gpu, renderer)) = renderer(&sky) else { return };
    let panorama = |sun_zenith: f32| {
        let view = SkyView {
            projection: Projection::Panorama,
            width: 180,
            height: 90,
            height_m: 0.0,
            orientation: Quat::IDENTITY,
            sun_direction: sun_dir(sun_zenith, 90.0),
            exposure: 1.0,
        };
        let image = gpu.render_to_image(&renderer, &view).expect("render");
        assert_finite_nonnegative(&image, "panorama");
        image
    };
    // Noon: the zenith is bluer than the horizon (89°, 90° away from the sun in azimuth).
    for sun_zenith in [0.0, 10.0, 20.0] {
        let image = panorama(sun_zenith);
        let zenith = at(&image, 1.0, 180.0);
        let horizon = at(&image, 89.0, 180.0);
        println!("sun {sun_zenith}°: B/R zenith {:.3}, horizon {:.3}", blue_over_red(zenith), blue_over_red(horizon));
        assert!(blue_over_red(zenith) > blue_over_red(horizon), "sun {sun_zenith}°: zenith {zenith:?} horizon {horizon:?}");
    }
    // Sunset: the horizon towards the sun is redder (R/B) than away from it. Sun at 88°: every
    // view zenith from 80° to 89.5°; sun at 89°: 5° above the horizon. (Closer to the horizon
    // with the sun at 89–90°, single scattering makes the anti-solar horizon as red or redder:
    // its far scattering points lie in the Earth's shadow, leaving only near ones lit by grazing
    // light. The float64 reference integrator agrees, e.g. sun 90°, view 85°: R/B 9.2 towards,
    // 10.7 away; multiple scattering, not modelled, is what makes that side bluish in reality.)
    for (sun_zenith, view_zeniths) in [(88.0, &[80.0, 85.0, 87.0, 89.0][..]), (89.0, &[85.0][..])] {
        let image = panorama(sun_zenith);
        for &view_zenith in view_zeniths {
            let towards = at(&image, view_zenith, 90.0);
            let away = at(&image, view_zenith, 270.0);
            println!(
                "sun {sun_zenith}°, view zenith {view_zenith}°: R/B towards the sun {:.2}, away {:.2}",
                1.0 / blue_over_red(towards),
                1.0 / blue_over_red(away)
            );
            assert!(blue_over_red(towards) < blue_over_red(away), "sun {sun_zenith}°: towards {towards:?} away {away:?}");
        }
    }
    // The sun disk: a 2° view centred on the sun; the centre pixel lies on the disk.
    let disk = |sun_zenith: f32| {
        let sun = sun_dir(sun_zenith, 90.0);
        let view = SkyView {
            projection: Projection::Perspective { vertical_fov_rad: 2f32.to_radians() },
            width: 16,
            height: 16,
            height_m: 0.0,
            orientation: SkyView::look_orientation(sun, Vec3::new(0.0, 1.0, 1.0)),
            sun_direction: sun,
            exposure: 1.0,
        };
        let image = gpu.render_to_image(&renderer, &view).expect("render");
        assert_finite_nonnegative(&image, "sun disk");
        let centre = image[8 * 16 + 8];
        let corner = image[0];
        assert!(centre[1] > 100.0 * corner[1], "sun {sun_zenith}°: disk {centre:?} not far brighter than the sky {corner:?}");
        compare(&sky, &image, &view, &format!("sun disk, sun {sun_zenith}°"));
        centre
    };
    let noon = disk(0.0);
    let low = disk(85.0);
    let sunset = disk(89.0);
    println!("sun disk centre: noon {noon:?}, 85° {low:?}, 89° {sunset:?}");
    for c in 0..3 {
        assert!(low[c] < noon[c], "the transmitted sun is dimmer at 85° than at 0°: {low:?} vs {noon:?}");
    }
    assert!(blue_over_red(sunset) < blue_over_red(noon), "the sun disk is redder at sunset: {sunset:?} vs {noon:?}");
    // Below the horizon: no disk.
    let set = disk_below(&gpu, &renderer);
    assert!(set < 1.0, "sun below the horizon: no disk ({set})");
}

/// Green radiance of the pixel towards a sun 1° below the horizon (no disk, dim ground).
fn disk_below(gpu: &HeadlessGpu, renderer: &SkyRenderer) -> f32 {
    let sun = sun_dir(91.0, 90.0);
    let view = SkyView {
        projection: Projection::Perspective { vertical_fov_rad: 2f32.to_radians() },
        width: 16,
        height: 16,
        height_m: 0.0,
        orientation: SkyView::look_orientation(sun, Vec3::Z),
        sun_direction: sun,
        exposure: 1.0,
    };
    gpu.render_to_image(renderer, &view).expect("render")[8 * 16 + 8][1]
}

#[test]
fn physics_blue_limb_from_space() {
    let sky = Sky::earth();
    let Some((gpu, renderer)) = renderer(&sky) else { return };
    let a = sky.atmosphere();
    let height_m = 1_000_000.0f32;
    let r = a.bottom_radius + height_m as f64;
    // Elevation of the planet's edge and of the top of the atmosphere seen from 1000 km.
    let edge = -(a.bottom_radius / r).acos().to_degrees() as f32;
    let top = -(a.top_radius / r).acos().to_degrees() as f32;
    println!("from 1000 km: planet edge at elevation {edge:.3}°, top of the atmosphere at {top:.3}°");
    let (w, h) = (32u32, 128u32);
    let fov = 4.0f32;
    let centre = edge + 1.5;
    let view = SkyView {
        projection: Projection::Perspective { vertical_fov_rad: fov.to_radians() },
        width: w,
        height: h,
        height_m,
        orientation: SkyView::look_towards(0.0, centre.to_radians()),
        sun_direction: sun_dir(20.0, 0.0),
        exposure: 1.0,
    };
    let image = gpu.render_to_image(&renderer, &view).expect("render");
    compare(&sky, &image, &view, "limb from 1000 km");
    let x = w / 2;
    let elevation = |y: u32| {
        let d = pixel_direction(&view, x, y).unwrap().normalize();
        d.z.asin().to_degrees()
    };
    let pixel_deg = fov / h as f32;
    let mut shell = Vec::new();
    let mut space = Vec::new();
    for y in 0..h {
        let e = elevation(y);
        let p = image[(y * w + x) as usize];
        if e > edge + 0.5 * pixel_deg && e < edge + 0.5 * pixel_deg + 0.35 {
            shell.push(p); // tangent altitudes ≈ 0–20 km (≈ 63 km per degree here)
        } else if e > top + pixel_deg {
            space.push(p);
        }
    }
    println!("shell pixels (just above the edge): {shell:?}");
    assert!(shell.len() >= 4, "the shell is resolved: {} pixels", shell.len());
    for p in &shell {
        assert!(p[2] > p[0], "the limb just above the planet's edge is blue: {p:?}");
    }
    assert!(space.len() > 20);
    for p in &space {
        assert_eq!(&p[..3], &[0.0; 3], "well above the limb is black space");
    }
    // Below the edge: the lit ground (bright, not black).
    let ground = image[((h - 2) * w + x) as usize];
    assert!(ground[1] > 1e-3, "lit ground below the limb: {ground:?}");
}

#[test]
fn ground_seen_from_the_ground_is_lit_by_the_transmitted_sun() {
    // Looking straight down from 0 m the ray has zero length: the pixel is the ground alone,
    // albedo/π · (E_sun · T_sun · cos(sun zenith) + E_sky), with T_sun the sun's transmittance
    // and E_sky the sky light on the ground, which Sky::sun_irradiance and Sky::sky_irradiance
    // give independently of the renderer (the disk fraction is 1 here).
    let sky = Sky::earth();
    let Some((gpu, renderer)) = renderer(&sky) else { return };
    let a = sky.atmosphere();
    for sun_zenith in [0.0f32, 45.0, 80.0, 95.0] {
        let sun = sun_dir(sun_zenith, 30.0);
        let view = SkyView {
            projection: Projection::Perspective { vertical_fov_rad: 0.01 },
            width: 3,
            height: 3,
            height_m: 0.0,
            orientation: Quat::IDENTITY, // camera −Z = ENU down
            sun_direction: sun,
            exposure: 1.0,
        };
        let image = gpu.render_to_image(&renderer, &view).expect("render");
        let centre = image[4];
        let e = sky.sun_irradiance(0.0, sun);
        let sky_light = sky.sky_irradiance(0.0, sun);
        assert!(sun_zenith > 90.0 || sky_light[1] > 0.01 * e[1] * sun.z, "sun {sun_zenith}°: no sky light {sky_light}");
        for c in 0..3 {
            let expect = a.ground_albedo[c] as f32 / std::f32::consts::PI * (e[c] * sun.z.max(0.0) + sky_light[c]);
            assert!(
                (centre[c] - expect).abs() <= 1e-3 * expect + 1e-9,
                "sun {sun_zenith}°: ground {centre:?}, expected channel {c} = {expect}"
            );
        }
        println!("sun {sun_zenith}°: ground seen from the ground {centre:?}");
    }
}

#[test]
fn other_phase_model_and_extreme_views_match_and_stay_finite() {
    let sky = Sky::earth();
    let Some((gpu, _)) = renderer(&sky) else { return };
    // Henyey–Greenstein and no sun attenuation (the `paper` preset's switches) on the same
    // tables: not a physical set, but it exercises the other shader branches against the CPU.
    let mut luts = sky.luts().clone().into_parts();
    luts.atmosphere.mie_phase = skylut::MiePhase::HenyeyGreenstein;
    luts.atmosphere.mie_g = 0.76;
    luts.atmosphere.sun_attenuation = false;
    let hg_sky = Sky::new(skylut::Luts::from_parts(luts));
    let hg = SkyRenderer::new(&gpu.device, &gpu.queue, hg_sky.luts(), wgpu::TextureFormat::Rgba32Float).expect("renderer");
    let view = SkyView {
        projection: Projection::Panorama,
        width: 64,
        height: 32,
        height_m: 500.0,
        orientation: Quat::IDENTITY,
        sun_direction: sun_dir(70.0, 10.0),
        exposure: 1.0,
    };
    compare(&hg_sky, &gpu.render_to_image(&hg, &view).expect("render"), &view, "HG, no sun attenuation");

    // Extremes: heights below the ground, at and just around the top, far in space; the sun at
    // the zenith, the nadir and exactly on the horizon; a tilted fisheye and panorama.
    let renderer = SkyRenderer::new(&gpu.device, &gpu.queue, sky.luts(), wgpu::TextureFormat::Rgba32Float).expect("renderer");
    let tilt = Quat::from_rotation_x(0.7) * Quat::from_rotation_z(2.0);
    for height_m in [-100.0f32, 0.0, 1e-3, 99_999.9, 100_000.0, 100_000.1, 1e8] {
        for sun in [Vec3::Z, -Vec3::Z, Vec3::X, Vec3::new(0.0, 3.0, 0.0)] {
            for (projection, orientation) in [(Projection::Panorama, Quat::IDENTITY), (Projection::Fisheye, tilt), (Projection::Panorama, tilt)] {
                let view = SkyView { projection, width: 32, height: 16, height_m, orientation, sun_direction: sun, exposure: 1.0 };
                let image = gpu.render_to_image(&renderer, &view).expect("render");
                assert_finite_nonnegative(&image, &format!("height {height_m}, sun {sun}, {projection:?}"));
                let cpu = render_cpu(&sky, &view);
                assert_finite_nonnegative(&cpu, "CPU twin");
            }
        }
    }
}

#[test]
fn dome_mesh_gives_the_fullscreen_image() {
    // Perspective-correct interpolation of the direction over planar triangles makes the dome's
    // per-pixel direction the pixel's ray exactly, whatever the tessellation: the images agree
    // to f32 rounding of the direction (≲ 1e-6 rad; measured ≤ 1.1e-4 relative on lavapipe,
    // horizon pixels included), whatever the tessellation; both also match the CPU twin.
    let sky = Sky::earth();
    let Some((gpu, renderer)) = renderer(&sky) else { return };
    for (rings, segments) in [(2, 3), (8, 16), (64, 128)] {
        let dome = SkyDome::new(&gpu.device, rings, segments);
        for (height_m, elevation, sun_zenith) in [(2000.0f32, 5.0f32, 80.0f32), (1_000_000.0, -40.0, 30.0)] {
            let view = SkyView {
                projection: Projection::Perspective { vertical_fov_rad: 70f32.to_radians() },
                width: 48,
                height: 32,
                height_m,
                orientation: SkyView::look_towards(1.0, elevation.to_radians()),
                sun_direction: sun_dir(sun_zenith, 60.0),
                exposure: 1.0,
            };
            let full = gpu.render_to_image(&renderer, &view).expect("fullscreen");
            let domed = gpu.render_dome_to_image(&renderer, &view, &dome).expect("dome");
            assert_finite_nonnegative(&domed, "dome");
            let c = compare(&sky, &domed, &view, &format!("dome {rings}x{segments}, {height_m} m"));
            let max = full.iter().flat_map(|p| p[..3].to_vec()).fold(0.0f32, f32::max);
            let mut worst = 0.0f32;
            for (y, row) in full.chunks(48).enumerate() {
                for (x, p) in row.iter().enumerate() {
                    let d = domed[y * 48 + x];
                    assert_eq!(d[3], 1.0, "dome covers pixel ({x}, {y})");
                    for ch in 0..3 {
                        if p[ch] > 1e-3 * max {
                            worst = worst.max((d[ch] - p[ch]).abs() / p[ch]);
                        }
                    }
                }
            }
            assert!(worst < 1e-3, "dome {rings}x{segments}: differs from the fullscreen pass by {worst:e}");
            println!("dome {rings}x{segments}, {height_m} m: worst relative difference to the fullscreen pass {worst:.2e} ({} compared to CPU)", c.compared);
        }
    }
    let dome = SkyDome::new(&gpu.device, 4, 8);
    let fisheye = SkyView {
        projection: Projection::Fisheye,
        width: 8,
        height: 8,
        height_m: 0.0,
        orientation: SkyView::look_up(),
        sun_direction: Vec3::Z,
        exposure: 1.0,
    };
    assert!(gpu.render_dome_to_image(&renderer, &fisheye, &dome).is_err(), "the dome draws perspective views only");
}

/// Sets baked with Mie disabled (no Mie table: the pipeline is built with
/// `SKYLUT_HAS_MIE = false` and a 1-texel dummy at binding 3), with the linear
/// parameterization (`SKYLUT_LINEAR_MAPPING = true`), and restricted to low viewers render on
/// the GPU like their CPU twin, with the tolerance of the module doc. Small tables: the
/// comparison is of the two implementations on the same texels, not of accuracy.
#[test]
fn sets_without_mie_or_with_other_domains_render_like_the_cpu() {
    use skylut::{Atmosphere, LutDomain, LutSizes, Parameterization, Precision};
    use skylut_baker::{bake_cpu, BakeOptions, Samples};
    if skylut_baker::gpu::gpu_for_tests().is_none() {
        return;
    }
    let gpu = HeadlessGpu::new().expect("gpu_for_tests found an adapter, so must HeadlessGpu");
    let earth = Atmosphere::earth();
    let no_mie = Atmosphere { mie_enabled: false, ..earth.clone() };
    let cases = [
        ("no Mie", &no_mie, LutDomain::default(), 4),
        ("linear", &earth, LutDomain { parameterization: Parameterization::Linear, max_view_height: None }, 4),
        ("restricted to 20 km", &earth, LutDomain { max_view_height: Some(20_000.0), ..LutDomain::default() }, 4),
        ("linear, ground only", &earth, LutDomain { parameterization: Parameterization::Linear, max_view_height: Some(10.0) }, 1),
    ];
    for (label, atmosphere, domain, rows) in cases {
        let options = BakeOptions {
            sizes: LutSizes { optical_depth_mu: 64, optical_depth_r: 16, inscatter_nu: 4, inscatter_mu_s: 8, inscatter_mu: 32, inscatter_r: rows },
            precision: Precision::Float,
            samples: Samples { optical_depth: 64, view: 16, sun: 16 },
            domain,
            ..BakeOptions::default()
        };
        let sky = Sky::new(bake_cpu(atmosphere, &options).0);
        assert_eq!(sky.luts().has_mie(), atmosphere.mie_enabled);
        let renderer = SkyRenderer::new(&gpu.device, &gpu.queue, sky.luts(), wgpu::TextureFormat::Rgba32Float).expect("build the renderer");
        for (height_m, sun_zenith) in [(0.0, 60.0), (1000.0, 88.0), (15_000.0, 30.0)] {
            let view = SkyView {
                projection: Projection::Panorama,
                width: 48,
                height: 24,
                height_m,
                orientation: Quat::IDENTITY,
                sun_direction: sun_dir(sun_zenith, 135.0),
                exposure: 1.0,
            };
            let image = gpu.render_to_image(&renderer, &view).expect("render");
            let c = compare(&sky, &image, &view, &format!("{label}, {height_m} m, sun {sun_zenith}°"));
            assert!(c.compared > 0);
        }
    }
}
