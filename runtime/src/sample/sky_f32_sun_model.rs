//! The sun-attenuated normalization model (`normalization::inscatter_normalization` with
//! `InscatterEncoding::sun_model`, the default tables' encoding) in f32, for the hot path of
//! `Sky::sky_radiance` (`sky_f32.rs`).
//!
//! The same quadrature as the f64 model ([`crate::normalization::model_sunlit_piece`]): the ray
//! cut at the umbra's and penumbra's ends (the cones solved in f64 by
//! [`shadow_cone_interval`], so the pieces are the f64 model's), each piece split at its
//! lowest point, 8 Simpson intervals a side; per node the model densities, the sun disk's
//! visible fraction and the sunlight's optical depth from the set's optical-depth table. The
//! two nodes at the lowest point have zero weight (dt/dx = 0 there), so a piece has 16
//! weighted nodes, evaluated as arrays of 16 f32 lanes (the AVX2 copy of the entry points
//! runs them 8 wide).
//!
//! **Range.** N spans more than f32's range over the domain (the Mie density e^{−h/H} reaches
//! e^{−85} at the top; grazing sunlight's e^{−τ} underflows f32 in steep atmospheres), so each
//! term is kept as a weight times e^{E} with E = −(h − h_ref)/H − τ (h_ref the ray's lowest
//! altitude), every piece's sum scaled by its largest e^{E} and the pieces merged by the
//! larger scale: the sums stay near 1, and the result is N = M·e^{−h_ref/H}·e^{E_max} with
//! the three factors applied to the decoded value one at a time ([`SunModelNorm::decode`]),
//! so nothing under- or overflows before the result itself would.
//!
//! **Precision** (10⁻⁵ relative of the f64 model is the bound the hot path states; N alone
//! stays within ~6·10⁻⁶ over a grid of every test atmosphere, ~3·10⁻⁶ on Earth's). What f32
//! cannot hold is done in f64, per node without a square root but ρ's: r² − R² = q* + σ(e + σ)
//! around the piece's lowest point, r·μs + t·ν, ρ = √q, G = q − p² (the sun ray's
//! r² sin² θ − R²), because
//! - the visible fraction's argument (p + ρ)/(2Rα) + ½ cancels near the terminator, and at the
//!   umbra's edge (the smoothstep ~ 3x²) needs x to its own relative precision;
//! - the optical-depth table's τ is steepest near its horizon column (10² per unit of its μ
//!   coordinate for grazing sunlight): the coordinate's distance to that column,
//!   (d_max − d)/(d_max − d_min) = (G/(ρ − p) + G/(H + s))/(d_max − d_min), is formed from G
//!   and the texel weights from that side, so the small weight keeps its digits; the rows'
//!   coordinate ρ·(n − 1)/H in f64 (its rounding times ∂τ/∂ρ would be 10⁻⁵ high up);
//! - τ reaches 10² along grazing sunlight: the texels are summed as f32 differences from the
//!   first one, which is added in f64, and the exponents E are f64 until only their
//!   differences from the largest are left.
//!
//! The rest is f32 (altitudes from q, as `sky_f32::sunlit_model_column`; the densities, the
//! view ray's columns by Simpson's cumulative weights, the exponentials). The quadratic rows
//! change where the row coordinate crosses a half-integer: a node within 10⁻⁹ of one, or above
//! the top (a 1 m ray from a viewer there, which the f64 lookup clamps differently), reads its
//! sunlight through the f64 lookup itself (`Luts::optical_depth_to_top`).

use crate::lut::Luts;
use glam::Vec4;
use crate::mapping::{model_scale_height, Planet};
use crate::normalization::{model_mie_scale_height, shadow_cone_interval, MIN_RAY_LENGTH, MIN_SHADOW_FRACTION, MODEL_SUN_INTERVALS};

const SIDE: usize = MODEL_SUN_INTERVALS as usize;
/// Weighted nodes per piece: x = 0..7/8 before the lowest point, 1/8..1 after it.
const NODES: usize = 2 * SIDE;

