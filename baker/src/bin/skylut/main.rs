//! `skylut`: bake atmospheric-scattering LUTs, inspect them, and sample them.
//!
//! ```text
//! skylut bake --preset earth --out runtime/luts/earth
//! skylut info runtime/luts/earth
//! skylut sample --luts runtime/luts/earth --queries queries.csv [--single | --reference [single|path-traced]]
//! ```

use clap::{Parser, Subcommand, ValueEnum};
use skylut::{Atmosphere, LutSizes, Precision};
use skylut_baker::gpu::Gpu;
use skylut_baker::{BakeOptions, Samples};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[macro_use]
mod out;
mod eval_cmd;
mod path_trace_cmd;
mod progress;
mod render_cmd;
mod scene;
mod sun_cmd;
mod verify_cmd;
#[cfg(feature = "viewer")]
mod view_cmd;

#[derive(Parser)]
#[command(name = "skylut", version, about = "Bake, inspect and sample atmospheric-scattering lookup tables")]
struct Cli {
    /// No progress display on stderr (it is never drawn when stderr is not a terminal).
    #[arg(long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Bake the optical-depth and inscatter tables of an atmosphere into a directory.
    Bake(BakeArgs),
    /// Print what a baked directory holds.
    Info {
        /// The baked directory.
        dir: PathBuf,
    },
    /// Sample sky radiance and transmittance for CSV queries (written to stdout).
    ///
    /// Every finite row with zeniths in [0, 180] and a distance >= 0 gets finite, non-negative
    /// values (T in [0, 1]). Clamping: the height is clamped to [0, top - bottom] (below the
    /// ground is on it; above the top is at the top, same zenith angle), and distance_m is cut
    /// where the ray meets the ground or leaves the top. Sun zeniths beyond the tables' covered
    /// range give L = 0 (except with --reference).
    Sample(SampleArgs),
    /// Render a sky image headless through the wgpu renderer (PNG + HDR EXR).
    Render(render_cmd::RenderArgs),
    /// Sweep table configurations, measure cost and error against the float64 reference, and
    /// write ACCURACY.md with CSV data and plots.
    Eval(eval_cmd::EvalArgs),
    /// Measure a baked set against the float64 reference (or a CSV of reference answers) per
    /// query group (day, sunset, twilight, transmittance), and its total radiance against
    /// path-traced answers (total-day, total-sunset, total-twilight); exit 1 when a target is
    /// missed.
    Verify(verify_cmd::VerifyArgs),
    /// Path-trace all orders of scattering (float64 Monte Carlo) for a stratified subset of the
    /// eval's queries and a ground-irradiance set; cache the answers with their standard errors,
    /// seeds and path counts as CSV.
    PathTrace(path_trace_cmd::PathTraceArgs),
    /// Open a window showing the sky: drag to look, arrows/wheel move the sun, PgUp/PgDn the
    /// height, +/- the exposure; S writes a screenshot (PNG + EXR); --config reloads on change.
    #[cfg(feature = "viewer")]
    View(view_cmd::ViewArgs),
    /// Print the topocentric sun position (NREL SPA) for a UTC time and place: zenith, azimuth, ENU direction.
    Sun(sun_cmd::SunArgs),
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Backend {
    /// The GPU if wgpu finds an adapter, else the CPU (with a notice).
    Auto,
    /// wgpu compute passes; fails if no adapter.
    Gpu,
    /// The float64 integrator at the bake's sample counts, on all cores.
    Cpu,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum PrecisionArg {
    Half,
    Float,
}

#[derive(clap::Args)]
struct BakeArgs {
    /// A built-in atmosphere: earth or paper.
    #[arg(long, conflicts_with = "config", required_unless_present = "config")]
    preset: Option<String>,
    /// An atmosphere TOML file (every field of skylut::Atmosphere).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output directory (created if missing).
    #[arg(long)]
    out: PathBuf,
    #[arg(long, value_enum, default_value = "auto")]
    backend: Backend,
    /// Table sizes as KEY=N pairs separated by commas, overriding the defaults:
    /// od_mu, od_r (optical depth), nu, mu_s, mu, r (inscatter). E.g. `nu=1,mu_s=32,mu=128,r=32`.
    /// The multiple-scattering tables keep their own sizes: see --multiple-sizes.
    #[arg(long)]
    sizes: Option<String>,
    /// Quadrature counts as KEY=N pairs: optical_depth (Simpson intervals per piece of an
    /// optical-depth ray), view (Gauss–Legendre nodes per piece of a view ray, at most 32),
    /// sun (Simpson intervals per sun-ray piece, --nested-sun only).
    #[arg(long)]
    samples: Option<String>,
    /// Integrate every node's sun ray (the reference's nested integral, ~25× slower) instead of
    /// reading the optical-depth table; CPU backend only, for accuracy studies.
    #[arg(long)]
    nested_sun: bool,
    /// Normalize the inscatter without the Earth's shadow (the encoding of format 1), for
    /// accuracy studies.
    #[arg(long)]
    no_shadow_model: bool,
    /// Blend the two nearest sun-zenith texels linearly instead of geometrically, for accuracy
    /// studies.
    #[arg(long)]
    linear_sun_blend: bool,
    /// Normalize the inscatter without the sun-attenuated model (the encoding of format 3):
    /// a cheaper lookup on the CPU, less accurate at sunset and in twilight.
    #[arg(long)]
    no_sun_model: bool,
    /// Multiple scattering: `orders` (orders of scattering, Bruneton 2017; see --orders),
    /// `lut` (Hillaire 2020's isotropic multiple-scattering LUT, cheaper) or `off` (single
    /// scattering only, the tables of format 2).
    #[arg(long, default_value = "orders")]
    multiple_scattering: String,
    /// Number of scattering orders with `--multiple-scattering orders` (2..=32; 1 is the same
    /// as `--multiple-scattering off`).
    #[arg(long, default_value_t = skylut_baker::bake::multiple::DEFAULT_ORDERS)]
    orders: u32,
    /// Multiple-scattering table sizes as KEY=N pairs: nu, mu_s, mu, r (its 4D table),
    /// irradiance_mu_s, irradiance_r (the sky-irradiance table), directions (zenith bands of
    /// the gathering sphere). E.g. `mu=64,r=16,directions=8`.
    #[arg(long)]
    multiple_sizes: Option<String>,
    /// Storage of the inscatter table.
    #[arg(long, value_enum, default_value = "half")]
    precision: PrecisionArg,
    /// Mapping of the inscatter table: horizon-aware (Bruneton 2017, the default) or linear
    /// (naive, for accuracy studies). The optical-depth table is always horizon-aware.
    #[arg(long, default_value = "horizon-aware")]
    parameterization: String,
    /// Highest view height (m) the inscatter table covers; default the whole atmosphere.
    /// Lookups from higher viewers read its top row.
    #[arg(long)]
    max_view_height: Option<f64>,
    /// Bake only what a scene uses: a built-in profile (ground, flight, orbit) or a profile
    /// TOML file. Picks the smallest sizes the error model predicts to meet the profile's
    /// target and writes plan.toml next to the tables. Excludes --sizes, --samples,
    /// --precision, --parameterization and --max-view-height.
    #[arg(long, conflicts_with_all = ["sizes", "samples", "parameterization", "max_view_height"])]
    profile: Option<String>,
    /// With --profile: the sun never sets (no twilight rows).
    #[arg(long, requires = "profile")]
    day_only: bool,
    /// With --profile: no Mie particles (no Mie table).
    #[arg(long, requires = "profile")]
    no_mie: bool,
    /// With --profile: no ozone layer.
    #[arg(long, requires = "profile")]
    no_ozone: bool,
    /// With --profile: no aerial perspective.
    #[arg(long, requires = "profile")]
    no_aerial: bool,
    /// With --profile: the accuracy target, RMS relative error of the day sky (e.g. 0.01).
    #[arg(long, requires = "profile")]
    target: Option<f64>,
    /// With --profile: measure the baked tables against the float64 reference over the
    /// standard queries in the profile's domain (a minute or two) and print the errors.
    #[arg(long, requires = "profile")]
    verify: bool,
}

#[derive(clap::Args)]
struct SampleArgs {
    /// The baked directory.
    #[arg(long)]
    luts: PathBuf,
    /// CSV of `height_m,view_zenith_deg,sun_zenith_deg,azimuth_deg[,distance_m]` rows; heights
    /// are clamped to [0, top - bottom] (see above), zeniths must be in [0, 180], distances >= 0.
    #[arg(long)]
    queries: PathBuf,
    /// Compute the values with a reference instead of the tables: `single` (the default when
    /// no value is given) the float64 single-scattering integral, which leaves out the multiple
    /// scattering the set's own values include (compare it with `--single`); `path-traced` the
    /// float64 path tracer, every order of scattering (sky rows only; `--paths` per row, with
    /// the standard errors in three more columns L_se_r, L_se_g, L_se_b; the transmittance is
    /// the float64 integral's).
    #[arg(long, num_args = 0..=1, default_missing_value = "single", value_name = "single|path-traced")]
    reference: Option<String>,
    /// With `--reference path-traced`: paths per row (~25 µs each on one core by day).
    #[arg(long, default_value_t = 65536)]
    paths: u64,
    /// The set's single scattering only, its multiple scattering left out: what `--reference`
    /// (single) computes. Rows with distance_m are then the tables' segment (as `--aerial lut`).
    #[arg(long, conflicts_with = "reference")]
    single: bool,
    /// For rows with distance_m: the aerial-perspective mode (paper, exponential or lut) that
    /// gives L (inscatter over the segment) and T (its transmittance). Default lut.
    #[arg(long, default_value = "lut")]
    aerial: String,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    progress::set_quiet(cli.quiet);
    let result = match cli.command {
        Command::Verify(args) => verify_cmd::run(args),
        #[cfg(feature = "viewer")]
        Command::View(args) => view_cmd::run(args),
        Command::Bake(args) => bake(args),
        Command::Info { dir } => info(&dir),
        Command::Sample(args) => sample(args),
        Command::Render(args) => render_cmd::run(args),
        Command::Sun(args) => sun_cmd::run(args),
        Command::Eval(args) => eval_cmd::run(args),
        Command::PathTrace(args) => path_trace_cmd::run(args),
    };
    match result.and_then(|()| out::finish()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("skylut: error: {message}");
            ExitCode::FAILURE
        }
    }
}

fn parse_pairs(text: &str, what: &str, keys: &[&str]) -> Result<Vec<(String, u32)>, String> {
    let mut out = Vec::new();
    for pair in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (k, v) = pair.split_once('=').ok_or_else(|| format!("--{what}: {pair:?} is not KEY=N"))?;
        if !keys.contains(&k) {
            return Err(format!("--{what}: unknown key {k:?} (known: {})", keys.join(", ")));
        }
        let v: u32 = v.parse().map_err(|_| format!("--{what}: {k} = {v:?} is not a positive integer"))?;
        out.push((k.to_string(), v));
    }
    Ok(out)
}

