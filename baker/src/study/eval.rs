//! The speed/accuracy study behind `skylut eval`: bake a sweep of configurations, measure each
//! one's cost (bake time per backend, bytes, CPU and GPU runtime cost) and its error against
//! the float64 reference over the fixed query set of [`crate::accuracy`], and write the results
//! as CSV, plots and `docs/ACCURACY.md` (see [`crate::eval_report`]).
//!
//! The sweep varies one axis at a time around the default configuration (so each axis's
//! effect is read off directly), plus a few combined configurations that span the Pareto
//! front. The queries are the standard set ([`standard_queries`], sun zeniths 0–102°) followed
//! by the dense low-sun set ([`low_sun_queries`], sun zeniths 80–102°), and each group is
//! measured on its own so that no part of the domain hides in another's RMS. Errors are
//! relative, per channel (R, G, B = 680, 550, 440 nm), for the groups:
//! - **sky** (day): sun zenith ≤ 80°, all view directions;
//! - **horizon**: the day queries whose view is within ±1° of the local horizon;
//! - **sunset**: sun zenith 80–90°, all view directions;
//! - **sunset horizon**: the sunset queries within ±1° of the local horizon;
//! - **twilight**: sun zenith 90–102°, where the reference radiance is ≥ 10⁻⁶ W m⁻² sr⁻¹ nm⁻¹
//!   (below that the sky is black to the eye and a relative error means nothing);
//!
//! and the transmittance of the view ray (to the ground or the top) where the reference
//! transmittance is ≥ 10⁻³ (a darker ray contributes nothing visible through it).

use crate::accuracy::{low_sun_queries, lut_sample, reference_samples, relative_errors, standard_queries, ErrorStats, Query};
use crate::bake::{bake_cpu, bake_gpu, BakeOptions};
use crate::gpu::Gpu;
use crate::reference::Samples;
use skylut::render::{Projection, SkyRenderer, SkyView};
use skylut::{Atmosphere, InscatterEncoding, LutSizes, Luts, Precision, RaySample};
use std::path::Path;
use std::time::Instant;

/// Smallest reference radiance a twilight error is computed for (W m⁻² sr⁻¹ nm⁻¹).
pub const TWILIGHT_FLOOR: f64 = 1e-6;
/// Highest sun zenith (degrees) of the day group.
pub const DAY_MAX_SUN_ZENITH: f64 = 80.0;
/// Highest sun zenith (degrees) of the sunset group (twilight is beyond).
pub const SUNSET_MAX_SUN_ZENITH: f64 = 90.0;
/// Queries of the standard set in the eval.
pub const STANDARD_QUERIES: usize = 2000;
/// Queries of the low-sun set in the eval (issue 8 asks for at least 1 000).
pub const LOW_SUN_QUERIES: usize = 1200;
/// Smallest reference transmittance a transmittance error is computed for.
pub const TRANSMITTANCE_FLOOR: f64 = 1e-3;

/// One configuration of the sweep.
#[derive(Clone, Debug)]
pub struct Config {
    /// Short unique name, e.g. `nu=4` or `default`.
    pub name: String,
    /// The axis this configuration varies (`default`, `nu`, `mu_s`, …, `combined`).
    pub axis: &'static str,
    pub options: BakeOptions,
}

impl Config {
    fn new(name: impl Into<String>, axis: &'static str, options: BakeOptions) -> Config {
        Config { name: name.into(), axis, options }
    }
}

