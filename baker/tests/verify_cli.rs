//! `skylut verify`: passes on the default set, fails on a perturbed one and on a set baked from
//! another atmosphere than the reference answers; computes, saves and re-reads reference
//! answers; measures the total radiance against path-traced answers (and fails a set without
//! its multiple scattering); names bad arguments.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn skylut(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skylut")).args(args).output().expect("run skylut")
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skylut-verify-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

fn root(path: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(path).to_str().unwrap().to_string()
}

/// The committed reference answers of the Earth preset (2 000 standard queries).
fn earth_csv() -> String {
    root("docs/accuracy/reference.csv")
}

#[test]
fn the_default_set_passes_against_the_committed_reference() {
    let o = skylut(&["verify", &root("runtime/luts/earth"), "--against", &earth_csv()]);
    assert!(o.status.success(), "{}", text(&o));
    let out = text(&o);
    for row in ["day ", "sunset ", "twilight ", "transmittance "] {
        assert!(out.lines().any(|l| l.starts_with(row)), "no {row:?} row:\n{out}");
    }
    assert!(out.contains("all 3 targets met") && !out.contains("Some("), "{out}");
}

/// The committed path-traced answers of the Earth preset (all orders of scattering).
fn earth_path_traced() -> String {
    root("docs/accuracy/path_traced.csv")
}