/// `--sizes KEY=N,…` over the default sizes, validated.
fn parse_sizes(text: Option<&str>) -> Result<LutSizes, String> {
    let mut sizes = LutSizes::default();
    if let Some(text) = text {
        for (k, v) in parse_pairs(text, "sizes", &["od_mu", "od_r", "nu", "mu_s", "mu", "r"])? {
            match k.as_str() {
                "od_mu" => sizes.optical_depth_mu = v,
                "od_r" => sizes.optical_depth_r = v,
                "nu" => sizes.inscatter_nu = v,
                "mu_s" => sizes.inscatter_mu_s = v,
                "mu" => sizes.inscatter_mu = v,
                _ => sizes.inscatter_r = v,
            }
        }
    }
    sizes.validate()?;
    Ok(sizes)
}

fn bake_options(args: &BakeArgs) -> Result<BakeOptions, String> {
    let sizes = parse_sizes(args.sizes.as_deref())?;
    let mut samples = Samples::BAKE;
    if let Some(text) = &args.samples {
        for (k, v) in parse_pairs(text, "samples", &["optical_depth", "view", "sun"])? {
            if !(2..=65536).contains(&v) {
                return Err(format!("--samples: {k} = {v}: must be in 2..=65536"));
            }
            match k.as_str() {
                "optical_depth" => samples.optical_depth = v,
                "view" => samples.view = v,
                _ => samples.sun = v,
            }
        }
    }
    let precision = match args.precision {
        PrecisionArg::Half => Precision::Half,
        PrecisionArg::Float => Precision::Float,
    };
    let domain = skylut::LutDomain {
        parameterization: skylut::Parameterization::from_name(&args.parameterization).map_err(|e| format!("--parameterization: {e}"))?,
        max_view_height: args.max_view_height,
    };
    if args.nested_sun && args.backend != Backend::Cpu {
        return Err("--nested-sun is a CPU-only bake: add --backend cpu".into());
    }
    let encoding = skylut::InscatterEncoding {
        shadow_model: !args.no_shadow_model,
        geometric_sun: !args.linear_sun_blend,
        sun_model: !args.no_sun_model,
    };
    let multiple = parse_multiple(&args.multiple_scattering, args.orders, args.multiple_sizes.as_deref())?;
    Ok(BakeOptions { sizes, precision, samples, domain, encoding, nested_sun: args.nested_sun, multiple })
}