/// The sweep: one axis at a time around [`BakeOptions::default`], then combined sizes.
/// `quick` gives a three-configuration sweep at small sizes for tests.
pub fn sweep(quick: bool) -> Vec<Config> {
    let d = BakeOptions::default();
    let with_sizes = |f: &dyn Fn(&mut LutSizes)| {
        let mut o = d;
        f(&mut o.sizes);
        o
    };
    if quick {
        let small = LutSizes { optical_depth_mu: 64, optical_depth_r: 16, inscatter_nu: 2, inscatter_mu_s: 8, inscatter_mu: 16, inscatter_r: 4 };
        let base = BakeOptions { sizes: small, samples: Samples { optical_depth: 64, view: 8, sun: 8 }, ..d };
        return vec![
            Config::new("default", "default", base),
            Config::new("nu=1", "nu", BakeOptions { sizes: LutSizes { inscatter_nu: 1, ..small }, ..base }),
            Config::new("float", "precision", BakeOptions { precision: Precision::Float, ..base }),
        ];
    }
    let mut out = vec![Config::new("default", "default", d)];
    for nu in [1, 4, 16] {
        out.push(Config::new(format!("nu={nu}"), "nu", with_sizes(&|s| s.inscatter_nu = nu)));
    }
    for mu_s in [16, 48, 64] {
        out.push(Config::new(format!("mu_s={mu_s}"), "mu_s", with_sizes(&|s| s.inscatter_mu_s = mu_s)));
    }
    for mu in [48, 192] {
        out.push(Config::new(format!("mu={mu}"), "mu", with_sizes(&|s| s.inscatter_mu = mu)));
    }
    for r in [12, 48] {
        out.push(Config::new(format!("r={r}"), "r", with_sizes(&|s| s.inscatter_r = r)));
    }
    for (mu, r) in [(128, 32), (512, 128)] {
        out.push(Config::new(
            format!("od={mu}x{r}"),
            "optical_depth",
            with_sizes(&|s| {
                s.optical_depth_mu = mu;
                s.optical_depth_r = r;
            }),
        ));
    }
    // Bake quadrature: Gauss–Legendre nodes per view-ray piece (and optical-depth intervals).
    for (label, samples) in [
        ("samples=128/6", Samples { optical_depth: 128, view: 6, ..d.samples }),
        ("samples=256/8", Samples { view: 8, ..d.samples }),
        ("samples=256/12", Samples { view: 12, ..d.samples }),
        ("samples=256/16", Samples { view: 16, ..d.samples }),
        ("samples=512/24", Samples { optical_depth: 512, view: 24, ..d.samples }),
    ] {
        out.push(Config::new(label, "samples", BakeOptions { samples, ..d }));
    }
    // The low-sun ideas, one at a time against the default (which has them all).
    out.push(Config::new(
        "no-shadow-model",
        "encoding",
        BakeOptions { encoding: InscatterEncoding { shadow_model: false, ..d.encoding }, ..d },
    ));
    out.push(Config::new(
        "linear-sun-blend",
        "encoding",
        BakeOptions { encoding: InscatterEncoding { geometric_sun: false, ..d.encoding }, ..d },
    ));
    out.push(Config::new(
        "no-sun-model",
        "encoding",
        BakeOptions { encoding: InscatterEncoding { sun_model: false, ..d.encoding }, ..d },
    ));
    out.push(Config::new(
        "v1-like",
        "encoding",
        BakeOptions { encoding: InscatterEncoding { shadow_model: false, geometric_sun: false, sun_model: false }, ..d },
    ));
    out.push(Config::new("nested-sun", "encoding", BakeOptions { nested_sun: true, ..d }));
    out.push(Config::new("float", "precision", BakeOptions { precision: Precision::Float, ..d }));
    let linear = skylut::mapping::LutDomain { parameterization: skylut::mapping::Parameterization::Linear, ..d.domain };
    out.push(Config::new("linear", "mapping", BakeOptions { domain: linear, ..d }));
    out.push(Config::new(
        "linear,mu=192,r=48",
        "mapping",
        BakeOptions {
            domain: linear,
            sizes: LutSizes { inscatter_mu: 192, inscatter_r: 48, ..d.sizes },
            ..d
        },
    ));
    let combined = [
        ("small", [4, 16, 48, 12]),
        ("medium", [8, 16, 64, 16]),
        ("mu_s=64,nu=16", [16, 64, 96, 24]),
        ("large", [8, 64, 128, 32]),
    ];
    for (name, [nu, mu_s, mu, r]) in combined {
        let sizes = LutSizes { inscatter_nu: nu, inscatter_mu_s: mu_s, inscatter_mu: mu, inscatter_r: r, ..d.sizes };
        out.push(Config::new(name, "combined", BakeOptions { sizes, ..d }));
    }
    out
}

/// Per-channel error statistics of one group of queries, plus all channels pooled.
#[derive(Clone, Copy, Debug, Default)]
pub struct ChannelErrors {
    pub channels: [ErrorStats; 3],
    pub all: ErrorStats,
}

impl ChannelErrors {
    fn of(errors: &[Vec<f64>; 3]) -> ChannelErrors {
        let pooled: Vec<f64> = errors.iter().flatten().copied().collect();
        ChannelErrors { channels: std::array::from_fn(|c| ErrorStats::of(&errors[c])), all: ErrorStats::of(&pooled) }
    }
}

