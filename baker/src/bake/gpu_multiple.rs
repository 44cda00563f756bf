//! The multiple-scattering passes on the GPU: the f32 twins (WGSL in `runtime/shaders/`,
//! shared functions in `bake_multiple.wgsl`) of [`super::multiple`]'s CPU passes, chained
//! after single scattering on the same [`Chain`] — the optical-depth and single-scattering
//! textures and every intermediate table (textures, read with `textureLoad`, and storage
//! buffers) stay on the GPU; only the total radiance and the sky irradiance are read back,
//! with the other tables.
//!
//! Orders (one submission for all of them): `bake_ray_nodes` (the sun-independent part of
//! every node of every (μ, r) ray, once for all orders), `bake_irradiance` of single
//! scattering (E₁), then for n = 2..=N `bake_incoming` (per (r, μs) pair and direction) →
//! `bake_scattering_density` → `bake_multiple_order_edges` and `bake_multiple_order` (L_n,
//! added to the total) → `bake_irradiance` (E_n, added to the total; kept for the bounce of
//! order n + 2). Hillaire's LUT: `bake_psi_rays` → `bake_psi_ms` (their own submission, so
//! that Ψ's time is reported alone), then `bake_ray_nodes` → `bake_multiple_lut` →
//! `bake_irradiance` of single scattering and of the LUT radiance.
//!
//! The same sums as the CPU twin's, rearranged for a CPU driver such as lavapipe, where a
//! storage-buffer read with a per-invocation index is a loop over the lanes and a texel fetch a
//! vector gather, and where divergent lanes and code never run still cost: each gathering
//! sphere is used by its half with azimuth in (0, π) ([`azimuth_half`]), what does not depend
//! on the sun is computed once per ray (`bake_ray_nodes`, `bake_psi_rays`), and the table's
//! texels clamped to the edge of their view–sun cone share one integral per edge
//! ([`order_texel_list`]).

use super::gpu_bake::BakeUniforms;
use super::graph::{Binding, Chain, Pass};
use super::multiple::{gathering_directions, hemisphere_directions, irradiance_bands, Direction, GROUND_ROW_HEIGHT};
use super::BakeOptions;
use crate::gpu::GpuError;
use skylut::lut::planet_for;
use skylut::mapping::inscatter_texel;
use skylut::{Atmosphere, MultipleMethod};
use std::time::{Duration, Instant};

/// The `Multiple` uniform block of `runtime/shaders/bake_multiple.wgsl` (group 2, binding 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MultipleUniforms {
    /// The set's optical_depth_mu, optical_depth_r, 0, 0 (the grid's `LutSizes`).
    pub grid_optical_depth_sizes: [u32; 4],
    /// The multiple table's nu, mu_s, mu, r (as the grid's inscatter axes).
    pub grid_inscatter_sizes: [u32; 4],
    /// The irradiance table's mu_s, r, 0, 0.
    pub irradiance_sizes: [u32; 4],
    /// Directions per row of the bound `directions` buffer.
    pub direction_count: u32,
    pub _pad0: [u32; 2],
    /// Axes of Hillaire's Ψ table.
    pub psi_size: u32,
    /// Height (m) of the bottom row's ground rays ([`GROUND_ROW_HEIGHT`]).
    pub ground_row_height: f32,
    /// Directions per zenith band in each row of the bound `directions` buffer (the halves of
    /// [`azimuth_half`]: as many as the zenith bands).
    pub azimuths: u32,
    pub _pad: [f32; 2],
}

/// What the incoming radiance reads, the pipeline constant `MULTIPLE_SOURCE` of
/// bake_multiple.wgsl (a constant, not a uniform, so that each pipeline carries the code of its
/// source alone: on lavapipe code that never runs still costs): the single-scattering tables
/// (order 1), phases applied.
pub const SOURCE_SINGLE: u32 = 0;
/// The 4D table bound as `table_in`.
pub const SOURCE_TABLE: u32 = 1;
/// What the ground reflects, the pipeline constant `MULTIPLE_BOUNCE`: nothing.
pub const BOUNCE_NONE: u32 = 0;
/// The ground reflects the direct sun (order 0).
pub const BOUNCE_SUN: u32 = 1;
/// The ground reflects the irradiance table bound as `irradiance_in`.
pub const BOUNCE_TABLE: u32 = 2;