/// `--multiple-scattering`, `--orders` and `--multiple-sizes`, validated.
fn parse_multiple(method: &str, orders: u32, sizes: Option<&str>) -> Result<skylut_baker::bake::MultipleOptions, String> {
    let mut options = skylut_baker::bake::MultipleOptions::default_orders();
    options.method = match method {
        "off" => None,
        "lut" => Some(skylut::MultipleMethod::Lut),
        "orders" => match orders {
            1 => None,
            2..=32 => Some(skylut::MultipleMethod::Orders(orders)),
            _ => return Err(format!("--orders {orders}: must be in 1..=32")),
        },
        other => return Err(format!("--multiple-scattering {other:?}: expected orders, lut or off")),
    };
    if let Some(text) = sizes {
        for (k, v) in parse_pairs(text, "multiple-sizes", &["nu", "mu_s", "mu", "r", "irradiance_mu_s", "irradiance_r", "directions"])? {
            match k.as_str() {
                "nu" => options.sizes.nu = v,
                "mu_s" => options.sizes.mu_s = v,
                "mu" => options.sizes.mu = v,
                "r" => options.sizes.r = v,
                "irradiance_mu_s" => options.irradiance_sizes.mu_s = v,
                "irradiance_r" => options.irradiance_sizes.r = v,
                _ => options.directions = v,
            }
        }
    }
    options.validate().map_err(|e| format!("--multiple-sizes: {e}"))?;
    Ok(options)
}

