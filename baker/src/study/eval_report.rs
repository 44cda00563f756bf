//! Writing the results of [`crate::eval`]: CSV data, PNG plots (plotters) and the generated
//! `ACCURACY.md`.

use crate::eval::{pareto_front, write_atomic, ChannelErrors, Measured};
use plotters::prelude::*;
use std::path::Path;

/// Percent with three decimals.
pub fn pct(e: f64) -> String {
    format!("{:.3}", 100.0 * e)
}

/// Bytes as MB (10⁶) with two decimals.
pub fn mb(bytes: u64) -> String {
    format!("{:.2}", bytes as f64 / 1e6)
}

fn secs(s: Option<f64>) -> String {
    s.map_or("—".into(), |s| format!("{s:.2}"))
}

/// The non-default encoding switches of a configuration, e.g. "**no shadow model**; ".
fn encoding_note(o: &crate::BakeOptions) -> String {
    let mut note = String::new();
    if !o.encoding.shadow_model {
        note += "**no shadow model**; ";
    }
    if !o.encoding.geometric_sun {
        note += "**linear sun blend**; ";
    }
    if !o.encoding.sun_model {
        note += "**no sun model**; ";
    }
    if o.nested_sun {
        note += "**nested sun integral** (CPU); ";
    }
    note
}

/// The encoding column of `sweep.csv`: "default", or the switches that differ joined by '+'.
pub fn encoding_name(o: &crate::BakeOptions) -> String {
    let mut parts = Vec::new();
    if !o.encoding.shadow_model {
        parts.push("no-shadow-model");
    }
    if !o.encoding.geometric_sun {
        parts.push("linear-sun-blend");
    }
    if !o.encoding.sun_model {
        parts.push("no-sun-model");
    }
    if o.nested_sun {
        parts.push("nested-sun");
    }
    if parts.is_empty() { "default".into() } else { parts.join("+") }
}

/// Sizes, precision and sample counts of a configuration in one short string.
pub fn describe_options(o: &crate::BakeOptions) -> String {
    let s = &o.sizes;
    format!(
        "{}{}od {}×{}; ν{} μs{} μ{} r{}; {}; samples {}/{}/{}",
        if o.domain.parameterization == skylut::mapping::Parameterization::Linear { "**linear mapping**; " } else { "" },
        encoding_note(o),
        s.optical_depth_mu,
        s.optical_depth_r,
        s.inscatter_nu,
        s.inscatter_mu_s,
        s.inscatter_mu,
        s.inscatter_r,
        precision_name(o.precision),
        o.samples.optical_depth,
        o.samples.view,
        o.samples.sun
    )
}

/// The sweep as CSV: one row per configuration, per-channel RMS/p99/max for every group.
pub fn sweep_csv(rows: &[Measured]) -> String {
    let groups = ["sky", "horizon", "sunset", "sunset_horizon", "twilight", "transmittance"];
    let mut header = String::from(
        "name,axis,mapping,encoding,od_mu,od_r,nu,mu_s,mu,r,precision,samples_od,samples_view,samples_sun,table_bytes,file_bytes,bake_gpu_s,bake_cpu_s,cpu_samples_per_s,gpu_frame_ms",
    );
    for g in groups {
        for ch in ["all", "r", "g", "b"] {
            for stat in ["rms", "p99", "max"] {
                header += &format!(",{g}_{ch}_{stat}");
            }
        }
    }
    let mut out = header + "\n";
    for m in rows {
        let o = &m.config.options;
        let s = &o.sizes;
        let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.4}"));
        out += &format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.0},{}",
            m.config.name.replace(',', ";"),
            m.config.axis,
            mapping_name(o.domain.parameterization),
            encoding_name(o),
            s.optical_depth_mu,
            s.optical_depth_r,
            s.inscatter_nu,
            s.inscatter_mu_s,
            s.inscatter_mu,
            s.inscatter_r,
            precision_name(o.precision),
            o.samples.optical_depth,
            o.samples.view,
            o.samples.sun,
            m.table_bytes,
            m.file_bytes,
            opt(m.bake_gpu_s),
            opt(m.bake_cpu_s),
            m.cpu_samples_per_s,
            opt(m.gpu_frame_ms)
        );
        let e = &m.errors;
        for g in [&e.sky, &e.horizon, &e.sunset, &e.sunset_horizon, &e.twilight, &e.transmittance] {
            for stats in std::iter::once(&g.all).chain(&g.channels) {
                out += &format!(",{:.6e},{:.6e},{:.6e}", stats.rms, stats.p99, stats.max);
            }
        }
        out += "\n";
    }
    out
}

