//! A baked directory that is truncated, foreign, from another version or config, or holds
//! non-finite values is rejected with an error that says what is wrong — never a panic.

use skylut::exr_io::{read_table, write_table_atomic};
use skylut::{load_luts, save_luts, Atmosphere, LutSizes, Precision};
use skylut_baker::{bake_cpu, BakeOptions, Samples};
use std::path::{Path, PathBuf};

fn small_options() -> BakeOptions {
    BakeOptions {
        sizes: LutSizes { optical_depth_mu: 16, optical_depth_r: 8, inscatter_nu: 2, inscatter_mu_s: 4, inscatter_mu: 8, inscatter_r: 4 },
        precision: Precision::Half,
        samples: Samples { optical_depth: 32, view: 8, sun: 8 },
        ..BakeOptions::default()
    }
}

fn baked(name: &str, atmosphere: &Atmosphere) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skylut-format-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (luts, _) = bake_cpu(atmosphere, &small_options());
    save_luts(&dir, &luts).unwrap();
    dir
}

fn error_of(dir: &Path) -> String {
    load_luts(dir).expect_err("a damaged directory must not load").to_string()
}

/// Rewrites one attribute of one table.
fn set_attribute(path: &Path, key: &str, value: &str) {
    let mut image = read_table(path).unwrap();
    for (k, v) in image.attributes.iter_mut() {
        if k == key {
            *v = value.to_string();
        }
    }
    write_table_atomic(path, &image).unwrap();
}

#[test]
fn a_clean_bake_loads_and_round_trips() {
    let dir = baked("clean", &Atmosphere::earth());
    let luts = load_luts(&dir).unwrap();
    let (again, _) = bake_cpu(&Atmosphere::earth(), &small_options());
    assert_eq!(luts, again, "saved tables must load back exactly as baked");
}

#[test]
fn truncated_file_is_an_error() {
    let dir = baked("truncated", &Atmosphere::earth());
    let path = dir.join("inscatter.exr");
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let e = error_of(&dir);
    assert!(e.contains("inscatter.exr") && e.contains("cannot read"), "{e}");
}

#[test]
fn missing_directory_is_an_error() {
    let e = error_of(Path::new("/nonexistent/skylut/luts"));
    assert!(e.contains("optical_depth.exr"), "{e}");
}

#[test]
fn foreign_exr_is_an_error() {
    let dir = baked("foreign", &Atmosphere::earth());
    let path = dir.join("optical_depth.exr");
    let mut image = read_table(&path).unwrap();
    image.attributes.clear();
    write_table_atomic(&path, &image).unwrap();
    let e = error_of(&dir);
    assert!(e.contains("not a skylut table"), "{e}");
}

#[test]
fn other_format_version_is_an_error() {
    let dir = baked("version", &Atmosphere::earth());
    set_attribute(&dir.join("inscatter.exr"), "skylut.format_version", "99");
    let e = error_of(&dir);
    assert!(e.contains("format version \"99\""), "{e}");
}

#[test]
fn wrong_kind_is_an_error() {
    let dir = baked("kind", &Atmosphere::earth());
    std::fs::copy(dir.join("optical_depth.exr"), dir.join("inscatter.exr")).unwrap();
    let e = error_of(&dir);
    assert!(e.contains("table kind \"optical_depth\", expected \"inscatter\""), "{e}");
}

#[test]
fn config_hash_mismatch_is_an_error() {
    let dir = baked("hash", &Atmosphere::earth());
    set_attribute(&dir.join("optical_depth.exr"), "skylut.config_hash", "0123");
    let e = error_of(&dir);
    assert!(e.contains("config hash 0123 does not match"), "{e}");
}

#[test]
fn tables_from_different_atmospheres_are_an_error() {
    let earth = baked("mix-earth", &Atmosphere::earth());
    let paper = baked("mix-paper", &Atmosphere::paper());
    std::fs::copy(paper.join("inscatter.exr"), earth.join("inscatter.exr")).unwrap();
    let e = error_of(&earth);
    assert!(e.contains("different atmosphere"), "{e}");
}

#[test]
fn invalid_embedded_config_is_an_error() {
    let dir = baked("config", &Atmosphere::earth());
    let path = dir.join("optical_depth.exr");
    let image = read_table(&path).unwrap();
    let text = image.attribute("skylut.atmosphere").unwrap().replace("mie_g = 0.8", "mie_g = 1.5");
    set_attribute(&path, "skylut.atmosphere", &text);
    let e = error_of(&dir);
    assert!(e.contains("mie_g = 1.5"), "{e}");
}

#[test]
fn non_finite_sample_is_an_error() {
    let dir = baked("nan", &Atmosphere::earth());
    let path = dir.join("inscatter.exr");
    let mut image = read_table(&path).unwrap();
    let channel = image.channels.iter_mut().find(|c| c.name == "mie.G").unwrap();
    channel.samples[5] = f32::NAN;
    write_table_atomic(&path, &image).unwrap();
    let e = error_of(&dir);
    assert!(e.contains("mie.G sample 5") && e.contains("finite"), "{e}");
}

#[test]
fn size_mismatch_is_an_error() {
    let dir = baked("sizes", &Atmosphere::earth());
    let sizes = "optical_depth_mu=16 optical_depth_r=8 inscatter_nu=2 inscatter_mu_s=4 inscatter_mu=8 inscatter_r=5";
    set_attribute(&dir.join("optical_depth.exr"), "skylut.sizes", sizes);
    set_attribute(&dir.join("inscatter.exr"), "skylut.sizes", sizes);
    let e = error_of(&dir);
    assert!(e.contains("sizes say 8x40"), "{e}");
}

/// A set of the previous format version (1: inscatter normalized without the shadow model,
/// no `skylut.encoding`) is refused with a message that names the version and says to
/// re-bake, never decoded with the wrong model. (The header is the one version-1 files carry;
/// `git show 5816ab6:luts/earth/optical_depth.exr` is a genuine one and fails the same way.)
#[test]
fn previous_format_version_asks_for_a_re_bake() {
    let dir = baked("version1", &Atmosphere::earth());
    for file in ["optical_depth.exr", "inscatter.exr"] {
        set_attribute(&dir.join(file), "skylut.format_version", "1");
    }
    let e = error_of(&dir);
    assert!(e.contains("format version \"1\"") && e.contains("re-bake"), "{e}");
}

/// Sets of versions 2 and 3 (sun-zenith axis without version 4's twilight stretch, inscatter
/// normalized without the sun-attenuated model) and 4 (the sun-attenuated model with a
/// Chapman-function sunlight, not version 5's optical-depth table) and 5 (a multiple-scattering
/// table whose ground rows are linear in the ray's length, not version 6's
/// `multiple_ground_unit`) and 6 (short ground rays of the multiple-scattering table normalized
/// by the optical-depth table's difference alone, not version 7's model blend) are refused too,
/// naming the version and asking for a re-bake, never decoded with the wrong model or looked
/// up at the wrong rows.
#[test]
fn versions_2_to_6_ask_for_a_re_bake() {
    for version in ["2", "3", "4", "5", "6"] {
        let dir = baked(&format!("version{version}"), &Atmosphere::earth());
        for file in ["optical_depth.exr", "inscatter.exr"] {
            set_attribute(&dir.join(file), "skylut.format_version", version);
        }
        let e = error_of(&dir);
        assert!(e.contains(&format!("format version \"{version}\"")) && e.contains("re-bake"), "{e}");
    }
}
