//! `skylut eval`: the speed/accuracy sweep of `skylut_baker::eval`, written as ACCURACY.md.

use skylut::Atmosphere;
use skylut_baker::eval::{aerial_study, measure, reference_set, sweep, Backends, EvalResults};
use skylut_baker::eval_report::{profile_section, sweep_csv, write_all, ProfileRow};
use skylut_baker::profile::{domain_reference, plan_with_multiple_study, verify, ErrorModel, Profile};
use skylut_baker::gpu::Gpu;
use crate::progress::Progress;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct EvalArgs {
    /// Directory that receives ACCURACY.md and accuracy/ (CSV, plots, reference cache).
    #[arg(long, default_value = "docs")]
    out: PathBuf,
    /// Size of the query set (at least 2000 for the study; fewer only with --quick).
    #[arg(long, default_value_t = 2000)]
    queries: usize,
    /// A three-configuration sweep at small sizes (seconds, for tests); not the study.
    #[arg(long)]
    quick: bool,
    /// Backends that bake each configuration: gpu, cpu or both (comma separated).
    #[arg(long, default_value = "gpu,cpu")]
    backends: String,
    /// Only the configurations whose names contain one of these (comma separated).
    #[arg(long)]
    only: Option<String>,
}

pub fn run(args: EvalArgs) -> Result<(), String> {
    if !args.quick && args.queries < 2000 {
        return Err(format!("--queries {}: the study needs at least 2000 (use --quick for a smoke run)", args.queries));
    }
    if args.queries == 0 {
        return Err("--queries 0: need at least one query".into());
    }
    let mut backends = Backends { gpu: false, cpu: false };
    for b in args.backends.split(',').map(str::trim) {
        match b {
            "gpu" => backends.gpu = true,
            "cpu" => backends.cpu = true,
            other => return Err(format!("--backends: unknown backend {other:?} (known: gpu, cpu)")),
        }
    }
    let gpu = if backends.gpu {
        match Gpu::new() {
            Ok(gpu) => Some(gpu),
            Err(e) if backends.cpu => {
                eprintln!("skylut: {e}; evaluating the CPU backend only");
                None
            }
            Err(e) => return Err(e.to_string()),
        }
    } else {
        None
    };
    let atmosphere = Atmosphere::earth();
    let cache = args.out.join("accuracy").join(if args.quick { "reference-quick.csv" } else { "reference.csv" });
    // The standard set, then the low-sun set (a smaller one with --quick, but the shipped one
    // whenever the standard set is the shipped size, so a quick run finds its answers).
    let low_sun = if args.quick && args.queries != skylut_baker::eval::STANDARD_QUERIES {
        args.queries / 2
    } else {
        skylut_baker::eval::LOW_SUN_QUERIES
    };
    ensure_reference_cache(&atmosphere, args.queries, low_sun, &cache)?;
    let (queries, reference) = reference_set(&atmosphere, args.queries, low_sun, Some(&cache))?;
    let scratch = std::env::temp_dir().join(format!("skylut-eval-{}", std::process::id()));
    let mut configs = sweep(args.quick);
    if let Some(only) = &args.only {
        let names: Vec<&str> = only.split(',').map(str::trim).collect();
        configs.retain(|c| c.axis == "default" || names.iter().any(|n| c.name.contains(n)));
    }
    let mut rows = Vec::new();
    let mut failed: Vec<String> = Vec::new();
    let mut default_luts = None;
    let progress = Progress::bar(configs.len() as u64, "configurations");
    for config in &configs {
        progress.set_message(&format!("configuration {}", config.name));
        // A configuration that fails (an error, or a panic in the bake) is reported and skipped,
        // so one bad corner does not throw away the rest of a long sweep.
        let attempt = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            measure(&atmosphere, config, gpu.as_ref(), backends, &queries, &reference, &scratch)
        }));
        let (m, luts) = match attempt {
            Ok(Ok(done)) => done,
            Ok(Err(e)) => {
                progress.inc(1);
                progress.note(&format!("skylut: configuration {} failed: {e}", config.name));
                failed.push(format!("- `{}`: {e}\n", config.name));
                continue;
            }
            Err(_) => {
                progress.inc(1);
                progress.note(&format!("skylut: configuration {} panicked (see above)", config.name));
                failed.push(format!("- `{}`: the bake panicked (a bug: see the eval's stderr)\n", config.name));
                continue;
            }
        };
        progress.inc(1);
        progress.note(&format!(
            "{:>20}: {:.2} MB, bake {}, sky RMS {:.3} %, twilight RMS {:.2} %",
            m.config.name,
            m.table_bytes as f64 / 1e6,
            bake_times(m.bake_gpu_s, m.bake_cpu_s),
            100.0 * m.errors.sky.all.rms,
            100.0 * m.errors.twilight.all.rms
        ));
        if config.axis == "default" {
            default_luts = Some(luts);
        }
        rows.push(m);
    }
    progress.finish();
    let _ = std::fs::remove_dir_all(&scratch);
    let default_luts = default_luts.ok_or("the sweep has no default configuration")?;
    let aerial = if args.quick {
        Vec::new()
    } else {
        let _spinner = Progress::after_a_second("aerial-perspective study");
        aerial_study(&default_luts)
    };

    let full = rows.iter().find(|m| m.config.axis == "default");
    let mut extra = String::new();
    if !failed.is_empty() {
        extra += "## Configurations that failed\n\n";
        extra += &failed.concat();
        extra += "\n";
    }
    if !args.quick {
        let _spinner = Progress::after_a_second("ray-marching study");
        let study = skylut_baker::raymarch::matched_error_study_with(
            &atmosphere,
            &default_luts,
            &queries,
            &reference,
            &skylut_baker::raymarch::STUDY_LADDER,
        );
        extra += "## Against per-pixel ray marching\n\nThe same daytime sky radiance (sun zenith ≤ 90°, every view direction of the query set) from a Nishita-style ray march with N midpoint steps along the view ray and M along each sun ray (`skylut_baker::raymarch`, f32, the CPU twin of `runtime/shaders/raymarch.wgsl`), against the same reference, next to the default tables. CPU cost per sample on one thread, same run; `docs/BENCHMARKS.md` has the GPU frame times (criterion, `cargo bench -p skylut-baker`).\n\n";
        extra += &study.to_markdown();
        if let Some(m) = study.matched {
            extra += &format!(
                "\nThe cheapest ray march at least as accurate as the tables (RMS and p99) is {} × {}: {:.0}× the tables' CPU cost per sample.\n\n",
                m.n,
                m.m,
                m.cpu_ns_per_sample / study.lut_cpu_ns_per_sample
            );
        } else {
            extra += "\nNo ray march of the ladder is as accurate as the tables.\n\n";
        }
    }
    // Against the path tracer: the default tables with the default multiple scattering (what
    // `skylut bake` writes), then the multiple-scattering sweep on top of the same single tables.
    let accuracy_dir = args.out.join("accuracy");
    let mut multiple_summary = String::new();
    let mut multiple_csv = skylut_baker::profile::MULTIPLE_CSV.to_string();
    let shipped = {
        let _spinner = Progress::after_a_second("default multiple scattering");
        let options = skylut_baker::BakeOptions { multiple: skylut_baker::multiple_study::multiple_sweep(false).into_iter().find(|c| c.name == format!("orders-{}", skylut_baker::bake::multiple::DEFAULT_ORDERS)).map(|c| c.options).unwrap_or_default(), ..skylut_baker::BakeOptions::default() };
        let mut luts = default_luts.clone();
        luts.set_multiple(skylut_baker::bake::multiple::bake_multiple_cpu(&default_luts, &options, &|_| {}));
        luts
    };
    if let Some(section) = skylut_baker::reference::path_traced_cache::path_traced_section(&accuracy_dir, &shipped)? {
        extra += &section;
        let rows = skylut_baker::reference::path_traced_cache::load_path_traced(accuracy_dir.join("path_traced.csv"))?;
        let irradiance_path = accuracy_dir.join("path_traced_irradiance.csv");
        let irradiance = if irradiance_path.exists() { skylut_baker::reference::path_traced_cache::load_path_traced_irradiance(&irradiance_path)? } else { Vec::new() };
        let configs = skylut_baker::multiple_study::multiple_sweep(args.quick);
        let progress = Progress::bar(configs.len() as u64, "multiple scattering");
        let measured = skylut_baker::multiple_study::run(&default_luts, &skylut_baker::BakeOptions::default(), &configs, &rows, &irradiance, &|name| {
            progress.set_message(name);
            progress.inc(1);
        });
        progress.finish();
        extra += &skylut_baker::multiple_study::section(&measured, rows.len());
        multiple_summary = skylut_baker::multiple_study::summary(&measured);
        multiple_csv = skylut_baker::multiple_study::csv(&measured);
        skylut_baker::eval::write_atomic(&accuracy_dir.join("multiple.csv"), multiple_csv.as_bytes())
            .map_err(|e| format!("writing {}: {e}", accuracy_dir.join("multiple.csv").display()))?;
    }
    // Scene profiles, planned with the model of this run's sweep and its multiple-scattering
    // study (the committed one when the study did not run).
    let model = ErrorModel::from_sweep_csv(&sweep_csv(&rows))?;
    let mut profile_rows = Vec::new();
    let mut profile_failures = Vec::new();
    let profiles: Vec<Profile> = if args.quick {
        vec![Profile { target_rms: 0.5, ..Profile::builtin("ground").map_err(|e| e.to_string())? }]
    } else {
        let day = |p: Profile| Profile { name: format!("{}+day", p.name), twilight: false, ..p };
        let no_mie = |p: Profile| Profile { name: format!("{}+no-mie", p.name), mie: false, ..p };
        let ground = Profile::builtin("ground").map_err(|e| e.to_string())?;
        let flight = Profile::builtin("flight").map_err(|e| e.to_string())?;
        let orbit = Profile::builtin("orbit").map_err(|e| e.to_string())?;
        vec![ground.clone(), day(ground), flight.clone(), day(flight.clone()), no_mie(day(flight)), orbit]
    };
    let progress = Progress::bar(profiles.len() as u64, "scene profiles");
    for profile in profiles {
        progress.set_message(&format!("scene profile {}", profile.name));
        // A profile that cannot be planned or baked is reported, not fatal: the sweep above
        // took long to measure.
        let plan = match plan_with_multiple_study(&atmosphere, &profile, &model, &multiple_csv) {
            Ok(plan) => plan,
            Err(e) => {
                progress.inc(1);
                progress.note(&format!("skylut: profile {}: {e}", profile.name));
                profile_failures.push(format!("- `{}`: {e}\n", profile.name));
                continue;
            }
        };
        let (q, r) = domain_reference(&plan, &atmosphere, (&queries, &reference));
        let verified = match verify(&plan, gpu.as_ref(), backends.cpu, &q, &r) {
            Ok((_, v)) => v,
            Err(e) => {
                progress.inc(1);
                progress.note(&format!("skylut: profile {}: {e}", profile.name));
                profile_failures.push(format!("- `{}`: {e}\n", profile.name));
                continue;
            }
        };
        progress.inc(1);
        progress.note(&format!(
            "{:>20}: {:.3} MB, predicted {:.3} %, measured sky RMS {:.3} % over {} queries",
            plan.profile.name,
            plan.bytes as f64 / 1e6,
            100.0 * plan.predicted_sky_rms,
            100.0 * verified.errors.sky.all.rms,
            verified.queries
        ));
        profile_rows.push(ProfileRow { plan, verified });
    }
    progress.finish();
    extra += &profile_section(&profile_rows, full);
    if !profile_failures.is_empty() {
        extra += "Profiles that could not be planned or baked:\n\n";
        extra += &profile_failures.concat();
        extra += "\n";
    }
    let results = EvalResults {
        date: chrono::Utc::now().format("%Y-%m-%d").to_string(),
        adapter: gpu.as_ref().map(|g| g.describe()),
        cpu_threads: rayon::current_num_threads(),
        queries: queries.len(),
        quick: args.quick,
        rows,
        aerial,
        multiple_summary,
    };
    for path in write_all(&args.out, &results, &extra)? {
        outln!("wrote {}", path.display());
    }
    Ok(())
}

