//! The CPU API an application calls: sky radiance, transmittance and sunlight for a viewer
//! anywhere from the ground to space.
//!
//! Directions are `glam::Vec3` in the viewer's local frame with **z up** (x east, y north is
//! the convention of [`crate::sun`], but any right-handed frame with z up works); they need not
//! be normalized. Heights are metres above the ground. Radiance is W m⁻² sr⁻¹ nm⁻¹ and
//! irradiance W m⁻² nm⁻¹, per RGB channel at 680/550/440 nm.
//!
//! A viewer above the top of the atmosphere is moved along its ray to where the ray enters
//! the atmosphere; a ray that misses the atmosphere sees no sky (radiance 0, transmittance 1).
//! A viewer below the ground is clamped to it.

use crate::aerial::{aerial_perspective, AerialError, AerialMode, AerialPerspective};
use crate::atmosphere::Atmosphere;
use crate::format::{load_luts, LutError};
use crate::geometry::{horizon_mu, ray_hits_ground, sun_visible_fraction, view_sun_cosine};
use crate::mapping::Planet;
use crate::lut::{Luts, RaySample};
use crate::sky_f32::HotPath;
use crate::sky_view::SkyViewLut;
use glam::{DVec3, Vec3};
use std::path::Path;

/// Baked tables ready to sample.
#[derive(Clone, Debug)]
pub struct Sky {
    luts: Luts,
    /// `luts.planet()`, computed once (the hot paths look tables up without rebuilding it).
    planet: Planet,
    /// The per-set constants of the f32 hot path (`sky_radiance`, `transmittance`).
    hot: HotPath,
}

/// A view ray moved into the atmosphere: see [`atmosphere_entry`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Entry {
    /// Height of the (possibly advanced) viewer, m, in [0, top − bottom].
    pub height: f64,
    /// View zenith cosine there.
    pub mu: f64,
    /// Sun zenith cosine there.
    pub mu_s: f64,
    /// View–sun cosine (unchanged along the ray).
    pub nu: f64,
    /// Distance travelled from the real viewer to the entry point (m).
    pub advanced: f64,
}

/// Moves a viewer at `height` (m; below the ground clamps to it) looking along `view`, sun
/// towards `sun` (ENU, any length), to where its ray enters the atmosphere if it is above the
/// top; `None` if the ray never enters it.
pub fn atmosphere_entry(a: &Atmosphere, height: f64, view: DVec3, sun: DVec3) -> Option<Entry> {
    let view = view.normalize_or(DVec3::Z);
    let sun = sun.normalize_or(DVec3::Z);
    let height = height.max(0.0);
    let r = a.bottom_radius + height;
    let (mu, mu_s, nu) = (view.z, sun.z, view.dot(sun).clamp(-1.0, 1.0));
    if r <= a.top_radius {
        return Some(Entry { height, mu, mu_s, nu, advanced: 0.0 });
    }
    // Nearest intersection with the top sphere: t = −rμ − √((rμ)² − (r² − top²)).
    let discriminant = (r * mu) * (r * mu) - (r - a.top_radius) * (r + a.top_radius);
    if mu >= 0.0 || discriminant < 0.0 {
        return None;
    }
    let t = (-r * mu - discriminant.sqrt()).max(0.0);
    let top = a.top_radius;
    Some(Entry {
        height: top - a.bottom_radius,
        mu: ((r * mu + t) / top).clamp(-1.0, 1.0),
        mu_s: ((r * mu_s + t * nu) / top).clamp(-1.0, 1.0),
        nu,
        advanced: t,
    })
}

impl Sky {
    /// Wraps tables already in memory.
    pub fn new(luts: Luts) -> Sky {
        let planet = luts.planet();
        let hot = HotPath::new(&luts);
        Sky { luts, planet, hot }
    }

    /// The hot path and the tables it reads (unit tests of `sky_f32.rs`).
    #[cfg(test)]
    pub(crate) fn hot_path(&self) -> (&HotPath, &Luts) {
        (&self.hot, &self.luts)
    }

    /// Loads a baked directory (see `docs/FORMAT.md`).
    pub fn load(dir: &Path) -> Result<Sky, LutError> {
        Ok(Sky::new(load_luts(dir)?))
    }