impl MultipleUniforms {
    /// The uniforms of a pass reading `directions` rows of `direction_count` each.
    pub fn new(options: &BakeOptions, direction_count: u32) -> MultipleUniforms {
        let m = options.multiple;
        let s = options.sizes;
        MultipleUniforms {
            grid_optical_depth_sizes: [s.optical_depth_mu, s.optical_depth_r, 0, 0],
            grid_inscatter_sizes: [m.sizes.nu, m.sizes.mu_s, m.sizes.mu, m.sizes.r],
            irradiance_sizes: [m.irradiance_sizes.mu_s, m.irradiance_sizes.r, 0, 0],
            direction_count,
            _pad0: [0; 2],
            psi_size: m.psi_size,
            ground_row_height: GROUND_ROW_HEIGHT as f32,
            azimuths: m.directions,
            _pad: [0.0; 2],
        }
    }
}

/// One direction of the gathering sphere as `bake_multiple.wgsl`'s `Direction`.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct DirectionTexel {
    mu: f32,
    sin: f32,
    cos_phi: f32,
    sin_phi: f32,
    solid_angle: f32,
    _pad: [f32; 3],
}

/// The GPU layout of a list of directions.
fn texels_of(directions: &[Direction]) -> Vec<DirectionTexel> {
    directions
        .iter()
        .map(|d| DirectionTexel {
            mu: d.mu as f32,
            sin: d.sin as f32,
            cos_phi: d.cos_phi as f32,
            sin_phi: d.sin_phi as f32,
            solid_angle: d.solid_angle as f32,
            _pad: [0.0; 3],
        })
        .collect()
}

/// The directions of a sphere or hemisphere ([`gathering_directions`], [`hemisphere_directions`])
/// whose azimuth lies in (0, π), each solid angle times `weight`. The sets are symmetric about
/// the sun's vertical plane (azimuth φ and −φ: the sets' azimuths are (j + ½)·2π/n), and so is
/// every field the passes gather over them — the incoming radiance depends on a direction
/// through μ and its cosine with the sun ν = sinθ sinθs cosφ + μ μs only — so each direction
/// of the half stands for itself and its mirror: sums of the field (irradiance, Ψ) take each
/// twice (`weight` 2), the scattering density evaluates the two phases with one radiance
/// (`weight` 1). Half the incoming-radiance lookups of the whole set, and the same sums as the
/// CPU twin's over the whole set up to f32 rounding.
fn azimuth_half(directions: &[Direction], weight: f64) -> Vec<Direction> {
    directions.iter().filter(|d| d.sin_phi > 0.0).map(|d| Direction { solid_angle: d.solid_angle * weight, ..*d }).collect()
}

/// How far (in ν) a texel's ν may lie from its slice's and count as on it; one farther off is
/// at its cone's edge (`inscatter_texel` clamped it). Either way the GPU bakes the right value
/// (an edge's value is the integral at the clamped ν): this only picks how.
const EDGE_TOLERANCE: f64 = 1e-5;