/// A set of tables' errors against the reference, by query group (see the module doc).
#[derive(Clone, Copy, Debug, Default)]
pub struct GroupErrors {
    /// Day: sun zenith ≤ 80°.
    pub sky: ChannelErrors,
    /// Day, views within ±1° of the horizon.
    pub horizon: ChannelErrors,
    /// Sun zenith 80–90°.
    pub sunset: ChannelErrors,
    /// Sunset, views within ±1° of the horizon.
    pub sunset_horizon: ChannelErrors,
    /// Sun zenith 90–102°, reference ≥ [`TWILIGHT_FLOOR`].
    pub twilight: ChannelErrors,
    pub transmittance: ChannelErrors,
}

/// The query group of a query by its sun zenith: "day", "sunset" or "twilight".
pub fn sun_group(q: &Query) -> &'static str {
    if q.sun_zenith_deg <= DAY_MAX_SUN_ZENITH {
        "day"
    } else if q.sun_zenith_deg <= SUNSET_MAX_SUN_ZENITH {
        "sunset"
    } else {
        "twilight"
    }
}

/// Errors of `luts` over `queries` against `reference` (same order), grouped as in the module
/// doc (a scene profile passes only the queries of its domain).
pub fn group_errors(luts: &Luts, queries: &[Query], reference: &[RaySample]) -> GroupErrors {
    group_errors_by(luts.atmosphere().bottom_radius, queries, reference, |q| lut_sample(luts, q))
}

/// [`group_errors`] of any single-scattering lookup `sample` (e.g. another method's tables,
/// `crate::bruneton`) on a planet of radius `bottom` (m).
pub fn group_errors_by(bottom: f64, queries: &[Query], reference: &[RaySample], sample: impl Fn(&Query) -> RaySample) -> GroupErrors {
    let mut groups: [[Vec<f64>; 3]; 6] = Default::default();
    const SKY: usize = 0;
    const HORIZON: usize = 1;
    const SUNSET: usize = 2;
    const SUNSET_HORIZON: usize = 3;
    const TWILIGHT: usize = 4;
    const TRANSMITTANCE: usize = 5;
    for (q, want) in queries.iter().zip(reference) {
        let got = sample(q);
        let at_horizon = (q.view_zenith_deg - q.horizon_zenith_deg(bottom)).abs() <= 1.0;
        for c in 0..3 {
            let one = |a: f64, b: f64, floor: f64| relative_errors([a; 3], [b; 3], floor).next();
            if let Some(e) = one(got.transmittance[c], want.transmittance[c], TRANSMITTANCE_FLOOR) {
                groups[TRANSMITTANCE][c].push(e);
            }
            let (group, band, floor) = match sun_group(q) {
                "day" => (SKY, HORIZON, 0.0),
                "sunset" => (SUNSET, SUNSET_HORIZON, 0.0),
                _ => (TWILIGHT, TWILIGHT, TWILIGHT_FLOOR),
            };
            if let Some(e) = one(got.radiance[c], want.radiance[c], floor) {
                groups[group][c].push(e);
                if at_horizon && band != group {
                    groups[band][c].push(e);
                }
            }
        }
    }
    GroupErrors {
        sky: ChannelErrors::of(&groups[SKY]),
        horizon: ChannelErrors::of(&groups[HORIZON]),
        sunset: ChannelErrors::of(&groups[SUNSET]),
        sunset_horizon: ChannelErrors::of(&groups[SUNSET_HORIZON]),
        twilight: ChannelErrors::of(&groups[TWILIGHT]),
        transmittance: ChannelErrors::of(&groups[TRANSMITTANCE]),
    }
}

/// What one configuration costs and how wrong it is.
#[derive(Clone, Debug)]
pub struct Measured {
    pub config: Config,
    /// Bytes of the tables as stored: optical depth 4 float channels, inscatter 6 channels of
    /// 2 (half) or 4 (float) bytes per texel.
    pub table_bytes: u64,
    /// Bytes of the two EXR files (ZIP-compressed) on disk.
    pub file_bytes: u64,
    /// Wall time of the GPU bake (both passes, upload and readback included), the faster of
    /// two bakes (the first also builds the configuration's pipelines), s.
    pub bake_gpu_s: Option<f64>,
    /// Wall time of the CPU bake (float64 integrator, all cores), s.
    pub bake_cpu_s: Option<f64>,
    /// Single-threaded CPU `Luts::sample` calls per second over the query set.
    pub cpu_samples_per_s: f64,
    /// GPU time of one 1920×1080 sky frame (median of several, submit to completion), ms.
    pub gpu_frame_ms: Option<f64>,
    pub errors: GroupErrors,
}

