//! The `skylut` command line: bake, info and sample, their errors, and byte-identical bakes.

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
    let dir = std::env::temp_dir().join(format!("skylut-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn bake(dir: &Path, backend: &str) -> Output {
    let out = skylut(&[
        "bake", "--preset", "earth", "--out", dir.to_str().unwrap(), "--backend", backend, "--sizes", SMALL, "--multiple-sizes", SMALL_MULTIPLE, "--samples", FEW_SAMPLES,
    ]);
    assert!(out.status.success(), "bake failed: {}", stderr(&out));
    out
}

#[test]
fn bake_info_and_sample() {
    let dir = temp("flow");
    let out = bake(&dir, "cpu");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("pass optical_depth:") && text.contains("pass single_scattering:"), "{text}");
    assert!(text.contains("device: cpu"), "{text}");

    let info = skylut(&["info", dir.to_str().unwrap()]);
    assert!(info.status.success(), "{}", stderr(&info));
    let info = String::from_utf8_lossy(&info.stdout);
    assert!(info.contains("inscatter.exr: 8 x 8 x 4") && info.contains("half"), "{info}");
    assert!(info.contains("inscatter encoding: shadow_model=on sun_interpolation=geometric sun_model=on"), "{info}");

    let queries = dir.join("q.csv");
    std::fs::write(
        &queries,
        "height_m,view_zenith_deg,sun_zenith_deg,azimuth_deg\n0,0,0,0\n1000,90,45,180,5000\n100000,180,120,30\n",
    )
    .unwrap();
    for extra in [&[][..], &["--reference"][..]] {
        let mut args = vec!["sample", "--luts", dir.to_str().unwrap(), "--queries", queries.to_str().unwrap()];
        args.extend_from_slice(extra);
        let out = skylut(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        let csv = String::from_utf8_lossy(&out.stdout);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "height_m,view_zenith_deg,sun_zenith_deg,azimuth_deg,distance_m,L_r,L_g,L_b,T_r,T_g,T_b");
        assert_eq!(lines.len(), 4, "{csv}");
        for line in &lines[1..] {
            let fields: Vec<&str> = line.split(',').collect();
            assert_eq!(fields.len(), 11, "{line}");
            for v in &fields[5..] {
                let v: f64 = v.parse().unwrap();
                assert!(v.is_finite() && v >= 0.0, "{line}");
            }
        }
        assert!(lines[2].starts_with("1000,90,45,180,5000,"), "{}", lines[2]);
        // Sun 120° is beyond the covered 102°: the tables give no sky light there.
        if extra.is_empty() {
            assert!(lines[3].contains(",0e0,0e0,0e0,"), "{}", lines[3]);
        }
    }
}

#[test]
fn bad_rows_name_their_line() {
    let dir = temp("badrows");
    bake(&dir, "cpu");
    let queries = dir.join("q.csv");
    for (row, needle) in [
        ("10,abc,0,0", "line 3: view_zenith_deg = \"abc\" is not a number"),
        ("10,190,0,0", "line 3: view_zenith_deg = 190 must be in [0, 180]"),
        ("10,0,0", "line 3: expected 4 or 5"),
        ("10,0,0,0,-5", "line 3: distance_m = -5 must be >= 0"),
        ("NaN,0,0,0", "line 3: height_m = NaN is not finite"),
    ] {
        std::fs::write(&queries, format!("height_m,view_zenith_deg,sun_zenith_deg,azimuth_deg\n0,0,0,0\n{row}\n")).unwrap();
        let out = skylut(&["sample", "--luts", dir.to_str().unwrap(), "--queries", queries.to_str().unwrap()]);
        assert!(!out.status.success());
        assert!(stderr(&out).contains(needle), "{row}: {}", stderr(&out));
        assert!(out.stdout.is_empty(), "no partial output on error");
    }
}

#[test]
fn bad_bake_arguments_are_named() {
    let dir = temp("badargs");
    let out_dir = dir.to_str().unwrap();
    let cases: [(&[&str], &str); 4] = [
        (&["--preset", "mars"], "preset = \"mars\""),
        (&["--preset", "earth", "--sizes", "mu=7"], "inscatter_mu = 7"),
        (&["--preset", "earth", "--sizes", "depth=3"], "unknown key \"depth\""),
        (&["--preset", "earth", "--samples", "view=1"], "view = 1"),
    ];
    for (args, needle) in cases {
        let mut all = vec!["bake", "--out", out_dir, "--backend", "cpu"];
        all.extend_from_slice(args);
        let out = skylut(&all);
        assert!(!out.status.success(), "{args:?}");
        assert!(stderr(&out).contains(needle), "{args:?}: {}", stderr(&out));
    }
    std::fs::create_dir_all(&dir).unwrap();
    let config = dir.join("bad.toml");
    let text = skylut::Atmosphere::earth().to_toml_string().replace("bottom_radius = 6360000.0", "bottom_radius = -1.0");
    assert!(text.contains("bottom_radius = -1.0"));
    std::fs::write(&config, text).unwrap();
    let out = skylut(&["bake", "--config", config.to_str().unwrap(), "--out", out_dir, "--backend", "cpu"]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("bottom_radius = -1"), "{}", stderr(&out));
    assert!(!dir.join("inscatter.exr").exists(), "a failed bake writes nothing");
}

