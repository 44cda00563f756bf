//! The per-frame sky-view table (Hillaire 2020, "A Scalable and Production Ready Sky and
//! Atmosphere Rendering Technique"): for one viewer height and one sun, a small
//! latitude–longitude table of everything seen along each view direction except the sun disk
//! (single-scattered sky radiance with the phase functions applied, plus the lit ground below
//! the horizon), filled by marching the view rays with the optical-depth table for the sun's
//! transmittance. A pixel then costs four bilinear fetches (each part's f16 value and
//! residual, hardware-filtered on the GPU), and the sun angle is exact (no ν or μs
//! interpolation as in the 4D table). [`SkyViewLut::new`] (or [`crate::Sky::for_sun`]) is
//! the CPU twin of the compute pass of `runtime/shaders/sky_view.wgsl` (same mapping, same
//! march, f64).
//!
//! **Mapping** (sun-relative, square roots only: no inverse trigonometry per pixel). The
//! azimuth φ ∈ [0, π] between the view and the sun (the sky is symmetric about the sun's
//! vertical plane) maps to u = ½√(1 − cos φ) = sin(φ/2)/√2 for cos φ ≥ 0 and
//! u = 1 − ½√(1 + cos φ) beyond: nearly uniform in φ (du/dφ between 1/4 and 1/(2√2), C¹ at
//! φ = π/2), not Hillaire's u = sin(φ/2) that crowds texels around the sun: the table holds the
//! phase-free parts, which have no forward peak (the phases are applied per pixel), and what
//! needs azimuths is the twilight sky away from the sun — measured in tests/tests/sky_view.rs,
//! 64 near-uniform azimuths match 192 of sin(φ/2) at a 94° sun, while 64 of sin(φ/2) lose to
//! the 4D tables there. The view zenith cosine μ maps, about the cosine μ_h of the planet's
//! horizon seen from the viewer (μ_h = −√(r² − R²)/r), to v = v_h(1 − √s(x)) above it with
//! x = 1 − √((1 − μ)/(1 − μ_h)) = 1 − sin(θ/2)/sin(θ_h/2), and to v = v_h + (1 − v_h)√s(x′)
//! below it with x′ = 1 − √((1 + μ)/(1 + μ_h)) = 1 − cos(θ/2)/cos(θ_h/2): x and x′ are nearly
//! linear in the angle from the horizon, so the square root crowds texels towards it from both
//! sides as Hillaire's v = ½(1 ∓ √(angle from the horizon / its range)) does, without the acos
//! (which costs as much as the rest of the pixel on lavapipe, measured). The horizon sits at
//! v_h = [`HORIZON_V`] = ⅔: the sky, where the errors are measured, gets two thirds of the
//! rows (288 rows, k = 4/π, a converged march: 1.4·10⁻⁴ RMS by day at 5 km with the horizon
//! at ½, 8.1·10⁻⁵ at ⅔). s(x) =
//! kx/(1 + (k − 1)x) with k = [`HORIZON_STRETCH`] = 2 crowds the rows further towards the
//! horizon (k = 1, 4/π, 2 at 288 rows, horizon at ½: 1.8, 1.4, 0.87·10⁻⁴ RMS by day at 5 km,
//! 2.3, 1.7, 1.2·10⁻³ max at an 88° sun; at ⅔: 8.1 and 4.9·10⁻⁵ for 4/π and 2;
//! baker/examples/sky_view_study.rs).
//!
//! **March**: composite Simpson over [`SKY_VIEW_INTERVALS`] intervals in x ∈ [0, 1] with
//! t = d·x² (nodes crowded towards the viewer, where the air is densest; the Jacobian 2dx),
//! from the viewer (moved to where the ray enters the atmosphere if it is above it) to the
//! ground or the top: per node the extinction and scattering, the sun's transmittance there
//! from the optical-depth table times the visible fraction of the disk, and the viewer's
//! optical depth to the node by a three-point rule over the last interval. It replaced a
//! 64-segment midpoint march (Hillaire's energy-conserving step, second order): measured
//! without a table (baker/examples/sky_view_study.rs, RMS by day on the ground), the midpoint
//! march gives 5.1·10⁻⁴ with 64 segments and 1.3·10⁻⁴ with 128; Simpson 1.7·10⁻⁴ with 32
//! intervals, 4.2·10⁻⁵ with 48, 1.7·10⁻⁵ with 64. Exact sun transmittance instead of the
//! optical-depth table's changes nothing by day and ≤ 3·10⁻⁵ at sunset.