/// The atmosphere of `--preset NAME` or `--config FILE.toml` (bake, path-trace).
pub(crate) fn load_atmosphere(preset: Option<&str>, config: Option<&Path>) -> Result<Atmosphere, String> {
    match (preset, config) {
        (Some(name), _) => Atmosphere::preset(name).map_err(|e| e.to_string()),
        (None, Some(path)) => {
            let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
            Atmosphere::from_toml_str(&text).map_err(|e| format!("{}: {e}", path.display()))
        }
        (None, None) => Err("give --preset or --config".into()),
    }
}

fn bake(args: BakeArgs) -> Result<(), String> {
    let mut atmosphere = load_atmosphere(args.preset.as_deref(), args.config.as_deref())?;
    let mut options = bake_options(&args)?;
    let plan = match &args.profile {
        Some(name) => {
            let plan = profile_plan(&args, name, &atmosphere)?;
            atmosphere = plan.atmosphere.clone();
            options = BakeOptions { precision: options.precision, ..plan.options };
            Some(plan)
        }
        None => None,
    };
    options.validate(&atmosphere)?;
    let gpu = match args.backend {
        Backend::Cpu => None,
        Backend::Gpu => Some(Gpu::new().map_err(|e| e.to_string())?),
        Backend::Auto => match Gpu::new() {
            Ok(gpu) => Some(gpu),
            Err(e) => {
                eprintln!("skylut: {e}; baking on the CPU instead");
                None
            }
        },
    };
    let device = if gpu.is_some() { "GPU" } else { "CPU" };
    let progress = progress::Progress::after_a_second(&format!("baking on the {device}"));
    // The spinner names the pass that is running.
    let on_pass = |pass: &'static str| progress.set_message(&format!("baking on the {device}: {pass}"));
    let (luts, report) = match &gpu {
        Some(gpu) => {
            outln!("adapter: {}", gpu.describe());
            match skylut_baker::bake_gpu_reporting(gpu, &atmosphere, &options, &on_pass) {
                Ok(done) => done,
                Err(e) if args.backend == Backend::Auto => {
                    eprintln!("skylut: GPU bake failed ({e}); baking on the CPU instead");
                    skylut_baker::bake_cpu_reporting(&atmosphere, &options, &on_pass)
                }
                Err(e) => return Err(e.to_string()),
            }
        }
        None => skylut_baker::bake_cpu_reporting(&atmosphere, &options, &on_pass),
    };
    progress.finish();
    outln!("device: {}", report.device);
    for (pass, time) in &report.passes {
        outln!("pass {pass}: {:.3} s", time.as_secs_f64());
    }
    for notice in &report.notices {
        eprintln!("skylut: {notice}");
    }
    let progress = progress::Progress::after_a_second(&format!("writing {}", args.out.display()));
    skylut::save_luts(&args.out, &luts).map_err(|e| e.to_string())?;
    progress.finish();
    outln!("wrote {} (config hash {})", args.out.display(), &luts.atmosphere().config_hash()[..16]);
    if let Some(plan) = plan {
        let path = args.out.join("plan.toml");
        skylut_baker::eval::write_atomic(&path, plan.describe().as_bytes()).map_err(|e| format!("writing {}: {e}", path.display()))?;
        outln!("wrote {}", path.display());
        if args.verify {
            let thickness = atmosphere.top_radius - atmosphere.bottom_radius;
            let queries: Vec<_> = skylut_baker::accuracy::standard_queries(2000, atmosphere.bottom_radius)
                .into_iter()
                .filter(|q| plan.profile.covers(q, thickness))
                .collect();
            let spinner = progress::Progress::after_a_second(&format!("reference answers for {} queries", queries.len()));
            let reference = skylut_baker::accuracy::reference_samples(&atmosphere, &queries, Samples::REFERENCE);
            spinner.finish();
            let e = skylut_baker::eval::group_errors(&luts, &queries, &reference);
            outln!("verified over {} queries in the profile's domain:", queries.len());
            outln!("  sky radiance (day): {}", e.sky.all);
            outln!("  horizon band (day): {}", e.horizon.all);
            if plan.profile.twilight {
                outln!("  twilight: {}", e.twilight.all);
            }
            outln!("  transmittance: {}", e.transmittance.all);
            if e.sky.all.rms > plan.profile.target_rms {
                return Err(format!(
                    "profile {}: measured sky RMS {:.3} % misses the target {:.3} %",
                    plan.profile.name,
                    100.0 * e.sky.all.rms,
                    100.0 * plan.profile.target_rms
                ));
            }
        }
    }
    Ok(())
}

