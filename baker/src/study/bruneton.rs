//! A study, not the runtime: the first scattering order of Bruneton's "Precomputed
//! Atmospheric Scattering: a New Implementation" (2017; ebruneton/precomputed_atmospheric_scattering,
//! `atmosphere/functions.glsl`), re-implemented here to time and measure against this repo's
//! bake on the same device and the same queries (issue 8's "≥ 2× faster than Bruneton's
//! single-order precompute, at ≥ 5× its accuracy").
//!
//! - [`bake_bruneton`] runs his two precompute passes as one chain of wgpu compute passes
//!   (`bruneton.wgsl`, its WGSL twin): the transmittance table (256 × 64 texels over his
//!   (r, μ) mapping, 500 trapezoid intervals per profile along each ray to the top), then the
//!   single Rayleigh and Mie tables (8 ν × 32 μs × 128 μ × 32 r, packed 256 × 128 × 32 as his
//!   3D textures, 50 trapezoid intervals per view ray, the view ray's and the sun's
//!   transmittance read from the first table, the sun disc's visible fraction at the horizon
//!   as his smoothstep). Storage as his demo's: the transmittance in float32 (his RGBA32F),
//!   the scattering tables rounded to half floats (his `use_half_precision`, on in his demo:
//!   RGB16F / RGBA16F) for [`Precision::Half`], or kept in float32 for [`Precision::Float`].
//!   Separate Rayleigh and Mie tables (his `combine_scattering_textures = false`), so the Mie
//!   term is his exact single Mie, not the combined texture's extrapolation from one channel.
//! - [`BrunetonTables`] looks the tables up on the CPU as his `GetScattering` and
//!   `GetSkyRadiance` do for single scattering: his 4D → texture-coordinate mapping, trilinear
//!   filtering (clamp to edge) in the two ν slices around ν, lerped; Rayleigh and
//!   Cornette–Shanks phase functions applied (this repo's, the same formulas as his). Multiple
//!   scattering is ignored on both sides.
//!
//! The atmosphere is this repo's [`Atmosphere`] as uploaded for the runtime
//! ([`AtmosphereUniforms`]: the same two-layer density profiles as his `DensityProfile`, the
//! same coefficients, the lowest sun cosine `mu_s_min`). Units: metres, m⁻¹, W m⁻² nm⁻¹.

use crate::accuracy::Query;
use crate::bake::graph::{Binding, Chain, Pass};
use crate::gpu::{Gpu, GpuError};
use skylut::atmosphere::AtmosphereUniforms;
use skylut::phase::{mie_phase, rayleigh_phase};
use skylut::{Atmosphere, Precision, RaySample};
use std::time::{Duration, Instant};

/// Texels of his transmittance table: μ (x) × r (y).
pub const TRANSMITTANCE_SIZE: [u32; 2] = [256, 64];
/// ν slices of his scattering tables.
pub const SCATTERING_NU: u32 = 8;
/// μs texels per ν slice.
pub const SCATTERING_MU_S: u32 = 32;
/// μ texels (half for rays to the ground, half for rays to the top).
pub const SCATTERING_MU: u32 = 128;
/// r texels.
pub const SCATTERING_R: u32 = 32;
/// Texels of one scattering table as his 3D texture: (ν × μs) × μ × r.
pub const SCATTERING_SIZE: [u32; 3] = [SCATTERING_NU * SCATTERING_MU_S, SCATTERING_MU, SCATTERING_R];

/// `runtime/shaders/atmosphere.wgsl` followed by `bruneton.wgsl`.
pub static BRUNETON_WGSL: std::sync::LazyLock<String> =
    std::sync::LazyLock::new(|| skylut::shaders::compose(&["atmosphere.wgsl"]) + "\n" + include_str!("bruneton.wgsl"));

/// How long one [`bake_bruneton`] took.
#[derive(Clone, Copy, Debug)]
pub struct BrunetonTimes {
    /// Texture creation, both passes in one submission and the wait for the device (pipeline
    /// creation included the first time on a device, as in this repo's `bake_gpu`).
    pub passes: Duration,
    /// Reading the three tables back.
    pub readback: Duration,
}

