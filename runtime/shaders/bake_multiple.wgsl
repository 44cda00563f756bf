// Multiple scattering, shared by its bake passes (bake_incoming.wgsl,
// bake_scattering_density.wgsl, bake_multiple_order.wgsl, bake_irradiance.wgsl,
// bake_psi_ms.wgsl, bake_multiple_lut.wgsl): the f32 twin of baker/src/bake/multiple.rs (read
// its module doc). Needs atmosphere, geometry, mapping, integrate, normalization, sky (group 0:
// its uniforms, the optical-depth table and the single-scattering tables) and bake_common
// (group 1: `bake`).
//
// Group 2, bindings 0–3 (each pass adds its own from 4 on):
// | 0 | `var<uniform> multiple: Multiple` | below; `MultipleUniforms` in baker/src/bake/gpu_multiple.rs |
// | 1 | `var table_in: texture_3d<f32>` | a 4D table packed like the inscatter texture (RGB used): the previous order's radiance, stored like the multiple table (divided by the ray's opacity) |
// | 2 | `var<storage, read> irradiance_in` | an irradiance table over (μs, r): the ground irradiance a bounce reflects |
// | 3 | `var<storage, read> directions` | rows of `direction_count` directions computed on the CPU: the half with azimuth in (0, π) (gpu_multiple.rs's azimuth_half: each stands for itself and its mirror) of the gathering sphere `gathering_directions(bands, r)` at each height row of the multiple table (incoming radiance) or of the Ψ table, or of the hemisphere `hemisphere_directions(bands)` (irradiance, one row) |

struct Multiple {
    grid: LutSizes,              // the multiple table's axes as inscatter axes (optical depth: the set's)
    irradiance_sizes: vec4<u32>, // x: mu_s, y: r
    direction_count: u32,        // directions per row of `directions`
    _pad_a: u32,
    _pad_b: u32,
    psi_size: u32,               // axes of Hillaire's Ψ table
    ground_row_height: f32,      // m: the bottom row's ground rays are baked this high (GROUND_ROW_HEIGHT)
    azimuths: u32,               // directions per zenith band in each row of `directions`
    _pad1: f32,
    _pad2: f32,
}

