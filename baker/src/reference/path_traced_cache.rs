//! The cached path-traced answers (`docs/accuracy/path_traced.csv` and
//! `docs/accuracy/path_traced_irradiance.csv`, written by `skylut path-trace`): which queries,
//! the CSV format, and the loaders the eval and the tests read them with.
//!
//! ## Queries
//! A stratified subset of the eval's own query sets ([`crate::study::eval::eval_queries`]):
//! `per_group` queries evenly spaced through the standard set's day queries (sun zenith ≤ 80°),
//! and as many through the low-sun set's sunset (80–90°) and twilight (90–102°) queries; each
//! row names its set (`standard` or `low_sun`) and its index there. The irradiance set: heights
//! 0, 1 and 5 km × sun zeniths 0, 30, 50, 70, 80, 85 and 90°.
//!
//! ## Format
//! A stamp line (`# skylut path-trace: config <sha256> queries 2000 low-sun 1200 sun-samples 32`),
//! a header, then one row per query:
//! `set,index,group,height_m,view_zenith_deg,sun_zenith_deg,azimuth_deg,paths,seed,` then
//! `total_{r,g,b}`, `total_se_{r,g,b}`, `single_…`, `single_se_…`, `multiple_…`,
//! `multiple_se_…` (W m⁻² sr⁻¹ nm⁻¹). The irradiance file:
//! `height_m,sun_zenith_deg,paths,seed,direct_{r,g,b},sky_{r,g,b},sky_se_{r,g,b}` (W m⁻² nm⁻¹).

use super::path_tracer::Estimate;
use crate::study::accuracy::{low_sun_queries, standard_queries, Query};
use crate::study::eval::{DAY_MAX_SUN_ZENITH, SUNSET_MAX_SUN_ZENITH};
use skylut::Atmosphere;
use std::path::Path;

/// One cached radiance answer.
#[derive(Clone, Debug, PartialEq)]
pub struct PathTracedRow {
    /// `standard` or `low_sun`: the eval query set the query comes from.
    pub set: String,
    /// Its index in that set.
    pub index: usize,
    /// `day`, `sunset` or `twilight` ([`crate::study::eval::sun_group`]).
    pub group: String,
    pub query: Query,
    pub paths: u64,
    pub seed: u64,
    pub total: Estimate,
    pub single: Estimate,
    pub multiple: Estimate,
}

impl PathTracedRow {
    /// Its index in [`crate::study::eval::eval_queries`]`(n_standard, …)`, which puts the
    /// standard set first.
    pub fn eval_index(&self, n_standard: usize) -> usize {
        if self.set == "low_sun" { n_standard + self.index } else { self.index }
    }
}

/// One cached ground-irradiance answer (horizontal surface, facing up).
#[derive(Clone, Debug, PartialEq)]
pub struct PathTracedIrradianceRow {
    pub height_m: f64,
    pub sun_zenith_deg: f64,
    pub paths: u64,
    pub seed: u64,
    /// Direct sun (deterministic).
    pub direct: [f64; 3],
    /// Sky light, all orders.
    pub sky: Estimate,
}

/// The query sets' sizes the cache is drawn from (the eval's defaults).
pub const STANDARD_QUERIES: usize = 2000;
pub const LOW_SUN_QUERIES: usize = 1200;

/// The irradiance set's heights (m) and sun zeniths (°).
pub const IRRADIANCE_HEIGHTS: [f64; 3] = [0.0, 1000.0, 5000.0];
pub const IRRADIANCE_SUN_ZENITHS: [f64; 7] = [0.0, 30.0, 50.0, 70.0, 80.0, 85.0, 90.0];

/// `k` indices evenly spaced through `0..m` (the middle of each of k equal strata).
fn evenly_spaced(m: usize, k: usize) -> Vec<usize> {
    if m == 0 {
        return Vec::new();
    }
    let k = k.min(m);
    (0..k).map(|j| ((2 * j + 1) * m / (2 * k)).min(m - 1)).collect()
}

