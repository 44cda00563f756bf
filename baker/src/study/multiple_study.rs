//! The multiple-scattering study of `skylut eval`: per method and number of orders, the error
//! of the total sky radiance (single + multiple) against the path-traced reference
//! (`docs/accuracy/path_traced.csv`), the ground irradiance against the path-traced one, the
//! bake time of the multiple-scattering passes and the bytes of their tables — the next knob of
//! the speed/accuracy trade after the table sizes.
//!
//! Every configuration bakes its multiple scattering on top of the same single-scattering
//! tables (the default ones), so the rows differ by the multiple scattering only. A query
//! counts in a group where the path tracer's relative standard error on that channel is at most
//! a quarter of the group's target (day 1 %, sunset 2 %, twilight 5 %: issue 9's bounds), so
//! the reference's noise cannot pass for the tables' error, and (twilight) where the total is
//! at least [`crate::eval::TWILIGHT_FLOOR`].

use crate::accuracy::ErrorStats;
use crate::bake::multiple::{bake_multiple_cpu, MultipleOptions};
use crate::bake::BakeOptions;
use crate::reference::path_traced_cache::{PathTracedIrradianceRow, PathTracedRow};
use skylut::{Luts, MultipleMethod, MultipleSizes};
use std::time::Instant;

/// Target bound per group (relative), the reference's SE must be ≤ ¼ of it for a query to count.
pub const GROUP_BOUNDS: [(&str, f64); 3] = [("day", 0.01), ("sunset", 0.02), ("twilight", 0.05)];

/// One multiple-scattering configuration.
#[derive(Clone, Debug)]
pub struct MultipleConfig {
    pub name: String,
    pub options: MultipleOptions,
}

/// The sweep: none, Hillaire's LUT, 2–6 orders at the default gathering sphere, the default
/// with coarser and finer spheres and other table sizes (each named for what it changes from
/// the default).
pub fn multiple_sweep(quick: bool) -> Vec<MultipleConfig> {
    let d = MultipleOptions { method: Some(MultipleMethod::Orders(crate::bake::multiple::DEFAULT_ORDERS)), ..MultipleOptions::default() };
    let named = |name: String, options: MultipleOptions| MultipleConfig { name, options };
    if quick {
        let small = MultipleOptions { sizes: MultipleSizes { nu: 2, mu_s: 8, mu: 8, r: 4 }, directions: 4, ..d };
        return vec![
            named("off".into(), MultipleOptions { method: None, ..small }),
            named("lut".into(), MultipleOptions { method: Some(MultipleMethod::Lut), ..small }),
            named("orders-2".into(), MultipleOptions { method: Some(MultipleMethod::Orders(2)), ..small }),
        ];
    }
    let mut out = vec![named("off".into(), MultipleOptions { method: None, ..d })];
    out.push(named("lut".into(), MultipleOptions { method: Some(MultipleMethod::Lut), ..d }));
    for n in 2..=6 {
        out.push(named(format!("orders-{n}"), MultipleOptions { method: Some(MultipleMethod::Orders(n)), ..d }));
    }
    for bands in [8, 16] {
        if bands != d.directions {
            out.push(named(format!("directions={bands}"), MultipleOptions { directions: bands, ..d }));
        }
    }
    // Names without commas: they are the first CSV column.
    out.push(named("mu=32".into(), MultipleOptions { sizes: MultipleSizes { mu: 32, ..d.sizes }, ..d }));
    out.push(named("mu_s=64".into(), MultipleOptions { sizes: MultipleSizes { mu_s: 64, ..d.sizes }, ..d }));
    out.push(named("r=32".into(), MultipleOptions { sizes: MultipleSizes { r: 32, ..d.sizes }, ..d }));
    out
}

/// Errors of one group against the path tracer, per channel and pooled, with the reference's
/// mean relative SE over the counted queries.
#[derive(Clone, Copy, Debug, Default)]
pub struct GroupResult {
    pub channels: [ErrorStats; 3],
    pub all: ErrorStats,
    /// Mean signed relative error (pooled): a bias shows the missing or extra light.
    pub bias: f64,
    /// RMS of the reference's relative SE over the counted samples.
    pub reference_se: f64,
}

