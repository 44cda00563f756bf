//! Atmospheres at the edges of what the baker accepts, shared by `stability.rs` and
//! `extremes.rs`, plus the small bake both use.

#![allow(dead_code)]

use skylut::{Atmosphere, DensityProfile, IrradianceSizes, Luts, LutSizes, MultipleMethod, MultipleSizes, Precision, RaySample};
use skylut_baker::bake::MultipleOptions;
use skylut_baker::{bake_cpu, BakeOptions, Samples};

/// Tables small enough to bake on two cores in well under a second per atmosphere.
pub const SMALL_SIZES: LutSizes =
    LutSizes { optical_depth_mu: 32, optical_depth_r: 8, inscatter_nu: 2, inscatter_mu_s: 8, inscatter_mu: 16, inscatter_r: 4 };

/// Sample counts of the small bakes and of reference queries in property tests (the converged
/// `Samples::REFERENCE` costs ~0.1 s per query).
pub const SMALL_SAMPLES: Samples = Samples { optical_depth: 64, view: 16, sun: 16 };

pub fn small_options(precision: Precision) -> BakeOptions {
    BakeOptions { sizes: SMALL_SIZES, precision, samples: SMALL_SAMPLES, ..BakeOptions::default() }
}

/// [`small_options`] with multiple scattering by `method` on small tables (a coarse 4-band
/// gathering sphere: 32 directions).
pub fn small_multiple_options(precision: Precision, method: MultipleMethod) -> BakeOptions {
    let multiple = MultipleOptions {
        method: Some(method),
        sizes: MultipleSizes { nu: 2, mu_s: 8, mu: 16, r: 4 },
        irradiance_sizes: IrradianceSizes { mu_s: 8, r: 4 },
        directions: 4,
        psi_size: 8,
    };
    BakeOptions { multiple, ..small_options(precision) }
}

pub fn small_luts(atmosphere: &Atmosphere) -> Luts {
    bake_cpu(atmosphere, &small_options(Precision::Half)).0
}

/// No air at all: every scattering and absorption coefficient 0.
pub fn vacuum() -> Atmosphere {
    Atmosphere {
        rayleigh_scattering: [0.0; 3],
        mie_scattering: [0.0; 3],
        mie_extinction: [0.0; 3],
        absorption_extinction: [0.0; 3],
        ..Atmosphere::earth()
    }
}

/// A thin, dusty Mars-like atmosphere. Plausible values, not a fit:
/// - radius 3 389.5 km (mean volumetric radius, NASA Mars fact sheet); top 100 km up
///   (about nine scale heights);
/// - Rayleigh: surface pressure ~610 Pa over g = 3.71 m s⁻² gives ~1/60 of Earth's air
///   mass per m², CO₂'s larger molecular mass (44 vs 29) ~1/95 of its molecules, which CO₂'s
///   ~2.4× larger cross-section only partly offsets: take Earth's β_R / 100, with a scale
///   height of 11.1 km (RT/Mg at ~210 K, the fact sheet's value);
/// - dust as Mie: a typical clear-season visible optical depth τ ≈ 0.5 (MER Pancam, Lemmon et
///   al. 2004, Science 306) spread over the same 11 km scale height gives β_ext = τ/H ≈ 4.5·10⁻⁵
///   m⁻¹ at the ground; single-scattering albedo ≈ 0.97 red, 0.93 green, 0.80 blue (dust absorbs
///   blue; after Wolff et al. 2009, JGR 114); asymmetry g ≈ 0.65 (Tomasko et al. 1999,
///   JGR 104) with Henyey–Greenstein; no ozone to speak of;
/// - sunlight: Earth's over 1.524² (mean heliocentric distance 1.524 AU) ≈ 0.43×.
pub fn mars() -> Atmosphere {
    let earth = Atmosphere::earth();
    let beta_ext = 0.5 / 11_100.0;
    let albedo = [0.97, 0.93, 0.80];
    Atmosphere {
        bottom_radius: 3_389_500.0,
        top_radius: 3_489_500.0,
        rayleigh_scattering: earth.rayleigh_scattering.map(|b| b / 100.0),
        rayleigh_density: DensityProfile::Exponential { scale_height: 11_100.0 },
        mie_scattering: albedo.map(|w| w * beta_ext),
        mie_extinction: [beta_ext; 3],
        mie_density: DensityProfile::Exponential { scale_height: 11_100.0 },
        mie_g: 0.65,
        mie_phase: skylut::MiePhase::HenyeyGreenstein,
        ozone_enabled: false,
        solar_irradiance: earth.solar_irradiance.map(|e| e / (1.524f64 * 1.524)),
        ..earth
    }
}