/// The main table of ACCURACY.md: cost and pooled errors per configuration.
pub fn sweep_table(rows: &[Measured]) -> String {
    let mut out = String::from(
        "| config | what | table MB | file MB | bake GPU s | bake CPU s | CPU Msamples/s | GPU ms/frame | day RMS % | day p99 % | day max % | day horizon p99 % | sunset RMS % | sunset p99 % | sunset max % | sunset horizon p99 % | twilight RMS % | twilight p99 % | T max % |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for m in rows {
        let e = &m.errors;
        out += &format!(
            "| {} | {} | {} | {} | {} | {} | {:.2} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            if m.config.axis == "default" { format!("**{}**", m.config.name) } else { m.config.name.clone() },
            describe_options(&m.config.options),
            mb(m.table_bytes),
            mb(m.file_bytes),
            secs(m.bake_gpu_s),
            secs(m.bake_cpu_s),
            m.cpu_samples_per_s / 1e6,
            m.gpu_frame_ms.map_or("—".into(), |t| format!("{t:.1}")),
            pct(e.sky.all.rms),
            pct(e.sky.all.p99),
            pct(e.sky.all.max),
            pct(e.horizon.all.p99),
            pct(e.sunset.all.rms),
            pct(e.sunset.all.p99),
            pct(e.sunset.all.max),
            pct(e.sunset_horizon.all.p99),
            pct(e.twilight.all.rms),
            pct(e.twilight.all.p99),
            pct(e.transmittance.all.max),
        );
    }
    out
}

/// Per-channel RMS / p99 / max (%) of every group, one row per configuration.
pub fn channel_table(rows: &[Measured]) -> String {
    let mut out = String::from("| config | group | R RMS / p99 / max % | G RMS / p99 / max % | B RMS / p99 / max % |\n|---|---|---|---|---|\n");
    for m in rows {
        let e = &m.errors;
        for (name, g) in [
            ("day", &e.sky),
            ("day horizon", &e.horizon),
            ("sunset", &e.sunset),
            ("sunset horizon", &e.sunset_horizon),
            ("twilight", &e.twilight),
            ("transmittance", &e.transmittance),
        ] {
            out += &format!("| {} | {name} |{}\n", m.config.name, channel_cells(g));
        }
    }
    out
}

fn channel_cells(g: &ChannelErrors) -> String {
    g.channels.iter().map(|s| format!(" {} / {} / {} |", pct(s.rms), pct(s.p99), pct(s.max))).collect()
}

/// Registers a sans-serif TrueType font for the plots' text (plotters draws text with
/// ab_glyph and has no font of its own). `SKYLUT_PLOT_FONT` may name one; otherwise the
/// usual DejaVu / Liberation locations are tried.
pub fn register_plot_font() -> Result<(), String> {
    let mut candidates: Vec<String> = std::env::var("SKYLUT_PLOT_FONT").into_iter().collect();
    candidates.extend(
        [
            "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
            "/usr/share/fonts/TTF/DejaVuSans.ttf",
            "/usr/share/fonts/dejavu/DejaVuSans.ttf",
            "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
        ]
        .map(String::from),
    );
    for path in &candidates {
        if let Ok(bytes) = std::fs::read(path) {
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            return plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
                .map_err(|_| format!("{path}: not a usable TrueType font"));
        }
    }
    Err(format!(
        "no font for the plots: tried {} (install fonts-dejavu-core or set SKYLUT_PLOT_FONT to a .ttf)",
        candidates.join(", ")
    ))
}

/// One point of a scatter plot.
pub struct PlotPoint {
    pub label: String,
    pub x: f64,
    pub y: f64,
    pub highlight: bool,
}

