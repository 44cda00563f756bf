//! Extremes of the input domain give finite, non-negative values from both the tables and the
//! reference: viewer exactly on the ground and exactly at the top, view straight up, exactly
//! horizontal and straight down, sun at the zenith, at the horizon and beyond the covered
//! range (where the tables give exactly 0), and segments of zero and huge length.

use skylut::{Atmosphere, Luts, LutSizes, Precision, RaySample};
use skylut_baker::reference::sky_sample;
use skylut_baker::{bake_cpu, BakeOptions, Samples};

fn small_luts(atmosphere: &Atmosphere) -> Luts {
    let options = BakeOptions {
        sizes: LutSizes { optical_depth_mu: 32, optical_depth_r: 8, inscatter_nu: 2, inscatter_mu_s: 8, inscatter_mu: 16, inscatter_r: 4 },
        precision: Precision::Half,
        samples: Samples { optical_depth: 64, view: 16, sun: 16 },
        ..BakeOptions::default()
    };
    bake_cpu(atmosphere, &options).0
}

fn assert_sane(what: &str, s: &RaySample) {
    for c in 0..3 {
        assert!(s.radiance[c].is_finite() && s.radiance[c] >= 0.0, "{what}: radiance {:?}", s.radiance);
        assert!(
            s.transmittance[c].is_finite() && (0.0..=1.0).contains(&s.transmittance[c]),
            "{what}: transmittance {:?}",
            s.transmittance
        );
    }
}

#[test]
fn extreme_queries_are_finite_and_non_negative() {
    for atmosphere in [Atmosphere::earth(), Atmosphere::paper()] {
        let luts = small_luts(&atmosphere);
        let top = atmosphere.top_radius - atmosphere.bottom_radius;
        let samples = Samples { optical_depth: 128, view: 32, sun: 32 };
        for height in [0.0, 1e-3, top - 1e-3, top] {
            for view_zenith in [0.0, 45.0, 89.999, 90.0, 90.001, 95.0, 135.0, 180.0] {
                for sun_zenith in [0.0, 60.0, 90.0, 95.0, 102.0, 110.0, 180.0] {
                    for azimuth in [0.0, 90.0, 180.0] {
                        let mu = f64::cos(f64::to_radians(view_zenith));
                        let mu_s = f64::cos(f64::to_radians(sun_zenith));
                        let nu = skylut::geometry::view_sun_cosine(mu, mu_s, f64::to_radians(azimuth));
                        let what = format!("h {height} view {view_zenith} sun {sun_zenith} az {azimuth}");
                        let lut = luts.sample(height, mu, mu_s, nu, None);
                        assert_sane(&format!("lut {what}"), &lut);
                        if sun_zenith > atmosphere.max_sun_zenith_deg {
                            assert_eq!(lut.radiance, [0.0; 3], "{what}: beyond the covered sun range the tables give 0");
                        }
                        for distance in [None, Some(0.0), Some(1.0), Some(1e12)] {
                            assert_sane(&format!("lut {what} d {distance:?}"), &luts.sample(height, mu, mu_s, nu, distance));
                        }
                        if azimuth == 0.0 {
                            assert_sane(&format!("reference {what}"), &sky_sample(&atmosphere, height, mu, mu_s, nu, None, samples));
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn zero_distance_gives_no_inscatter_and_full_transmittance() {
    let atmosphere = Atmosphere::earth();
    let luts = small_luts(&atmosphere);
    let (mu, mu_s) = (0.3, 0.7);
    let s = luts.sample(1000.0, mu, mu_s, mu * mu_s, Some(0.0));
    assert_eq!(s.transmittance, [1.0; 3]);
    assert_eq!(s.radiance, [0.0; 3]);
    let r = sky_sample(&atmosphere, 1000.0, mu, mu_s, mu * mu_s, Some(0.0), Samples::BAKE);
    assert_eq!(r.transmittance, [1.0; 3]);
    assert_eq!(r.radiance, [0.0; 3]);
}

#[test]
fn heights_outside_the_atmosphere_are_clamped() {
    let atmosphere = Atmosphere::earth();
    let luts = small_luts(&atmosphere);
    let top = atmosphere.top_radius - atmosphere.bottom_radius;
    let (mu, mu_s, nu) = (-0.2, 0.5, 0.1);
    assert_eq!(luts.sample(-50.0, mu, mu_s, nu, None), luts.sample(0.0, mu, mu_s, nu, None));
    assert_eq!(luts.sample(top + 5e5, mu, mu_s, nu, None), luts.sample(top, mu, mu_s, nu, None));
}
