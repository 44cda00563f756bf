//! The hot path of [`crate::Sky`]: `sky_radiance`, `transmittance` and their batch forms,
//! f32 results from f32 tables without going through the f64 [`Luts::sample`].
//!
//! - **Per-set constants once** ([`HotPath::new`], kept by `Sky`): the planet, H, the sun-axis
//!   constant, the normalization model's scale height and k = β_R·c₀ per channel.
//! - **Per viewer once** ([`Viewer`]): everything that depends only on the viewer's height and
//!   the sun (the height and sun-zenith texels, the sunlight at the viewer); the batch calls
//!   build it once for all their views.
//! - **The ray's scalar geometry in f64**, exactly the operations of `mapping.rs` and `lut.rs`
//!   (cosines, ground/sky decision, table coordinates, texel choice): a dozen operations, and
//!   the ones whose f32 rounding would flip a texel or a ground/sky decision near the horizon.
//! - **The bulk in f32 over fixed-size arrays** that the compiler vectorizes, without
//!   allocation: the trilinear texel sums ([`InscatterTexels`]), the 16-node Simpson column of
//!   the normalization model ([`sunlit_model_column`]), the geometric sun-axis blend and every
//!   exponential (Cephes-style polynomials, [`exp_f32`], [`ln_f32`], [`exp_m1_f32`], within a
//!   few ulp of the correctly rounded values, tested below).
//! - Rays that the planet's shadow cuts (a set with the shadow model, part of the ray behind
//!   the terminator: only with the sun low) evaluate the normalization with the f64
//!   [`inscatter_normalization`] itself; tables with the study-only linear parameterization go
//!   through the f64 path whole.
//!
//! The results equal the f64 path's to ≤ 10⁻⁵ relative over the stability suite's domain
//! (`tests/tests/sky_f32.rs` states the bound and its floor); `baker/benches/cpu_api.rs`
//! measures both side by side.
//!
//! A set with multiple scattering adds its orders ≥ 2 from their own table over the same
//! mapping (its own sizes: [`texels_4d`] picks the texels, [`InscatterTexels::linear`] blends
//! them in f32), times the whole ray's opacity from the optical-depth table.

use crate::atmosphere::MiePhase;
use crate::geometry::{distance_to_top, horizon_mu, radius_along_ray, ray_hits_ground};
use crate::lut::Luts;
use crate::mapping::{model_scale_height, texel_centre_from_unit, Parameterization, Planet};
use crate::normalization::{
    inscatter_normalization, NormalizationModel, MIN_RAY_LENGTH, MIN_SHADOW_FRACTION, MIN_SUN_TRANSMITTANCE, MODEL_COLUMN_INTERVALS,
};
use crate::phase::{mie_phase, rayleigh_phase};
use glam::{DVec3, Vec3, Vec3A};

/// The per-set constants of the hot path (see the module doc).
#[derive(Clone, Debug)]
pub(crate) struct HotPath {
    planet: Planet,
    /// H = √(top² − bottom²) (m).
    horizon_length: f64,
    /// ρ at the top of the inscatter height axis (m).
    rho_max: f64,
    /// The sun-axis constant A of `mapping::unit_from_mu_s` (μs_min's normalized distance).
    big_a: f64,
    /// The table has the study-only linear parameterization: the f64 path is used whole.
    linear: bool,
    /// The stored values are S/N (false: N = 1, a set without Rayleigh).
    normalized: bool,
    shadow_model: bool,
    geometric_sun: bool,
    /// The sun-attenuated model (`InscatterEncoding::sun_model`): evaluated by the f64 model.
    sun_model: bool,
    has_mie: bool,
    sun_attenuation: bool,
    /// The vertical Rayleigh column c₀ (m).
    reference_column: f64,
    /// 1 / the model's scale height (m⁻¹).
    inv_scale_height: f32,
    /// k = β_R·c₀ per channel (lane 3 unused).
    k: [f32; 4],
    /// The f64 model, for rays the shadow cuts.
    model: NormalizationModel,
    mie_phase: MiePhase,
    mie_g: f64,
    /// The CPU has AVX2 (the entry points then run their AVX2-compiled copies).
    #[cfg(target_arch = "x86_64")]
    avx2: bool,
}

/// What the hot path precomputes for one viewer height and sun: see [`HotPath::viewer`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Viewer {
    /// Viewer radius (m), in [bottom, top].
    r: f64,
    /// ρ(r) (m).
    rho: f64,
    mu_s: f64,
    /// Height texels and weight of the second.
    z: (usize, usize, f64),
    /// Sun-zenith texels (within a ν slice), the weight f of the second and 1 − f (each from
    /// f64: see [`texels_4d`]).
    x: (usize, usize, f32, f32),
    /// Sunlight transmittance at the viewer (ground rays' normalization), floored.
    sun_at_viewer: [f32; 3],
    /// The same height and sun-zenith texels over the multiple-scattering table's own sizes
    /// (unused without one).
    multiple_z: (usize, usize, f64),
    multiple_x: (usize, usize, f32, f32),
    /// The optical-depth rows at r (the whole ray's τ normalizes the multiple scattering).
    rows: ([usize; 3], [f64; 3], f64),
}

/// The texels and weights of one inscatter lookup: 8 (ν, μ, r) texels per sun-zenith column,
/// two columns. Any table over the inscatter mapping can be blended with them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct InscatterTexels {
    base: [usize; 8],
    weight: [f32; 8],
    columns: [usize; 2],
    /// Weight of the second column, and 1 − it.
    sun_weight: f32,
    sun_weight_complement: f32,
}

impl InscatterTexels {
    /// The largest index the lookup reads in a table (the (ν, μ, r) texel with the larger of
    /// each pair is the last base, the larger sun column the last column).
    #[inline(always)]
    fn max_index(&self) -> usize {
        self.base[7] + self.columns[0].max(self.columns[1])
    }