/// `bake_multiple_order`'s list of the multiple table's texels (`extent`, addressed by
/// `lut_sizes`): the index of each texel on its ν slice, then of each at its cone's edge with bit
/// 31 set (and bit 30 for the upper edge), padded with 0xffffffff to whole workgroups of 64.
fn order_texel_list(planet: &skylut::mapping::Planet, lut_sizes: &skylut::LutSizes, extent: [u32; 3]) -> Vec<u32> {
    let [w, h, d] = extent;
    let n_nu = lut_sizes.inscatter_nu;
    let lifted = planet.bottom_radius + GROUND_ROW_HEIGHT;
    let lifted_x = planet.rho(lifted) / planet.inscatter_rho_max();
    let (mut on_slice, mut edges) = (Vec::new(), Vec::new());
    for i in 0..w * h * d {
        let texel = [i % w, (i / w) % h, i / (w * h)];
        let mut t = skylut::mapping::multiple_texel(planet, texel, lut_sizes);
        if texel[2] == 0 && t.ray_hits_ground {
            t = skylut::mapping::multiple_texel_at(planet, texel, lut_sizes, lifted, lifted_x);
        }
        let slice = 2.0 * (texel[0] / lut_sizes.inscatter_mu_s) as f64 / (n_nu.max(2) - 1) as f64 - 1.0;
        if n_nu == 1 || (t.nu - slice).abs() <= EDGE_TOLERANCE {
            on_slice.push(i);
        } else {
            edges.push(i | 1 << 31 | if slice > t.nu { 1 << 30 } else { 0 });
        }
    }
    on_slice.extend(edges);
    on_slice.resize(on_slice.len().div_ceil(64) * 64, u32::MAX);
    on_slice
}

/// Directions per height row of a gathering buffer of `rows` rows.
fn sphere_count_of(gathering: &[DirectionTexel], rows: u32) -> u32 {
    (gathering.len() / rows as usize) as u32
}

/// The WGSL module of one multiple-scattering pass, composed from its declared dependencies
/// (`skylut::shaders`: the bake library and bake_multiple.wgsl).
fn shader(pass: &str) -> String {
    skylut::shaders::compose_for_bake(&[pass])
}

/// The WGSL modules of the passes, by entry point.
pub fn shaders() -> Vec<(&'static str, String)> {
    vec![
        ("bake_incoming", shader("bake_incoming.wgsl")),
        ("bake_scattering_density", shader("bake_scattering_density.wgsl")),
        ("bake_ray_nodes", shader("bake_ray_nodes.wgsl")),
        ("bake_multiple_order_edges", shader("bake_multiple_order.wgsl")),
        ("bake_multiple_order", shader("bake_multiple_order.wgsl")),
        ("bake_irradiance", shader("bake_irradiance.wgsl")),
        ("bake_psi_rays", shader("bake_psi_rays.wgsl")),
        ("bake_psi_ms", shader("bake_psi_ms.wgsl")),
        ("bake_multiple_lut", shader("bake_multiple_lut.wgsl")),
    ]
}

/// The names of the chain buffers the passes leave the results in: the multiple radiance
/// (orders ≥ 2) and the sky irradiance (orders ≥ 1).
pub const RADIANCE: &str = "multiple_total";
pub const IRRADIANCE: &str = "irradiance_total";