/// Per node: σ/L (σ = t − t*, L the side's length), (dt/dx)/L and the Simpson weight Δx/3·c.
const NODE_SIGMA: [f32; NODES] = node_table(0);
const NODE_DT_DX: [f32; NODES] = node_table(1);
const NODE_SIMPSON: [f32; NODES] = node_table(2);
const NODE_SIGMA64: [f64; NODES] = node_sigma64();

const fn node_x(n: usize) -> (f64, bool) {
    if n < SIDE { (n as f64 / SIDE as f64, true) } else { ((n - SIDE + 1) as f64 / SIDE as f64, false) }
}

const fn node_sigma64() -> [f64; NODES] {
    let mut out = [0.0; NODES];
    let mut n = 0;
    while n < NODES {
        let (x, before) = node_x(n);
        out[n] = if before { -(1.0 - x) * (1.0 - x) } else { x * x };
        n += 1;
    }
    out
}

const fn node_table(which: u32) -> [f32; NODES] {
    let mut out = [0.0; NODES];
    let mut n = 0;
    while n < NODES {
        let (x, before) = node_x(n);
        let i = if before { n } else { n - SIDE + 1 };
        out[n] = match which {
            0 => (if before { -(1.0 - x) * (1.0 - x) } else { x * x }) as f32,
            1 => (if before { 2.0 * (1.0 - x) } else { 2.0 * x }) as f32,
            _ => {
                let c = if i == 0 || i == SIDE { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 };
                (c / SIDE as f64 / 3.0) as f32
            }
        };
        n += 1;
    }
    out
}

/// Simpson's cumulative rule over one side's 9 nodes (Δx = 1/8) as weights: the column at
/// node i is the column at node 0 plus Σⱼ `SIMPSON_PREFIX[i][j]`·(dm/dx)ⱼ — the f64 model's
/// recurrence (pairs of intervals, the one-interval form Δx/12·(5f₀ + 8f₁ − f₂) at odd nodes)
/// written out.
const SIMPSON_PREFIX: [[f32; SIDE + 1]; SIDE + 1] = simpson_prefix();

const fn simpson_prefix() -> [[f32; SIDE + 1]; SIDE + 1] {
    let dx = 1.0 / SIDE as f64;
    let mut at = [[0.0f64; SIDE + 1]; SIDE + 1];
    let mut i = 1;
    while i <= SIDE {
        let mut j = 0;
        while j <= SIDE {
            at[i][j] = if i % 2 == 1 { at[i - 1][j] } else { at[i - 2][j] };
            j += 1;
        }
        if i % 2 == 1 {
            at[i][i - 1] += dx / 12.0 * 5.0;
            at[i][i] += dx / 12.0 * 8.0;
            at[i][i + 1] -= dx / 12.0;
        } else {
            at[i][i - 2] += dx / 3.0;
            at[i][i - 1] += dx / 3.0 * 4.0;
            at[i][i] += dx / 3.0;
        }
        i += 1;
    }
    let mut out = [[0.0f32; SIDE + 1]; SIDE + 1];
    let mut i = 0;
    while i <= SIDE {
        let mut j = 0;
        while j <= SIDE {
            out[i][j] = at[i][j] as f32;
            j += 1;
        }
        i += 1;
    }
    out
}

/// The per-set constants of the f32 model.
#[derive(Clone, Debug)]
pub(crate) struct SunModel {
    planet: Planet,
    bottom32: f32,
    bottom_squared32: f32,
    /// top − bottom (m).
    thickness: f32,
    top32: f32,
    /// H = √(top² − bottom²) (m).
    horizon_length32: f32,
    /// 1 / the model's scale heights (Rayleigh, Mie) (m⁻¹), in f64 and f32.
    inv_heights: [f64; 2],
    inv_heights32: [f32; 2],
    /// 1 / the vertical columns c₀, c_M (m⁻¹).
    inv_columns: [f32; 2],
    /// β_R·c₀ and β_M·c_M per channel: the view ray's optical depth per unit of each column.
    depth: [[f32; 3]; 2],
    mie: bool,
    sun_attenuation: bool,
    shadow_model: bool,
    sun_angular_radius: f64,
    /// 1/(2Rα) (m⁻¹): the visible fraction's argument per metre of r·μs + t·ν + ρ.
    inv_penumbra_width: f32,
    inv_penumbra_width64: f64,
    /// (rows − 1)/H: the optical-depth table's row coordinate per metre of ρ.
    rows_scale64: f64,
    /// r² − R² (m²) of a node 10⁻⁴ m above the top (H²(1 + 10⁻¹²)).
    above_top_q: f64,
    rows: usize,
    width: usize,
}

