//! `skylut render`: a headless sky image through the wgpu renderer, written as a tone-mapped
//! PNG and an HDR EXR; optionally the float64 reference image and a relative-error heat map.

use skylut_baker::image_out::{heat_map, tone_map_srgb, write_exr, write_png};
use skylut_baker::reference::{optical_depth_to_top, sky_sample, Samples};
use clap::ValueEnum;
use rayon::prelude::*;
use skylut::geometry::{distance_to_bottom, horizon_mu, ray_hits_ground};
use skylut::glam::{DVec3, Vec3};
use skylut::render::{limb_darkening, pixel_direction, render_to_image, Projection, SkyView};
use skylut::sky::atmosphere_entry;
use skylut::{Atmosphere, Sky};
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ViewArg {
    /// Equidistant 180° fisheye looking up: the zenith at the image centre, north at the top.
    Fisheye,
    /// Equirectangular: azimuth 0–360° across, zenith 0–180° down.
    Panorama,
    /// Pinhole camera towards --look-azimuth / --look-elevation with --fov.
    Perspective,
}

#[derive(clap::Args)]
pub struct RenderArgs {
    /// A baked directory; without it the embedded default Earth tables are used.
    #[arg(long)]
    luts: Option<PathBuf>,
    #[arg(long, value_enum, default_value = "fisheye")]
    view: ViewArg,
    /// Output PNG (its folder is created if missing); the EXR is written beside it with the
    /// extension .exr.
    #[arg(long)]
    out: PathBuf,
    /// Image size WIDTHxHEIGHT in pixels (default 512x512; panoramas 1024x512).
    #[arg(long)]
    size: Option<String>,
    /// Viewer height above the ground (m); above the top of the atmosphere it is in space.
    #[arg(long = "height", default_value_t = 2.0, allow_negative_numbers = true)]
    height_m: f32,
    /// Sun zenith angle (degrees); or give --time/--lat/--lon.
    #[arg(long, allow_negative_numbers = true)]
    sun_zenith: Option<f64>,
    /// Sun azimuth (degrees from north towards east).
    #[arg(long, default_value_t = 180.0, allow_negative_numbers = true)]
    sun_azimuth: f64,
    /// UTC time (RFC 3339) for the sun position, with --lat and --lon.
    #[arg(long)]
    time: Option<String>,
    #[arg(long, allow_negative_numbers = true)]
    lat: Option<f64>,
    #[arg(long, allow_negative_numbers = true)]
    lon: Option<f64>,
    /// Perspective: vertical field of view (degrees).
    #[arg(long, default_value_t = 60.0)]
    fov: f32,
    /// Perspective: look azimuth (degrees from north towards east).
    #[arg(long, default_value_t = 180.0, allow_negative_numbers = true)]
    look_azimuth: f32,
    /// Perspective: look elevation above the horizontal (degrees).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    look_elevation: f32,
    /// Radiance (W m⁻² sr⁻¹ nm⁻¹) multiplier before tone mapping.
    #[arg(long, default_value_t = 10.0)]
    exposure: f32,
    /// Also render the same image on the CPU from the float64 integrator (slow: about a second
    /// per thousand pixels on 2 cores) and write it as OUT-reference.png/.exr. The integrator is
    /// single scattering: compare it with `--single` when the set holds multiple scattering.
    #[arg(long)]
    reference: bool,
    /// Leave the set's multiple scattering out of the image (single scattering only, what
    /// `--reference` integrates).
    #[arg(long)]
    single: bool,
    /// Render the built-in synthetic scene (mountain ranges from 3 to 80 km) in front of the
    /// sky, seen through the atmosphere with the --aerial mode.
    #[arg(long)]
    scene: bool,
    /// Aerial-perspective mode for --scene: paper, exponential or lut.
    #[arg(long, default_value = "lut")]
    aerial: String,
    /// With --reference: write OUT-diff.png, the per-pixel relative error of the image against
    /// the reference (worst channel; blue 0 → red ≥ 5 %), and print its statistics.
    #[arg(long, requires = "reference")]
    diff: bool,
}