    /// The default Earth tables committed under `runtime/luts/earth`, embedded in the binary
    /// (cargo feature `embedded-luts`, on by default).
    #[cfg(feature = "embedded-luts")]
    pub fn earth() -> Sky {
        static OPTICAL_DEPTH: &[u8] = include_bytes!("../../luts/earth/optical_depth.exr");
        static INSCATTER: &[u8] = include_bytes!("../../luts/earth/inscatter.exr");
        static MULTIPLE: &[u8] = include_bytes!("../../luts/earth/multiple.exr");
        static IRRADIANCE: &[u8] = include_bytes!("../../luts/earth/irradiance.exr");
        let luts = crate::format::load_set_from_bytes("embedded:luts/earth", OPTICAL_DEPTH, INSCATTER, Some((MULTIPLE, IRRADIANCE)))
            .expect("the embedded Earth tables are validated by the test suite");
        Sky::new(luts)
    }

    /// The tables.
    pub fn luts(&self) -> &Luts {
        &self.luts
    }

    /// The atmosphere the tables were baked from.
    pub fn atmosphere(&self) -> &Atmosphere {
        &self.luts.atmosphere
    }

    fn enter(&self, height: f32, view: Vec3, sun: Vec3) -> Option<Entry> {
        atmosphere_entry(&self.luts.atmosphere, height as f64, view.as_dvec3(), sun.as_dvec3())
    }

    /// Radiance and transmittance along a view ray, to the ground or the top, or over its first
    /// `distance` metres. The sun disk is not included.
    pub fn sample(&self, height: f32, view: Vec3, sun: Vec3, distance: Option<f32>) -> RaySample {
        let Some(e) = self.enter(height, view, sun) else {
            return RaySample { radiance: [0.0; 3], transmittance: [1.0; 3] };
        };
        let distance = distance.map(|d| (d as f64 - e.advanced).max(0.0));
        self.luts.sample(e.height, e.mu, e.mu_s, e.nu, distance)
    }

    /// The per-frame sky-view table ([`crate::sky_view`], Hillaire 2020) for a viewer at
    /// `height` and the sun towards `sun`, default size: a precomputation for a fixed sun
    /// whose [`SkyViewLut::radiance`] is one bilinear lookup per view direction.
    pub fn for_sun(&self, height: f32, sun: Vec3) -> SkyViewLut {
        SkyViewLut::new(self, height, sun, crate::sky_view::SKY_VIEW_SIZE)
    }

    /// Sky radiance seen along `view` (W m⁻² sr⁻¹ nm⁻¹), with the phase functions applied,
    /// sun disk excluded: single scattering, plus the orders ≥ 2 when the set has them. The
    /// f32 hot path (`sky_f32.rs`): the radiance of [`Sky::sample`] (the f64 path) to
    /// ≤ 10⁻⁵ relative, several times faster.
    pub fn sky_radiance(&self, height: f32, view: Vec3, sun: Vec3) -> Vec3 {
        self.hot.sky_radiance(&self.luts, height, view, sun)
    }

    /// Transmittance of the view ray to the ground or the top of the atmosphere, or over its
    /// first `distance` metres (dimensionless). Only the optical-depth table is read (one
    /// lookup for a whole ray to the top, two otherwise), in the f32 hot path: the
    /// transmittance of [`Sky::sample`] to ≤ 10⁻⁵ relative.
    pub fn transmittance(&self, height: f32, view: Vec3, distance: Option<f32>) -> Vec3 {
        self.hot.transmittance(&self.luts, height, view, distance)
    }

    /// Whether the view ray hits the ground (after moving a viewer in space to the atmosphere).
    pub fn view_hits_ground(&self, height: f32, view: Vec3) -> bool {
        self.enter(height, view, Vec3::Z).is_some_and(|e| {
            let bottom = self.luts.atmosphere.bottom_radius;
            ray_hits_ground(bottom + e.height, e.mu, bottom)
        })
    }

