//! The inscatter table's configurable domain (skylut::LutDomain: parameterization and covered
//! view heights) and the optional Mie table: save/load round trips of each option, old-style
//! headers loading as the defaults, bad headers rejected with the bad value named, a
//! Mie-disabled set stored without Mie channels, and the accuracy of a height-restricted table
//! inside its domain against the float64 reference.

use skylut::exr_io::{read_table, write_table_atomic, Channel};
use skylut::format::{MAPPING, INSCATTER_FILE, OPTICAL_DEPTH_FILE};
use skylut::{load_luts, save_luts, Atmosphere, LutDomain, LutParts, LutSizes, Luts, Parameterization, Precision};
use skylut_baker::accuracy::{lut_sample, reference_samples, relative_errors, standard_queries, ErrorStats, Query};
use skylut_baker::{bake_cpu, BakeOptions, Samples};
use std::path::{Path, PathBuf};

const SMALL: LutSizes = LutSizes { optical_depth_mu: 16, optical_depth_r: 8, inscatter_nu: 2, inscatter_mu_s: 4, inscatter_mu: 8, inscatter_r: 4 };

fn small_bake(atmosphere: &Atmosphere, sizes: LutSizes, domain: LutDomain) -> Luts {
    let options = BakeOptions { sizes, precision: Precision::Half, samples: Samples { optical_depth: 32, view: 8, sun: 8 }, domain, ..BakeOptions::default() };
    options.validate(atmosphere).expect("valid options");
    bake_cpu(atmosphere, &options).0
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skylut-domain-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn saved(name: &str, luts: &Luts) -> PathBuf {
    let dir = temp_dir(name);
    save_luts(&dir, luts).unwrap();
    dir
}

fn set_attribute(path: &Path, key: &str, value: &str) {
    let mut image = read_table(path).unwrap();
    let entry = image.attributes.iter_mut().find(|(k, _)| k == key).expect("attribute present");
    entry.1 = value.to_string();
    write_table_atomic(path, &image).unwrap();
}

#[test]
fn each_option_round_trips_through_the_files() {
    let earth = Atmosphere::earth();
    let no_mie = Atmosphere { mie_enabled: false, ..earth.clone() };
    let cases = [
        ("linear", &earth, SMALL, LutDomain { parameterization: Parameterization::Linear, max_view_height: None }),
        ("restricted", &earth, SMALL, LutDomain { parameterization: Parameterization::HorizonAware, max_view_height: Some(20_000.0) }),
        ("linear-restricted", &earth, SMALL, LutDomain { parameterization: Parameterization::Linear, max_view_height: Some(1234.5) }),
        ("single-row", &earth, LutSizes { inscatter_r: 1, ..SMALL }, LutDomain { max_view_height: Some(10.0), ..LutDomain::default() }),
        ("no-mie", &no_mie, SMALL, LutDomain::default()),
    ];
    for (name, atmosphere, sizes, domain) in cases {
        let luts = small_bake(atmosphere, sizes, domain);
        assert_eq!(luts.domain(), domain);
        let dir = saved(name, &luts);
        let back = load_luts(&dir).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(back, luts, "{name}: loads back exactly as baked");
        let mapping = read_table(&dir.join(INSCATTER_FILE)).unwrap().attribute("skylut.mapping").unwrap().to_string();
        assert_eq!(mapping == MAPPING, domain.is_default(), "{name}: skylut.mapping = {mapping:?}");
        // Every lookup is finite and non-negative, also above a restricted domain.
        for h in [0.0, 500.0, 15_000.0, 60_000.0] {
            for mu in [-0.9, -0.05, 0.0, 0.02, 0.7] {
                let s = back.sample(h, mu, 0.3, 0.2, None);
                assert!(s.radiance.iter().all(|v| v.is_finite() && *v >= 0.0), "{name}: h {h} mu {mu}: {s:?}");
            }
        }
    }
}

/// Files written before the domain existed carry `skylut.mapping` = the bare identifier and,
/// with Mie disabled, all-zero Mie channels: they load with the default domain and no Mie
/// table. The committed runtime/luts/earth is such a file.
#[test]
fn old_style_headers_load_as_the_defaults() {
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("../runtime/luts/earth");
    for file in [OPTICAL_DEPTH_FILE, INSCATTER_FILE] {
        assert_eq!(read_table(&committed.join(file)).unwrap().attribute("skylut.mapping"), Some(MAPPING));
    }
    assert_eq!(load_luts(&committed).unwrap().domain(), LutDomain::default());

    // An old Mie-disabled set: zero Mie channels present.
    let no_mie = Atmosphere { mie_enabled: false, ..Atmosphere::earth() };
    let luts = small_bake(&no_mie, SMALL, LutDomain::default());
    let dir = saved("old-no-mie", &luts);
    let path = dir.join(INSCATTER_FILE);
    let mut image = read_table(&path).unwrap();
    let texels = image.width * image.height;
    for c in ["R", "G", "B"] {
        image.channels.push(Channel { name: format!("mie.{c}"), samples: vec![0.0; texels] });
    }
    write_table_atomic(&path, &image).unwrap();
    // Nor did old files carry the data checksum and set attributes (which the added channels
    // would no longer match).
    for file in [OPTICAL_DEPTH_FILE, INSCATTER_FILE] {
        let mut image = read_table(&dir.join(file)).unwrap();
        image.attributes.retain(|(k, _)| k != skylut::format::DATA_CHECKSUM_ATTRIBUTE && k != skylut::format::SET_ATTRIBUTE);
        write_table_atomic(&dir.join(file), &image).unwrap();
    }
    let back = load_luts(&dir).unwrap();
    assert!(!back.has_mie());
    assert_eq!(back, luts);
}

#[test]
fn bad_domain_headers_are_errors_naming_the_value() {
    let luts = small_bake(&Atmosphere::earth(), SMALL, LutDomain::default());
    let cases = [
        (format!("{MAPPING} parameterization=logarithmic"), "logarithmic"),
        (format!("{MAPPING} max_view_height=250000"), "250000"),
        (format!("{MAPPING} max_view_height=-3"), "-3"),
        (format!("{MAPPING} max_view_height=high"), "high"),
        (format!("{MAPPING} spacing=odd"), "spacing"),
        ("bruneton2021-something".to_string(), "bruneton2021-something"),
    ];
    for (i, (value, named)) in cases.iter().enumerate() {
        let dir = saved(&format!("bad-{i}"), &luts);
        for file in [OPTICAL_DEPTH_FILE, INSCATTER_FILE] {
            set_attribute(&dir.join(file), "skylut.mapping", value);
        }
        let e = load_luts(&dir).expect_err("must not load").to_string();
        assert!(e.contains(named), "{value:?}: {e}");
    }
    // The two files must agree on the domain.
    let dir = saved("bad-mismatch", &luts);
    set_attribute(&dir.join(INSCATTER_FILE), "skylut.mapping", &format!("{MAPPING} parameterization=linear"));
    let e = load_luts(&dir).expect_err("must not load").to_string();
    assert!(e.contains("inscatter.exr") && e.contains("skylut.mapping"), "{e}");
    // Saving a set with a bad domain is refused before anything is written.
    let bad = Luts::from_parts(LutParts { domain: LutDomain { max_view_height: Some(0.0), ..LutDomain::default() }, ..luts.into_parts() });
    let dir = temp_dir("bad-save");
    let e = save_luts(&dir, &bad).expect_err("must not save").to_string();
    assert!(e.contains("max_view_height = 0"), "{e}");
    assert!(!dir.join(INSCATTER_FILE).exists());
}

#[test]
fn a_mie_disabled_set_has_no_mie_channels_and_a_smaller_file() {
    let earth = Atmosphere::earth();
    let with = saved("with-mie", &small_bake(&earth, SMALL, LutDomain::default()));
    let luts = small_bake(&Atmosphere { mie_enabled: false, ..earth }, SMALL, LutDomain::default());
    assert!(!luts.has_mie() && luts.mie().is_empty());
    let without = saved("without-mie", &luts);
    let image = read_table(&without.join(INSCATTER_FILE)).unwrap();
    let names: Vec<&str> = image.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["rayleigh.B", "rayleigh.G", "rayleigh.R"]);
    let size = |dir: &Path| std::fs::metadata(dir.join(INSCATTER_FILE)).unwrap().len();
    assert!(size(&without) < size(&with), "{} vs {} bytes", size(&without), size(&with));
    // The CPU lookup has Mie = 0: the radiance is the Rayleigh part alone.
    let (_, mie) = luts.inscatter(luts.atmosphere().bottom_radius + 100.0, 0.2, 0.5, 0.9, false);
    assert_eq!(mie, [0.0; 3]);
}