/// A log–log scatter of `points` with the Pareto front (lower-left envelope) drawn as a line,
/// front points ringed and the highlighted (default) point in red, written as a PNG.
pub fn pareto_plot(path: &Path, title: &str, x_desc: &str, y_desc: &str, points: &[PlotPoint]) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("plot {}: {e}", path.display());
    let finite: Vec<&PlotPoint> = points.iter().filter(|p| p.x > 0.0 && p.y > 0.0 && p.x.is_finite() && p.y.is_finite()).collect();
    if finite.is_empty() {
        return Err(err(&"no positive points to plot"));
    }
    let (x0, x1) = finite.iter().fold((f64::MAX, 0.0f64), |(a, b), p| (a.min(p.x), b.max(p.x)));
    let (y0, y1) = finite.iter().fold((f64::MAX, 0.0f64), |(a, b), p| (a.min(p.y), b.max(p.y)));
    let front = pareto_front(&finite.iter().map(|p| (p.x, p.y)).collect::<Vec<_>>());
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|e| err(&e))?;
    }
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, (960, 640)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d((x0 / 1.5..x1 * 1.5).log_scale(), (y0 / 1.5..y1 * 1.5).log_scale())
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| err(&e))?;
        chart
            .draw_series(LineSeries::new(front.iter().map(|&i| (finite[i].x, finite[i].y)), ShapeStyle::from(&GREEN).stroke_width(2)))
            .map_err(|e| err(&e))?
            .label("Pareto front")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GREEN.stroke_width(2)));
        chart
            .draw_series(front.iter().map(|&i| Circle::new((finite[i].x, finite[i].y), 8, GREEN.stroke_width(2))))
            .map_err(|e| err(&e))?;
        chart
            .draw_series(finite.iter().filter(|p| !p.highlight).map(|p| Circle::new((p.x, p.y), 4, BLUE.filled())))
            .map_err(|e| err(&e))?
            .label("configuration")
            .legend(|(x, y)| Circle::new((x + 10, y), 4, BLUE.filled()));
        chart
            .draw_series(finite.iter().filter(|p| p.highlight).map(|p| Circle::new((p.x, p.y), 6, RED.filled())))
            .map_err(|e| err(&e))?
            .label("default")
            .legend(|(x, y)| Circle::new((x + 10, y), 6, RED.filled()));
        chart
            .draw_series(finite.iter().map(|p| Text::new(p.label.clone(), (p.x, p.y), ("sans-serif", 13).into_font())))
            .map_err(|e| err(&e))?;
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| err(&e))
}

/// Writes `text` atomically, mapping the error to a message naming the path.
pub fn write_text(path: &Path, text: &str) -> Result<(), String> {
    write_atomic(path, text.as_bytes()).map_err(|e| format!("writing {}: {e}", path.display()))
}

/// `half` or `float`.
pub fn precision_name(p: skylut::Precision) -> &'static str {
    match p {
        skylut::Precision::Half => "half",
        skylut::Precision::Float => "float",
    }
}

/// The sky-radiance RMS target a "just right" configuration meets: 1 %, about the
/// just-noticeable luminance step of a tone-mapped sky.
pub const SKY_RMS_TARGET: f64 = 0.01;

fn find<'a>(rows: &'a [Measured], name: &str) -> Option<&'a Measured> {
    rows.iter().find(|m| m.config.name == name)
}

