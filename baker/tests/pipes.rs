//! Closed pipes: a command whose reader goes away (`skylut info DIR | head -1`) ends quietly
//! with success, as Unix tools do, instead of panicking on "Broken pipe".

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Command, Stdio};

const SMALL: &str = "od_mu=16,od_r=8,nu=2,mu_s=4,mu=8,r=4";
/// Small multiple-scattering tables too (the default ones dominate a small bake).
const SMALL_MULTIPLE: &str = "nu=2,mu_s=4,mu=8,r=4,irradiance_mu_s=8,irradiance_r=4,directions=4";
const FEW_SAMPLES: &str = "optical_depth=32,view=8,sun=8";

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skylut-pipes-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn luts() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/../runtime/luts/earth").to_string()
}

/// Runs `skylut args` with its stdout a pipe that is closed after `lines_read` lines, and checks
/// it exits with success and says nothing about the pipe on stderr.
fn closed_after(args: &[&str], lines_read: usize) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_skylut"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run skylut");
    let stdout = child.stdout.take().unwrap();
    let mut got = Vec::new();
    for line in BufReader::new(stdout).lines().take(lines_read) {
        got.push(line.unwrap());
    }
    // The reader (and with it the pipe's only read end) is dropped here.
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "skylut {args:?} | head -{lines_read}: {:?}\n{stderr}", out.status);
    assert!(!stderr.contains("panicked") && !stderr.contains("Broken pipe"), "skylut {args:?}: {stderr}");
    assert_eq!(got.len(), lines_read, "skylut {args:?} printed fewer lines than read");
}

#[test]
fn info_and_sun_end_quietly() {
    for lines in [0, 1] {
        closed_after(&["info", &luts()], lines);
        closed_after(&["sun", "--time", "2024-06-21T12:00:00Z", "--lat", "45", "--lon", "7"], lines);
    }
}

#[test]
fn verify_ends_quietly() {
    let csv = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/accuracy/reference.csv");
    for lines in [0, 1] {
        closed_after(&["verify", &luts(), "--against", csv], lines);
    }
}

#[test]
fn eval_ends_quietly() {
    let dir = temp("eval");
    // A small quick run (60 + 30 reference queries on the CPU, seconds) whose "wrote" lines
    // meet a closed pipe; the report is still written.
    closed_after(&["eval", "--quick", "--queries", "60", "--backends", "cpu", "--out", dir.to_str().unwrap()], 1);
    assert!(dir.join("ACCURACY.md").exists());
}

#[test]
fn sample_ends_quietly_on_a_long_output() {
    let dir = temp("sample");
    let queries = dir.join("q.csv");
    // Far more than a pipe buffer (64 KiB) of answers, so the writer meets the closed pipe
    // whether or not it started before the reader closed it.
    let rows: String = (0..20_000).map(|i| format!("{},{},{},{}\n", i % 5000, i % 180, (i * 7) % 100, i % 360)).collect();
    std::fs::write(&queries, rows).unwrap();
    for lines in [0, 1, 100] {
        closed_after(&["sample", "--luts", &luts(), "--queries", queries.to_str().unwrap()], lines);
    }
}

#[test]
fn bake_finishes_its_tables_after_the_pipe_closes() {
    let dir = temp("bake");
    let out = dir.join("set");
    closed_after(
        &["bake", "--preset", "earth", "--backend", "cpu", "--sizes", SMALL, "--multiple-sizes", SMALL_MULTIPLE, "--samples", FEW_SAMPLES, "--out", out.to_str().unwrap()],
        0,
    );
    skylut::load_luts(&out).expect("the bake wrote a complete set");
}

#[test]
fn head_dash_one_in_a_shell_pipeline_succeeds() {
    // The pipeline as a user types it, with pipefail so skylut's own status counts.
    let bin = env!("CARGO_BIN_EXE_skylut");
    let out = Command::new("bash")
        .arg("-c")
        .arg(format!("set -o pipefail; '{bin}' info '{}' | head -1", luts()))
        .output()
        .expect("run bash");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.is_empty(), "{stderr}");
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("directory: "));
}