    /// Solar irradiance reaching the viewer through the atmosphere (W m⁻² nm⁻¹): E_sun times
    /// the transmittance of the sun's ray and the visible fraction of the sun disk above the
    /// horizon. This is the colour and intensity a directional light should use.
    pub fn sun_irradiance(&self, height: f32, sun: Vec3) -> Vec3 {
        let a = &self.luts.atmosphere;
        let sun = sun.as_dvec3().normalize_or(DVec3::Z);
        let height = (height as f64).max(0.0);
        let r = a.bottom_radius + height;
        let mu_s = sun.z;
        let fraction = sun_visible_fraction(r, mu_s, a.bottom_radius, a.sun_angular_radius);
        if fraction <= 0.0 {
            return Vec3::ZERO;
        }
        let transmittance = if r >= a.top_radius && mu_s >= 0.0 {
            [1.0; 3]
        } else {
            let e = self.enter(height as f32, sun.as_vec3(), sun.as_vec3());
            match e {
                None => [1.0; 3],
                Some(e) => {
                    let mu = e.mu.max(horizon_mu(a.bottom_radius + e.height, a.bottom_radius));
                    self.luts.optical_depth_to_top_with(&self.planet, a.bottom_radius + e.height, mu).map(|t| (-t).exp())
                }
            }
        };
        Vec3::new(
            (a.solar_irradiance[0] * transmittance[0] * fraction) as f32,
            (a.solar_irradiance[1] * transmittance[1] * fraction) as f32,
            (a.solar_irradiance[2] * transmittance[2] * fraction) as f32,
        )
    }

    /// Sky light on a horizontal surface at `height` (W m⁻² nm⁻¹): the irradiance from the
    /// whole sky (all baked orders of scattering), without the direct sun
    /// ([`Sky::sun_irradiance`] times the cosine adds that). The ambient light of the ground
    /// and of scene objects. Zero for a set baked without multiple scattering (it has no
    /// irradiance table); heights above the atmosphere read its top.
    pub fn sky_irradiance(&self, height: f32, sun: Vec3) -> Vec3 {
        let a = &self.luts.atmosphere;
        let sun = sun.as_dvec3().normalize_or(DVec3::Z);
        let r = (a.bottom_radius + (height as f64).max(0.0)).min(a.top_radius);
        to_vec3(self.luts.sky_irradiance(r, sun.z))
    }

    /// Mean radiance of the sun disk seen through the atmosphere (W m⁻² sr⁻¹ nm⁻¹): the
    /// transmitted irradiance spread over the disk's solid angle π·α² (α the angular radius).
    /// Multiply by a limb-darkening profile normalized to mean 1 to draw the disk.
    pub fn sun_radiance(&self, height: f32, sun: Vec3) -> Vec3 {
        let alpha = self.luts.atmosphere.sun_angular_radius;
        self.sun_irradiance(height, sun) / (std::f64::consts::PI * alpha * alpha) as f32
    }
}

/// One aerial-perspective query of [`Sky::aerial_perspective`]: named fields instead of
/// positional scalars.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AerialQuery {
    /// Viewer height above the ground (m); above the atmosphere it is moved along the ray to
    /// where the ray enters it, and the distance travelled there counts towards `distance`.
    pub height: f32,
    /// View direction, ENU (any length).
    pub view: Vec3,
    /// Direction towards the sun, ENU (any length).
    pub sun: Vec3,
    /// Distance from the viewer to the scene point along the view ray (m, ≥ 0; +∞ the whole
    /// ray).
    pub distance: f32,
    /// Which approximation ([`AerialMode`]; `Lut` is the tables' own).
    pub mode: AerialMode,
}

impl Sky {
    /// Transmittance T and inscatter L_in of the first `query.distance` metres of the view
    /// ray: a scene point of radiance L₀ there is seen as T·L₀ + L_in. The same rule for a
    /// viewer above the atmosphere as every `Sky` call (moved along the ray to the atmosphere;
    /// a ray that never enters it, or a point before it does, gets T = 1, L_in = 0). A NaN or
    /// negative distance or a non-finite height or direction is an [`AerialError`] naming it.
    pub fn aerial_perspective(&self, query: AerialQuery) -> Result<AerialPerspective, AerialError> {
        let AerialQuery { height, view, sun, distance, mode } = query;
        if distance.is_nan() || distance < 0.0 {
            return Err(AerialError::InvalidDistance(distance as f64));
        }
        for (name, value) in [("height", height), ("view", view.length()), ("sun", sun.length())] {
            if !value.is_finite() {
                return Err(AerialError::InvalidInput { name, value: value as f64 });
            }
        }
        let Some(e) = self.enter(height, view, sun) else { return Ok(AerialPerspective::NONE) };
        let remaining = distance as f64 - e.advanced;
        if remaining <= 0.0 {
            return Ok(AerialPerspective::NONE);
        }
        aerial_perspective(&self.luts, mode, e.height, e.mu, e.mu_s, e.nu, remaining)
    }