/// The cached queries: (set, index in the set, group, query), day first, then sunset, twilight.
pub fn path_traced_queries(per_group: usize, bottom_radius: f64) -> Vec<(&'static str, usize, &'static str, Query)> {
    let standard = standard_queries(STANDARD_QUERIES, bottom_radius);
    let low_sun = low_sun_queries(LOW_SUN_QUERIES, bottom_radius);
    let pick = |set: &'static str, queries: &[Query], group: &'static str, keep: &dyn Fn(f64) -> bool| {
        let candidates: Vec<usize> = (0..queries.len()).filter(|&i| keep(queries[i].sun_zenith_deg)).collect();
        evenly_spaced(candidates.len(), per_group).into_iter().map(|j| (set, candidates[j], group, queries[candidates[j]])).collect::<Vec<_>>()
    };
    let mut rows = pick("standard", &standard, "day", &|z| z <= DAY_MAX_SUN_ZENITH);
    rows.extend(pick("low_sun", &low_sun, "sunset", &|z| z > DAY_MAX_SUN_ZENITH && z <= SUNSET_MAX_SUN_ZENITH));
    rows.extend(pick("low_sun", &low_sun, "twilight", &|z| z > SUNSET_MAX_SUN_ZENITH));
    rows
}

/// The seed of one row, from the run's seed and the row's place (so rows are independent).
pub fn row_seed(seed: u64, set: &str, index: usize) -> u64 {
    let set_id: u64 = match set {
        "standard" => 1,
        "low_sun" => 2,
        _ => 3,
    };
    let mut g = super::path_tracer::SplitMix64::for_chunk(seed, (set_id << 32) | index as u64);
    g.next_u64()
}

/// The first line of a cache file: the atmosphere and the sun-ray quadrature it holds.
pub fn path_traced_stamp(atmosphere: &Atmosphere, sun_samples: u32) -> String {
    format!(
        "# skylut path-trace: config {} queries {STANDARD_QUERIES} low-sun {LOW_SUN_QUERIES} sun-samples {sun_samples}",
        atmosphere.config_hash()
    )
}

const RADIANCE_HEADER: &str = "set,index,group,height_m,view_zenith_deg,sun_zenith_deg,azimuth_deg,paths,seed,\
total_r,total_g,total_b,total_se_r,total_se_g,total_se_b,single_r,single_g,single_b,single_se_r,single_se_g,single_se_b,\
multiple_r,multiple_g,multiple_b,multiple_se_r,multiple_se_g,multiple_se_b";

const IRRADIANCE_HEADER: &str =
    "height_m,sun_zenith_deg,paths,seed,direct_r,direct_g,direct_b,sky_r,sky_g,sky_b,sky_se_r,sky_se_g,sky_se_b";

fn triple(v: [f64; 3]) -> String {
    format!("{:e},{:e},{:e}", v[0], v[1], v[2])
}

/// The text of the radiance cache.
pub fn path_traced_csv(stamp: &str, rows: &[PathTracedRow]) -> String {
    let mut text = format!("{stamp}\n{RADIANCE_HEADER}\n");
    for r in rows {
        let q = &r.query;
        text += &format!(
            "{},{},{},{:e},{:e},{:e},{:e},{},{},{},{},{},{},{},{}\n",
            r.set,
            r.index,
            r.group,
            q.height_m,
            q.view_zenith_deg,
            q.sun_zenith_deg,
            q.azimuth_deg,
            r.paths,
            r.seed,
            triple(r.total.mean),
            triple(r.total.standard_error),
            triple(r.single.mean),
            triple(r.single.standard_error),
            triple(r.multiple.mean),
            triple(r.multiple.standard_error)
        );
    }
    text
}

/// The text of the irradiance cache.
pub fn path_traced_irradiance_csv(stamp: &str, rows: &[PathTracedIrradianceRow]) -> String {
    let mut text = format!("{stamp}\n{IRRADIANCE_HEADER}\n");
    for r in rows {
        text += &format!(
            "{:e},{:e},{},{},{},{},{}\n",
            r.height_m,
            r.sun_zenith_deg,
            r.paths,
            r.seed,
            triple(r.direct),
            triple(r.sky.mean),
            triple(r.sky.standard_error)
        );
    }
    text
}