// One direction of the gathering sphere (twin of `Direction`): zenith cosine and sine,
// azimuth cosine and sine in the frame with the sun in the x–z plane, solid angle (sr).
struct Direction {
    mu: f32,
    sin: f32,
    cos_phi: f32,
    sin_phi: f32,
    solid_angle: f32,
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

@group(2) @binding(0) var<uniform> multiple: Multiple;

// Per pipeline (gpu_multiple.rs's SOURCE_* and BOUNCE_*; constants, so that each pipeline
// carries the code of its own source alone): what the incoming radiance reads, 0 single
// scattering (order 1), 1 `table_in`; what the ground reflects, 0 nothing, 1 the direct sun
// (order 0), 2 `irradiance_in`.
override MULTIPLE_SOURCE: u32 = 0u;
override MULTIPLE_BOUNCE: u32 = 0u;
@group(2) @binding(1) var table_in: texture_3d<f32>;
@group(2) @binding(2) var<storage, read> irradiance_in: array<vec4<f32>>;
@group(2) @binding(3) var<storage, read> directions: array<Direction>;

const MULTIPLE_PI: f32 = 3.14159265358979;

// Cosine between a direction and the sun at zenith cosine mu_s (azimuth 0): Direction::nu.
fn direction_nu(dir: Direction, mu_s: f32) -> f32 {
    return clamp(dir.sin * dir.cos_phi * sqrt(max(1.0 - mu_s * mu_s, 0.0)) + dir.mu * mu_s, -1.0, 1.0);
}

// Scattering coefficients (m⁻¹) at altitude h: Rayleigh, Mie (zero without Mie: the uniforms
// zero its coefficients). Twins of Atmosphere::rayleigh_scattering_at / mie_scattering_at.
fn rayleigh_scattering_at(h: f32) -> vec3<f32> {
    return bake.atmosphere.rayleigh_scattering.xyz * profile_density(bake.atmosphere.rayleigh_density, h);
}

fn mie_scattering_at(h: f32) -> vec3<f32> {
    return bake.atmosphere.mie_scattering.xyz * profile_density(bake.atmosphere.mie_density, h);
}

// The two ν slices k0, k1 of the table that a ν coordinate u_nu (inscatter_uvwz's, linear in
// ν) falls between over `n` slices, and the weight f of k1. A coordinate within 10⁻⁵ of a slice
// snaps onto it (f = 0): the texels' own ν lie on their slices, which f32 rounding misses by
// ~10⁻⁷, and one slice is half the fetches of two (the CPU twin blends both with a weight of
// ~10⁻¹⁶; snapping changes the blend by ≤ 10⁻⁵ of the slices' difference).
struct NuPair {
    k0: u32,
    k1: u32,
    f: f32,
}

fn nu_pair(u_nu: f32, n: u32) -> NuPair {
    let nu_coord = u_nu * (f32(n) - 1.0);
    var out: NuPair;
    out.k0 = min(u32(floor(nu_coord)), max(n, 2u) - 2u);
    out.k1 = min(out.k0 + 1u, n - 1u);
    out.f = 0.0;
    if (out.k1 != out.k0) {
        out.f = clamp(nu_coord - f32(out.k0), 0.0, 1.0);
    }
    if (out.f < 1e-5) {
        out.f = 0.0;
    } else if (out.f > 1.0 - 1e-5) {
        out.k0 = out.k1;
        out.f = 0.0;
    }
    return out;
}

// Two tables' blends with the same weights (the scattering density's G_R and G_M).
struct TablePair {
    first: vec3<f32>,
    second: vec3<f32>,
}

// Quadrilinear lookup of a 4D table packed like the inscatter texture (a 3D texture of
// `multiple.grid`'s axes, RGB used) at the coordinates (u_nu, u_mu_s, u_mu, u_r) of
// inscatter_uvwz, whose ν slices are `nu`; negative blends clamp to 0. Twin of
// skylut::multiple::table_4d.
fn table_4d_texture(table: texture_3d<f32>, nu: NuPair, u: vec4<f32>) -> vec3<f32> {
    let s = multiple.grid.inscatter;
    let x = sky_texel_pair(u.y, s.y);
    let y = sky_texel_pair(u.z, s.z);
    let z = sky_texel_pair(u.w, s.w);
    var out = table_slice(table, nu.k0 * s.y, 1.0 - nu.f, x, y, z);
    // The second ν slice only where ν lies off the first (not on a texel's own ν).
    if (nu.f != 0.0) {
        out = out + table_slice(table, nu.k1 * s.y, nu.f, x, y, z);
    }
    return max(out, vec3<f32>(0.0));
}

// Index in the `psi_rays` buffer (bake_psi_rays.wgsl, read by bake_psi_ms.wgsl) of entry x of
// zenith band `band` of the Ψ table's height row `row`: 4·view_nodes + 2 entries a ray.
fn psi_ray_index(x: u32, band: u32, row: u32) -> u32 {
    return x + (4u * bake.view_nodes + 2u) * (band + (multiple.direction_count / multiple.azimuths) * row);
}

// One ν slice's trilinear blend (columns from x0 on), times its weight wk.
fn table_slice(table: texture_3d<f32>, x0: u32, wk: f32, x: TexelPair, y: TexelPair, z: TexelPair) -> vec3<f32> {
    var out = vec3<f32>(0.0);
    for (var corner = 0u; corner < 8u; corner = corner + 1u) {
        let c = sky_table_corner(corner, x, 1u, x0, y, z);
        out = out + wk * c.weight * textureLoad(table, c.texel, 0).rgb;
    }
    return out;
}

// Texture coordinates (u over μs, v over r) of the irradiance table at altitude h: linear in μs
// from μs_min to 1 and in ρ/ρ_top over the height, texel-centre remapped. Twin of
// skylut::multiple::irradiance_uv.
fn irradiance_uv(h_in: f32, mu_s: f32) -> vec2<f32> {
    let p = bake_planet();
    let h = clamp(h_in, 0.0, p.top_radius - p.bottom_radius);
    let x_mu_s = clamp((mu_s - p.mu_s_min) / (1.0 - p.mu_s_min), 0.0, 1.0);
    let x_r = clamp(sqrt(h * (2.0 * p.bottom_radius + h)) / horizon_length(p), 0.0, 1.0);
    return vec2<f32>(texel_centre_from_unit(x_mu_s, multiple.irradiance_sizes.x), texel_centre_from_unit(x_r, multiple.irradiance_sizes.y));
}

// Bilinear lookup of `irradiance_in` (W m⁻² nm⁻¹), 0 for a sun below μs_min: twin of
// bilinear_irradiance.
fn irradiance_lookup(h: f32, mu_s: f32) -> vec3<f32> {
    if (mu_s < bake_planet().mu_s_min) {
        return vec3<f32>(0.0);
    }
    let uv = irradiance_uv(h, mu_s);
    let n = multiple.irradiance_sizes;
    let x = sky_texel_pair(uv.x, n.x);
    let y = sky_texel_pair(uv.y, n.y);
    let at = vec4<u32>(x.i0 + n.x * y.i0, x.i1 + n.x * y.i0, x.i0 + n.x * y.i1, x.i1 + n.x * y.i1);
    let a = mix(irradiance_in[at.x].rgb, irradiance_in[at.y].rgb, x.f);
    let b = mix(irradiance_in[at.z].rgb, irradiance_in[at.w].rgb, x.f);
    return max(mix(a, b, y.f), vec3<f32>(0.0));
}

// The (r, altitude, μs) that irradiance texel (x, y) stands for (rows even in ρ): twin of
// skylut::multiple::irradiance_texel.
fn irradiance_texel(texel: vec2<u32>) -> vec3<f32> {
    let p = bake_planet();
    let n = multiple.irradiance_sizes;
    let x_mu_s = f32(texel.x) / f32(n.x - 1u);
    let rho = f32(texel.y) / f32(n.y - 1u) * horizon_length(p);
    return vec3<f32>(radius_from_rho(p, rho), height_from_rho(p, rho), p.mu_s_min + x_mu_s * (1.0 - p.mu_s_min));
}

// inscatter_uvwz over `multiple.grid` with the altitude h = r − bottom given exactly: the
// bottom row's ground rays start 1 m up, where f32 cannot hold h inside r (its ulp there is
// 0.5 m) and the ground half of the mapping would be off by half its range
// (mapping.wgsl's inscatter_uvwz_at).
fn multiple_uvwz(r: f32, h: f32, mu: f32, mu_s: f32, nu: f32, hits_ground: bool) -> vec4<f32> {
    return multiple_uvwz_at(bake_planet(), r, h, mu, mu_s, nu, hits_ground, multiple.grid);
}

// A multiple-scattering radiance encoded for the table: radiance / multiple_normalization of
// the ray's optical depth, 0 where the ray has no opacity. Twin of
// skylut::multiple::encode_multiple.
fn encode_multiple(radiance: vec3<f32>, optical_depth: vec3<f32>) -> vec3<f32> {
    let n = multiple_normalization(optical_depth);
    return select(vec3<f32>(0.0), radiance / n, n > vec3<f32>(0.0));
}

// Radiance (phases applied) of the whole ray (r, μ) for a sun at (μs, ν) of the field the
// next order gathers: the single-scattering tables (order 1) or `table_in` (decoded with the
// ray's opacity). Twin of Source::radiance.
fn source_radiance(r: f32, h: f32, mu: f32, mu_s: f32, nu: f32, hits_ground: bool) -> vec3<f32> {
    let p = bake_planet();
    if (MULTIPLE_SOURCE == 0u) {
        let s = sky_inscatter(r, mu, mu_s, nu, hits_ground);
        return s.rayleigh * rayleigh_phase(nu) + s.mie * sky_mie_phase(nu);
    }
    if (mu_s < p.mu_s_min) {
        return vec3<f32>(0.0);
    }
    let r_clamped = clamp(r, p.bottom_radius, p.top_radius);
    let h_clamped = clamp(h, 0.0, p.top_radius - p.bottom_radius);
    let u = multiple_uvwz(r_clamped, h_clamped, mu, mu_s, nu, hits_ground);
    let stored = table_4d_texture(table_in, nu_pair(u.x, multiple.grid.inscatter.x), u);
    return stored * multiple_normalization(sky_whole_ray_optical_depth(r_clamped, h_clamped, mu, hits_ground));
}

// The ground irradiance a bounce reflects at sun zenith cosine mu_s: the direct sun
// (Luts::sun_irradiance at the ground) or `irradiance_in`. Twin of GroundIrradiance::at_ground.
fn ground_irradiance(mu_s: f32) -> vec3<f32> {
    if (MULTIPLE_BOUNCE == 1u) {
        return direct_ground_irradiance(mu_s);
    }
    return irradiance_lookup(0.0, mu_s);
}

// The direct sun's irradiance on the ground at sun zenith cosine mu_s (W m⁻² nm⁻¹): twin of
// Luts::sun_irradiance at the bottom radius.
fn direct_ground_irradiance(mu_s: f32) -> vec3<f32> {
    let a = bake.atmosphere;
    let fraction = sun_disk_visible_fraction(a.bottom_radius, 0.0, mu_s, a.bottom_radius, a.sun_angular_radius);
    return a.solar_irradiance.xyz * sky_sun_transmittance(a.bottom_radius, mu_s) * fraction * max(mu_s, 0.0);
}

// Radiance arriving at radius r (altitude h) from direction `dir` (sun at μs): the source plus, where the
// direction hits the ground and MULTIPLE_BOUNCE ≠ 0, the ground's Lambertian reflection of
// the bounce's irradiance attenuated to r. Twin of incoming.
fn incoming_radiance(r: f32, h: f32, mu_s: f32, dir: Direction) -> vec3<f32> {
    let bottom = bake.atmosphere.bottom_radius;
    let nu = direction_nu(dir, mu_s);
    let hits = ray_hits_ground(r, dir.mu, bottom);
    var l = source_radiance(r, h, dir.mu, mu_s, nu, hits);
    if (hits && MULTIPLE_BOUNCE != 0u) {
        let d = distance_to_bottom(r, dir.mu, bottom);
        let t = exp(-sky_optical_depth_segment(r, dir.mu, d, true));
        let mu_s_ground = sun_mu_along_ray(r, mu_s, nu, d, bottom);
        l = l + t * sky.ground_albedo / MULTIPLE_PI * ground_irradiance(mu_s_ground);
    }
    return l;
}

// A node of a view ray's Gauss–Legendre rule (the pieces of view_ray_nodes over the cuts 0,
// t*, d): its distance and weight. `index` runs over 2·bake.view_nodes nodes; empty pieces
// give weight 0.
struct RayNode {
    t: f32,
    weight: f32,
}

fn view_ray_node(t_low: f32, d: f32, index: u32) -> RayNode {
    let piece = index / bake.view_nodes;
    let rule = bake.gauss_legendre[index % bake.view_nodes];
    var a = 0.0;
    var b = t_low;
    if (piece == 1u) {
        a = t_low;
        b = d;
    }
    let length = b - a;
    var node: RayNode;
    node.t = a + length * rule.x * rule.x;
    if (b <= t_low) {
        node.t = b - length * rule.x * rule.x;
    }
    node.weight = 0.0;
    if (length > 0.0) {
        node.weight = rule.y * 2.0 * length * rule.x;
    }
    return node;
}

// Where a node of the texel's ray is: radius, altitude, view and sun zenith cosines there,
// and the transmittance from the texel's viewer to it (from the optical-depth table, as the
// single-scattering pass reads it). Twin of the body of integrate_along_rays.
struct RayPoint {
    r: f32,
    h: f32,
    mu: f32,
    mu_s: f32,
    transmittance: vec3<f32>,
}

fn ray_point(texel: InscatterTexel, tau_viewer: vec3<f32>, t: f32) -> RayPoint {
    let bottom = bake.atmosphere.bottom_radius;
    var out: RayPoint;
    out.r = max(radius_along_ray(texel.r, texel.mu, t), bottom);
    out.h = max(altitude_along_ray_from(texel.r, texel.h0, texel.mu, t, bottom), 0.0);
    out.mu = clamp((texel.r * texel.mu + t) / out.r, -1.0, 1.0);
    out.mu_s = sun_mu_along_ray(texel.r, texel.mu_s, texel.nu, t, out.r);
    var tau: vec3<f32>;
    if (texel.hits_ground) {
        tau = max(sky_optical_depth_to_top(out.r, -out.mu) - tau_viewer, vec3<f32>(0.0));
    } else {
        tau = max(tau_viewer - sky_optical_depth_to_top(out.r, out.mu), vec3<f32>(0.0));
    }
    out.transmittance = exp(-tau);
    return out;
}

// Optical depth from the texel's viewer to the top along its ray (ground rays: reversed).
fn viewer_optical_depth(texel: InscatterTexel) -> vec3<f32> {
    var mu = texel.mu;
    if (texel.hits_ground) {
        mu = -mu;
    }
    return sky_optical_depth_to_top(texel.r, mu);
}

// The texel of the multiple table at invocation id (the bottom row's ground rays lifted to
// `multiple.ground_row_height`, where the mapping's ground half is not degenerate: Grid::new),
// and its index in the packed table.
fn multiple_texel(id: vec3<u32>) -> InscatterTexel {
    let p = bake_planet();
    let t = multiple_texel_of(p, id, multiple.grid);
    if (id.z == 0u && t.hits_ground) {
        let h = multiple.ground_row_height;
        let rho = sqrt(h * (2.0 * p.bottom_radius + h));
        return multiple_texel_at(p, id, multiple.grid, p.bottom_radius + h, h, rho / inscatter_rho_max(p));
    }
    return t;
}

// Direction k of row `row` of `directions`.
fn direction(row: u32, k: u32) -> Direction {
    return directions[row * multiple.direction_count + k];
}

fn multiple_index(id: vec3<u32>) -> u32 {
    let s = multiple.grid.inscatter;
    return id.x + s.x * s.y * (id.y + s.z * id.z);
}

fn outside_multiple_table(id: vec3<u32>) -> bool {
    let s = multiple.grid.inscatter;
    return id.x >= s.x * s.y || id.y >= s.z || id.z >= s.w;
}

// Node i of the ray of the multiple table's texels of μ row `mu_row` and height row `r_row`,
// from bake_ray_nodes.wgsl's table: the node's distance t, radius r_t, altitude h_t,
// table coordinates u_mu, u_r, its weight × the viewer's transmittance × σ_R and × σ_M, and
// whether it is a node of a non-empty piece.
struct RayNodeData {
    rayleigh: vec3<f32>,
    mie: vec3<f32>,
    t: f32,
    r: f32,
    h: f32,
    u_mu: f32,
    u_r: f32,
    live: bool,
}

// bake_ray_nodes.wgsl's table, read by the order passes and Hillaire's LUT pass (binding 8,
// unused by the other passes): a storage buffer indexed by ray_node_index.
@group(2) @binding(8) var<storage, read> ray_nodes_in: array<vec4<f32>>;

// Index of entry x of the ray of μ row `mu_row` and height row `r_row` in the ray-node table:
// 3·2·view_nodes + 1 entries a ray.
fn ray_node_index(x: u32, mu_row: u32, r_row: u32) -> u32 {
    return x + (6u * bake.view_nodes + 1u) * (mu_row + multiple.grid.inscatter.z * r_row);
}

fn ray_node_data(i: u32, mu_row: u32, r_row: u32) -> RayNodeData {
    let c = ray_nodes_in[ray_node_index(3u * i + 2u, mu_row, r_row)];
    var out: RayNodeData;
    out.u_mu = c.x;
    out.u_r = c.y;
    out.h = c.z;
    out.live = c.w > 0.0;
    if (out.live) {
        let a = ray_nodes_in[ray_node_index(3u * i, mu_row, r_row)];
        let b = ray_nodes_in[ray_node_index(3u * i + 1u, mu_row, r_row)];
        out.rayleigh = a.xyz;
        out.t = a.w;
        out.mie = b.xyz;
        out.r = b.w;
    }
    return out;
}

// The optical depth of the whole ray of μ row `mu_row` and height row `r_row`, from the
// ray-node table.
fn ray_optical_depth(mu_row: u32, r_row: u32) -> vec3<f32> {
    return ray_nodes_in[ray_node_index(6u * bake.view_nodes, mu_row, r_row)].xyz;
}

// The table coordinate over μs of the multiple table (inscatter_uvwz_at's u_mu_s).
fn multiple_u_mu_s(mu_s: f32) -> f32 {
    let p = bake_planet();
    if (SKYLUT_LINEAR_MAPPING) {
        return texel_centre_from_unit(clamp((mu_s - p.mu_s_min) / (1.0 - p.mu_s_min), 0.0, 1.0), multiple.grid.inscatter.y);
    }
    return texel_centre_from_unit(unit_from_mu_s(p, mu_s), multiple.grid.inscatter.y);
}

// The texel of the multiple table at a ray-integral pass's invocation: one 8 × 8 workgroup
// per 64 ν·μs columns of one (μ, r) ray (workgroup (i, μ, r), columns 64·i + local index), so
// that the workgroup reads the same node of `ray_nodes` at once. Dispatched over invocations
// [8·⌈nν·nμs/64⌉, 8·nμ, nr]; x ≥ nν·nμs is outside the table.
fn ray_pass_texel_id(group: vec3<u32>, local: u32) -> vec3<u32> {
    return vec3<u32>(group.x * 64u + local, group.y, group.z);
}

// Altitude (m) of height row j of the Ψ table: even over the atmosphere, kept 1 m inside it.
// Twin of the row radius of psi_ms.
fn psi_row_altitude(j: u32) -> f32 {
    let a = bake.atmosphere;
    return clamp((a.top_radius - a.bottom_radius) * f32(j) / f32(multiple.psi_size - 1u), 1.0, a.top_radius - a.bottom_radius - 1.0);
}