use crate::geometry::{distance_to_bottom, distance_to_top, horizon_mu, radius_along_ray, ray_hits_ground, sun_mu_along_ray, sun_visible_fraction};
use crate::phase::{mie_phase, rayleigh_phase};
use crate::frame::{pixel_ndc, Frame};
use crate::render_cpu::sun_disk_radiance;
use crate::sky::{atmosphere_entry, Entry, Sky};
use glam::{DVec3, Vec3};

/// Default table size: 64 azimuths × 288 zenith angles (192 above the horizon), chosen by
/// measurement (baker/examples/sky_view_study.rs, errors vs the float64 reference over the cases
/// of tests/tests/sky_view.rs, 48 Simpson intervals, texels at f32 precision). RMS / max:
///
/// | rows | day, ground, sun 45° | day, 5 km, sun 30° | sunset 88°        | sunset 90°        |
/// |------|----------------------|--------------------|-------------------|-------------------|
/// | 144  | 1.2·10⁻⁴ / 2.5·10⁻⁴  | 1.8·10⁻⁴ / 6.1·10⁻⁴ | 3.7·10⁻⁴ / 2.9·10⁻³ | 2.0·10⁻³ / 2.7·10⁻² |
/// | 192  | 8.6·10⁻⁵ / 1.9·10⁻⁴  | 1.2·10⁻⁴ / 3.0·10⁻⁴ | 2.6·10⁻⁴ / 1.6·10⁻³ | 1.2·10⁻³ / 1.3·10⁻² |
/// | 240  | 6.3·10⁻⁵ / 1.3·10⁻⁴  | 8.2·10⁻⁵ / 2.0·10⁻⁴ | 1.7·10⁻⁴ / 1.1·10⁻³ | 6.5·10⁻⁴ / 6.7·10⁻³ |
/// | 288  | 5.3·10⁻⁵ / 1.1·10⁻⁴  | 5.7·10⁻⁵ / 1.7·10⁻⁴ | 1.2·10⁻⁴ / 9.2·10⁻⁴ | 5.6·10⁻⁴ / 5.3·10⁻³ |
/// | 384  | 4.5·10⁻⁵ / 1.1·10⁻⁴  | 3.5·10⁻⁵ / 9.2·10⁻⁵ | 7.1·10⁻⁵ / 4.7·10⁻⁴ | 3.3·10⁻⁴ / 3.6·10⁻³ |
///
/// against the 4D tables' 1.2·10⁻⁴ / 2.9·10⁻⁴, 1.5·10⁻⁴ / 4.1·10⁻⁴, 3.2·10⁻⁴ / 1.4·10⁻³ and
/// 2.3·10⁻³ / 7.7·10⁻³: 288 rows is the fewest better than those in every case with room
/// (240 is within 15 % of their max at 90°). The azimuths matter only at sunset and in
/// twilight: 32, 48, 64, 96 give 1.6·10⁻², 1.3·10⁻², 7.2·10⁻³, 4.0·10⁻³ RMS at 94° (the 4D
/// tables 2.4·10⁻²) and 1.0·10⁻³, 7.4·10⁻⁴, 5.6·10⁻⁴, 5.2·10⁻⁴ at 90°; by day all equal.
pub const SKY_VIEW_SIZE: [u32; 2] = [64, 288];

/// Simpson intervals per view ray (even; one node more), by measurement (same cases, 64 × 288
/// texels): RMS by day on the ground 4.6·10⁻⁴, 1.7·10⁻⁴, 8.6·10⁻⁵, 5.3·10⁻⁵, 3.7·10⁻⁵ with
/// 24, 32, 40, 48, 64 intervals (at 5 km and at sunset the rows dominate from 40 on).
pub const SKY_VIEW_INTERVALS: u32 = 48;

/// The scale of a texel's f16 residual part: residual = f16((value − f16(value))·2¹¹) (see
/// [`SkyViewLut`]).
pub const SKY_VIEW_RESIDUAL_SCALE: f64 = 2048.0;