/// Bytes of a table set as stored (see [`Measured::table_bytes`]); without a Mie table the
/// inscatter has 3 channels instead of 6.
pub fn table_bytes(sizes: &LutSizes, precision: Precision, has_mie: bool) -> u64 {
    let od = sizes.optical_depth_mu as u64 * sizes.optical_depth_r as u64 * 4 * 4;
    let [w, h, d] = sizes.inscatter_extent();
    let per_value = if precision == Precision::Half { 2 } else { 4 };
    let channels = if has_mie { 6 } else { 3 };
    od + w as u64 * h as u64 * d as u64 * channels * per_value
}

/// Bakes `options` on `gpu` if given and on the CPU if `cpu` (or when there is no GPU), timing
/// each bake (wall time, s; on the GPU the faster of two bakes: the first builds the
/// configuration's pipelines, which a single timed bake would charge to some configurations
/// and not others). Returns the GPU bake's tables when there is one — the product path — else
/// the CPU bake's.
pub fn bake_timed(
    atmosphere: &Atmosphere,
    options: &BakeOptions,
    gpu: Option<&Gpu>,
    cpu: bool,
) -> Result<(Luts, Option<f64>, Option<f64>), String> {
    let mut luts = None;
    let mut bake_gpu_s = None;
    // The nested-sun bake is CPU-only (see BakeOptions::nested_sun).
    let gpu = if options.nested_sun { None } else { gpu };
    if let Some(gpu) = gpu {
        for _ in 0..2 {
            let start = Instant::now();
            let (l, _) = bake_gpu(gpu, atmosphere, options).map_err(|e| format!("GPU bake: {e}"))?;
            let seconds = start.elapsed().as_secs_f64();
            bake_gpu_s = Some(bake_gpu_s.map_or(seconds, |s: f64| s.min(seconds)));
            luts = Some(l);
        }
    }
    let mut bake_cpu_s = None;
    if cpu || luts.is_none() {
        let start = Instant::now();
        let (l, _) = bake_cpu(atmosphere, options);
        bake_cpu_s = Some(start.elapsed().as_secs_f64());
        luts.get_or_insert(l);
    }
    let luts = luts.expect("the CPU bakes when no GPU did");
    Ok((luts, bake_gpu_s, bake_cpu_s))
}

/// The eval's queries: `n` of the standard set followed by `n_low_sun` of the low-sun set.
pub fn eval_queries(n: usize, n_low_sun: usize, bottom_radius: f64) -> Vec<Query> {
    let mut queries = standard_queries(n, bottom_radius);
    queries.extend(low_sun_queries(n_low_sun, bottom_radius));
    queries
}

/// The query set ([`eval_queries`]) with its reference answers, cached in `cache` (a CSV
/// written by this function) when it matches the atmosphere, the query counts and the
/// reference counts.
pub fn reference_set(atmosphere: &Atmosphere, n: usize, n_low_sun: usize, cache: Option<&Path>) -> Result<(Vec<Query>, Vec<RaySample>), String> {
    let queries = eval_queries(n, n_low_sun, atmosphere.bottom_radius);
    if let Some(reference) = cache.and_then(|path| read_reference(atmosphere, n, n_low_sun, &queries, path)) {
        return Ok((queries, reference));
    }
    let start = Instant::now();
    let reference = reference_samples(atmosphere, &queries, Samples::REFERENCE);
    eprintln!("reference: {} queries in {:.1} s", queries.len(), start.elapsed().as_secs_f64());
    if let Some(path) = cache {
        let text = reference_csv(atmosphere, n, n_low_sun, &queries, &reference);
        write_atomic(path, text.as_bytes()).map_err(|e| format!("writing {}: {e}", path.display()))?;
    }
    Ok((queries, reference))
}