/// The generated summary: what the defaults cost, how wrong they are, where the errors
/// concentrate, and what to change — every number read off `results`.
pub fn summary(results: &crate::eval::EvalResults) -> String {
    let rows = &results.rows;
    let Some(d) = find(rows, "default") else { return "No default configuration was measured.\n".into() };
    let e = &d.errors;
    let mut out = String::new();
    out += &format!(
        "- **Cost of the defaults** ({}): {} MB of tables ({} MB as EXR files); bake {} s on the GPU ({}) and {} s on the CPU ({} threads); {:.2} M CPU samples per second on one thread; {} ms per 1920×1080 sky frame on that GPU.\n",
        describe_options(&d.config.options),
        mb(d.table_bytes),
        mb(d.file_bytes),
        secs(d.bake_gpu_s),
        results.adapter.as_deref().unwrap_or("none"),
        secs(d.bake_cpu_s),
        results.cpu_threads,
        d.cpu_samples_per_s / 1e6,
        d.gpu_frame_ms.map_or("—".into(), |t| format!("{t:.1}")),
    );
    out += &format!(
        "- **How wrong, by day** (sun zenith ≤ 80°, all view directions, {} channel values): sky radiance RMS {} %, p99 {} %, max {} %; within ±1° of the horizon RMS {} %, p99 {} %; view-ray transmittance max {} %.\n",
        e.sky.all.count,
        pct(e.sky.all.rms),
        pct(e.sky.all.p99),
        pct(e.sky.all.max),
        pct(e.horizon.all.rms),
        pct(e.horizon.all.p99),
        pct(e.transmittance.all.max),
    );
    out += &format!(
        "- **Sunset** (sun zenith 80–90°, {} channel values): RMS {} %, p99 {} %, max {} %; within ±1° of the horizon RMS {} %, p99 {} %, max {} %.\n",
        e.sunset.all.count,
        pct(e.sunset.all.rms),
        pct(e.sunset.all.p99),
        pct(e.sunset.all.max),
        pct(e.sunset_horizon.all.rms),
        pct(e.sunset_horizon.all.p99),
        pct(e.sunset_horizon.all.max),
    );
    let twilight_verdict = if e.twilight.all.rms > 0.05 {
        "**not accurate yet**: the errors concentrate where the viewer is within about a degree of its own terminator and on rays grazing the limb, where the radiance turns on and off within one texel of the sun and view axes; use the tables in twilight for a plausible glow, or bake more texels (see the curve in the sweep)"
    } else {
        "usable"
    };
    out += &format!(
        "- **Twilight** (sun zenith 90–102°, reference ≥ 10⁻⁶): RMS {} %, p99 {} % — {twilight_verdict}.\n",
        pct(e.twilight.all.rms),
        pct(e.twilight.all.p99)
    );
    let worst_channel = (0..3).max_by(|&a, &b| e.sky.channels[a].rms.total_cmp(&e.sky.channels[b].rms)).unwrap_or(0);
    out += &format!(
        "- **Where the errors concentrate**: twilight first, then sunset, then the day horizon band ({:.1}× the day sky's RMS); by channel the largest day RMS is {} ({} %).\n",
        e.horizon.all.rms / e.sky.all.rms.max(1e-12),
        ["red (680 nm)", "green (550 nm)", "blue (440 nm)"][worst_channel],
        pct(e.sky.channels[worst_channel].rms),
    );
    // More accuracy: the single-axis change that buys the most day error per extra byte.
    let mut gains: Vec<(&Measured, f64)> = rows
        .iter()
        .filter(|m| {
            m.config.axis != "default"
                && m.config.axis != "combined"
                && m.table_bytes > d.table_bytes
                && m.errors.sky.all.rms < 0.95 * e.sky.all.rms
        })
        .map(|m| {
            let extra = (m.table_bytes as f64 - d.table_bytes as f64).max(1.0);
            (m, (e.sky.all.rms - m.errors.sky.all.rms) / extra)
        })
        .collect();
    gains.sort_by(|a, b| b.1.total_cmp(&a.1));
    if let Some((best, _)) = gains.first() {
        out += &format!(
            "- **For more accuracy**: the best single change per byte is `{}` (sky RMS {} → {} %, twilight RMS {} → {} %, {} → {} MB).",
            best.config.name,
            pct(e.sky.all.rms),
            pct(best.errors.sky.all.rms),
            pct(e.twilight.all.rms),
            pct(best.errors.twilight.all.rms),
            mb(d.table_bytes),
            mb(best.table_bytes)
        );
        if let Some((second, _)) = gains.get(1) {
            out += &format!(" Next: `{}` (sky RMS {} %, {} MB).", second.config.name, pct(second.errors.sky.all.rms), mb(second.table_bytes));
        }
        out += "\n";
    }
    let cheapest = rows
        .iter()
        .filter(|m| m.errors.sky.all.rms <= SKY_RMS_TARGET)
        .min_by_key(|m| m.table_bytes);
    if let Some(c) = cheapest {
        out += &format!(
            "- **For less memory and a faster bake**: the smallest configuration measured that keeps the day RMS within {} % is `{}` ({} MB, sky RMS {} %, horizon p99 {} %, bake {} s GPU); the runtime's cost per pixel hardly depends on the table size ({} ms per frame there vs {} ms). Scene profiles (below) shrink the tables further by dropping what a scene never looks up.\n",
            pct(SKY_RMS_TARGET),
            c.config.name,
            mb(c.table_bytes),
            pct(c.errors.sky.all.rms),
            pct(c.errors.horizon.all.p99),
            secs(c.bake_gpu_s),
            c.gpu_frame_ms.map_or("—".into(), |t| format!("{t:.1}")),
            d.gpu_frame_ms.map_or("—".into(), |t| format!("{t:.1}")),
        );
    }
    // Transmittance comes from the optical-depth table alone.
    if let Some(od) = rows
        .iter()
        .filter(|m| m.config.axis == "optical_depth" && m.table_bytes > d.table_bytes)
        .min_by(|a, b| a.errors.transmittance.all.rms.total_cmp(&b.errors.transmittance.all.rms))
    {
        out += &format!(
            "- **Transmittance** depends on the optical-depth table alone: `{}` takes the view-ray transmittance RMS from {} % to {} % (max {} → {} %) for {} → {} MB.\n",
            od.config.name,
            pct(e.transmittance.all.rms),
            pct(od.errors.transmittance.all.rms),
            pct(e.transmittance.all.max),
            pct(od.errors.transmittance.all.max),
            mb(d.table_bytes),
            mb(od.table_bytes)
        );
    }
    // Sample counts cost bake time only.
    if let Some(few) = rows
        .iter()
        .filter(|m| m.config.axis == "samples")
        .min_by(|a, b| a.config.options.samples.view.cmp(&b.config.options.samples.view))
    {
        if let (Some(t_few), Some(t_d)) = (few.bake_gpu_s.or(few.bake_cpu_s), d.bake_gpu_s.or(d.bake_cpu_s)) {
            out += &format!(
                "- **Bake sample counts** cost bake time only: `{}` bakes {:.1}× faster with day sky RMS {} % (vs {} %) and twilight RMS {} % (vs {} %).\n",
                few.config.name,
                t_d / t_few.max(1e-9),
                pct(few.errors.sky.all.rms),
                pct(e.sky.all.rms),
                pct(few.errors.twilight.all.rms),
                pct(e.twilight.all.rms)
            );
        }
    }
    if let Some(f) = find(rows, "float") {
        out += &format!(
            "- **Half vs float**: float storage changes the day RMS from {} % to {} % for {:.1}× the bytes: half (with its power-of-two storage scale) is not the limit.\n",
            pct(e.sky.all.rms),
            pct(f.errors.sky.all.rms),
            f.table_bytes as f64 / d.table_bytes as f64
        );
    }
    out
}

