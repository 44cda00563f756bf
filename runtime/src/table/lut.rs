//! Baked tables in memory and their CPU sampling: optical depth (hence transmittance) and
//! single-scattered sky radiance.
//!
//! A [`Luts`] holds two tables, both over the parameterization of [`crate::mapping`]:
//! - the optical depth to the top of the atmosphere, τ(r, μ), RGB, over
//!   `optical_depth_mu × optical_depth_r` texels;
//! - the phase-free single-scattering inscatter, Rayleigh RGB and Mie RGB kept apart, over
//!   the 3D texture `(inscatter_nu·inscatter_mu_s) × inscatter_mu × inscatter_r`, in the
//!   parameterization and over the view heights of its [`LutDomain`]. A set baked from an
//!   atmosphere with `mie_enabled = false` has no Mie table (`mie` is empty) and its lookups
//!   return Mie = 0.
//!
//! Texel (x, y[, z]) is stored at index `x + width·(y + height·z)`.

use crate::atmosphere::Atmosphere;
use crate::exr_io::Precision;
use crate::geometry::{distance_to_bottom, distance_to_top, radius_along_ray, ray_hits_ground, sun_mu_along_ray};
use crate::mapping::{inscatter_uvwz, optical_depth_uv, LutDomain, LutSizes, Planet};
use crate::multiple::MultipleScattering;
use crate::normalization::{decode_inscatter, inscatter_normalization, sun_axis_blend, InscatterEncoding, NormalizationModel};
use crate::phase::{mie_phase, rayleigh_phase};

/// The baked tables of one atmosphere. Read them through the accessors; a bake builds them as
/// [`LutParts`] (plain data) and wraps them with [`Luts::from_parts`].
#[derive(Clone, Debug, PartialEq)]
pub struct Luts {
    /// The atmosphere the tables were baked from.
    pub(crate) atmosphere: Atmosphere,
    /// Axis sizes.
    pub(crate) sizes: LutSizes,
    /// Parameterization and covered view heights of the inscatter table.
    pub(crate) domain: LutDomain,
    /// How the inscatter values are normalized and interpolated along the sun axis.
    pub(crate) encoding: InscatterEncoding,
    /// Storage precision of the inscatter table (the optical depth is always float).
    pub(crate) precision: Precision,
    /// The power of two the inscatter table's stored samples are multiplied by (1 for float;
    /// for half, chosen by the bake to keep small values out of f16's subnormals). The
    /// `rayleigh` and `mie` vectors here are unscaled.
    pub(crate) storage_scale: f32,
    /// Optical depth to the top of the atmosphere (dimensionless), per texel, RGB.
    pub(crate) optical_depth: Vec<[f32; 3]>,
    /// Rayleigh column to the top of the atmosphere, ∫ρ_R dt (m), per texel of the same table.
    pub(crate) rayleigh_column: Vec<f32>,
    /// Rayleigh inscatter, phase-free (W m⁻² nm⁻¹; multiply by a phase function in sr⁻¹).
    pub(crate) rayleigh: Vec<[f32; 3]>,
    /// Mie inscatter, phase-free (W m⁻² nm⁻¹); empty when the atmosphere has Mie disabled
    /// (see [`Luts::has_mie`]).
    pub(crate) mie: Vec<[f32; 3]>,
    /// Multiple scattering (orders ≥ 2) and the sky-irradiance table, when the set was baked
    /// with them ([`crate::multiple`]); `None` for a single-scattering set.
    pub(crate) multiple: Option<MultipleScattering>,
    /// The atmosphere's vertical Mie column (m; `normalization::mie_vertical_column`), computed
    /// once: the normalization model of every lookup needs it, and its 512-interval integral
    /// per lookup was most of a lookup's cost.
    pub(crate) mie_column: f64,
}