    /// One sun-zenith column of `table`: the trilinear sum over (ν, μ, r), clamped at ≥ 0
    /// (the f64 path's `max(0)` after the ν blend). `table` must hold `max_index() + 1`
    /// texels (checked once per table by [`InscatterTexels::checked`]).
    #[inline(always)]
    fn column(&self, table: &[[f32; 3]], x: usize) -> Vec3A {
        self.column_unclamped(table, x).max(Vec3A::ZERO)
    }

    /// [`InscatterTexels::column`] without the clamp.
    #[inline(always)]
    fn column_unclamped(&self, table: &[[f32; 3]], x: usize) -> Vec3A {
        let mut sum = Vec3A::ZERO;
        for i in 0..8 {
            // SAFETY: `checked` asserted base[i] + x ≤ max_index() < table.len().
            let t = unsafe { *table.get_unchecked(self.base[i] + x) };
            sum += self.weight[i] * Vec3A::from_array(t);
        }
        sum
    }

    /// `table` after checking that it holds every texel this lookup reads (the one bounds
    /// check of the lookup; the indices are built below the table's extent, so it only fails
    /// on a table of the wrong length).
    #[inline(always)]
    fn checked<'a>(&self, table: &'a [[f32; 3]]) -> &'a [[f32; 3]] {
        assert!(self.max_index() < table.len(), "inscatter table of {} texels read at {}", table.len(), self.max_index());
        table
    }

    /// A table without normalization (plain RGB over the inscatter mapping, e.g. the
    /// multiple scattering): linear along the sun axis too, not clamped (`multiple::table_4d`
    /// clamps after the sun blend).
    #[inline(always)]
    pub(crate) fn linear(&self, table: &[[f32; 3]]) -> Vec3A {
        let table = self.checked(table);
        let a = self.column_unclamped(table, self.columns[0]);
        let b = self.column_unclamped(table, self.columns[1]);
        a * self.sun_weight_complement + b * self.sun_weight
    }
}

impl HotPath {
    pub(crate) fn new(luts: &Luts) -> HotPath {
        let planet = luts.planet();
        let model = luts.normalization_model();
        let c0 = model.reference_column;
        let a = &luts.atmosphere;
        let h = planet.horizon_length();
        let d_min = planet.top_radius - planet.bottom_radius;
        let big_d = distance_to_top(planet.bottom_radius, planet.mu_s_min, planet.top_radius);
        let linear = planet.parameterization == Parameterization::Linear;
        HotPath {
            planet,
            horizon_length: h,
            rho_max: planet.inscatter_rho_max(),
            big_a: (big_d - d_min) / (h - d_min),
            linear,
            normalized: !linear && c0 > 0.0,
            shadow_model: luts.encoding.shadow_model,
            geometric_sun: luts.encoding.geometric_sun,
            sun_model: luts.encoding.sun_model,
            has_mie: luts.has_mie(),
            sun_attenuation: a.sun_attenuation,
            reference_column: c0,
            inv_scale_height: (1.0 / model_scale_height(&planet, c0)) as f32,
            k: [0, 1, 2, 0].map(|c| (a.rayleigh_scattering[c] * c0) as f32),
            model,
            mie_phase: a.mie_phase,
            mie_g: a.mie_g,
            #[cfg(target_arch = "x86_64")]
            avx2: std::arch::is_x86_feature_detected!("avx2"),
        }
    }

    // The entry points: the portable code, or the same code compiled for AVX2 (8-wide f32
    // vectors for the exponentials and the model column) where the CPU has it, chosen once
    // in `HotPath::new`. Both give the same numbers to f32 rounding (no FMA contraction).
    pub(crate) fn transmittance(&self, luts: &Luts, height: f32, view: Vec3, distance: Option<f32>) -> Vec3 {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `HotPath::new` found AVX2 on this CPU.
            return unsafe { self.transmittance_avx2(luts, height, view, distance) };
        }
        self.transmittance_portable(luts, height, view, distance)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn transmittance_avx2(&self, luts: &Luts, height: f32, view: Vec3, distance: Option<f32>) -> Vec3 {
        self.transmittance_portable(luts, height, view, distance)
    }

