//! The hot path of [`crate::Sky`]: `sky_radiance`, `transmittance` and their batch forms,
//! f32 results from f32 tables without going through the f64 [`Luts::sample`].
//!
//! - **Per-set constants once** ([`HotPath::new`], kept by `Sky`): the planet, H, the sun-axis
//!   constant, the normalization model's scale height and k = β_R·c₀ per channel.
//! - **Per viewer once** ([`Viewer`]): everything that depends only on the viewer's height and
//!   the sun (the height and sun-zenith texels, the sunlight at the viewer, the
//!   optical-depth rows: [`RayOrigin`]); the batch calls build it once for all their views,
//!   the scalar calls keep the last one per thread ([`HotPath::viewer_for`],
//!   [`HotPath::origin_cache`]: a loop of scalar calls from one viewer costs what a batch does).
//! - **The ray's scalar geometry in f64**, the operations of `mapping.rs` and `lut.rs`
//!   (cosines, ground/sky decision, table coordinates, texel choice) with their square roots
//!   shared: D = (rμ)² − (r² − bottom²) decides the ground, S = √(D + H²) and √D give the
//!   inscatter mapping's distance and both optical-depth lookups of a whole ray (its far end
//!   at the ground is at zenith cosine −√D/bottom). The ground/sky decision and the view's
//!   normalization are the f64 path's exact expressions (a flip near the horizon would be a
//!   different ray); the rest differs from it by f64 rounding.
//! - **The bulk in f32**, without allocation: each inscatter texel's two sun columns as one
//!   run of 8 floats summed in glam's SIMD `Vec4` ([`InscatterTexels::columns`]), the
//!   optical-depth table as pre-paired texels (one 32-byte run per row, summed in f64), the
//!   16-node Simpson column of the normalization model ([`sunlit_model_column`]), the
//!   geometric sun-axis blend and every exponential (Cephes-style polynomials, [`exp_f32`],
//!   [`ln_f32`], [`exp_m1_f32`], within a few ulp of the correctly rounded values, tested
//!   below; the 4-lane ones in SSE2 vectors on x86_64, [`exp4`]).
//! - Sets with the sun-attenuated normalization model (`InscatterEncoding::sun_model`, the
//!   default tables' encoding) evaluate it in f32 for every ray, the Earth's shadow included
//!   (`sky_f32_sun_model.rs`: its 16 weighted nodes per piece as vector lanes, N kept as
//!   scaled factors because it spans more than f32's range). On sets without it, rays that
//!   the planet's shadow cuts (part of the ray behind the terminator: only with the sun low)
//!   evaluate the normalization with the f64 [`inscatter_normalization`] itself; tables with
//!   the study-only linear parameterization go through the f64 path whole.
//!
//! The results equal the f64 path's to ≤ 10⁻⁵ relative over the stability suite's domain
//! (`tests/tests/stability.rs`, `hot_path_matches_the_f64_path`, states the bound); `baker/benches/cpu_api.rs`
//! measures both side by side.
//!
//! A set with multiple scattering adds its orders ≥ 2 from their own table over the same
//! mapping (its own sizes: [`texels_4d`] picks the texels, [`InscatterTexels::linear`] blends
//! them in f32), times the whole ray's opacity from the optical-depth table.
//!
//! **The whole-ray transmittance** (`transmittance` without a distance, and its batch) is
//! one or two optical-depth lookups and a 4-lane exponential per ray:
//! - the batch takes its views [`LANES`] at a time as lane arrays (normalization, the ground
//!   decision, the square roots, the texel coordinates and indices in f64 vector lanes,
//!   branch-free: [`HotPath::whole_ray_coordinates`], [`HotPath::mu_texels`]); the rest of
//!   a batch, and the scalar call, run the same code with one lane;
//! - a lookup from one radius is a blend of two entries of that radius' [`RadiusSlice`] (the
//!   table's three rows already blended with their weights): the ground's is built per set,
//!   a viewer's once its calls reach [`SLICE_MIN_CALLS`] (a large batch at once, a loop of
//!   scalar calls from one height after that many, kept per thread in an [`OriginCache`]);
//!   until then the direct lookup forms the same sums, so the results do not depend on it;
//! - each ray's blend, far − near (ground rays) and f32 conversion run in f64x4 vectors in
//!   the AVX2 copies ([`whole_ray_minus_tau_avx2`]; the portable form elsewhere, the same
//!   numbers, tested), the sums in f64 (a ground ray's τ is the difference of two lookups).

use crate::atmosphere::MiePhase;
use crate::geometry::{distance_to_top, horizon_mu, radius_along_ray, ray_hits_ground};
use crate::lut::Luts;
use crate::mapping::{model_scale_height, texel_centre_from_unit, Parameterization, Planet};
use crate::normalization::{
    inscatter_normalization, NormalizationModel, MIN_RAY_LENGTH, MIN_SHADOW_FRACTION, MIN_SUN_TRANSMITTANCE, MODEL_COLUMN_INTERVALS,
};
use crate::phase::{mie_phase, rayleigh_phase};
use crate::sky_f32_sun_model::{SunModel, SunModelNorm};
use glam::{DVec3, Vec3, Vec4};
use std::cell::{Cell, UnsafeCell};
use std::sync::atomic::{AtomicU64, Ordering};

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
    has_mie: bool,
    sun_attenuation: bool,
    /// The vertical Rayleigh column c₀ (m).
    reference_column: f64,
    /// 1 / the model's scale height (m⁻¹).
    inv_scale_height: f32,
    /// k = β_R·c₀ per channel (lane 3 unused).
    k: [f32; 4],
    /// The f64 model, for rays the shadow cuts (sets without the sun-attenuated model).
    model: NormalizationModel,
    /// The sun-attenuated model in f32 (sets with it: `InscatterEncoding::sun_model`).
    sun: Option<SunModel>,
    mie_phase: MiePhase,
    mie_g: f64,
    /// The optical-depth table as texel pairs: entry (row, i) holds texels i and i + 1 of the
    /// row (the last texel twice at the row's end), each RGB and a zero lane: one 32-byte run
    /// per row of a lookup (32 bytes × 256 × 64 = 512 KiB for the default set).
    optical_depth: Box<[[f32; 8]]>,
    /// Its width (μ texels).
    optical_depth_width: usize,
    /// The optical-depth table at the ground (the far end of every ground ray), as a
    /// [`RadiusSlice`].
    ground_slice: RadiusSlice,
    /// The ground end's μ-axis map: top − bottom (m, the shortest distance to the top) and
    /// 1/(H − (top − bottom)) (m⁻¹).
    ground_d_min: f64,
    ground_inv_range: f64,
    /// The ground end's map to the μ texel coordinate: 1/(H − (top − bottom))·(n − 1), n the
    /// optical-depth table's width (m⁻¹).
    ground_texel_scale: f64,
    /// The largest μ texel coordinate, n − 1, and the largest first texel of a pair,
    /// max(n − 2, 0).
    last_texel: f64,
    last_first_texel: usize,
    /// H² = top² − bottom² (m²).
    horizon_squared: f64,
    /// This set's key in the per-thread caches of the scalar calls: unique per
    /// [`HotPath::new`] (a clone, of the same tables, shares it).
    id: u64,
    /// The CPU has AVX2 (the entry points then run their AVX2-compiled copies).
    #[cfg(target_arch = "x86_64")]
    avx2: bool,
}

/// How many views the batch calls process together (as vector lanes where the CPU has them).
const LANES: usize = 4;

/// Distinguishes the hot paths of different sets in the per-thread caches ([`HotPath::id`]).
static NEXT_ID: AtomicU64 = AtomicU64::new(0);

/// A scalar call's per-viewer key: the set, the height's and the sun's bits.
type ViewerKey = (u64, u32, [u32; 3]);

thread_local! {
    /// The last viewer a scalar `sky_radiance` built on this thread (see
    /// [`HotPath::viewer_for`]).
    static LAST_VIEWER: Cell<Option<(ViewerKey, DVec3, Viewer)>> = const { Cell::new(None) };
    /// The last ray origin the whole-ray `transmittance` calls built on this thread, and its
    /// [`RadiusSlice`] once a run of calls from that height asks for it (see
    /// [`HotPath::origin_cache`]).
    static LAST_ORIGIN: UnsafeCell<Option<OriginCache>> = const { UnsafeCell::new(None) };
}

