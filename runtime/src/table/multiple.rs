//! Multiple scattering: the sky radiance of the scattering orders ≥ 2, and the sky light on
//! a horizontal surface (ground irradiance from the sky, all orders).
//!
//! A set baked with multiple scattering carries two more tables ([`MultipleScattering`]):
//! - **multiple** (4D, RGB): the radiance scattered two or more times before reaching the
//!   viewer along the whole ray (r, μ) to the ground or the top, for a sun at (μs, ν),
//!   phase functions included, sun disk excluded (W m⁻² sr⁻¹ nm⁻¹). It uses the inscatter
//!   table's parameterization over its own, smaller axes ([`MultipleSizes`]), except that its
//!   ground rows are spaced by [`crate::mapping::multiple_ground_unit`]
//!   ([`crate::mapping::multiple_uvwz`]; format 6), which resolves the directions of downward
//!   rays near the ground. The multiply-scattered light has no sharp features (no shadow edge,
//!   no forward peak), but it grows from 0 with the ray's length, and near the ground the
//!   table's rows are far apart in length for ground rays: the table stores it divided by the
//!   ray's opacity 1 − T (per channel, [`multiple_normalization`]), a smooth mean source
//!   radiance, and a lookup multiplies the blend by the query ray's own 1 − T (for ground
//!   rays shorter than 1 km, T from the normalization model's optical depth blended into the
//!   table's, [`ground_ray_normalization_depth`]; format 7);
//! - **irradiance** (2D, RGB): the sky irradiance E_sky(r, μs) on a horizontal surface at
//!   radius r, ∫ L_sky(ω)·μ dω over the upper hemisphere, single and multiple scattering
//!   (W m⁻² nm⁻¹; the direct sun is not in it, see [`crate::Luts::sun_irradiance`]).
//!
//! The baker's `bake::multiple` fills them, either by orders of scattering (Bruneton 2017 in
//! this project's parameterization) or by Hillaire 2020's isotropic multiple-scattering LUT.

use crate::lut::{lerp, texel_pair};
use crate::mapping::{multiple_uvwz, LutSizes, Planet};

/// Name of the WGSL pipeline-overridable constant (sky.wgsl) that enables the
/// multiple-scattering lookups; a set without them builds its pipelines with it false.
pub const WGSL_HAS_MULTIPLE: &str = "SKYLUT_HAS_MULTIPLE";

/// Axes of the multiple-scattering radiance table (the inscatter table's four axes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MultipleSizes {
    /// Samples over the view–sun cosine ν.
    pub nu: u32,
    /// Samples over the sun zenith cosine μs.
    pub mu_s: u32,
    /// Samples over the view zenith cosine μ (even: half for ground rays, half for sky rays).
    pub mu: u32,
    /// Samples over the view height.
    pub r: u32,
}

impl Default for MultipleSizes {
    /// Chosen by measurement against the path tracer (docs/ACCURACY.md, "Multiple scattering"):
    /// 12 ν × 32 μs × 64 μ × 16 r (393 216 texels). 64 view-zenith rows instead of 32 take the
    /// daytime max error of the total sky radiance from 6.2 % to 2.3 % and its RMS from 1.2 % to
    /// 0.9 %; 24 or 32 height rows change nothing there. Format 6's tables (single scattering
    /// within 3 % in twilight, ground rows of [`crate::mapping::multiple_ground_unit`]): 12 ν
    /// slices instead of 8 take the twilight RMS from 5.2 % to 3.9 % and its p99 from 23 % to
    /// 13 % (limb rays from high up, whose multiply-scattered light comes from the sunlit air
    /// towards the sun: 8 slices are 44° apart next to it), 16 slices to 3.7 % / 11 % at 4/3
    /// the bytes and bake time; the day and sunset unchanged; 64 sun zeniths instead of 32 (at
    /// 8 ν, format 5) gave 4.4 %.
    fn default() -> Self {
        MultipleSizes { nu: 12, mu_s: 32, mu: 64, r: 16 }
    }
}

impl MultipleSizes {
    /// Width, height and depth of the 3D texture that packs the 4D table: ν slices of μs side
    /// by side along x, as in the inscatter table.
    pub fn extent(&self) -> [u32; 3] {
        [self.nu * self.mu_s, self.mu, self.r]
    }