/// His tables as read back, and what their lookup needs of the atmosphere.
#[derive(Clone, Debug)]
pub struct BrunetonTables {
    atmosphere: Atmosphere,
    /// Transmittance to the top (dimensionless), x (μ) fastest, float32.
    pub transmittance: Vec<[f32; 3]>,
    /// Single Rayleigh scattering without phase (W m⁻² nm⁻¹), x = ν slice × 32 + μs fastest,
    /// then μ, then r.
    pub rayleigh: Vec<[f32; 3]>,
    /// Single Mie scattering without phase (W m⁻² nm⁻¹), laid out as `rayleigh`.
    pub mie: Vec<[f32; 3]>,
    /// Storage of `rayleigh` and `mie`.
    pub precision: Precision,
}

/// One texel of his scattering tables: what it stands for, his `GetRMuMuSNuFromScatteringTextureUvwz`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScatteringTexel {
    /// Radius (m).
    pub r: f64,
    /// View zenith cosine.
    pub mu: f64,
    /// Sun zenith cosine.
    pub mu_s: f64,
    /// View–sun cosine of the ν slice (before the pass clamps it to what μ, μs allow).
    pub nu: f64,
    pub hits_ground: bool,
}

/// How his single-scattering pass filters the transmittance table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransmittanceFiltering {
    /// Four `textureLoad`s of the float32 table and two lerps: exact, as this repo's passes
    /// read their tables (rgba32float is not filterable in core WebGPU).
    Loads,
    /// `textureSampleLevel` of a half-float copy through a linear sampler: the texture unit's
    /// path his GL code takes (on an RGBA32F texture there), here at half precision.
    Sampler,
}

/// Runs his first order on `gpu` for `atmosphere`: transmittance then single scattering, one
/// submission, then reads the tables back, the scattering tables stored at `precision`; the
/// transmittance read with [`TransmittanceFiltering::Loads`].
pub fn bake_bruneton(gpu: &Gpu, atmosphere: &Atmosphere, precision: Precision) -> Result<(BrunetonTables, BrunetonTimes), GpuError> {
    bake_bruneton_with(gpu, atmosphere, precision, TransmittanceFiltering::Loads)
}

/// [`bake_bruneton`] with the transmittance read as `filtering` says.
pub fn bake_bruneton_with(
    gpu: &Gpu,
    atmosphere: &Atmosphere,
    precision: Precision,
    filtering: TransmittanceFiltering,
) -> Result<(BrunetonTables, BrunetonTimes), GpuError> {
    let start = Instant::now();
    let uniforms = AtmosphereUniforms::new(atmosphere);
    let bytes = bytemuck::bytes_of(&uniforms);
    let mut chain = Chain::new(gpu);
    chain.texture("bruneton transmittance", [TRANSMITTANCE_SIZE[0], TRANSMITTANCE_SIZE[1], 0])?;
    chain.texture_with_format("bruneton transmittance half", [TRANSMITTANCE_SIZE[0], TRANSMITTANCE_SIZE[1], 0], wgpu::TextureFormat::Rgba16Float)?;
    let constants = [("BRUNETON_SAMPLED", if filtering == TransmittanceFiltering::Sampler { 1.0 } else { 0.0 })];
    chain.texture("bruneton rayleigh", SCATTERING_SIZE)?;
    chain.texture("bruneton mie", SCATTERING_SIZE)?;
    let wgsl = BRUNETON_WGSL.as_str();
    chain.run(&[
        Pass {
            label: "bruneton transmittance",
            wgsl,
            entry: "bruneton_transmittance",
            constants: &[],
            groups: vec![vec![
                (0, Binding::Uniform(bytes)),
                (1, Binding::Write("bruneton transmittance")),
                (5, Binding::Write("bruneton transmittance half")),
            ]],
            invocations: [TRANSMITTANCE_SIZE[0], TRANSMITTANCE_SIZE[1], 1],
        },
        Pass {
            label: "bruneton single scattering",
            wgsl,
            entry: "bruneton_single_scattering",
            constants: &constants,
            groups: vec![vec![
                (0, Binding::Uniform(bytes)),
                (2, Binding::Read("bruneton transmittance")),
                (6, Binding::Filtered("bruneton transmittance half")),
                (7, Binding::LinearSampler),
                (3, Binding::Write("bruneton rayleigh")),
                (4, Binding::Write("bruneton mie")),
            ]],
            invocations: SCATTERING_SIZE,
        },
    ])?;
    let passes = start.elapsed();
    let start = Instant::now();
    let rgb = |v: Vec<[f32; 4]>| v.into_iter().map(|t| [t[0], t[1], t[2]]).collect::<Vec<_>>();
    let stored = |v: Vec<[f32; 4]>| match precision {
        Precision::Float => rgb(v),
        Precision::Half => v.into_iter().map(|t| std::array::from_fn(|c| half::f16::from_f32(t[c]).to_f32())).collect(),
    };
    let transmittance = rgb(chain.read("bruneton transmittance")?);
    let rayleigh = stored(chain.read("bruneton rayleigh")?);
    let mie = stored(chain.read("bruneton mie")?);
    let readback = start.elapsed();
    Ok((BrunetonTables { atmosphere: atmosphere.clone(), transmittance, rayleigh, mie, precision }, BrunetonTimes { passes, readback }))
}