/// The azimuth cosine between `view` and `sun` about the local vertical (z), 1 where either
/// is vertical.
pub fn azimuth_cosine(view: DVec3, sun: DVec3) -> f64 {
    let (v, s) = (view.truncate(), sun.truncate());
    let n = v.length() * s.length();
    if n < 1e-12 { 1.0 } else { (v.dot(s) / n).clamp(-1.0, 1.0) }
}

/// Texture coordinates (u, v) in [0, 1]² of the view with zenith cosine `mu` and azimuth cosine
/// `cos_phi` to the sun, seen from radius `r` (the module doc's mapping).
pub fn sky_view_uv(r: f64, bottom: f64, mu: f64, cos_phi: f64) -> [f64; 2] {
    let mu_h = horizon_mu(r.max(bottom), bottom);
    let mu = mu.clamp(-1.0, 1.0);
    let v = if mu > mu_h {
        let x = 1.0 - ((1.0 - mu) / (1.0 - mu_h)).min(1.0).sqrt();
        HORIZON_V * (1.0 - horizon_stretch(x).max(0.0).sqrt())
    } else {
        let x = 1.0 - ((1.0 + mu) / (1.0 + mu_h).max(1e-12)).min(1.0).sqrt();
        HORIZON_V + (1.0 - HORIZON_V) * horizon_stretch(x).max(0.0).sqrt()
    };
    [azimuth_u(cos_phi), v]
}

/// v of the horizon: the sky above it gets the rows v ∈ [0, ⅔), the ground ⅓ (module doc).
pub const HORIZON_V: f64 = 2.0 / 3.0;

/// The mapping's k of s(x) = kx/(1 + (k − 1)x) (module doc).
pub const HORIZON_STRETCH: f64 = 2.0;

/// s(x) = kx/(1 + (k − 1)x): [0, 1] onto itself, slope k at the horizon (x = 0).
fn horizon_stretch(x: f64) -> f64 {
    HORIZON_STRETCH * x / (1.0 + (HORIZON_STRETCH - 1.0) * x)
}

/// The inverse of [`horizon_stretch`].
fn horizon_unstretch(y: f64) -> f64 {
    y / (HORIZON_STRETCH - (HORIZON_STRETCH - 1.0) * y)
}

/// u of the azimuth cosine `cos_phi` (the module doc's mapping).
pub fn azimuth_u(cos_phi: f64) -> f64 {
    let c = cos_phi.clamp(-1.0, 1.0);
    if c >= 0.0 { 0.5 * (1.0 - c).sqrt() } else { 1.0 - 0.5 * (1.0 + c).sqrt() }
}

/// The inverse of [`sky_view_uv`]: (μ, cos φ) at (u, v).
pub fn sky_view_angles(r: f64, bottom: f64, uv: [f64; 2]) -> (f64, f64) {
    let mu_h = horizon_mu(r.max(bottom), bottom);
    let [u, v] = uv;
    let mu = if v < HORIZON_V {
        let c = 1.0 - v / HORIZON_V;
        let t = 1.0 - horizon_unstretch(c * c);
        1.0 - t * t * (1.0 - mu_h)
    } else {
        let c = (v - HORIZON_V) / (1.0 - HORIZON_V);
        let t = 1.0 - horizon_unstretch(c * c);
        t * t * (1.0 + mu_h) - 1.0
    };
    let cos_phi = if u <= 0.5 { 1.0 - 4.0 * u * u } else { 4.0 * (1.0 - u) * (1.0 - u) - 1.0 };
    (mu.clamp(-1.0, 1.0), cos_phi.clamp(-1.0, 1.0))
}

/// The two texels a bilinear lookup of the sky-view table blends at unit coordinate `x` along
/// an axis of `n` ≥ 2 texels, the table's texel k lying at x = k/(n − 1) (its first and last
/// on the axis's ends), and the second's weight.
pub fn sky_view_texel_pair(x: f64, n: u32) -> (u32, u32, f64) {
    let p = (x * (n - 1) as f64).clamp(0.0, (n - 1) as f64);
    let i0 = (p.floor() as u32).min(n - 2);
    (i0, i0 + 1, p - i0 as f64)
}