/// One query's model, N = M·e^{−h_ref/H}·e^{E} per table (Rayleigh, Mie) and channel.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SunModelNorm {
    /// max(lit, 10⁻⁶·whole) of the scaled sums, times e^{−h_ref/H}.
    m: [[f32; 3]; 2],
    /// e^{E_max/2} (applied twice).
    half_scale: [[f32; 3]; 2],
}

impl SunModelNorm {
    /// The decoded single scattering of table `k` (0 Rayleigh, 1 Mie), channel `c`, times
    /// `phase`: phase·stored·N, the factors applied from the largest down.
    #[inline(always)]
    pub(crate) fn decode(&self, k: usize, c: usize, stored: f32, phase: f32) -> f32 {
        phase * stored * self.m[k][c] * self.half_scale[k][c] * self.half_scale[k][c]
    }
}

/// The running sums of the pieces: scaled by e^{−E}.
#[derive(Clone, Copy)]
struct Sums {
    lit: [[f32; 3]; 2],
    whole: [[f32; 3]; 2],
    /// E of the scale (per table, channel); −∞ before the first piece.
    scale: [[f64; 3]; 2],
}

impl SunModel {
    pub(crate) fn new(luts: &Luts) -> SunModel {
        let model = luts.normalization_model();
        let planet = model.planet;
        let c0 = model.reference_column;
        let c_m = model.mie_column;
        let mie = c_m > 0.0;
        let heights = [model_scale_height(&planet, c0), model_mie_scale_height(&planet, c_m.max(0.0))];
        let columns = [c0, if mie { c_m } else { 1.0 }];
        let h = planet.horizon_length();
        let rows = luts.sizes.optical_depth_r as usize;
        SunModel {
            planet,
            bottom32: planet.bottom_radius as f32,
            bottom_squared32: (planet.bottom_radius * planet.bottom_radius) as f32,
            thickness: (planet.top_radius - planet.bottom_radius) as f32,
            top32: planet.top_radius as f32,
            horizon_length32: h as f32,
            inv_heights: heights.map(|x| 1.0 / x),
            inv_heights32: heights.map(|x| (1.0 / x) as f32),
            inv_columns: columns.map(|x| (1.0 / x) as f32),
            depth: [
                std::array::from_fn(|c| (model.rayleigh_scattering[c] * c0) as f32),
                std::array::from_fn(|c| if mie { (model.mie_extinction[c] * c_m) as f32 } else { 0.0 }),
            ],
            mie,
            sun_attenuation: model.sun_attenuation,
            shadow_model: model.encoding.shadow_model,
            sun_angular_radius: model.sun_angular_radius,
            inv_penumbra_width: (1.0 / (2.0 * planet.bottom_radius * model.sun_angular_radius)) as f32,
            inv_penumbra_width64: 1.0 / (2.0 * planet.bottom_radius * model.sun_angular_radius),
            above_top_q: h * h * (1.0 + 1e-12),
            rows_scale64: if h > 0.0 { rows.saturating_sub(1) as f64 / h } else { 0.0 },
            rows,
            width: luts.sizes.optical_depth_mu as usize,
        }
    }

