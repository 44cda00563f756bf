//! `skylut eval`: the speed/accuracy sweep of `skylut_baker::eval`, written as ACCURACY.md.

use skylut::Atmosphere;
use skylut_baker::eval::{aerial_study, measure, reference_set, sweep, Backends, EvalResults};
use skylut_baker::eval_report::{profile_section, sweep_csv, write_all, ProfileRow};
use skylut_baker::profile::{domain_reference, plan, verify, ErrorModel, Profile};
use skylut_baker::gpu::Gpu;
use std::path::PathBuf;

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
    // The standard set, then the low-sun set (a smaller one with --quick).
    let low_sun = if args.quick { args.queries / 2 } else { skylut_baker::eval::LOW_SUN_QUERIES };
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
    for config in &configs {
        // A configuration that fails (an error, or a panic in the bake) is reported and skipped,
        // so one bad corner does not throw away the rest of a long sweep.
        let attempt = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            measure(&atmosphere, config, gpu.as_ref(), backends, &queries, &reference, &scratch)
        }));
        let (m, luts) = match attempt {
            Ok(Ok(done)) => done,
            Ok(Err(e)) => {
                eprintln!("skylut: configuration {} failed: {e}", config.name);
                failed.push(format!("- `{}`: {e}\n", config.name));
                continue;
            }
            Err(_) => {
                eprintln!("skylut: configuration {} panicked (see above)", config.name);
                failed.push(format!("- `{}`: the bake panicked (a bug: see the eval's stderr)\n", config.name));
                continue;
            }
        };
        eprintln!(
            "{:>20}: {:.2} MB, bake gpu {:?} cpu {:?} s, sky RMS {:.3} %, twilight RMS {:.2} %",
            m.config.name,
            m.table_bytes as f64 / 1e6,
            m.bake_gpu_s.map(|s| (s * 100.0).round() / 100.0),
            m.bake_cpu_s.map(|s| (s * 100.0).round() / 100.0),
            100.0 * m.errors.sky.all.rms,
            100.0 * m.errors.twilight.all.rms
        );
        if config.axis == "default" {
            default_luts = Some(luts);
        }
        rows.push(m);
    }
    let _ = std::fs::remove_dir_all(&scratch);
    let default_luts = default_luts.ok_or("the sweep has no default configuration")?;
    let aerial = if args.quick { Vec::new() } else { aerial_study(&default_luts) };

    // Scene profiles, planned with the model of this run's sweep.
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
    for profile in profiles {
        // A profile that cannot be planned or baked is reported, not fatal: the sweep above
        // took long to measure.
        let plan = match plan(&atmosphere, &profile, &model) {
            Ok(plan) => plan,
            Err(e) => {
                eprintln!("skylut: profile {}: {e}", profile.name);
                profile_failures.push(format!("- `{}`: {e}\n", profile.name));
                continue;
            }
        };
        let (q, r) = domain_reference(&plan, &atmosphere, (&queries, &reference));
        let verified = match verify(&plan, gpu.as_ref(), backends.cpu, &q, &r) {
            Ok((_, v)) => v,
            Err(e) => {
                eprintln!("skylut: profile {}: {e}", profile.name);
                profile_failures.push(format!("- `{}`: {e}\n", profile.name));
                continue;
            }
        };
        eprintln!(
            "{:>20}: {:.3} MB, predicted {:.3} %, measured sky RMS {:.3} % over {} queries",
            plan.profile.name,
            plan.bytes as f64 / 1e6,
            100.0 * plan.predicted_sky_rms,
            100.0 * verified.errors.sky.all.rms,
            verified.queries
        );
        profile_rows.push(ProfileRow { plan, verified });
    }
    let full = rows.iter().find(|m| m.config.axis == "default");
    let mut extra = String::new();
    if !failed.is_empty() {
        extra += "## Configurations that failed\n\n";
        extra += &failed.concat();
        extra += "\n";
    }
    if !args.quick {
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
    };
    for path in write_all(&args.out, &results, &extra)? {
        println!("wrote {}", path.display());
    }
    Ok(())
}