#[test]
fn config_file_bake_matches_preset_bake() {
    let dir = temp("config");
    std::fs::create_dir_all(&dir).unwrap();
    let config = dir.join("earth.toml");
    std::fs::write(&config, skylut::Atmosphere::earth().to_toml_string()).unwrap();
    let a = dir.join("a");
    let out = skylut(&[
        "bake", "--config", config.to_str().unwrap(), "--out", a.to_str().unwrap(), "--backend", "cpu", "--sizes", SMALL, "--multiple-sizes", SMALL_MULTIPLE, "--samples", FEW_SAMPLES,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let b = dir.join("b");
    bake(&b, "cpu");
    for f in ["optical_depth.exr", "inscatter.exr"] {
        assert_eq!(std::fs::read(a.join(f)).unwrap(), std::fs::read(b.join(f)).unwrap(), "{f}");
    }
}

fn assert_identical_bakes(backend: &str) {
    let (a, b) = (temp(&format!("det-a-{backend}")), temp(&format!("det-b-{backend}")));
    bake(&a, backend);
    bake(&b, backend);
    for f in ["optical_depth.exr", "inscatter.exr"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{backend}: {f} differs between two bakes"
        );
    }
}

#[test]
fn two_cpu_bakes_are_byte_identical() {
    assert_identical_bakes("cpu");
}

#[test]
fn two_gpu_bakes_are_byte_identical() {
    if skylut_baker::gpu::gpu_for_tests().is_none() {
        return;
    }
    assert_identical_bakes("gpu");
}

/// The reference OpenEXR library (Debian's `openexr` tools) opens both baked tables and sees
/// lossless ZIP compression. Required in CI (`.ci/run` installs it); skipped elsewhere if absent.
#[test]
fn baked_files_open_with_the_reference_openexr_library() {
    let found = Command::new("exrheader").arg("--help").output().is_ok();
    if !found {
        assert!(std::env::var("CI").as_deref() != Ok("true"), "exrheader is required in CI (apt-get install openexr)");
        println!("skipping: exrheader not installed");
        return;
    }
    let dir = temp("exrheader");
    bake(&dir, "cpu");
    for (file, channel) in [("optical_depth.exr", "rayleigh_column"), ("inscatter.exr", "rayleigh.B")] {
        let out = Command::new("exrheader").arg(dir.join(file)).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "exrheader {file}: {}", stderr(&out));
        assert!(text.contains("zip"), "{file}: {text}");
        assert!(text.contains("skylut.config_hash") && text.contains(channel), "{file}: {text}");
    }
}