/// The view ray of a sky-view texel, as [`sky_view_march`] marches it: where it enters the
/// atmosphere (the viewer itself when inside it), its radius there (m), whether it ends on the
/// ground, and its length there to the ground or the top (m).
#[derive(Clone, Copy, Debug)]
pub struct SkyViewRay {
    pub entry: Entry,
    pub r: f64,
    pub hits_ground: bool,
    pub length: f64,
}

/// The [`SkyViewRay`] from `height` (m) with view zenith cosine `mu`, sun zenith cosine `mu_s`
/// and azimuth cosine `cos_phi` between them; None when it misses the atmosphere.
pub fn sky_view_ray(sky: &Sky, height: f64, mu: f64, mu_s: f64, cos_phi: f64) -> Option<SkyViewRay> {
    let a = sky.atmosphere();
    let sin_view = (1.0 - mu * mu).max(0.0).sqrt();
    let sin_phi = (1.0 - cos_phi * cos_phi).max(0.0).sqrt();
    let view = DVec3::new(sin_view * cos_phi, sin_view * sin_phi, mu);
    let sun = DVec3::new((1.0 - mu_s * mu_s).max(0.0).sqrt(), 0.0, mu_s);
    let entry = atmosphere_entry(a, height, view, sun)?;
    let bottom = a.bottom_radius;
    let r = bottom + entry.height;
    let hits_ground = ray_hits_ground(r, entry.mu, bottom);
    let length = if hits_ground { distance_to_bottom(r, entry.mu, bottom) } else { distance_to_top(r, entry.mu, a.top_radius) };
    Some(SkyViewRay { entry, r, hits_ground, length })
}

/// What a texel stores for one view ray from `height` (m), view zenith cosine `mu`, sun zenith
/// cosine `mu_s`, azimuth cosine `cos_phi` between them, by the march of the module doc:
/// the phase-free Rayleigh and Mie inscatter (W m⁻² nm⁻¹), the lit ground's radiance divided
/// by the Rayleigh phase of the ray added to the Rayleigh part (so that the per-pixel
/// `P_R(ν)·rayleigh + P_M(ν)·mie` restores it). The CPU twin of `sky_view_march` in
/// sky_view.wgsl.
pub fn sky_view_march(sky: &Sky, height: f64, mu: f64, mu_s: f64, cos_phi: f64) -> [[f64; 3]; 2] {
    let a = sky.atmosphere();
    let luts = sky.luts();
    let Some(SkyViewRay { entry: e, r, hits_ground, length: d }) = sky_view_ray(sky, height, mu, mu_s, cos_phi) else {
        return [[0.0; 3]; 2];
    };
    let bottom = a.bottom_radius;
    // Composite Simpson in x ∈ [0, 1] with t = d·x² (dt/dx = 2dx): SKY_VIEW_INTERVALS
    // intervals, one node more; the optical depth from the viewer to each node by the
    // three-point rule h/12·(−f₋₁ + 8f₀ + 5f₁) over the last interval (the trapezoid on the
    // first, where f = σ·dt/dx rises linearly from 0).
    let m = SKY_VIEW_INTERVALS;
    let hx = 1.0 / m as f64;
    let mut rayleigh = [0.0f64; 3];
    let mut mie = [0.0f64; 3];
    let mut tau = [0.0f64; 3];
    let (mut f1, mut f2) = ([0.0f64; 3], [0.0f64; 3]); // σ·dt/dx at the previous two nodes
    for k in 0..=m {
        let x = k as f64 * hx;
        let t = d * x * x;
        let jacobian = 2.0 * d * x;
        let r_t = radius_along_ray(r, e.mu, t);
        let h = crate::geometry::altitude_along_ray(r, e.mu, t, bottom).max(0.0);
        let extinction = a.extinction_at(h);
        let f: [f64; 3] = std::array::from_fn(|c| extinction[c] * jacobian);
        for c in 0..3 {
            tau[c] += match k {
                0 => 0.0,
                1 => 0.5 * hx * (f1[c] + f[c]),
                _ => hx / 12.0 * (-f2[c] + 8.0 * f1[c] + 5.0 * f[c]),
            };
        }
        (f2, f1) = (f1, f);
        let (beta_r, beta_m) = (a.rayleigh_scattering_at(h), a.mie_scattering_at(h));
        let mu_s_t = sun_mu_along_ray(r, e.mu_s, e.nu, t, r_t);
        let sun_t = sun_transmittance(sky, r_t.max(bottom), mu_s_t);
        let weight = simpson_weight(k, m) * hx * jacobian;
        for c in 0..3 {
            let common = weight * (-tau[c]).exp() * a.solar_irradiance[c] * sun_t[c];
            rayleigh[c] += common * beta_r[c];
            mie[c] += common * beta_m[c];
        }
    }
    let transmittance = tau.map(|t| (-t).exp());
    // Light that reaches the viewer phase-included (the ground, the multiple scattering) joins
    // the Rayleigh part divided by its phase, which the per-pixel P_R(ν)·rayleigh restores.
    let phase_r = rayleigh_phase(e.nu);
    if hits_ground {
        let mu_s_ground = sun_mu_along_ray(r, e.mu_s, e.nu, d, bottom);
        let sky_light = luts.sky_irradiance(bottom, mu_s_ground);
        let tau = luts.optical_depth_to_top(bottom, mu_s_ground);
        for c in 0..3 {
            let sun = if mu_s_ground > 0.0 { a.solar_irradiance[c] * (-tau[c]).exp() * mu_s_ground } else { 0.0 };
            rayleigh[c] += a.ground_albedo[c] / std::f64::consts::PI * (sun + sky_light[c]) * transmittance[c] / phase_r;
        }
    }
    let multiple = luts.multiple_radiance(r, e.mu, e.mu_s, e.nu, hits_ground);
    for c in 0..3 {
        rayleigh[c] += multiple[c] / phase_r;
    }
    [rayleigh, mie]
}