/// Runs `method`'s passes on `chain`, which holds the buffer `optical_depth` and the textures `rayleigh` and
/// `mie` of the same bake; `sky` is sky.wgsl's uniform block and `constants` the pipeline
/// constants of the set. Leaves the results in the buffers [`RADIANCE`] and [`IRRADIANCE`] and
/// returns each submission's (name, time): `multiple_scattering` (and, for the LUT,
/// `psi_ms` before it).
pub fn run_multiple(
    chain: &mut Chain,
    atmosphere: &Atmosphere,
    options: &BakeOptions,
    method: MultipleMethod,
    bake: &BakeUniforms,
    sky: &[u8],
    constants: &[(&str, f64)],
) -> Result<Vec<(&'static str, Duration)>, GpuError> {
    let m = options.multiple;
    let a = atmosphere;
    // The gathering sphere at the radius of each height row of the multiple table (that of its
    // (r, μs) pairs: texel (μs, μ row 0, r), the bottom row lifted as the bake lifts its ground
    // rays), of each row of the Ψ table, and the hemisphere of the irradiance.
    let planet = planet_for(a, &options.domain);
    let lut_sizes = m.sizes.as_lut_sizes(&options.sizes);
    let row_radius = |z: u32| {
        let t = inscatter_texel(&planet, [0, 0, z], &lut_sizes);
        if z == 0 && t.ray_hits_ground { planet.bottom_radius + GROUND_ROW_HEIGHT } else { t.r }
    };
    let gathering: Vec<DirectionTexel> =
        (0..m.sizes.r).flat_map(|z| texels_of(&azimuth_half(&gathering_directions(m.directions, row_radius(z), a.bottom_radius), 1.0))).collect();
    let psi_radius = |j: u32| {
        let r = planet.bottom_radius + (planet.top_radius - planet.bottom_radius) * j as f64 / (m.psi_size - 1) as f64;
        r.clamp(planet.bottom_radius + 1.0, planet.top_radius - 1.0)
    };
    let psi_gathering: Vec<DirectionTexel> =
        (0..m.psi_size).flat_map(|j| texels_of(&azimuth_half(&gathering_directions(m.directions, psi_radius(j), a.bottom_radius), 2.0))).collect();
    let hemisphere = texels_of(&azimuth_half(&hemisphere_directions(irradiance_bands(m.directions)), 2.0));
    let sphere_count = sphere_count_of(&gathering, m.sizes.r);
    let hemisphere_count = hemisphere.len() as u32;
    chain.buffer_init("gathering", bytemuck::cast_slice(&gathering))?;
    // The density pass's copy: one texel per zenith band of each row's half sphere (its sine,
    // cosine and each direction's solid angle; the azimuths are (j + ½)·π/azimuths, j < azimuths).
    let azimuths = m.directions as usize;
    let bands: Vec<[f32; 4]> = gathering.iter().step_by(azimuths).map(|d| [d.sin, d.mu, d.solid_angle, 0.0]).collect();
    chain.texture_init("gathering_bands", [sphere_count_of(&gathering, m.sizes.r) / m.directions, m.sizes.r], &bands)?;
    chain.buffer_init("psi_gathering", bytemuck::cast_slice(&psi_gathering))?;
    chain.buffer_init("hemisphere", bytemuck::cast_slice(&hemisphere))?;
    let texels = m.sizes.texel_count();
    let irradiance_texels = m.irradiance_sizes.texel_count();
    let pairs = (m.sizes.mu_s * m.sizes.r) as usize;
    chain.buffer(RADIANCE, texels)?;
    chain.buffer(IRRADIANCE, irradiance_texels)?;
    chain.buffer("irradiance0", irradiance_texels)?;
    chain.buffer("irradiance1", irradiance_texels)?;
    let irradiance_invocations = [m.irradiance_sizes.mu_s, m.irradiance_sizes.r, 1];
    // bake_scattering_density: one 8 × 8 workgroup per (r, μs) pair and 64 of its (ν, μ) texels.
    // bake_ray_nodes: one invocation per node (and one for the whole ray) of each (μ, r) ray;
    // the ray integrals: one 8 × 8 workgroup per 64 ν·μs columns of one ray.
    let nodes = 2 * bake.view_nodes;
    chain.buffer("ray_nodes", ((3 * nodes + 1) * m.sizes.mu * m.sizes.r) as usize)?;
    let ray_nodes_invocations = [nodes + 1, m.sizes.mu, m.sizes.r];
    let ray_invocations = [8 * (m.sizes.nu * m.sizes.mu_s).div_ceil(64), 8 * m.sizes.mu, m.sizes.r];
    let edge_invocations = [8 * (2 * m.sizes.mu_s).div_ceil(64), 8 * m.sizes.mu, m.sizes.r];
    let density_invocations = [8 * (m.sizes.nu * m.sizes.mu).div_ceil(64), 8 * m.sizes.mu_s, m.sizes.r];
    let shaders = shaders();
    let uniforms = |count| bytemuck::bytes_of(&MultipleUniforms::new(options, count)).to_vec();
    let hemisphere_uniforms = uniforms(hemisphere_count);
    let sphere_uniforms = uniforms(sphere_count);
    // The pipeline constants of the set plus a source and a bounce; passes that read neither
    // take the first, so that they share one pipeline.
    let specialized = |source: u32, bounce: u32| {
        let mut c = constants.to_vec();
        c.extend([("MULTIPLE_SOURCE", source as f64), ("MULTIPLE_BOUNCE", bounce as f64)]);
        c
    };
    let (single, table) = (specialized(SOURCE_SINGLE, BOUNCE_NONE), specialized(SOURCE_TABLE, BOUNCE_NONE));
    let (first, later) = (specialized(SOURCE_SINGLE, BOUNCE_SUN), specialized(SOURCE_TABLE, BOUNCE_TABLE));
    let p = PassMaker { shaders: &shaders, sky, bake: bytemuck::bytes_of(bake), constants: &single };
    let irradiance_pass = |constants, table_in, n: u32| {
        p.pass_with(
            constants,
            "bake_irradiance",
            &hemisphere_uniforms,
            vec![
                (1, Binding::Read(table_in)),
                (2, Binding::Storage(IRRADIANCE_PING_PONG[((n + 1) % 2) as usize])),
                (3, Binding::Storage("hemisphere")),
                (4, Binding::StorageWrite(IRRADIANCE_PING_PONG[(n % 2) as usize])),
                (5, Binding::StorageWrite(IRRADIANCE)),
            ],
            irradiance_invocations,
        )
    };
    let mut times = Vec::new();
    match method {
        MultipleMethod::Orders(orders) => {
            chain.texture("order", m.sizes.extent())?;
            chain.texture("order_edges", [2 * m.sizes.mu_s, m.sizes.mu, m.sizes.r])?; // the cone's two edges per (μs, μ, r)
            let list = order_texel_list(&planet, &lut_sizes, m.sizes.extent());
            let list_invocations = [8 * (list.len() as u32).div_ceil(64), 8, 1];
            chain.buffer_init("order_texels", bytemuck::cast_slice(&list))?;
            let [w, h, d] = m.sizes.extent();
            chain.buffer("density_rayleigh", (w * h * d) as usize)?; // G_R
            chain.buffer("density_mie", (w * h * d) as usize)?; // G_M
            chain.texture("incoming", [pairs as u32, sphere_count, 0])?; // x: (r, μs) pair, y: direction
            let start = Instant::now();
            // Order n's incoming radiance: order 1 from the single-scattering tables over the
            // sunlit ground; later orders from "order" over the ground lit by E_{n−2}.
            let mut passes = vec![
                p.pass("bake_ray_nodes", &sphere_uniforms, vec![(4, Binding::StorageWrite("ray_nodes"))], ray_nodes_invocations),
                irradiance_pass(&single, "order", 1),
            ];
            for n in 2..=orders {
                let (uniforms, specialization) = (&sphere_uniforms, if n == 2 { &first } else { &later });
                let incoming = vec![
                    (1, Binding::Read("order")),
                    (2, Binding::Storage(IRRADIANCE_PING_PONG[(n % 2) as usize])),
                    (3, Binding::Storage("gathering")),
                    (4, Binding::Write("incoming")),
                ];
                passes.push(p.pass_with(specialization, "bake_incoming", uniforms, incoming, [sphere_count, m.sizes.mu_s, m.sizes.r]));
                let density = vec![
                    (4, Binding::StorageWrite("density_rayleigh")),
                    (5, Binding::Read("incoming")),
                    (6, Binding::StorageWrite("density_mie")),
                    (7, Binding::Read("gathering_bands")),
                ];
                passes.push(p.pass("bake_scattering_density", uniforms, density, density_invocations));
                let edges = vec![
                    (6, Binding::Storage("density_rayleigh")),
                    (7, Binding::Storage("density_mie")),
                    (8, Binding::Storage("ray_nodes")),
                    (9, Binding::Write("order_edges")),
                ];
                passes.push(p.pass("bake_multiple_order_edges", uniforms, edges, edge_invocations));
                let order = vec![
                    (4, Binding::Write("order")),
                    (5, Binding::StorageWrite(RADIANCE)),
                    (6, Binding::Storage("density_rayleigh")),
                    (7, Binding::Storage("density_mie")),
                    (8, Binding::Storage("ray_nodes")),
                    (10, Binding::Read("order_edges")),
                    (11, Binding::Storage("order_texels")),
                ];
                passes.push(p.pass("bake_multiple_order", uniforms, order, list_invocations));
                passes.push(irradiance_pass(&table, "order", n));
            }
            chain.run(&passes)?;
            times.push(("multiple_scattering", start.elapsed()));
        }
        MultipleMethod::Lut => {
            chain.buffer("psi", (m.psi_size * m.psi_size) as usize)?;
            let start = Instant::now();
            chain.buffer("psi_rays", ((4 * bake.view_nodes + 2) * m.directions * m.psi_size) as usize)?;
            let rays = vec![(3, Binding::Storage("psi_gathering")), (4, Binding::StorageWrite("psi_rays"))];
            let psi = vec![(3, Binding::Storage("psi_gathering")), (4, Binding::StorageWrite("psi")), (6, Binding::Storage("psi_rays"))];
            chain.run(&[
                p.pass("bake_psi_rays", &sphere_uniforms, rays, [m.directions, m.psi_size, 1]),
                p.pass("bake_psi_ms", &sphere_uniforms, psi, [m.psi_size, m.psi_size, 1]),
            ])?;
            times.push(("psi_ms", start.elapsed()));
            let start = Instant::now();
            chain.texture("order", m.sizes.extent())?;
            let lut = vec![(4, Binding::StorageWrite(RADIANCE)), (5, Binding::Storage("psi")), (6, Binding::Write("order")), (8, Binding::Storage("ray_nodes"))];
            chain.run(&[
                p.pass("bake_ray_nodes", &sphere_uniforms, vec![(4, Binding::StorageWrite("ray_nodes"))], ray_nodes_invocations),
                p.pass("bake_multiple_lut", &sphere_uniforms, lut, ray_invocations),
                irradiance_pass(&single, "order", 1),
                irradiance_pass(&table, "order", 2),
            ])?;
            times.push(("multiple_scattering", start.elapsed()));
        }
    }
    Ok(times)
}