/// Three optical-depth rows (offsets into the table), their weights, and ρ at their radius.
type Rows = ([usize; 3], [f64; 3], f64);

/// What a whole-ray optical-depth lookup from one viewer radius shares between its rays (see
/// [`HotPath::whole_ray_coordinates`] and [`HotPath::whole_ray_tau_from`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct RayOrigin {
    /// Viewer radius (m), in [bottom, top].
    r: f64,
    /// (r − bottom)(r + bottom) (m²).
    r2_minus_bottom2: f64,
    /// The optical-depth rows at r.
    rows: Rows,
    /// The μ-axis map at r: top − r (m) and 1/(ρ + H − (top − r)) (m⁻¹; 0 where that range is
    /// empty, as `mapping::optical_depth_uv`'s 0).
    d_min: f64,
    inv_range: f64,
    /// The same map to the μ texel coordinate: 1/(ρ + H − (top − r))·(n − 1) (m⁻¹).
    texel_scale: f64,
    /// top² − r² = (top − r)(top + r) (m², ≥ 0).
    top2_minus_r2: f64,
}

/// The optical-depth table at one radius: each μ texel's three rows blended with their
/// weights at that radius, Σ_k w_k·T_k (f64, lanes RGB and 0), plus the last texel once more
/// (so that texel i0 + 1 is always there). A whole-ray lookup from that radius is then the
/// linear blend of two adjacent entries instead of six texels; the direct lookup
/// ([`HotPath::optical_depth_at`]) forms the same sums in the same order, so both give the
/// same bits. 32 bytes per μ texel (8 KiB for the default 256).
#[derive(Clone, Debug, Default)]
pub(crate) struct RadiusSlice(Vec<[f64; 4]>);

impl RadiusSlice {
    /// The slice of the paired table `pairs` (width `width`) at `rows`.
    fn new(pairs: &[[f32; 8]], width: usize, rows: &Rows) -> RadiusSlice {
        let mut slice = RadiusSlice(Vec::new());
        slice.fill(pairs, width, rows);
        slice
    }

    /// Refills this slice (reusing its allocation) for `rows`.
    fn fill(&mut self, pairs: &[[f32; 8]], width: usize, rows: &Rows) {
        self.0.clear();
        self.0.extend((0..width).map(|i| row_blend(pairs, rows, i, 0)));
        self.0.push(row_blend(pairs, rows, width - 1, 0));
    }
}

/// Texel `i`'s (`half` 0) or texel i + 1's (`half` 4) three rows of the paired table blended
/// with the rows' weights: w₀T₀ + w₁T₁ + w₂T₂ in f64, in that order (see [`RadiusSlice`]).
#[inline(always)]
fn row_blend(pairs: &[[f32; 8]], rows: &Rows, i: usize, half: usize) -> [f64; 4] {
    let (offsets, wy, _) = rows;
    let t = offsets.map(|o| &pairs[o + i]);
    let mut out = [0.0f64; 4];
    for l in 0..4 {
        out[l] = wy[0] * t[0][half + l] as f64 + wy[1] * t[1][half + l] as f64 + wy[2] * t[2][half + l] as f64;
    }
    out
}

/// A thread's cached ray origin for the whole-ray transmittance calls: the set and height it
/// is for, how many calls in a row asked for it, and its [`RadiusSlice`] (valid once built).
#[derive(Debug)]
struct OriginCache {
    key: (u64, u32),
    origin: RayOrigin,
    calls: usize,
    slice: RadiusSlice,
    slice_valid: bool,
}

