//! `skylut verify`: a baked set against the float64 reference (computed now or read from a
//! CSV of reference answers) and, with `--against-path-traced`, its total radiance against
//! path-traced answers, per query group, failing when a target is missed.

use skylut_baker::reference::path_traced_cache::{load_path_traced, path_traced_config_hash};
use skylut_baker::study::verify::{
    default_targets, default_total_targets, judge, measure, measure_total, parse_targets, read_reference, table, ReferenceAnswers,
};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct VerifyArgs {
    /// The baked directory.
    dir: PathBuf,
    /// `reference`: compute the reference answers now with the float64 integrator for the set's
    /// own atmosphere (about 0.1 s per query per core); or a CSV of reference answers (from
    /// `--save-reference`, or `docs/accuracy/reference.csv` for the Earth preset), checked in
    /// seconds; a set baked from another atmosphere than the CSV's fails.
    #[arg(long, default_value = "reference")]
    against: String,
    /// Bounds as GROUP[.STAT]=BOUND pairs separated by commas: groups day, sunset, twilight,
    /// transmittance; STAT rms (default), p99 or max; BOUND a fraction or a percentage.
    /// Default: day=1%,sunset=2%,transmittance=0.25%.
    #[arg(long)]
    target: Option<String>,
    /// With `--against reference`: the number of standard queries (default 400), plus 60 % as
    /// many of the dense low-sun set; with a CSV: its first N queries of each set (default all).
    #[arg(long)]
    queries: Option<usize>,
    /// Also write the reference answers used to this CSV (to check later bakes in seconds).
    #[arg(long)]
    save_reference: Option<PathBuf>,
    /// Also measure the total sky radiance (single + the set's multiple scattering) against
    /// path-traced answers of the set's atmosphere (`skylut path-trace`'s CSV;
    /// `docs/accuracy/path_traced.csv` for the Earth preset): groups total-day, total-sunset,
    /// total-twilight. Default targets then add total-day=2%,total-sunset=3%,total-twilight=12%.
    #[arg(long)]
    against_path_traced: Option<PathBuf>,
}

/// Standard queries computed for `--against reference` without `--queries`.
const DEFAULT_REFERENCE_QUERIES: usize = 400;

pub fn run(args: VerifyArgs) -> Result<(), String> {
    let targets = match &args.target {
        Some(text) => parse_targets(text).map_err(|e| format!("--target: {e}"))?,
        None if args.against_path_traced.is_some() => default_targets().into_iter().chain(default_total_targets()).collect(),
        None => default_targets(),
    };
    if args.against_path_traced.is_none() {
        if let Some(t) = targets.iter().find(|t| t.group.is_total()) {
            return Err(format!("--target {}: the total-* groups are measured against path-traced answers: add --against-path-traced FILE", t.group.name()));
        }
    }
    if args.queries == Some(0) {
        return Err("--queries 0: need at least one query".into());
    }
    let luts = skylut::load_luts(&args.dir).map_err(|e| e.to_string())?;
    let hash = luts.atmosphere().config_hash();
    let (reference, source) = if args.against == "reference" {
        let n = args.queries.unwrap_or(DEFAULT_REFERENCE_QUERIES);
        // The eval's proportion of low-sun queries (1 200 to 2 000).
        let low_sun = n * skylut_baker::eval::LOW_SUN_QUERIES / skylut_baker::eval::STANDARD_QUERIES;
        let progress = crate::progress::Progress::bar((n + low_sun) as u64, "reference answers");
        let start = std::time::Instant::now();
        let reference = ReferenceAnswers::compute_with_progress(luts.atmosphere(), n, low_sun, &|k| progress.inc(k as u64));
        progress.finish();
        (
            reference,
            format!("the float64 reference ({n} standard + {low_sun} low-sun queries, computed in {:.1} s)", start.elapsed().as_secs_f64()),
        )
    } else {
        let path = PathBuf::from(&args.against);
        let mut reference = read_reference(&path).map_err(|e| format!("--against {e}"))?;
        if reference.config_hash != hash {
            return Err(another_atmosphere(&args.dir, &hash, "reference answers", &path, &reference.config_hash));
        }
        if let Some(n) = args.queries {
            reference = reference.truncated(n);
        }
        let n = reference.queries.len();
        (reference, format!("{} ({n} queries)", path.display()))
    };
    if let Some(path) = &args.save_reference {
        skylut_baker::eval::write_atomic(path, reference.to_csv().as_bytes()).map_err(|e| format!("--save-reference {}: {e}", path.display()))?;
    }
    let (mut results, inside) = measure(&luts, &reference);
    if inside == 0 {
        return Err(format!("none of the {} queries lies inside the set's domain", reference.queries.len()));
    }
    let mut total_source = None;
    if let Some(path) = &args.against_path_traced {
        let traced_hash = path_traced_config_hash(path).map_err(|e| format!("--against-path-traced {e}"))?;
        if traced_hash != hash {
            return Err(another_atmosphere(&args.dir, &hash, "path-traced answers", path, &traced_hash));
        }
        let rows = load_path_traced(path).map_err(|e| format!("--against-path-traced {e}"))?;
        let (total, inside) = measure_total(&luts, &rows);
        results.extend(total);
        let multiple = if luts.multiple().is_some() { "with its multiple scattering" } else { "single scattering only: the set has no multiple scattering" };
        total_source = Some(format!("total radiance ({multiple}) against {} ({} path-traced queries, {inside} inside the set's domain)", path.display(), rows.len()));
    }
    let outcomes = judge(&results, &targets);
    outln!("{} (config {}) against {source}, {inside} inside the set's domain:", args.dir.display(), &hash[..16]);
    if let Some(line) = &total_source {
        outln!("{line}");
    }
    out!("{}", table(&results, &outcomes));
    if let Some(path) = &args.save_reference {
        outln!("wrote {}", path.display());
    }
    let missed: Vec<String> = outcomes
        .iter()
        .filter(|o| !o.met)
        .map(|o| {
            if o.measured.is_finite() {
                format!("{} {} {:.3} % > {:.3} %", o.target.group.name(), o.target.statistic.name(), 100.0 * o.measured, 100.0 * o.target.bound)
            } else {
                format!("{} {}: no query of the group to measure", o.target.group.name(), o.target.statistic.name())
            }
        })
        .collect();
    if missed.is_empty() {
        outln!("all {} targets met", outcomes.len());
        Ok(())
    } else {
        Err(format!("{} of {} targets missed: {}", missed.len(), outcomes.len(), missed.join("; ")))
    }
}

/// The error for a set (`dir`, config hash `hash`) checked against `what` in `path`, computed
/// for another atmosphere (config hash `other`); both hashes shortened to 16 digits.
fn another_atmosphere(dir: &Path, hash: &str, what: &str, path: &Path, other: &str) -> String {
    let short = |h: &str| h.chars().take(16).collect::<String>();
    format!("{} was baked from another atmosphere (config {}) than the {what} of {} (config {})", dir.display(), short(hash), path.display(), short(other))
}