/// [`reference_set`] reading `cache` when it matches but never writing it (a stale or missing
/// cache is recomputed in memory, slowly): for tests and benches.
pub fn reference_set_read_only(atmosphere: &Atmosphere, n: usize, n_low_sun: usize, cache: &Path) -> Result<(Vec<Query>, Vec<RaySample>), String> {
    let queries = eval_queries(n, n_low_sun, atmosphere.bottom_radius);
    match read_reference(atmosphere, n, n_low_sun, &queries, cache) {
        Some(reference) => Ok((queries, reference)),
        None => reference_set(atmosphere, n, n_low_sun, None),
    }
}

/// The reference answers in the cache `path`, if it was written for these queries.
fn read_reference(atmosphere: &Atmosphere, n: usize, n_low_sun: usize, queries: &[Query], path: &Path) -> Option<Vec<RaySample>> {
    let text = std::fs::read_to_string(path).ok()?;
    if text.lines().next() != Some(reference_stamp(atmosphere, n, n_low_sun).as_str()) {
        return None;
    }
    parse_reference(&text, queries)
}

/// The first line of a reference cache: what it was computed for.
fn reference_stamp(atmosphere: &Atmosphere, n: usize, n_low_sun: usize) -> String {
    let samples = Samples::REFERENCE;
    format!(
        "# skylut eval reference: config {} queries {n} low-sun {n_low_sun} samples {}/{}/{}",
        atmosphere.config_hash(),
        samples.optical_depth,
        samples.view,
        samples.sun
    )
}

/// The text of a reference cache ([`reference_set`] reads it back): the stamp, a header, then
/// one row per query with its reference radiance and transmittance.
pub fn reference_csv(atmosphere: &Atmosphere, n: usize, n_low_sun: usize, queries: &[Query], reference: &[RaySample]) -> String {
    let mut text = format!(
        "{}\nheight_m,view_zenith_deg,sun_zenith_deg,azimuth_deg,radiance_r,radiance_g,radiance_b,transmittance_r,transmittance_g,transmittance_b\n",
        reference_stamp(atmosphere, n, n_low_sun)
    );
    for (q, s) in queries.iter().zip(reference) {
        let [r, g, b] = s.radiance;
        let [tr, tg, tb] = s.transmittance;
        text += &format!(
            "{:e},{:e},{:e},{:e},{r:e},{g:e},{b:e},{tr:e},{tg:e},{tb:e}\n",
            q.height_m, q.view_zenith_deg, q.sun_zenith_deg, q.azimuth_deg
        );
    }
    text
}

fn parse_reference(text: &str, queries: &[Query]) -> Option<Vec<RaySample>> {
    let rows: Vec<&str> = text.lines().skip(2).collect();
    if rows.len() != queries.len() {
        return None;
    }
    rows.iter()
        .zip(queries)
        .map(|(row, q)| {
            let v: Vec<f64> = row.split(',').map(|x| x.parse().ok()).collect::<Option<_>>()?;
            let same = v.len() == 10
                && v[0] == q.height_m
                && v[1] == q.view_zenith_deg
                && v[2] == q.sun_zenith_deg
                && v[3] == q.azimuth_deg;
            same.then(|| RaySample { radiance: [v[4], v[5], v[6]], transmittance: [v[7], v[8], v[9]] })
        })
        .collect()
}

/// The view every GPU frame timing renders: 1920×1080 perspective, 60° vertical field of view,
/// from 100 m looking at the horizon towards azimuth 30° with the sun at zenith 80°, azimuth 0°.
pub fn benchmark_view() -> SkyView {
    let sun_zenith = 80f32.to_radians();
    SkyView {
        projection: Projection::Perspective { vertical_fov_rad: 60f32.to_radians() },
        width: 1920,
        height: 1080,
        height_m: 100.0,
        orientation: SkyView::look_towards(30f32.to_radians(), 10f32.to_radians()),
        sun_direction: glam::Vec3::new(0.0, sun_zenith.sin(), sun_zenith.cos()),
        exposure: 1.0,
    }
}