    /// Number of texels.
    pub fn texel_count(&self) -> usize {
        let [w, h, d] = self.extent();
        w as usize * h as usize * d as usize
    }

    /// A [`LutSizes`] whose inscatter axes are these, so that the inscatter mapping functions
    /// ([`multiple_uvwz`], [`crate::mapping::multiple_texel`]) address this table.
    pub fn as_lut_sizes(&self, base: &LutSizes) -> LutSizes {
        LutSizes { inscatter_nu: self.nu, inscatter_mu_s: self.mu_s, inscatter_mu: self.mu, inscatter_r: self.r, ..*base }
    }

    /// Checks every axis; the error names the axis and its value.
    pub fn validate(&self) -> Result<(), String> {
        for (name, value, min) in [("nu", self.nu, 2), ("mu_s", self.mu_s, 2), ("mu", self.mu, 4), ("r", self.r, 2)] {
            if value < min || value > 1024 {
                return Err(format!("multiple-scattering size {name} = {value}: must be in {min}..=1024"));
            }
        }
        if self.mu % 2 != 0 {
            return Err(format!("multiple-scattering size mu = {}: must be even (ground and sky halves)", self.mu));
        }
        Ok(())
    }
}

/// Axes of the sky-irradiance table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IrradianceSizes {
    /// Samples over the sun zenith cosine, linear from the lowest covered μs to 1.
    pub mu_s: u32,
    /// Samples over the height, even in ρ = √(r² − R²) (dense near the ground, like the
    /// optical-depth table).
    pub r: u32,
}

impl Default for IrradianceSizes {
    /// 128 × 32 (48 KB in float). Against the path tracer, Bruneton 2017's 64 × 16 linear in
    /// height overestimated the sky light at 1 and 5 km by 4–8 % (rows 6.7 km apart, where the
    /// light falls off over the air's scale heights).
    fn default() -> Self {
        IrradianceSizes { mu_s: 128, r: 32 }
    }
}

impl IrradianceSizes {
    /// Number of texels.
    pub fn texel_count(&self) -> usize {
        self.mu_s as usize * self.r as usize
    }

    /// Checks every axis; the error names the axis and its value.
    pub fn validate(&self) -> Result<(), String> {
        for (name, value) in [("mu_s", self.mu_s), ("r", self.r)] {
            if !(2..=4096).contains(&value) {
                return Err(format!("irradiance size {name} = {value}: must be in 2..=4096"));
            }
        }
        Ok(())
    }
}

/// How a set's multiple scattering was baked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MultipleMethod {
    /// Orders of scattering 2..=N computed one after the other (N ≥ 2), each from the
    /// previous order's radiance and ground irradiance (Bruneton 2017).
    Orders(u32),
    /// Hillaire 2020: every order ≥ 2 approximated as isotropic, from a small 2D LUT of the
    /// multiply-scattered light per unit scattering coefficient, Ψ(r, μs).
    Lut,
}

impl MultipleMethod {
    /// The name used by the CLI and the file attribute: `orders-N` or `lut`.
    pub fn name(&self) -> String {
        match self {
            MultipleMethod::Orders(n) => format!("orders-{n}"),
            MultipleMethod::Lut => "lut".to_string(),
        }
    }

    /// Parses [`MultipleMethod::name`]'s output; the error names the bad value.
    pub fn from_name(name: &str) -> Result<MultipleMethod, String> {
        if name == "lut" {
            return Ok(MultipleMethod::Lut);
        }
        if let Some(n) = name.strip_prefix("orders-") {
            if let Ok(n) = n.parse::<u32>() {
                if (2..=32).contains(&n) {
                    return Ok(MultipleMethod::Orders(n));
                }
            }
        }
        Err(format!("multiple-scattering method {name:?}: expected \"lut\" or \"orders-N\" with N in 2..=32"))
    }
}

/// The multiple-scattering tables of a set (see the module doc).
#[derive(Clone, Debug, PartialEq)]
pub struct MultipleScattering {
    /// How they were baked.
    pub method: MultipleMethod,
    /// Axes of [`MultipleScattering::radiance`].
    pub sizes: MultipleSizes,
    /// Radiance of the orders ≥ 2 (W m⁻² sr⁻¹ nm⁻¹), texel (x, y, z) of the packed 3D
    /// texture at `x + w·(y + h·z)`.
    pub radiance: Vec<[f32; 3]>,
    /// Axes of [`MultipleScattering::irradiance`].
    pub irradiance_sizes: IrradianceSizes,
    /// Sky irradiance on a horizontal surface (W m⁻² nm⁻¹), texel (μs, r) at `μs + w·r`.
    pub irradiance: Vec<[f32; 3]>,
}