/// Simpson's weight of node `k` of `m` intervals, in units of the interval: 1/3, 4/3, 2/3, …,
/// 4/3, 1/3.
fn simpson_weight(k: u32, m: u32) -> f64 {
    (if k == 0 || k == m { 1.0 } else if k % 2 == 1 { 4.0 } else { 2.0 }) / 3.0
}

/// Sunlight transmittance to radius `r` for a sun at zenith cosine `mu_s` (dimensionless),
/// times the visible fraction of the disk: [`crate::Luts::sun_transmittance`] (the
/// optical-depth table along the sun's ray, grazing rays clamped to the horizon; 1 when the
/// tables do not attenuate sunlight).
fn sun_transmittance(sky: &Sky, r: f64, mu_s: f64) -> [f64; 3] {
    let a = sky.atmosphere();
    let fraction = sun_visible_fraction(r, mu_s, a.bottom_radius, a.sun_angular_radius);
    if fraction <= 0.0 {
        return [0.0; 3];
    }
    sky.luts().sun_transmittance(r, mu_s).map(|t| fraction * t)
}

/// A sky-view table for one viewer height and one sun: `size` texels of phase-free Rayleigh
/// (+ ground) and Mie inscatter, each held as the GPU's rgba16float table holds it (a
/// filterable format: hardware bilinear fetches), in two f16 parts: the value rounded to f16
/// and the residual, f16((value − f16(value))·[`SKY_VIEW_RESIDUAL_SCALE`]), so that the sum
/// of the two bilinear fetches (the second divided by the scale) is the bilinear of the value
/// to ~2⁻²² relative (f16 alone, ≤ 2⁻¹¹ per texel, gave 1.7·10⁻⁴ RMS by day, above the 4D
/// tables: measured). One texture `4·size[0]` wide, each row the Rayleigh, Mie, Rayleigh
/// residual and Mie residual quarters. Texel (i, j) lies at uv = (i/(w − 1), j/(h − 1)), so
/// the zenith, the sun's azimuth and its opposite fall on texel centres.
#[derive(Clone, Debug)]
pub struct SkyViewLut {
    size: [u32; 2],
    height_m: f32,
    sun: Vec3,
    radius: f64,
    bottom: f64,
    texels: Vec<[f32; 3]>,
}

/// `v` rounded to the nearest f16, as an rgba16float texel stores it (f16's largest value is
/// 65 504; radiances here stay below ~10²).
fn half_texel(v: f64) -> f32 {
    half::f16::from_f64(v).to_f32()
}