/// One configuration's measurements.
#[derive(Clone, Debug)]
pub struct MultipleMeasured {
    pub config: MultipleConfig,
    /// CPU time of the multiple-scattering passes (s).
    pub bake_cpu_s: f64,
    /// Bytes of `multiple.exr` + `irradiance.exr` (0 without).
    pub bytes: u64,
    /// (group, errors) for day, sunset, twilight.
    pub groups: Vec<(&'static str, GroupResult)>,
    /// Ground irradiance (sun + sky) against the path tracer's, sun zenith ≤ 90°, pooled.
    pub irradiance: ErrorStats,
    /// The share of orders ≥ 2 in the total per group (mean over queries, green).
    pub multiple_share: Vec<(&'static str, f64)>,
}

/// Errors of `luts` (total radiance) against the path-traced rows, per group.
pub fn total_errors(luts: &Luts, rows: &[PathTracedRow]) -> Vec<(&'static str, GroupResult)> {
    GROUP_BOUNDS
        .iter()
        .map(|&(group, bound)| {
            let mut per_channel: [Vec<f64>; 3] = Default::default();
            let mut se = Vec::new();
            for row in rows.iter().filter(|r| r.group == group) {
                let (mu, mu_s, nu) = row.query.cosines();
                let s = luts.sample(row.query.height_m, mu, mu_s, nu, None).radiance;
                for c in 0..3 {
                    let truth = row.total.mean[c];
                    let relative_se = row.total.relative_error(c);
                    if truth >= crate::eval::TWILIGHT_FLOOR && relative_se <= bound / 4.0 {
                        per_channel[c].push((s[c] - truth) / truth);
                        se.push(relative_se);
                    }
                }
            }
            let pooled: Vec<f64> = per_channel.iter().flatten().copied().collect();
            let result = GroupResult {
                channels: std::array::from_fn(|c| ErrorStats::of(&per_channel[c].iter().map(|e| e.abs()).collect::<Vec<_>>())),
                all: ErrorStats::of(&pooled.iter().map(|e| e.abs()).collect::<Vec<_>>()),
                bias: if pooled.is_empty() { 0.0 } else { pooled.iter().sum::<f64>() / pooled.len() as f64 },
                reference_se: if se.is_empty() { 0.0 } else { (se.iter().map(|x| x * x).sum::<f64>() / se.len() as f64).sqrt() },
            };
            (group, result)
        })
        .collect()
}

/// Relative errors of the ground irradiance (direct sun + sky light on a horizontal surface) of
/// `luts` against the path tracer's, for suns up to 90°.
pub fn irradiance_errors(luts: &Luts, rows: &[PathTracedIrradianceRow]) -> Vec<f64> {
    let bottom = luts.atmosphere().bottom_radius;
    let mut errors = Vec::new();
    for row in rows.iter().filter(|r| r.sun_zenith_deg <= 90.0) {
        let r = bottom + row.height_m;
        let mu_s = row.sun_zenith_deg.to_radians().cos();
        let (sun, sky) = (luts.sun_irradiance(r, mu_s), luts.sky_irradiance(r, mu_s));
        for c in 0..3 {
            let truth = row.direct[c] + row.sky.mean[c];
            if truth > 0.0 {
                errors.push((sun[c] + sky[c] - truth) / truth);
            }
        }
    }
    errors
}

/// Bakes each configuration's multiple scattering on top of `single` (tables baked with
/// `base`) on the CPU and measures it.
pub fn run(single: &Luts, base: &BakeOptions, configs: &[MultipleConfig], rows: &[PathTracedRow], irradiance: &[PathTracedIrradianceRow], on_config: &dyn Fn(&str)) -> Vec<MultipleMeasured> {
    let mut out = Vec::new();
    for config in configs {
        on_config(&config.name);
        let options = BakeOptions { multiple: config.options, ..*base };
        let start = Instant::now();
        let mut luts = single.clone();
        luts.set_multiple(bake_multiple_cpu(single, &options, &|_| {}));
        let bake_cpu_s = start.elapsed().as_secs_f64();
        let bytes = table_bytes(&luts);
        let groups = total_errors(&luts, rows);
        let irr = irradiance_errors(&luts, irradiance);
        let multiple_share = GROUP_BOUNDS
            .iter()
            .map(|&(group, _)| {
                let shares: Vec<f64> = rows
                    .iter()
                    .filter(|r| r.group == group && r.total.mean[1] > 0.0)
                    .map(|r| {
                        let (mu, mu_s, nu) = r.query.cosines();
                        let hits = skylut::geometry::ray_hits_ground(luts.atmosphere().bottom_radius + r.query.height_m, mu, luts.atmosphere().bottom_radius);
                        luts.multiple_radiance(luts.atmosphere().bottom_radius + r.query.height_m, mu, mu_s, nu, hits)[1] / r.total.mean[1]
                    })
                    .collect();
                (group, if shares.is_empty() { 0.0 } else { shares.iter().sum::<f64>() / shares.len() as f64 })
            })
            .collect();
        out.push(MultipleMeasured {
            config: config.clone(),
            bake_cpu_s,
            bytes,
            groups,
            irradiance: ErrorStats::of(&irr.iter().map(|e| e.abs()).collect::<Vec<_>>()),
            multiple_share,
        });
    }
    out
}

/// Bytes of a set's multiple-scattering files as saved (0 without them).
fn table_bytes(luts: &Luts) -> u64 {
    if luts.multiple().is_none() {
        return 0;
    }
    let dir = std::env::temp_dir().join(format!("skylut-multiple-bytes-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let bytes = match skylut::save_luts(&dir, luts) {
        Ok(()) => ["multiple.exr", "irradiance.exr"].iter().filter_map(|f| std::fs::metadata(dir.join(f)).ok()).map(|m| m.len()).sum(),
        Err(_) => 0,
    };
    let _ = std::fs::remove_dir_all(&dir);
    bytes
}

/// The study as a markdown section (the table, then what each order adds).
pub fn section(results: &[MultipleMeasured], rows: usize) -> String {
    let pct = |x: f64| format!("{:.2} %", 100.0 * x);
    let mut md = String::from("## Multiple scattering: methods and orders against the path tracer\n\n");
    md += &format!(
        "Each configuration bakes its multiple scattering (`skylut bake --multiple-scattering … --orders N --multiple-sizes …`) on top of the same default single-scattering tables and is measured against the {rows} path-traced queries above: the total sky radiance, relative error per channel pooled (a query's channel counts where the path tracer's relative SE is ≤ ¼ of the group's bound: 1 % day, 2 % sunset, 5 % twilight; the SE column is the RMS of those SEs), the ground irradiance (sun + sky on a horizontal surface, sun ≤ 90°), the CPU time of the multiple-scattering passes on this machine (2 shared cores) and the bytes of `multiple.exr` + `irradiance.exr`. `share` is the mean share of the orders ≥ 2 in the path-traced total (green) as the tables give it.\n\n"
    );
    md += "| config | day RMS / p99 / max (bias) | sunset RMS / p99 / max (bias) | twilight RMS / p99 / max (bias) | ref. SE d/s/t | irradiance RMS / max | share d/s/t | CPU s | MB |\n|---|---|---|---|---|---|---|---|---|\n";
    for m in results {
        let g = |name: &str| m.groups.iter().find(|(n, _)| *n == name).map(|(_, r)| *r).unwrap_or_default();
        let cell = |r: GroupResult| format!("{} / {} / {} ({:+.2} %)", pct(r.all.rms), pct(r.all.p99), pct(r.all.max), 100.0 * r.bias);
        let share = |name: &str| m.multiple_share.iter().find(|(n, _)| *n == name).map_or(0.0, |(_, s)| *s);
        md += &format!(
            "| {} | {} | {} | {} | {} / {} / {} | {} / {} | {:.0} / {:.0} / {:.0} % | {:.1} | {} |\n",
            m.config.name,
            cell(g("day")),
            cell(g("sunset")),
            cell(g("twilight")),
            pct(g("day").reference_se),
            pct(g("sunset").reference_se),
            pct(g("twilight").reference_se),
            pct(m.irradiance.rms),
            pct(m.irradiance.max),
            100.0 * share("day"),
            100.0 * share("sunset"),
            100.0 * share("twilight"),
            m.bake_cpu_s,
            crate::eval_report::mb(m.bytes),
        );
    }
    md += "\n";
    // What each order adds, from the orders-N rows.
    let orders: Vec<&MultipleMeasured> = results.iter().filter(|m| m.config.name.starts_with("orders-")).collect();
    if orders.len() >= 2 {
        md += "Share of the path-traced total that each order of scattering adds (green, mean over each group's queries; order 1 is the single scattering, order ≥ 7 what 6 orders still miss):\n\n| order | day | sunset | twilight |\n|---|---|---|---|\n";
        let share = |m: &MultipleMeasured, name: &str| m.multiple_share.iter().find(|(n, _)| *n == name).map_or(0.0, |(_, s)| *s);
        let first = orders[0];
        let n0: u32 = first.config.name.trim_start_matches("orders-").parse().unwrap_or(2);
        md += &format!("| 2..={n0} | {:.1} % | {:.1} % | {:.1} % |\n", 100.0 * share(first, "day"), 100.0 * share(first, "sunset"), 100.0 * share(first, "twilight"));
        for pair in orders.windows(2) {
            let n: u32 = pair[1].config.name.trim_start_matches("orders-").parse().unwrap_or(0);
            md += &format!(
                "| {n} | {:.2} % | {:.2} % | {:.2} % |\n",
                100.0 * (share(pair[1], "day") - share(pair[0], "day")),
                100.0 * (share(pair[1], "sunset") - share(pair[0], "sunset")),
                100.0 * (share(pair[1], "twilight") - share(pair[0], "twilight"))
            );
        }
        md += "\n";
    }
    md
}

/// The study as CSV (one row per configuration, pooled errors per group).
pub fn csv(results: &[MultipleMeasured]) -> String {
    let mut out = String::from("config,bake_cpu_s,bytes,day_rms,day_p99,day_max,day_bias,sunset_rms,sunset_p99,sunset_max,sunset_bias,twilight_rms,twilight_p99,twilight_max,twilight_bias,irradiance_rms,irradiance_max\n");
    for m in results {
        out += &format!("{},{:.3},{}", m.config.name, m.bake_cpu_s, m.bytes);
        for (_, r) in &m.groups {
            out += &format!(",{:.6},{:.6},{:.6},{:.6}", r.all.rms, r.all.p99, r.all.max, r.bias);
        }
        out += &format!(",{:.6},{:.6}\n", m.irradiance.rms, m.irradiance.max);
    }
    out
}

/// Summary lines for the top of docs/ACCURACY.md: what multiple scattering changes, what the
/// default and the cheaper methods reach against the path tracer, and what they cost.
pub fn summary(results: &[MultipleMeasured]) -> String {
    let find = |name: &str| results.iter().find(|m| m.config.name == name);
    let default_name = format!("orders-{}", crate::bake::multiple::DEFAULT_ORDERS);
    let (Some(d), Some(off)) = (find(&default_name), find("off")) else { return String::new() };
    let g = |m: &MultipleMeasured, name: &str| m.groups.iter().find(|(n, _)| *n == name).map(|(_, r)| *r).unwrap_or_default();
    let share = |m: &MultipleMeasured, name: &str| m.multiple_share.iter().find(|(n, _)| *n == name).map_or(0.0, |(_, s)| *s);
    let pct = |x: f64| format!("{:.2} %", 100.0 * x);
    let mut out = format!(
        "- **Multiple scattering** (the default {default_name}, against the path tracer): the orders ≥ 2 are {:.0} % of the sky radiance by day, {:.0} % at sunset and {:.0} % in twilight (green); without them the sky is {} dark by day (RMS {}), {} at sunset, {} in twilight. With them the total is off by RMS {} / p99 {} by day, {} / {} at sunset, {} / {} in twilight; ground irradiance (sun + sky) RMS {}, max {}. Cost: {:.1} s of CPU bake for the multiple-scattering passes, {} MB of tables.\n",
        100.0 * share(d, "day"),
        100.0 * share(d, "sunset"),
        100.0 * share(d, "twilight"),
        pct(-g(off, "day").bias),
        pct(g(off, "day").all.rms),
        pct(-g(off, "sunset").bias),
        pct(-g(off, "twilight").bias),
        pct(g(d, "day").all.rms),
        pct(g(d, "day").all.p99),
        pct(g(d, "sunset").all.rms),
        pct(g(d, "sunset").all.p99),
        pct(g(d, "twilight").all.rms),
        pct(g(d, "twilight").all.p99),
        pct(d.irradiance.rms),
        pct(d.irradiance.max),
        d.bake_cpu_s,
        crate::eval_report::mb(d.bytes)
    );
    if let Some(lut) = find("lut") {
        out += &format!(
            "- **Hillaire 2020's multiple-scattering LUT** (`--multiple-scattering lut`, all orders ≥ 2 isotropic): RMS {} by day, {} at sunset, {} in twilight, for {:.1} s of CPU bake ({:.0}× cheaper than the default orders).\n",
            pct(g(lut, "day").all.rms),
            pct(g(lut, "sunset").all.rms),
            pct(g(lut, "twilight").all.rms),
            lut.bake_cpu_s,
            d.bake_cpu_s / lut.bake_cpu_s.max(1e-9)
        );
    }
    out
}