/// The data rows of a cache file (after its stamp and header), each split into fields, with
/// its 1-based line number; the stamp and header are checked.
fn data_rows(path: &Path, header: &str) -> Result<Vec<(usize, Vec<String>)>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("reading {}: {e}", path.display()))?;
    let mut lines = text.lines();
    match lines.next() {
        Some(stamp) if stamp.starts_with("# skylut path-trace:") => {}
        other => return Err(format!("{}: line 1 is {:?}, not a `# skylut path-trace:` stamp", path.display(), other.unwrap_or(""))),
    }
    match lines.next() {
        Some(h) if h == header => {}
        other => return Err(format!("{}: line 2 is {:?}, expected the header {header:?}", path.display(), other.unwrap_or(""))),
    }
    let columns = header.split(',').count();
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        let number = i + 3;
        if line.trim().is_empty() || line.starts_with('#') {
            continue; // a trailing `# run: …` line says how long the run took
        }
        let fields: Vec<String> = line.split(',').map(|f| f.trim().to_string()).collect();
        if fields.len() != columns {
            return Err(format!("{}: line {number} has {} fields, expected {columns}", path.display(), fields.len()));
        }
        rows.push((number, fields));
    }
    Ok(rows)
}

fn number<T: std::str::FromStr>(path: &Path, line: usize, name: &str, field: &str) -> Result<T, String> {
    field.parse().map_err(|_| format!("{}: line {line}: {name} = {field:?} is not a valid number", path.display()))
}

fn float(path: &Path, line: usize, name: &str, field: &str) -> Result<f64, String> {
    let v: f64 = number(path, line, name, field)?;
    if v.is_finite() { Ok(v) } else { Err(format!("{}: line {line}: {name} = {field} is not finite", path.display())) }
}

fn floats3(path: &Path, line: usize, name: &str, fields: &[String]) -> Result<[f64; 3], String> {
    let mut v = [0.0; 3];
    for c in 0..3 {
        v[c] = float(path, line, &format!("{name}[{c}]"), &fields[c])?;
    }
    Ok(v)
}

/// Reads a radiance cache written by `skylut path-trace`. A malformed file is an error naming
/// its line and field.
pub fn load_path_traced(path: impl AsRef<Path>) -> Result<Vec<PathTracedRow>, String> {
    let path = path.as_ref();
    data_rows(path, RADIANCE_HEADER)?
        .into_iter()
        .map(|(line, f)| {
            let set = f[0].clone();
            if set != "standard" && set != "low_sun" {
                return Err(format!("{}: line {line}: set = {set:?}, expected standard or low_sun", path.display()));
            }
            let group = f[2].clone();
            if !["day", "sunset", "twilight"].contains(&group.as_str()) {
                return Err(format!("{}: line {line}: group = {group:?}, expected day, sunset or twilight", path.display()));
            }
            let estimate = |k: usize, name: &str| -> Result<Estimate, String> {
                Ok(Estimate {
                    mean: floats3(path, line, name, &f[9 + 6 * k..12 + 6 * k])?,
                    standard_error: floats3(path, line, &format!("{name}_se"), &f[12 + 6 * k..15 + 6 * k])?,
                })
            };
            Ok(PathTracedRow {
                set,
                index: number(path, line, "index", &f[1])?,
                group,
                query: Query {
                    height_m: float(path, line, "height_m", &f[3])?,
                    view_zenith_deg: float(path, line, "view_zenith_deg", &f[4])?,
                    sun_zenith_deg: float(path, line, "sun_zenith_deg", &f[5])?,
                    azimuth_deg: float(path, line, "azimuth_deg", &f[6])?,
                },
                paths: number(path, line, "paths", &f[7])?,
                seed: number(path, line, "seed", &f[8])?,
                total: estimate(0, "total")?,
                single: estimate(1, "single")?,
                multiple: estimate(2, "multiple")?,
            })
        })
        .collect()
}

