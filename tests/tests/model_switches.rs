//! The model switches (Mie, ozone, sun attenuation) are plain config fields that both bake
//! backends honour.

use skylut::{Atmosphere, LutSizes, Precision};
use skylut_baker::{bake_cpu, bake_gpu, BakeOptions, Samples};

fn options() -> BakeOptions {
    BakeOptions {
        sizes: LutSizes { optical_depth_mu: 32, optical_depth_r: 8, inscatter_nu: 2, inscatter_mu_s: 8, inscatter_mu: 16, inscatter_r: 4 },
        precision: Precision::Float,
        samples: Samples { optical_depth: 128, view: 16, sun: 16 },
        ..BakeOptions::default()
    }
}

#[test]
fn switches_change_what_they_should() {
    let earth = Atmosphere::earth();
    let (base, _) = bake_cpu(&earth, &options());
    let gpu = skylut_baker::gpu::gpu_for_tests();

    let no_mie = Atmosphere { mie_enabled: false, ..earth.clone() };
    let (luts, _) = bake_cpu(&no_mie, &options());
    assert!(!luts.has_mie() && luts.mie().is_empty(), "Mie off: no Mie table");
    assert!(luts.rayleigh().iter().flatten().any(|v| *v > 0.0));
    if let Some(gpu) = &gpu {
        let (g, _) = bake_gpu(gpu, &no_mie, &options()).unwrap();
        assert!(!g.has_mie(), "GPU: Mie off, no Mie table");
    }

    // Ozone off: the zenith optical depth from the ground (texel 0) loses exactly the ozone
    // column, β_O·15 km (the tent's area), to the quadrature's accuracy (the tent's kinks,
    // ≤ 10⁻⁴ of the column at 128 intervals).
    let no_ozone = Atmosphere { ozone_enabled: false, ..earth.clone() };
    let (luts, _) = bake_cpu(&no_ozone, &options());
    for c in 0..3 {
        let lost = (base.optical_depth()[0][c] - luts.optical_depth()[0][c]) as f64;
        let column = earth.absorption_extinction[c] * 15_000.0;
        assert!((lost / column - 1.0).abs() < 1e-3, "channel {c}: ozone column {lost} vs {column}");
    }

    // Sun attenuation off (the seed paper's eq. 5): sunlight reaches every point unattenuated,
    // so there is more inscatter everywhere the sun is up, never less. Compared on the sky rows
    // as the single scattering S the stored values decode to (each set by its own
    // normalization: the sun-attenuated model attenuates the sunlight only where the
    // atmosphere does).
    let bright = Atmosphere { sun_attenuation: false, ..earth.clone() };
    let (luts, _) = bake_cpu(&bright, &options());
    let [w, h, _] = options().sizes.inscatter_extent();
    let sky = |i: &usize| (*i as u32 / w) % h >= h / 2;
    let decoded = |set: &skylut::Luts, i: usize| {
        let planet = set.planet();
        let i = i as u32;
        let t = skylut::mapping::inscatter_texel(&planet, [i % w, (i / w) % h, i / (w * h)], &set.sizes());
        let n = skylut::normalization::inscatter_normalization(&set.normalization_model(), &|r, mu| set.optical_depth_to_top(r, mu), t.r, t.mu, t.mu_s, t.nu, t.ray_hits_ground, t.ray_length);
        set.rayleigh()[i as usize][2] as f64 * n.rayleigh[2]
    };
    let pairs: Vec<_> = (0..luts.rayleigh().len()).filter(sky).map(|i| (decoded(&luts, i), decoded(&base, i))).collect();
    let more = pairs.iter().filter(|(a, b)| *a > *b * 1.001).count();
    let less = pairs.iter().filter(|(a, b)| *a < *b * 0.999).count();
    assert!(more > pairs.len() / 4 && less == 0, "more {more}, less {less} of {}", pairs.len());
}
