//! The re-implementation of Bruneton 2017's first order (`skylut_baker::bruneton`): its CPU
//! lookup of the tables its WGSL passes write, and its agreement with the float64 reference.
//!
//! GPU tests follow `skylut_baker::gpu::gpu_for_tests()`: without an adapter they print
//! `skipping` and pass, except with `CI=true`, where they fail.

use skylut::{Atmosphere, Precision};
use skylut_baker::accuracy::{relative_errors, ErrorStats};
use skylut_baker::eval::{LOW_SUN_QUERIES, STANDARD_QUERIES};
use skylut_baker::bruneton::{bake_bruneton, BrunetonTables, SCATTERING_SIZE, TRANSMITTANCE_SIZE};
use std::path::Path;

fn tables() -> Option<BrunetonTables> {
    let gpu = skylut_baker::gpu::gpu_for_tests()?;
    println!("adapter {}", gpu.describe());
    let (tables, times) = bake_bruneton(&gpu, &Atmosphere::earth(), Precision::Half).expect("Bruneton's passes run");
    println!("passes {:?}, readback {:?}", times.passes, times.readback);
    Some(tables)
}

/// Texel by texel (every texel of the transmittance table, every 3rd of the scattering
/// tables), the lookup at what the texel stands for (the Rust decoding, twin of the WGSL one)
/// must return the texel: the lookup's coordinate mapping inverts the decoding and lands on
/// the texel's centre, where linear filtering weighs only that texel and the ν lerp only its
/// slice. Tolerance 10⁻⁵ relative: at a centre the weights differ from 0/1 only by the f64
/// rounding of the coordinates (~10⁻¹³ of a texel), which also leaves 10⁻¹³ of a neighbour in
/// a texel that is 0 (view rays wholly in the Earth's shadow): hence the absolute floor of
/// 10⁻¹⁰ of the table's largest value.
#[test]
fn lookup_at_texel_centres_returns_the_texels() {
    let Some(t) = tables() else { return };
    let largest = |table: &[[f32; 3]]| table.iter().flatten().fold(0.0f64, |m, v| m.max(*v as f64));
    let check = |what: &str, got: [f64; 3], want: [f32; 3], max: f64, at: String| {
        for c in 0..3 {
            let want = want[c] as f64;
            let err = (got[c] - want).abs();
            assert!(err <= 1e-5 * want.abs() + 1e-10 * max, "{what} at {at}: lookup {} vs texel {want}", got[c]);
        }
    };
    for y in 0..TRANSMITTANCE_SIZE[1] {
        for x in 0..TRANSMITTANCE_SIZE[0] {
            let (r, mu) = t.transmittance_texel([x, y]);
            let want = t.transmittance[(x + TRANSMITTANCE_SIZE[0] * y) as usize];
            check("transmittance", t.transmittance_to_top(r, mu), want, 1.0, format!("[{x}, {y}] (r {r}, mu {mu})"));
        }
    }
    let [w, h, d] = SCATTERING_SIZE;
    let (max_rayleigh, max_mie) = (largest(&t.rayleigh), largest(&t.mie));
    let mut checked = 0;
    for i in (0..w * h * d).step_by(3) {
        let texel = [i % w, (i / w) % h, i / (w * h)];
        let s = t.scattering_texel(texel);
        let index = BrunetonTables::scattering_index(texel);
        for (what, table, max) in [("rayleigh", &t.rayleigh, max_rayleigh), ("mie", &t.mie, max_mie)] {
            let got = t.scattering(table, s.r, s.mu, s.mu_s, s.nu, s.hits_ground);
            check(what, got, table[index], max, format!("{texel:?} ({s:?})"));
        }
        checked += 1;
    }
    println!("{checked} scattering texels and every transmittance texel round-trip");
}