    pub(crate) fn transmittance_batch(&self, luts: &Luts, height: f32, views: &[Vec3], out: &mut [Vec3]) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `HotPath::new` found AVX2 on this CPU.
            return unsafe { self.transmittance_batch_avx2(luts, height, views, out) };
        }
        self.transmittance_batch_portable(luts, height, views, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn transmittance_batch_avx2(&self, luts: &Luts, height: f32, views: &[Vec3], out: &mut [Vec3]) {
        self.transmittance_batch_portable(luts, height, views, out)
    }

    pub(crate) fn sky_radiance(&self, luts: &Luts, height: f32, view: Vec3, sun: Vec3) -> Vec3 {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `HotPath::new` found AVX2 on this CPU.
            return unsafe { self.sky_radiance_avx2(luts, height, view, sun) };
        }
        self.sky_radiance_portable(luts, height, view, sun)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn sky_radiance_avx2(&self, luts: &Luts, height: f32, view: Vec3, sun: Vec3) -> Vec3 {
        self.sky_radiance_portable(luts, height, view, sun)
    }

    pub(crate) fn sky_radiance_batch(&self, luts: &Luts, height: f32, views: &[Vec3], sun: Vec3, out: &mut [Vec3]) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `HotPath::new` found AVX2 on this CPU.
            return unsafe { self.sky_radiance_batch_avx2(luts, height, views, sun, out) };
        }
        self.sky_radiance_batch_portable(luts, height, views, sun, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn sky_radiance_batch_avx2(&self, luts: &Luts, height: f32, views: &[Vec3], sun: Vec3, out: &mut [Vec3]) {
        self.sky_radiance_batch_portable(luts, height, views, sun, out)
    }

    /// The three optical-depth rows and weights at radius r (quadratic in the row coordinate,
    /// as `Luts::optical_depth_texels`), as offsets into the table, and ρ(r).
    #[inline(always)]
    fn optical_depth_rows(&self, luts: &Luts, r: f64) -> ([usize; 3], [f64; 3], f64) {
        let p = &self.planet;
        let rho = p.rho(r);
        let v = texel_centre_from_unit((rho / self.horizon_length).clamp(0.0, 1.0), luts.sizes.optical_depth_r);
        let (w, h) = (luts.sizes.optical_depth_mu as usize, luts.sizes.optical_depth_r as usize);
        let y = (v * h as f64 - 0.5).clamp(0.0, (h - 1) as f64);
        let (rows, wy) = if h >= 3 {
            // y ≥ 0: y + 0.5 truncated is y rounded (half away from zero, as `round`).
            let j = ((y + 0.5) as usize).clamp(1, h - 2);
            let t = y - j as f64;
            ([j - 1, j, j + 1], [0.5 * t * (t - 1.0), 1.0 - t * t, 0.5 * t * (t + 1.0)])
        } else {
            let (y0, y1, fy) = texel_pair(v, h);
            ([y0, y1, y1], [1.0 - fy, fy, 0.0])
        };
        (rows.map(|j| j * w), wy, rho)
    }

    /// Optical depth τ(r, μ) to the top (a ray that misses the ground), ≥ 0; `rows` from
    /// [`HotPath::optical_depth_rows`] at the same r (clamped to [bottom, top]). Summed in f64,
    /// as the f64 path sums: a segment's optical depth is the difference of two of these,
    /// which f32 sums would swamp for short segments in dense air (τ ~ 10³ to the top, a
    /// centimetre's 10⁻⁵).
    #[inline(always)]
    fn optical_depth_with_rows(&self, luts: &Luts, r: f64, mu: f64, rows: &([usize; 3], [f64; 3], f64)) -> [f64; 3] {
        let p = &self.planet;
        let (offsets, wy, rho) = rows;
        let d = distance_to_top(r, mu, p.top_radius);
        let d_min = p.top_radius - r;
        let d_max = rho + self.horizon_length;
        let x_mu = if d_max > d_min { (d - d_min) / (d_max - d_min) } else { 0.0 };
        let u = texel_centre_from_unit(x_mu.clamp(0.0, 1.0), luts.sizes.optical_depth_mu);
        let (x0, x1, fx) = texel_pair(u, luts.sizes.optical_depth_mu as usize);
        let table = &luts.optical_depth;
        let mut tau = [0.0f64; 3];
        for k in 0..3 {
            let (a, b) = (table[offsets[k] + x0], table[offsets[k] + x1]);
            let (wa, wb) = ((1.0 - fx) * wy[k], fx * wy[k]);
            for c in 0..3 {
                tau[c] += wa * a[c] as f64 + wb * b[c] as f64;
            }
        }
        tau.map(|t| t.max(0.0))
    }

    /// τ(r, μ) to the top, r clamped to [bottom, top].
    #[inline(always)]
    fn optical_depth_to_top(&self, luts: &Luts, r: f64, mu: f64) -> [f64; 3] {
        let r = r.clamp(self.planet.bottom_radius, self.planet.top_radius);
        let rows = self.optical_depth_rows(luts, r);
        self.optical_depth_with_rows(luts, r, mu, &rows)
    }

    /// Transmittance of the view ray from a viewer at `height` (m) along `view` (ENU, any
    /// length): the whole ray, or its first `distance` metres. `Sky::transmittance`.
    #[inline(always)]
    fn transmittance_portable(&self, luts: &Luts, height: f32, view: Vec3, distance: Option<f32>) -> Vec3 {
        let p = &self.planet;
        let height = (height as f64).max(0.0);
        let (r, mu, advanced) = if p.bottom_radius + height <= p.top_radius {
            let v = view.as_dvec3().normalize_or(DVec3::Z);
            (p.bottom_radius + height, v.z, 0.0)
        } else {
            let Some(e) = crate::sky::atmosphere_entry(&luts.atmosphere, height, view.as_dvec3(), DVec3::Z) else {
                return Vec3::ONE;
            };
            ((p.bottom_radius + e.height).min(p.top_radius), e.mu, e.advanced)
        };
        let rows = self.optical_depth_rows(luts, r);
        self.transmittance_from(luts, r, mu.clamp(-1.0, 1.0), distance.map(|s| s as f64 - advanced), &rows)
    }

    /// The transmittance of the ray (r, μ) over its first `distance` metres (None: whole);
    /// `rows` at r.
    #[inline(always)]
    fn transmittance_from(&self, luts: &Luts, r: f64, mu: f64, distance: Option<f64>, rows: &([usize; 3], [f64; 3], f64)) -> Vec3 {
        let p = &self.planet;
        let hits_ground = ray_hits_ground(r, mu, p.bottom_radius);
        let full_length = if hits_ground {
            crate::geometry::distance_to_bottom(r, mu, p.bottom_radius)
        } else {
            distance_to_top(r, mu, p.top_radius)
        };
        let d = distance.map_or(full_length, |s| s.max(0.0).clamp(0.0, full_length));
        // The whole ray to the top: τ(r, μ) itself (the far end's τ is the top row's zero).
        let tau = if !hits_ground && d >= full_length {
            self.optical_depth_with_rows(luts, r, mu, rows)
        } else {
            let r_d = radius_along_ray(r, mu, d);
            let mu_d = if r_d > 0.0 { ((r * mu + d) / r_d).clamp(-1.0, 1.0) } else { mu };
            let (a, b) = if hits_ground {
                (self.optical_depth_to_top(luts, r_d, -mu_d), self.optical_depth_with_rows(luts, r, -mu, rows))
            } else {
                (self.optical_depth_with_rows(luts, r, mu, rows), self.optical_depth_to_top(luts, r_d, mu_d))
            };
            std::array::from_fn(|c| (a[c] - b[c]).max(0.0))
        };
        let t = exp4([-tau[0] as f32, -tau[1] as f32, -tau[2] as f32, 0.0]);
        Vec3::new(t[0], t[1], t[2])
    }

    /// [`HotPath::transmittance`] of the whole ray for many views from one viewer.
    #[inline(always)]
    fn transmittance_batch_portable(&self, luts: &Luts, height: f32, views: &[Vec3], out: &mut [Vec3]) {
        let p = &self.planet;
        let h = (height as f64).max(0.0);
        if p.bottom_radius + h > p.top_radius {
            for (o, &v) in out.iter_mut().zip(views) {
                *o = self.transmittance(luts, height, v, None);
            }
            return;
        }
        let r = p.bottom_radius + h;
        let rows = self.optical_depth_rows(luts, r);
        for (o, &v) in out.iter_mut().zip(views) {
            let mu = v.as_dvec3().normalize_or(DVec3::Z).z;
            *o = self.transmittance_from(luts, r, mu.clamp(-1.0, 1.0), None, &rows);
        }
    }

    /// The per-viewer part of a radiance lookup, for a viewer at `height` (m, in the
    /// atmosphere) and a sun at zenith cosine `mu_s`; the sunlight at the viewer only
    /// `with_sunlight` (else 1: only rays that hit the ground use it).
    pub(crate) fn viewer(&self, luts: &Luts, height: f64, mu_s: f64, with_sunlight: bool) -> Viewer {
        let p = &self.planet;
        let s = &luts.sizes;
        let r = (p.bottom_radius + height.max(0.0)).min(p.top_radius);
        let rho = p.rho(r);
        // mapping::inscatter_uvwz's u_r and u_μs (horizon-aware).
        let u_r = texel_centre_from_unit((rho / self.rho_max).clamp(0.0, 1.0), s.inscatter_r);
        let d_min = p.top_radius - p.bottom_radius;
        let d = distance_to_top(p.bottom_radius, mu_s, p.top_radius);
        let a = (d - d_min) / (self.horizon_length - d_min);
        let x_mu_s = crate::mapping::warp_mu_s_unit(((1.0 - a / self.big_a).max(0.0) / (1.0 + a)).clamp(0.0, 1.0));
        let u_mu_s = texel_centre_from_unit(x_mu_s, s.inscatter_mu_s);
        let (z0, z1, fz) = texel_pair(u_r, s.inscatter_r as usize);
        let (x0, x1, fx) = texel_pair(u_mu_s, s.inscatter_mu_s as usize);
        let (multiple_z, multiple_x) = match &luts.multiple {
            Some(m) => {
                let unit_r = (rho / self.rho_max).clamp(0.0, 1.0);
                let z = texel_pair(texel_centre_from_unit(unit_r, m.sizes.r), m.sizes.r as usize);
                let (x0, x1, f) = texel_pair(texel_centre_from_unit(x_mu_s, m.sizes.mu_s), m.sizes.mu_s as usize);
                (z, (x0, x1, f as f32, (1.0 - f) as f32))
            }
            None => ((0, 0, 0.0), (0, 0, 0.0, 1.0)),
        };
        // Luts::sun_transmittance, in f32.
        let sun_at_viewer = if self.sun_attenuation && with_sunlight {
            let tau = self.optical_depth_to_top(luts, r, mu_s.max(horizon_mu(r, p.bottom_radius)));
            let t = exp4([-tau[0] as f32, -tau[1] as f32, -tau[2] as f32, 0.0]);
            [t[0], t[1], t[2]]
        } else {
            [1.0; 3]
        };
        Viewer {
            r,
            rho,
            mu_s,
            z: (z0, z1, fz),
            x: (x0, x1, fx as f32, (1.0 - fx) as f32),
            sun_at_viewer: sun_at_viewer.map(|t| t.max(MIN_SUN_TRANSMITTANCE as f32)),
            multiple_z,
            multiple_x,
            rows: self.optical_depth_rows(luts, r),
        }
    }

    /// Sky radiance (phase applied, sun disk excluded) seen from a viewer at `height` along
    /// `view` with the sun towards `sun` (ENU, any length). `Sky::sky_radiance`.
    #[inline(always)]
    fn sky_radiance_portable(&self, luts: &Luts, height: f32, view: Vec3, sun: Vec3) -> Vec3 {
        if self.linear {
            return f64_sky_radiance(luts, height, view, sun);
        }
        let Some(e) = crate::sky::atmosphere_entry(&luts.atmosphere, height as f64, view.as_dvec3(), sun.as_dvec3()) else {
            return Vec3::ZERO;
        };
        if e.mu_s < self.planet.mu_s_min {
            return Vec3::ZERO;
        }
        // The sunlight at the viewer only matters to ground rays (one more table lookup).
        let r = (self.planet.bottom_radius + e.height.max(0.0)).min(self.planet.top_radius);
        let ground = ray_hits_ground(r, e.mu.clamp(-1.0, 1.0), self.planet.bottom_radius);
        let viewer = self.viewer(luts, e.height, e.mu_s, ground);
        self.radiance_from(luts, &viewer, e.mu, e.nu)
    }

    /// [`HotPath::sky_radiance`] for many views from one viewer and sun.
    #[inline(always)]
    fn sky_radiance_batch_portable(&self, luts: &Luts, height: f32, views: &[Vec3], sun: Vec3, out: &mut [Vec3]) {
        let p = &self.planet;
        let h = (height as f64).max(0.0);
        if self.linear || p.bottom_radius + h > p.top_radius {
            for (o, &v) in out.iter_mut().zip(views) {
                *o = self.sky_radiance(luts, height, v, sun);
            }
            return;
        }
        let sun = sun.as_dvec3().normalize_or(DVec3::Z);
        if sun.z < p.mu_s_min {
            out.fill(Vec3::ZERO);
            return;
        }
        let viewer = self.viewer(luts, h, sun.z, true);
        for (o, &v) in out.iter_mut().zip(views) {
            let v = v.as_dvec3().normalize_or(DVec3::Z);
            *o = self.radiance_from(luts, &viewer, v.z, v.dot(sun).clamp(-1.0, 1.0));
        }
    }

    /// The radiance of the whole ray of view zenith cosine `mu` and view–sun cosine `nu` from
    /// `viewer` (whose sun is covered by the table).
    #[inline(always)]
    fn radiance_from(&self, luts: &Luts, viewer: &Viewer, mu: f64, nu: f64) -> Vec3 {
        let p = &self.planet;
        let s = &luts.sizes;
        let r = viewer.r;
        let mu = mu.clamp(-1.0, 1.0);
        let hits_ground = ray_hits_ground(r, mu, p.bottom_radius);
        // mapping::inscatter_uvwz's u_μ, and the ray's length (lut.rs).
        let r_mu = r * mu;
        let discriminant = r_mu * r_mu - (r - p.bottom_radius) * (r + p.bottom_radius);
        let half = s.inscatter_mu / 2;
        // The unit coordinate of the ray's μ within its half (ground or sky) of the μ axis.
        let (x_mu, length) = if hits_ground {
            let root = discriminant.max(0.0).sqrt();
            let d = -r_mu - root;
            let d_min = r - p.bottom_radius;
            let d_max = viewer.rho;
            let x = if d_max == d_min { 0.0 } else { (d - d_min) / (d_max - d_min) };
            let length = if mu >= 0.0 { 0.0 } else { ((r - p.bottom_radius) * (r + p.bottom_radius) / (-r_mu + root)).max(0.0) };
            (x.clamp(0.0, 1.0), length)
        } else {
            let h = self.horizon_length;
            let d = -r_mu + (discriminant + h * h).max(0.0).sqrt();
            let d_min = p.top_radius - r;
            let d_max = viewer.rho + h;
            let x = if d_max > d_min { (d - d_min) / (d_max - d_min) } else { 0.0 };
            (x.clamp(0.0, 1.0), distance_to_top(r, mu, p.top_radius))
        };
        let u_mu_of = |n: u32| if hits_ground { 0.5 - 0.5 * texel_centre_from_unit(x_mu, n) } else { 0.5 + 0.5 * texel_centre_from_unit(x_mu, n) };
        let (w, h) = ((s.inscatter_nu * s.inscatter_mu_s) as usize, s.inscatter_mu as usize);
        let texels = texels_4d(s.inscatter_nu as usize, s.inscatter_mu_s as usize, w, h, nu, u_mu_of(half), viewer.z, viewer.x);
        let (rayleigh, mie) = self.stored(luts, &texels);
        let (norm, norm_mie) = self.normalization(viewer, mu, nu, hits_ground, length);
        let p_r = rayleigh_phase(nu) as f32;
        let p_m = mie_phase(self.mie_phase, self.mie_g, nu) as f32;
        let rgb: [f32; 3] = std::array::from_fn(|c| norm[c] * rayleigh[c] * p_r + norm_mie[c] * mie[c] * p_m);
        let mut radiance = Vec3::from_array(rgb);
        if let Some(m) = &luts.multiple {
            // The orders ≥ 2 (`MultipleScattering::radiance`): the table over the same mapping
            // at its own sizes, linear along the sun axis, clamped after it, times the whole
            // ray's opacity 1 − e^{−τ}.
            let z = &m.sizes;
            let (w, h) = ((z.nu * z.mu_s) as usize, z.mu as usize);
            let texels = texels_4d(z.nu as usize, z.mu_s as usize, w, h, nu, u_mu_of(z.mu / 2), viewer.multiple_z, viewer.multiple_x);
            let stored = texels.linear(&m.radiance).max(Vec3A::ZERO);
            let tau = self.whole_ray_optical_depth(luts, r, mu, hits_ground, length, &viewer.rows);
            let opacity = exp_m1_4([-tau[0] as f32, -tau[1] as f32, -tau[2] as f32, 0.0]);
            radiance += Vec3::new(-opacity[0] * stored.x, -opacity[1] * stored.y, -opacity[2] * stored.z);
        }
        radiance
    }

    /// `Luts::whole_ray_optical_depth`: τ of the whole ray (r, μ) of length `length` (to the
    /// ground or the top); `rows` at r.
    #[inline(always)]
    fn whole_ray_optical_depth(&self, luts: &Luts, r: f64, mu: f64, hits_ground: bool, length: f64, rows: &([usize; 3], [f64; 3], f64)) -> [f64; 3] {
        if !hits_ground {
            return self.optical_depth_with_rows(luts, r, mu, rows);
        }
        let r_d = radius_along_ray(r, mu, length);
        let mu_d = if r_d > 0.0 { ((r * mu + length) / r_d).clamp(-1.0, 1.0) } else { mu };
        let a = self.optical_depth_to_top(luts, r_d, -mu_d);
        let b = self.optical_depth_with_rows(luts, r, -mu, rows);
        std::array::from_fn(|c| (a[c] - b[c]).max(0.0))
    }

    /// The stored (normalized) Rayleigh and Mie values at `texels`, blended along the sun axis
    /// (geometrically with `geometric_sun`, as `normalization::sun_axis_blend`).
    #[inline(always)]
    fn stored(&self, luts: &Luts, texels: &InscatterTexels) -> ([f32; 3], [f32; 3]) {
        let mut a = [0.0f32; 8];
        let mut b = [0.0f32; 8];
        let [x0, x1] = texels.columns;
        let rayleigh = texels.checked(&luts.rayleigh);
        a[..3].copy_from_slice(&texels.column(rayleigh, x0).to_array());
        b[..3].copy_from_slice(&texels.column(rayleigh, x1).to_array());
        if self.has_mie {
            let mie = texels.checked(&luts.mie);
            a[4..7].copy_from_slice(&texels.column(mie, x0).to_array());
            b[4..7].copy_from_slice(&texels.column(mie, x1).to_array());
        }
        let blended = sun_axis_blend8(a, b, texels.sun_weight, texels.sun_weight_complement, self.geometric_sun);
        ([blended[0], blended[1], blended[2]], [blended[4], blended[5], blended[6]])
    }

    /// The normalization model N of the ray (`normalization::inscatter_normalization`): in f32
    /// for a wholly sunlit ray (one piece) of a set without the sun-attenuated model, else by
    /// the f64 model.
    #[inline(always)]
    /// Returns the Rayleigh and the Mie table's N.
    fn normalization(&self, viewer: &Viewer, mu: f64, nu: f64, hits_ground: bool, length: f64) -> ([f32; 3], [f32; 3]) {
        if !self.normalized {
            return ([1.0; 3], [1.0; 3]);
        }
        let r = viewer.r;
        let d = length.max(MIN_RAY_LENGTH);
        if self.sun_model || (self.shadow_model && !wholly_sunlit(r, viewer.mu_s, nu, d)) {
            let sun = viewer.sun_at_viewer.map(|t| t as f64);
            let n = inscatter_normalization(&self.model, r, mu, viewer.mu_s, nu, hits_ground, length, sun);
            return (n.rayleigh.map(|x| x as f32), n.mie.map(|x| x as f32));
        }
        let m = sunlit_model_column(&self.planet, r, mu, d, self.inv_scale_height) / self.reference_column as f32;
        let n = exp_m1_4(self.k.map(|k| -k * m));
        let norm = std::array::from_fn(|c| {
            let k = self.k[c];
            // One sunlit piece: lit = whole, and the shadow floor max(lit, 1e-6·whole) is lit.
            let column = if k > 0.0 { -n[c] } else { m };
            let column = column.max(MIN_SHADOW_FRACTION as f32 * column);
            let n = if k > 0.0 { column / k } else { column };
            if hits_ground { n * viewer.sun_at_viewer[c] } else { n }
        });
        (norm, norm)
    }
}