#[test]
fn the_default_set_passes_against_the_path_traced_answers() {
    let o = skylut(&["verify", &root("runtime/luts/earth"), "--against", &earth_csv(), "--against-path-traced", &earth_path_traced()]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    for row in ["total-day ", "total-sunset ", "total-twilight "] {
        assert!(out.lines().any(|l| l.starts_with(row) && l.ends_with("ok")), "no passing {row:?} row:\n{out}");
    }
    assert!(out.contains("with its multiple scattering") && out.contains("all 6 targets met"), "{out}");
}

#[test]
fn a_set_without_its_multiple_scattering_fails_the_total_targets() {
    let mut luts = skylut::load_luts(Path::new(&root("runtime/luts/earth"))).unwrap();
    luts.set_multiple(None);
    let dir = temp("single-only");
    skylut::save_luts(&dir, &luts).unwrap();
    let o = skylut(&["verify", dir.to_str().unwrap(), "--against", &earth_csv(), "--against-path-traced", &earth_path_traced()]);
    let out = text(&o);
    // The orders ≥ 2 are ~23 % of the sky's light by day (docs/ACCURACY.md): far above the
    // total-day target of 2 %, while the single-scattering groups still pass.
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("single scattering only") && out.contains("total-day rms"), "{out}");
    assert!(out.lines().any(|l| l.starts_with("day ") && l.ends_with("ok")), "{out}");
    assert!(out.lines().any(|l| l.starts_with("total-day ") && l.ends_with("MISSED")), "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_custom_atmosphere_is_path_traced_and_verified_against_its_own_answers() {
    let dir = temp("custom");
    std::fs::create_dir_all(&dir).unwrap();
    let mut atmosphere = skylut::Atmosphere::earth();
    atmosphere.top_radius = atmosphere.bottom_radius + 80_000.0;
    let config = dir.join("sky.toml");
    std::fs::write(&config, atmosphere.to_toml_string()).unwrap();
    let set = dir.join("set");
    let bake = skylut(&[
        "bake", "--config", config.to_str().unwrap(), "--backend", "cpu", "--sizes", "od_mu=64,od_r=16,nu=4,mu_s=16,mu=32,r=8",
        "--multiple-sizes", "nu=2,mu_s=8,mu=16,r=4,irradiance_mu_s=8,irradiance_r=4,directions=4", "--out", set.to_str().unwrap(),
    ]);
    assert!(bake.status.success(), "{}", text(&bake));
    let traced = dir.join("pt.csv");
    let trace = skylut(&[
        "path-trace", "--config", config.to_str().unwrap(), "--per-group", "1", "--paths", "65536", "--no-irradiance", "--quiet", "--out",
        traced.to_str().unwrap(),
    ]);
    assert!(trace.status.success(), "{}", text(&trace));
    // Loose targets: a small set, three path-traced queries (their Monte Carlo error decides
    // which of them count).
    let loose = "day=50%,sunset=80%,transmittance=10%,total-day=60%,total-sunset=80%";
    let o = skylut(&["verify", set.to_str().unwrap(), "--queries", "16", "--target", loose, "--against-path-traced", traced.to_str().unwrap()]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    assert!(out.contains("(3 path-traced queries, 3 inside the set's domain)"), "{out}");
    // The Earth's answers are of another atmosphere.
    let o = skylut(&["verify", set.to_str().unwrap(), "--queries", "4", "--target", loose, "--against-path-traced", &earth_path_traced()]);
    assert!(!o.status.success() && text(&o).contains("another atmosphere"), "{}", text(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_two_percent_brighter_inscatter_fails() {
    let mut luts = skylut::load_luts(Path::new(&root("runtime/luts/earth"))).unwrap().into_parts();
    for v in luts.rayleigh.iter_mut().chain(luts.mie.iter_mut()).flatten() {
        *v *= 1.02;
    }
    let luts = skylut::Luts::from_parts(luts);
    let dir = temp("perturbed");
    skylut::save_luts(&dir, &luts).unwrap();
    let o = skylut(&["verify", dir.to_str().unwrap(), "--against", &earth_csv()]);
    let out = text(&o);
    // 2 % on every radiance is far above the day target (1 %; the default set measures 0.062 %).
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("targets missed") && out.contains("day rms") && out.contains("MISSED"), "{out}");
    // Transmittance comes from the untouched optical-depth table and still passes.
    assert!(out.lines().any(|l| l.starts_with("transmittance") && l.ends_with("ok")), "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_set_of_another_atmosphere_than_the_csv_fails() {
    let dir = temp("paper");
    let bake = skylut(&[
        "bake", "--preset", "paper", "--backend", "cpu", "--sizes", "od_mu=16,od_r=8,nu=2,mu_s=8,mu=16,r=4", "--multiple-sizes", "nu=2,mu_s=4,mu=8,r=4,irradiance_mu_s=8,irradiance_r=4,directions=4",
        "--samples", "optical_depth=32,view=8,sun=8", "--out", dir.to_str().unwrap(),
    ]);
    assert!(bake.status.success(), "{}", text(&bake));
    let o = skylut(&["verify", dir.to_str().unwrap(), "--against", &earth_csv()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("baked from another atmosphere"), "{}", text(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn reference_answers_computed_now_are_saved_and_read_back() {
    let dir = temp("own");
    let set = dir.join("set");
    let bake = skylut(&[
        "bake", "--preset", "earth", "--backend", "cpu", "--sizes", "od_mu=64,od_r=16,nu=4,mu_s=16,mu=32,r=8", "--multiple-sizes", "nu=2,mu_s=4,mu=8,r=4,irradiance_mu_s=8,irradiance_r=4,directions=4",
        "--out", set.to_str().unwrap(),
    ]);
    assert!(bake.status.success(), "{}", text(&bake));
    let csv = dir.join("ref.csv");
    // Loose targets: this small set is far less accurate than the default one.
    let loose = "day=50%,sunset=80%,transmittance=10%";
    let computed = skylut(&["verify", set.to_str().unwrap(), "--queries", "32", "--target", loose, "--save-reference", csv.to_str().unwrap()]);
    assert!(computed.status.success(), "{}", text(&computed));
    let read = skylut(&["verify", set.to_str().unwrap(), "--against", csv.to_str().unwrap(), "--target", loose]);
    assert!(read.status.success(), "{}", text(&read));
    let rows = |o: &Output| String::from_utf8_lossy(&o.stdout).lines().skip(1).take(5).map(String::from).collect::<Vec<_>>();
    assert_eq!(rows(&computed), rows(&read), "the saved answers give the same table");
    // A target the small set cannot meet fails.
    let strict = skylut(&["verify", set.to_str().unwrap(), "--against", csv.to_str().unwrap(), "--target", "day.max=0.001%"]);
    assert_eq!(strict.status.code(), Some(1), "{}", text(&strict));
    assert!(text(&strict).contains("day max"), "{}", text(&strict));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_arguments_are_named() {
    let luts = root("runtime/luts/earth");
    for (args, needle) in [
        (vec!["--target", "dusk=1%"], "dusk"),
        (vec!["--target", "day.p95=1%"], "p95"),
        (vec!["--target", "day=-1"], "positive"),
        (vec!["--target", "day=abc"], "abc"),
        (vec!["--queries", "0"], "--queries 0"),
        (vec!["--against", "/nonexistent/ref.csv"], "/nonexistent/ref.csv"),
        (vec!["--target", "total-day=2%"], "--against-path-traced"),
        (vec!["--target", "total-dusk=2%"], "total-dusk"),
    ] {
        let mut all = vec!["verify", luts.as_str()];
        all.extend(args.iter().copied());
        let o = skylut(&all);
        assert!(!o.status.success() && text(&o).contains(needle), "{args:?}: {}", text(&o));
    }
    let dir = temp("badcsv");
    std::fs::create_dir_all(&dir).unwrap();
    let csv = std::fs::read_to_string(earth_csv()).unwrap();
    let mut lines: Vec<&str> = csv.lines().collect();
    lines[7] = "1,2,3";
    std::fs::write(dir.join("bad.csv"), lines.join("\n")).unwrap();
    let o = skylut(&["verify", &luts, "--against", dir.join("bad.csv").to_str().unwrap()]);
    assert!(!o.status.success() && text(&o).contains("line 8"), "{}", text(&o));
    // Path-traced answers of another atmosphere (their stamp's config hash) are refused.
    let traced = std::fs::read_to_string(earth_path_traced()).unwrap();
    let (stamp, rest) = traced.split_once('\n').unwrap();
    let other = stamp.replacen("config 8", "config 0", 1);
    assert_ne!(other, stamp, "the stamp names the config: {stamp}");
    std::fs::write(dir.join("other.csv"), format!("{other}\n{rest}")).unwrap();
    let o = skylut(&["verify", &luts, "--against", &earth_csv(), "--against-path-traced", dir.join("other.csv").to_str().unwrap()]);
    assert!(!o.status.success() && text(&o).contains("another atmosphere") && text(&o).contains("path-traced"), "{}", text(&o));
    let _ = std::fs::remove_dir_all(&dir);
}