/// The profile named by `--profile` with the command line's adjustments, planned for
/// `atmosphere`; prints the plan.
fn profile_plan(args: &BakeArgs, name: &str, atmosphere: &Atmosphere) -> Result<skylut_baker::profile::Plan, String> {
    use skylut_baker::profile::{plan, ErrorModel, Profile};
    let mut profile = if name.ends_with(".toml") {
        let text = std::fs::read_to_string(name).map_err(|e| format!("--profile {name}: {e}"))?;
        Profile::from_toml_str(&text).map_err(|e| format!("--profile {name}: {e}"))?
    } else {
        Profile::builtin(name).map_err(|e| format!("--profile: {e}"))?
    };
    if args.day_only {
        profile.twilight = false;
        profile.name += "+day";
    }
    if args.no_mie {
        profile.mie = false;
        profile.name += "+no-mie";
    }
    if args.no_ozone {
        profile.ozone = false;
        profile.name += "+no-ozone";
    }
    if args.no_aerial {
        profile.aerial = None;
        profile.name += "+no-aerial";
    }
    if let Some(t) = args.target {
        profile.target_rms = t;
    }
    let model = ErrorModel::committed()?;
    let plan = plan(atmosphere, &profile, &model).map_err(|e| format!("--profile {name}: {e}"))?;
    let s = &plan.options.sizes;
    outln!(
        "profile {}: inscatter ν{} μs{} μ{} r{}, heights {}, sun to {:.2}°, aerial mode {}, {:.2} MB ({:.1} % of the full default set), predicted day sky RMS {:.3} %",
        plan.profile.name,
        s.inscatter_nu,
        s.inscatter_mu_s,
        s.inscatter_mu,
        s.inscatter_r,
        plan.options.domain.max_view_height.map_or("all".to_string(), |h| format!("0–{h:.0} m")),
        plan.atmosphere.max_sun_zenith_deg,
        plan.aerial_mode.map_or("none", |m| m.name()),
        plan.bytes as f64 / 1e6,
        100.0 * plan.bytes as f64 / plan.full_bytes as f64,
        100.0 * plan.predicted_sky_rms
    );
    for reason in &plan.reasons {
        outln!("  {reason}");
    }
    Ok(plan)
}