/// [0, 1] → texture coordinate of a table of `size` texels (texel centres at the ends).
fn texture_coord(x: f64, size: u32) -> f64 {
    0.5 / size as f64 + x * (1.0 - 1.0 / size as f64)
}

/// The inverse of [`texture_coord`].
fn unit_range(u: f64, size: u32) -> f64 {
    (u - 0.5 / size as f64) / (1.0 - 1.0 / size as f64)
}

fn safe_sqrt(a: f64) -> f64 {
    a.max(0.0).sqrt()
}

/// Linear, clamp-to-edge read of `table` (`size` texels, x fastest) at texture coordinates
/// `uvw` in [0, 1] per axis: the GPU's filtering of his textures (in f64; hardware weights
/// are quantized to a few bits, which this leaves out).
fn filtered<const N: usize>(table: &[[f32; 3]], size: [u32; N], uvw: [f64; N]) -> [f64; 3] {
    let mut corners = vec![(0usize, 1.0f64)];
    let mut stride = 1usize;
    for axis in 0..N {
        let p = uvw[axis] * size[axis] as f64 - 0.5;
        let base = p.floor();
        let f = p - base;
        let last = size[axis] as i64 - 1;
        let i0 = (base as i64).clamp(0, last) as usize;
        let i1 = (base as i64 + 1).clamp(0, last) as usize;
        corners = corners.iter().flat_map(|&(index, w)| [(index + i0 * stride, w * (1.0 - f)), (index + i1 * stride, w * f)]).collect();
        stride *= size[axis] as usize;
    }
    let mut out = [0.0; 3];
    for (index, w) in corners {
        for c in 0..3 {
            out[c] += w * table[index][c] as f64;
        }
    }
    out
}

impl BrunetonTables {
    fn bottom(&self) -> f64 {
        self.atmosphere.bottom_radius
    }

    fn top(&self) -> f64 {
        self.atmosphere.top_radius
    }

    /// Distance (m) from the ground to the top along the horizon: √(top² − bottom²).
    pub fn horizon_length(&self) -> f64 {
        (self.top() * self.top() - self.bottom() * self.bottom()).sqrt()
    }

    /// Distance (m) from radius `r` along view cosine `mu` to the top.
    pub fn distance_to_top(&self, r: f64, mu: f64) -> f64 {
        (-r * mu + safe_sqrt(r * r * (mu * mu - 1.0) + self.top() * self.top())).max(0.0)
    }

    /// Distance (m) from radius `r` along view cosine `mu` to the ground (if it hits it).
    pub fn distance_to_bottom(&self, r: f64, mu: f64) -> f64 {
        (-r * mu - safe_sqrt(r * r * (mu * mu - 1.0) + self.bottom() * self.bottom())).max(0.0)
    }

    /// Whether the ray (r, μ) hits the ground: his `RayIntersectsGround`.
    pub fn ray_hits_ground(&self, r: f64, mu: f64) -> bool {
        mu < 0.0 && r * r * (mu * mu - 1.0) + self.bottom() * self.bottom() >= 0.0
    }