#[test]
fn render_writes_png_and_exr() {
    if skylut_baker::gpu::gpu_for_tests().is_none() {
        return;
    }
    let dir = temp("render");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("sky.png");
    for view in ["fisheye", "panorama", "perspective"] {
        let o = skylut(&["render", "--view", view, "--sun-zenith", "45", "--size", "32x16", "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{view}: {}", stderr(&o));
        let png = std::fs::read(&out).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let exr = skylut::exr_io::read_table(&dir.join("sky.exr")).unwrap();
        assert_eq!((exr.width, exr.height), (32, 16));
        for c in ["R", "G", "B"] {
            assert!(exr.channel(c).unwrap().iter().all(|v| v.is_finite() && *v >= 0.0), "{view}: channel {c}");
        }
    }
    // Against the float64 (single-scattering) reference: like with like only.
    let o = skylut(&["render", "--view", "fisheye", "--sun-zenith", "45", "--size", "16x16", "--reference", "--diff", "--out", out.to_str().unwrap()]);
    assert!(!o.status.success() && stderr(&o).contains("--single"), "{}", stderr(&o));
    let o = skylut(&["render", "--view", "fisheye", "--sun-zenith", "45", "--size", "16x16", "--reference", "--diff", "--single", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let rms: f64 = text.split("RMS ").nth(1).and_then(|t| t.split(' ').next()).and_then(|v| v.parse().ok()).unwrap_or_else(|| panic!("{text}"));
    // The default set's daytime sky radiance: RMS 0.063 %, max 1.1 % over the eval's queries;
    // the image adds the sun-zenith blend at one sun: 1 % RMS would be a broken renderer.
    assert!(rms < 1.0, "image vs reference RMS {rms} %:\n{text}");
    let o = skylut(&["render", "--sun-zenith", "45", "--size", "12by4", "--out", out.to_str().unwrap()]);
    assert!(!o.status.success() && stderr(&o).contains("--size \"12by4\""), "{}", stderr(&o));
    let o = skylut(&["render", "--sun-zenith", "200", "--out", out.to_str().unwrap()]);
    assert!(!o.status.success() && stderr(&o).contains("--sun-zenith 200"), "{}", stderr(&o));
}

/// A fresh folder `name` holding `q.csv` with `rows`, and the committed default set: the
/// inputs of a `skylut sample` test (folder, queries, tables).
fn sample_inputs(name: &str, rows: &str) -> (PathBuf, PathBuf, PathBuf) {
    let dir = temp(name);
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("q.csv");
    std::fs::write(&csv, rows).unwrap();
    (dir, csv, Path::new(env!("CARGO_MANIFEST_DIR")).join("../runtime/luts/earth"))
}

#[test]
fn sample_distance_rows_use_the_aerial_mode() {
    let (_, csv, luts) = sample_inputs("aerial-q", "10,85,60,90,10000\n10,85,60,90,0\n");
    let mut seen = Vec::new();
    for mode in ["paper", "exponential", "lut"] {
        let out = skylut(&["sample", "--luts", luts.to_str().unwrap(), "--queries", csv.to_str().unwrap(), "--aerial", mode]);
        assert!(out.status.success(), "{mode}: {}", stderr(&out));
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        // A zero-length segment: no inscatter, full transmittance, in every mode.
        assert!(text.lines().nth(2).unwrap().ends_with(",0e0,0e0,0e0,1e0,1e0,1e0"), "{mode}: {text}");
        seen.push(text.lines().nth(1).unwrap().to_string());
    }
    assert!(seen[0] != seen[2], "the modes differ");
    let out = skylut(&["sample", "--luts", luts.to_str().unwrap(), "--queries", csv.to_str().unwrap(), "--aerial", "fog"]);
    assert!(!out.status.success() && stderr(&out).contains("\"fog\""));
}

/// The L columns (radiance) and, with the path tracer, the standard errors of a `sample` output.
fn sample_columns(out: &Output) -> Vec<Vec<f64>> {
    String::from_utf8_lossy(&out.stdout).lines().skip(1).map(|l| l.split(',').skip(5).map(|v| v.parse().unwrap()).collect()).collect()
}

#[test]
fn sample_compares_like_with_like_against_the_references() {
    // Two daytime sky rows, from the ground and from 1 km.
    let (dir, csv, luts) = sample_inputs("references", "0,60,30,90\n1000,80,50,180\n");
    let run = |extra: &[&str]| {
        let mut args = vec!["sample", "--luts", luts.to_str().unwrap(), "--queries", csv.to_str().unwrap()];
        args.extend_from_slice(extra);
        let out = skylut(&args);
        assert!(out.status.success(), "{extra:?}: {}", stderr(&out));
        out
    };
    let total = sample_columns(&run(&[]));
    let single = sample_columns(&run(&["--single"]));
    let reference = run(&["--reference"]);
    // The default set holds multiple scattering: the single-scattering reference says so.
    assert!(stderr(&reference).contains("--single"), "{}", stderr(&reference));
    let reference = sample_columns(&reference);
    let traced = run(&["--reference", "path-traced", "--paths", "16384"]);
    assert!(String::from_utf8_lossy(&traced.stdout).lines().next().unwrap().ends_with(",L_se_r,L_se_g,L_se_b"));
    let traced = sample_columns(&traced);
    for row in 0..2 {
        for c in 0..3 {
            // The tables' single scattering against the float64 integral: the default set's
            // daytime p99 is 0.3 % (docs/ACCURACY.md); 1 % leaves room.
            let (s, r) = (single[row][c], reference[row][c]);
            assert!((s - r).abs() <= 0.01 * r, "row {row} c{c}: single {s} vs reference {r}");
            // The orders ≥ 2 are ~23 % of the daytime sky: the total is clearly above it.
            assert!(total[row][c] > 1.05 * s, "row {row} c{c}: total {} vs single {s}", total[row][c]);
            // The total against the path tracer: within 4 standard errors plus the multiple
            // table's daytime error (RMS 0.6 %, p99 1.3 %: 2 %).
            let (t, mean, se) = (total[row][c], traced[row][c], traced[row][6 + c]);
            assert!(se > 0.0 && (t - mean).abs() <= 4.0 * se + 0.02 * mean, "row {row} c{c}: tables {t} vs path-traced {mean} ± {se}");
        }
    }
    // What the options refuse, naming the value.
    std::fs::write(dir.join("d.csv"), "0,60,30,90,1000\n").unwrap();
    for (args, needle) in [
        (vec!["--reference", "photo"], "\"photo\""),
        (vec!["--reference", "path-traced", "--paths", "0"], "--paths 0"),
        (vec!["--single", "--aerial", "paper"], "--aerial paper"),
    ] {
        let mut all = vec!["sample", "--luts", luts.to_str().unwrap(), "--queries", csv.to_str().unwrap()];
        all.extend_from_slice(&args);
        let o = skylut(&all);
        assert!(!o.status.success() && stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    }
    let o = skylut(&["sample", "--luts", luts.to_str().unwrap(), "--queries", dir.join("d.csv").to_str().unwrap(), "--reference", "path-traced"]);
    assert!(!o.status.success() && stderr(&o).contains("row 1"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}
