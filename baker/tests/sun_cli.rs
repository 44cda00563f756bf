//! `skylut sun`: NREL SPA's published example through the command line, and its input errors.

use std::process::{Command, Output};

fn skylut(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skylut")).args(args).output().expect("run skylut")
}

/// SPA example (NREL/TP-560-34302 A.5): 2003-10-17 12:30:30 at UTC−7, Golden CO.
const SPA_ARGS: [&str; 15] = [
    "sun",
    "--time",
    "2003-10-17T12:30:30-07:00",
    "--lat",
    "39.742476",
    "--lon",
    "-105.1786",
    "--elevation",
    "1830.14",
    "--pressure",
    "820",
    "--temperature",
    "11",
    "--delta-t",
    "67",
];

/// Published to 1e-5°; SPA's uncertainty is ±0.0003°.
const TOL_DEG: f64 = 1e-4;

fn value(text: &str, key: &str) -> Vec<f64> {
    let line = text.lines().find(|l| l.split_whitespace().next() == Some(key)).unwrap_or_else(|| panic!("no {key}: {text}"));
    line.split_whitespace().skip(1).map(|v| v.parse().unwrap_or_else(|_| panic!("{key}: {v:?}"))).collect()
}

#[test]
fn sun_spa_example() {
    let out = skylut(&SPA_ARGS);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.lines().count(), 3, "{text}");
    let zenith = value(&text, "zenith_deg");
    let azimuth = value(&text, "azimuth_deg");
    assert!(zenith.len() == 1 && (zenith[0] - 50.11162).abs() < TOL_DEG, "{text}");
    assert!(azimuth.len() == 1 && (azimuth[0] - 194.34024).abs() < TOL_DEG, "{text}");
    let d = value(&text, "direction_enu");
    assert_eq!(d.len(), 3, "{text}");
    let (z, a) = (50.11162f64.to_radians(), 194.34024f64.to_radians());
    let expected = [z.sin() * a.sin(), z.sin() * a.cos(), z.cos()];
    for (got, want) in d.iter().zip(expected) {
        assert!((got - want).abs() < 2e-6, "{text}");
    }
}

#[test]
fn sun_bad_inputs() {
    let fail = |args: &[&str], needle: &str| {
        let out = skylut(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.starts_with("skylut: error:") && err.contains(needle), "{args:?}: {err}");
    };
    let with = |i: usize, v: &'static str| {
        let mut a = SPA_ARGS.to_vec();
        a[i] = v;
        a
    };
    fail(&with(2, "2003-10-17 19:30:30"), "\"2003-10-17 19:30:30\"");
    fail(&with(2, "2003-10-17T19:30:30"), "--time");
    fail(&with(4, "91"), "--lat 91");
    fail(&with(6, "-180.5"), "--lon -180.5");
    fail(&with(6, "NaN"), "--lon NaN");
    fail(&SPA_ARGS[..11], "--pressure needs --temperature");
}