    /// His transmittance texture coordinate of the ray (r m, μ).
    pub fn transmittance_uv(&self, r: f64, mu: f64) -> [f64; 2] {
        let h = self.horizon_length();
        let rho = safe_sqrt(r * r - self.bottom() * self.bottom());
        let d = self.distance_to_top(r, mu);
        let (d_min, d_max) = (self.top() - r, rho + h);
        [texture_coord((d - d_min) / (d_max - d_min), TRANSMITTANCE_SIZE[0]), texture_coord(rho / h, TRANSMITTANCE_SIZE[1])]
    }

    /// The ray (r m, μ) texel `[x, y]` of his transmittance table stands for: the Rust twin
    /// of `b_transmittance_r_mu` in `bruneton.wgsl` at the texel's centre.
    pub fn transmittance_texel(&self, texel: [u32; 2]) -> (f64, f64) {
        let x_mu = unit_range((texel[0] as f64 + 0.5) / TRANSMITTANCE_SIZE[0] as f64, TRANSMITTANCE_SIZE[0]);
        let x_r = unit_range((texel[1] as f64 + 0.5) / TRANSMITTANCE_SIZE[1] as f64, TRANSMITTANCE_SIZE[1]);
        let h = self.horizon_length();
        let rho = h * x_r;
        let r = (rho * rho + self.bottom() * self.bottom()).sqrt();
        let (d_min, d_max) = (self.top() - r, rho + h);
        let d = d_min + x_mu * (d_max - d_min);
        let mu = if d == 0.0 { 1.0 } else { ((h * h - rho * rho - d * d) / (2.0 * r * d)).clamp(-1.0, 1.0) };
        (r, mu)
    }

    /// Transmittance (dimensionless) of the ray (r m, μ) to the top, from his table.
    pub fn transmittance_to_top(&self, r: f64, mu: f64) -> [f64; 3] {
        filtered(&self.transmittance, TRANSMITTANCE_SIZE, self.transmittance_uv(r, mu))
    }

    /// Transmittance between radius `r` and the point `d` m along `mu`: his `GetTransmittance`.
    pub fn transmittance(&self, r: f64, mu: f64, d: f64, hits_ground: bool) -> [f64; 3] {
        let r_d = (d * d + 2.0 * r * mu * d + r * r).sqrt().clamp(self.bottom(), self.top());
        let mu_d = ((r * mu + d) / r_d).clamp(-1.0, 1.0);
        let (near, far) = if hits_ground {
            (self.transmittance_to_top(r_d, -mu_d), self.transmittance_to_top(r, -mu))
        } else {
            (self.transmittance_to_top(r, mu), self.transmittance_to_top(r_d, mu_d))
        };
        std::array::from_fn(|c| (near[c] / far[c]).min(1.0))
    }

    /// A of his μs mapping: the lowest sun cosine's distance to the top from the ground, as a
    /// fraction of its range.
    fn mu_s_range(&self) -> f64 {
        let (d_min, d_max) = (self.top() - self.bottom(), self.horizon_length());
        (self.distance_to_top(self.bottom(), self.atmosphere.mu_s_min()) - d_min) / (d_max - d_min)
    }

    /// His 4D scattering coordinate (u_ν, u_μs, u_μ, u_r) of (r m, μ, μs, ν):
    /// `GetScatteringTextureUvwzFromRMuMuSNu`.
    pub fn scattering_uvwz(&self, r: f64, mu: f64, mu_s: f64, nu: f64, hits_ground: bool) -> [f64; 4] {
        let (bottom, top) = (self.bottom(), self.top());
        let h = self.horizon_length();
        let rho = safe_sqrt(r * r - bottom * bottom);
        let u_r = texture_coord(rho / h, SCATTERING_R);
        let r_mu = r * mu;
        let discriminant = r_mu * r_mu - r * r + bottom * bottom;
        let half = SCATTERING_MU / 2;
        let u_mu = if hits_ground {
            let d = -r_mu - safe_sqrt(discriminant);
            let (d_min, d_max) = (r - bottom, rho);
            let x = if d_max == d_min { 0.0 } else { (d - d_min) / (d_max - d_min) };
            0.5 - 0.5 * texture_coord(x, half)
        } else {
            let d = -r_mu + safe_sqrt(discriminant + h * h);
            let (d_min, d_max) = (top - r, rho + h);
            0.5 + 0.5 * texture_coord((d - d_min) / (d_max - d_min), half)
        };
        let (d_min, d_max) = (top - bottom, h);
        let a = (self.distance_to_top(bottom, mu_s) - d_min) / (d_max - d_min);
        let u_mu_s = texture_coord((1.0 - a / self.mu_s_range()).max(0.0) / (1.0 + a), SCATTERING_MU_S);
        [(nu + 1.0) / 2.0, u_mu_s, u_mu, u_r]
    }

