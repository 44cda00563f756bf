//! Multiple scattering on the CPU (float64, rayon): the passes that follow single scattering
//! and fill [`skylut::MultipleScattering`]'s two tables.
//!
//! **Orders** ([`MultipleMethod::Orders`], Bruneton 2017 in this project's parameterization):
//! for n = 2..=N, over the multiple-scattering table's texels (r, μ, μs, ν),
//! 1. *incoming radiance* of order n−1 at each (r, μs) of the table, on a sphere of
//!    directions ω′ ([`gathering_directions`], crowded towards the horizon): the previous order's radiance looked up in its
//!    table (order 1: the single-scattering table, phases applied), plus, where ω′ hits the
//!    ground, the ground's Lambertian reflection of the order n−2 irradiance (order 0: the
//!    direct sun), attenuated to r;
//! 2. *scattering density* J_n(r, μ, μs, ν) = Σ_k [σ_R(h)·P_R(ω·ω′_k) + σ_M(h)·P_M(ω·ω′_k)]
//!    · L_k·Δω_k, each phase's discrete weights normalized to sum to 1 so that no energy is
//!    gained or lost to the coarse sphere (m⁻¹ · W m⁻² sr⁻¹ nm⁻¹), tabulated as its two
//!    phase-weighted mean radiances G_R, G_M (J = σ_R·G_R + σ_M·G_M; the exact σ at each node
//!    of step 3). The incoming radiance does not depend on the view direction ω, so it is
//!    looked up once per (r, μs), not per texel;
//! 3. *order-n radiance* L_n = ∫ T(x→y)·J_n(y) dt along the texel's ray (Gauss–Legendre pieces
//!    split at the lowest point; T from the optical-depth table, J interpolated in its table);
//! 4. *irradiance* of order n on a horizontal surface, Σ_k L_n(ω′_k)·μ′_k·Δω_k over the upper
//!    hemisphere, over the irradiance table (and at the ground, for the next order's bounce).
//!
//! The multiple table is Σ_{n≥2} L_n; the sky irradiance is Σ_{n≥1} E_n.
//!
//! **LUT** ([`MultipleMethod::Lut`], Hillaire 2020): all orders ≥ 2 taken as isotropic. A small
//! 2D table Ψ(r, μs) of the multiply-scattered radiance per unit scattering coefficient is
//! computed from the second order and the geometric series of the transfer f_ms
//! ([`psi_ms`]), and the multiple table is ∫ T(x→y)·σ_s(y)·Ψ(r_y, μs_y) dt along each texel's
//! ray — the same ray integral as step 3 with another source.

use super::quadrature::{gauss_legendre, view_ray_nodes};
use super::BakeOptions;
use rayon::prelude::*;
use skylut::geometry::{distance_to_bottom, distance_to_top, radius_along_ray, ray_hits_ground, sun_mu_along_ray};
use skylut::lut::planet_for;
use skylut::mapping::{multiple_texel, multiple_texel_at, multiple_uvwz, InscatterTexel, LutSizes, Planet};
use skylut::multiple::{encode_multiple, irradiance_texel, multiple_normalization, table_4d};
use skylut::phase::{mie_phase, rayleigh_phase};
use skylut::{IrradianceSizes, Luts, MultipleMethod, MultipleScattering, MultipleSizes};
use std::f64::consts::PI;

/// Default zenith bands of the gathering sphere (× 24 azimuths: 288 directions). Against the
/// path tracer with 6 orders: 8 bands leave the day 1.4 % dark, 12 bands 1.0 %, 16 bands
/// 0.8 % at 1.8× the gathering cost of 12; twilight RMS 13 % / 12 % / 9 %.
pub const DEFAULT_DIRECTIONS: u32 = 12;

/// Height (m) at which the bottom row's ground rays are baked (see `Grid::new`).
pub const GROUND_ROW_HEIGHT: f64 = 1.0;

/// The default number of orders of `skylut bake`, chosen against the path tracer
/// (docs/ACCURACY.md): with the default sphere, 4 orders leave the daytime sky 1.5 % dark
/// (RMS 1.8 %), 5 orders 1.1 %, 6 orders 0.8 % (RMS 0.9 %, issue 9's 1 % target), and each
/// order beyond adds < 0.15 %.
pub const DEFAULT_ORDERS: u32 = 6;