/// The residual part of `v` (see [`SkyViewLut`]): f16((v − f16(v))·scale).
fn half_residual(v: f64) -> f32 {
    half_texel((v - half_texel(v) as f64) * SKY_VIEW_RESIDUAL_SCALE)
}

impl SkyViewLut {
    /// Fills the table for a viewer at `height_m` and the sun towards `sun` (ENU, any length).
    pub fn new(sky: &Sky, height_m: f32, sun: Vec3, size: [u32; 2]) -> SkyViewLut {
        let a = sky.atmosphere();
        let sun = sun.normalize_or(Vec3::Z);
        let radius = a.bottom_radius + (height_m as f64).max(0.0);
        let size = [size[0].max(2), size[1].max(2)];
        let mut texels = vec![[0.0f32; 3]; (4 * size[0] * size[1]) as usize];
        for j in 0..size[1] {
            for i in 0..size[0] {
                let uv = [i as f64 / (size[0] - 1) as f64, j as f64 / (size[1] - 1) as f64];
                let (mu, cos_phi) = sky_view_angles(radius, a.bottom_radius, uv);
                let [rayleigh, mie] = sky_view_march(sky, height_m as f64, mu, sun.z as f64, cos_phi);
                let (row, w, i) = ((4 * j * size[0]) as usize, size[0] as usize, i as usize);
                texels[row + i] = rayleigh.map(half_texel);
                texels[row + w + i] = mie.map(half_texel);
                texels[row + 2 * w + i] = rayleigh.map(half_residual);
                texels[row + 3 * w + i] = mie.map(half_residual);
            }
        }
        SkyViewLut { size, height_m, sun, radius, bottom: a.bottom_radius, texels }
    }

    /// Table size (azimuths, zenith angles; at least 2 each).
    pub fn size(&self) -> [u32; 2] {
        self.size
    }

    /// The viewer height and sun direction (unit) it was filled for.
    pub fn viewer(&self) -> (f32, Vec3) {
        (self.height_m, self.sun)
    }

    /// The texels, row by row (v), each row `size[0]` Rayleigh, Mie, Rayleigh-residual and
    /// Mie-residual texels (the GPU texture's layout).
    pub fn texels(&self) -> &[[f32; 3]] {
        &self.texels
    }

    /// The phase-free Rayleigh (+ ground) and Mie parts of texel (`i`, `j`) (W m⁻² nm⁻¹):
    /// each its value quarter plus its residual quarter / [`SKY_VIEW_RESIDUAL_SCALE`].
    pub fn parts(&self, i: u32, j: u32) -> [DVec3; 2] {
        let w = self.size[0];
        let texel = |quarter: u32| DVec3::from_array(self.texels[(4 * j * w + quarter * w + i) as usize].map(|x| x as f64));
        [texel(0) + texel(2) / SKY_VIEW_RESIDUAL_SCALE, texel(1) + texel(3) / SKY_VIEW_RESIDUAL_SCALE]
    }

    /// Radiance seen along `view` (ENU, any length), sun disk excluded: the phase functions
    /// of the view's own ν times the phase-free parts, each bilinear between the four nearest
    /// texels of its value and residual quarters (the twin of `sky_view_lookup`).
    pub fn radiance(&self, sky: &Sky, view: Vec3) -> Vec3 {
        let a = sky.atmosphere();
        let view = view.as_dvec3().normalize_or(DVec3::Z);
        let sun = self.sun.as_dvec3();
        let [u, v] = sky_view_uv(self.radius, self.bottom, view.z, azimuth_cosine(view, sun));
        let (w, h) = (self.size[0], self.size[1]);
        let (i0, i1, wu) = sky_view_texel_pair(u, w);
        let (j0, j1, wv) = sky_view_texel_pair(v, h);
        let corners = [self.parts(i0, j0), self.parts(i1, j0), self.parts(i0, j1), self.parts(i1, j1)];
        let part = |p: usize| {
            let top = corners[0][p] * (1.0 - wu) + corners[1][p] * wu;
            let below = corners[2][p] * (1.0 - wu) + corners[3][p] * wu;
            top * (1.0 - wv) + below * wv
        };
        let nu = view.dot(sun).clamp(-1.0, 1.0);
        (part(0) * rayleigh_phase(nu) + part(1) * mie_phase(a.mie_phase, a.mie_g, nu)).as_vec3()
    }
}