impl MultipleScattering {
    /// Radiance of the orders ≥ 2 along the whole ray (r, μ) for a sun at (μs, ν)
    /// (W m⁻² sr⁻¹ nm⁻¹), given the optical depth of that whole ray `optical_depth` (from the
    /// optical-depth table): the stored ratio blended quadrilinearly, times
    /// [`multiple_normalization`]. Zero for a sun below `planet.mu_s_min`. `base` gives the
    /// optical-depth sizes the mapping needs alongside (unused by it).
    #[allow(clippy::too_many_arguments)]
    pub fn radiance(&self, planet: &Planet, base: &LutSizes, r: f64, mu: f64, mu_s: f64, nu: f64, ray_hits_ground: bool, optical_depth: [f64; 3]) -> [f64; 3] {
        if mu_s < planet.mu_s_min {
            return [0.0; 3];
        }
        let r = r.clamp(planet.bottom_radius, planet.top_radius);
        let stored = self.ratio(planet, base, r, mu, mu_s, nu, ray_hits_ground);
        let n = multiple_normalization(optical_depth);
        std::array::from_fn(|c| stored[c] * n[c])
    }

    /// The stored ratio S = M / (1 − T) blended at the ray (r, μ), sun at (μs, ν): the mean
    /// source radiance of the orders ≥ 2 along the ray (W m⁻² sr⁻¹ nm⁻¹); 0 for a sun below
    /// `planet.mu_s_min`.
    #[allow(clippy::too_many_arguments)]
    pub fn ratio(&self, planet: &Planet, base: &LutSizes, r: f64, mu: f64, mu_s: f64, nu: f64, ray_hits_ground: bool) -> [f64; 3] {
        if mu_s < planet.mu_s_min {
            return [0.0; 3];
        }
        let r = r.clamp(planet.bottom_radius, planet.top_radius);
        let sizes = self.sizes.as_lut_sizes(base);
        table_4d(&self.radiance, &self.sizes, multiple_uvwz(planet, r, mu, mu_s, nu, ray_hits_ground, &sizes))
    }

    /// Sky irradiance on a horizontal surface at radius r for a sun at zenith cosine μs
    /// (W m⁻² nm⁻¹): bilinear over the table; zero for a sun below `planet.mu_s_min`.
    pub fn sky_irradiance(&self, planet: &Planet, r: f64, mu_s: f64) -> [f64; 3] {
        if mu_s < planet.mu_s_min {
            return [0.0; 3];
        }
        let [u, v] = irradiance_uv(planet, r, mu_s, &self.irradiance_sizes);
        let s = &self.irradiance_sizes;
        let (x0, x1, fx) = texel_pair(u, s.mu_s as usize);
        let (y0, y1, fy) = texel_pair(v, s.r as usize);
        let w = s.mu_s as usize;
        let at = |x: usize, y: usize, c: usize| self.irradiance[x + w * y][c] as f64;
        std::array::from_fn(|c| {
            let value = lerp(lerp(at(x0, y0, c), at(x1, y0, c), fx), lerp(at(x0, y1, c), at(x1, y1, c), fx), fy);
            value.max(0.0)
        })
    }
}

/// The normalization of the multiple-scattering table: the opacity 1 − e^{−τ} of the whole
/// ray, per channel, from its optical depth τ (computed without cancellation for short rays,
/// where it is ≈ τ ∝ the length). The table stores radiance / this; twin of
/// `multiple_normalization` in `runtime/shaders/sky.wgsl`.
pub fn multiple_normalization(optical_depth: [f64; 3]) -> [f64; 3] {
    optical_depth.map(|tau| -(-tau.max(0.0)).exp_m1())
}