/// "gpu 0.06 s, cpu 0.01 s" for the backends that baked.
fn bake_times(gpu: Option<f64>, cpu: Option<f64>) -> String {
    let times: Vec<String> = [("gpu", gpu), ("cpu", cpu)]
        .into_iter()
        .filter_map(|(name, t)| t.map(|t| format!("{name} {t:.2} s")))
        .collect();
    if times.is_empty() { "not timed".into() } else { times.join(", ") }
}

/// The reference answers of the Earth preset committed with the study (2 000 standard
/// queries), built into the binary so that a run finds them wherever `--out` points.
const SHIPPED_REFERENCE: &str = include_str!("../../../../docs/accuracy/reference.csv");

/// Makes sure `cache` holds the reference answers `reference_set` will look for (the
/// standard and low-sun sets of `n` and `n_low_sun` queries for `atmosphere` at the reference
/// sample counts): kept if it does, else the shipped answers when they are those, else computed
/// now with a progress bar.
fn ensure_reference_cache(atmosphere: &Atmosphere, n: usize, n_low_sun: usize, cache: &Path) -> Result<(), String> {
    use skylut_baker::study::verify::ReferenceAnswers;
    let s = skylut_baker::Samples::REFERENCE;
    let queries = skylut_baker::eval::eval_queries(n, n_low_sun, atmosphere.bottom_radius);
    let wanted = |r: &ReferenceAnswers| {
        r.config_hash == atmosphere.config_hash() && r.samples == [s.optical_depth, s.view, s.sun] && r.low_sun == n_low_sun && r.queries == queries
    };
    let existing = std::fs::read_to_string(cache).ok().and_then(|t| ReferenceAnswers::from_csv(&t).ok());
    if existing.as_ref().is_some_and(wanted) {
        return Ok(());
    }
    let answers = match ReferenceAnswers::from_csv(SHIPPED_REFERENCE) {
        Ok(shipped) if wanted(&shipped) => shipped.answers,
        _ => {
            let progress = Progress::bar(queries.len() as u64, "reference answers");
            let start = std::time::Instant::now();
            let computed = ReferenceAnswers::compute_queries(atmosphere, queries.clone(), n_low_sun, &|k| progress.inc(k as u64));
            progress.finish();
            eprintln!("reference: {} queries in {:.1} s", queries.len(), start.elapsed().as_secs_f64());
            computed.answers
        }
    };
    if let Some(dir) = cache.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let text = skylut_baker::eval::reference_csv(atmosphere, n, n_low_sun, &queries, &answers);
    skylut_baker::eval::write_atomic(cache, text.as_bytes()).map_err(|e| format!("writing {}: {e}", cache.display()))
}