/// How many whole-ray lookups from one height pay for building its [`RadiusSlice`] (a few
/// hundred ns, against a few ns saved per lookup): the batch calls of at least this many
/// views build it at once, a run of scalar calls from one height after this many calls.
const SLICE_MIN_CALLS: usize = 64;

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
    /// The optical-depth rows and μ map at r (the whole ray's τ weights the multiple
    /// scattering).
    origin: RayOrigin,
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
    /// Both sun-zenith columns of `table`, each the trilinear sum over (ν, μ, r): (first,
    /// second), not clamped. A (ν, μ, r) texel's two columns are adjacent (x1 = x0 + 1, as
    /// `texel_pair` picks them in a table ≥ 2 wide), so each of the 8 texels is one run of 8
    /// floats (the two RGB triples and 2 floats past them, unused), summed lane by lane: the
    /// same operations, in the same order, as one texel at a time (the fallback below). A lookup whose last run
    /// would end past the table (its last texel), or a 1-wide sun axis, reads texel by texel.
    #[inline(always)]
    fn columns(&self, table: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
        let flat: &[f32] = bytemuck::cast_slice(table);
        let [x0, x1] = self.columns;
        // base[7] is the largest base (the larger texel of each pair: see `texels_4d`).
        if x1 == x0 + 1 && 3 * (self.base[7] + x0) + 8 <= flat.len() {
            // Two 4-lane SIMD sums (glam's `Vec4`): lanes 0–2 of `lo` the first column,
            // lane 3 of `lo` and 0–1 of `hi` the second.
            let (mut lo, mut hi) = (Vec4::ZERO, Vec4::ZERO);
            for i in 0..8 {
                let start = 3 * (self.base[i] + x0);
                // SAFETY: start + 8 ≤ 3·(base[7] + x0) + 8 ≤ flat.len() (checked above).
                let run = unsafe { flat.get_unchecked(start..start + 8) };
                let w = Vec4::splat(self.weight[i]);
                lo += w * Vec4::from_slice(&run[..4]);
                hi += w * Vec4::from_slice(&run[4..]);
            }
            return ([lo.x, lo.y, lo.z], [lo.w, hi.x, hi.y]);
        }
        let mut a = [0.0f32; 3];
        let mut b = [0.0f32; 3];
        for i in 0..8 {
            let (ta, tb) = (table[self.base[i] + x0], table[self.base[i] + x1]);
            for c in 0..3 {
                a[c] += self.weight[i] * ta[c];
                b[c] += self.weight[i] * tb[c];
            }
        }
        (a, b)
    }

    /// A table without normalization (plain RGB over the inscatter mapping, e.g. the
    /// multiple scattering): linear along the sun axis too, clamped at ≥ 0 after it (as
    /// `multiple::table_4d`).
    #[inline(always)]
    pub(crate) fn linear(&self, table: &[[f32; 3]]) -> [f32; 3] {
        let (a, b) = self.columns(table);
        std::array::from_fn(|c| (a[c] * self.sun_weight_complement + b[c] * self.sun_weight).max(0.0))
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
            has_mie: luts.has_mie(),
            sun_attenuation: a.sun_attenuation,
            reference_column: c0,
            inv_scale_height: (1.0 / model_scale_height(&planet, c0)) as f32,
            k: [0, 1, 2, 0].map(|c| (a.rayleigh_scattering[c] * c0) as f32),
            model,
            sun: (luts.encoding.sun_model && !linear && c0 > 0.0).then(|| SunModel::new(luts)),
            mie_phase: a.mie_phase,
            mie_g: a.mie_g,
            optical_depth: optical_depth_pairs(luts),
            optical_depth_width: luts.sizes.optical_depth_mu as usize,
            ground_slice: RadiusSlice::new(&optical_depth_pairs(luts), luts.sizes.optical_depth_mu as usize, &optical_depth_rows_at(&planet, h, luts, planet.bottom_radius)),
            ground_d_min: d_min,
            ground_inv_range: if h > d_min { 1.0 / (h - d_min) } else { 0.0 },
            ground_texel_scale: (if h > d_min { 1.0 / (h - d_min) } else { 0.0 }) * (luts.sizes.optical_depth_mu - 1) as f64,
            last_texel: (luts.sizes.optical_depth_mu - 1) as f64,
            last_first_texel: (luts.sizes.optical_depth_mu as usize).saturating_sub(2),
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            horizon_squared: (planet.top_radius - planet.bottom_radius) * (planet.top_radius + planet.bottom_radius),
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
        self.transmittance_baseline(luts, height, view, distance)
    }

    /// The portable copy as its own function, so that this dispatch saves no registers and
    /// takes no stack before it jumps to one of the copies.
    #[inline(never)]
    fn transmittance_baseline(&self, luts: &Luts, height: f32, view: Vec3, distance: Option<f32>) -> Vec3 {
        self.transmittance_portable(luts, height, view, distance)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn transmittance_avx2(&self, luts: &Luts, height: f32, view: Vec3, distance: Option<f32>) -> Vec3 {
        self.transmittance_with::<true>(luts, height, view, distance)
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
        self.transmittance_batch_with::<true>(luts, height, views, out)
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
    fn optical_depth_rows(&self, luts: &Luts, r: f64) -> Rows {
        optical_depth_rows_at(&self.planet, self.horizon_length, luts, r)
    }

    /// The optical-depth rows and μ-axis map of a viewer at radius r (in [bottom, top]).
    #[inline(always)]
    pub(crate) fn ray_origin(&self, luts: &Luts, r: f64) -> RayOrigin {
        let p = &self.planet;
        let rows = self.optical_depth_rows(luts, r);
        let d_min = p.top_radius - r;
        let d_max = rows.2 + self.horizon_length;
        RayOrigin {
            r,
            r2_minus_bottom2: (r - p.bottom_radius) * (r + p.bottom_radius),
            rows,
            d_min,
            inv_range: if d_max > d_min { 1.0 / (d_max - d_min) } else { 0.0 },
            texel_scale: (if d_max > d_min { 1.0 / (d_max - d_min) } else { 0.0 }) * (self.optical_depth_width - 1) as f64,
            top2_minus_r2: (p.top_radius - r) * (p.top_radius + r),
        }
    }

    /// The μ texel pair of the μ-axis unit coordinate `x` (unclamped):
    /// `texel_pair(texel_centre_from_unit(x, n), n)` with n the table's width, i.e. the texel
    /// coordinate x·(n − 1), the first texel i0 (≤ n − 2; 0 in a 1-wide table) and the weight
    /// of the second.
    #[inline(always)]
    fn mu_texel(&self, x: f64) -> (usize, f64) {
        let n = self.optical_depth_width;
        let coordinate = x.clamp(0.0, 1.0) * (n - 1) as f64;
        let i0 = floor_index(coordinate).min(n.saturating_sub(2));
        let f = if n < 2 { 0.0 } else { coordinate - i0 as i32 as f64 };
        (i0, f)
    }

    /// The μ texel pairs of texel coordinates `coordinate` (unclamped; [`HotPath::mu_texel`]
    /// of x with coordinate = x·(n − 1)), lane by lane: the first texel i0 (≤ n − 2; 0 in a
    /// 1-wide table, whose coordinate clamps to 0) and the weight of the second.
    #[inline(always)]
    fn mu_texels<const N: usize>(&self, coordinate: [f64; N]) -> ([usize; N], [f64; N]) {
        let mut texel = [0usize; N];
        let mut weight = [0.0f64; N];
        for i in 0..N {
            // max then min (not `clamp`, which checks its bounds on every call; NaN gives 0).
            let c = coordinate[i].max(0.0).min(self.last_texel);
            // SAFETY: c is in [0, n − 1] (finite: max turns NaN into 0) and n ≤ 4096
            // (`LutSizes::validate`), so it fits an i32.
            texel[i] = (unsafe { c.to_int_unchecked::<i32>() } as usize).min(self.last_first_texel);
            weight[i] = c - texel[i] as i32 as f64;
        }
        (texel, weight)
    }

    /// τ to the top over `rows` at the μ-axis unit coordinate `x` (unclamped): the rows'
    /// weights over r (quadratic), linear over the two nearest μ columns, in f64 (see
    /// [`HotPath::optical_depth_with_rows`]), ≥ 0; lane 3 is 0. The same sums in the same
    /// order as a lookup in the [`RadiusSlice`] of `rows` ([`HotPath::optical_depth_in`]).
    #[inline(always)]
    fn optical_depth_at(&self, rows: &Rows, x: f64) -> [f64; 4] {
        let (i0, f) = self.mu_texel(x);
        blend_mu(row_blend(&self.optical_depth, rows, i0, 0), row_blend(&self.optical_depth, rows, i0, 4), f)
    }

    /// τ to the top at the μ-axis unit coordinate `x` (unclamped) from a [`RadiusSlice`]: two
    /// adjacent entries blended, the same bits as [`HotPath::optical_depth_at`] at its rows.
    #[inline(always)]
    fn optical_depth_in(&self, slice: &RadiusSlice, x: f64) -> [f64; 4] {
        let (i0, f) = self.mu_texel(x);
        blend_mu(slice.0[i0], slice.0[i0 + 1], f)
    }

    /// The μ texel coordinates (unclamped: [`HotPath::mu_texels`] clamps them) of the
    /// optical-depth lookups of whole rays of zenith cosines `mu` (each in [−1, 1]) from
    /// `origin`, lane by lane and branch-free (so that the
    /// lanes vectorize): the near end's (at the viewer's rows; a ray to the top needs only
    /// this one), the far end's (at the ground's rows, used by ground rays), and whether the
    /// ray hits the ground (`geometry::ray_hits_ground`'s expression). With
    /// D = (rμ)² − (r² − bottom²) and S = √(D + H²), the distance to the top is −rμ + S along
    /// the ray and rμ + S backwards (a ground ray's τ is far − near: the near lookup looks up,
    /// along −μ); a ground ray meets the ground at zenith cosine −√D/bottom, from where the
    /// top is S − √D away.
    #[inline(always)]
    fn whole_ray_coordinates<const N: usize>(&self, origin: &RayOrigin, mu: [f64; N]) -> ([f64; N], [f64; N], [bool; N]) {
        let mut near = [0.0f64; N];
        let mut far = [0.0f64; N];
        let mut hits_ground = [false; N];
        for i in 0..N {
            let r_mu = origin.r * mu[i];
            let r_mu2 = r_mu * r_mu;
            let discriminant = r_mu2 - origin.r2_minus_bottom2;
            let ground = (mu[i] < 0.0) & (discriminant >= 0.0);
            // D + H² = (rμ)² + top² − r², ≥ 0.
            let s = (r_mu2 + origin.top2_minus_r2).sqrt();
            let root = discriminant.max(0.0).sqrt();
            let towards_top = if ground { r_mu } else { -r_mu };
            // Distances below the map's minimum clamp to texel 0 (as the f64 path's max(0)).
            near[i] = (towards_top + s - origin.d_min) * origin.texel_scale;
            far[i] = (s - root - self.ground_d_min) * self.ground_texel_scale;
            hits_ground[i] = ground;
        }
        (near, far, hits_ground)
    }

    /// τ of the whole rays of zenith cosines `mu` (each in [−1, 1]) from `origin`, to the
    /// ground or the top, as −τ in f32 (the exponential's argument): one optical-depth lookup
    /// for a ray to the top, two for a ground ray (far − near, in f64: both ends' τ can be
    /// large where their difference is small).
    #[inline(always)]
    fn whole_ray_minus_tau<const N: usize, const AVX2: bool>(&self, origin: &RayOrigin, slice: Option<&RadiusSlice>, mu: [f64; N]) -> [[f32; 4]; N] {
        let (near, far, hits_ground) = self.whole_ray_coordinates(origin, mu);
        // The texels of every lane first (vector lanes), then each lane's loads. Loops, not
        // closures: a closure is compiled without the AVX2 copy's features.
        let (near_texel, near_weight) = self.mu_texels(near);
        let (far_texel, far_weight) = self.mu_texels(far);
        let ground = &self.ground_slice.0;
        let mut minus_tau = [[0.0f32; 4]; N];
        for i in 0..N {
            let (i0, j0) = (near_texel[i], far_texel[i]);
            // The far end for every lane of a batch (two loads), kept for the ground rays: no
            // branch; a single ray (the scalar call) reads it only if it hits the ground (a
            // predictable branch in a loop over nearby views).
            let far = (N > 1 || hits_ground[i]).then(|| (pair_entry(ground, j0, 0), pair_entry(ground, j0, 1), far_weight[i]));
            minus_tau[i] = match slice {
                Some(slice) => whole_ray_minus_tau_of::<AVX2>((pair_entry(&slice.0, i0, 0), pair_entry(&slice.0, i0, 1), near_weight[i]), far, hits_ground[i]),
                None => {
                    let (a, b) = (row_blend(&self.optical_depth, &origin.rows, i0, 0), row_blend(&self.optical_depth, &origin.rows, i0, 4));
                    whole_ray_minus_tau_of::<AVX2>((&a, &b, near_weight[i]), far, hits_ground[i])
                }
            };
        }
        minus_tau
    }

    /// The transmittance e^{−τ} of the whole rays of zenith cosines `mu` (each in [−1, 1])
    /// from `origin` (whose [`RadiusSlice`] `slice` is, where it was built).
    #[inline(always)]
    fn whole_ray_transmittances<const N: usize, const AVX2: bool>(&self, origin: &RayOrigin, slice: Option<&RadiusSlice>, mu: [f64; N]) -> [Vec3; N] {
        // All four lanes (the fourth is the table's zero lane): four equal lanes vectorize.
        let minus_tau = self.whole_ray_minus_tau::<N, AVX2>(origin, slice, mu);
        let mut out = [Vec3::ZERO; N];
        for i in 0..N {
            let t = exp4(minus_tau[i]);
            out[i] = Vec3::new(t[0], t[1], t[2]);
        }
        out
    }

    /// τ of the whole ray (the multiple scattering's opacity) from `origin` given rμ, the
    /// ground decision, S and (ground rays) √D, as [`HotPath::whole_ray_coordinates`] defines
    /// them: the viewer's end by the direct lookup, the ground's from its [`RadiusSlice`].
    #[inline(always)]
    fn whole_ray_tau_from(&self, origin: &RayOrigin, r_mu: f64, hits_ground: bool, s: f64, root: f64) -> [f64; 4] {
        if !hits_ground {
            let x = ((-r_mu + s).max(0.0) - origin.d_min) * origin.inv_range;
            return self.optical_depth_at(&origin.rows, x);
        }
        let x_viewer = ((r_mu + s).max(0.0) - origin.d_min) * origin.inv_range;
        let x_ground = ((s - root).max(0.0) - self.ground_d_min) * self.ground_inv_range;
        let far = self.optical_depth_in(&self.ground_slice, x_ground);
        let near = self.optical_depth_at(&origin.rows, x_viewer);
        std::array::from_fn(|c| (far[c] - near[c]).max(0.0))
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
        self.transmittance_with::<false>(luts, height, view, distance)
    }

    /// [`HotPath::transmittance_portable`], with `AVX2` the AVX2 copy's explicit vectors
    /// ([`whole_ray_minus_tau_of`]; the same numbers).
    #[inline(always)]
    fn transmittance_with<const AVX2: bool>(&self, luts: &Luts, height_f32: f32, view: Vec3, distance: Option<f32>) -> Vec3 {
        let p = &self.planet;
        let height = (height_f32 as f64).max(0.0);
        let (r, mu, advanced) = if p.bottom_radius + height <= p.top_radius {
            (p.bottom_radius + height, unit(view).z, 0.0)
        } else {
            let Some(e) = crate::sky::atmosphere_entry(&luts.atmosphere, height, view.as_dvec3(), DVec3::Z) else {
                return Vec3::ONE;
            };
            ((p.bottom_radius + e.height).min(p.top_radius), e.mu, e.advanced)
        };
        let Some(distance) = distance else {
            if advanced != 0.0 {
                return self.whole_ray_transmittance::<AVX2>(&self.ray_origin(luts, r), None, mu.clamp(-1.0, 1.0));
            }
            // SAFETY: `cache` is dropped at this return, with no other call in between.
            let cache = unsafe { self.origin_cache(luts, height_f32, r, 1) };
            return self.whole_ray_transmittance::<AVX2>(&cache.origin, cache.slice_valid.then_some(&cache.slice), mu.clamp(-1.0, 1.0));
        };
        let rows = self.optical_depth_rows(luts, r);
        self.transmittance_from(luts, r, mu.clamp(-1.0, 1.0), Some(distance as f64 - advanced), &rows)
    }

    /// The transmittance e^{−τ} of the whole ray of zenith cosine `mu` from `origin` (and its
    /// `slice`, where built).
    #[inline(always)]
    fn whole_ray_transmittance<const AVX2: bool>(&self, origin: &RayOrigin, slice: Option<&RadiusSlice>, mu: f64) -> Vec3 {
        self.whole_ray_transmittances::<1, AVX2>(origin, slice, [mu])[0]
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
        self.transmittance_batch_with::<false>(luts, height, views, out)
    }

    /// [`HotPath::transmittance_batch_portable`], with `AVX2` as
    /// [`HotPath::transmittance_with`].
    #[inline(always)]
    fn transmittance_batch_with<const AVX2: bool>(&self, luts: &Luts, height: f32, views: &[Vec3], out: &mut [Vec3]) {
        let p = &self.planet;
        let h = (height as f64).max(0.0);
        if p.bottom_radius + h > p.top_radius {
            for (o, &v) in out.iter_mut().zip(views) {
                *o = self.transmittance(luts, height, v, None);
            }
            return;
        }
        // SAFETY: `cache` is dropped at this function's end; the loops below call no
        // `origin_cache`.
        let cache = unsafe { self.origin_cache(luts, height, p.bottom_radius + h, views.len()) };
        let (origin, slice) = (&cache.origin, cache.slice_valid.then_some(&cache.slice));
        let mut views_lanes = views.chunks_exact(LANES);
        let mut out_lanes = out.chunks_exact_mut(LANES);
        for (o, v) in (&mut out_lanes).zip(&mut views_lanes) {
            let mu = view_zenith_cosines::<LANES>(v);
            o.copy_from_slice(&self.whole_ray_transmittances::<LANES, AVX2>(origin, slice, mu));
        }
        for (o, &v) in out_lanes.into_remainder().iter_mut().zip(views_lanes.remainder()) {
            *o = self.whole_ray_transmittance::<AVX2>(origin, slice, unit(v).z.clamp(-1.0, 1.0));
        }
    }

    /// The normalized sun direction and the [`Viewer`] of a viewer at `height` (m, in the
    /// atmosphere) with the sun towards `sun` (None: the sun is below the table's μs_min),
    /// from this thread's one-entry cache when the last call asked for the same set, height
    /// and sun (the per-viewer work is then skipped: a scalar call in a loop over views costs
    /// what a batch element costs).
    #[inline(always)]
    fn viewer_for(&self, luts: &Luts, height: f32, sun: Vec3) -> Option<(DVec3, Viewer)> {
        let key = (self.id, height.to_bits(), sun.to_array().map(f32::to_bits));
        if let Some((k, sun, viewer)) = LAST_VIEWER.with(Cell::get) {
            if k == key {
                return Some((sun, viewer));
            }
        }
        let sun = sun.as_dvec3().normalize_or(DVec3::Z);
        if sun.z < self.planet.mu_s_min {
            return None;
        }
        let viewer = self.viewer(luts, (height as f64).max(0.0), sun.z, true);
        LAST_VIEWER.with(|c| c.set(Some((key, sun, viewer))));
        Some((sun, viewer))
    }

    /// This thread's [`OriginCache`] for a viewer at r = bottom + `height` (m, in the
    /// atmosphere): the same one when the last call asked for the same set and height, else
    /// refilled in place (no allocation after a thread's first call and first slice).
    /// `calls` whole-ray lookups are about to use it: its [`RadiusSlice`] is built once the
    /// calls from this height add up to [`SLICE_MIN_CALLS`] (a batch that large at once, a
    /// loop of scalar calls after that many); the results do not depend on it.
    ///
    /// A reference into the thread-local cell, without a `RefCell`'s borrow flag or a
    /// `Cell`'s take and put back (a tenth of a scalar call's time).
    ///
    /// # Safety
    /// The caller drops the reference before it returns and does not call this function
    /// again while holding it (the whole-ray transmittance calls never re-enter).
    #[inline(always)]
    unsafe fn origin_cache<'a>(&'a self, luts: &Luts, height: f32, r: f64, calls: usize) -> &'a OriginCache {
        let key = (self.id, height.to_bits());
        // SAFETY: the cell is this thread's, and by the contract above no other reference
        // to its contents is alive.
        let slot = unsafe { &mut *LAST_ORIGIN.with(|c| c.get()) };
        if !matches!(slot, Some(cache) if cache.key == key) {
            self.reset_origin_cache(slot, luts, key, r);
        }
        let Some(cache) = slot else { unreachable!("reset_origin_cache fills the slot") };
        if !cache.slice_valid {
            cache.calls = cache.calls.saturating_add(calls);
            if cache.calls >= SLICE_MIN_CALLS {
                cache.slice.fill(&self.optical_depth, self.optical_depth_width, &cache.origin.rows);
                cache.slice_valid = true;
            }
        }
        cache
    }

    /// Points `slot` at the set and height of `key` (radius `r`): a new origin, no calls yet,
    /// no slice (its allocation kept).
    #[cold]
    fn reset_origin_cache(&self, slot: &mut Option<OriginCache>, luts: &Luts, key: (u64, u32), r: f64) {
        let origin = self.ray_origin(luts, r);
        match slot {
            Some(cache) => (cache.key, cache.origin, cache.calls, cache.slice_valid) = (key, origin, 0, false),
            None => *slot = Some(OriginCache { key, origin, calls: 0, slice: RadiusSlice::default(), slice_valid: false }),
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
            origin: self.ray_origin(luts, r),
        }
    }

    /// Sky radiance (phase applied, sun disk excluded) seen from a viewer at `height` along
    /// `view` with the sun towards `sun` (ENU, any length). `Sky::sky_radiance`.
    #[inline(always)]
    fn sky_radiance_portable(&self, luts: &Luts, height: f32, view: Vec3, sun: Vec3) -> Vec3 {
        if self.linear {
            return f64_sky_radiance(luts, height, view, sun);
        }
        let h = (height as f64).max(0.0);
        if self.planet.bottom_radius + h <= self.planet.top_radius {
            // In the atmosphere: the batch's steps for one view, the viewer from the cache.
            let Some((sun, viewer)) = self.viewer_for(luts, height, sun) else {
                return Vec3::ZERO;
            };
            let v = unit(view);
            return self.radiance_from(luts, &viewer, v.z, v.dot(sun).clamp(-1.0, 1.0));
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
            let v = unit(v);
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
        // mapping::inscatter_uvwz's u_μ, and the ray's length (lut.rs). D = (rμ)² − (r² −
        // bottom²) decides the ground (`ray_hits_ground`'s expression); S = √(D + H²) is the
        // sky half's distance term and, with √D, the whole ray's optical-depth lookups'.
        let r_mu = r * mu;
        let discriminant = r_mu * r_mu - viewer.origin.r2_minus_bottom2;
        let hits_ground = mu < 0.0 && discriminant >= 0.0;
        let s_top = (discriminant + self.horizon_squared).max(0.0).sqrt();
        let root = if hits_ground { discriminant.max(0.0).sqrt() } else { 0.0 };
        let half = s.inscatter_mu / 2;
        // The unit coordinate of the ray's μ within its half (ground or sky) of the μ axis.
        // The multiple-scattering table spaces its ground rows by `multiple_ground_unit`.
        let (x_mu, x_multiple, length) = if hits_ground {
            let d = -r_mu - root;
            let d_min = r - p.bottom_radius;
            let d_max = viewer.rho;
            let x = if d_max == d_min { 0.0 } else { (d - d_min) / (d_max - d_min) };
            let length = if mu >= 0.0 { 0.0 } else { (viewer.origin.r2_minus_bottom2 / (-r_mu + root)).max(0.0) };
            let x_multiple = if luts.multiple.is_some() { crate::mapping::multiple_ground_unit(d, d_min, d_max) } else { 0.0 };
            (x.clamp(0.0, 1.0), x_multiple, length)
        } else {
            let d = (-r_mu + s_top).max(0.0);
            let x = (d - viewer.origin.d_min) * viewer.origin.inv_range;
            (x.clamp(0.0, 1.0), x.clamp(0.0, 1.0), d)
        };
        let u_mu_at = |x: f64, n: u32| if hits_ground { 0.5 - 0.5 * texel_centre_from_unit(x, n) } else { 0.5 + 0.5 * texel_centre_from_unit(x, n) };
        let u_mu_of = |n: u32| u_mu_at(x_mu, n);
        let rgb: [f32; 3] = {
            let (w, h) = ((s.inscatter_nu * s.inscatter_mu_s) as usize, s.inscatter_mu as usize);
            let texels = texels_4d(s.inscatter_nu as usize, s.inscatter_mu_s as usize, w, h, nu, u_mu_of(half), viewer.z, viewer.x);
            let (rayleigh, mie) = self.stored(luts, &texels);
            let (p_r, p_m) = (rayleigh_phase(nu), mie_phase(self.mie_phase, self.mie_g, nu));
            match self.normalization(luts, viewer, mu, nu, hits_ground, length) {
                Normalization::F32(norm, norm_mie) => {
                    let (p_r, p_m) = (p_r as f32, p_m as f32);
                    std::array::from_fn(|c| norm[c] * rayleigh[c] * p_r + norm_mie[c] * mie[c] * p_m)
                }
                // The sun-attenuated model: N as scaled factors (its range exceeds f32's).
                Normalization::Sun(n) => {
                    let (p_r, p_m) = (p_r as f32, p_m as f32);
                    std::array::from_fn(|c| n.decode(0, c, rayleigh[c], p_r) + n.decode(1, c, mie[c], p_m))
                }
                // N from the f64 model (rays the planet's shadow cuts) need not fit f32: the
                // products in f64, as the f64 path forms them.
                Normalization::F64(norm, norm_mie) => std::array::from_fn(|c| (norm[c] * rayleigh[c] as f64 * p_r + norm_mie[c] * mie[c] as f64 * p_m) as f32),
            }
        };
        let mut radiance = Vec3::from_array(rgb);
        if let Some(m) = &luts.multiple {
            // The orders ≥ 2 (`MultipleScattering::radiance`): the table over the same mapping
            // at its own sizes, linear along the sun axis, clamped after it, times the whole
            // ray's opacity 1 − e^{−τ}.
            let z = &m.sizes;
            let (w, h) = ((z.nu * z.mu_s) as usize, z.mu as usize);
            let texels = texels_4d(z.nu as usize, z.mu_s as usize, w, h, nu, u_mu_at(x_multiple, z.mu / 2), viewer.multiple_z, viewer.multiple_x);
            let stored = texels.linear(&m.radiance);
            let table = || self.whole_ray_tau_from(&viewer.origin, r_mu, hits_ground, s_top, root);
            let tau = if hits_ground && length < 2.0 * crate::multiple::SHORT_GROUND_RAY {
                // A short ground ray: the model's optical depth blended in, in f64 as the f64
                // path (`Luts::ground_ray_optical_depth`; rare: viewers below 1 km looking down).
                let blended = crate::multiple::ground_ray_normalization_depth(
                    || {
                        let t = table();
                        [t[0], t[1], t[2]]
                    },
                    || crate::multiple::short_ray_optical_depth(&self.model, r, mu, length),
                    length,
                );
                [blended[0], blended[1], blended[2], 0.0]
            } else {
                table()
            };
            let opacity = exp_m1_4(tau.map(|t| -t as f32));
            radiance += Vec3::new(-opacity[0] * stored[0], -opacity[1] * stored[1], -opacity[2] * stored[2]);
        }
        radiance
    }

    /// The stored (normalized) Rayleigh and Mie values at `texels`, blended along the sun axis
    /// (geometrically with `geometric_sun`, as `normalization::sun_axis_blend`).
    #[inline(always)]
    fn stored(&self, luts: &Luts, texels: &InscatterTexels) -> ([f32; 3], [f32; 3]) {
        // Each column clamped at ≥ 0 (the f64 path's `max(0)` after the ν blend).
        let mut a = [0.0f32; 8];
        let mut b = [0.0f32; 8];
        let (ra, rb) = texels.columns(&luts.rayleigh);
        for c in 0..3 {
            a[c] = ra[c].max(0.0);
            b[c] = rb[c].max(0.0);
        }
        if self.has_mie {
            let (ma, mb) = texels.columns(&luts.mie);
            for c in 0..3 {
                a[4 + c] = ma[c].max(0.0);
                b[4 + c] = mb[c].max(0.0);
            }
        }
        let blended = sun_axis_blend8(a, b, texels.sun_weight, texels.sun_weight_complement, self.geometric_sun);
        ([blended[0], blended[1], blended[2]], [blended[4], blended[5], blended[6]])
    }

    /// The normalization model N of the ray (`normalization::inscatter_normalization`): the
    /// sun-attenuated model's f32 twin on sets with it; else in f32 for a wholly sunlit ray
    /// (one piece), by the f64 model for the rest.
    #[inline(always)]
    /// Returns the Rayleigh and the Mie table's N.
    fn normalization(&self, luts: &Luts, viewer: &Viewer, mu: f64, nu: f64, hits_ground: bool, length: f64) -> Normalization {
        if !self.normalized {
            return Normalization::F32([1.0; 3], [1.0; 3]);
        }
        let r = viewer.r;
        if let Some(sun) = &self.sun {
            return Normalization::Sun(sun.norm(luts, &self.optical_depth, r, mu, viewer.mu_s, nu, length));
        }
        let d = length.max(MIN_RAY_LENGTH);
        if self.shadow_model && !wholly_sunlit(r, viewer.mu_s, nu, d) {
            let n = inscatter_normalization(&self.model, &|r, mu| luts.optical_depth_to_top(r, mu), r, mu, viewer.mu_s, nu, hits_ground, length);
            return Normalization::F64(n.rayleigh, n.mie);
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
        Normalization::F32(norm, norm)
    }
}

/// A ray's normalization N of the Rayleigh and of the Mie table: from the f32 model column
/// (one N for both), or from the f64 model (whose values may lie outside f32's range).
enum Normalization {
    F32([f32; 3], [f32; 3]),
    Sun(SunModelNorm),
    F64([f64; 3], [f64; 3]),
}

/// −τ in f32 (the exponential's argument) of one whole ray from its ends' lookups, each two
/// adjacent μ texels' values and the weight of the second ([`blend_mu`]): a ground ray's τ is
/// far − near (≥ 0), a ray to the top's the near end's (`far` may then be None). With `AVX2` (only the AVX2 copies set
/// it) in f64x4 vectors, [`whole_ray_minus_tau_avx2`]: the same operations, the same results.
#[inline(always)]
fn whole_ray_minus_tau_of<const AVX2: bool>(near: (&[f64; 4], &[f64; 4], f64), far: Option<(&[f64; 4], &[f64; 4], f64)>, hits_ground: bool) -> [f32; 4] {
    #[cfg(target_arch = "x86_64")]
    if AVX2 {
        // SAFETY: AVX2 is true only in the entry points' AVX2 copies, which run where
        // `HotPath::new` found AVX2.
        return unsafe { whole_ray_minus_tau_avx2(near, far, hits_ground) };
    }
    let near = blend_mu(*near.0, *near.1, near.2);
    let far = far.map(|far| blend_mu(*far.0, *far.1, far.2));
    let mut minus_tau = [0.0f32; 4];
    for c in 0..4 {
        let tau = match far {
            Some(far) if hits_ground => (far[c] - near[c]).max(0.0),
            _ => near[c],
        };
        minus_tau[c] = -tau as f32;
    }
    minus_tau
}

/// [`whole_ray_minus_tau_of`] in AVX vectors (the compiler splits the portable form's
/// 4-lane f64 steps into scalar and 2-lane pieces).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn whole_ray_minus_tau_avx2(near: (&[f64; 4], &[f64; 4], f64), far: Option<(&[f64; 4], &[f64; 4], f64)>, hits_ground: bool) -> [f32; 4] {
    use std::arch::x86_64::*;
    let near = blend_mu_avx2(near.0, near.1, near.2);
    let tau = match far {
        Some(far) => {
            let far = blend_mu_avx2(far.0, far.1, far.2);
            // max(x, 0) as `f64::max` (0 for NaN; a zero's sign may differ, which e^{−τ}
            // ignores).
            let ground = _mm256_max_pd(_mm256_sub_pd(far, near), _mm256_setzero_pd());
            let mask = _mm256_castsi256_pd(_mm256_set1_epi64x(-(hits_ground as i64)));
            _mm256_blendv_pd(near, ground, mask)
        }
        None => near,
    };
    let minus_tau = _mm256_cvtpd_ps(_mm256_xor_pd(tau, _mm256_set1_pd(-0.0)));
    Vec4::from(minus_tau).to_array()
}