/// The aerial-perspective table of ACCURACY.md.
pub fn aerial_table(rows: &[crate::eval::AerialRow]) -> String {
    let mut out = String::from("| mode | S (m) | T RMS % | T max % | L RMS % | L p99 % | L max % | CPU ns/call |\n|---|---|---|---|---|---|---|---|\n");
    for r in rows {
        out += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.0} |\n",
            r.mode.name(),
            r.distance_m,
            pct(r.transmittance.rms),
            pct(r.transmittance.max),
            pct(r.inscatter.rms),
            pct(r.inscatter.p99),
            pct(r.inscatter.max),
            r.cpu_ns_per_call
        );
    }
    out
}

/// Writes everything of one eval run under `out`: `ACCURACY.md`, `accuracy/sweep.csv`,
/// `accuracy/aerial.csv` and the two plots. Returns the paths written.
pub fn write_all(out: &Path, results: &crate::eval::EvalResults, extra_sections: &str) -> Result<Vec<std::path::PathBuf>, String> {
    register_plot_font()?;
    let data = out.join("accuracy");
    let rows = &results.rows;
    let bake_time = |m: &Measured| m.bake_gpu_s.or(m.bake_cpu_s).unwrap_or(0.0);
    let backend = if rows.iter().all(|m| m.bake_gpu_s.is_some()) { "GPU" } else { "CPU" };
    let mut plots = Vec::new();
    let groups: [(&str, &str, fn(&Measured) -> f64); 3] = [
        ("", "Day sky", |m| m.errors.sky.all.rms),
        ("sunset_", "Sunset", |m| m.errors.sunset.all.rms),
        ("twilight_", "Twilight", |m| m.errors.twilight.all.rms),
    ];
    for (prefix, title, error) in groups {
        let point = |m: &Measured, x: f64| PlotPoint { label: m.config.name.clone(), x, y: 100.0 * error(m), highlight: m.config.axis == "default" };
        let time_plot = data.join(format!("{prefix}error_vs_bake_time.png"));
        let bytes_plot = data.join(format!("{prefix}error_vs_bytes.png"));
        pareto_plot(
            &time_plot,
            &format!("{title} radiance RMS error vs bake time"),
            &format!("{backend} bake time (s)"),
            &format!("{} radiance RMS error (%)", title.to_lowercase()),
            &rows.iter().map(|m| point(m, bake_time(m))).collect::<Vec<_>>(),
        )?;
        pareto_plot(
            &bytes_plot,
            &format!("{title} radiance RMS error vs table bytes"),
            "table bytes (MB)",
            &format!("{} radiance RMS error (%)", title.to_lowercase()),
            &rows.iter().map(|m| point(m, m.table_bytes as f64 / 1e6)).collect::<Vec<_>>(),
        )?;
        plots.extend([time_plot, bytes_plot]);
    }
    let sweep = data.join("sweep.csv");
    write_text(&sweep, &sweep_csv(rows))?;
    let aerial = data.join("aerial.csv");
    let mut aerial_csv = String::from("mode,distance_m,t_rms,t_max,l_rms,l_p99,l_max,cpu_ns_per_call\n");
    for r in &results.aerial {
        aerial_csv += &format!(
            "{},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.1}\n",
            r.mode.name(),
            r.distance_m,
            r.transmittance.rms,
            r.transmittance.max,
            r.inscatter.rms,
            r.inscatter.p99,
            r.inscatter.max,
            r.cpu_ns_per_call
        );
    }
    write_text(&aerial, &aerial_csv)?;
    let md = out.join("ACCURACY.md");
    write_text(&md, &accuracy_md(results, extra_sections))?;
    let mut written = vec![md, sweep, aerial];
    written.extend(plots);
    Ok(written)
}