/// [`Luts`] as plain data, for code that builds or edits tables (the baker, tests):
/// [`Luts::from_parts`] and [`Luts::into_parts`] convert. The vectors' lengths must match
/// `sizes` (and `multiple`'s its own sizes): the lookups index them by the sizes.
#[derive(Clone, Debug, PartialEq)]
pub struct LutParts {
    /// The atmosphere the tables were baked from.
    pub atmosphere: Atmosphere,
    /// Axis sizes.
    pub sizes: LutSizes,
    /// Parameterization and covered view heights of the inscatter table.
    pub domain: LutDomain,
    /// How the inscatter values are normalized and interpolated along the sun axis.
    pub encoding: InscatterEncoding,
    /// Storage precision of the inscatter table (the optical depth is always float).
    pub precision: Precision,
    /// The power of two the inscatter table's stored samples are multiplied by (1 for float;
    /// for half, chosen by the bake to keep small values out of f16's subnormals). The
    /// `rayleigh` and `mie` vectors here are unscaled.
    pub storage_scale: f32,
    /// Optical depth to the top of the atmosphere (dimensionless), per texel, RGB.
    pub optical_depth: Vec<[f32; 3]>,
    /// Rayleigh column to the top of the atmosphere, ∫ρ_R dt (m), per texel of the same table.
    pub rayleigh_column: Vec<f32>,
    /// Rayleigh inscatter, phase-free (W m⁻² nm⁻¹; multiply by a phase function in sr⁻¹).
    pub rayleigh: Vec<[f32; 3]>,
    /// Mie inscatter, phase-free (W m⁻² nm⁻¹); empty when the atmosphere has Mie disabled
    /// (see [`Luts::has_mie`]).
    pub mie: Vec<[f32; 3]>,
    /// Multiple scattering (orders ≥ 2) and the sky-irradiance table, when the set was baked
    /// with them ([`crate::multiple`]); `None` for a single-scattering set.
    pub multiple: Option<MultipleScattering>,
}

impl Luts {
    /// Wraps tables built as plain data (see [`LutParts`]).
    pub fn from_parts(parts: LutParts) -> Luts {
        let LutParts { atmosphere, sizes, domain, encoding, precision, storage_scale, optical_depth, rayleigh_column, rayleigh, mie, multiple } = parts;
        let mie_column = crate::normalization::mie_vertical_column(&atmosphere);
        Luts { atmosphere, sizes, domain, encoding, precision, storage_scale, optical_depth, rayleigh_column, rayleigh, mie, multiple, mie_column }
    }

    /// The tables as plain data, to edit them.
    pub fn into_parts(self) -> LutParts {
        let Luts { atmosphere, sizes, domain, encoding, precision, storage_scale, optical_depth, rayleigh_column, rayleigh, mie, multiple, .. } = self;
        LutParts { atmosphere, sizes, domain, encoding, precision, storage_scale, optical_depth, rayleigh_column, rayleigh, mie, multiple }
    }

    /// The atmosphere the tables were baked from.
    pub fn atmosphere(&self) -> &Atmosphere {
        &self.atmosphere
    }

    /// Axis sizes.
    pub fn sizes(&self) -> LutSizes {
        self.sizes
    }

    /// Parameterization and covered view heights of the inscatter table.
    pub fn domain(&self) -> LutDomain {
        self.domain
    }

    /// How the inscatter values are normalized and interpolated along the sun axis.
    pub fn encoding(&self) -> InscatterEncoding {
        self.encoding
    }

    /// Storage precision of the inscatter table.
    pub fn precision(&self) -> Precision {
        self.precision
    }

    /// The power of two the inscatter table's stored samples are multiplied by.
    pub fn storage_scale(&self) -> f32 {
        self.storage_scale
    }

    /// Optical depth to the top of the atmosphere per texel, RGB.
    pub fn optical_depth(&self) -> &[[f32; 3]] {
        &self.optical_depth
    }

    /// Rayleigh column to the top of the atmosphere (m) per texel of the optical-depth table.
    pub fn rayleigh_column(&self) -> &[f32] {
        &self.rayleigh_column
    }

