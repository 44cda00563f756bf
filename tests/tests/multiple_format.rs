//! Format 3's optional multiple-scattering tables: they round-trip, travel with their set, and
//! a damaged or mixed directory gives an error naming the file — never a silent single-only
//! load of a set that had them.

use skylut::exr_io::{read_table, write_table_atomic};
use skylut::multiple::{IrradianceSizes, MultipleSizes};
use skylut::{load_luts, save_luts, Atmosphere, LutSizes, MultipleMethod, Precision};
use skylut_baker::bake::MultipleOptions;
use skylut_baker::{bake_cpu, BakeOptions, Samples};
use std::path::PathBuf;

fn options(method: Option<MultipleMethod>) -> BakeOptions {
    BakeOptions {
        sizes: LutSizes { optical_depth_mu: 16, optical_depth_r: 8, inscatter_nu: 2, inscatter_mu_s: 4, inscatter_mu: 8, inscatter_r: 4 },
        precision: Precision::Half,
        samples: Samples { optical_depth: 32, view: 8, sun: 8 },
        multiple: MultipleOptions {
            method,
            sizes: MultipleSizes { nu: 2, mu_s: 4, mu: 8, r: 4 },
            irradiance_sizes: IrradianceSizes { mu_s: 8, r: 4 },
            directions: 4,
            psi_size: 8,
        },
        ..BakeOptions::default()
    }
}

fn dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skylut-multiple-format-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn a_set_with_multiple_scattering_round_trips() {
    for method in [MultipleMethod::Orders(2), MultipleMethod::Lut] {
        let d = dir(&method.name());
        let (luts, _) = bake_cpu(&Atmosphere::earth(), &options(Some(method)));
        let multiple = luts.multiple.as_ref().expect("baked with multiple scattering");
        assert_eq!(multiple.method, method);
        assert!(multiple.radiance.iter().flatten().any(|&v| v > 0.0) && multiple.irradiance.iter().flatten().any(|&v| v > 0.0));
        save_luts(&d, &luts).unwrap();
        assert!(d.join("multiple.exr").exists() && d.join("irradiance.exr").exists());
        assert_eq!(load_luts(&d).unwrap(), luts, "saved tables must load back exactly as baked");
    }
}

#[test]
fn a_single_scattering_set_replaces_the_multiple_tables_as_a_whole() {
    let d = dir("replace");
    let (with, _) = bake_cpu(&Atmosphere::earth(), &options(Some(MultipleMethod::Orders(2))));
    save_luts(&d, &with).unwrap();
    let (without, _) = bake_cpu(&Atmosphere::earth(), &options(None));
    save_luts(&d, &without).unwrap();
    assert!(!d.join("multiple.exr").exists() && !d.join("irradiance.exr").exists(), "stale multiple-scattering tables left behind");
    assert_eq!(load_luts(&d).unwrap(), without);
}

#[test]
fn half_a_multiple_scattering_pair_is_an_error_naming_the_missing_file() {
    let d = dir("half");
    let (luts, _) = bake_cpu(&Atmosphere::earth(), &options(Some(MultipleMethod::Orders(2))));
    save_luts(&d, &luts).unwrap();
    std::fs::remove_file(d.join("irradiance.exr")).unwrap();
    let e = load_luts(&d).unwrap_err().to_string();
    assert!(e.contains("irradiance.exr") && e.contains("missing"), "{e}");
}

#[test]
fn multiple_tables_of_another_bake_are_refused() {
    let (a, b) = (dir("mix-a"), dir("mix-b"));
    let (luts, _) = bake_cpu(&Atmosphere::earth(), &options(Some(MultipleMethod::Orders(2))));
    save_luts(&a, &luts).unwrap();
    let (other, _) = bake_cpu(&Atmosphere::earth(), &options(Some(MultipleMethod::Lut)));
    save_luts(&b, &other).unwrap();
    for f in ["multiple.exr", "irradiance.exr"] {
        std::fs::copy(b.join(f), a.join(f)).unwrap();
    }
    let e = load_luts(&a).unwrap_err().to_string();
    assert!(e.contains("different bakes"), "{e}");
}