/// The text of ACCURACY.md.
pub fn accuracy_md(results: &crate::eval::EvalResults, extra_sections: &str) -> String {
    let rows = &results.rows;
    let mut md = String::from("# Accuracy and cost of skylut's tables\n\n");
    md += &format!(
        "<!-- Generated by `skylut eval` — do not edit by hand; rerun `cargo run --release -p skylut-baker -- eval --out docs`. -->\n\n_Generated by `skylut eval` on {}; GPU: {}; CPU bake on {} threads; {} queries{}._\n\n",
        results.date,
        results.adapter.as_deref().unwrap_or("none"),
        results.cpu_threads,
        results.queries,
        if results.quick { " — QUICK RUN: small tables, not the study" } else { "" }
    );
    md += "## Summary\n\n";
    md += &summary(results);
    md += &results.multiple_summary;
    md += "\n## How it is measured\n\n";
    md += &format!(
        "Each configuration is baked (on every backend asked for; errors come from the GPU bake when there is one) and compared with the float64 reference integrator (`skylut_baker::reference`, at `Samples::REFERENCE`, converged to < 10⁻⁶ relative) over a fixed query set of {} queries: {} of the standard set (`skylut_baker::accuracy::standard_queries`, a fixed-seed SplitMix64 generator: viewer heights half at the levels 0, 10, 100, 1 000, 3 000, 10 000, 20 000, 50 000 and 99 000 m and half uniform in 0–100 km; view zeniths 30 % within ±1° of the local horizon and the rest uniform over 0–180° (up to the nadir); sun zeniths uniform over 0–102°; view–sun azimuths uniform over 0–180°, which by symmetry covers every azimuth), then {} of the dense low-sun set (`skylut_baker::accuracy::low_sun_queries`: sun zeniths uniform over 80–102°, a third of the views within ±1° of the horizon, heights half at the same levels with the ground twice as likely and half uniform in 0–100 km). The queries and their reference answers are in `accuracy/reference.csv`, so a bake of your own can be checked against them.\n\n",
        results.queries,
        crate::eval::STANDARD_QUERIES.min(results.queries),
        results.queries.saturating_sub(crate::eval::STANDARD_QUERIES)
    );
    md += &format!(
        "Errors are relative, |table − reference| / reference, per channel (R, G, B at 680, 550, 440 nm), as RMS, 99th percentile and maximum, for these groups, each on its own: **day** — sky radiance (single scattering, phase applied, sun disk excluded) with the sun zenith ≤ 80°, every view direction; **day horizon** — those views within ±1° of the horizon; **sunset** — sun zenith 80–90°; **sunset horizon** — those within ±1° of the horizon; **twilight** — sun zenith 90–102°, where the reference radiance is ≥ {:e} W m⁻² sr⁻¹ nm⁻¹; **T** — the view ray's transmittance (to the ground or the top of the atmosphere) where the reference is ≥ {:e}.\n\n",
        crate::eval::TWILIGHT_FLOOR,
        crate::eval::TRANSMITTANCE_FLOOR
    );
    md += "Costs: **table MB** — the tables as stored (optical depth 4 float channels; inscatter Rayleigh + Mie RGB, 2 or 4 bytes each; the GPU runtime uploads them as rgba32float, 16 bytes per texel); **file MB** — the two ZIP-compressed EXR files; **bake s** — wall time of the whole bake (both passes, upload and readback) per backend (GPU: the faster of two bakes, the first also building the pipelines); **CPU Msamples/s** — `Luts::sample` calls per second on one thread over the query set; **GPU ms/frame** — median time of a 1920×1080 perspective sky frame (`SkyRenderer`, rgba16float target, submit to completion) on the adapter. Timings on a machine shared with other work vary by ±10–20 %: compare ratios within one run, not across runs.\n\n";
    md += "Against another method: Bruneton 2017's single-scattering tables (his first order, re-implemented in `skylut_baker::bruneton`, his sizes, mapping, quadrature and half storage) on these same queries and groups, with their bake time next to ours on the same device: `cargo bench -p skylut-baker --bench bake -- bruneton`, results in BENCHMARKS.md (\"Against Bruneton 2017's first order\").\n\n";
    md += "## The sweep\n\nOne axis at a time around the default (`nu`, `mu_s`, `mu`, `r` are the inscatter axes ν, μs, μ, r; `od` the optical-depth table; `samples` the bake's optical-depth Simpson intervals / Gauss–Legendre nodes per view-ray piece / sun-ray intervals of the nested bake; `encoding` the low-sun ideas switched off one at a time — `no-shadow-model` normalizes by the ray-only model, `linear-sun-blend` interpolates the sun axis linearly, `no-sun-model` leaves the model's sunlight unattenuated along the ray (the encoding of format versions 2 and 3), `v1-like` does all three (the encoding of format version 1 on the new bake), `nested-sun` integrates every node's sun ray instead of reading the optical-depth table, CPU only), then combined sizes.\n\n";
    md += &sweep_table(rows);
    md += "\n![day error vs bake time](accuracy/error_vs_bake_time.png)\n\n![day error vs bytes](accuracy/error_vs_bytes.png)\n\n";
    md += "![sunset error vs bake time](accuracy/sunset_error_vs_bake_time.png)\n\n![sunset error vs bytes](accuracy/sunset_error_vs_bytes.png)\n\n";
    md += "![twilight error vs bake time](accuracy/twilight_error_vs_bake_time.png)\n\n![twilight error vs bytes](accuracy/twilight_error_vs_bytes.png)\n\n";
    md += "The green line joins the Pareto front (no other configuration is both cheaper and more accurate); the red point is the default. Data: `accuracy/sweep.csv`.\n\n";
    md += "### Per channel\n\n";
    md += &channel_table(rows);
    md += "\n## Aerial perspective modes\n\nWith the default tables, each mode of `skylut::aerial_perspective` against the reference's segment integral over 1 134 segments (heights 10 m, 2 km, 10 km × view zeniths 0°, 60°, 85°, 89.5°, 90°, 90.5°, 95° × sun zeniths 20°, 60°, 85° × azimuths 0°, 90°, 180°) per distance S; T is the segment's transmittance, L its inscattered radiance. `docs/AERIAL.md` explains the modes. Data: `accuracy/aerial.csv`.\n\n";
    md += &aerial_table(&results.aerial);
    md += "\n";
    md += extra_sections;
    md += &defaults_section(rows);
    md
}