/// What multiple scattering to bake.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MultipleOptions {
    /// The method, or `None` for a single-scattering set.
    pub method: Option<MultipleMethod>,
    /// Axes of the multiple-scattering radiance table.
    pub sizes: MultipleSizes,
    /// Axes of the sky-irradiance table.
    pub irradiance_sizes: IrradianceSizes,
    /// Zenith bands of the sphere of directions that incoming radiance is gathered over (the
    /// azimuth gets twice as many); even, so the horizon is a band edge.
    pub directions: u32,
    /// Axes (μs, height) of Hillaire's Ψ table ([`MultipleMethod::Lut`] only).
    pub psi_size: u32,
}

impl Default for MultipleOptions {
    fn default() -> Self {
        MultipleOptions {
            method: None,
            sizes: MultipleSizes::default(),
            irradiance_sizes: IrradianceSizes::default(),
            directions: DEFAULT_DIRECTIONS,
            psi_size: 32,
        }
    }
}

impl MultipleOptions {
    /// What `skylut bake` bakes by default: [`DEFAULT_ORDERS`] orders of scattering with the
    /// default sizes and sphere (the committed `runtime/luts/earth`). [`MultipleOptions::default`]
    /// bakes none, so that library callers opt in to the extra bake time.
    pub fn default_orders() -> MultipleOptions {
        MultipleOptions { method: Some(MultipleMethod::Orders(DEFAULT_ORDERS)), ..MultipleOptions::default() }
    }

    /// Checks sizes and counts; the error names the bad value.
    pub fn validate(&self) -> Result<(), String> {
        self.sizes.validate()?;
        self.irradiance_sizes.validate()?;
        if self.directions < 2 || self.directions > 64 || self.directions % 2 != 0 {
            return Err(format!("multiple-scattering directions = {}: must be even, in 2..=64", self.directions));
        }
        if !(2..=256).contains(&self.psi_size) {
            return Err(format!("multiple-scattering psi_size = {}: must be in 2..=256", self.psi_size));
        }
        Ok(())
    }
}

/// One direction of the gathering sphere, in the frame with the zenith along z and the sun in
/// the x–z plane: zenith cosine, sine, azimuth cosine and sine, and its solid angle (sr).
#[derive(Clone, Copy, Debug)]
pub struct Direction {
    pub mu: f64,
    pub sin: f64,
    pub cos_phi: f64,
    pub sin_phi: f64,
    pub solid_angle: f64,
}

impl Direction {
    /// Cosine between this direction and the sun at zenith cosine `mu_s` (azimuth 0).
    pub fn nu(&self, mu_s: f64) -> f64 {
        (self.sin * self.cos_phi * (1.0 - mu_s * mu_s).max(0.0).sqrt() + self.mu * mu_s).clamp(-1.0, 1.0)
    }
}

/// The gathering sphere at radius `r` above a planet of radius `bottom`: `bands`/2 zenith bands
/// over the sky, [0, θ_h], and as many over the ground, [θ_h, π], where θ_h is the zenith angle
/// of the horizon at r, each half's bands crowded towards the horizon (edges at
/// θ_h·(1 − (1 − k/n)²) and θ_h + (π − θ_h)·(k/n)²), × 2·`bands` azimuths. The horizon is where
/// the incoming radiance is brightest (the longest rays) and where it jumps (sky above, ground
/// below); a uniform grid in θ straddles it (measured: 8 uniform bands were 29 % low in
/// twilight against the path tracer). Each direction sits at its cell's mean μ and carries the
/// cell's exact solid angle (the total is 4π).
pub fn gathering_directions(bands: u32, r: f64, bottom: f64) -> Vec<Direction> {
    let theta_h = std::f64::consts::FRAC_PI_2 + (bottom / r.max(bottom)).min(1.0).acos();
    let half = (bands / 2).max(1);
    let mut edges: Vec<f64> = (0..=half).map(|k| theta_h * (1.0 - (1.0 - k as f64 / half as f64).powi(2))).collect();
    edges.extend((1..=half).map(|k| theta_h + (PI - theta_h) * (k as f64 / half as f64).powi(2)));
    directions_over(&edges, 2 * bands)
}