/// The multiple scattering of the segment x→p of a ray, M(x) − T·M(p), from the stored ratios
/// S(x), S(p) of the two whole rays, the segment's transmittance T and the optical depth τ_p of
/// the whole ray from p: S(x)·(1 − T) + T·(1 − e^{−τ_p})·(S(x) − S(p)) — the same quantity
/// (M = S·(1 − e^{−τ}) and the ray from x is the segment then the ray from p), written so that
/// neither whole ray's opacity is differenced: for a short segment near the ground those are
/// differences of two large optical depths, off by per cents in f32, and M(x) − T·M(p) is a
/// 1/500 difference of two lookups. Clamped at 0. Twin of `multiple_segment` in sky.wgsl.
pub fn multiple_segment(ratio_x: [f64; 3], ratio_p: [f64; 3], transmittance: [f64; 3], optical_depth_p: [f64; 3]) -> [f64; 3] {
    let n_p = multiple_normalization(optical_depth_p);
    std::array::from_fn(|c| {
        let t = transmittance[c];
        (ratio_x[c] * (1.0 - t) + t * n_p[c] * (ratio_x[c] - ratio_p[c])).max(0.0)
    })
}

/// Ground rays shorter than this (m) are normalized by the model's optical depth
/// ([`short_ray_optical_depth`]), rays longer than twice it by the optical-depth table's, and
/// the two are blended by a raised-cosine weight in between ([`ground_ray_normalization_depth`]).
pub const SHORT_GROUND_RAY: f64 = 500.0;

/// Optical depth (per channel) of the first `d` metres (d ≤ ~1 km) of the ray (r, μ) in the
/// normalization model's exponential atmosphere (`model`: β_R e^{−h/H_R} + β_M e^{−h/H_M},
/// the scale heights of [`crate::normalization`]'s model), by 2-node Gauss–Legendre along the
/// ray: a sum without cancellation, where the table's τ(r_d, −μ_d) − τ(r, −μ) is a difference
/// of two optical depths ~10³ times larger (3–10 % off for the 1 m rays of the bottom row).
/// `None` when the model has no column to attenuate by. Twin of `short_ray_optical_depth` in
/// sky.wgsl.
pub fn short_ray_optical_depth(model: &crate::normalization::NormalizationModel, r: f64, mu: f64, d: f64) -> Option<[f64; 3]> {
    let planet = &model.planet;
    let has_mie = model.mie_column > 0.0;
    if model.reference_column <= 0.0 && !has_mie {
        return None;
    }
    let inv_h = [
        1.0 / crate::mapping::model_scale_height(planet, model.reference_column.max(0.0)).max(1e-9),
        1.0 / crate::normalization::model_mie_scale_height(planet, model.mie_column.max(0.0)).max(1e-9),
    ];
    let beta_r = if model.reference_column > 0.0 { model.rayleigh_scattering } else { [0.0; 3] };
    let beta_m = if has_mie { model.mie_extinction } else { [0.0; 3] };
    // Nodes d/2·(1 ∓ 1/√3), weights d/2.
    let offset = 0.5 / 3f64.sqrt();
    let mut tau = [0.0f64; 3];
    for x in [0.5 - offset, 0.5 + offset] {
        let h = crate::geometry::altitude_along_ray(r, mu, x * d, planet.bottom_radius).max(0.0);
        let (dr, dm) = ((-h * inv_h[0]).exp(), (-h * inv_h[1]).exp());
        for c in 0..3 {
            tau[c] += 0.5 * d * (beta_r[c] * dr + beta_m[c] * dm);
        }
    }
    Some(tau)
}

/// The weight of the table's optical depth in a ground ray's normalization (1 − it the model's):
/// 0 below [`SHORT_GROUND_RAY`], 1 from twice it, a raised cosine in the length d (m) between,
/// so the normalization stays smooth, C¹, across the rows. Twin of `ground_ray_table_weight`
/// in sky.wgsl.
pub fn ground_ray_table_weight(d: f64) -> f64 {
    let x = ((d - SHORT_GROUND_RAY) / SHORT_GROUND_RAY).clamp(0.0, 1.0);
    0.5 - 0.5 * (std::f64::consts::PI * x).cos()
}

