//! Physics sanity of the CPU API on the default Earth tables: checks that a wrong
//! implementation (swapped channels, missing sun attenuation, a broken phase function, a
//! viewer in space not moved to the atmosphere) fails.

use skylut::Sky;
use skylut::glam::Vec3;

/// Direction from a zenith angle and an azimuth (degrees, from north towards east), ENU frame.
fn dir(zenith_deg: f32, azimuth_deg: f32) -> Vec3 {
    let (z, a) = (zenith_deg.to_radians(), azimuth_deg.to_radians());
    Vec3::new(z.sin() * a.sin(), z.sin() * a.cos(), z.cos())
}

fn blue_over_red(v: Vec3) -> f32 {
    v.z / v.x
}

#[test]
fn noon_zenith_is_bluer_than_the_horizon() {
    let sky = Sky::earth();
    let sun = dir(10.0, 180.0);
    let zenith = sky.sky_radiance(0.0, Vec3::Z, sun);
    let horizon = sky.sky_radiance(0.0, dir(89.0, 0.0), sun);
    assert!(blue_over_red(zenith) > 1.5 * blue_over_red(horizon), "zenith {zenith}, horizon {horizon}");
    assert!(zenith.z > zenith.y && zenith.y > zenith.x, "the clear zenith sky is blue: {zenith}");
}

#[test]
fn sunset_reddens_the_sun_and_the_horizon_towards_it() {
    let sky = Sky::earth();
    let sun = dir(89.0, 270.0);
    let towards = sky.sky_radiance(0.0, dir(88.0, 270.0), sun);
    let same_at_noon = sky.sky_radiance(0.0, dir(88.0, 270.0), dir(10.0, 270.0));
    assert!(blue_over_red(towards) < 0.5 * blue_over_red(same_at_noon), "sunset {towards}, noon {same_at_noon}");
    // Forward (Mie) scattering: the horizon towards the setting sun outshines the opposite one.
    let away = sky.sky_radiance(0.0, dir(88.0, 90.0), sun);
    assert!(towards.x > 2.0 * away.x, "towards the sun {towards}, away {away}");
    let noon_sun = sky.sun_radiance(0.0, dir(0.0, 0.0));
    let setting_sun = sky.sun_radiance(0.0, sun);
    assert!(blue_over_red(setting_sun) < 0.1 * blue_over_red(noon_sun), "setting {setting_sun}, noon {noon_sun}");
}

#[test]
fn the_sun_is_dimmer_at_85_degrees_than_at_the_zenith() {
    let sky = Sky::earth();
    let zenith = sky.sun_irradiance(0.0, Vec3::Z);
    let low = sky.sun_irradiance(0.0, dir(85.0, 0.0));
    for c in 0..3 {
        assert!(low[c] < 0.8 * zenith[c], "channel {c}: {low} vs {zenith}");
    }
    // At the zenith the sun keeps most of its light: τ ≈ 0.03–0.33 (red–blue) plus ozone.
    let e = sky.atmosphere().solar_irradiance;
    assert!(zenith.x > 0.9 * e[0] as f32 && zenith.z > 0.6 * e[2] as f32, "{zenith}");
}

#[test]
fn viewers_at_the_ground_the_top_and_in_space() {
    let sky = Sky::earth();
    let top = (sky.atmosphere().top_radius - sky.atmosphere().bottom_radius) as f32;
    let sun = dir(40.0, 0.0);
    for height in [0.0, top, 1.0e6] {
        for zenith in [0.0, 60.0, 89.9, 90.0, 90.1, 100.0, 120.0, 180.0] {
            let view = dir(zenith, 30.0);
            let s = sky.sample(height, view, sun, None);
            for c in 0..3 {
                assert!(s.radiance[c].is_finite() && s.radiance[c] >= 0.0, "h {height} z {zenith}: {:?}", s.radiance);
                assert!((0.0..=1.0).contains(&s.transmittance[c]), "h {height} z {zenith}: {:?}", s.transmittance);
            }
        }
    }
    // From 1000 km the Earth fills the view below ~60° nadir angle: straight down hits the
    // ground through the whole atmosphere, like a viewer at the top.
    let down_space = sky.sky_radiance(1.0e6, -Vec3::Z, sun);
    let down_top = sky.sky_radiance(top, -Vec3::Z, sun);
    assert!((down_space - down_top).abs().max_element() <= 1e-6 * down_top.max_element());
    assert!(sky.view_hits_ground(1.0e6, -Vec3::Z));
}

#[test]
fn from_space_the_limb_is_a_thin_blue_shell() {
    let sky = Sky::earth();
    let a = sky.atmosphere();
    let height = 1.0e6_f64;
    let r = a.bottom_radius + height;
    // Zenith angle of the planet's limb seen from 1000 km: sin(θ) = R / r.
    let limb = 180.0 - (a.bottom_radius / r).asin().to_degrees();
    let sun = dir(60.0, 0.0); // sun lighting the limb from the side the viewer looks at
    let just_above = sky.sky_radiance(height as f32, dir((limb - 0.3) as f32, 0.0), sun);
    assert!(just_above.z > just_above.x && just_above.z > 1e-3, "the shell just above the limb is blue: {just_above}");
    // Well above the top of the atmosphere's limb (θ_top: sin = top / r): black space.
    let top_limb = 180.0 - (a.top_radius / r).asin().to_degrees();
    let space = sky.sky_radiance(height as f32, dir((top_limb - 1.0) as f32, 0.0), sun);
    assert_eq!(space, Vec3::ZERO, "beyond the atmosphere's limb there is nothing");
}