/// [`blend_mu`] in an AVX vector.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn blend_mu_avx2(a: &[f64; 4], b: &[f64; 4], f: f64) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::*;
    // SAFETY: `a` and `b` are 4 f64 each (unaligned loads).
    let (a, b) = unsafe { (_mm256_loadu_pd(a.as_ptr()), _mm256_loadu_pd(b.as_ptr())) };
    let blend = _mm256_add_pd(_mm256_mul_pd(_mm256_set1_pd(1.0 - f), a), _mm256_mul_pd(_mm256_set1_pd(f), b));
    _mm256_max_pd(blend, _mm256_setzero_pd())
}

/// Entry i0 + `k` (k = 0, 1) of a [`RadiusSlice`]'s values, for a first texel i0 from
/// [`HotPath::mu_texels`] (≤ max(n − 2, 0) for a table n wide, whose slices hold n + 1
/// entries: no bounds check needed, none made in release builds).
#[inline(always)]
fn pair_entry(slice: &[[f64; 4]], i0: usize, k: usize) -> &[f64; 4] {
    debug_assert!(i0 + 1 < slice.len() && k < 2);
    // SAFETY: i0 + k ≤ i0 + 1 ≤ max(n − 2, 0) + 1 < n + 1 = slice.len() (the slices of a set
    // are built for its width: the ground's in `HotPath::new`, a viewer's in an
    // `OriginCache` keyed by the set).
    unsafe { slice.get_unchecked(i0 + k) }
}