    /// N of the ray (r, μ) of length `length` (m) for a sun at zenith cosine μs and view–sun
    /// cosine ν; `optical_depth` the hot path's paired optical-depth table.
    #[inline(always)]
    pub(crate) fn norm(&self, luts: &Luts, optical_depth: &[[f32; 8]], r: f64, mu: f64, mu_s: f64, nu: f64, length: f64) -> SunModelNorm {
        let d = length.max(MIN_RAY_LENGTH);
        let bottom = self.planet.bottom_radius;
        // The cuts: 0, d and the cones' ends (the f64 model's `model_cuts`).
        let mut cuts = [0.0f64; 6];
        cuts[1] = d;
        let mut count = 2;
        let mut shadowed = false;
        if self.shadow_model && !crate::sky_f32::wholly_sunlit(r, mu_s, nu, d) {
            shadowed = true;
            for alpha in [self.sun_angular_radius, -self.sun_angular_radius] {
                if let Some((a, b)) = shadow_cone_interval(r, mu, mu_s, nu, bottom, d, alpha) {
                    cuts[count] = a;
                    cuts[count + 1] = b;
                    count += 2;
                }
            }
            let cuts = &mut cuts[..count];
            cuts.sort_unstable_by(f64::total_cmp);
        }
        let t_ref = (-r * mu).clamp(0.0, d);
        let h_ref = crate::geometry::altitude_along_ray(r, mu, t_ref, bottom);
        let mut sums = Sums { lit: [[0.0; 3]; 2], whole: [[0.0; 3]; 2], scale: [[-1e300; 3]; 2] };
        let mut m = [0.0f32; 2];
        for i in 1..count {
            let (a, b) = (cuts[i - 1], cuts[i]);
            // Sorted, so a repeat (the f64 model's `dedup`) or an empty piece has b ≤ a.
            if !(b > a) {
                continue;
            }
            m = self.piece(luts, optical_depth, r, mu, mu_s, nu, (a, b), h_ref, shadowed, m, &mut sums);
        }
        // e^{−h_ref/H}·e^{E}: the exponent in f64, split into two halves whose f32 roundings
        // (up to 10²·2⁻²⁴ each) are corrected to first order.
        let mut norm = SunModelNorm { m: [[0.0; 3]; 2], half_scale: [[0.0; 3]; 2] };
        for k in 0..2 {
            let kk = if self.mie { k } else { 0 };
            let mut x = [0.0f64; 4];
            let mut x32 = [0.0f32; 4];
            for c in 0..3 {
                x[c] = 0.5 * (sums.scale[kk][c].max(-1e30) - h_ref * self.inv_heights[kk]);
                x32[c] = x[c] as f32;
            }
            let half = crate::sky_f32::exp4(x32);
            for c in 0..3 {
                let lit = sums.lit[kk][c].max(MIN_SHADOW_FRACTION as f32 * sums.whole[kk][c]);
                norm.m[k][c] = lit * (1.0 + 2.0 * (x[c] - x32[c] as f64) as f32);
                norm.half_scale[k][c] = half[c];
            }
        }
        norm
    }