/// Reads an irradiance cache written by `skylut path-trace`.
pub fn load_path_traced_irradiance(path: impl AsRef<Path>) -> Result<Vec<PathTracedIrradianceRow>, String> {
    let path = path.as_ref();
    data_rows(path, IRRADIANCE_HEADER)?
        .into_iter()
        .map(|(line, f)| {
            Ok(PathTracedIrradianceRow {
                height_m: float(path, line, "height_m", &f[0])?,
                sun_zenith_deg: float(path, line, "sun_zenith_deg", &f[1])?,
                paths: number(path, line, "paths", &f[2])?,
                seed: number(path, line, "seed", &f[3])?,
                direct: floats3(path, line, "direct", &f[4..7])?,
                sky: Estimate { mean: floats3(path, line, "sky", &f[7..10])?, standard_error: floats3(path, line, "sky_se", &f[10..13])? },
            })
        })
        .collect()
}

/// The `# run: …` comment a cache file ends with (how long its run took), if any.
pub fn path_traced_run_note(path: impl AsRef<Path>) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    text.lines().skip(2).filter_map(|l| l.strip_prefix("# run: ")).last().map(str::to_string)
}

/// The config hash in a cache file's stamp (to check it matches the atmosphere in use).
pub fn path_traced_config_hash(path: impl AsRef<Path>) -> Result<String, String> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| format!("reading {}: {e}", path.display()))?;
    let stamp = text.lines().next().unwrap_or("");
    stamp
        .strip_prefix("# skylut path-trace: config ")
        .and_then(|rest| rest.split_whitespace().next())
        .map(str::to_string)
        .ok_or_else(|| format!("{}: line 1 is {stamp:?}, not a `# skylut path-trace: config …` stamp", path.display()))
}

