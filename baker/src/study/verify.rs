//! `skylut verify`: one baked set measured against the float64 reference — computed now, or read
//! from a CSV of reference answers written earlier — by query group, with pass/fail targets, for
//! a pipeline's CI.
//!
//! The groups ([`group_of`]) split the day sky by sun height; errors are relative, per channel,
//! with the floors of [`crate::eval`] (twilight radiance ≥ [`TWILIGHT_FLOOR`], transmittance ≥
//! [`TRANSMITTANCE_FLOOR`]). That reference is single scattering; [`measure_total`] measures
//! the total radiance (single + the set's multiple scattering) against path-traced answers
//! (`skylut path-trace`) in the groups [`Group::TOTAL`].

use crate::accuracy::{lut_sample, reference_samples, relative_errors, ErrorStats, Query};
use crate::eval::{eval_queries, sun_group, TRANSMITTANCE_FLOOR, TWILIGHT_FLOOR};
use crate::reference::path_traced_cache::PathTracedRow;
use crate::reference::Samples;
use skylut::{Atmosphere, Luts, RaySample};
use std::path::Path;

/// A group of queries a verdict is given for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Group {
    /// Sky radiance with the sun at most [`crate::eval::DAY_MAX_SUN_ZENITH`] (80°) from the zenith.
    Day,
    /// Sky radiance with the sun between 80° and [`crate::eval::SUNSET_MAX_SUN_ZENITH`] (90°).
    Sunset,
    /// Sky radiance with the sun below the horizon (zenith > 90°), where the reference radiance
    /// is at least [`TWILIGHT_FLOOR`].
    Twilight,
    /// Transmittance of the view ray, where the reference is at least [`TRANSMITTANCE_FLOOR`].
    Transmittance,
    /// The total sky radiance (single scattering plus the set's multiple scattering) against
    /// the path tracer's answers ([`measure_total`]), sun ≤ 80°.
    TotalDay,
    /// The same, sun 80–90°.
    TotalSunset,
    /// The same, sun below the horizon (the path tracer's total ≥ [`TWILIGHT_FLOOR`]).
    TotalTwilight,
}

impl Group {
    pub const ALL: [Group; 7] =
        [Group::Day, Group::Sunset, Group::Twilight, Group::Transmittance, Group::TotalDay, Group::TotalSunset, Group::TotalTwilight];
    /// The groups measured against the float64 (single-scattering) reference ([`measure`]).
    pub const SINGLE: [Group; 4] = [Group::Day, Group::Sunset, Group::Twilight, Group::Transmittance];
    /// The groups measured against path-traced answers ([`measure_total`]).
    pub const TOTAL: [Group; 3] = [Group::TotalDay, Group::TotalSunset, Group::TotalTwilight];

    /// The name on the command line and in the table.
    pub fn name(self) -> &'static str {
        match self {
            Group::Day => "day",
            Group::Sunset => "sunset",
            Group::Twilight => "twilight",
            Group::Transmittance => "transmittance",
            Group::TotalDay => "total-day",
            Group::TotalSunset => "total-sunset",
            Group::TotalTwilight => "total-twilight",
        }
    }

    pub fn from_name(name: &str) -> Result<Group, String> {
        Group::ALL.into_iter().find(|g| g.name() == name).ok_or_else(|| {
            format!("unknown group {name:?} (known: day, sunset, twilight, transmittance, total-day, total-sunset, total-twilight)")
        })
    }

    /// Whether the group is measured against path-traced answers.
    pub fn is_total(self) -> bool {
        Group::TOTAL.contains(&self)
    }
}

/// The radiance group of a query: by its sun zenith alone, as the eval groups them
/// ([`crate::eval::sun_group`]); every query also counts for [`Group::Transmittance`].
pub fn group_of(q: &Query) -> Group {
    match sun_group(q) {
        "day" => Group::Day,
        "sunset" => Group::Sunset,
        _ => Group::Twilight,
    }
}

/// Which statistic a target bounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Statistic {
    Rms,
    P99,
    Max,
}