    /// What texel `[x, y, z]` of a scattering table stands for: the Rust twin of
    /// `b_scattering_texel` in `bruneton.wgsl` at the texel's centre.
    pub fn scattering_texel(&self, texel: [u32; 3]) -> ScatteringTexel {
        let (bottom, top) = (self.bottom(), self.top());
        let h = self.horizon_length();
        let [x, y, z] = texel;
        let uvwz = [
            (x / SCATTERING_MU_S) as f64 / (SCATTERING_NU - 1) as f64,
            ((x % SCATTERING_MU_S) as f64 + 0.5) / SCATTERING_MU_S as f64,
            (y as f64 + 0.5) / SCATTERING_MU as f64,
            (z as f64 + 0.5) / SCATTERING_R as f64,
        ];
        let rho = h * unit_range(uvwz[3], SCATTERING_R);
        let r = (rho * rho + bottom * bottom).sqrt();
        let half = SCATTERING_MU / 2;
        let (mu, hits_ground) = if uvwz[2] < 0.5 {
            let (d_min, d_max) = (r - bottom, rho);
            let d = d_min + (d_max - d_min) * unit_range(1.0 - 2.0 * uvwz[2], half);
            (if d == 0.0 { -1.0 } else { (-(rho * rho + d * d) / (2.0 * r * d)).clamp(-1.0, 1.0) }, true)
        } else {
            let (d_min, d_max) = (top - r, rho + h);
            let d = d_min + (d_max - d_min) * unit_range(2.0 * uvwz[2] - 1.0, half);
            (if d == 0.0 { 1.0 } else { ((h * h - rho * rho - d * d) / (2.0 * r * d)).clamp(-1.0, 1.0) }, false)
        };
        let x_mu_s = unit_range(uvwz[1], SCATTERING_MU_S);
        let (d_min, d_max) = (top - bottom, h);
        let big_a = self.mu_s_range();
        let a = (big_a - x_mu_s * big_a) / (1.0 + x_mu_s * big_a);
        let d = d_min + a.min(big_a) * (d_max - d_min);
        let mu_s = if d == 0.0 { 1.0 } else { ((h * h - d * d) / (2.0 * bottom * d)).clamp(-1.0, 1.0) };
        ScatteringTexel { r, mu, mu_s, nu: (uvwz[0] * 2.0 - 1.0).clamp(-1.0, 1.0), hits_ground }
    }

    /// Index of texel `[x, y, z]` in `rayleigh` / `mie`.
    pub fn scattering_index(texel: [u32; 3]) -> usize {
        let [w, h, _] = SCATTERING_SIZE;
        (texel[0] + w * (texel[1] + h * texel[2])) as usize
    }

    /// A scattering table's value at (r m, μ, μs, ν): his `GetScattering`, the two ν slices
    /// around ν each filtered trilinearly (within its μs range), then lerped.
    pub fn scattering(&self, table: &[[f32; 3]], r: f64, mu: f64, mu_s: f64, nu: f64, hits_ground: bool) -> [f64; 3] {
        let [u_nu, u_mu_s, u_mu, u_r] = self.scattering_uvwz(r, mu, mu_s, nu, hits_ground);
        let slices = SCATTERING_NU as f64;
        let x = u_nu * (slices - 1.0);
        let slice = x.floor();
        let lerp = x - slice;
        let lower = filtered(table, SCATTERING_SIZE, [(slice + u_mu_s) / slices, u_mu, u_r]);
        let upper = filtered(table, SCATTERING_SIZE, [(slice + 1.0 + u_mu_s) / slices, u_mu, u_r]);
        std::array::from_fn(|c| lower[c] * (1.0 - lerp) + upper[c] * lerp)
    }