/// τ between two adjacent μ texels' values `a` and `b` at weight `f` of `b`, ≥ 0 (f64).
#[inline(always)]
fn blend_mu(a: [f64; 4], b: [f64; 4], f: f64) -> [f64; 4] {
    let mut tau = [0.0f64; 4];
    for c in 0..4 {
        tau[c] = ((1.0 - f) * a[c] + f * b[c]).max(0.0);
    }
    tau
}

/// [`HotPath::optical_depth`]: the table's texel pairs.
fn optical_depth_pairs(luts: &Luts) -> Box<[[f32; 8]]> {
    let w = luts.sizes.optical_depth_mu as usize;
    let t = &luts.optical_depth;
    (0..t.len())
        .map(|i| {
            let (a, b) = (t[i], t[if (i + 1) % w == 0 { i } else { i + 1 }]);
            [a[0], a[1], a[2], 0.0, b[0], b[1], b[2], 0.0]
        })
        .collect()
}

/// The three optical-depth rows and weights at radius r (quadratic in the row coordinate,
/// as `Luts::optical_depth_texels`), as offsets into the table, and ρ(r); `horizon_length`
/// is the planet's H.
#[inline(always)]
fn optical_depth_rows_at(p: &Planet, horizon_length: f64, luts: &Luts, r: f64) -> Rows {
    let rho = p.rho(r);
    let v = texel_centre_from_unit((rho / horizon_length).clamp(0.0, 1.0), luts.sizes.optical_depth_r);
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

/// The texels and weights of a lookup in a table packed like the inscatter table (`n_nu` ν
/// slices of `slice` sun zeniths side by side in x, `w` = n_nu·slice wide, `h` μ rows) at ν,
/// the μ coordinate `u_mu`, and the viewer's height texels `z` and sun-zenith texels `x`
/// (the layout of `Luts::inscatter` and `multiple::table_4d`).
#[inline(always)]
fn texels_4d(n_nu: usize, slice: usize, w: usize, h: usize, nu: f64, u_mu: f64, z: (usize, usize, f64), x: (usize, usize, f32, f32)) -> InscatterTexels {
    let u_nu = ((nu + 1.0) / 2.0).clamp(0.0, 1.0);
    let nu_coord = u_nu * (n_nu as f64 - 1.0);
    let k0 = floor_index(nu_coord).min(n_nu.saturating_sub(2));
    let k1 = (k0 + 1).min(n_nu - 1);
    let f_nu = if k1 == k0 { 0.0 } else { (nu_coord - k0 as i32 as f64).clamp(0.0, 1.0) };
    let (y0, y1, fy) = texel_pair(u_mu, h);
    let (z0, z1, fz) = z;
    // The weights in f64, cast once: 1 − f in f32 would keep only the digits of f above
    // 2⁻²⁴, and a texel of weight 1 − f ≈ 10⁻⁶ can hold a value 10⁶ times its neighbour's
    // (twilight).
    let (k, wk) = ([k0, k1], [1.0 - f_nu, f_nu]);
    let (y, wy) = ([y0, y1], [1.0 - fy, fy]);
    let (z, wz) = ([z0, z1], [1.0 - fz, fz]);
    // Texel 4i + 2l + j: ν texel i, height texel l, μ texel j.
    let mut base = [0usize; 8];
    let mut weight64 = [0.0f64; 8];
    for t in 0..8 {
        let (i, l, j) = (t >> 2, (t >> 1) & 1, t & 1);
        base[t] = k[i] * slice + w * (y[j] + h * z[l]);
        weight64[t] = wk[i] * wy[j] * wz[l];
    }
    let weight = weight64.map(|w| w as f32);
    InscatterTexels { base, weight, columns: [x.0, x.1], sun_weight: x.2, sun_weight_complement: x.3 }
}

/// ⌊x⌋ of a coordinate x ≥ 0 (callers clamp it; NaN gives 0) as an index, through i32 (one
/// conversion instruction and a saturation check, where `as usize` takes a dozen).
#[inline(always)]
fn floor_index(x: f64) -> usize {
    x as i32 as usize
}

/// The zenith cosines `unit(v).z` of `views`, clamped to [−1, 1], lane by lane and
/// branch-free (so that the lanes vectorize; a single call is faster with [`unit()`]'s
/// predictable branch): the same values. rcp·0 = 0 exactly when rcp is finite (∞·0 and
/// NaN·0 are NaN).
#[inline(always)]
fn view_zenith_cosines<const N: usize>(views: &[Vec3]) -> [f64; N] {
    let mut mu = [0.0f64; N];
    for i in 0..N {
        let v = views[i].as_dvec3();
        let rcp = v.length().recip();
        let z = if (rcp > 0.0) & (rcp * 0.0 == 0.0) { v.z * rcp } else { 1.0 };
        mu[i] = z.clamp(-1.0, 1.0);
    }
    mu
}

/// `view` normalized in f64, `DVec3::normalize_or(DVec3::Z)`'s exact values (the f64 path's
/// `atmosphere_entry` computes them so: the ground decisions must agree) with a cheaper test
/// of the reciprocal length (finite and > 0: between 0 and ∞, NaN failing both).
#[inline(always)]
fn unit(view: Vec3) -> DVec3 {
    let v = view.as_dvec3();
    let rcp = v.length().recip();
    if rcp > 0.0 && rcp < f64::INFINITY {
        v * rcp
    } else {
        DVec3::Z
    }
}

/// `lut::texel_pair` without a libm `floor` call (x ≥ 0 after the clamp, so truncation is
/// the floor; a NaN coordinate reads texel 0, as there).
#[inline(always)]
fn texel_pair(u: f64, n: usize) -> (usize, usize, f64) {
    let x = (u * n as f64 - 0.5).clamp(0.0, (n - 1) as f64);
    let i0 = floor_index(x).min(n.saturating_sub(2));
    let i1 = (i0 + 1).min(n - 1);
    (i0, i1, if i1 == i0 { 0.0 } else { x - i0 as i32 as f64 })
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
pub(crate) fn wholly_sunlit(r: f64, mu_s: f64, nu: f64, d: f64) -> bool {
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
    // Summed pairwise, lane by lane (vector adds; the f64 path's order differs by rounding).
    let mut sum = [0.0f32; N];
    for i in 0..N {
        sum[i] = column[i] + column[N + i];
    }
    for width in [N / 2, N / 4, N / 8] {
        for i in 0..width {
            sum[i] += sum[width + i];
        }
    }
    sum[0]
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

/// [`exp_lanes`] of 4 lanes. On x86_64 in SSE2 vectors (the baseline of the architecture):
/// the compiler keeps 3- and 4-lane calls of [`exp_lanes`] scalar, and the bit steps (2ⁿ
/// through the exponent bits) have no glam form. The same operations in the same order,
/// lane by lane, so the same results (tested against [`exp_lanes`] below).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn exp4(x: [f32; 4]) -> [f32; 4] {
    use std::arch::x86_64::*;
    // SAFETY: SSE2 is part of every x86_64 CPU (the target's baseline features); these are
    // register-only operations.
    let y = unsafe {
        let splat = |v: f32| _mm_set1_ps(v);
        let x: __m128 = Vec4::from_array(x).into();
        let shifted = _mm_add_ps(_mm_mul_ps(x, splat(std::f32::consts::LOG2_E)), splat(ROUNDING));
        let n = _mm_sub_ps(shifted, splat(ROUNDING));
        let n_int = _mm_sub_epi32(_mm_castps_si128(shifted), _mm_set1_epi32(ROUNDING.to_bits() as i32));
        let g = _mm_sub_ps(_mm_sub_ps(x, _mm_mul_ps(n, splat(0.693_359_4))), _mm_mul_ps(n, splat(-2.121_944_4e-4)));
        let scale = _mm_castsi128_ps(_mm_slli_epi32::<23>(_mm_add_epi32(n_int, _mm_set1_epi32(127))));
        // Estrin's scheme, as `exp_lanes`.
        let g2 = _mm_mul_ps(g, g);
        let g4 = _mm_mul_ps(g2, g2);
        let t01 = _mm_add_ps(_mm_mul_ps(splat(EXP_C[0]), g), splat(EXP_C[1]));
        let t23 = _mm_add_ps(_mm_mul_ps(splat(EXP_C[2]), g), splat(EXP_C[3]));
        let t45 = _mm_add_ps(_mm_mul_ps(splat(EXP_C[4]), g), splat(EXP_C[5]));
        let p = _mm_add_ps(_mm_add_ps(t45, _mm_mul_ps(g2, t23)), _mm_mul_ps(g4, t01));
        let y = _mm_mul_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(p, g2), g), splat(1.0)), scale);
        let above = _mm_cmpgt_ps(x, splat(88.0));
        let y = _mm_or_ps(_mm_and_ps(above, splat(f32::INFINITY)), _mm_andnot_ps(above, y));
        let y = _mm_andnot_ps(_mm_cmplt_ps(x, splat(-87.3)), y);
        y
    };
    Vec4::from(y).to_array()
}