    /// Rayleigh inscatter, phase-free (W m⁻² nm⁻¹), as stored (normalized, unscaled).
    pub fn rayleigh(&self) -> &[[f32; 3]] {
        &self.rayleigh
    }

    /// Mie inscatter, phase-free (W m⁻² nm⁻¹); empty without Mie.
    pub fn mie(&self) -> &[[f32; 3]] {
        &self.mie
    }

    /// Multiple scattering and the sky-irradiance table, when baked.
    pub fn multiple(&self) -> Option<&MultipleScattering> {
        self.multiple.as_ref()
    }

    /// Replaces (or removes) the multiple-scattering tables.
    pub fn set_multiple(&mut self, multiple: Option<MultipleScattering>) {
        self.multiple = multiple;
    }
}

/// Sky radiance and transmittance along one view ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RaySample {
    /// Scattered radiance reaching the viewer, phase applied, sun disk excluded
    /// (W m⁻² sr⁻¹ nm⁻¹): single scattering, plus the orders ≥ 2 when the set has them.
    pub radiance: [f64; 3],
    /// Transmittance of the ray (to the ground, the top, or the segment's end).
    pub transmittance: [f64; 3],
}

impl Luts {
    /// The planet geometry of the mapping, with this set's inscatter domain.
    pub fn planet(&self) -> Planet {
        planet_for(&self.atmosphere, &self.domain)
    }

    /// Whether the set holds a Mie inscatter table (false when baked with Mie disabled; the
    /// GPU paths are then built without the Mie lookups).
    pub fn has_mie(&self) -> bool {
        !self.mie.is_empty()
    }

