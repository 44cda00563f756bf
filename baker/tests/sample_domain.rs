//! `skylut sample` answers every finite query of the domain — heights from 1 km below the
//! ground to 10⁸ m, zeniths anywhere in [0°, 180°] (the horizon at the viewer's height within
//! 10⁻⁶°, the sun at and beyond the lowest covered angle), any azimuth, distances from 0 to
//! 10¹² m — with finite, non-negative values and T ∈ [0, 1], in one process run per mode; its
//! help documents the clamping; and `skylut bake` prints the half-float storage notice.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SMALL: &str = "od_mu=16,od_r=8,nu=2,mu_s=4,mu=8,r=4";
/// Small multiple-scattering tables too (the default ones dominate a small bake).
const SMALL_MULTIPLE: &str = "nu=2,mu_s=4,mu=8,r=4,irradiance_mu_s=8,irradiance_r=4,directions=4";
const FEW_SAMPLES: &str = "optical_depth=32,view=8,sun=8";

fn skylut(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skylut")).args(args).output().expect("run skylut")
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skylut-domain-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn bake_earth(dir: &Path) {
    let out = skylut(&["bake", "--preset", "earth", "--out", dir.to_str().unwrap(), "--backend", "cpu", "--sizes", SMALL, "--multiple-sizes", SMALL_MULTIPLE, "--samples", FEW_SAMPLES]);
    assert!(out.status.success(), "bake failed: {}", stderr(&out));
}

/// View zenith of the geometric horizon (degrees) at height h above Earth's ground.
fn horizon_zenith_deg(h: f64) -> f64 {
    let bottom = 6_360_000.0f64;
    90.0 + (bottom / (bottom + h.max(0.0))).acos().to_degrees()
}

/// Runs `skylut sample` on `rows` and checks every answer: one output row per query, all six
/// values finite and non-negative, T ≤ 1.
fn check_rows(dir: &Path, rows: &[String], extra: &[&str]) {
    let queries = dir.join("domain.csv");
    let mut csv = String::from("height_m,view_zenith_deg,sun_zenith_deg,azimuth_deg,distance_m\n");
    for row in rows {
        csv.push_str(row);
        csv.push('\n');
    }
    std::fs::write(&queries, csv).unwrap();
    let mut args = vec!["sample", "--luts", dir.to_str().unwrap(), "--queries", queries.to_str().unwrap()];
    args.extend_from_slice(extra);
    let out = skylut(&args);
    assert!(out.status.success(), "{extra:?}: {}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(lines.len(), rows.len(), "{extra:?}: one answer per row");
    for (line, row) in lines.iter().zip(rows) {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), 11, "{line}");
        for (k, field) in fields[5..].iter().enumerate() {
            let v: f64 = field.parse().unwrap_or_else(|_| panic!("{extra:?} row {row}: {field:?} in {line}"));
            assert!(v.is_finite() && v >= 0.0, "{extra:?} row {row}: value {k} = {v} in {line}");
            if k >= 3 {
                assert!(v <= 1.0, "{extra:?} row {row}: T = {v} in {line}");
            }
        }
    }
}

#[test]
fn sample_answers_the_whole_domain() {
    let dir = temp("grid");
    bake_earth(&dir);
    let heights = [-1000.0, -1e-3, 0.0, 1e-3, 1.0, 1000.0, 99_999.0, 100_000.0, 100_001.0, 1e6, 1e8];
    let suns = [0.0, 60.0, 90.0, 95.0, 101.999, 102.0, 102.001, 150.0, 180.0];
    let azimuths = [0.0, 90.0, 180.0, 360.0, -30.0, 1e4];
    let distances = ["", "0", "1e-3", "1e4", "1e12"];
    let mut rows = Vec::new();
    for &h in &heights {
        // Zeniths: straight up/down, horizontal, and the horizon at this height (clamped to
        // the top, where the tables see it) ± 10⁻⁶°.
        let horizon = horizon_zenith_deg(f64::min(h, 100_000.0));
        let mut views = vec![0.0, 45.0, 90.0, 135.0, 180.0];
        views.extend([horizon, horizon - 1e-6, horizon + 1e-6].into_iter().filter(|z| (0.0..=180.0).contains(z)));
        for &view in &views {
            for &sun in &suns {
                for &azimuth in &azimuths {
                    for distance in distances {
                        let mut row = format!("{h},{view},{sun},{azimuth}");
                        if !distance.is_empty() {
                            row.push_str(&format!(",{distance}"));
                        }
                        rows.push(row);
                    }
                }
            }
        }
    }
    for mode in ["lut", "exponential", "paper"] {
        check_rows(&dir, &rows, &["--aerial", mode]);
    }
    // The float64 reference (converged counts, ~0.1 s a row): a corner subset.
    let corners: Vec<String> = rows
        .iter()
        .filter(|r| {
            let f: Vec<f64> = r.split(',').map(|x| x.parse().unwrap()).collect();
            [-1000.0, 0.0, 1e8].contains(&f[0]) && [0.0, 90.0, 180.0].contains(&f[1]) && [0.0, 102.001].contains(&f[2]) && f[3] == 0.0 && f.len() == 4
        })
        .cloned()
        .collect();
    // 3 heights × 3 views × 2 suns, plus the horizon rows that coincide with 90° (at the ground).
    assert!(corners.len() >= 18, "{}", corners.len());
    check_rows(&dir, &corners, &["--reference"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sample_help_documents_the_clamping() {
    let out = skylut(&["sample", "--help"]);
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(help.contains("clamped to [0, top - bottom]"), "{help}");
    assert!(help.contains("below the") && help.contains("above the top"), "{help}");
}

/// An atmosphere whose inscatter no f32 scale fits into half floats (sunlight 10⁻³⁸) is stored
/// as float, and `skylut bake` says so on stderr; `info` reports float.
#[test]
fn bake_prints_the_half_float_notice() {
    let dir = temp("notice");
    let config = dir.join("faint.toml");
    let atmosphere = skylut::Atmosphere { solar_irradiance: [1e-38; 3], ..skylut::Atmosphere::earth() };
    std::fs::write(&config, atmosphere.to_toml_string()).unwrap();
    let luts = dir.join("luts");
    let out = skylut(&[
        "bake", "--config", config.to_str().unwrap(), "--out", luts.to_str().unwrap(), "--backend", "cpu", "--sizes", SMALL, "--multiple-sizes", SMALL_MULTIPLE, "--samples", FEW_SAMPLES,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("stored as float instead"), "{}", stderr(&out));
    let info = skylut(&["info", luts.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&info.stdout).contains("float"), "{}", String::from_utf8_lossy(&info.stdout));
    let _ = std::fs::remove_dir_all(&dir);
}