fn info(dir: &Path) -> Result<(), String> {
    let luts = skylut::load_luts(dir).map_err(|e| e.to_string())?;
    let s = luts.sizes();
    let a = luts.atmosphere();
    let file_size = |name: &str| std::fs::metadata(dir.join(name)).map(|m| m.len()).unwrap_or(0);
    outln!("directory: {}", dir.display());
    outln!("format version: {}", skylut::format::FORMAT_VERSION);
    outln!("config hash: {}", a.config_hash());
    outln!(
        "optical_depth.exr: {} x {} (view zenith x height), float, {} bytes",
        s.optical_depth_mu,
        s.optical_depth_r,
        file_size(skylut::format::OPTICAL_DEPTH_FILE)
    );
    let [w, h, d] = s.inscatter_extent();
    outln!(
        "inscatter.exr: {w} x {h} x {d} (nu {} x sun zenith {}, view zenith {}, height {}), {}, {} bytes",
        s.inscatter_nu,
        s.inscatter_mu_s,
        s.inscatter_mu,
        s.inscatter_r,
        skylut::format::precision_name(luts.precision()),
        file_size(skylut::format::INSCATTER_FILE)
    );
    outln!(
        "inscatter domain: {} mapping, view heights 0–{} m{}",
        luts.domain().parameterization.name(),
        luts.planet().max_view_height,
        if luts.has_mie() { "" } else { ", no Mie table" }
    );
    outln!("inscatter encoding: {}", skylut::format::encoding_attribute(&luts.encoding()));
    match &luts.multiple() {
        Some(m) => {
            let [w, h, d] = m.sizes.extent();
            outln!(
                "multiple.exr: {w} x {h} x {d} (nu {} x sun zenith {}, view zenith {}, height {}), {} ({}), {} bytes",
                m.sizes.nu,
                m.sizes.mu_s,
                m.sizes.mu,
                m.sizes.r,
                m.method.name(),
                skylut::format::precision_name(luts.precision()),
                file_size(skylut::format::MULTIPLE_FILE)
            );
            outln!(
                "irradiance.exr: {} x {} (sun zenith x height), float, {} bytes",
                m.irradiance_sizes.mu_s,
                m.irradiance_sizes.r,
                file_size(skylut::format::IRRADIANCE_FILE)
            );
        }
        None => outln!("multiple scattering: none (single scattering only)"),
    }
    outln!(
        "planet: bottom {} m, top {} m; sun zenith covered to {}°",
        a.bottom_radius, a.top_radius, a.max_sun_zenith_deg
    );
    outln!(
        "model: mie {} ({}, g = {}), ozone {}, sun attenuation {}",
        on_off(a.mie_enabled),
        match a.mie_phase {
            skylut::atmosphere::MiePhase::HenyeyGreenstein => "henyey_greenstein",
            skylut::atmosphere::MiePhase::CornetteShanks => "cornette_shanks",
        },
        a.mie_g,
        on_off(a.ozone_enabled),
        on_off(a.sun_attenuation)
    );
    Ok(())
}

fn on_off(b: bool) -> &'static str {
    if b { "on" } else { "off" }
}