/// Median GPU time (ms) of `frames` 1920×1080 frames of `luts` ([`benchmark_view`]) into an
/// rgba16float target, each submitted and waited for (after one warm-up frame).
pub fn gpu_frame_ms(device: &wgpu::Device, queue: &wgpu::Queue, luts: &Luts, frames: usize) -> Result<f64, String> {
    let format = wgpu::TextureFormat::Rgba16Float;
    let renderer = SkyRenderer::new(device, queue, luts, format).map_err(|e| e.to_string())?;
    let view = benchmark_view();
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("skylut eval target"),
        size: wgpu::Extent3d { width: view.width, height: view.height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let target = texture.create_view(&wgpu::TextureViewDescriptor::default());
    let mut times = Vec::new();
    for i in 0..=frames {
        let start = Instant::now();
        renderer.render(device, queue, &target, &view).map_err(|e| e.to_string())?;
        device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| e.to_string())?;
        if i > 0 {
            times.push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    times.sort_by(f64::total_cmp);
    Ok(times[times.len() / 2])
}

/// Single-threaded `Luts::sample` calls per second over `queries` (at least ~0.2 s of calls).
pub fn cpu_samples_per_s(luts: &Luts, queries: &[Query]) -> f64 {
    let start = Instant::now();
    let mut calls = 0usize;
    let mut sink = 0.0;
    while calls == 0 || start.elapsed().as_secs_f64() < 0.2 {
        for q in queries {
            sink += lut_sample(luts, q).radiance[1];
        }
        calls += queries.len();
    }
    std::hint::black_box(sink);
    calls as f64 / start.elapsed().as_secs_f64()
}

/// Which backends bake each configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Backends {
    pub gpu: bool,
    pub cpu: bool,
}

/// Bakes and measures one configuration; returns the tables too. The errors come from the GPU bake when there is one
/// (the product path), else from the CPU bake.
pub fn measure(
    atmosphere: &Atmosphere,
    config: &Config,
    gpu: Option<&Gpu>,
    backends: Backends,
    queries: &[Query],
    reference: &[RaySample],
    scratch: &Path,
) -> Result<(Measured, Luts), String> {
    if !backends.gpu && !backends.cpu {
        return Err(format!("{}: no backend baked it", config.name));
    }
    let gpu = if backends.gpu { gpu } else { None };
    let (luts, bake_gpu_s, bake_cpu_s) =
        bake_timed(atmosphere, &config.options, gpu, backends.cpu).map_err(|e| format!("{}: {e}", config.name))?;
    let dir = scratch.join(config.name.replace(['/', '='], "_"));
    skylut::save_luts(&dir, &luts).map_err(|e| e.to_string())?;
    let file_bytes = [skylut::format::OPTICAL_DEPTH_FILE, skylut::format::INSCATTER_FILE]
        .iter()
        .map(|f| std::fs::metadata(dir.join(f)).map(|m| m.len()).unwrap_or(0))
        .sum();
    let _ = std::fs::remove_dir_all(&dir);
    let gpu_frame_ms = match gpu {
        Some(gpu) => Some(gpu_frame_ms(&gpu.device, &gpu.queue, &luts, 5)?),
        None => None,
    };
    let measured = Measured {
        config: config.clone(),
        table_bytes: table_bytes(&luts.sizes(), luts.precision(), luts.has_mie()),
        file_bytes,
        bake_gpu_s,
        bake_cpu_s,
        cpu_samples_per_s: cpu_samples_per_s(&luts, queries),
        gpu_frame_ms,
        errors: group_errors(&luts, queries, reference),
    };
    Ok((measured, luts))
}

/// Indices of the configurations on the Pareto front of (cost, error): none of the others is
/// at most as costly and at most as wrong with one of the two strictly smaller.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let mut front: Vec<usize> = (0..points.len())
        .filter(|&i| {
            let (ci, ei) = points[i];
            !points.iter().enumerate().any(|(j, &(cj, ej))| j != i && cj <= ci && ej <= ei && (cj < ci || ej < ei))
        })
        .collect();
    front.sort_by(|&a, &b| points[a].0.total_cmp(&points[b].0));
    front
}

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename, so a
/// reader never sees a half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent)?;
    }
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}

/// Distances of the aerial-perspective study (m).
pub const AERIAL_DISTANCES: [f64; 6] = [10.0, 100.0, 1000.0, 10_000.0, 50_000.0, 200_000.0];

/// One segment of the aerial-perspective study.
#[derive(Clone, Copy, Debug)]
pub struct Segment {
    pub query: Query,
    pub distance_m: f64,
}