impl Statistic {
    pub fn name(self) -> &'static str {
        match self {
            Statistic::Rms => "rms",
            Statistic::P99 => "p99",
            Statistic::Max => "max",
        }
    }

    pub fn of(self, e: &ErrorStats) -> f64 {
        match self {
            Statistic::Rms => e.rms,
            Statistic::P99 => e.p99,
            Statistic::Max => e.max,
        }
    }
}

/// An upper bound on one statistic of one group's relative error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    pub group: Group,
    pub statistic: Statistic,
    /// Relative error (0.01 = 1 %).
    pub bound: f64,
}

/// The targets used without `--target`: RMS bounds that a bake whose radiance is off by 1–2 %
/// misses, generous for sets of other atmospheres and smaller sizes than the default one (the
/// default Earth set measures day 0.062 %, sunset 0.104 %, transmittance 0.099 % against
/// `docs/accuracy/reference.csv`). Twilight has no default bound: the default set's 2.7 % RMS
/// rests on the sun-attenuated normalization model, which dense atmospheres are baked without
/// (`docs/ACCURACY.md`).
pub fn default_targets() -> Vec<Target> {
    vec![
        Target { group: Group::Day, statistic: Statistic::Rms, bound: 0.01 },
        Target { group: Group::Sunset, statistic: Statistic::Rms, bound: 0.02 },
        Target { group: Group::Transmittance, statistic: Statistic::Rms, bound: 0.0025 },
    ]
}

/// The targets added without `--target` when path-traced answers are given: RMS bounds of the
/// total radiance about three times what the default set's multiple scattering measures against
/// `docs/accuracy/path_traced.csv` (the committed `runtime/luts/earth`: day 0.61 %, sunset 0.85 %,
/// twilight 3.9 %), so a set that lacks its multiple scattering fails (the orders ≥ 2 are ~23 %
/// of the sky's light by day, `docs/ACCURACY.md`: without them total-day measures ~27 % RMS).
pub fn default_total_targets() -> Vec<Target> {
    vec![
        Target { group: Group::TotalDay, statistic: Statistic::Rms, bound: 0.02 },
        Target { group: Group::TotalSunset, statistic: Statistic::Rms, bound: 0.03 },
        Target { group: Group::TotalTwilight, statistic: Statistic::Rms, bound: 0.12 },
    ]
}

/// Parses `GROUP[.STAT]=BOUND,…` (STAT rms, p99 or max, default rms; BOUND a fraction or a
/// percentage such as `1%`), e.g. `day=0.01,day.p99=3%,transmittance=0.002`.
pub fn parse_targets(text: &str) -> Result<Vec<Target>, String> {
    let mut out = Vec::new();
    for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (key, value) = item.split_once('=').ok_or_else(|| format!("{item:?} is not GROUP[.STAT]=BOUND"))?;
        let (group, statistic) = match key.split_once('.') {
            Some((g, s)) => (g, s),
            None => (key, "rms"),
        };
        let group = Group::from_name(group)?;
        let statistic = match statistic {
            "rms" => Statistic::Rms,
            "p99" => Statistic::P99,
            "max" => Statistic::Max,
            other => return Err(format!("{key}: unknown statistic {other:?} (known: rms, p99, max)")),
        };
        let bound = match value.strip_suffix('%') {
            Some(p) => p.trim().parse::<f64>().map(|v| v / 100.0),
            None => value.parse::<f64>(),
        }
        .map_err(|_| format!("{key} = {value:?} is not a number"))?;
        if !(bound.is_finite() && bound > 0.0) {
            return Err(format!("{key} = {value}: the bound must be a positive number"));
        }
        out.push(Target { group, statistic, bound });
    }
    if out.is_empty() {
        return Err(format!("{text:?} names no target"));
    }
    Ok(out)
}

/// Reference answers to a set of queries, and where they come from.
#[derive(Clone, Debug)]
pub struct ReferenceAnswers {
    /// Config hash of the atmosphere they were computed for.
    pub config_hash: String,
    /// The standard queries, then (the last `low_sun` of them) the dense low-sun set.
    pub queries: Vec<Query>,
    pub low_sun: usize,
    pub answers: Vec<RaySample>,
    /// Reference sample counts (optical depth, view, sun) they were computed with.
    pub samples: [u32; 3],
}

const STAMP: &str = "# skylut eval reference: config ";