/// The texels and weights of a lookup in a table packed like the inscatter table (`n_nu` ν
/// slices of `slice` sun zeniths side by side in x, `w` = n_nu·slice wide, `h` μ rows) at ν,
/// the μ coordinate `u_mu`, and the viewer's height texels `z` and sun-zenith texels `x`
/// (the layout of `Luts::inscatter` and `multiple::table_4d`).
#[inline(always)]
fn texels_4d(n_nu: usize, slice: usize, w: usize, h: usize, nu: f64, u_mu: f64, z: (usize, usize, f64), x: (usize, usize, f32, f32)) -> InscatterTexels {
    let u_nu = ((nu + 1.0) / 2.0).clamp(0.0, 1.0);
    let nu_coord = u_nu * (n_nu as f64 - 1.0);
    let k0 = (nu_coord as usize).min(n_nu.saturating_sub(2));
    let k1 = (k0 + 1).min(n_nu - 1);
    let f_nu = if k1 == k0 { 0.0 } else { (nu_coord - k0 as f64).clamp(0.0, 1.0) };
    let (y0, y1, fy) = texel_pair(u_mu, h);
    let (z0, z1, fz) = z;
    // The weights in f64, cast once: 1 − f in f32 would keep only the digits of f above
    // 2⁻²⁴, and a texel of weight 1 − f ≈ 10⁻⁶ can hold a value 10⁶ times its neighbour's
    // (twilight).
    let mut base = [0usize; 8];
    let mut weight = [0.0f32; 8];
    for (i, (k, wk)) in [(k0, 1.0 - f_nu), (k1, f_nu)].into_iter().enumerate() {
        for (j, (y, wy)) in [(y0, 1.0 - fy), (y1, fy)].into_iter().enumerate() {
            for (l, (z, wz)) in [(z0, 1.0 - fz), (z1, fz)].into_iter().enumerate() {
                base[4 * i + 2 * l + j] = k * slice + w * (y + h * z);
                weight[4 * i + 2 * l + j] = (wk * wy * wz) as f32;
            }
        }
    }
    InscatterTexels { base, weight, columns: [x.0, x.1], sun_weight: x.2, sun_weight_complement: x.3 }
}

