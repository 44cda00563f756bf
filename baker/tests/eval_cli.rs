//! `skylut eval --quick` and `skylut bake --profile`: the commands run end to end, write what
//! they say, and refuse bad input naming it.

use std::path::PathBuf;
use std::process::{Command, Output};

fn skylut(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skylut")).args(args).output().expect("run skylut")
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skylut-eval-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// The quick sweep (three small configurations, 60 queries, CPU backend) writes ACCURACY.md
/// with its tables, the CSVs and two PNG plots; a second run reuses the cached reference.
#[test]
fn quick_eval_writes_the_report() {
    let out = temp("quick");
    let dir = out.to_str().unwrap();
    let run = skylut(&["eval", "--quick", "--queries", "60", "--backends", "cpu", "--out", dir]);
    assert!(run.status.success(), "{}", text(&run));
    let md = std::fs::read_to_string(out.join("ACCURACY.md")).unwrap();
    for needle in ["## Summary", "QUICK RUN", "| **default** |", "nu=1", "## Scene profiles", "error_vs_bytes.png", "## Choosing the defaults"] {
        assert!(md.contains(needle), "ACCURACY.md lacks {needle:?}:\n{md}");
    }
    for png in ["error_vs_bake_time.png", "error_vs_bytes.png"] {
        let bytes = std::fs::read(out.join("accuracy").join(png)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() > 5000, "{png}: {} bytes", bytes.len());
    }
    let csv = std::fs::read_to_string(out.join("accuracy/sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    let again = skylut(&["eval", "--quick", "--queries", "60", "--backends", "cpu", "--out", dir]);
    assert!(again.status.success(), "{}", text(&again));
    assert!(!text(&again).contains("reference: 60 queries"), "the cached reference was recomputed: {}", text(&again));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn eval_refuses_bad_arguments() {
    let o = skylut(&["eval", "--queries", "100"]);
    assert!(!o.status.success() && text(&o).contains("--queries 100"), "{}", text(&o));
    let o = skylut(&["eval", "--quick", "--backends", "tpu"]);
    assert!(!o.status.success() && text(&o).contains("tpu"), "{}", text(&o));
}

/// `bake --profile ground` writes the tables and plan.toml, and the tables carry the planned
/// domain; conflicting and bad options are refused.
#[test]
fn bake_with_a_profile() {
    let out = temp("profile");
    let dir = out.to_str().unwrap();
    let run = skylut(&["bake", "--preset", "earth", "--profile", "ground", "--day-only", "--backend", "cpu", "--out", dir]);
    assert!(run.status.success(), "{}", text(&run));
    assert!(text(&run).contains("profile ground+day"), "{}", text(&run));
    let plan = std::fs::read_to_string(out.join("plan.toml")).unwrap();
    assert!(plan.contains("twilight = false") && plan.contains("aerial_mode"), "{plan}");
    let luts = skylut::load_luts(&out).unwrap();
    assert!(luts.atmosphere().max_sun_zenith_deg < 91.0, "{}", luts.atmosphere().max_sun_zenith_deg);
    assert!(luts.domain().max_view_height.is_some_and(|h| h <= 100.0), "{:?}", luts.domain());
    let _ = std::fs::remove_dir_all(&out);

    let o = skylut(&["bake", "--preset", "earth", "--profile", "moon", "--out", dir]);
    assert!(!o.status.success() && text(&o).contains("moon"), "{}", text(&o));
    let o = skylut(&["bake", "--preset", "earth", "--profile", "ground", "--sizes", "nu=2", "--out", dir]);
    assert!(!o.status.success(), "{}", text(&o));
    let o = skylut(&["bake", "--preset", "earth", "--profile", "ground", "--target=-1", "--out", dir]);
    assert!(!o.status.success() && text(&o).contains("target_rms"), "{}", text(&o));
    assert!(!out.join("inscatter.exr").exists(), "a refused bake wrote tables");
}