impl ReferenceAnswers {
    /// The eval's query sets of `n` standard and `n_low_sun` low-sun queries
    /// ([`crate::eval::eval_queries`]), answered now by the float64 reference for `atmosphere`.
    pub fn compute(atmosphere: &Atmosphere, n: usize, n_low_sun: usize) -> ReferenceAnswers {
        Self::compute_with_progress(atmosphere, n, n_low_sun, &|_| {})
    }

    /// [`ReferenceAnswers::compute`], calling `done(k)` after each batch of `k` queries.
    pub fn compute_with_progress(atmosphere: &Atmosphere, n: usize, n_low_sun: usize, done: &dyn Fn(usize)) -> ReferenceAnswers {
        Self::compute_queries(atmosphere, eval_queries(n, n_low_sun, atmosphere.bottom_radius), n_low_sun, done)
    }

    /// The reference answers to `queries` (the last `low_sun` of them from the low-sun set).
    pub fn compute_queries(atmosphere: &Atmosphere, queries: Vec<Query>, low_sun: usize, done: &dyn Fn(usize)) -> ReferenceAnswers {
        let n = queries.len();
        let s = Samples::REFERENCE;
        // Batches of a few queries per thread keep every core busy between reports.
        let batch = 4 * rayon::current_num_threads().max(1);
        let mut answers = Vec::with_capacity(n);
        for chunk in queries.chunks(batch) {
            answers.extend(reference_samples(atmosphere, chunk, s));
            done(chunk.len());
        }
        ReferenceAnswers { config_hash: atmosphere.config_hash(), queries, low_sun, answers, samples: [s.optical_depth, s.view, s.sun] }
    }

    /// The CSV text: the stamp line of `skylut eval`'s reference cache
    /// (`docs/accuracy/reference.csv` is one), a header, one row per query.
    pub fn to_csv(&self) -> String {
        let [a, b, c] = self.samples;
        let mut text = format!(
            "{STAMP}{} queries {} low-sun {} samples {a}/{b}/{c}\nheight_m,view_zenith_deg,sun_zenith_deg,azimuth_deg,radiance_r,radiance_g,radiance_b,transmittance_r,transmittance_g,transmittance_b\n",
            self.config_hash,
            self.queries.len() - self.low_sun,
            self.low_sun
        );
        for (q, s) in self.queries.iter().zip(&self.answers) {
            let [r, g, b] = s.radiance;
            let [tr, tg, tb] = s.transmittance;
            text += &format!(
                "{:e},{:e},{:e},{:e},{r:e},{g:e},{b:e},{tr:e},{tg:e},{tb:e}\n",
                q.height_m, q.view_zenith_deg, q.sun_zenith_deg, q.azimuth_deg
            );
        }
        text
    }