/// `lut::texel_pair` without a libm `floor` call (x ≥ 0 after the clamp, so truncation is
/// the floor; a NaN coordinate reads texel 0, as there).
#[inline(always)]
fn texel_pair(u: f64, n: usize) -> (usize, usize, f64) {
    let x = (u * n as f64 - 0.5).clamp(0.0, (n - 1) as f64);
    let i0 = (x as usize).min(n.saturating_sub(2));
    let i1 = (i0 + 1).min(n - 1);
    (i0, i1, if i1 == i0 { 0.0 } else { x - i0 as f64 })
}

/// `Sky::sky_radiance` by the f64 path (tables the hot path does not cover).
fn f64_sky_radiance(luts: &Luts, height: f32, view: Vec3, sun: Vec3) -> Vec3 {
    let Some(e) = crate::sky::atmosphere_entry(&luts.atmosphere, height as f64, view.as_dvec3(), sun.as_dvec3()) else {
        return Vec3::ZERO;
    };
    let r = luts.sample(e.height, e.mu, e.mu_s, e.nu, None).radiance;
    Vec3::new(r[0] as f32, r[1] as f32, r[2] as f32)
}

/// Whether no point of the ray [0, d] from radius r lies behind the planet (r·μs + t·ν < 0),
/// decided exactly as `normalization::shadow_cone_interval`'s first bound (both cones are
/// then empty, so the model is one sunlit piece).
fn wholly_sunlit(r: f64, mu_s: f64, nu: f64, d: f64) -> bool {
    let (lo, hi) = if nu > 0.0 {
        (0.0, d.min((0.0 - r * mu_s) / nu))
    } else if nu < 0.0 {
        (0.0f64.max((0.0 - r * mu_s) / nu), d)
    } else if r * mu_s >= 0.0 {
        (0.0, f64::NEG_INFINITY)
    } else {
        (0.0, d)
    };
    hi <= lo
}