fn sample(args: SampleArgs) -> Result<(), String> {
    let luts = skylut::load_luts(&args.luts).map_err(|e| e.to_string())?;
    let text = std::fs::read_to_string(&args.queries).map_err(|e| format!("{}: {e}", args.queries.display()))?;
    let queries = skylut_baker::study::sample_csv::parse_queries(&text).map_err(|e| format!("{}: {e}", args.queries.display()))?;
    let mode: skylut::AerialMode = args.aerial.parse().map_err(|e: skylut::AerialError| format!("--aerial: {e}"))?;
    let path_traced = match args.reference.as_deref() {
        None | Some("single") => false,
        Some("path-traced") => true,
        Some(other) => return Err(format!("--reference {other:?}: expected single or path-traced")),
    };
    if args.single && mode != skylut::AerialMode::Lut {
        return Err(format!("--single with --aerial {}: the single scattering of a segment comes from the tables (--aerial lut)", args.aerial));
    }
    if path_traced {
        if args.paths == 0 {
            return Err("--paths 0: the path tracer needs at least one path per row".into());
        }
        if let Some(i) = queries.iter().position(|q| q.distance.is_some()) {
            return Err(format!("{}: row {}: --reference path-traced answers sky rows only (no distance_m)", args.queries.display(), i + 1));
        }
    } else if args.reference.is_some() && luts.multiple().is_some() {
        eprintln!(
            "skylut: note: --reference is the float64 single-scattering integral; {} also holds multiple scattering, which its own values include: compare with --single, or use --reference path-traced for every order",
            args.luts.display()
        );
    }
    let progress = crate::progress::Progress::bar(if path_traced { queries.len() as u64 } else { 0 }, "path-traced rows");
    // Each row's answer and its standard errors (zero but for the path tracer's).
    let answers: Vec<(skylut::RaySample, [f64; 3])> = {
        use rayon::prelude::*;
        queries
            .par_iter()
            .enumerate()
            .map(|(i, q)| {
                let answer = sample_row(&luts, &args, mode, path_traced, i, q)?;
                if path_traced {
                    progress.inc(1);
                }
                Ok(answer)
            })
            .collect::<Result<_, String>>()?
    };
    progress.finish();
    let mut out = String::from("height_m,view_zenith_deg,sun_zenith_deg,azimuth_deg,distance_m,L_r,L_g,L_b,T_r,T_g,T_b");
    out += if path_traced { ",L_se_r,L_se_g,L_se_b\n" } else { "\n" };
    for (q, (s, se)) in queries.iter().zip(&answers) {
        let distance = q.distance.map_or(String::new(), |d| d.to_string());
        out.push_str(&format!(
            "{},{},{},{},{},{:e},{:e},{:e},{:e},{:e},{:e}",
            q.height,
            q.view_zenith_deg,
            q.sun_zenith_deg,
            q.azimuth_deg,
            distance,
            s.radiance[0],
            s.radiance[1],
            s.radiance[2],
            s.transmittance[0],
            s.transmittance[1],
            s.transmittance[2]
        ));
        if path_traced {
            out.push_str(&format!(",{:e},{:e},{:e}", se[0], se[1], se[2]));
        }
        out.push('\n');
    }
    out!("{out}");
    Ok(())
}

/// One row of `skylut sample`: the tables' answer (all orders, `--single`, or the aerial mode
/// for rows with a distance) or a reference's, with the path tracer's standard errors (zero
/// otherwise).
fn sample_row(
    luts: &skylut::Luts,
    args: &SampleArgs,
    mode: skylut::AerialMode,
    path_traced: bool,
    row: usize,
    q: &skylut_baker::study::sample_csv::Query,
) -> Result<(skylut::RaySample, [f64; 3]), String> {
    let atmosphere = luts.atmosphere();
    let mu = q.view_zenith_deg.to_radians().cos();
    let mu_s = q.sun_zenith_deg.to_radians().cos();
    let nu = skylut::geometry::view_sun_cosine(mu, mu_s, q.azimuth_deg.to_radians());
    if path_traced {
        let settings = skylut_baker::reference::path_tracer::PathTracerSettings::new(args.paths, row as u64);
        let traced = skylut_baker::reference::path_tracer::path_traced_sample(atmosphere, q.height, mu, mu_s, nu, settings);
        let exact = skylut_baker::reference::sky_sample(atmosphere, q.height, mu, mu_s, nu, None, Samples::REFERENCE);
        return Ok((skylut::RaySample { radiance: traced.total.mean, transmittance: exact.transmittance }, traced.total.standard_error));
    }
    if args.reference.is_some() {
        return Ok((skylut_baker::reference::sky_sample(atmosphere, q.height, mu, mu_s, nu, q.distance, Samples::REFERENCE), [0.0; 3]));
    }
    if args.single {
        return Ok((luts.sample_single(q.height, mu, mu_s, nu, q.distance), [0.0; 3]));
    }
    Ok((sample_tables(luts, mode, q, mu, mu_s, nu)?, [0.0; 3]))
}

/// The tables' answer to one row: the sky (all orders) or, with a distance, the aerial mode's.
fn sample_tables(luts: &skylut::Luts, mode: skylut::AerialMode, q: &skylut_baker::study::sample_csv::Query, mu: f64, mu_s: f64, nu: f64) -> Result<skylut::RaySample, String> {
    match q.distance {
        None => Ok(luts.sample(q.height, mu, mu_s, nu, None)),
        Some(d) => {
            let ap = skylut::aerial_perspective(luts, mode, q.height, mu, mu_s, nu, d).map_err(|e| e.to_string())?;
            Ok(skylut::RaySample { radiance: ap.inscatter, transmittance: ap.transmittance })
        }
    }
}