/// Zenith bands of the hemisphere the irradiance of each order is summed over
/// ([`hemisphere_directions`]), for a gathering sphere of `directions` bands: 4/3 as many,
/// rounded up to even (at the default 12: 16, 8 bands over the hemisphere instead of 6).
/// Measured against the path tracer's ground irradiance (default set): 6 bands over the
/// hemisphere put the sky light of a sun on the horizon 1.2 % high (the sky is brightest in a
/// narrow band along the horizon towards the sun), 8 bands 0.81 %, 9 bands 0.74 %, 12 bands
/// 0.61 % — while the suns above the horizon go from 0.32 % to 0.58 %, 0.66 %, 0.78 %: the
/// coarse hemisphere's excess had hidden the orders' own −0.5 to −1 % in blue. 16 bands cost
/// the CPU bake +0.4 s, 24 bands +4.7 s (of ~11 s).
pub fn irradiance_bands(directions: u32) -> u32 {
    2 * (2 * directions).div_ceil(3)
}

/// The upper hemisphere of a horizontal surface for its irradiance: `bands`/2 zenith bands over
/// [0, π/2] crowded towards the horizon like [`gathering_directions`]' sky half, × 2·`bands`
/// azimuths.
pub fn hemisphere_directions(bands: u32) -> Vec<Direction> {
    let half = (bands / 2).max(1);
    let edges: Vec<f64> = (0..=half).map(|k| std::f64::consts::FRAC_PI_2 * (1.0 - (1.0 - k as f64 / half as f64).powi(2))).collect();
    directions_over(&edges, 2 * bands)
}

/// Directions over zenith bands with the given edges (radians, increasing) × `n_phi` azimuth
/// midpoints: each at its cell's mean μ, with the cell's exact solid angle.
fn directions_over(edges: &[f64], n_phi: u32) -> Vec<Direction> {
    let d_phi = 2.0 * PI / n_phi as f64;
    let mut directions = Vec::with_capacity((edges.len() - 1) * n_phi as usize);
    for band in edges.windows(2) {
        let (c0, c1) = (band[0].cos(), band[1].cos());
        let mu = 0.5 * (c0 + c1);
        let cell = (c0 - c1) * d_phi;
        for j in 0..n_phi {
            let phi = (j as f64 + 0.5) * d_phi;
            directions.push(Direction { mu, sin: (1.0 - mu * mu).max(0.0).sqrt(), cos_phi: phi.cos(), sin_phi: phi.sin(), solid_angle: cell });
        }
    }
    directions
}