/// The optical depth a ground ray of length `d` (m) is normalized by: the table's two-lookup
/// value (`table`) blended towards the model's (`short`, [`short_ray_optical_depth`]) by
/// [`ground_ray_table_weight`]. Each is evaluated only where its weight is not 0 (below
/// [`SHORT_GROUND_RAY`] the table's lookups are skipped, from twice it the model). The WGSL
/// twin is `ground_ray_optical_depth` in sky.wgsl.
pub fn ground_ray_normalization_depth(table: impl FnOnce() -> [f64; 3], short: impl FnOnce() -> Option<[f64; 3]>, d: f64) -> [f64; 3] {
    if d >= 2.0 * SHORT_GROUND_RAY {
        return table();
    }
    let Some(short) = short() else { return table() };
    let w = ground_ray_table_weight(d);
    if w == 0.0 {
        return short;
    }
    let table = table();
    std::array::from_fn(|c| (1.0 - w) * short[c] + w * table[c])
}

/// Encodes a multiple-scattering radiance for the table: radiance / [`multiple_normalization`]
/// (0 where the ray has no opacity: a vacuum holds no multiple scattering).
pub fn encode_multiple(radiance: [f64; 3], optical_depth: [f64; 3]) -> [f64; 3] {
    let n = multiple_normalization(optical_depth);
    std::array::from_fn(|c| if n[c] > 0.0 { radiance[c] / n[c] } else { 0.0 })
}

/// Texture coordinates (u over μs, v over r) of the irradiance table: linear in μs from
/// `planet.mu_s_min` to 1, and in ρ/ρ_top (ρ = √(r² − R²), ρ_top at the top of the atmosphere)
/// over the height, texel-centre remapped.
pub fn irradiance_uv(planet: &Planet, r: f64, mu_s: f64, sizes: &IrradianceSizes) -> [f64; 2] {
    let x_mu_s = ((mu_s - planet.mu_s_min) / (1.0 - planet.mu_s_min)).clamp(0.0, 1.0);
    let x_r = (planet.rho(r.clamp(planet.bottom_radius, planet.top_radius)) / planet.horizon_length()).clamp(0.0, 1.0);
    [crate::mapping::texel_centre_from_unit(x_mu_s, sizes.mu_s), crate::mapping::texel_centre_from_unit(x_r, sizes.r)]
}

/// The (r, μs) that irradiance texel (x, y) stands for; inverse of [`irradiance_uv`].
pub fn irradiance_texel(planet: &Planet, texel: [u32; 2], sizes: &IrradianceSizes) -> (f64, f64) {
    let x_mu_s = texel[0] as f64 / (sizes.mu_s - 1) as f64;
    let x_r = texel[1] as f64 / (sizes.r - 1) as f64;
    (planet.radius_from_rho(x_r * planet.horizon_length()), planet.mu_s_min + x_mu_s * (1.0 - planet.mu_s_min))
}