/// Earth with every scattering and absorption coefficient multiplied by `factor`: with
/// 100, the vertical optical depth is ~130 in blue and the horizontal ones beyond 10⁴.
pub fn dense(factor: f64) -> Atmosphere {
    let earth = Atmosphere::earth();
    Atmosphere {
        rayleigh_scattering: earth.rayleigh_scattering.map(|b| b * factor),
        mie_scattering: earth.mie_scattering.map(|b| b * factor),
        mie_extinction: earth.mie_extinction.map(|b| b * factor),
        absorption_extinction: earth.absorption_extinction.map(|b| b * factor),
        ..earth
    }
}

/// A 1 km planet with 300 m of Earth's air on it (the ozone tent lies above its top).
pub fn tiny_planet() -> Atmosphere {
    Atmosphere { bottom_radius: 1000.0, top_radius: 1300.0, ..Atmosphere::earth() }
}

/// A 70 000 km planet (about Jupiter's radius) with Earth's air, 100 km deep.
pub fn huge_planet() -> Atmosphere {
    Atmosphere { bottom_radius: 70_000_000.0, top_radius: 70_100_000.0, ..Atmosphere::earth() }
}

/// Earth's air with Rayleigh and Mie scale heights of 10 m under Earth's 100 km top: the
/// density at the top is e⁻¹⁰⁰⁰⁰, which underflowed the inscatter normalization's model (NaN
/// and ∞ texels, CPU and GPU) and the Exponential aerial mode's closed-form columns (NaN).
pub fn steep() -> Atmosphere {
    Atmosphere {
        rayleigh_density: DensityProfile::Exponential { scale_height: 10.0 },
        mie_density: DensityProfile::Exponential { scale_height: 10.0 },
        ..Atmosphere::earth()
    }
}

/// Every atmosphere of the stability tests, named ([`ATMOSPHERES`] of them).
pub const ATMOSPHERES: usize = 9;

pub fn all() -> Vec<(&'static str, Atmosphere)> {
    vec![
        ("earth", Atmosphere::earth()),
        ("paper", Atmosphere::paper()),
        ("vacuum", vacuum()),
        ("mars", mars()),
        ("dense10", dense(10.0)),
        ("dense100", dense(100.0)),
        ("tiny", tiny_planet()),
        ("huge", huge_planet()),
        ("steep", steep()),
    ]
}

/// Finite, non-negative radiance and transmittance in [0, 1].
pub fn check_sample(what: &str, s: &RaySample) -> Result<(), String> {
    for c in 0..3 {
        if !(s.radiance[c].is_finite() && s.radiance[c] >= 0.0) {
            return Err(format!("{what}: radiance {:?}", s.radiance));
        }
        if !(s.transmittance[c].is_finite() && (0.0..=1.0).contains(&s.transmittance[c])) {
            return Err(format!("{what}: transmittance {:?}", s.transmittance));
        }
    }
    Ok(())
}

pub fn assert_sample(what: &str, s: &RaySample) {
    if let Err(e) = check_sample(what, s) {
        panic!("{e}");
    }
}

/// Every value finite and ≥ 0.
pub fn check_non_negative(what: &str, values: &[f64]) -> Result<(), String> {
    if values.iter().all(|v| v.is_finite() && *v >= 0.0) {
        Ok(())
    } else {
        Err(format!("{what}: {values:?}"))
    }
}

/// Every texel of every table (the multiple-scattering ones too, when the set has them)
/// finite and ≥ 0.
pub fn check_tables(what: &str, luts: &Luts) -> Result<(), String> {
    let bad = |v: &f32| !(v.is_finite() && *v >= 0.0);
    if let Some(i) = luts.optical_depth().iter().position(|t| t.iter().any(bad)) {
        return Err(format!("{what}: optical depth texel {i} = {:?}", luts.optical_depth()[i]));
    }
    if let Some(i) = luts.rayleigh_column().iter().position(bad) {
        return Err(format!("{what}: Rayleigh column texel {i} = {}", luts.rayleigh_column()[i]));
    }
    for (name, table) in [("rayleigh", luts.rayleigh()), ("mie", luts.mie())] {
        if let Some(i) = table.iter().position(|t| t.iter().any(bad)) {
            return Err(format!("{what}: {name} inscatter texel {i} = {:?}", table[i]));
        }
    }
    if let Some(m) = &luts.multiple() {
        for (name, table) in [("multiple radiance", &m.radiance), ("sky irradiance", &m.irradiance)] {
            if let Some(i) = table.iter().position(|t| t.iter().any(bad)) {
                return Err(format!("{what}: {name} texel {i} = {:?}", table[i]));
            }
        }
    }
    Ok(())
}