    /// Parses [`ReferenceAnswers::to_csv`]'s format; an error names the line and the value.
    pub fn from_csv(text: &str) -> Result<ReferenceAnswers, String> {
        let mut lines = text.lines().enumerate();
        let (_, stamp) = lines.next().ok_or("empty file")?;
        const FORM: &str = "HASH queries N [low-sun M] samples A/B/C";
        let rest = stamp.strip_prefix(STAMP).ok_or_else(|| format!("line 1: expected \"{STAMP}{FORM}\""))?;
        let words: Vec<&str> = rest.split_whitespace().collect();
        // Caches written before the low-sun set existed have no `low-sun M`.
        let (hash, count, low_sun, samples) = match words.as_slice() {
            [hash, "queries", count, "samples", samples] => (*hash, *count, "0", *samples),
            [hash, "queries", count, "low-sun", low_sun, "samples", samples] => (*hash, *count, *low_sun, *samples),
            _ => return Err(format!("line 1: expected \"{STAMP}{FORM}\", found {stamp:?}")),
        };
        if hash.len() != 64 || !hash.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(format!("line 1: config hash {hash:?} is not 64 hex digits"));
        }
        let count: usize = count.parse().map_err(|_| format!("line 1: query count {count:?} is not a number"))?;
        let low_sun: usize = low_sun.parse().map_err(|_| format!("line 1: low-sun query count {low_sun:?} is not a number"))?;
        let count = count.checked_add(low_sun).ok_or_else(|| format!("line 1: query counts {count} + {low_sun} overflow"))?;
        let samples: Vec<u32> = samples.split('/').map(|s| s.parse().ok()).collect::<Option<_>>().unwrap_or_default();
        let [a, b, c] = samples[..] else {
            return Err(format!("line 1: samples {samples:?} are not A/B/C"));
        };
        match lines.next() {
            Some((_, h)) if h.starts_with("height_m,") => {}
            _ => return Err("line 2: expected the header height_m,view_zenith_deg,…".into()),
        }
        const NAMES: [&str; 10] = [
            "height_m",
            "view_zenith_deg",
            "sun_zenith_deg",
            "azimuth_deg",
            "radiance_r",
            "radiance_g",
            "radiance_b",
            "transmittance_r",
            "transmittance_g",
            "transmittance_b",
        ];
        let mut queries = Vec::new();
        let mut answers = Vec::new();
        for (i, line) in lines {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            if fields.len() != 10 {
                return Err(format!("line {}: expected 10 values, found {}", i + 1, fields.len()));
            }
            let mut v = [0.0f64; 10];
            for (k, f) in fields.iter().enumerate() {
                v[k] = f.parse().map_err(|_| format!("line {}: {} = {f:?} is not a number", i + 1, NAMES[k]))?;
                let ok = match k {
                    0 => v[k].is_finite(),
                    1 | 2 => (0.0..=180.0).contains(&v[k]),
                    3 => v[k].is_finite(),
                    _ => v[k].is_finite() && v[k] >= 0.0,
                };
                if !ok {
                    return Err(format!("line {}: {} = {f} is out of range", i + 1, NAMES[k]));
                }
            }
            queries.push(Query { height_m: v[0], view_zenith_deg: v[1], sun_zenith_deg: v[2], azimuth_deg: v[3] });
            answers.push(RaySample { radiance: [v[4], v[5], v[6]], transmittance: [v[7], v[8], v[9]] });
        }
        if queries.len() != count {
            return Err(format!("line 1 announces {count} queries, the file holds {}", queries.len()));
        }
        Ok(ReferenceAnswers { config_hash: hash.to_string(), queries, low_sun, answers, samples: [a, b, c] })
    }

    /// Only the first `n` queries of each set (standard and low-sun).
    pub fn truncated(self, n: usize) -> ReferenceAnswers {
        let standard = self.queries.len() - self.low_sun;
        let keep: Vec<usize> = (0..standard.min(n)).chain(standard..standard + self.low_sun.min(n)).collect();
        ReferenceAnswers {
            queries: keep.iter().map(|&i| self.queries[i]).collect(),
            answers: keep.iter().map(|&i| self.answers[i]).collect(),
            low_sun: self.low_sun.min(n),
            ..self
        }
    }
}

/// Whether a query lies in what `luts` covers: its heights (a profile's restricted domain) and
/// its sun zeniths.
pub fn in_domain(luts: &Luts, q: &Query) -> bool {
    q.height_m <= luts.planet().max_view_height && q.sun_zenith_deg <= luts.atmosphere().max_sun_zenith_deg
}

/// One group's result.
#[derive(Clone, Debug)]
pub struct GroupResult {
    pub group: Group,
    /// All channels pooled.
    pub errors: ErrorStats,
}

/// Errors of `luts` against `reference` by group, over the queries inside the set's domain.
pub fn measure(luts: &Luts, reference: &ReferenceAnswers) -> (Vec<GroupResult>, usize) {
    use rayon::prelude::*;
    let pairs: Vec<(&Query, &RaySample)> = reference.queries.iter().zip(&reference.answers).filter(|(q, _)| in_domain(luts, q)).collect();
    let per_query: Vec<(Group, Vec<f64>, Vec<f64>)> = pairs
        .par_iter()
        .map(|(q, want)| {
            let got = lut_sample(luts, q);
            let group = group_of(q);
            let floor = if group == Group::Twilight { TWILIGHT_FLOOR } else { 0.0 };
            let radiance = relative_errors(got.radiance, want.radiance, floor).collect();
            let transmittance = relative_errors(got.transmittance, want.transmittance, TRANSMITTANCE_FLOOR).collect();
            (group, radiance, transmittance)
        })
        .collect();
    let results = Group::SINGLE
        .into_iter()
        .map(|group| {
            let errors: Vec<f64> = if group == Group::Transmittance {
                per_query.iter().flat_map(|(_, _, t)| t.iter().copied()).collect()
            } else {
                per_query.iter().filter(|(g, _, _)| *g == group).flat_map(|(_, r, _)| r.iter().copied()).collect()
            };
            GroupResult { group, errors: ErrorStats::of(&errors) }
        })
        .collect();
    (results, pairs.len())
}