/// x² at the Simpson nodes x = i/8, i = 1..=8, of `normalization::model_column`.
const NODE_X2: [f32; MODEL_COLUMN_INTERVALS as usize] = node_x2();
/// The Simpson weight of those nodes times dt/dx = 2x (per metre of piece length).
const NODE_WEIGHT: [f32; MODEL_COLUMN_INTERVALS as usize] = node_weight();

const fn node_x2() -> [f32; MODEL_COLUMN_INTERVALS as usize] {
    let mut out = [0.0; MODEL_COLUMN_INTERVALS as usize];
    let mut i = 1;
    while i <= MODEL_COLUMN_INTERVALS as usize {
        let x = i as f32 / MODEL_COLUMN_INTERVALS as f32;
        out[i - 1] = x * x;
        i += 1;
    }
    out
}

const fn node_weight() -> [f32; MODEL_COLUMN_INTERVALS as usize] {
    let n = MODEL_COLUMN_INTERVALS as usize;
    let step = 1.0 / n as f32;
    let mut out = [0.0; MODEL_COLUMN_INTERVALS as usize];
    let mut i = 1;
    while i <= n {
        let x = i as f32 * step;
        let coefficient = if i == n { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 };
        out[i - 1] = step / 3.0 * coefficient * 2.0 * x;
        i += 1;
    }
    out
}