/// Relative radiance errors (sun zenith ≤ 90°) of `luts` over `queries`.
fn day_errors(luts: &Luts, queries: &[Query], reference: &[skylut::RaySample]) -> ErrorStats {
    let mut errors = Vec::new();
    for (q, want) in queries.iter().zip(reference) {
        if q.sun_zenith_deg <= 90.0 {
            errors.extend(relative_errors(lut_sample(luts, q).radiance, want.radiance, 0.0));
        }
    }
    ErrorStats::of(&errors)
}

/// A table restricted to view heights ≤ 20 km, at the full table's texel spacing, is at least
/// as accurate inside its domain as the full table. Both tables are small (4 ν × 16 μs × 64 μ),
/// the full one with 12 rows over ρ ∈ [0, 876 km] (79.6 km between row centres), the
/// restricted one with 8 rows over ρ ∈ [0, 505 km] (72.1 km): the same interpolation error
/// per row, slightly smaller, with the same μ and μs axes. So its RMS error over the queries
/// at heights ≤ 20 km must not exceed the full table's on the same queries. The 10 %
/// allowance covers what does not shrink with the row spacing: the half-float rounding both
/// tables carry (2⁻¹¹ ≈ 5·10⁻⁴ relative per texel, ≈ 5 % of a 1 % RMS). It must also meet the
/// project's 1 % RMS target (measured: full 1.04 %, restricted 0.64 %, 186 channel errors).
#[test]
fn a_restricted_table_is_accurate_inside_its_domain() {
    let atmosphere = Atmosphere::earth();
    let sizes = LutSizes { optical_depth_mu: 256, optical_depth_r: 64, inscatter_nu: 4, inscatter_mu_s: 16, inscatter_mu: 64, inscatter_r: 12 };
    let bake = |sizes: LutSizes, domain: LutDomain| {
        bake_cpu(&atmosphere, &BakeOptions { sizes, precision: Precision::Half, samples: Samples::BAKE, domain, ..BakeOptions::default() }).0
    };
    let t = std::time::Instant::now();
    let full = bake(sizes, LutDomain::default());
    let restricted = bake(LutSizes { inscatter_r: 8, ..sizes }, LutDomain { max_view_height: Some(20_000.0), ..LutDomain::default() });
    let queries: Vec<Query> = standard_queries(160, atmosphere.bottom_radius).into_iter().filter(|q| q.height_m <= 20_000.0).collect();
    let baked = t.elapsed();
    let reference = reference_samples(&atmosphere, &queries, Samples::REFERENCE);
    println!("bakes {:.1} s, reference {:.1} s", baked.as_secs_f64(), (t.elapsed() - baked).as_secs_f64());
    let f = day_errors(&full, &queries, &reference);
    let r = day_errors(&restricted, &queries, &reference);
    println!("heights <= 20 km, sun zenith <= 90°: full table {f}; restricted table {r}");
    assert!(r.count > 150, "too few queries inside the domain: {}", r.count);
    assert!(r.rms <= 1.1 * f.rms, "restricted {r} vs full {f}");
    assert!(r.rms <= 0.01, "restricted {r}");
}