#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
pub(crate) fn exp4(x: [f32; 4]) -> [f32; 4] {
    exp_lanes(x)
}

/// [`exp_m1_lanes`] of 4 lanes, in glam's SIMD `Vec4` and [`exp4`] (the same results).
#[inline(always)]
fn exp_m1_4(x: [f32; 4]) -> [f32; 4] {
    let large = Vec4::from_array(exp4(x)) - Vec4::ONE;
    let x = Vec4::from_array(x);
    let mut p = Vec4::splat(1.0 / 40_320.0);
    for c in [1.0 / 5_040.0, 1.0 / 720.0, 1.0 / 120.0, 1.0 / 24.0, 1.0 / 6.0, 0.5, 1.0] {
        p = p * x + Vec4::splat(c);
    }
    let small = x * p;
    Vec4::select(x.abs().cmplt(Vec4::splat(0.5)), small, large).to_array()
}

/// The coefficients of [`exp_lanes`]' polynomial (Cephes `expf`), highest degree first:
/// `e^g ≈ 1 + g + g²·Σ_k EXP_C[k]·g^(5−k)` for |g| ≤ ln 2 / 2.
const EXP_C: [f32; 6] = [1.987_569_1e-4, 1.398_199_9e-3, 8.333_452e-3, 4.166_579_6e-2, 1.666_666_5e-1, 5.000_000_1e-1];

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
    exp_lanes([x])[0]
}