/// The normalization model's column (in units of the model density at the ground times m,
/// ∫ e^{−h/H} dt) over the whole ray [0, d] of (r, μ): `normalization::model_column`'s
/// nodes (the ray split at its lowest point, 8 Simpson intervals in x with t = t* ± L·x²) in
/// f32. The altitude at t* + σ is q/(r_σ + R) with q = r_σ² − R² = q* + σ(e + σ), q* and
/// e = 2(t* + rμ) from f64: both terms of q have the same sign along the ray, so f32 keeps
/// it to a few ulp where the direct form (r² + t(t + 2rμ)) would cancel.
#[inline(always)]
fn sunlit_model_column(planet: &Planet, r: f64, mu: f64, d: f64, inv_scale_height: f32) -> f32 {
    const N: usize = MODEL_COLUMN_INTERVALS as usize;
    let bottom = planet.bottom_radius;
    let t_low = (-r * mu).clamp(0.0, d);
    let h0 = r - bottom;
    let q_low = (h0 * (2.0 * bottom + h0) + t_low * (t_low + 2.0 * r * mu)) as f32;
    let e = (2.0 * (t_low + r * mu)) as f32;
    let lengths = [t_low as f32, (d - t_low) as f32];
    let mut sigma = [0.0f32; 2 * N];
    let mut weight = [0.0f32; 2 * N];
    for (j, (&length, sign)) in lengths.iter().zip([-1.0f32, 1.0]).enumerate() {
        let length = if length > 0.0 { length } else { 0.0 };
        for i in 0..N {
            sigma[j * N + i] = sign * length * NODE_X2[i];
            weight[j * N + i] = length * NODE_WEIGHT[i];
        }
    }
    let bottom32 = bottom as f32;
    let bottom_squared = (bottom * bottom) as f32;
    let mut column = [0.0f32; 2 * N];
    for i in 0..2 * N {
        let q = q_low + sigma[i] * (e + sigma[i]);
        let altitude = q / ((bottom_squared + q).max(0.0).sqrt() + bottom32);
        column[i] = weight[i] * exp_f32(-altitude * inv_scale_height);
    }
    column.iter().sum()
}

/// `normalization::sun_axis_blend` over eight lanes: a^{1−f}·b^f where `geometric` and both
/// are positive normal floats, else a·(1 − f) + b·f (subnormal values, < 1.2·10⁻³⁸, blend
/// linearly: a difference far below any radiance that matters). The geometric blend is
/// written hi·e^{−w·ln(hi/lo)} (hi, lo the larger and smaller value, w the weight of lo): the
/// logarithm of a ratio near 1 keeps its relative precision where ln a and ln b of values far
/// from 1 would each lose |ln a|·2⁻²⁴ (10⁻⁵ relative at twilight's 10⁻²⁰), and the exponent
/// is ≤ 0, so nothing overflows.
#[inline(always)]
fn sun_axis_blend8(a: [f32; 8], b: [f32; 8], f: f32, one_minus_f: f32, geometric: bool) -> [f32; 8] {
    let mut out = [0.0f32; 8];
    for i in 0..8 {
        // Branch-free (both blends for every lane, then a select) so that the lanes vectorize.
        let use_geometric = geometric & (a[i] >= f32::MIN_POSITIVE) & (b[i] >= f32::MIN_POSITIVE);
        let a_larger = a[i] >= b[i];
        let (hi, lo, w_lo) = if a_larger { (a[i], b[i], f) } else { (b[i], a[i], one_minus_f) };
        let ratio = if use_geometric { hi / lo } else { 1.0 };
        let g = hi * exp_f32(-w_lo * ln_f32(ratio));
        // a·(1 − f) + b·f with 1 − f from f64: a + (b − a)·f would cancel for f → 1.
        let l = a[i] * one_minus_f + b[i] * f;
        out[i] = if use_geometric { g } else { l };
    }
    out
}

#[inline(always)]
fn exp4(x: [f32; 4]) -> [f32; 4] {
    let mut out = [0.0; 4];
    for i in 0..4 {
        out[i] = exp_f32(x[i]);
    }
    out
}

#[inline(always)]
fn exp_m1_4(x: [f32; 4]) -> [f32; 4] {
    let mut out = [0.0; 4];
    for i in 0..4 {
        out[i] = exp_m1_f32(x[i]);
    }
    out
}

/// 1.5·2²³: adding and subtracting it rounds an f32 of magnitude < 2²² to an integer (round
/// to nearest), and the sum's low mantissa bits hold that integer.
const ROUNDING: f32 = 12_582_912.0;

