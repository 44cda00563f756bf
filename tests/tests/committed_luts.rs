//! The default tables committed under `runtime/luts/earth` (and embedded by `Sky::earth()`) must be
//! what the current code bakes, so they cannot go stale: this re-bakes them on the CPU
//! backend (deterministic) and compares. Tolerance 10⁻⁵ relative (plus 10⁻⁹ of the table's
//! largest value): a re-bake on the same platform is bit-identical, and platforms whose libm
//! rounds `exp` differently move f64 results by ~10⁻¹⁵, far below the f16 step of 5·10⁻⁴ the
//! inscatter is stored with — anything above 10⁻⁵ is a real change to the bake.

use skylut::{load_luts, Atmosphere, Sky};
use skylut_baker::bake::MultipleOptions;
use skylut_baker::{bake_cpu, BakeOptions};
use std::path::Path;

fn close(name: &str, committed: &[[f32; 3]], baked: &[[f32; 3]]) {
    assert_eq!(committed.len(), baked.len(), "{name}: sizes differ");
    let max = baked.iter().flatten().fold(0.0f32, |m, v| m.max(*v)) as f64;
    for (i, (a, b)) in committed.iter().zip(baked).enumerate() {
        for c in 0..3 {
            let (a, b) = (a[c] as f64, b[c] as f64);
            assert!(
                (a - b).abs() <= 1e-5 * b.abs() + 1e-9 * max,
                "{name}[{i}][{c}]: committed {a} vs freshly baked {b} — re-bake runtime/luts/earth (see runtime/luts/README.md)"
            );
        }
    }
}

#[test]
fn committed_default_tables_match_a_fresh_bake() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../runtime/luts/earth");
    let committed = load_luts(&dir).expect("runtime/luts/earth must load");
    // What `skylut bake --preset earth --backend cpu` bakes: the default sizes with the default
    // orders of multiple scattering.
    let options = BakeOptions { multiple: MultipleOptions::default_orders(), ..BakeOptions::default() };
    let (baked, _) = bake_cpu(&Atmosphere::earth(), &options);
    assert_eq!(committed.atmosphere(), baked.atmosphere());
    assert_eq!(committed.sizes(), baked.sizes(), "runtime/luts/earth was baked with other sizes than the defaults");
    assert_eq!(committed.precision(), baked.precision());
    close("optical_depth", committed.optical_depth(), baked.optical_depth());
    close("rayleigh", committed.rayleigh(), baked.rayleigh());
    close("mie", committed.mie(), baked.mie());
    let (m, b) = (committed.multiple().expect("committed set has multiple scattering"), baked.multiple().unwrap());
    assert_eq!((m.method, m.sizes, m.irradiance_sizes), (b.method, b.sizes, b.irradiance_sizes));
    close("multiple", &m.radiance, &b.radiance);
    close("irradiance", &m.irradiance, &b.irradiance);
    let total: u64 = skylut::format::TABLE_FILES.iter().map(|f| std::fs::metadata(dir.join(f)).unwrap().len()).sum();
    assert!(total <= 4 << 20, "runtime/luts/earth is {total} bytes, over the 4 MiB budget");
    // The embedded copy is the same data.
    assert_eq!(Sky::earth().luts(), &committed);
}