    /// Single-scattered radiance (W m⁻² sr⁻¹ nm⁻¹, phase applied) and the view ray's
    /// transmittance for a viewer at `height` m (clamped into the atmosphere) looking along
    /// view cosine `mu`, sun at `mu_s`, view–sun cosine `nu`: his `GetSkyRadiance` with single
    /// scattering only; the transmittance is to the ground (his `GetTransmittance`) or the top.
    pub fn sky_sample(&self, height: f64, mu: f64, mu_s: f64, nu: f64) -> RaySample {
        let a = &self.atmosphere;
        let r = (self.bottom() + height.max(0.0)).min(self.top());
        let mu = mu.clamp(-1.0, 1.0);
        let hits_ground = self.ray_hits_ground(r, mu);
        let rayleigh = self.scattering(&self.rayleigh, r, mu, mu_s, nu, hits_ground);
        let mie = self.scattering(&self.mie, r, mu, mu_s, nu, hits_ground);
        let (p_r, p_m) = (rayleigh_phase(nu), mie_phase(a.mie_phase, a.mie_g, nu));
        let transmittance =
            if hits_ground { self.transmittance(r, mu, self.distance_to_bottom(r, mu), true) } else { self.transmittance_to_top(r, mu) };
        RaySample { radiance: std::array::from_fn(|c| rayleigh[c] * p_r + mie[c] * p_m), transmittance }
    }

    /// Whether query `q` is a ray to the ground from below his second r row (≈ 105 m above
    /// the ground for Earth): his r axis starts at the ground, where every ray to the ground
    /// has length 0, so such rays are interpolated between 0 and a ray ~10× longer (up to ~3×
    /// the true radiance, tests/tests/bruneton.rs).
    pub fn low_ray_to_ground(&self, q: &Query) -> bool {
        let second_row = self.scattering_texel([0, 0, 1]).r - self.bottom();
        let (mu, _, _) = q.cosines();
        q.height_m < second_row && self.ray_hits_ground(self.bottom() + q.height_m.max(0.0), mu)
    }

    /// [`BrunetonTables::sky_sample`] of an eval query.
    pub fn query_sample(&self, q: &Query) -> RaySample {
        let (mu, mu_s, nu) = q.cosines();
        self.sky_sample(q.height_m, mu, mu_s, nu)
    }
}

/// Device time of his first order and of this repo's single-scattering bake on one device,
/// from runs alternated in one process (see [`time_side_by_side`]).
#[derive(Clone, Copy, Debug)]
pub struct SideBySide {
    /// His passes (transmittance + single scattering, [`BrunetonTimes::passes`]): the first
    /// run on the device (pipeline creation included) and the fastest later one.
    pub bruneton_first: Duration,
    pub bruneton: Duration,
    /// The same with [`TransmittanceFiltering::Sampler`] (the texture unit's path).
    pub bruneton_sampled_first: Duration,
    pub bruneton_sampled: Duration,
    /// This repo's `bake_gpu` at the default sizes without multiple scattering (its report's
    /// `optical_depth + single_scattering`: the same span of work), first and fastest later.
    pub ours_first: Duration,
    pub ours: Duration,
    /// Later runs of each the fastest is taken from.
    pub runs: usize,
}

impl SideBySide {
    /// His warm pass time over ours (> 1: ours is faster).
    pub fn speedup(&self) -> f64 {
        self.bruneton.as_secs_f64() / self.ours.as_secs_f64()
    }

    /// His warm pass time with the sampler over ours.
    pub fn speedup_sampled(&self) -> f64 {
        self.bruneton_sampled.as_secs_f64() / self.ours.as_secs_f64()
    }
}

impl std::fmt::Display for SideBySide {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let ms = |d: Duration| 1e3 * d.as_secs_f64();
        write!(
            f,
            "Bruneton 2017 first order {:.0} ms (first run {:.0} ms), with the sampler {:.0} ms (first run {:.0} ms); ours {:.0} ms (first run {:.0} ms); Bruneton/ours {:.2}, with the sampler {:.2} (fastest of {} warm runs each, alternated)",
            ms(self.bruneton),
            ms(self.bruneton_first),
            ms(self.bruneton_sampled),
            ms(self.bruneton_sampled_first),
            ms(self.ours),
            ms(self.ours_first),
            self.speedup(),
            self.speedup_sampled(),
            self.runs
        )
    }
}

/// This repo's bake compared with his: the default options, single scattering only.
pub fn our_options() -> crate::BakeOptions {
    crate::BakeOptions { multiple: crate::bake::MultipleOptions { method: None, ..Default::default() }, ..Default::default() }
}