    /// [`Sky::sky_radiance`] for many view directions from one viewer and sun: `out[i]` for
    /// `views[i]` (the slices must have the same length, else it panics naming both lengths).
    /// Equal to the scalar calls; what depends only on the viewer and the sun is computed once.
    pub fn sky_radiance_batch(&self, height: f32, views: &[Vec3], sun: Vec3, out: &mut [Vec3]) {
        assert_eq!(views.len(), out.len(), "sky_radiance_batch: {} views, {} outputs", views.len(), out.len());
        self.hot.sky_radiance_batch(&self.luts, height, views, sun, out);
    }

    /// [`Sky::transmittance`] of the whole ray for many view directions from one viewer:
    /// `out[i]` for `views[i]` (same lengths, else it panics naming both). Equal to the scalar
    /// calls.
    pub fn transmittance_batch(&self, height: f32, views: &[Vec3], out: &mut [Vec3]) {
        assert_eq!(views.len(), out.len(), "transmittance_batch: {} views, {} outputs", views.len(), out.len());
        self.hot.transmittance_batch(&self.luts, height, views, out);
    }
}

/// View–sun cosine from zenith angles and relative azimuth (radians): re-exported helper.
pub fn nu_from_angles(view_zenith: f64, sun_zenith: f64, azimuth: f64) -> f64 {
    view_sun_cosine(view_zenith.cos(), sun_zenith.cos(), azimuth)
}

fn to_vec3(v: [f64; 3]) -> Vec3 {
    Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32)
}

#[cfg(all(test, feature = "embedded-luts"))]
mod tests {
    use super::*;

    fn dir(zenith_deg: f32, azimuth_deg: f32) -> Vec3 {
        let (z, a) = (zenith_deg.to_radians(), azimuth_deg.to_radians());
        Vec3::new(z.sin() * a.sin(), z.sin() * a.cos(), z.cos())
    }

    #[test]
    fn embedded_tables_load() {
        let sky = Sky::earth();
        assert_eq!(sky.atmosphere(), &Atmosphere::earth());
    }

    /// The scalar calls cache the last viewer per thread, keyed by the set: alternating two
    /// sets at the same height and sun gives each its own f64 path's values. The second set's
    /// optical depths are doubled, so its viewer (the sunlight at the viewer, which ground
    /// rays use) differs; its Rayleigh table too.
    #[test]
    fn scalar_calls_keep_sets_apart() {
        let a = Sky::earth();
        let mut luts = a.luts().clone();
        luts.rayleigh.iter_mut().flatten().for_each(|v| *v *= 2.0);
        luts.optical_depth.iter_mut().flatten().for_each(|v| *v *= 2.0);
        let b = Sky::new(luts);
        let sun = dir(50.0, 20.0);
        for i in 0..20 {
            let view = dir(i as f32 * 9.0, i as f32 * 17.0);
            for sky in [&a, &b, &a] {
                let full = sky.sample(300.0, view, sun, None);
                let fast = sky.sky_radiance(300.0, view, sun);
                for c in 0..3 {
                    // The hot path's bound (tests/tests/stability.rs).
                    assert!((fast[c] as f64 - full.radiance[c]).abs() <= 1e-5 * full.radiance[c] + 1e-30, "view {view}: {fast} vs {:?}", full.radiance);
                }
            }
        }
        let down = dir(150.0, 0.0);
        assert_ne!(a.sky_radiance(300.0, down, sun), b.sky_radiance(300.0, down, sun));
        assert_ne!(a.transmittance(300.0, down, None), b.transmittance(300.0, down, None));
    }

    #[test]
    fn viewer_in_space_sees_the_atmosphere_from_its_top() {
        let sky = Sky::earth();
        let top = (sky.atmosphere().top_radius - sky.atmosphere().bottom_radius) as f32;
        let sun = dir(30.0, 0.0);
        // Straight down from 1000 km equals straight down from the top.
        let from_space = sky.sample(1_000_000.0, -Vec3::Z, sun, None);
        let from_top = sky.sample(top, -Vec3::Z, sun, None);
        for c in 0..3 {
            assert!((from_space.radiance[c] - from_top.radiance[c]).abs() <= 1e-9 * from_top.radiance[c].max(1e-30));
        }
        // Looking up from space: nothing.
        assert_eq!(sky.sky_radiance(1_000_000.0, Vec3::Z, sun), Vec3::ZERO);
        assert_eq!(sky.transmittance(1_000_000.0, Vec3::Z, None), Vec3::ONE);
    }