/// [`exp_f32`] of every lane, each step a loop over the lanes (so that it vectorizes: the
/// same operations per lane, the same results as one lane at a time).
#[inline(always)]
pub(crate) fn exp_lanes<const N: usize>(x: [f32; N]) -> [f32; N] {
    // Outside [−87.3, 88] the steps below give any value (no clamp on the dependency
    // chain): the last step replaces it by 0 or +∞.
    let mut g = [0.0f32; N];
    let mut scale = [0.0f32; N];
    for i in 0..N {
        let shifted = x[i] * std::f32::consts::LOG2_E + ROUNDING;
        let n = shifted - ROUNDING;
        let n_int = (shifted.to_bits() as i32).wrapping_sub(ROUNDING.to_bits() as i32);
        g[i] = x[i] - n * 0.693_359_4 - n * -2.121_944_4e-4;
        scale[i] = f32::from_bits((n_int.wrapping_add(127) as u32) << 23);
    }
    let mut out = [0.0f32; N];
    for i in 0..N {
        let g = g[i];
        // Σ c_k g^(5−k) by Estrin's scheme: three independent pairs, then g² and g⁴ (a
        // shorter dependency chain than Horner's rule, the same polynomial).
        let (g2, c) = (g * g, EXP_C);
        let g4 = g2 * g2;
        let p = (c[4] * g + c[5] + g2 * (c[2] * g + c[3])) + g4 * (c[0] * g + c[1]);
        let y = (p * g2 + g + 1.0) * scale[i];
        out[i] = if x[i] < -87.3 {
            0.0
        } else if x[i] > 88.0 {
            f32::INFINITY
        } else {
            y
        };
    }
    out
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
#[cfg(test)]
pub(crate) fn exp_m1_f32(x: f32) -> f32 {
    exp_m1_lanes([x])[0]
}

/// [`exp_m1_f32`] of every lane (see [`exp_lanes`]; the hot path uses its 4-lane twin
/// [`exp_m1_4`]).
#[cfg(test)]
#[inline(always)]
fn exp_m1_lanes<const N: usize>(x: [f32; N]) -> [f32; N] {
    let large = exp_lanes(x);
    let mut out = [0.0f32; N];
    for i in 0..N {
        let x = x[i];
        // Σ_{k=1..8} x^k/k! by Horner's rule over the coefficients 1/k! (in f32).
        let mut p = 1.0f32 / 40_320.0;
        p = p * x + 1.0 / 5_040.0;
        p = p * x + 1.0 / 720.0;
        p = p * x + 1.0 / 120.0;
        p = p * x + 1.0 / 24.0;
        p = p * x + 1.0 / 6.0;
        p = p * x + 0.5;
        p = p * x + 1.0;
        let small = x * p;
        out[i] = if x.abs() < 0.5 { small } else { large[i] - 1.0 };
    }
    out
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

    /// The portable code (what a CPU without AVX2 runs) gives exactly the results of the
    /// dispatched entry points (the AVX2 copies here, where the CPU has them): the same
    /// operations, only vectorized, and no FMA contraction. Batches of 0 to 9 views (groups
    /// of [`LANES`] and remainders) from the ground, the air, the top and above it.
    #[cfg(feature = "embedded-luts")]
    #[test]
    fn portable_transmittance_equals_the_dispatched_one() {
        let sky = crate::Sky::earth();
        let (hot, luts) = sky.hot_path();
        let mut views: Vec<Vec3> = (0..9).map(|i| Vec3::new((1.3 * i as f32).sin(), (1.3 * i as f32).cos(), 1.0 - 0.25 * i as f32)).collect();
        // Degenerate views (the zenith, as `unit`'s fallback) in lanes of their own.
        views.extend([Vec3::ZERO, Vec3::NAN, Vec3::new(f32::INFINITY, 0.0, 0.0), Vec3::new(0.0, 0.0, -1.0)]);
        for height in [0.0f32, 300.0, 60_000.0, 1e6] {
            for n in 0..=views.len() {
                let (mut a, mut b) = (vec![Vec3::NAN; n], vec![Vec3::NAN; n]);
                hot.transmittance_batch(luts, height, &views[..n], &mut a);
                hot.transmittance_batch_portable(luts, height, &views[..n], &mut b);
                assert_eq!(a, b, "height {height}, {n} views");
                for (v, t) in views.iter().zip(&a) {
                    assert_eq!(*t, hot.transmittance(luts, height, *v, None), "height {height} view {v}: batch of {n}");
                    assert!(t.is_finite(), "height {height} view {v}: {t}");
                }
            }
            for &v in &views {
                for d in [None, Some(1000.0)] {
                    assert_eq!(hot.transmittance(luts, height, v, d), hot.transmittance_portable(luts, height, v, d), "height {height} view {v} {d:?}");
                }
            }
        }
    }

    /// [`portable_transmittance_equals_the_dispatched_one`] for `sky_radiance` (scalar and
    /// batch): the sun model's lanes, the shadow's pieces and the sun texels' clamped index
    /// conversions run the same operations on a CPU without AVX2, so the bits must match.
    /// Suns by day (60°), at sunset (88°, shadowed pieces) and in twilight (93°, three
    /// pieces), viewers on the ground, in the air, at the top and in space.
    #[cfg(feature = "embedded-luts")]
    #[test]
    fn portable_sky_radiance_equals_the_dispatched_one() {
        let sky = crate::Sky::earth();
        let (hot, luts) = sky.hot_path();
        let mut views: Vec<Vec3> = (0..24)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f32 + 0.5) / 24.0;
                let a = 2.4 * i as f32;
                Vec3::new((1.0 - z * z).sqrt() * a.cos(), (1.0 - z * z).sqrt() * a.sin(), z)
            })
            .collect();
        // Grazing views, just above and below the horizon.
        views.extend([Vec3::new(1.0, 0.0, 0.001), Vec3::new(0.0, 1.0, -0.001), Vec3::new(-1.0, 0.0, -0.02)]);
        for sun_zenith in [60f32, 88.0, 93.0] {
            let sun = Vec3::new(0.0, sun_zenith.to_radians().sin(), sun_zenith.to_radians().cos());
            for height in [0.0f32, 300.0, 12_000.0, 60_000.0, 1e6] {
                let (mut a, mut b) = (vec![Vec3::NAN; views.len()], vec![Vec3::NAN; views.len()]);
                hot.sky_radiance_batch(luts, height, &views, sun, &mut a);
                hot.sky_radiance_batch_portable(luts, height, &views, sun, &mut b);
                assert_eq!(a, b, "sun {sun_zenith}°, height {height}: batch");
                for (&v, &batch) in views.iter().zip(&a) {
                    let one = hot.sky_radiance(luts, height, v, sun);
                    assert_eq!(one, hot.sky_radiance_portable(luts, height, v, sun), "sun {sun_zenith}°, height {height}, view {v}");
                    assert_eq!(one, batch, "sun {sun_zenith}°, height {height}, view {v}: batch = scalar");
                    assert!(one.is_finite() && one.min_element() >= 0.0, "sun {sun_zenith}°, height {height}, view {v}: {one}");
                }
            }
        }
    }

    /// A lookup in a [`RadiusSlice`] gives the bits of the direct lookup over the same rows
    /// (whichever a call takes depends on how many calls came before it from that height),
    /// at every μ texel, between texels and beyond both ends, from the ground to the top.
    #[cfg(feature = "embedded-luts")]
    #[test]
    fn radius_slice_lookups_equal_the_direct_ones() {
        let sky = crate::Sky::earth();
        let (hot, luts) = sky.hot_path();
        let p = &hot.planet;
        for k in 0..=20 {
            let r = p.bottom_radius + (p.top_radius - p.bottom_radius) * k as f64 / 20.0;
            let origin = hot.ray_origin(luts, r);
            let slice = RadiusSlice::new(&hot.optical_depth, hot.optical_depth_width, &origin.rows);
            for i in -10..=1010 {
                let x = i as f64 / 1000.0 + 1e-4 * (i % 7) as f64;
                assert_eq!(hot.optical_depth_in(&slice, x), hot.optical_depth_at(&origin.rows, x), "r {r} x {x}");
            }
        }
        let ground = hot.ray_origin(luts, p.bottom_radius);
        let slice = RadiusSlice::new(&hot.optical_depth, hot.optical_depth_width, &ground.rows);
        assert_eq!(slice.0, hot.ground_slice.0);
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
        // The 4-lane forms give the lane-by-lane values exactly.
        for i in 0..100_000 {
            let x = -95.0 + 190.0 * i as f32 / 100_000.0;
            let xs = [x, -x, x * 0.5, x * 1e-3];
            assert_eq!(exp4(xs).map(f32::to_bits), exp_lanes(xs).map(f32::to_bits), "exp4 {xs:?}");
            assert_eq!(exp_m1_4(xs).map(f32::to_bits), exp_m1_lanes(xs).map(f32::to_bits), "exp_m1_4 {xs:?}");
        }
        assert!(exp4([f32::NAN; 4])[0].is_nan() && exp_lanes([f32::NAN])[0].is_nan());
        assert_eq!(exp_f32(-100.0), 0.0);
        assert_eq!(exp_f32(100.0), f32::INFINITY);
        assert_eq!(exp_f32(0.0), 1.0);
    }
}