fn sun_direction(args: &RenderArgs) -> Result<Vec3, String> {
    let (zenith, azimuth) = match (&args.time, args.lat, args.lon, args.sun_zenith) {
        (Some(time), Some(lat), Some(lon), None) => {
            let t = skylut::sun::parse_rfc3339_utc(time).map_err(|e| e.to_string())?;
            let p = skylut::sun_position(t, lat, lon, args.height_m.max(0.0) as f64, None, None).map_err(|e| e.to_string())?;
            (p.zenith_deg, p.azimuth_deg)
        }
        (None, None, None, Some(z)) => (z, args.sun_azimuth),
        (None, None, None, None) => return Err("give --sun-zenith, or --time with --lat and --lon".into()),
        _ => return Err("give either --sun-zenith or all of --time, --lat and --lon".into()),
    };
    if !(0.0..=180.0).contains(&zenith) {
        return Err(format!("--sun-zenith {zenith}: must be in [0, 180]"));
    }
    let (z, a) = (zenith.to_radians(), azimuth.to_radians());
    Ok(Vec3::new((z.sin() * a.sin()) as f32, (z.sin() * a.cos()) as f32, z.cos() as f32))
}

fn view_of(args: &RenderArgs, sun: Vec3) -> Result<SkyView, String> {
    let (projection, orientation, default_width) = match args.view {
        ViewArg::Fisheye => (Projection::Fisheye, SkyView::look_up(), 512),
        ViewArg::Panorama => (Projection::Panorama, skylut::glam::Quat::IDENTITY, 1024),
        ViewArg::Perspective => {
            if !(args.fov > 0.0 && args.fov < 180.0) {
                return Err(format!("--fov {}: must be in (0, 180) degrees", args.fov));
            }
            (
                Projection::Perspective { vertical_fov_rad: args.fov.to_radians() },
                SkyView::look_towards(args.look_azimuth.to_radians(), args.look_elevation.to_radians()),
                512,
            )
        }
    };
    let (width, height) = match &args.size {
        None => (default_width, 512),
        Some(text) => {
            let parsed = text.split_once('x').and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)));
            parsed.ok_or_else(|| format!("--size {text:?}: expected WIDTHxHEIGHT, e.g. 512x512"))?
        }
    };
    if width == 0 || height == 0 || width > 8192 || height > 8192 {
        return Err(format!("image size {width}x{height}: each side must be in 1..=8192"));
    }
    if !args.height_m.is_finite() || !args.exposure.is_finite() || args.exposure <= 0.0 {
        return Err(format!("--height {} / --exposure {}: must be finite (exposure > 0)", args.height_m, args.exposure));
    }
    Ok(SkyView { projection, width, height, height_m: args.height_m, orientation, sun_direction: sun, exposure: args.exposure })
}

/// Everything seen along one view ray, from the float64 integrator: the twin of
/// `skylut::render::view_radiance` (sky, lit ground through the atmosphere, limb-darkened sun
/// disk, space), with every table lookup replaced by the reference integral.
fn reference_view_radiance(a: &Atmosphere, height: f64, view: DVec3, sun: DVec3, samples: Samples) -> [f64; 3] {
    let (view, sun) = (view.normalize(), sun.normalize());
    let bottom = a.bottom_radius;
    let sun_light = |r: f64, mu_s: f64| -> [f64; 3] {
        let mu = mu_s.max(horizon_mu(r, bottom));
        optical_depth_to_top(a, r, mu, samples.optical_depth).map(|t| (-t).exp())
    };
    let Some(e) = atmosphere_entry(a, height, view, sun) else {
        // Black space, and the unattenuated sun disk.
        let x = view.angle_between(sun) / a.sun_angular_radius;
        let disk = limb_darkening(x) / (std::f64::consts::PI * a.sun_angular_radius * a.sun_angular_radius);
        return std::array::from_fn(|c| a.solar_irradiance[c] * disk);
    };
    let s = sky_sample(a, e.height, e.mu, e.mu_s, e.nu, None, samples);
    let mut radiance = s.radiance;
    let r = bottom + e.height;
    if ray_hits_ground(r, e.mu, bottom) {
        let d = distance_to_bottom(r, e.mu, bottom);
        let mu_s_ground = ((r * e.mu_s + d * e.nu) / bottom).clamp(-1.0, 1.0);
        if mu_s_ground > 0.0 {
            let t_sun = sun_light(bottom, mu_s_ground);
            for c in 0..3 {
                radiance[c] += a.ground_albedo[c] / std::f64::consts::PI * a.solar_irradiance[c] * t_sun[c] * mu_s_ground * s.transmittance[c];
            }
        }
    } else {
        let x = view.angle_between(sun) / a.sun_angular_radius;
        if x <= 1.0 {
            let r_viewer = bottom + height.max(0.0);
            let fraction = skylut::geometry::sun_visible_fraction(r_viewer, sun.z, bottom, a.sun_angular_radius);
            let t_sun = match atmosphere_entry(a, height, sun, sun) {
                Some(se) if !(r_viewer >= a.top_radius && sun.z >= 0.0) => sun_light(bottom + se.height, se.mu),
                _ => [1.0; 3], // the sun ray never crosses the atmosphere
            };
            let disk = limb_darkening(x) * fraction / (std::f64::consts::PI * a.sun_angular_radius * a.sun_angular_radius);
            for c in 0..3 {
                radiance[c] += a.solar_irradiance[c] * t_sun[c] * disk;
            }
        }
    }
    radiance
}