/// Per channel: RMS and max of a set of values.
fn rms_max(values: &[f64]) -> (f64, f64) {
    if values.is_empty() {
        return (0.0, 0.0);
    }
    let rms = (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt();
    (rms, values.iter().copied().fold(0.0, f64::max))
}

/// A Markdown summary of a radiance cache per group (day, sunset, twilight) and channel: the
/// path tracer's relative standard error of the total, the share of orders ≥ 2 in the total,
/// and, with `luts`, the tables' relative error against the path-traced total (RMS and max).
/// Rows whose total is 0 (a ground viewer looking down) are left out, and in twilight those
/// below [`crate::study::eval::TWILIGHT_FLOOR`], as in the eval.
pub fn path_traced_summary(rows: &[PathTracedRow], luts: Option<&skylut::Luts>) -> String {
    // Tables of single scattering only are also compared with the single part (their own
    // error plus the path tracer's noise); with multiple scattering that comparison is moot.
    let single_only = luts.is_some_and(|l| l.multiple().is_none());
    let mut text = String::from(
        "| group | rows | channel | path tracer's SE, RMS / max | orders ≥ 2 share, RMS / max | tables' error vs total, RMS / max |",
    );
    text += if single_only { " tables vs the single part, RMS |\n|---|---|---|---|---|---|---|\n" } else { "\n|---|---|---|---|---|---|\n" };
    for group in ["day", "sunset", "twilight"] {
        let floor = if group == "twilight" { crate::study::eval::TWILIGHT_FLOOR } else { 0.0 };
        let in_group: Vec<&PathTracedRow> = rows.iter().filter(|r| r.group == group).collect();
        for (c, name) in ["r", "g", "b"].iter().enumerate() {
            let live: Vec<&&PathTracedRow> = in_group.iter().filter(|r| r.total.mean[c] > floor).collect();
            let se: Vec<f64> = live.iter().map(|r| r.total.relative_error(c)).collect();
            let share: Vec<f64> = live.iter().map(|r| r.multiple.mean[c] / r.total.mean[c]).collect();
            let (se_rms, se_max) = rms_max(&se);
            let (share_rms, share_max) = rms_max(&share);
            let (tables, tables_single) = match luts {
                Some(luts) => {
                    let lut: Vec<f64> = live.iter().map(|r| crate::study::accuracy::lut_sample(luts, &r.query).radiance[c]).collect();
                    let errors: Vec<f64> = live.iter().zip(&lut).map(|(r, l)| (l - r.total.mean[c]).abs() / r.total.mean[c]).collect();
                    let single: Vec<f64> = live
                        .iter()
                        .zip(&lut)
                        .filter(|(r, _)| r.single.mean[c] > floor)
                        .map(|(r, l)| (l - r.single.mean[c]).abs() / r.single.mean[c])
                        .collect();
                    let (rms, max) = rms_max(&errors);
                    (format!("{:.1} % / {:.1} %", 100.0 * rms, 100.0 * max), format!("{:.2} %", 100.0 * rms_max(&single).0))
                }
                None => ("—".into(), "—".into()),
            };
            text += &format!(
                "| {group} | {} | {name} | {:.3} % / {:.3} % | {:.1} % / {:.1} % | {tables} |{}\n",
                live.len(),
                100.0 * se_rms,
                100.0 * se_max,
                100.0 * share_rms,
                100.0 * share_max,
                if single_only { format!(" {tables_single} |") } else { String::new() }
            );
        }
    }
    text
}

/// Min, median and max of path counts.
fn count_range(mut counts: Vec<u64>) -> String {
    if counts.is_empty() {
        return "—".into();
    }
    counts.sort_unstable();
    format!("{} / {} / {}", counts[0], counts[counts.len() / 2], counts[counts.len() - 1])
}

/// The "Path-traced reference for all orders" section of `docs/ACCURACY.md`, from the caches
/// in `dir` (`path_traced.csv`, `path_traced_irradiance.csv`) and the tables `luts`; `None`
/// when there is no radiance cache there.
pub fn path_traced_section(dir: &Path, luts: &skylut::Luts) -> Result<Option<String>, String> {
    let radiance_path = dir.join("path_traced.csv");
    if !radiance_path.exists() {
        return Ok(None);
    }
    let rows = load_path_traced(&radiance_path)?;
    let irradiance_path = dir.join("path_traced_irradiance.csv");
    let irradiance = if irradiance_path.exists() { load_path_traced_irradiance(&irradiance_path)? } else { Vec::new() };
    let group_rows = |g: &str| rows.iter().filter(|r| r.group == g).collect::<Vec<_>>();
    let (day, sunset, twilight) = (group_rows("day"), group_rows("sunset"), group_rows("twilight"));
    let mut md = String::from("## Path-traced reference for all orders\n\n");
    md += "`skylut path-trace` computes the sky radiance of all orders of scattering with a float64 Monte Carlo path tracer (`skylut_baker::reference::path_tracer`), with its single-scattering part and its orders ≥ 2 apart, each with its standard error (SE): the truth the multiple-scattering tables are measured against. Same atmosphere as the single-scattering reference (Rayleigh, Mie with its absorption, ozone as absorption, spherical planet) over a Lambertian ground of the config's albedo; the radiance is the light scattered in along the view ray (the ground's own surface radiance and the sun disk excluded, as in the tables). Each path carries the three channels: its vertices are drawn inside each segment from a known density that follows the (sunlit) air, with the transmittance to them estimated without bias by residual ratio tracking against a log-linear control; directions are sampled exactly from the Rayleigh and Cornette–Shanks phase functions (one-sample mixture by the channels' scattering), the ground reflects cosine-weighted, every vertex adds a next-event estimate towards the sun (its transmittance with the disk's visible fraction and the planet's shadow, 32 Simpson intervals per sun-ray piece split at the density kinks: ≤ 3.6·10⁻⁶ relative), and Russian roulette ends the paths. Paths run in chunks of 1 024 seeded from (seed, chunk) and summed in chunk order, so a result depends on its seed and path count only, not on the threads. `tests/tests/path_tracer.rs` proves it: the first order equals the float64 integrator within |z| < 4 on 10 queries (ground and 10 km viewers, ground-hitting views, sun at 0°, 60°, 85°, 90° and 95°), the SE falls as 1/√N and matches the scatter over seeds, a non-absorbing atmosphere over a white ground on a 1000× planet sends μs·E_sun back out of the top (within 4 SE, ~0.2 % here), a vacuum has no sky, and the results are bit-identical on 1, 2 or 3 threads.\n\n";
    md += &format!(
        "Queries: {} day (standard set, sun zenith ≤ 80°), {} sunset (low-sun set, 80–90°) and {} twilight (low-sun set, 90–102°), evenly spaced through each group of the eval's sets, so their heights (ground viewers included) and the share of views near the horizon are the sets' own; each row names its set and index, its seed and path count (`accuracy/path_traced.csv`). Paths per query: a pilot of 65 536, extended to the count the pilot predicts for a relative SE of the total of 0.25 % by day and at sunset and 1 % in twilight on the worst channel, within a cap (min / median / max paths: day {}, sunset {}, twilight {}).{}\n\n",
        day.len(),
        sunset.len(),
        twilight.len(),
        count_range(day.iter().map(|r| r.paths).collect()),
        count_range(sunset.iter().map(|r| r.paths).collect()),
        count_range(twilight.iter().map(|r| r.paths).collect()),
        path_traced_run_note(&radiance_path).map(|n| format!(" The run: {n}.")).unwrap_or_default()
    );
    md += &format!(
        "Per group and channel (rows with a zero total, a ground viewer looking down, left out): the path tracer's relative SE of the total, the share of orders ≥ 2 in the total, and the default tables ({}) against the path-traced total{}:\n\n",
        if luts.multiple().is_some() { "with multiple scattering" } else { "single scattering only" },
        if luts.multiple().is_some() { "" } else { " and its single-scattering part" }
    );
    md += &path_traced_summary(&rows, Some(luts));
    if !irradiance.is_empty() {
        md += "\nGround irradiance on a horizontal surface (`accuracy/path_traced_irradiance.csv`; W m⁻² nm⁻¹, green channel; direct = E_sun·T_sun·visible fraction·max(μs, 0), sky path traced, all orders):\n\n| height | sun zenith | paths | direct | sky | sky SE |\n|---|---|---|---|---|---|\n";
        for r in &irradiance {
            md += &format!(
                "| {} m | {}° | {} | {:.4e} | {:.4e} | {:.2} % |\n",
                r.height_m,
                r.sun_zenith_deg,
                r.paths,
                r.direct[1],
                r.sky.mean[1],
                100.0 * r.sky.relative_error(1)
            );
        }
    }
    md += "\n";
    Ok(Some(md))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn queries_cover_the_groups_and_round_trip() {
        let rows = path_traced_queries(60, 6_360_000.0);
        assert_eq!(rows.len(), 180);
        for (set, index, group, q) in &rows {
            let expected = if *set == "standard" { standard_queries(STANDARD_QUERIES, 6_360_000.0)[*index] } else { low_sun_queries(LOW_SUN_QUERIES, 6_360_000.0)[*index] };
            assert_eq!(*q, expected);
            assert_eq!(crate::study::eval::sun_group(q), *group);
        }
        let ground = rows.iter().filter(|r| r.3.height_m == 0.0).count();
        assert!(ground >= 10, "{ground} ground viewers");
        let e = Estimate { mean: [1.0, 2.0, 3.0], standard_error: [0.1, 0.2, 0.3] };
        let (set, index, group, query) = rows[70];
        let row = PathTracedRow { set: set.into(), index, group: group.into(), query, paths: 4096, seed: 7, total: e, single: e, multiple: e };
        let dir = std::env::temp_dir().join(format!("skylut-pt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("pt.csv");
        std::fs::write(&file, path_traced_csv(&path_traced_stamp(&Atmosphere::earth(), 32), std::slice::from_ref(&row))).unwrap();
        assert_eq!(load_path_traced(&file).unwrap(), vec![row]);
        assert_eq!(path_traced_config_hash(&file).unwrap(), Atmosphere::earth().config_hash());
        std::fs::write(&file, "# skylut path-trace: config x\n".to_string() + RADIANCE_HEADER + "\nstandard,1,day,oops").unwrap();
        let error = load_path_traced(&file).unwrap_err();
        assert!(error.contains("line 3"), "{error}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