/// The two buffers order n's irradiance alternates between (E_n in `[n % 2]`), so that the
/// bounce of order n + 2 still finds E_n after E_{n+1} is written.
const IRRADIANCE_PING_PONG: [&str; 2] = ["irradiance0", "irradiance1"];

/// What every pass of [`run_multiple`] shares: the modules, group 0 (sky.wgsl) and group 1
/// (`bake`), the pipeline constants.
struct PassMaker<'a> {
    shaders: &'a [(&'static str, String)],
    sky: &'a [u8],
    bake: &'a [u8],
    constants: &'a [(&'a str, f64)],
}

impl<'a> PassMaker<'a> {
    /// The pass of `entry`, with `uniforms` at group 2 binding 0 and `group2` after it.
    fn pass(&self, entry: &'static str, uniforms: &'a [u8], group2: Vec<(u32, Binding<'a>)>, invocations: [u32; 3]) -> Pass<'a> {
        self.pass_with(self.constants, entry, uniforms, group2, invocations)
    }

    /// [`PassMaker::pass`] with other pipeline constants.
    fn pass_with(&self, constants: &'a [(&'a str, f64)], entry: &'static str, uniforms: &'a [u8], group2: Vec<(u32, Binding<'a>)>, invocations: [u32; 3]) -> Pass<'a> {
        let wgsl = self.shaders.iter().find(|(e, _)| *e == entry).map(|(_, s)| s.as_str()).expect("every entry point has a shader");
        let mut multiple = vec![(0, Binding::Uniform(uniforms))];
        multiple.extend(group2);
        Pass {
            label: entry,
            wgsl,
            entry,
            constants,
            groups: vec![
                vec![(0, Binding::Uniform(self.sky)), (1, Binding::Storage("optical_depth")), (2, Binding::Read("rayleigh")), (3, Binding::Read("mie"))],
                vec![(0, Binding::Uniform(self.bake))],
                multiple,
            ],
            invocations,
        }
    }
}