/// By day (sun zenith ≤ 60°, the eval's main query set and its float64 reference, cached in
/// docs/accuracy/reference.csv) his tables (half storage, as his demo) must agree with the
/// reference: RMS ≤ 2 %, p99 ≤ 8 %, max ≤ 20 %. Both integrate the same single scattering of
/// the same atmosphere, so the difference is his method's error, dominated by his quadrature:
/// 50 trapezoid intervals per view ray are 2 km steps on a vertical ray from the ground,
/// against Mie's 1.2 km scale height, and the trapezoid rule overestimates ∫e^{−s/H} by
/// ≈ (h/H)²/12 ≈ 23 % there (Rayleigh's 8 km: 0.5 %) — measured max 14.5 % in red, where Mie is
/// about half of the sky, RMS 1.5 %, p99 5.2 %. The rest (transmittance from a 256 × 64
/// table, linear interpolation over 8 ν slices and 32 × 128 × 32 texels, half storage 2⁻¹¹)
/// is smaller. A wrong mapping (an axis flipped or off by a texel) gives errors of tens of %
/// by day and fails this. Channels whose reference is below 10⁻⁶ W m⁻² sr⁻¹ nm⁻¹
/// (`eval::TWILIGHT_FLOOR`, black to the eye) are left out: by day only viewers near the top
/// looking up, whose ray to the top (~1 km from 99 km) his r axis interpolates between rows
/// 6 km apart (measured +30–40 % on values ~10⁻⁸).
///
/// Also left out of the assertion, and checked apart: rays to the ground from below his second
/// r row (≈ 105 m). His r axis puts its first row at the ground, where every ray to the ground
/// has length 0, so such a ray is interpolated between 0 and a ray ~10× longer at the second
/// row: from 10 m looking down his tables give ~3× the reference (measured up to +222 %).
/// That is his parameterization, not this lookup: asserted as a largest ratio of at least 2
/// over them, so that a change that hides it is seen.
#[test]
fn agrees_with_the_reference_by_day() {
    let Some(t) = tables() else { return };
    let atmosphere = Atmosphere::earth();
    let (queries, reference) = {
        // Read only: a stale cache is recomputed in memory (slow) rather than rewritten by a test.
        let cache = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/accuracy/reference.csv");
        skylut_baker::eval::reference_set_read_only(&atmosphere, STANDARD_QUERIES, LOW_SUN_QUERIES, &cache).expect("reference set")
    };
    let (mut kept, mut low_ground) = (Vec::new(), Vec::new());
    for (q, want) in queries.iter().zip(&reference).take(STANDARD_QUERIES) {
        if q.sun_zenith_deg > 60.0 {
            continue;
        }
        let got = t.query_sample(q).radiance;
        if t.low_ray_to_ground(q) {
            low_ground.extend((0..3).filter(|&c| want.radiance[c] > 0.0).map(|c| got[c] / want.radiance[c]));
        } else {
            kept.extend(relative_errors(got, want.radiance, skylut_baker::eval::TWILIGHT_FLOOR));
        }
    }
    let stats = ErrorStats::of(&kept);
    let largest_ratio = low_ground.iter().fold(0.0f64, |m, r| m.max(*r));
    println!("sun zenith <= 60°: {stats}; {} channels of rays to the ground from below his second r row: largest ratio {largest_ratio:.2}", low_ground.len());
    assert!(stats.count > 1000, "{stats}");
    assert!(stats.rms <= 0.02 && stats.p99 <= 0.08 && stats.max <= 0.20, "{stats}");
    assert!(largest_ratio >= 2.0, "{largest_ratio}");
}



/// His pass with the transmittance through the sampler (`TransmittanceFiltering::Sampler`, the
/// variant the bake bench also times) computes the same tables as with the loads, up to the
/// half-float copy of the transmittance it samples (2⁻¹¹ ≈ 4.9·10⁻⁴ relative per read, a few
/// reads per node) and the sampler's own filtering arithmetic (reduced-precision weights on many
/// devices): on the texels that matter (≥ 10⁻⁶ of the table's largest) the median relative
/// difference must be ≤ 10⁻³ and 90 % of them within 3·10⁻³ (measured on lavapipe: median
/// 3.3·10⁻⁴, p90 5.8·10⁻⁴). A few differ much more — where his ray transmittance is a ratio of
/// two nearly equal reads (rays grazing the ground), which amplifies any read's error; the
/// bench's horizon groups show it — so no max is asserted. A pass that read the wrong texture
/// or coordinates would differ by tens of % almost everywhere.
#[test]
fn sampler_variant_computes_the_same_tables() {
    let Some(gpu) = skylut_baker::gpu::gpu_for_tests() else { return };
    let atmosphere = Atmosphere::earth();
    let bake = |filtering| skylut_baker::bruneton::bake_bruneton_with(&gpu, &atmosphere, Precision::Float, filtering).expect("Bruneton's passes run").0;
    let loads = bake(skylut_baker::bruneton::TransmittanceFiltering::Loads);
    let sampled = bake(skylut_baker::bruneton::TransmittanceFiltering::Sampler);
    for (what, a, b) in [("rayleigh", &loads.rayleigh, &sampled.rayleigh), ("mie", &loads.mie, &sampled.mie)] {
        let max = a.iter().flatten().fold(0.0f32, |m, v| m.max(*v));
        let mut diffs: Vec<f64> = a
            .iter()
            .zip(b.iter())
            .flat_map(|(x, y)| (0..3).map(move |c| (x[c] as f64, y[c] as f64)))
            .filter(|(x, _)| *x >= 1e-6 * max as f64)
            .map(|(x, y)| (y - x).abs() / x)
            .collect();
        diffs.sort_by(f64::total_cmp);
        let (median, p90) = (diffs[diffs.len() / 2], diffs[diffs.len() * 9 / 10]);
        println!("{what}: median {median:.2e}, p90 {p90:.2e}, max {:.2e} over {}", diffs[diffs.len() - 1], diffs.len());
        assert!(median <= 1e-3 && p90 <= 3e-3, "{what}: median {median}, p90 {p90}");
    }
}
