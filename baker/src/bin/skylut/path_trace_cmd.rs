//! `skylut path-trace`: path-traced answers (all orders) for a stratified subset of the eval's
//! queries and a ground-irradiance set, cached as CSV (`docs/accuracy/path_traced.csv` and
//! `path_traced_irradiance.csv`; `skylut_baker::reference::path_traced_cache` describes them).

use crate::progress::Progress;
use skylut_baker::eval::write_atomic;
use skylut_baker::reference::path_traced_cache::{
    path_traced_csv, path_traced_irradiance_csv, path_traced_queries, path_traced_stamp, row_seed, PathTracedIrradianceRow, PathTracedRow,
    IRRADIANCE_HEIGHTS, IRRADIANCE_SUN_ZENITHS,
};
use skylut_baker::reference::path_tracer::{path_traced_irradiance, path_traced_sample, path_traced_sample_adaptive, Adaptive, PathTracerSettings};
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct PathTraceArgs {
    /// The radiance cache to write; the irradiance cache goes beside it
    /// (`<stem>_irradiance.csv`).
    #[arg(long, default_value = "docs/accuracy/path_traced.csv")]
    out: PathBuf,
    /// A built-in atmosphere: earth or paper (default earth).
    #[arg(long, conflicts_with = "config")]
    preset: Option<String>,
    /// An atmosphere TOML file (as `skylut bake --config`): path-trace your own atmosphere, e.g.
    /// for `skylut verify --against-path-traced`.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Queries per group (day, sunset, twilight).
    #[arg(long, default_value_t = 60)]
    per_group: usize,
    /// A fixed number of paths per query (no adaptation).
    #[arg(long)]
    paths: Option<u64>,
    /// Paths of the pilot run of an adaptive query (rounded up to whole chunks of 1024).
    #[arg(long, default_value_t = 65_536)]
    pilot_paths: u64,
    /// Most paths an adaptive query may take by day, at sunset and for the irradiance.
    #[arg(long, default_value_t = 2_000_000)]
    max_paths: u64,
    /// Most paths an adaptive twilight query may take.
    #[arg(long, default_value_t = 1_000_000)]
    twilight_max_paths: u64,
    /// Relative standard error of the total sought by day, at sunset and for the irradiance
    /// (worst channel).
    #[arg(long, default_value_t = 0.0025)]
    target_se: f64,
    /// Relative standard error sought in twilight.
    #[arg(long, default_value_t = 0.01)]
    twilight_target_se: f64,
    /// Seed of the run (each row's seed is derived from it and the row's place).
    #[arg(long, default_value_t = 2026)]
    seed: u64,
    /// Skip the irradiance set.
    #[arg(long)]
    no_irradiance: bool,
    /// Trace nothing: read the caches at --out and print ACCURACY.md's section on them
    /// (Markdown): per group and channel the standard errors, the share of orders >= 2, and the
    /// error of the tables in --luts (default: the embedded Earth set) against the path-traced
    /// total; the ground irradiance.
    #[arg(long)]
    summary: bool,
    /// With --summary: the baked set to measure.
    #[arg(long, requires = "summary")]
    luts: Option<PathBuf>,
}

fn check(args: &PathTraceArgs) -> Result<(), String> {
    if args.per_group == 0 {
        return Err("--per-group 0: must be at least 1".into());
    }
    if let Some(p) = args.paths {
        if p < 2 {
            return Err(format!("--paths {p}: must be at least 2 (for a standard error)"));
        }
    }
    if args.pilot_paths < 2 {
        return Err(format!("--pilot-paths {}: must be at least 2", args.pilot_paths));
    }
    for (name, v) in [("--max-paths", args.max_paths), ("--twilight-max-paths", args.twilight_max_paths)] {
        if v < args.pilot_paths {
            return Err(format!("{name} {v}: must be at least --pilot-paths ({})", args.pilot_paths));
        }
    }
    for (name, v) in [("--target-se", args.target_se), ("--twilight-target-se", args.twilight_target_se)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("{name} {v}: must be a relative error > 0"));
        }
    }
    Ok(())
}

fn worst_relative_error(e: &skylut_baker::reference::path_tracer::Estimate) -> f64 {
    (0..3).filter(|&c| e.mean[c] > 0.0).map(|c| e.relative_error(c)).fold(0.0, f64::max)
}