/// Errors of the total sky radiance of `luts` (single scattering plus its multiple scattering;
/// a set without multiple scattering counts its single scattering alone) against path-traced
/// answers (`skylut path-trace`), per [`Group::TOTAL`] group, over the rows inside the set's
/// domain: the metric of the eval's multiple-scattering study
/// ([`crate::study::multiple_study::total_errors`]: a row counts on a channel where the path
/// tracer's relative standard error is ≤ ¼ of that group's bound there, so its noise cannot
/// pass for the tables' error). Returns the results and the rows inside the domain.
pub fn measure_total(luts: &Luts, rows: &[PathTracedRow]) -> (Vec<GroupResult>, usize) {
    let inside: Vec<PathTracedRow> = rows.iter().filter(|r| in_domain(luts, &r.query)).cloned().collect();
    let results = crate::study::multiple_study::total_errors(luts, &inside)
        .into_iter()
        .map(|(name, r)| {
            let group = match name {
                "day" => Group::TotalDay,
                "sunset" => Group::TotalSunset,
                _ => Group::TotalTwilight,
            };
            GroupResult { group, errors: r.all }
        })
        .collect();
    (results, inside.len())
}

/// A target's outcome.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub target: Target,
    pub measured: f64,
    /// False also when the group has no query to measure (a target nothing checks is a miss).
    pub met: bool,
}

/// Each target against the results.
pub fn judge(results: &[GroupResult], targets: &[Target]) -> Vec<Outcome> {
    targets
        .iter()
        .map(|t| {
            let r = results.iter().find(|r| r.group == t.group);
            let measured = r.map_or(f64::NAN, |r| t.statistic.of(&r.errors));
            let counted = r.is_some_and(|r| r.errors.count > 0);
            Outcome { target: *t, measured, met: counted && measured <= t.bound }
        })
        .collect()
}

/// A percentage for the table: 3 significant digits.
fn percent(x: f64) -> String {
    if !x.is_finite() {
        return "—".into();
    }
    let p = 100.0 * x;
    if p >= 10.0 {
        format!("{p:.1} %")
    } else {
        format!("{p:.3} %")
    }
}

/// The per-group table with each group's targets and verdicts.
pub fn table(results: &[GroupResult], outcomes: &[Outcome]) -> String {
    let mut text = format!("{:<14} {:>7} {:>10} {:>10} {:>10}  {}\n", "group", "errors", "RMS", "p99", "max", "target");
    for r in results {
        let targets: Vec<String> = outcomes
            .iter()
            .filter(|o| o.target.group == r.group)
            .map(|o| format!("{} ≤ {} {}", o.target.statistic.name(), percent(o.target.bound), if o.met { "ok" } else { "MISSED" }))
            .collect();
        text += &format!(
            "{:<14} {:>7} {:>10} {:>10} {:>10}  {}\n",
            r.group.name(),
            r.errors.count,
            percent(if r.errors.count > 0 { r.errors.rms } else { f64::NAN }),
            percent(if r.errors.count > 0 { r.errors.p99 } else { f64::NAN }),
            percent(if r.errors.count > 0 { r.errors.max } else { f64::NAN }),
            if targets.is_empty() { "—".to_string() } else { targets.join(", ") }
        );
    }
    text
}

/// Reads a reference CSV file ([`ReferenceAnswers::from_csv`]), naming the file in errors.
pub fn read_reference(path: &Path) -> Result<ReferenceAnswers, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    ReferenceAnswers::from_csv(&text).map_err(|e| format!("{}: {e}", path.display()))
}