/// Bakes the multiple-scattering tables of `luts` (which holds the optical-depth and
/// single-scattering tables of the same bake) with `options.multiple`; `None` when its method
/// is `None`. `on_pass` is called with each pass's name as it starts.
pub fn bake_multiple_cpu(luts: &Luts, options: &BakeOptions, on_pass: &dyn Fn(&'static str)) -> Option<MultipleScattering> {
    let m = options.multiple;
    let method = m.method?;
    let grid = Grid::new(luts, options);
    let directions = hemisphere_directions(irradiance_bands(m.directions));
    let rule = gauss_legendre(options.samples.view);
    on_pass("irradiance");
    // Sky irradiance of each order; and at the ground, what the next order's bounce reflects.
    let mut irradiance = order_irradiance(luts, &grid, &directions, &Source::Single);
    let radiance = match method {
        MultipleMethod::Orders(n) => {
            let mut total = vec![[0.0f64; 3]; grid.texels.len()];
            // The order n−2 ground irradiance of the current order's bounce (n = 2: the sun).
            let mut bounce = GroundIrradiance::Direct;
            let mut previous_irradiance = irradiance.clone();
            let mut previous = Source::Single;
            for _order in 2..=n {
                on_pass("scattering_density");
                let (gathered_r, gathered_m) = scattering_density(luts, &grid, m.directions, &previous, &bounce);
                on_pass("multiple_scattering");
                let a = luts.atmosphere();
                let order_radiance = integrate_along_rays(luts, &grid, &rule, |r, mu, mu_s, nu, hits, h| {
                    let uvwz = multiple_uvwz(&grid.planet, r, mu, mu_s, nu, hits, &grid.lut_sizes);
                    let (g_r, g_m) = (table_4d(&gathered_r, &grid.sizes, uvwz), table_4d(&gathered_m, &grid.sizes, uvwz));
                    let (sr, sm) = (a.rayleigh_scattering_at(h), a.mie_scattering_at(h));
                    std::array::from_fn(|c| sr[c] * g_r[c] + sm[c] * g_m[c])
                });
                for (t, v) in total.iter_mut().zip(&order_radiance) {
                    for c in 0..3 {
                        t[c] += v[c] as f64;
                    }
                }
                let source = Source::Table(order_radiance);
                on_pass("irradiance");
                let e = order_irradiance(luts, &grid, &directions, &source);
                for (t, v) in irradiance.iter_mut().zip(&e) {
                    for c in 0..3 {
                        t[c] += v[c];
                    }
                }
                bounce = GroundIrradiance::Table(previous_irradiance);
                previous_irradiance = e;
                previous = source;
            }
            total.iter().map(|v| v.map(|x| x as f32)).collect()
        }
        MultipleMethod::Lut => {
            on_pass("psi_ms");
            let psi = psi_ms(luts, m.psi_size, m.directions, &rule);
            on_pass("multiple_scattering");
            let a = luts.atmosphere();
            let table = integrate_along_rays(luts, &grid, &rule, |r, _mu, mu_s, _nu, _hits, h| {
                let psi = psi.lookup(&grid.planet, r, mu_s);
                let (sr, sm) = (a.rayleigh_scattering_at(h), a.mie_scattering_at(h));
                std::array::from_fn(|c| (sr[c] + sm[c]) * psi[c])
            });
            on_pass("irradiance");
            let e = order_irradiance(luts, &grid, &directions, &Source::Table(table.clone()));
            for (t, v) in irradiance.iter_mut().zip(&e) {
                for c in 0..3 {
                    t[c] += v[c];
                }
            }
            table
        }
    };
    Some(MultipleScattering {
        method,
        sizes: m.sizes,
        radiance,
        irradiance_sizes: m.irradiance_sizes,
        irradiance: irradiance.iter().map(|v| v.map(|x| x as f32)).collect(),
    })
}

/// The texels of the multiple-scattering table and the mapping that addresses it.
struct Grid {
    planet: Planet,
    sizes: MultipleSizes,
    lut_sizes: LutSizes,
    irradiance_sizes: IrradianceSizes,
    texels: Vec<InscatterTexel>,
}

impl Grid {
    fn new(luts: &Luts, options: &BakeOptions) -> Grid {
        let planet = planet_for(luts.atmosphere(), &options.domain);
        let sizes = options.multiple.sizes;
        let lut_sizes = sizes.as_lut_sizes(&luts.sizes());
        let [w, h, d] = sizes.extent();
        // The bottom row's ground rays are baked GROUND_ROW_HEIGHT above the ground: at r = bottom
        // the mapping's ground half is degenerate (every ray of length 0, straight down), and a
        // viewer a few metres up, whose ground rays run to the horizon kilometres away, would
        // blend that with the next row (hundreds of metres up): up to 25 % off by day.
        let lifted = planet.bottom_radius + GROUND_ROW_HEIGHT;
        let lifted_x = planet.rho(lifted) / planet.inscatter_rho_max();
        let texels = (0..w * h * d)
            .map(|i| {
                let texel = [i % w, (i / w) % h, i / (w * h)];
                let t = multiple_texel(&planet, texel, &lut_sizes);
                if texel[2] == 0 && t.ray_hits_ground { multiple_texel_at(&planet, texel, &lut_sizes, lifted, lifted_x) } else { t }
            })
            .collect();
        Grid { planet, sizes, lut_sizes, irradiance_sizes: options.multiple.irradiance_sizes, texels }
    }

    /// Index of the (r, μs) pair of texel i: its height row and sun-zenith column.
    fn pair_of(&self, i: usize) -> usize {
        let [w, h, _] = self.sizes.extent();
        let (w, h) = (w as usize, h as usize);
        let z = i / (w * h);
        let mu_s_index = (i % w) % self.sizes.mu_s as usize;
        z * self.sizes.mu_s as usize + mu_s_index
    }

    /// The (r, μs) of every pair, in [`Grid::pair_of`] order.
    fn pairs(&self) -> Vec<(f64, f64)> {
        let [w, h, _] = self.sizes.extent();
        let (w, h) = (w as usize, h as usize);
        let mut pairs = Vec::new();
        for z in 0..self.sizes.r as usize {
            for j in 0..self.sizes.mu_s as usize {
                let t = &self.texels[j + w * h * z];
                pairs.push((t.r, t.mu_s));
            }
        }
        pairs
    }
}

/// A radiance field the next order gathers: the single-scattering table or an order's table
/// (encoded like the multiple-scattering table, [`encode_multiple`]).
enum Source {
    Single,
    Table(Vec<[f32; 3]>),
}

impl Source {
    /// Radiance (phases applied) of the whole ray (r, μ) for a sun at (μs, ν).
    fn radiance(&self, luts: &Luts, grid: &Grid, r: f64, mu: f64, mu_s: f64, nu: f64, hits: bool) -> [f64; 3] {
        match self {
            Source::Single => {
                let (rayleigh, mie) = luts.inscatter(r, mu, mu_s, nu, hits);
                let a = luts.atmosphere();
                let (p_r, p_m) = (rayleigh_phase(nu), mie_phase(a.mie_phase, a.mie_g, nu));
                std::array::from_fn(|c| rayleigh[c] * p_r + mie[c] * p_m)
            }
            Source::Table(table) => {
                if mu_s < grid.planet.mu_s_min {
                    return [0.0; 3];
                }
                let r = r.clamp(grid.planet.bottom_radius, grid.planet.top_radius);
                let stored = table_4d(table, &grid.sizes, multiple_uvwz(&grid.planet, r, mu, mu_s, nu, hits, &grid.lut_sizes));
                let n = multiple_normalization(luts.whole_ray_optical_depth(r, mu, hits));
                std::array::from_fn(|c| stored[c] * n[c])
            }
        }
    }
}

/// The ground irradiance a bounce reflects: the direct sun (order 0) or an order's table.
enum GroundIrradiance {
    Direct,
    Table(Vec<[f64; 3]>),
}

impl GroundIrradiance {
    fn at_ground(&self, luts: &Luts, grid: &Grid, mu_s: f64) -> [f64; 3] {
        let bottom = luts.atmosphere().bottom_radius;
        match self {
            GroundIrradiance::Direct => luts.sun_irradiance(bottom, mu_s),
            GroundIrradiance::Table(table) => bilinear_irradiance(table, &grid.planet, &grid.irradiance_sizes, bottom, mu_s),
        }
    }
}

/// Bilinear lookup of an irradiance table held in float64 (the bake's working copy).
fn bilinear_irradiance(table: &[[f64; 3]], planet: &Planet, sizes: &IrradianceSizes, r: f64, mu_s: f64) -> [f64; 3] {
    if mu_s < planet.mu_s_min {
        return [0.0; 3];
    }
    let [u, v] = skylut::multiple::irradiance_uv(planet, r, mu_s, sizes);
    let pair = |u: f64, n: u32| {
        let x = (u * n as f64 - 0.5).clamp(0.0, (n - 1) as f64);
        let i0 = (x.floor() as usize).min(n as usize - 2);
        (i0, i0 + 1, x - i0 as f64)
    };
    let (x0, x1, fx) = pair(u, sizes.mu_s);
    let (y0, y1, fy) = pair(v, sizes.r);
    let w = sizes.mu_s as usize;
    std::array::from_fn(|c| {
        let at = |x: usize, y: usize| table[x + w * y][c];
        let a = at(x0, y0) + (at(x1, y0) - at(x0, y0)) * fx;
        let b = at(x0, y1) + (at(x1, y1) - at(x0, y1)) * fx;
        (a + (b - a) * fy).max(0.0)
    })
}

/// Radiance arriving at radius r from direction `dir` (sun at μs), of `source` plus the ground's
/// Lambertian reflection of `bounce` where the direction hits the ground.
fn incoming(luts: &Luts, grid: &Grid, source: &Source, bounce: Option<&GroundIrradiance>, r: f64, mu_s: f64, dir: &Direction) -> [f64; 3] {
    let a = luts.atmosphere();
    let nu = dir.nu(mu_s);
    let hits = ray_hits_ground(r, dir.mu, a.bottom_radius);
    let mut l = source.radiance(luts, grid, r, dir.mu, mu_s, nu, hits);
    if let (true, Some(bounce)) = (hits, bounce) {
        let d = distance_to_bottom(r, dir.mu, a.bottom_radius);
        let t = luts.optical_depth_segment(r, dir.mu, d, true).map(|t| (-t).exp());
        let mu_s_ground = sun_mu_along_ray(r, mu_s, nu, d, a.bottom_radius);
        let e = bounce.at_ground(luts, grid, mu_s_ground);
        for c in 0..3 {
            l[c] += t[c] * a.ground_albedo[c] / PI * e[c];
        }
    }
    l
}

/// Step 2 of the orders: the scattering density J_n = σ_R(h)·G_R + σ_M(h)·G_M over the table's
/// texels, returned as its two phase-weighted mean incoming radiances (G_R, G_M), W m⁻² sr⁻¹
/// nm⁻¹: smooth where J itself follows the air's density, which falls e-fold over a scale
/// height (1.2 km for Mie) between height rows kilometres apart — the ray integral multiplies
/// them by the exact scattering coefficients at its nodes.
fn scattering_density(luts: &Luts, grid: &Grid, bands: u32, previous: &Source, bounce: &GroundIrradiance) -> (Vec<[f32; 3]>, Vec<[f32; 3]>) {
    let a = luts.atmosphere();
    // Step 1: the incoming radiance per (r, μs) pair, over the gathering sphere at its r.
    let pairs = grid.pairs();
    let directions_by_pair: Vec<Vec<Direction>> = pairs.iter().map(|&(r, _)| gathering_directions(bands, r, a.bottom_radius)).collect();
    let incoming_by_pair: Vec<Vec<[f64; 3]>> = pairs
        .par_iter()
        .zip(&directions_by_pair)
        .map(|(&(r, mu_s), directions)| directions.iter().map(|dir| incoming(luts, grid, previous, Some(bounce), r, mu_s, dir)).collect())
        .collect();
    grid.texels
        .par_iter()
        .enumerate()
        .map(|(i, t)| {
            let l = &incoming_by_pair[grid.pair_of(i)];
            let directions = &directions_by_pair[grid.pair_of(i)];
            // The view direction in the sun's frame: azimuth from ν = sinθ sinθs cosφ + μ μs.
            let sin_view = (1.0 - t.mu * t.mu).max(0.0).sqrt();
            let sin_sun = (1.0 - t.mu_s * t.mu_s).max(0.0).sqrt();
            let cos_phi = if sin_view * sin_sun > 1e-12 { ((t.nu - t.mu * t.mu_s) / (sin_view * sin_sun)).clamp(-1.0, 1.0) } else { 1.0 };
            let sin_phi = (1.0 - cos_phi * cos_phi).max(0.0).sqrt();
            let (mut sum_r, mut sum_m) = (0.0, 0.0);
            let (mut jr, mut jm) = ([0.0f64; 3], [0.0f64; 3]);
            for (dir, l) in directions.iter().zip(l) {
                let cos = (sin_view * dir.sin * (cos_phi * dir.cos_phi + sin_phi * dir.sin_phi) + t.mu * dir.mu).clamp(-1.0, 1.0);
                let p_r = rayleigh_phase(cos) * dir.solid_angle;
                let p_m = mie_phase(a.mie_phase, a.mie_g, cos) * dir.solid_angle;
                sum_r += p_r;
                sum_m += p_m;
                for c in 0..3 {
                    jr[c] += p_r * l[c];
                    jm[c] += p_m * l[c];
                }
            }
            let g_r: [f32; 3] = std::array::from_fn(|c| (jr[c] / sum_r) as f32);
            let g_m: [f32; 3] = std::array::from_fn(|c| if sum_m > 0.0 && a.mie_enabled { (jm[c] / sum_m) as f32 } else { 0.0 });
            (g_r, g_m)
        })
        .unzip()
}

/// ∫ T(x→y)·J(y) dt along every texel's ray to the ground or the top, J given as a function of
/// the node's (r, μ, μs, ν, ray hits ground, altitude) (step 3 of the orders; the LUT method's
/// single pass), encoded for the table ([`encode_multiple`], with the optical depth of the
/// same ray — at least `MIN_RAY_LENGTH` long — from the optical-depth table).
fn integrate_along_rays<F>(luts: &Luts, grid: &Grid, rule: &[(f64, f64)], density: F) -> Vec<[f32; 3]>
where
    F: Fn(f64, f64, f64, f64, bool, f64) -> [f64; 3] + Sync,
{
    let bottom = luts.atmosphere().bottom_radius;
    grid.texels
        .par_iter()
        .map(|t| {
            let (r, mu, mu_s, nu) = (t.r, t.mu, t.mu_s, t.nu);
            let d = t.ray_length.max(skylut::normalization::MIN_RAY_LENGTH);
            let t_low = (-r * mu).clamp(0.0, d);
            let cuts = [0.0, t_low, d];
            let tau_viewer = luts.optical_depth_to_top(r, if t.ray_hits_ground { -mu } else { mu });
            let whole_ray = if t.ray_hits_ground { luts.ground_ray_optical_depth(r, mu, d) } else { luts.optical_depth_segment(r, mu, d, false) };
            let mut sum = [0.0f64; 3];
            for (node, weight) in view_ray_nodes(&cuts, t_low, rule, None) {
                let r_t = radius_along_ray(r, mu, node).max(bottom);
                let mu_t = ((r * mu + node) / r_t).clamp(-1.0, 1.0);
                let mu_s_t = sun_mu_along_ray(r, mu_s, nu, node, r_t);
                let tau: [f64; 3] = if t.ray_hits_ground {
                    let far = luts.optical_depth_to_top(r_t, -mu_t);
                    std::array::from_fn(|c| (far[c] - tau_viewer[c]).max(0.0))
                } else {
                    let far = luts.optical_depth_to_top(r_t, mu_t);
                    std::array::from_fn(|c| (tau_viewer[c] - far[c]).max(0.0))
                };
                let j = density(r_t, mu_t, mu_s_t, nu, t.ray_hits_ground, r_t - bottom);
                for c in 0..3 {
                    sum[c] += weight * (-tau[c]).exp() * j[c];
                }
            }
            encode_multiple(sum, whole_ray).map(|v| v as f32)
        })
        .collect()
}

/// Step 4: the irradiance of `source` on a horizontal surface over the irradiance table,
/// Σ L(ω′)·μ′·Δω′ over the upper hemisphere (W m⁻² nm⁻¹).
fn order_irradiance(luts: &Luts, grid: &Grid, directions: &[Direction], source: &Source) -> Vec<[f64; 3]> {
    // `directions`: the upper hemisphere ([`hemisphere_directions`]).
    let s = grid.irradiance_sizes;
    (0..s.texel_count())
        .into_par_iter()
        .map(|i| {
            let (r, mu_s) = irradiance_texel(&grid.planet, [(i % s.mu_s as usize) as u32, (i / s.mu_s as usize) as u32], &s);
            let mut e = [0.0f64; 3];
            for dir in directions {
                let l = incoming(luts, grid, source, None, r, mu_s, dir);
                for c in 0..3 {
                    e[c] += l[c] * dir.mu * dir.solid_angle;
                }
            }
            e
        })
        .collect()
}

/// Hillaire's Ψ(r, μs) table: linear in μs over [−1, 1] and in height over the atmosphere.
pub struct PsiTable {
    pub size: u32,
    /// Ψ per texel (μs + size·height), W m⁻² sr⁻¹ nm⁻¹ per unit scattering coefficient (m).
    pub values: Vec<[f64; 3]>,
}

impl PsiTable {
    fn lookup(&self, planet: &Planet, r: f64, mu_s: f64) -> [f64; 3] {
        let n = self.size as usize;
        let x = (((mu_s + 1.0) * 0.5) * (n - 1) as f64).clamp(0.0, (n - 1) as f64);
        let y = ((r - planet.bottom_radius) / (planet.top_radius - planet.bottom_radius) * (n - 1) as f64).clamp(0.0, (n - 1) as f64);
        let (x0, y0) = ((x.floor() as usize).min(n - 2), (y.floor() as usize).min(n - 2));
        let (fx, fy) = (x - x0 as f64, y - y0 as f64);
        std::array::from_fn(|c| {
            let at = |i: usize, j: usize| self.values[i + n * j][c];
            let a = at(x0, y0) + (at(x0 + 1, y0) - at(x0, y0)) * fx;
            let b = at(x0, y0 + 1) + (at(x0 + 1, y0 + 1) - at(x0, y0 + 1)) * fx;
            a + (b - a) * fy
        })
    }
}

/// Hillaire 2020's multiple-scattering LUT: at each (r, μs), the second-order radiance L₂ with
/// isotropic phase gathered over the sphere (sunlit air and the sunlit ground along each
/// direction), and the transfer f_ms = the fraction of isotropically scattered light scattered
/// again; Ψ = L₂ / (1 − f_ms) sums the geometric series of all orders ≥ 2.
pub fn psi_ms(luts: &Luts, size: u32, bands: u32, rule: &[(f64, f64)]) -> PsiTable {
    let a = luts.atmosphere();
    let planet = planet_for(a, &luts.domain());
    let n = size as usize;
    let isotropic = 1.0 / (4.0 * PI);
    let values = (0..n * n)
        .into_par_iter()
        .map(|i| {
            let mu_s = -1.0 + 2.0 * (i % n) as f64 / (n - 1) as f64;
            let r = planet.bottom_radius + (planet.top_radius - planet.bottom_radius) * (i / n) as f64 / (n - 1) as f64;
            let r = r.clamp(planet.bottom_radius + 1.0, planet.top_radius - 1.0);
            let (mut l2, mut f_ms) = ([0.0f64; 3], [0.0f64; 3]);
            for dir in &gathering_directions(bands, r, a.bottom_radius) {
                let nu = dir.nu(mu_s);
                let hits = ray_hits_ground(r, dir.mu, a.bottom_radius);
                let d = if hits { distance_to_bottom(r, dir.mu, a.bottom_radius) } else { distance_to_top(r, dir.mu, a.top_radius) };
                let t_low = (-r * dir.mu).clamp(0.0, d);
                let tau_viewer = luts.optical_depth_to_top(r, if hits { -dir.mu } else { dir.mu });
                let tau_to = |r_t: f64, mu_t: f64| -> [f64; 3] {
                    if hits {
                        let far = luts.optical_depth_to_top(r_t, -mu_t);
                        std::array::from_fn(|c| (far[c] - tau_viewer[c]).max(0.0))
                    } else {
                        let far = luts.optical_depth_to_top(r_t, mu_t);
                        std::array::from_fn(|c| (tau_viewer[c] - far[c]).max(0.0))
                    }
                };
                let (mut l, mut f) = ([0.0f64; 3], [0.0f64; 3]);
                for (node, weight) in view_ray_nodes(&[0.0, t_low, d], t_low, rule, None) {
                    let r_t = radius_along_ray(r, dir.mu, node).max(a.bottom_radius);
                    let mu_t = ((r * dir.mu + node) / r_t).clamp(-1.0, 1.0);
                    let mu_s_t = sun_mu_along_ray(r, mu_s, nu, node, r_t);
                    let h = r_t - a.bottom_radius;
                    let (sr, sm) = (a.rayleigh_scattering_at(h), a.mie_scattering_at(h));
                    let tau = tau_to(r_t, mu_t);
                    let fraction = skylut::geometry::sun_visible_fraction(r_t, mu_s_t, a.bottom_radius, a.sun_angular_radius);
                    let sun = luts.sun_transmittance(r_t, mu_s_t);
                    for c in 0..3 {
                        let common = weight * (-tau[c]).exp() * (sr[c] + sm[c]);
                        l[c] += common * a.solar_irradiance[c] * sun[c] * fraction * isotropic;
                        f[c] += common;
                    }
                }
                if hits {
                    let mu_ground = ((r * dir.mu + d) / a.bottom_radius).clamp(-1.0, 1.0);
                    let t = tau_to(a.bottom_radius, mu_ground).map(|t| (-t).exp());
                    let mu_s_ground = sun_mu_along_ray(r, mu_s, nu, d, a.bottom_radius);
                    let e = luts.sun_irradiance(a.bottom_radius, mu_s_ground);
                    for c in 0..3 {
                        l[c] += t[c] * a.ground_albedo[c] / PI * e[c];
                    }
                }
                for c in 0..3 {
                    l2[c] += l[c] * dir.solid_angle * isotropic;
                    f_ms[c] += f[c] * dir.solid_angle * isotropic;
                }
            }
            std::array::from_fn(|c| l2[c] / (1.0 - f_ms[c]).max(1e-6))
        })
        .collect();
    PsiTable { size, values }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gathering_sphere_covers_4_pi_and_the_hemisphere_integrates_the_cosine() {
        let bottom = 6_360_000.0;
        for bands in [2u32, 8, 16] {
            for r in [bottom, bottom + 1000.0, bottom + 100_000.0] {
                let dirs = gathering_directions(bands, r, bottom);
                let total: f64 = dirs.iter().map(|d| d.solid_angle).sum();
                assert!((total - 4.0 * PI).abs() < 1e-12, "{total}");
                // ∫ μ dω over the sphere = 0; the cells' mean μ makes each band exact.
                let first_moment: f64 = dirs.iter().map(|d| d.mu * d.solid_angle).sum();
                assert!(first_moment.abs() < 1e-12, "{first_moment}");
                // The horizon is a band edge: no cell straddles it.
                let mu_h = -(1.0 - (bottom / r).powi(2)).max(0.0).sqrt();
                assert!(dirs.iter().filter(|d| d.mu > mu_h).count() == dirs.len() / 2, "bands {bands} r {r}");
            }
            // ∫ μ dω over the upper hemisphere = π, exactly with mean-μ cells.
            let cosine: f64 = hemisphere_directions(bands).iter().map(|d| d.mu * d.solid_angle).sum();
            assert!((cosine / PI - 1.0).abs() < 1e-12, "bands {bands}: {cosine}");
        }
    }
}