/// The measurement of the parameterization comparison (not a check; run with
/// `--ignored --nocapture`): sky radiance error, sun zenith ≤ 90°, 600 standard queries, the
/// default sizes baked on the CPU, horizon-aware vs linear; overall, and split at 0.1 in μ
/// from the local horizon. Within that band the linear table's μ filter can blend a ground
/// texel with a sky texel (one linear μ row is Δμ = 2/95 ≈ 0.021 and the horizon moves by
/// ≤ 0.037 between the two lowest height rows) — and those texels are normalized differently
/// (ground rays by d·T_sun in metres, sky rays by a dimensionless column model), so a blend
/// is off by the ratio of the two normalizations.
#[test]
#[ignore]
fn measure_horizon_aware_vs_linear() {
    let atmosphere = Atmosphere::earth();
    let queries = standard_queries(600, atmosphere.bottom_radius);
    let reference = reference_samples(&atmosphere, &queries, Samples::REFERENCE);
    let near = |q: &Query| {
        let r = atmosphere.bottom_radius + q.height_m;
        (q.cosines().0 - skylut::geometry::horizon_mu(r, atmosphere.bottom_radius)).abs() <= 0.1
    };
    for parameterization in [Parameterization::HorizonAware, Parameterization::Linear] {
        let options = BakeOptions { domain: LutDomain { parameterization, max_view_height: None }, ..BakeOptions::default() };
        let (luts, _) = bake_cpu(&atmosphere, &options);
        let split = |keep: &dyn Fn(&Query) -> bool| {
            let (q, r): (Vec<Query>, Vec<skylut::RaySample>) =
                queries.iter().zip(&reference).filter(|(q, _)| keep(q)).map(|(q, r)| (*q, *r)).unzip();
            day_errors(&luts, &q, &r)
        };
        println!("{parameterization:?}: all {}", day_errors(&luts, &queries, &reference));
        println!("{parameterization:?}: |mu - mu_horizon| > 0.1: {}", split(&|q| !near(q)));
        println!("{parameterization:?}: |mu - mu_horizon| <= 0.1: {}", split(&near));
    }
}