/// Times his first order ([`bake_bruneton`], half storage, with each
/// [`TransmittanceFiltering`]) and [`our_options`]' `bake_gpu` on `gpu`, alternating (so that the load of a shared machine falls on both), `runs` times each
/// after a first run of each: the first runs build the pipelines (if nothing on `gpu` has
/// built them before), the fastest later run is the least disturbed. Returns the times and
/// the last tables of each (his: with the loads, then with the sampler).
#[allow(clippy::type_complexity)]
pub fn time_side_by_side(gpu: &Gpu, atmosphere: &Atmosphere, runs: usize) -> Result<(SideBySide, BrunetonTables, BrunetonTables, skylut::Luts), GpuError> {
    let options = our_options();
    let ours_pass = |report: &crate::BakeReport| {
        report.passes.iter().find(|(name, _)| *name == "optical_depth + single_scattering").map(|(_, t)| *t).expect("bake_gpu reports its passes")
    };
    let (mut tables, times) = bake_bruneton(gpu, atmosphere, Precision::Half)?;
    let bruneton_first = times.passes;
    let sampled = |gpu| bake_bruneton_with(gpu, atmosphere, Precision::Half, TransmittanceFiltering::Sampler);
    let (mut sampled_tables, times) = sampled(gpu)?;
    let bruneton_sampled_first = times.passes;
    let (mut luts, report) = crate::bake_gpu(gpu, atmosphere, &options)?;
    let ours_first = ours_pass(&report);
    let (mut bruneton, mut bruneton_sampled, mut ours) = (Duration::MAX, Duration::MAX, Duration::MAX);
    for _ in 0..runs {
        let (t, times) = bake_bruneton(gpu, atmosphere, Precision::Half)?;
        bruneton = bruneton.min(times.passes);
        tables = t;
        let (t, times) = sampled(gpu)?;
        bruneton_sampled = bruneton_sampled.min(times.passes);
        sampled_tables = t;
        let (l, report) = crate::bake_gpu(gpu, atmosphere, &options)?;
        ours = ours.min(ours_pass(&report));
        luts = l;
    }
    Ok((SideBySide { bruneton_first, bruneton, bruneton_sampled_first, bruneton_sampled, ours_first, ours, runs }, tables, sampled_tables, luts))
}

/// His tables' and ours' single-scattering errors against the float64 reference on the
/// eval's queries, by the eval's groups ([`crate::eval::group_errors_by`]).
pub fn group_errors(tables: &BrunetonTables, queries: &[Query], reference: &[RaySample]) -> crate::eval::GroupErrors {
    crate::eval::group_errors_by(tables.atmosphere.bottom_radius, queries, reference, |q| tables.query_sample(q))
}

/// A Markdown table of single-scattering errors by the eval's groups, one column per method
/// (`columns`: name, errors): RMS / p99 / max in %, all channels pooled, and each group's count.
pub fn accuracy_table(columns: &[(&str, crate::eval::GroupErrors)]) -> String {
    let mut out = String::from("| group |");
    for (name, _) in columns {
        out += &format!(" {name}: RMS / p99 / max |");
    }
    out += "\n|---|";
    out += &"---|".repeat(columns.len());
    out += "\n";
    type Pick = fn(&crate::eval::GroupErrors) -> crate::accuracy::ErrorStats;
    let groups: [(&str, Pick); 6] = [
        ("day (sun ≤ 80°)", |e| e.sky.all),
        ("day horizon (±1°)", |e| e.horizon.all),
        ("sunset (80–90°)", |e| e.sunset.all),
        ("sunset horizon (±1°)", |e| e.sunset_horizon.all),
        ("twilight (90–102°, ≥ 10⁻⁶)", |e| e.twilight.all),
        ("view transmittance (≥ 10⁻³)", |e| e.transmittance.all),
    ];
    for (label, pick) in groups {
        out += &format!("| {label} (n = {}) |", pick(&columns[0].1).count);
        for (_, errors) in columns {
            let s = pick(errors);
            out += &format!(" {:.2} / {:.1} / {:.1} % |", 100.0 * s.rms, 100.0 * s.p99, 100.0 * s.max);
        }
        out += "\n";
    }
    out
}