/// The float64 reference image of `view`: every pixel through [`reference_view_radiance`],
/// and with `scene`, the scene pixels through the reference's segment integral (T·L0 + L_in).
fn reference_image(sky: &Sky, view: &SkyView, scene: Option<&(Vec<[f32; 4]>, Vec<f32>)>) -> Vec<[f32; 4]> {
    let a = sky.atmosphere();
    let samples = Samples { optical_depth: 1024, view: 256, sun: 256 };
    let k = view.exposure as f64;
    (0..view.width * view.height)
        .into_par_iter()
        .map(|i| {
            let Some(d) = pixel_direction(view, i % view.width, i / view.width) else { return [0.0; 4] };
            let (d, sun) = (d.as_dvec3().normalize(), view.sun_direction.as_dvec3().normalize_or(DVec3::Z));
            let l = match scene.map(|(colour, depth)| (colour[i as usize], depth[i as usize])) {
                Some((c, depth)) if depth.is_finite() => {
                    let height = view.height_m as f64;
                    let s = sky_sample(a, height, d.z, sun.z, d.dot(sun).clamp(-1.0, 1.0), Some(depth as f64), samples);
                    std::array::from_fn(|ch| s.transmittance[ch] * c[ch] as f64 + s.radiance[ch])
                }
                _ => reference_view_radiance(a, view.height_m as f64, d, sun, samples),
            };
            [(l[0] * k) as f32, (l[1] * k) as f32, (l[2] * k) as f32, 1.0]
        })
        .collect()
}

/// Draws the synthetic scene over the sky on the GPU: the scene's radiance (× exposure, as
/// the sky renderer writes) where it is, the sky elsewhere, then the `AerialRenderer` pass turns
/// each scene pixel into T·L0 + L_in over its distance with the chosen mode.
fn composite_scene(
    sky: &Sky,
    view: &SkyView,
    mode: skylut::AerialMode,
    (colour, depth): &(Vec<[f32; 4]>, Vec<f32>),
    image: &mut Vec<[f32; 4]>,
) -> Result<(), String> {
    let k = view.exposure;
    let input: Vec<[f32; 4]> = image
        .iter()
        .zip(colour.iter().zip(depth))
        .map(|(sky_pixel, (c, d))| if d.is_finite() { [c[0] * k, c[1] * k, c[2] * k, 1.0] } else { *sky_pixel })
        .collect();
    *image = skylut::aerial_gpu::apply_to_image(sky.luts(), mode, view, &input, depth).map_err(|e| e.to_string())?;
    Ok(())
}

fn sibling(out: &Path, suffix: &str, extension: &str) -> PathBuf {
    let stem = out.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "sky".into());
    out.with_file_name(format!("{stem}{suffix}.{extension}"))
}