/// e^x in f32, branch-free so that it vectorizes (Cephes `expf`: x = n·ln 2 + g with |g| ≤
/// ln 2 / 2, a degree-6 polynomial for e^g, 2ⁿ through the exponent bits): within 2 ulp of the
/// correctly rounded value for x ∈ [−87.3, 88]; 0 below −87.3 (where e^x ≈ f32's smallest
/// normal), +∞ above 88 (e^88 = 1.7·10³⁸; the hot path only takes exponentials of values
/// ≤ 0 and of blends of logarithms of f32 values).
#[inline(always)]
pub(crate) fn exp_f32(x: f32) -> f32 {
    let xc = x.clamp(-87.3, 88.0);
    let shifted = xc * std::f32::consts::LOG2_E + ROUNDING;
    let n = shifted - ROUNDING;
    let n_int = (shifted.to_bits() as i32).wrapping_sub(ROUNDING.to_bits() as i32);
    let g = xc - n * 0.693_359_4 - n * -2.121_944_4e-4;
    let mut p = 1.987_569_1e-4f32;
    p = p * g + 1.398_199_9e-3;
    p = p * g + 8.333_452e-3;
    p = p * g + 4.166_579_6e-2;
    p = p * g + 1.666_666_5e-1;
    p = p * g + 5.000_000_1e-1;
    let y = p * g * g + g + 1.0;
    let scale = f32::from_bits(((n_int + 127) as u32) << 23);
    let y = y * scale;
    if x < -87.3 {
        0.0
    } else if x > 88.0 {
        f32::INFINITY
    } else {
        y
    }
}

/// ln x in f32 for positive normal x, branch-free (Cephes `logf`: x = 2^e·m with m ∈
/// [√½, √2), a degree-9 polynomial in m − 1): within 2 ulp; callers pass x > 0.
#[inline(always)]
pub(crate) fn ln_f32(x: f32) -> f32 {
    let bits = x.to_bits();
    let mut e = ((bits >> 23) & 0xff) as i32 - 127;
    let mut m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    let big = m > std::f32::consts::SQRT_2;
    m = if big { 0.5 * m } else { m };
    e += big as i32;
    let e = e as f32;
    let f = m - 1.0;
    let z = f * f;
    let mut y = 7.037_683_6e-2f32;
    y = y * f - 1.151_461e-1;
    y = y * f + 1.167_699_9e-1;
    y = y * f - 1.242_014_1e-1;
    y = y * f + 1.424_932_3e-1;
    y = y * f - 1.666_805_8e-1;
    y = y * f + 2.000_071_4e-1;
    y = y * f - 2.499_999_4e-1;
    y = y * f + 3.333_333_1e-1;
    y *= f * z;
    y += e * -2.121_944_4e-4;
    y += -0.5 * z;
    f + y + e * 0.693_359_4
}

/// e^x − 1 in f32, branch-free: a degree-8 Taylor polynomial for |x| < 0.5 (truncation below
/// 10⁻⁸ relative), [`exp_f32`] − 1 beyond (no cancellation there).
#[inline(always)]
pub(crate) fn exp_m1_f32(x: f32) -> f32 {
    let mut p = 1.0f32 + x / 8.0;
    p = 1.0 + x / 7.0 * p;
    p = 1.0 + x / 6.0 * p;
    p = 1.0 + x / 5.0 * p;
    p = 1.0 + x / 4.0 * p;
    p = 1.0 + x / 3.0 * p;
    p = 1.0 + x / 2.0 * p;
    let small = x * p;
    let large = exp_f32(x) - 1.0;
    if x.abs() < 0.5 {
        small
    } else {
        large
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Relative error against the f64 function, rounded to f32: the polynomials must stay
    /// within a few ulp (1 ulp = 6·10⁻⁸ relative) so that the hot path's 10⁻⁵ bound is the
    /// tables' rounding, not these.
    fn worst(f: impl Fn(f32) -> f32, g: impl Fn(f64) -> f64, from: f32, to: f32) -> f64 {
        let n = 200_000;
        (0..=n)
            .map(|i| {
                let x = from + (to - from) * i as f32 / n as f32;
                let want = g(x as f64);
                if want == 0.0 {
                    return 0.0;
                }
                ((f(x) as f64 - want) / want).abs()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn exponentials_and_logarithm_are_within_a_few_ulp() {
        assert!(worst(exp_f32, f64::exp, -87.0, 88.0) < 3e-7, "exp {}", worst(exp_f32, f64::exp, -87.0, 88.0));
        assert!(worst(exp_f32, f64::exp, -87.3, -80.0) < 3e-7);
        for (from, to) in [(1e-37, 1e-30), (1e-30, 0.99), (1.01, 1e5), (1e30, 3e38)] {
            assert!(worst(ln_f32, f64::ln, from, to) < 3e-7, "ln over [{from}, {to}]: {}", worst(ln_f32, f64::ln, from, to));
        }
        // ln near 1 is near 0: check the absolute error there.
        for i in 0..1000 {
            let x = 0.999 + 0.002 * i as f32 / 1000.0;
            assert!((ln_f32(x) as f64 - (x as f64).ln()).abs() < 1e-7, "ln({x})");
        }
        assert!(worst(exp_m1_f32, f64::exp_m1, -80.0, 10.0) < 3e-7, "exp_m1 {}", worst(exp_m1_f32, f64::exp_m1, -80.0, 10.0));
        assert!(worst(exp_m1_f32, f64::exp_m1, -1e-6, 1e-6) < 3e-7);
        for x in [1.5e17f32, 3.0e10, 7.7e-3, 123.0] {
            let got = ln_f32(x) as f64;
            assert!((got - (x as f64).ln()).abs() <= 3e-7 * (x as f64).ln().abs(), "ln({x}) = {got} vs {}", (x as f64).ln());
        }
        let blended = sun_axis_blend8([3.1325288e-22, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [4.847396e-5, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.25167015, 1.0 - 0.25167015, true);
        let want = (3.1325288e-22f32 as f64).powf(1.0 - 0.25167015f32 as f64) * (4.847396e-5f32 as f64).powf(0.25167015f32 as f64);
        assert!((blended[0] as f64 / want - 1.0).abs() < 3e-6, "{} vs {want}", blended[0]);
        assert_eq!(exp_f32(-100.0), 0.0);
        assert_eq!(exp_f32(100.0), f32::INFINITY);
        assert_eq!(exp_f32(0.0), 1.0);
    }
}