    /// One piece [a, b]: adds its scaled sums into `sums`; returns the view ray's columns
    /// (units of c₀, c_M) at b from those at a.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn piece(&self, luts: &Luts, optical_depth: &[[f32; 8]], r: f64, mu: f64, mu_s: f64, nu: f64, (a, b): (f64, f64), h_ref: f64, shadowed: bool, m_a: [f32; 2], sums: &mut Sums) -> [f32; 2] {
        let bottom = self.planet.bottom_radius;
        let t_low = (-r * mu).clamp(a, b);
        let lengths = [t_low - a, b - t_low];
        let h0 = r - bottom;
        let q_low64 = h0 * (2.0 * bottom + h0) + t_low * (t_low + 2.0 * r * mu);
        let e64 = 2.0 * (t_low + r * mu);
        let p_low64 = r * mu_s + t_low * nu;
        let h_low = crate::geometry::altitude_along_ray(r, mu, t_low, bottom);
        let (q_low, e, p_low, nu32) = (q_low64 as f32, e64 as f32, p_low64 as f32, nu as f32);
        let dh_low = [0, 1].map(|k| ((h_low - h_ref) * self.inv_heights[k]) as f32);
        let r_low = bottom + h_low;
        // (h − h*) = σ(e + σ)/(r_t + R)·(1 − q*/((r* + R)(r_t + r*))): no cancellation.
        let (r_low32, q_over) = (r_low as f32, (q_low64 / (r_low + bottom)) as f32);
        let mut sigma = [0.0f32; NODES];
        let mut dt_dx = [0.0f32; NODES];
        for n in 0..NODES {
            let l = if n < SIDE { lengths[0] } else { lengths[1] } as f32;
            let l = if l > 0.0 { l } else { 0.0 };
            sigma[n] = l * NODE_SIGMA[n];
            dt_dx[n] = l * NODE_DT_DX[n];
        }
        // Per node in f64 (no square root but ρ's): r_t² − R² = q, r_t·μ_t = p, ρ = √q and
        // G = q − p² (= r_t² sin² θ_sun − R²; it and p + ρ cancel in f32 near the terminator).
        let mut q64 = [0.0f64; NODES];
        let mut p64 = [0.0f64; NODES];
        let mut rho64 = [0.0f64; NODES];
        for n in 0..NODES {
            let s = lengths[(n >= SIDE) as usize] * NODE_SIGMA64[n];
            q64[n] = (q_low64 + s * (e64 + s)).max(0.0);
            p64[n] = p_low64 + s * nu;
            rho64[n] = q64[n].sqrt();
        }
        let rho: [f32; NODES] = std::array::from_fn(|n| rho64[n] as f32);
        let mut r_t = [0.0f32; NODES];
        let mut h = [0.0f32; NODES];
        let mut dh = [0.0f32; NODES];
        let mut p = [0.0f32; NODES];
        for n in 0..NODES {
            let s = sigma[n];
            let rise = s * (e + s);
            let q = q_low + rise;
            let qc = if q > 0.0 { q } else { 0.0 };
            r_t[n] = (self.bottom_squared32 + qc).sqrt();
            h[n] = q / (r_t[n] + self.bottom32);
            let rise = if rise > 0.0 { rise } else { 0.0 };
            dh[n] = rise / (r_t[n] + self.bottom32) * (1.0 - q_over / (r_t[n] + r_low32));
            p[n] = p_low + s * nu32;
        }
        // The visible fraction: smoothstep of (p + ρ)/(2Rα) + ½ (μ_t − μ_horizon over the
        // disk's ±(R/r)α, times r/(R·2α)).
        let mut visible = [1.0f32; NODES];
        if self.shadow_model {
            let mut x = [0.0f32; NODES];
            if shadowed {
                // p + ρ cancels near the terminator, and x ≪ 1 at the umbra's edge keeps its
                // relative precision (the smoothstep ~ 3x² there) only if the ½ is added
                // before rounding: in f64.
                for n in 0..NODES {
                    x[n] = ((p64[n] + rho64[n]) * self.inv_penumbra_width64 + 0.5) as f32;
                }
            } else {
                // p ≥ 0 on a ray wholly in front of the planet: x ≥ ½.
                for n in 0..NODES {
                    x[n] = (p[n] + rho[n]) * self.inv_penumbra_width + 0.5;
                }
            }
            for n in 0..NODES {
                let x = x[n].clamp(0.0, 1.0);
                visible[n] = x * x * (3.0 - 2.0 * x);
            }
        }
        // The sunlight's optical depth at each node (`model_sun_optical_depth`).
        let mut sun = [[0.0f64; NODES]; 3];
        if self.sun_attenuation {
            // The μ coordinate x and 1 − x (the latter exact near the horizon column, where τ
            // is steepest in x: 10² per unit for grazing sunlight).
            // G = q − p² (p raised to the horizon's −ρ) and the row coordinate, from f64 (a
            // loop of its own: f64 lanes).
            let mut g = [0.0f32; NODES];
            let mut y = [0.0f64; NODES];
            for n in 0..NODES {
                let pm64 = p64[n].max(-rho64[n]);
                g[n] = (q64[n] - pm64 * pm64) as f32;
                y[n] = (rho64[n] * self.rows_scale64).clamp(0.0, (self.rows - 1) as f64);
            }
            // f32 lanes from here, branch-free (selects: the loop vectorizes).
            let mut x_mu = [0.0f32; NODES];
            let mut x_rem = [0.0f32; NODES];
            for n in 0..NODES {
                let hc = h[n].clamp(0.0, self.thickness);
                // r_t μ_t, raised to the horizon's −ρ.
                let pm = p[n].max(-rho[n]);
                let d_min = self.thickness - hc;
                let big_a = d_min * (self.top32 + r_t[n]);
                let s = (big_a + pm * pm).sqrt();
                let range = rho[n] + self.horizon_length32 - d_min;
                let inv_range = if range > 0.0 { 1.0 / range } else { 0.0 };
                // d_max − d = (ρ + p) + (H − s) with H − s = G/(H + s) (d_max = ρ + H,
                // s² = H² − q + p²); for p < 0, ρ + p = G/(ρ − p).
                let below = rho[n] - pm;
                let near = if pm > 0.0 { rho[n] + pm } else if below > 0.0 { g[n] / below } else { 0.0 };
                let gap = near + g[n] / (self.horizon_length32 + s);
                let rem = (gap * inv_range).clamp(0.0, 1.0);
                // Up from the node, far from the horizon: d = A/(p + s), no cancellation.
                let up = ((big_a / (pm + s) - d_min) * inv_range).clamp(0.0, 1.0);
                let x = if pm > 0.0 { up } else { 1.0 - rem };
                x_mu[n] = if range > 0.0 { x } else { 0.0 };
                x_rem[n] = if range > 0.0 { rem } else { 1.0 };
            }
            // A node above the top (a 1 m ray from a viewer there; not a ray's end at the
            // top, to rounding): the f64 lookup clamps r to the top but not the sun's cosine,
            // a form this one does not follow.
            for n in 0..NODES {
                y[n] = if q64[n] > self.above_top_q { f64::NAN } else { y[n] };
            }
            let exact = self.sun_optical_depths(optical_depth, &x_mu, &x_rem, &y, &mut sun);
            if exact != 0 {
                for n in (0..NODES).filter(|n| exact & (1 << n) != 0) {
                    let t = t_low + lengths[(n >= SIDE) as usize] * NODE_SIGMA64[n];
                    let rt = crate::geometry::radius_along_ray(r, mu, t).max(bottom);
                    let mu_t = crate::geometry::sun_mu_along_ray(r, mu_s, nu, t, rt);
                    let tau = crate::normalization::model_sun_optical_depth(&|r, mu| luts.optical_depth_to_top(r, mu), rt, mu_t, bottom);
                    for c in 0..3 {
                        sun[c][n] = tau[c];
                    }
                }
            }
        }
        // dm/dx per node (absolute, for the columns) and the exponent of its density relative
        // to h_ref.
        let mut dm = [[0.0f32; NODES]; 2];
        let mut density_exponent = [[0.0f32; NODES]; 2];
        let kinds = if self.mie { 2 } else { 1 };
        for k in 0..kinds {
            let mut arg = [0.0f32; NODES];
            for n in 0..NODES {
                density_exponent[k][n] = -(dh[n] * self.inv_heights32[k] + dh_low[k]);
                arg[n] = -h[n] * self.inv_heights32[k];
            }
            let density = crate::sky_f32::exp_lanes(arg);
            for n in 0..NODES {
                dm[k][n] = density[n] * dt_dx[n] * self.inv_columns[k];
            }
        }
        // The columns at each node by Simpson's rule over node pairs (the f64 model's
        // accumulation; dm/dx = 0 at the lowest point), as fixed weights of the dm/dx values
        // ([`simpson_prefix`]): vector multiply-adds.
        let mut column = [[0.0f32; NODES]; 2];
        let mut m = m_a;
        for k in 0..kinds {
            let mut before = [m[k]; SIDE];
            let mut middle = m[k];
            for j in 0..SIDE {
                for i in 0..SIDE {
                    before[i] += SIMPSON_PREFIX[i][j] * dm[k][j];
                }
                middle += SIMPSON_PREFIX[SIDE][j] * dm[k][j];
            }
            let mut after = [middle; SIDE];
            let mut end = middle;
            for j in 1..=SIDE {
                for i in 0..SIDE {
                    after[i] += SIMPSON_PREFIX[i + 1][j] * dm[k][SIDE + j - 1];
                }
                end += SIMPSON_PREFIX[SIDE][j] * dm[k][SIDE + j - 1];
            }
            column[k][..SIDE].copy_from_slice(&before);
            column[k][SIDE..].copy_from_slice(&after);
            m[k] = end;
        }
        // Per table and channel: E = −(h − h_ref)/H − τ, the sums scaled by the piece's
        // largest e^{E}. E in f64 (τ reaches 10² in grazing sunlight, where f32's rounding
        // of it alone would be 10⁻⁵ of e^{−τ}): only the differences from the largest, near 0
        // for the nodes that matter, go to f32.
        let mut tau = [[0.0f64; NODES]; 3];
        for c in 0..3 {
            for n in 0..NODES {
                tau[c][n] = (self.depth[0][c] * column[0][n] + self.depth[1][c] * column[1][n]) as f64 + sun[c][n];
            }
        }
        // Laid out as 6 rows of 16 lanes (table k, channel c: row 3k + c), each step over all
        // of them (vector loops; the maxima and sums as trees).
        let mut weight = [[0.0f32; NODES]; 2];
        let mut x = [[0.0f64; NODES]; 6];
        for k in 0..kinds {
            for n in 0..NODES {
                weight[k][n] = NODE_SIMPSON[n] * dt_dx[n] * self.inv_columns[k];
            }
            for c in 0..3 {
                for n in 0..NODES {
                    let e = density_exponent[k][n] as f64 - tau[c][n];
                    // Zero-weight nodes (a side of length 0) must not set the scale.
                    x[3 * k + c][n] = if weight[k][n] > 0.0 { e } else { -1e30 };
                }
            }
        }
        let largest: [f64; 6] = std::array::from_fn(|i| max16(&x[i]));
        let mut exponent = [0.0f32; 6 * NODES];
        for i in 0..6 {
            for n in 0..NODES {
                exponent[i * NODES + n] = (x[i][n] - largest[i]) as f32;
            }
        }
        let terms = crate::sky_f32::exp_lanes(exponent);
        for k in 0..kinds {
            let mut lit = [0.0f32; 4];
            let mut whole = [0.0f32; 4];
            for c in 0..3 {
                let mut w = [0.0f32; NODES];
                let mut v = [0.0f32; NODES];
                for n in 0..NODES {
                    w[n] = weight[k][n] * terms[(3 * k + c) * NODES + n];
                    v[n] = visible[n] * w[n];
                }
                whole[c] = sum16(w);
                lit[c] = sum16(v);
            }
            // Merge with the earlier pieces by the larger scale (the first piece: scale −∞,
            // sums 0).
            let old = sums.scale[k];
            let new: [f64; 3] = std::array::from_fn(|c| old[c].max(largest[3 * k + c]));
            let mut arg = [0.0f32; 8];
            for c in 0..3 {
                arg[c] = (old[c] - new[c]).max(-1e30) as f32;
                arg[4 + c] = (largest[3 * k + c] - new[c]) as f32;
            }
            let f = crate::sky_f32::exp_lanes(arg);
            let (f_old, f_new) = ([f[0], f[1], f[2]], [f[4], f[5], f[6]]);
            for c in 0..3 {
                sums.lit[k][c] = sums.lit[k][c] * f_old[c] + lit[c] * f_new[c];
                sums.whole[k][c] = sums.whole[k][c] * f_old[c] + whole[c] * f_new[c];
                sums.scale[k][c] = new[c];
            }
        }
        m
    }

    /// τ to the top at each node's optical-depth table μ unit coordinate `x_mu` (`x_rem` =
    /// 1 − it, exact where small) and row coordinate `y`, into `sun` (`HotPath::optical_depth_at`'s
    /// blend, summed in f64 as the f64 path sums: τ reaches 10² along grazing sunlight).
    /// Returns the nodes (bit n) left for the f64 lookup: `y` within 10⁻⁹ of a half-integer,
    /// where the quadratic's rows change (both paths then pick the same), or NaN.
    #[inline(always)]
    fn sun_optical_depths(&self, table: &[[f32; 8]], x_mu: &[f32; NODES], x_rem: &[f32; NODES], y: &[f64; NODES], sun: &mut [[f64; NODES]; 3]) -> u32 {
        let (w, h) = (self.width, self.rows);
        if h < 3 || w < 2 {
            return (1 << NODES) - 1;
        }
        // Indices and weights, lane by lane (vector loops, selects instead of branches).
        let mut base = [0i32; NODES];
        let mut weight = [[0.0f32; NODES]; 6];
        let mut exact = 0u32;
        let mut row = [0i32; NODES];
        let mut t = [0.0f32; NODES];
        for n in 0..NODES {
            let yn = y[n];
            // The row's index clamped in f64 first (max turns NaN into 1, as the saturating
            // cast and clamp did): the conversion then needs no saturation and vectorizes.
            let jf = (yn + 0.5).max(1.0).min((h - 2) as f64);
            // SAFETY: jf is finite and in [1, h − 2] with h ≤ 4096 (`LutSizes::validate`), so
            // it fits an i32.
            let j = unsafe { jf.to_int_unchecked::<i32>() };
            let tn = yn - j as f64;
            let odd = yn.is_nan() || ((tn.abs() - 0.5).abs() < 1e-9 && yn > 0.5 && yn < (h - 1) as f64 - 0.5);
            exact |= (odd as u32) << n;
            row[n] = j;
            t[n] = if yn.is_nan() { 0.0 } else { tn as f32 };
        }
        for n in 0..NODES {
            let t = t[n];
            let wy = [0.5 * t * (t - 1.0), 1.0 - t * t, 0.5 * t * (t + 1.0)];
            // The pair (i0, i0 + 1) and the weight of each, the smaller one from the nearer
            // end of the axis (1 − f rounded from f would keep only f's digits above 2⁻²⁴).
            let from_end = x_rem[n] < 0.5;
            let c = if from_end { x_rem[n] } else { x_mu[n] } * (w - 1) as f32;
            // SAFETY: max(0) (NaN → 0, as the saturating cast gave) and min(w − 2) keep the
            // value finite and in [0, w − 2] with w ≤ 4096 (`LutSizes::validate`): an i32.
            let k = unsafe { c.max(0.0).min((w - 2) as f32).to_int_unchecked::<i32>() };
            let g = c - k as f32;
            let i0 = if from_end { w as i32 - 2 - k } else { k };
            let (wa, wb) = if from_end { (g, 1.0 - g) } else { (1.0 - g, g) };
            base[n] = (row[n] - 1) * w as i32 + i0;
            for r in 0..3 {
                weight[2 * r][n] = wa * wy[r];
                weight[2 * r + 1][n] = wb * wy[r];
            }
        }
        let mut first = [[0.0f32; 4]; NODES];
        let mut rest = [[0.0f32; 4]; NODES];
        debug_assert!(table.len() >= w * h);
        for n in 0..NODES {
            // τ = v₀ + Σ wᵢ(vᵢ − v₀), v₀ the first texel: the weights sum to 1, so the f32 sum
            // carries only the texels' differences (its rounding ~2⁻²⁴ of them, where a sum of
            // the values would round ~2⁻²⁴ of τ, 10² along grazing sunlight), and v₀ is added
            // in f64.
            let base = base[n] as usize;
            // SAFETY: base + r·w for r ≤ 2 is (j − 1 + r)·w + i0 with the row j in [1, h − 2]
            // and i0 in [0, w − 2] (both clamped above), so below w·h = table.len().
            let texel = |r: usize| unsafe { table.get_unchecked(base + r * w) };
            let v0 = Vec4::from_slice(&texel(0)[..4]);
            let mut sum = Vec4::ZERO;
            for r in 0..3 {
                let pair = texel(r);
                sum += (Vec4::from_slice(&pair[..4]) - v0) * weight[2 * r][n];
                sum += (Vec4::from_slice(&pair[4..]) - v0) * weight[2 * r + 1][n];
            }
            first[n] = v0.to_array();
            rest[n] = sum.to_array();
        }
        for c in 0..3 {
            for n in 0..NODES {
                let tau = first[n][c] as f64 + rest[n][c] as f64;
                sun[c][n] = if tau > 0.0 { tau } else { 0.0 };
            }
        }
        exact
    }
}

/// The largest of 16 values (a tree of comparisons: vector maxima; no NaN among them).
#[inline(always)]
fn max16(x: &[f64; NODES]) -> f64 {
    let mut a = *x;
    for width in [8, 4, 2, 1] {
        for i in 0..width {
            a[i] = if a[i + width] > a[i] { a[i + width] } else { a[i] };
        }
    }
    a[0]
}

/// The sum of 16 values, pairwise (vector adds).
#[inline(always)]
fn sum16(mut a: [f32; NODES]) -> f32 {
    for width in [8, 4, 2, 1] {
        for i in 0..width {
            a[i] += a[i + width];
        }
    }
    a[0]
}