    /// The WGSL pipeline-overridable constants a pipeline sampling these tables through
    /// `runtime/shaders/mapping.wgsl` and `runtime/shaders/sky.wgsl` must be built with:
    /// `SKYLUT_HAS_MULTIPLE` (a set with multiple scattering),
    /// `SKYLUT_LINEAR_MAPPING` (the parameterization), `SKYLUT_HAS_MIE`, `SKYLUT_SHADOW_MODEL` and
    /// `SKYLUT_GEOMETRIC_SUN`, `SKYLUT_SUN_MODEL` (the [`InscatterEncoding`] of
    /// `normalization.wgsl`), as wgpu's `PipelineCompilationOptions::constants` take them
    /// (1.0 = true).
    pub fn wgsl_constants(&self) -> [(&'static str, f64); 6] {
        let flag = |on: bool| if on { 1.0 } else { 0.0 };
        [
            (crate::multiple::WGSL_HAS_MULTIPLE, flag(self.multiple.is_some())),
            crate::mapping::wgsl_linear_mapping_constant(self.domain.parameterization),
            (crate::mapping::WGSL_HAS_MIE, flag(self.has_mie())),
            (crate::normalization::WGSL_SHADOW_MODEL, flag(self.encoding.shadow_model)),
            (crate::normalization::WGSL_GEOMETRIC_SUN, flag(self.encoding.geometric_sun)),
            (crate::normalization::WGSL_SUN_MODEL, flag(self.encoding.sun_model)),
        ]
    }

    /// Optical depth τ(r, μ) to the top of the atmosphere for a ray that does not hit the ground,
    /// interpolated linearly in μ and quadratically in r (see `optical_depth_texels`), clamped
    /// at ≥ 0. `r` is clamped to [bottom, top].
    pub fn optical_depth_to_top(&self, r: f64, mu: f64) -> [f64; 3] {
        let (texels, weights) = self.optical_depth_texels(r, mu);
        std::array::from_fn(|c| {
            let tau: f64 = texels.iter().zip(weights).map(|(&i, w)| w * self.optical_depth[i][c] as f64).sum();
            tau.max(0.0)
        })
    }

    /// Rayleigh column ∫ρ_R dt (m) of the ray (r, μ) to the top, interpolated like
    /// [`Luts::optical_depth_to_top`] and clamped at ≥ 0.
    pub fn rayleigh_column_to_top(&self, r: f64, mu: f64) -> f64 {
        let (texels, weights) = self.optical_depth_texels(r, mu);
        let column: f64 = texels.iter().zip(weights).map(|(&i, w)| w * self.rayleigh_column[i] as f64).sum();
        column.max(0.0)
    }

    /// The vertical Rayleigh column from the ground (m): texel 0 of the column channel.
    pub fn reference_column(&self) -> f64 {
        self.rayleigh_column[0] as f64
    }

    /// The six texels and weights of the optical-depth table at (r, μ): linear over the two
    /// nearest μ columns, quadratic (Lagrange) over the three nearest r rows. The rows are evenly
    /// spaced in ρ = √(r² − R²) while τ is close to linear in the height h ≈ ρ²/2R, so linear
    /// interpolation over ρ would be off by up to Δρ²/(8R) of height (6.3 m with 64 rows);
    /// the quadratic is exact for τ quadratic in ρ (≈ linear in h). Tables with fewer than 3 rows fall back to
    /// linear. Twin of `sky_optical_depth_and_column` in runtime/shaders/sky.wgsl.
    fn optical_depth_texels(&self, r: f64, mu: f64) -> ([usize; 6], [f64; 6]) {
        self.optical_depth_texels_with(&self.planet(), r, mu)
    }

    /// [`Luts::optical_depth_texels`] with the set's [`Luts::planet`] computed once by the
    /// caller (the CPU hot path of `Sky` keeps it).
    pub(crate) fn optical_depth_texels_with(&self, planet: &Planet, r: f64, mu: f64) -> ([usize; 6], [f64; 6]) {
        let planet = *planet;
        let r = r.clamp(planet.bottom_radius, planet.top_radius);
        let [u, v] = optical_depth_uv(&planet, r, mu, &self.sizes);
        let (w, h) = (self.sizes.optical_depth_mu as usize, self.sizes.optical_depth_r as usize);
        let (x0, x1, fx) = texel_pair(u, w);
        let y = (v * h as f64 - 0.5).clamp(0.0, (h - 1) as f64);
        let (rows, wy) = if h >= 3 {
            let j = (y.round() as usize).clamp(1, h - 2);
            let t = y - j as f64;
            ([j - 1, j, j + 1], [0.5 * t * (t - 1.0), 1.0 - t * t, 0.5 * t * (t + 1.0)])
        } else {
            let (y0, y1, fy) = texel_pair(v, h);
            ([y0, y1, y1], [1.0 - fy, fy, 0.0])
        };
        (
            std::array::from_fn(|k| (if k % 2 == 0 { x0 } else { x1 }) + w * rows[k / 2]),
            std::array::from_fn(|k| (if k % 2 == 0 { 1.0 - fx } else { fx }) * wy[k / 2]),
        )
    }

    /// Optical depth of the segment of length `d` (m) of the ray (r, μ), from two table lookups:
    /// τ(r, μ) − τ(r_d, μ_d) for rays that go up at the far end, and τ(r_d, −μ_d) − τ(r, −μ) for
    /// rays that point down (both terms then look up rays that miss the ground).
    pub fn optical_depth_segment(&self, r: f64, mu: f64, d: f64, ray_hits_ground: bool) -> [f64; 3] {
        self.optical_depth_segment_with(&self.planet(), r, mu, d, ray_hits_ground)
    }

    /// [`Luts::optical_depth_segment`] with the set's [`Luts::planet`] computed once by the caller.
    pub(crate) fn optical_depth_segment_with(&self, planet: &Planet, r: f64, mu: f64, d: f64, ray_hits_ground: bool) -> [f64; 3] {
        let r_d = radius_along_ray(r, mu, d);
        let mu_d = if r_d > 0.0 { ((r * mu + d) / r_d).clamp(-1.0, 1.0) } else { mu };
        let (a, b) = if ray_hits_ground {
            (self.optical_depth_to_top_with(planet, r_d, -mu_d), self.optical_depth_to_top_with(planet, r, -mu))
        } else {
            (self.optical_depth_to_top_with(planet, r, mu), self.optical_depth_to_top_with(planet, r_d, mu_d))
        };
        std::array::from_fn(|c| (a[c] - b[c]).max(0.0))
    }

    /// [`Luts::optical_depth_to_top`] with the set's [`Luts::planet`] computed once by the caller.
    pub(crate) fn optical_depth_to_top_with(&self, planet: &Planet, r: f64, mu: f64) -> [f64; 3] {
        let (texels, weights) = self.optical_depth_texels_with(planet, r, mu);
        std::array::from_fn(|c| {
            let tau: f64 = texels.iter().zip(weights).map(|(&i, w)| w * self.optical_depth[i][c] as f64).sum();
            tau.max(0.0)
        })
    }

    /// The constants of this set's inscatter normalization ([`crate::normalization`]).
    pub fn normalization_model(&self) -> NormalizationModel {
        NormalizationModel {
            planet: self.planet(),
            reference_column: self.reference_column(),
            rayleigh_scattering: self.atmosphere.rayleigh_scattering,
            sun_angular_radius: self.atmosphere.sun_angular_radius,
            mie_column: self.mie_column,
            mie_extinction: if self.atmosphere.mie_enabled { self.atmosphere.mie_extinction } else { [0.0; 3] },
            sun_attenuation: self.atmosphere.sun_attenuation,
            encoding: self.encoding,
        }
    }

    /// The sunlight transmittance to radius r for a sun at zenith cosine μs, without the sun
    /// disk's visible fraction: from the optical-depth table along μs raised to the geometric
    /// horizon at r (the grazing ray when the sun is below it), 1 when the atmosphere does not
    /// attenuate sunlight. The bake's nodes and the ground-ray normalization both use it.
    pub fn sun_transmittance(&self, r: f64, mu_s: f64) -> [f64; 3] {
        if !self.atmosphere.sun_attenuation {
            return [1.0; 3];
        }
        let mu = mu_s.max(crate::geometry::horizon_mu(r, self.atmosphere.bottom_radius));
        self.optical_depth_to_top(r, mu).map(|t| (-t).exp())
    }

    /// Phase-free inscatter (Rayleigh, Mie) of the whole ray (r, μ) to the ground or the top,
    /// for a sun at zenith cosine `mu_s` and view–sun cosine `nu` (W m⁻² nm⁻¹).
    /// Zero for a sun below the lowest covered zenith cosine; Mie zero without a Mie table.
    /// Above the domain's `max_view_height` the height coordinate clamps to the table's top
    /// row (see [`Luts::sample`]). The stored ratio is blended trilinearly over (ν, μ, r)
    /// within each of the two nearest sun-zenith columns, then between them (geometrically
    /// with [`InscatterEncoding::geometric_sun`]), and decoded with the normalization model
    /// evaluated at the exact query.
    pub fn inscatter(&self, r: f64, mu: f64, mu_s: f64, nu: f64, ray_hits_ground: bool) -> ([f64; 3], [f64; 3]) {
        let planet = self.planet();
        if mu_s < planet.mu_s_min {
            return ([0.0; 3], [0.0; 3]);
        }
        let r = r.clamp(planet.bottom_radius, planet.top_radius);
        let [u_nu, u_mu_s, u_mu, u_r] = inscatter_uvwz(&planet, r, mu, mu_s, nu, ray_hits_ground, &self.sizes);
        let s = &self.sizes;
        let (w, h, d) = ((s.inscatter_nu * s.inscatter_mu_s) as usize, s.inscatter_mu as usize, s.inscatter_r as usize);
        let slice = s.inscatter_mu_s as usize;
        // ν: linear between two slices of the x axis (none to blend with a single slice).
        let nu_coord = u_nu * (s.inscatter_nu as f64 - 1.0);
        let k0 = (nu_coord.floor() as usize).min((s.inscatter_nu as usize).saturating_sub(2));
        let k1 = (k0 + 1).min(s.inscatter_nu as usize - 1);
        let f_nu = if k1 == k0 { 0.0 } else { (nu_coord - k0 as f64).clamp(0.0, 1.0) };
        let (x0, x1, fx) = texel_pair(u_mu_s, slice);
        let (y0, y1, fy) = texel_pair(u_mu, h);
        let (z0, z1, fz) = texel_pair(u_r, d);
        // One sun-zenith column x: bilinear over (μ, r) in each ν slice, linear between slices.
        let column = |table: &[[f32; 3]], x: usize, c: usize| {
            let at = |k: usize, y: usize, z: usize| table[k * slice + x + w * (y + h * z)][c] as f64;
            let slice_value = |k: usize| lerp(lerp(at(k, y0, z0), at(k, y1, z0), fy), lerp(at(k, y0, z1), at(k, y1, z1), fy), fz);
            lerp(slice_value(k0), slice_value(k1), f_nu).max(0.0)
        };
        let geometric = self.encoding.geometric_sun;
        let stored = |table: &[[f32; 3]]| -> [f64; 3] {
            std::array::from_fn(|c| sun_axis_blend(column(table, x0, c), column(table, x1, c), fx, geometric))
        };
        let length = if ray_hits_ground {
            distance_to_bottom(r, mu, planet.bottom_radius)
        } else {
            distance_to_top(r, mu, planet.top_radius)
        };
        let norm = inscatter_normalization(&self.normalization_model(), &|r, mu| self.optical_depth_to_top(r, mu), r, mu, mu_s, nu, ray_hits_ground, length);
        let mie = if self.has_mie() { decode_inscatter(stored(&self.mie), norm.mie) } else { [0.0; 3] };
        (decode_inscatter(stored(&self.rayleigh), norm.rayleigh), mie)
    }

    /// Sky radiance and transmittance for a viewer at height `height` (m, clamped to
    /// [0, top − bottom]) looking along view zenith cosine `mu`, with the sun at zenith cosine
    /// `mu_s` and view–sun cosine `nu`. With `distance` = `Some(S)` (m) only the first S metres
    /// of the ray count (cut at the ground or the top): the inscatter is the difference of two
    /// lookups, S(x) − T(x→p)·S(p), as in Bruneton 2017.
    ///
    /// Heights above the inscatter domain's `max_view_height` (a restricted table, see
    /// [`LutDomain`]) read the inscatter table's top row: its height coordinate clamps there,
    /// while the view/sun coordinates and the normalization use the exact query ray, and the
    /// transmittance (from the optical-depth table, which always covers the whole atmosphere)
    /// stays exact. Such lookups — including the far end p of a segment — are outside the
    /// table's accuracy; restrict a table only to scenes whose viewers stay below it.
    pub fn sample(&self, height: f64, mu: f64, mu_s: f64, nu: f64, distance: Option<f64>) -> RaySample {
        self.sample_orders(height, mu, mu_s, nu, distance, true)
    }

    /// [`Luts::sample`] of the single scattering alone (the multiple-scattering table left out):
    /// what the float64 single-scattering reference is compared with.
    pub fn sample_single(&self, height: f64, mu: f64, mu_s: f64, nu: f64, distance: Option<f64>) -> RaySample {
        self.sample_orders(height, mu, mu_s, nu, distance, false)
    }

    fn sample_orders(&self, height: f64, mu: f64, mu_s: f64, nu: f64, distance: Option<f64>, multiple: bool) -> RaySample {
        let planet = self.planet();
        let r = (planet.bottom_radius + height.max(0.0)).min(planet.top_radius);
        let mu = mu.clamp(-1.0, 1.0);
        let hits_ground = ray_hits_ground(r, mu, planet.bottom_radius);
        let full_length = if hits_ground {
            distance_to_bottom(r, mu, planet.bottom_radius)
        } else {
            distance_to_top(r, mu, planet.top_radius)
        };
        let d = distance.map_or(full_length, |s| s.clamp(0.0, full_length));
        let tau = self.optical_depth_segment(r, mu, d, hits_ground);
        let transmittance = tau.map(|t| (-t).exp());
        let (mut rayleigh, mut mie) = self.inscatter(r, mu, mu_s, nu, hits_ground);
        if d < full_length {
            let r_p = radius_along_ray(r, mu, d);
            let mu_p = ((r * mu + d) / r_p).clamp(-1.0, 1.0);
            let mu_s_p = sun_mu_along_ray(r, mu_s, nu, d, r_p);
            let (rayleigh_p, mie_p) = self.inscatter(r_p, mu_p, mu_s_p, nu, hits_ground);
            for c in 0..3 {
                rayleigh[c] = (rayleigh[c] - transmittance[c] * rayleigh_p[c]).max(0.0);
                mie[c] = (mie[c] - transmittance[c] * mie_p[c]).max(0.0);
            }
        }
        let a = &self.atmosphere;
        let (p_r, p_m) = (rayleigh_phase(nu), mie_phase(a.mie_phase, a.mie_g, nu));
        let mut radiance: [f64; 3] = std::array::from_fn(|c| rayleigh[c] * p_r + mie[c] * p_m);
        if multiple && self.multiple.is_some() {
            let m = if d < full_length {
                let r_p = radius_along_ray(r, mu, d);
                let mu_p = ((r * mu + d) / r_p).clamp(-1.0, 1.0);
                let mu_s_p = sun_mu_along_ray(r, mu_s, nu, d, r_p);
                self.multiple_segment(r, mu, mu_s, nu, hits_ground, (r_p, mu_p, mu_s_p), transmittance)
            } else {
                self.multiple_radiance(r, mu, mu_s, nu, hits_ground)
            };
            for c in 0..3 {
                radiance[c] += m[c];
            }
        }
        RaySample { radiance, transmittance }
    }

    /// Radiance of the scattering orders ≥ 2 along the whole ray (r, μ) to the ground or the
    /// top, sun at (μs, ν) (W m⁻² sr⁻¹ nm⁻¹); zero for a set without multiple scattering.
    pub fn multiple_radiance(&self, r: f64, mu: f64, mu_s: f64, nu: f64, ray_hits_ground: bool) -> [f64; 3] {
        match &self.multiple {
            Some(m) => {
                let planet = self.planet();
                let r = r.clamp(planet.bottom_radius, planet.top_radius);
                m.radiance(&planet, &self.sizes, r, mu, mu_s, nu, ray_hits_ground, self.whole_ray_optical_depth(r, mu, ray_hits_ground))
            }
            None => [0.0; 3],
        }
    }

    /// Multiple scattering of the segment from (r, μ) to the point p = (r_p, μ_p, μs_p) on the
    /// same ray, whose transmittance is `transmittance` ([`crate::multiple::multiple_segment`]);
    /// zero for a set without multiple scattering.
    pub fn multiple_segment(&self, r: f64, mu: f64, mu_s: f64, nu: f64, ray_hits_ground: bool, (r_p, mu_p, mu_s_p): (f64, f64, f64), transmittance: [f64; 3]) -> [f64; 3] {
        let Some(m) = &self.multiple else { return [0.0; 3] };
        let planet = self.planet();
        let ratio_x = m.ratio(&planet, &self.sizes, r, mu, mu_s, nu, ray_hits_ground);
        let ratio_p = m.ratio(&planet, &self.sizes, r_p, mu_p, mu_s_p, nu, ray_hits_ground);
        let r_p = r_p.clamp(planet.bottom_radius, planet.top_radius);
        crate::multiple::multiple_segment(ratio_x, ratio_p, transmittance, self.whole_ray_optical_depth(r_p, mu_p, ray_hits_ground))
    }

    /// The multiple-scattering table's stored ratio S = M / (1 − T) at the ray (r, μ), sun at
    /// (μs, ν) ([`crate::multiple::MultipleScattering::ratio`]); zero without the table.
    pub fn multiple_ratio(&self, r: f64, mu: f64, mu_s: f64, nu: f64, ray_hits_ground: bool) -> [f64; 3] {
        match &self.multiple {
            Some(m) => m.ratio(&self.planet(), &self.sizes, r, mu, mu_s, nu, ray_hits_ground),
            None => [0.0; 3],
        }
    }

    /// Optical depth of the whole ray (r, μ) to the ground or the top (from the optical-depth
    /// table): what the multiple-scattering table is normalized by.
    pub fn whole_ray_optical_depth(&self, r: f64, mu: f64, ray_hits_ground: bool) -> [f64; 3] {
        if ray_hits_ground {
            self.ground_ray_optical_depth(r, mu, distance_to_bottom(r, mu, self.atmosphere.bottom_radius))
        } else {
            self.optical_depth_to_top(r, mu)
        }
    }

    /// The optical depth the multiple-scattering table normalizes the ground ray (r, μ) of
    /// length `d` (m) by: the table's segment, blended towards the model's for short rays
    /// ([`crate::multiple::ground_ray_normalization_depth`]).
    pub fn ground_ray_optical_depth(&self, r: f64, mu: f64, d: f64) -> [f64; 3] {
        crate::multiple::ground_ray_normalization_depth(
            || self.optical_depth_segment(r, mu, d, true),
            || crate::multiple::short_ray_optical_depth(&self.normalization_model(), r, mu, d),
            d,
        )
    }

    /// Sky irradiance on a horizontal surface at radius r (m) for a sun at zenith cosine μs
    /// (W m⁻² nm⁻¹): the light of the whole sky, all baked orders, without the direct sun
    /// ([`Luts::sun_irradiance`]). Zero for a set baked without multiple scattering (it has
    /// no irradiance table).
    pub fn sky_irradiance(&self, r: f64, mu_s: f64) -> [f64; 3] {
        match &self.multiple {
            Some(m) => m.sky_irradiance(&self.planet(), r, mu_s),
            None => [0.0; 3],
        }
    }

    /// Direct sunlight on a horizontal surface at radius r (m) for a sun at zenith cosine μs
    /// (W m⁻² nm⁻¹): E_sun·T_sun·(visible fraction of the disk)·max(μs, 0).
    pub fn sun_irradiance(&self, r: f64, mu_s: f64) -> [f64; 3] {
        let a = &self.atmosphere;
        let fraction = crate::geometry::sun_visible_fraction(r, mu_s, a.bottom_radius, a.sun_angular_radius);
        let t = self.sun_transmittance(r, mu_s);
        std::array::from_fn(|c| a.solar_irradiance[c] * t[c] * fraction * mu_s.max(0.0))
    }
}

/// The mapping's planet for an atmosphere, with the default inscatter domain (horizon-aware,
/// the whole atmosphere).
pub fn planet_of(atmosphere: &Atmosphere) -> Planet {
    planet_for(atmosphere, &LutDomain::default())
}

/// The mapping's planet for an atmosphere and an inscatter domain (assumed valid, see
/// [`LutDomain::validate`]).
pub fn planet_for(atmosphere: &Atmosphere, domain: &LutDomain) -> Planet {
    Planet {
        bottom_radius: atmosphere.bottom_radius,
        top_radius: atmosphere.top_radius,
        mu_s_min: atmosphere.mu_s_min(),
        max_view_height: domain.view_height_range(atmosphere.bottom_radius, atmosphere.top_radius),
        parameterization: domain.parameterization,
    }
}

/// The two texels a linear filter blends at texture coordinate `u` over `n` texels, and the
/// weight of the second; clamped to the edge texel centres.
pub(crate) fn texel_pair(u: f64, n: usize) -> (usize, usize, f64) {
    let x = (u * n as f64 - 0.5).clamp(0.0, (n - 1) as f64);
    let i0 = (x.floor() as usize).min(n.saturating_sub(2));
    let i1 = (i0 + 1).min(n - 1);
    (i0, i1, if i1 == i0 { 0.0 } else { x - i0 as f64 })
}

pub(crate) fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a + (b - a) * t
}