/// The aerial-perspective segment set (1 134 segments, the one of `docs/AERIAL.md`): heights
/// 10 m, 2 km, 10 km × [`AERIAL_DISTANCES`] × view zeniths 0°, 60°, 85°, 89.5°, 90°, 90.5°, 95°
/// × sun zeniths 20°, 60°, 85° × azimuths 0°, 90°, 180°.
pub fn aerial_segments() -> Vec<Segment> {
    let mut out = Vec::new();
    for height_m in [10.0, 2000.0, 10_000.0] {
        for distance_m in AERIAL_DISTANCES {
            for view_zenith_deg in [0.0, 60.0, 85.0, 89.5, 90.0, 90.5, 95.0] {
                for sun_zenith_deg in [20.0, 60.0, 85.0] {
                    for azimuth_deg in [0.0, 90.0, 180.0] {
                        let query = Query { height_m, view_zenith_deg, sun_zenith_deg, azimuth_deg };
                        out.push(Segment { query, distance_m });
                    }
                }
            }
        }
    }
    out
}

/// Error and cost of one aerial-perspective mode at one distance.
#[derive(Clone, Debug)]
pub struct AerialRow {
    pub mode: skylut::AerialMode,
    pub distance_m: f64,
    /// Relative error of the segment's transmittance, all channels.
    pub transmittance: ErrorStats,
    /// Relative error of the segment's inscatter L_in, all channels.
    pub inscatter: ErrorStats,
    /// Mean single-threaded CPU cost per call over every segment (ns).
    pub cpu_ns_per_call: f64,
}

/// Each aerial-perspective mode of `luts` against the reference over [`aerial_segments`].
pub fn aerial_study(luts: &Luts) -> Vec<AerialRow> {
    use rayon::prelude::*;
    let atmosphere = luts.atmosphere();
    let segments = aerial_segments();
    let start = Instant::now();
    let reference: Vec<RaySample> = segments
        .par_iter()
        .map(|s| {
            let (mu, mu_s, nu) = s.query.cosines();
            crate::reference::sky_sample(atmosphere, s.query.height_m, mu, mu_s, nu, Some(s.distance_m), Samples::REFERENCE)
        })
        .collect();
    eprintln!("aerial reference: {} segments in {:.1} s", segments.len(), start.elapsed().as_secs_f64());
    let mut rows = Vec::new();
    for mode in skylut::AerialMode::ALL {
        let evaluate = |s: &Segment| {
            let (mu, mu_s, nu) = s.query.cosines();
            skylut::aerial_perspective(luts, mode, s.query.height_m, mu, mu_s, nu, s.distance_m)
                .expect("the segment set has finite, non-negative inputs")
        };
        let start = Instant::now();
        let mut sink = 0.0;
        let rounds = 10;
        for _ in 0..rounds {
            for s in &segments {
                sink += evaluate(s).inscatter[1];
            }
        }
        std::hint::black_box(sink);
        let cpu_ns_per_call = start.elapsed().as_nanos() as f64 / (rounds * segments.len()) as f64;
        for distance in AERIAL_DISTANCES {
            let (mut t, mut l) = (Vec::new(), Vec::new());
            for (s, want) in segments.iter().zip(&reference) {
                if s.distance_m == distance {
                    let got = evaluate(s);
                    t.extend(relative_errors(got.transmittance, want.transmittance, TRANSMITTANCE_FLOOR));
                    l.extend(relative_errors(got.inscatter, want.radiance, 0.0));
                }
            }
            rows.push(AerialRow {
                mode,
                distance_m: distance,
                transmittance: ErrorStats::of(&t),
                inscatter: ErrorStats::of(&l),
                cpu_ns_per_call,
            });
        }
    }
    rows
}

/// Everything one `skylut eval` run measured, for [`crate::eval_report::accuracy_md`].
#[derive(Clone, Debug)]
pub struct EvalResults {
    /// UTC date of the run (YYYY-MM-DD).
    pub date: String,
    /// The GPU adapter, if any.
    pub adapter: Option<String>,
    /// Threads the CPU bake used.
    pub cpu_threads: usize,
    /// Size of the query set.
    pub queries: usize,
    /// Whether this was a `--quick` run (small tables; not the study).
    pub quick: bool,
    pub rows: Vec<Measured>,
    pub aerial: Vec<AerialRow>,
    /// Summary lines of the multiple-scattering study (`crate::multiple_study::summary`), or
    /// empty without a path-traced cache.
    pub multiple_summary: String,
}