    #[test]
    fn aerial_perspective_moves_a_space_viewer_like_every_sky_call() {
        let sky = Sky::earth();
        let top = (sky.atmosphere().top_radius - sky.atmosphere().bottom_radius) as f32;
        let sun = dir(40.0, 10.0);
        let query = |height, distance| AerialQuery { height, view: -Vec3::Z, sun, distance, mode: AerialMode::Lut };
        // 100 km above the top looking down: the first 100 km are empty space.
        let from_space = sky.aerial_perspective(query(top + 100_000.0, 130_000.0)).unwrap();
        let from_top = sky.aerial_perspective(query(top, 30_000.0)).unwrap();
        for c in 0..3 {
            assert!((from_space.transmittance[c] - from_top.transmittance[c]).abs() < 1e-4, "{from_space:?} vs {from_top:?}");
            assert!((from_space.inscatter[c] - from_top.inscatter[c]).abs() <= 1e-4 * from_top.inscatter[c], "{from_space:?} vs {from_top:?}");
        }
        assert_eq!(sky.aerial_perspective(query(top + 100_000.0, 50_000.0)).unwrap(), AerialPerspective::NONE, "point before the atmosphere");
        let err = sky.aerial_perspective(query(0.0, -1.0)).unwrap_err();
        assert!(matches!(err, AerialError::InvalidDistance(d) if d == -1.0), "{err:?}");
        let err = sky.aerial_perspective(AerialQuery { view: Vec3::NAN, ..query(0.0, 1.0) }).unwrap_err();
        assert!(matches!(err, AerialError::InvalidInput { name: "view", .. }), "{err:?}");
    }

    #[test]
    fn transmittance_is_that_of_sample() {
        let sky = Sky::earth();
        let top = (sky.atmosphere().top_radius - sky.atmosphere().bottom_radius) as f32;
        for height in [0.0, 300.0, 20_000.0, top, top + 5e5] {
            for i in 0..40 {
                let view = dir(i as f32 * 4.6, i as f32 * 31.0);
                for distance in [None, Some(0.0), Some(3_000.0), Some(1e6), Some(f32::INFINITY)] {
                    let fast = sky.transmittance(height, view, distance);
                    let full = to_vec3(sky.sample(height, view, Vec3::Z, distance).transmittance);
                    assert!((fast - full).abs().max_element() <= 1e-6 * full.max_element().max(1e-30), "{height} {view} {distance:?}: {fast} vs {full}");
                }
            }
        }
    }

    #[test]
    fn batches_equal_the_scalar_calls() {
        let sky = Sky::earth();
        let sun = dir(70.0, 30.0);
        let views: Vec<Vec3> = (0..50).map(|i| dir(i as f32 * 3.6, i as f32 * 13.0)).collect();
        let mut radiance = vec![Vec3::ZERO; views.len()];
        let mut transmittance = vec![Vec3::ZERO; views.len()];
        sky.sky_radiance_batch(300.0, &views, sun, &mut radiance);
        sky.transmittance_batch(300.0, &views, &mut transmittance);
        for (i, &v) in views.iter().enumerate() {
            assert_eq!(radiance[i], sky.sky_radiance(300.0, v, sun));
            assert_eq!(transmittance[i], sky.transmittance(300.0, v, None));
        }
    }

    #[test]
    fn sunlight_is_dimmer_and_redder_low_in_the_sky() {
        let sky = Sky::earth();
        let high = sky.sun_irradiance(0.0, dir(0.0, 0.0));
        let low = sky.sun_irradiance(0.0, dir(85.0, 0.0));
        assert!(low.x < high.x && low.y < high.y && low.z < high.z);
        assert!(low.z / low.x < high.z / high.x, "low sun is redder: {low} vs {high}");
        assert_eq!(sky.sun_irradiance(0.0, dir(95.0, 0.0)), Vec3::ZERO, "sun below the horizon");
    }
}