impl SkyViewLut {
    /// Everything seen along `view` (W m⁻² sr⁻¹ nm⁻¹): the table's radiance plus the
    /// limb-darkened sun disk where the ray misses the ground. The CPU twin of `fs_sky_view`.
    pub fn view_radiance(&self, sky: &Sky, view: Vec3) -> Vec3 {
        let view = view.normalize_or(Vec3::Z);
        let mut radiance = self.radiance(sky, view).as_dvec3();
        // The table's own split: below its horizon row (θ > θ_h) the ray hits the ground.
        let [_, v] = sky_view_uv(self.radius, self.bottom, view.z as f64, 1.0);
        if v <= HORIZON_V {
            radiance += sun_disk_radiance(sky, self.height_m, view, self.sun);
        }
        radiance.max(DVec3::ZERO).as_vec3()
    }
}

/// The CPU twin of the sky pass in [`crate::SkyMode::SkyView`]: the table for `frame`'s viewer
/// and sun (`size` texels), then the pixels of a `width × height` viewport, row by row from the
/// top, radiance × exposure in rgb, alpha 1.
pub fn render_frame_cpu_sky_view(sky: &Sky, frame: &Frame, width: u32, height: u32, size: [u32; 2]) -> Vec<[f32; 4]> {
    let lut = SkyViewLut::new(sky, frame.camera.height_m, frame.sun_direction, size);
    let mut out = Vec::with_capacity(width as usize * height as usize);
    for y in 0..height {
        for x in 0..width {
            let dir = frame.camera.direction(pixel_ndc(x, y, width, height));
            let l = lut.view_radiance(sky, dir) * frame.exposure;
            out.push([l.x, l.y, l.z, 1.0]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The WGSL twin's constants (runtime/shaders/sky_view.wgsl) equal these: a different
    /// interval count or mapping constant would only shift the GPU image by ~10⁻⁵, within the
    /// GPU-vs-CPU test's tolerance.
    #[test]
    fn wgsl_constants_match() {
        let wgsl = include_str!("../../shaders/sky_view.wgsl");
        let constant = |name: &str| -> f64 {
            let line = wgsl.lines().find(|l| l.starts_with(&format!("const {name}:"))).unwrap_or_else(|| panic!("{name} not in sky_view.wgsl"));
            let value = line.split('=').nth(1).unwrap().trim().trim_end_matches(';').trim_end_matches('u');
            value.parse().unwrap_or_else(|e| panic!("{name}: {value}: {e}"))
        };
        assert_eq!(constant("SKY_VIEW_INTERVALS"), SKY_VIEW_INTERVALS as f64);
        assert!((constant("SKY_VIEW_HORIZON_V") - HORIZON_V).abs() < 1e-15);
        assert_eq!(constant("SKY_VIEW_HORIZON_STRETCH"), HORIZON_STRETCH);
        assert_eq!(constant("SKY_VIEW_RESIDUAL_SCALE"), SKY_VIEW_RESIDUAL_SCALE);
    }

    #[test]
    fn mapping_round_trips_and_splits_at_the_horizon() {
        let bottom = 6_360_000.0;
        for r in [bottom, bottom + 2000.0, bottom + 100_000.0, bottom + 1e6] {
            let zenith_horizon = horizon_mu(r, bottom).acos();
            for &uv in &[[0.1, 0.2], [0.9, 0.66], [0.5, 0.67], [0.0, 0.99], [0.3, 0.75], [0.7, 0.4]] {
                let (mu, cos_phi) = sky_view_angles(r, bottom, uv);
                let back = sky_view_uv(r, bottom, mu, cos_phi);
                assert!((back[0] - uv[0]).abs() < 1e-9 && (back[1] - uv[1]).abs() < 1e-9, "r {r}: {uv:?} -> {back:?}");
                assert_eq!(uv[1] < HORIZON_V, mu.acos() < zenith_horizon, "r {r}: {uv:?}");
            }
        }
    }
}