pub fn run(args: PathTraceArgs) -> Result<(), String> {
    check(&args)?;
    if args.summary {
        let (sky, loaded);
        let luts: &skylut::Luts = match &args.luts {
            Some(dir) => {
                loaded = skylut::load_luts(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
                &loaded
            }
            None => {
                sky = skylut::Sky::earth();
                sky.luts()
            }
        };
        let dir = args.out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
        if args.out.file_name().and_then(|n| n.to_str()) != Some("path_traced.csv") {
            return Err(format!("--summary reads DIR/path_traced.csv (and DIR/path_traced_irradiance.csv); --out {} is named otherwise", args.out.display()));
        }
        match skylut_baker::reference::path_traced_cache::path_traced_section(dir, luts)? {
            Some(section) => print!("{section}"),
            None => return Err(format!("{}: no such cache", args.out.display())),
        }
        return Ok(());
    }
    // The Earth preset unless a preset or a file is named.
    let preset = args.preset.as_deref().or(args.config.is_none().then_some("earth"));
    let atmosphere = crate::load_atmosphere(preset, args.config.as_deref()).map_err(|e| match preset {
        Some(name) => format!("--preset {name}: {e}"),
        None => format!("--config {e}"),
    })?;
    let base = PathTracerSettings::new(args.paths.unwrap_or(args.pilot_paths), 0);
    let stamp = path_traced_stamp(&atmosphere, base.sun_samples);
    let queries = path_traced_queries(args.per_group, atmosphere.bottom_radius);
    let irradiance_out = args.out.with_file_name(format!(
        "{}_irradiance.csv",
        args.out.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "path_traced".into())
    ));
    let irradiance_rows = if args.no_irradiance { 0 } else { IRRADIANCE_HEIGHTS.len() * IRRADIANCE_SUN_ZENITHS.len() };
    let progress = Progress::bar((queries.len() + irradiance_rows) as u64, "path tracing");
    let start = Instant::now();
    let mut rows = Vec::new();
    for (set, index, group, query) in queries {
        let t0 = Instant::now();
        let (mu, mu_s, nu) = query.cosines();
        let settings = PathTracerSettings { seed: row_seed(args.seed, set, index), ..base };
        let target = Adaptive {
            relative_error: if group == "twilight" { args.twilight_target_se } else { args.target_se },
            max_paths: if group == "twilight" { args.twilight_max_paths } else { args.max_paths },
        };
        let traced = match args.paths {
            Some(_) => path_traced_sample(&atmosphere, query.height_m, mu, mu_s, nu, settings),
            None => path_traced_sample_adaptive(&atmosphere, query.height_m, mu, mu_s, nu, settings, target),
        };
        progress.note(&format!(
            "{group:>8} {set}[{index}] h {:.0} m, view {:.2}°, sun {:.2}°: {} paths, rel SE {:.3} %, multiple {:.1} % (green), {:.1} s",
            query.height_m,
            query.view_zenith_deg,
            query.sun_zenith_deg,
            traced.paths,
            100.0 * worst_relative_error(&traced.total),
            100.0 * traced.multiple.mean[1] / traced.total.mean[1].max(f64::MIN_POSITIVE),
            t0.elapsed().as_secs_f64()
        ));
        rows.push(PathTracedRow {
            set: set.into(),
            index,
            group: group.into(),
            query,
            paths: traced.paths,
            seed: settings.seed,
            total: traced.total,
            single: traced.single,
            multiple: traced.multiple,
        });
        // Rewritten after every row, atomically: an interrupted run keeps what it finished.
        write_atomic(&args.out, path_traced_csv(&stamp, &rows).as_bytes()).map_err(|e| format!("writing {}: {e}", args.out.display()))?;
        progress.inc(1);
    }
    let radiance_s = start.elapsed().as_secs_f64();
    let mut irradiance = Vec::new();
    if !args.no_irradiance {
        for (i, &height_m) in IRRADIANCE_HEIGHTS.iter().enumerate() {
            for (j, &sun_zenith_deg) in IRRADIANCE_SUN_ZENITHS.iter().enumerate() {
                let t0 = Instant::now();
                let settings = PathTracerSettings { seed: row_seed(args.seed, "irradiance", i * 100 + j), ..base };
                let target = args.paths.is_none().then_some(Adaptive { relative_error: args.target_se, max_paths: args.max_paths });
                let e = path_traced_irradiance(&atmosphere, height_m, sun_zenith_deg.to_radians().cos(), settings, target);
                progress.note(&format!(
                    "irradiance h {height_m:.0} m, sun {sun_zenith_deg}°: {} paths, sky rel SE {:.3} %, sky/direct (green) {:.3}, {:.1} s",
                    e.paths,
                    100.0 * worst_relative_error(&e.sky),
                    e.sky.mean[1] / e.direct.mean[1].max(f64::MIN_POSITIVE),
                    t0.elapsed().as_secs_f64()
                ));
                irradiance.push(PathTracedIrradianceRow { height_m, sun_zenith_deg, paths: e.paths, seed: settings.seed, direct: e.direct.mean, sky: e.sky });
                write_atomic(&irradiance_out, path_traced_irradiance_csv(&stamp, &irradiance).as_bytes())
                    .map_err(|e| format!("writing {}: {e}", irradiance_out.display()))?;
                progress.inc(1);
            }
        }
    }
    progress.finish();
    let total_paths: u64 = rows.iter().map(|r| r.paths).sum::<u64>() + irradiance.iter().map(|r| r.paths).sum::<u64>();
    let note = format!(
        "{} radiance rows in {radiance_s:.0} s, {} irradiance rows in {:.0} s, {total_paths} paths, on {} threads",
        rows.len(),
        irradiance.len(),
        start.elapsed().as_secs_f64() - radiance_s,
        rayon::current_num_threads()
    );
    eprintln!("path-trace: {note}");
    // The run's cost closes the radiance cache as a comment (the loaders skip it).
    let text = path_traced_csv(&stamp, &rows) + &format!("# run: {note}\n");
    write_atomic(&args.out, text.as_bytes()).map_err(|e| format!("writing {}: {e}", args.out.display()))?;
    println!("{}", args.out.display());
    if !args.no_irradiance {
        println!("{}", irradiance_out.display());
    }
    Ok(())
}