/// Quadrilinear lookup of a table packed like the inscatter table, at the coordinates
/// `[u_nu, u_mu_s, u_mu, u_r]` of [`multiple_uvwz`]; negative blends clamp to 0.
pub fn table_4d(table: &[[f32; 3]], sizes: &MultipleSizes, [u_nu, u_mu_s, u_mu, u_r]: [f64; 4]) -> [f64; 3] {
    let slice = sizes.mu_s as usize;
    let (w, h) = ((sizes.nu * sizes.mu_s) as usize, sizes.mu as usize);
    let nu_coord = u_nu * (sizes.nu as f64 - 1.0);
    let k0 = (nu_coord.floor() as usize).min((sizes.nu as usize).saturating_sub(2));
    let k1 = (k0 + 1).min(sizes.nu as usize - 1);
    let f_nu = if k1 == k0 { 0.0 } else { (nu_coord - k0 as f64).clamp(0.0, 1.0) };
    let (x0, x1, fx) = texel_pair(u_mu_s, slice);
    let (y0, y1, fy) = texel_pair(u_mu, h);
    let (z0, z1, fz) = texel_pair(u_r, sizes.r as usize);
    std::array::from_fn(|c| {
        let at = |k: usize, x: usize, y: usize, z: usize| table[k * slice + x + w * (y + h * z)][c] as f64;
        let bilinear = |k: usize, x: usize| lerp(lerp(at(k, x, y0, z0), at(k, x, y1, z0), fy), lerp(at(k, x, y0, z1), at(k, x, y1, z1), fy), fz);
        let column = |x: usize| lerp(bilinear(k0, x), bilinear(k1, x), f_nu);
        lerp(column(x0), column(x1), fx).max(0.0)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn method_names_round_trip_and_bad_ones_are_named() {
        for m in [MultipleMethod::Lut, MultipleMethod::Orders(2), MultipleMethod::Orders(4)] {
            assert_eq!(MultipleMethod::from_name(&m.name()).unwrap(), m);
        }
        for bad in ["orders-1", "orders-x", "bruneton", ""] {
            let e = MultipleMethod::from_name(bad).unwrap_err();
            assert!(e.contains(&format!("{bad:?}")), "{e}");
        }
    }

    #[test]
    fn irradiance_texels_invert_the_mapping() {
        let planet = crate::lut::planet_of(&crate::Atmosphere::earth());
        let sizes = IrradianceSizes::default();
        for (x, y) in [(0, 0), (5, 3), (63, 15)] {
            let (r, mu_s) = irradiance_texel(&planet, [x, y], &sizes);
            let [u, v] = irradiance_uv(&planet, r, mu_s, &sizes);
            assert!((u * sizes.mu_s as f64 - 0.5 - x as f64).abs() < 1e-9, "{u}");
            assert!((v * sizes.r as f64 - 0.5 - y as f64).abs() < 1e-9, "{v}");
        }
    }

    /// The ground-ray optical depth the multiple-scattering table is normalized by, against a
    /// direct integral of the Earth's extinction along the ray (2 048 midpoint nodes), for the
    /// rays of viewers near the ground: before format 7 the table's difference of two lookups
    /// was 3–11 % off for 1 m rays and 0.3–1.8 % for 10 m ones. Below 500 m it is the model's
    /// alone: Earth's Rayleigh and Mie profiles are exponentials with the model's scale heights
    /// (8 km, 1.2 km; its ozone is zero below 10 km), so what is left is the 2-node
    /// Gauss–Legendre error, (d/H)⁴/4320 ≤ 10⁻⁴ for d ≤ 1 km over H_M; from 500 m to 1 km the
    /// blend takes in the table's difference, whose error there is ≤ 6·10⁻⁴ (measured 2·10⁻⁴
    /// to 6·10⁻⁴ on 0.5–2.5 km rays from 500 m). So 10⁻³, on the rays under 1 km (longer ones
    /// are the table's alone, as before format 7).
    #[cfg(feature = "embedded-luts")]
    #[test]
    fn short_ground_rays_have_the_direct_integrals_optical_depth() {
        let sky = crate::Sky::earth();
        let luts = sky.luts();
        let a = luts.atmosphere();
        let bottom = a.bottom_radius;
        // Rays of the model alone and of the blend.
        let mut cases = [0; 2];
        for h in [1.0, 10.0, 100.0, 300.0, 500.0, 900.0] {
            for mu in [-0.05f64, -0.2, -0.7, -1.0] {
                let r = bottom + h;
                let d = crate::geometry::distance_to_bottom(r, mu, bottom);
                // Longer rays take the table's difference alone (≤ 1.3·10⁻³ off at 2 km).
                if d >= 2.0 * SHORT_GROUND_RAY {
                    continue;
                }
                cases[(d > SHORT_GROUND_RAY) as usize] += 1;
                let n = 2048;
                let mut direct = [0.0f64; 3];
                for i in 0..n {
                    let t = (i as f64 + 0.5) / n as f64 * d;
                    let e = a.extinction_at(crate::geometry::altitude_along_ray(r, mu, t, bottom));
                    for c in 0..3 {
                        direct[c] += e[c] * d / n as f64;
                    }
                }
                let tau = luts.whole_ray_optical_depth(r, mu, true);
                for c in 0..3 {
                    let error = (tau[c] / direct[c] - 1.0).abs();
                    assert!(error < 1e-3, "h {h} m, μ {mu} (d {d:.1} m), channel {c}: τ {} against {} ({error:.2e})", tau[c], direct[c]);
                }
            }
        }
        assert!(cases[0] >= 8 && cases[1] >= 3, "{cases:?}");
    }

    #[test]
    fn sizes_are_validated_by_name() {
        assert!(MultipleSizes::default().validate().is_ok());
        let e = MultipleSizes { mu: 7, ..MultipleSizes::default() }.validate().unwrap_err();
        assert!(e.contains("mu = 7"), "{e}");
        let e = IrradianceSizes { r: 1, ..IrradianceSizes::default() }.validate().unwrap_err();
        assert!(e.contains("r = 1"), "{e}");
    }
}