/// Why the defaults are what they are, read off the sweep.
pub fn defaults_section(rows: &[Measured]) -> String {
    let Some(d) = find(rows, "default") else { return String::new() };
    let points: Vec<(f64, f64)> = rows.iter().map(|m| (m.table_bytes as f64, m.errors.sky.all.rms)).collect();
    let front = pareto_front(&points);
    let on_front = front.iter().any(|&i| rows[i].config.axis == "default");
    let mut md = String::from("## Choosing the defaults\n\n");
    md += &format!(
        "The default (`{}`) is the configuration the runtime embeds and `skylut bake` uses without `--sizes`. Criteria: day sky RMS well inside the 1 % target (a third of it, leaving room for the horizon band and the aerial-perspective difference of two lookups), no axis where one more step buys a large gain cheaply, and the whole set under 4 MiB so it can be embedded. In this run it is {} the bytes Pareto front.\n\n",
        describe_options(&d.config.options),
        if on_front { "on" } else { "**not** on" }
    );
    let dominating: Vec<&Measured> = rows
        .iter()
        .filter(|m| m.config.axis != "default" && m.table_bytes <= d.table_bytes && m.errors.sky.all.rms <= d.errors.sky.all.rms)
        .collect();
    for m in &dominating {
        md += &format!(
            "`{}` is at most as large ({} vs {} MB) with day sky RMS {} % vs {} %, but its view-ray transmittance RMS is {} % vs {} % and its twilight RMS {} % vs {} %. ",
            m.config.name,
            mb(m.table_bytes),
            mb(d.table_bytes),
            pct(m.errors.sky.all.rms),
            pct(d.errors.sky.all.rms),
            pct(m.errors.transmittance.all.rms),
            pct(d.errors.transmittance.all.rms),
            pct(m.errors.twilight.all.rms),
            pct(d.errors.twilight.all.rms)
        );
    }
    if !dominating.is_empty() {
        md += "\n\n";
    }
    md += "Per axis, one step down / the default / one step up (day sky RMS %, twilight RMS %, table MB):\n\n| axis | smaller | default | larger |\n|---|---|---|---|\n";
    let mut axes: Vec<&str> = rows.iter().map(|m| m.config.axis).filter(|a| *a != "default" && *a != "combined").collect();
    axes.dedup();
    let cell = |m: &Measured| format!("`{}`: {} / {} / {}", m.config.name, pct(m.errors.sky.all.rms), pct(m.errors.twilight.all.rms), mb(m.table_bytes));
    for axis in axes {
        let of_axis: Vec<&Measured> = rows.iter().filter(|m| m.config.axis == axis).collect();
        let smaller: Vec<String> = of_axis.iter().filter(|m| m.table_bytes < d.table_bytes || (m.table_bytes == d.table_bytes && m.config.name.contains("128/"))).map(|m| cell(m)).collect();
        let larger: Vec<String> = of_axis.iter().filter(|m| !(m.table_bytes < d.table_bytes || (m.table_bytes == d.table_bytes && m.config.name.contains("128/")))).map(|m| cell(m)).collect();
        md += &format!("| {axis} | {} | {} | {} |\n", smaller.join("<br>"), cell(d), larger.join("<br>"));
    }
    md += "\n";
    md
}