pub fn run(args: RenderArgs) -> Result<(), String> {
    let mut sky = match &args.luts {
        Some(dir) => Sky::load(dir).map_err(|e| e.to_string())?,
        None => Sky::earth(),
    };
    let has_multiple = sky.luts().multiple().is_some();
    if args.single && has_multiple {
        let mut luts = sky.luts().clone();
        luts.set_multiple(None);
        sky = Sky::new(luts);
    }
    if args.diff && has_multiple && !args.single {
        return Err(format!(
            "--diff: the float64 reference is single scattering and {} holds multiple scattering too (about a quarter of the daytime sky): add --single to compare like with like",
            args.luts.as_ref().map_or("the default Earth set".to_string(), |d| d.display().to_string())
        ));
    }
    let sun = sun_direction(&args)?;
    let view = view_of(&args, sun)?;
    let mode: skylut::AerialMode = args.aerial.parse().map_err(|e: skylut::AerialError| format!("--aerial: {e}"))?;
    let start = std::time::Instant::now();
    let mut image = render_to_image(sky.luts(), &view).map_err(|e| e.to_string())?;
    outln!(
        "rendered {}x{} on the GPU in {:.3} s (LUT filtering: manual textureLoad, so FLOAT32_FILTERABLE is not needed)",
        view.width,
        view.height,
        start.elapsed().as_secs_f64()
    );
    let scene = args.scene.then(|| crate::scene::synthetic_scene(&sky, &view));
    if let Some(scene) = &scene {
        let start = std::time::Instant::now();
        composite_scene(&sky, &view, mode, scene, &mut image)?;
        outln!("scene with aerial perspective ({}, GPU pass) in {:.3} s", mode.name(), start.elapsed().as_secs_f64());
    }
    let description = format!(
        "skylut render: height {} m, sun ({:.6}, {:.6}, {:.6}) (ENU), exposure {}",
        view.height_m, sun.x, sun.y, sun.z, view.exposure
    );
    if let Some(folder) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(folder).map_err(|e| format!("--out {}: {e}", folder.display()))?;
    }
    write_png(&args.out, view.width, view.height, &tone_map_srgb(&image))?;
    let exr = args.out.with_extension("exr");
    write_exr(&exr, view.width, view.height, &image, &description)?;
    outln!("wrote {} and {}", args.out.display(), exr.display());

    if args.reference {
        let start = std::time::Instant::now();
        let reference = reference_image(&sky, &view, scene.as_ref());
        outln!("rendered the float64 reference (single scattering) on the CPU in {:.1} s", start.elapsed().as_secs_f64());
        if has_multiple && !args.single {
            eprintln!("skylut: note: the reference image is single scattering; {} includes the set's multiple scattering (--single leaves it out)", args.out.display());
        }
        let png = sibling(&args.out, "-reference", "png");
        write_png(&png, view.width, view.height, &tone_map_srgb(&reference))?;
        write_exr(&png.with_extension("exr"), view.width, view.height, &reference, &format!("{description}; float64 reference sky"))?;
        outln!("wrote {}", png.display());
        if args.diff {
            let lut = &image;
            let max = reference.iter().map(|p| p[0].max(p[1]).max(p[2])).fold(0.0f32, f32::max);
            let errors: Vec<f32> = lut
                .iter()
                .zip(&reference)
                .map(|(a, b)| {
                    (0..3)
                        .filter(|&c| b[c] > 1e-6 * max)
                        .map(|c| (a[c] - b[c]).abs() / b[c])
                        .fold(0.0f32, f32::max)
                })
                .collect();
            let mut sorted = errors.clone();
            sorted.sort_by(f32::total_cmp);
            let rms = (sorted.iter().map(|e| e * e).sum::<f32>() / sorted.len() as f32).sqrt();
            let p99 = sorted[((0.99 * sorted.len() as f32) as usize).min(sorted.len() - 1)];
            outln!(
                "image vs float64 reference (worst channel per pixel): RMS {:.3} %, p99 {:.3} %, max {:.3} %",
                100.0 * rms,
                100.0 * p99,
                100.0 * sorted[sorted.len() - 1]
            );
            let png = sibling(&args.out, "-diff", "png");
            write_png(&png, view.width, view.height, &heat_map(&errors, 0.05))?;
            outln!("wrote {}", png.display());
        }
    }
    Ok(())
}