/// One profile's row of ACCURACY.md.
pub struct ProfileRow {
    pub plan: crate::profile::Plan,
    pub verified: crate::profile::Verified,
}

/// The scene-profile section: what each profile baked, its bytes and bake time against the
/// full default set, and the error it achieved over its own domain.
pub fn profile_section(rows: &[ProfileRow], full: Option<&Measured>) -> String {
    let mut md = String::from(
        "## Scene profiles\n\n`skylut bake --profile NAME` (built-ins `ground`, `flight`, `orbit`, or a TOML file; `--day-only`, `--no-mie`, `--no-ozone`, `--no-aerial`, `--target` adjust them) bakes only what a scene uses: effects it does not show are switched off and their tables skipped (no Mie: no Mie table, and the GPU pipelines are built without the Mie path), the inscatter table covers only the viewer heights it has (plus the scene points that table-based aerial perspective looks up), a day-only scene gets no twilight rows, and the sizes are the smallest the error model (fitted to the sweep above, `skylut_baker::profile::ErrorModel`) predicts to meet the target with a 20 % margin. Each plan below was then baked and measured against the reference over the standard queries inside its domain (viewer heights ≤ its highest viewer; sun zenith ≤ 90° if day-only).\n\n",
    );
    md += "| profile | sizes ν×μs×μ×r | table heights | sun to | aerial mode | table MB | vs full | bake GPU s | bake CPU s | vs full (GPU) | queries | predicted sky RMS % | sky RMS % | sky p99 % | horizon p99 % | twilight RMS % |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for r in rows {
        let p = &r.plan;
        let s = &p.options.sizes;
        let v = &r.verified;
        let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) if b > 0.0 => format!("{:.2}×", a / b),
            _ => "—".into(),
        };
        md += &format!(
            "| {} | {}×{}×{}×{} | {} | {:.2}° | {} | {} | {:.3}× | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            p.profile.name,
            s.inscatter_nu,
            s.inscatter_mu_s,
            s.inscatter_mu,
            s.inscatter_r,
            p.options.domain.max_view_height.map_or("all".into(), |h| format!("0–{:.0} m", h)),
            p.atmosphere.max_sun_zenith_deg,
            p.aerial_mode.map_or("none", |m| m.name()),
            mb(p.bytes),
            p.bytes as f64 / p.full_bytes as f64,
            secs(v.bake_gpu_s),
            secs(v.bake_cpu_s),
            ratio(v.bake_gpu_s, full.and_then(|f| f.bake_gpu_s)),
            v.queries,
            pct(p.predicted_sky_rms),
            pct(v.errors.sky.all.rms),
            pct(v.errors.sky.all.p99),
            pct(v.errors.horizon.all.p99),
            if p.profile.twilight { pct(v.errors.twilight.all.rms) } else { "—".into() },
        );
    }
    md += "\nWhy each plan is what it is:\n\n";
    for r in rows {
        md += &format!("- `{}`: {}.\n", r.plan.profile.name, r.plan.reasons.join("; "));
    }
    md += "\n";
    md
}

/// `horizon-aware` or `linear`.
pub fn mapping_name(p: skylut::mapping::Parameterization) -> &'static str {
    match p {
        skylut::mapping::Parameterization::HorizonAware => "horizon-aware",
        skylut::mapping::Parameterization::Linear => "linear",
    }
}
