// A study, not the runtime: our own re-implementation of the first scattering order of
// Bruneton's "Precomputed Atmospheric Scattering: a New Implementation" (2017,
// ebruneton/precomputed_atmospheric_scattering, atmosphere/functions.glsl), to time and
// measure against this repo's bake (baker/src/study/bruneton.rs is the Rust twin: its CPU
// lookup of these tables). Appended to runtime/shaders/atmosphere.wgsl (`Atmosphere`,
// `profile_density`). Units: metres, m⁻¹, W m⁻² nm⁻¹.
//
// His table sizes and quadratures (constants.h, functions.glsl): transmittance 256 × 64
// texels, 500 trapezoid intervals per profile along each ray to the top; single scattering
// 8 ν × 32 μs × 128 μ × 32 r texels (packed 256 × 128 × 32), 50 trapezoid intervals per view
// ray, the view ray's and the sun's transmittance read from the transmittance table.
// Differences from his code: compute passes instead of fragment shaders, and the transmittance
// table's bilinear filtering, which his code leaves to the texture unit on an RGBA32F texture:
// here either four `textureLoad`s of the rgba32float table and two lerps (the default, exact,
// as this repo's bake reads its tables; rgba32float is not filterable in core WebGPU), or,
// with the override `BRUNETON_SAMPLED`, `textureSampleLevel` of an rgba16float copy through a
// linear sampler (the texture unit's path, at half precision: for timing his method's cost).

const TRANSMITTANCE_WIDTH: u32 = 256u;   // μ
const TRANSMITTANCE_HEIGHT: u32 = 64u;   // r
const SCATTERING_NU: u32 = 8u;
const SCATTERING_MU_S: u32 = 32u;
const SCATTERING_MU: u32 = 128u;
const SCATTERING_R: u32 = 32u;
const TRANSMITTANCE_INTERVALS: i32 = 500;
const SCATTERING_INTERVALS: i32 = 50;

// Whether pass 2 samples the rgba16float copy of the transmittance through the sampler.
override BRUNETON_SAMPLED: bool = false;

@group(0) @binding(0) var<uniform> atmosphere: Atmosphere;
// Pass 1's outputs: the table and its half-float copy.
@group(0) @binding(1) var transmittance_out: texture_storage_2d<rgba32float, write>;
@group(0) @binding(5) var transmittance_half_out: texture_storage_2d<rgba16float, write>;
// Pass 2's inputs and outputs.
@group(0) @binding(2) var transmittance_table: texture_2d<f32>;
@group(0) @binding(6) var transmittance_half: texture_2d<f32>;
@group(0) @binding(7) var transmittance_sampler: sampler;
@group(0) @binding(3) var rayleigh_out: texture_storage_3d<rgba32float, write>;
@group(0) @binding(4) var mie_out: texture_storage_3d<rgba32float, write>;

fn b_clamp_cosine(mu: f32) -> f32 {
    return clamp(mu, -1.0, 1.0);
}

fn b_clamp_radius(r: f32) -> f32 {
    return clamp(r, atmosphere.bottom_radius, atmosphere.top_radius);
}

fn b_safe_sqrt(a: f32) -> f32 {
    return sqrt(max(a, 0.0));
}

// Distance (m) from radius r along view cosine μ to the top of the atmosphere.
fn b_distance_to_top(r: f32, mu: f32) -> f32 {
    let discriminant = r * r * (mu * mu - 1.0) + atmosphere.top_radius * atmosphere.top_radius;
    return max(-r * mu + b_safe_sqrt(discriminant), 0.0);
}

// Distance (m) from radius r along view cosine μ to the ground (meaningful when the ray hits it).
fn b_distance_to_bottom(r: f32, mu: f32) -> f32 {
    let discriminant = r * r * (mu * mu - 1.0) + atmosphere.bottom_radius * atmosphere.bottom_radius;
    return max(-r * mu - b_safe_sqrt(discriminant), 0.0);
}

fn b_ray_hits_ground(r: f32, mu: f32) -> bool {
    return mu < 0.0 && r * r * (mu * mu - 1.0) + atmosphere.bottom_radius * atmosphere.bottom_radius >= 0.0;
}

// ∫ density ds (m) of one profile along the ray (r, μ) to the top: trapezoid rule.
fn b_optical_length_to_top(profile: DensityProfile, r: f32, mu: f32) -> f32 {
    let dx = b_distance_to_top(r, mu) / f32(TRANSMITTANCE_INTERVALS);
    var sum = 0.0;
    for (var i = 0; i <= TRANSMITTANCE_INTERVALS; i++) {
        let d = f32(i) * dx;
        let r_i = sqrt(d * d + 2.0 * r * mu * d + r * r);
        let y = profile_density(profile, r_i - atmosphere.bottom_radius);
        let weight = select(1.0, 0.5, i == 0 || i == TRANSMITTANCE_INTERVALS);
        sum += y * weight * dx;
    }
    return sum;
}

// Transmittance (dimensionless) of the ray (r, μ) to the top, integrated (one loop per profile).
fn b_transmittance_to_top_integrated(r: f32, mu: f32) -> vec3<f32> {
    return exp(-(atmosphere.rayleigh_scattering.xyz * b_optical_length_to_top(atmosphere.rayleigh_density, r, mu)
        + atmosphere.mie_extinction.xyz * b_optical_length_to_top(atmosphere.mie_density, r, mu)
        + atmosphere.absorption_extinction.xyz * b_optical_length_to_top(atmosphere.absorption_density, r, mu)));
}

// [0, 1] → texture coordinate of a table of `size` texels (texel centres at the ends).
fn b_texture_coord(x: f32, size: u32) -> f32 {
    return 0.5 / f32(size) + x * (1.0 - 1.0 / f32(size));
}

fn b_unit_range(u: f32, size: u32) -> f32 {
    return (u - 0.5 / f32(size)) / (1.0 - 1.0 / f32(size));
}

// Distance (m) from the ground to the top along the horizon: √(top² − bottom²).
fn b_horizon_length() -> f32 {
    return sqrt(atmosphere.top_radius * atmosphere.top_radius - atmosphere.bottom_radius * atmosphere.bottom_radius);
}

// His transmittance mapping: x_μ from the distance to the top between its bounds, x_r = ρ/H.
fn b_transmittance_uv(r: f32, mu: f32) -> vec2<f32> {
    let h = b_horizon_length();
    let rho = b_safe_sqrt(r * r - atmosphere.bottom_radius * atmosphere.bottom_radius);
    let d = b_distance_to_top(r, mu);
    let d_min = atmosphere.top_radius - r;
    let d_max = rho + h;
    return vec2<f32>(b_texture_coord((d - d_min) / (d_max - d_min), TRANSMITTANCE_WIDTH), b_texture_coord(rho / h, TRANSMITTANCE_HEIGHT));
}

// (r m, μ) of a transmittance texture coordinate: the inverse of `b_transmittance_uv`.
fn b_transmittance_r_mu(uv: vec2<f32>) -> vec2<f32> {
    let x_mu = b_unit_range(uv.x, TRANSMITTANCE_WIDTH);
    let x_r = b_unit_range(uv.y, TRANSMITTANCE_HEIGHT);
    let h = b_horizon_length();
    let rho = h * x_r;
    let r = sqrt(rho * rho + atmosphere.bottom_radius * atmosphere.bottom_radius);
    let d_min = atmosphere.top_radius - r;
    let d_max = rho + h;
    let d = d_min + x_mu * (d_max - d_min);
    var mu = 1.0;
    if (d != 0.0) {
        mu = (h * h - rho * rho - d * d) / (2.0 * r * d);
    }
    return vec2<f32>(r, b_clamp_cosine(mu));
}

// Bilinear, clamp-to-edge read of the transmittance table at texture coordinate uv.
fn b_transmittance_filtered(uv: vec2<f32>) -> vec3<f32> {
    if (BRUNETON_SAMPLED) {
        return textureSampleLevel(transmittance_half, transmittance_sampler, uv, 0.0).xyz;
    }
    let size = vec2<f32>(f32(TRANSMITTANCE_WIDTH), f32(TRANSMITTANCE_HEIGHT));
    let p = uv * size - 0.5;
    let base = floor(p);
    let f = p - base;
    let top = vec2<i32>(i32(TRANSMITTANCE_WIDTH) - 1, i32(TRANSMITTANCE_HEIGHT) - 1);
    let i0 = clamp(vec2<i32>(base), vec2<i32>(0), top);
    let i1 = clamp(vec2<i32>(base) + 1, vec2<i32>(0), top);
    let t00 = textureLoad(transmittance_table, vec2<i32>(i0.x, i0.y), 0).xyz;
    let t10 = textureLoad(transmittance_table, vec2<i32>(i1.x, i0.y), 0).xyz;
    let t01 = textureLoad(transmittance_table, vec2<i32>(i0.x, i1.y), 0).xyz;
    let t11 = textureLoad(transmittance_table, vec2<i32>(i1.x, i1.y), 0).xyz;
    return mix(mix(t00, t10, f.x), mix(t01, t11, f.x), f.y);
}

// Transmittance of the ray (r, μ) to the top, from the table.
fn b_transmittance_to_top(r: f32, mu: f32) -> vec3<f32> {
    return b_transmittance_filtered(b_transmittance_uv(r, mu));
}

// Transmittance between the point at radius r and the point d m along μ, from the table: a
// ratio of two rays to the top (reversed when the ray hits the ground), at most 1.
fn b_transmittance(r: f32, mu: f32, d: f32, hits_ground: bool) -> vec3<f32> {
    let r_d = b_clamp_radius(sqrt(d * d + 2.0 * r * mu * d + r * r));
    let mu_d = b_clamp_cosine((r * mu + d) / r_d);
    if (hits_ground) {
        return min(b_transmittance_to_top(r_d, -mu_d) / b_transmittance_to_top(r, -mu), vec3<f32>(1.0));
    }
    return min(b_transmittance_to_top(r, mu) / b_transmittance_to_top(r_d, mu_d), vec3<f32>(1.0));
}

// Transmittance to the sun at sun cosine μs from radius r, times the visible fraction of the
// sun disc above the horizon (his smoothstep over the disc's angular radius).
fn b_transmittance_to_sun(r: f32, mu_s: f32) -> vec3<f32> {
    let sin_horizon = atmosphere.bottom_radius / r;
    let cos_horizon = -sqrt(max(1.0 - sin_horizon * sin_horizon, 0.0));
    let half_disc = sin_horizon * atmosphere.sun_angular_radius;
    return b_transmittance_to_top(r, mu_s) * smoothstep(-half_disc, half_disc, mu_s - cos_horizon);
}

// Single Rayleigh and Mie scattering (W m⁻² nm⁻¹, phase functions not applied) along the ray
// (r, μ) to the ground or the top, sun at μs, view–sun cosine ν: trapezoid rule.
fn b_single_scattering(r: f32, mu: f32, mu_s: f32, nu: f32, hits_ground: bool) -> array<vec3<f32>, 2> {
    var ray_length = b_distance_to_top(r, mu);
    if (hits_ground) {
        ray_length = b_distance_to_bottom(r, mu);
    }
    let dx = ray_length / f32(SCATTERING_INTERVALS);
    var rayleigh_sum = vec3<f32>(0.0);
    var mie_sum = vec3<f32>(0.0);
    for (var i = 0; i <= SCATTERING_INTERVALS; i++) {
        let d = f32(i) * dx;
        let r_d = b_clamp_radius(sqrt(d * d + 2.0 * r * mu * d + r * r));
        let mu_s_d = b_clamp_cosine((r * mu_s + d * nu) / r_d);
        let t = b_transmittance(r, mu, d, hits_ground) * b_transmittance_to_sun(r_d, mu_s_d);
        let h = r_d - atmosphere.bottom_radius;
        let weight = select(1.0, 0.5, i == 0 || i == SCATTERING_INTERVALS);
        rayleigh_sum += t * profile_density(atmosphere.rayleigh_density, h) * weight;
        mie_sum += t * profile_density(atmosphere.mie_density, h) * weight;
    }
    let sun = atmosphere.solar_irradiance.xyz * dx;
    return array<vec3<f32>, 2>(rayleigh_sum * sun * atmosphere.rayleigh_scattering.xyz, mie_sum * sun * atmosphere.mie_scattering.xyz);
}

// (r m, μ, μs, ν, hits ground as 0/1) of a 4D scattering coordinate (u_ν, u_μs, u_μ, u_r):
// his GetRMuMuSNuFromScatteringTextureUvwz.
struct BrunetonTexel {
    r: f32,
    mu: f32,
    mu_s: f32,
    nu: f32,
    hits_ground: bool,
}

fn b_scattering_texel(uvwz: vec4<f32>) -> BrunetonTexel {
    var t: BrunetonTexel;
    let h = b_horizon_length();
    let rho = h * b_unit_range(uvwz.w, SCATTERING_R);
    t.r = sqrt(rho * rho + atmosphere.bottom_radius * atmosphere.bottom_radius);
    if (uvwz.z < 0.5) {
        // Rays to the ground: distance between r − bottom (straight down) and ρ (tangent).
        let d_min = t.r - atmosphere.bottom_radius;
        let d_max = rho;
        let d = d_min + (d_max - d_min) * b_unit_range(1.0 - 2.0 * uvwz.z, SCATTERING_MU / 2u);
        t.mu = -1.0;
        if (d != 0.0) {
            t.mu = b_clamp_cosine(-(rho * rho + d * d) / (2.0 * t.r * d));
        }
        t.hits_ground = true;
    } else {
        let d_min = atmosphere.top_radius - t.r;
        let d_max = rho + h;
        let d = d_min + (d_max - d_min) * b_unit_range(2.0 * uvwz.z - 1.0, SCATTERING_MU / 2u);
        t.mu = 1.0;
        if (d != 0.0) {
            t.mu = b_clamp_cosine((h * h - rho * rho - d * d) / (2.0 * t.r * d));
        }
        t.hits_ground = false;
    }
    let x_mu_s = b_unit_range(uvwz.y, SCATTERING_MU_S);
    let d_min = atmosphere.top_radius - atmosphere.bottom_radius;
    let d_max = h;
    let big_d = b_distance_to_top(atmosphere.bottom_radius, atmosphere.mu_s_min);
    let big_a = (big_d - d_min) / (d_max - d_min);
    let a = (big_a - x_mu_s * big_a) / (1.0 + x_mu_s * big_a);
    let d = d_min + min(a, big_a) * (d_max - d_min);
    t.mu_s = 1.0;
    if (d != 0.0) {
        t.mu_s = b_clamp_cosine((h * h - d * d) / (2.0 * atmosphere.bottom_radius * d));
    }
    t.nu = b_clamp_cosine(uvwz.x * 2.0 - 1.0);
    return t;
}

// Pass 1: the transmittance table, one texel per invocation.
@compute @workgroup_size(8, 8, 1)
fn bruneton_transmittance(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= TRANSMITTANCE_WIDTH || id.y >= TRANSMITTANCE_HEIGHT) {
        return;
    }
    let uv = (vec2<f32>(id.xy) + 0.5) / vec2<f32>(f32(TRANSMITTANCE_WIDTH), f32(TRANSMITTANCE_HEIGHT));
    let r_mu = b_transmittance_r_mu(uv);
    let t = vec4<f32>(b_transmittance_to_top_integrated(r_mu.x, r_mu.y), 1.0);
    textureStore(transmittance_out, vec2<i32>(id.xy), t);
    textureStore(transmittance_half_out, vec2<i32>(id.xy), t);
}

// Pass 2: the single Rayleigh and Mie tables, one texel per invocation: x = ν slice × 32 + μs,
// y = μ, z = r, ν clamped to what (μ, μs) allow, as his ComputeSingleScatteringTexture does.
@compute @workgroup_size(8, 8, 1)
fn bruneton_single_scattering(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= SCATTERING_NU * SCATTERING_MU_S || id.y >= SCATTERING_MU || id.z >= SCATTERING_R) {
        return;
    }
    let frag = vec3<f32>(id) + 0.5;
    let nu_slice = floor(frag.x / f32(SCATTERING_MU_S));
    let mu_s_coord = frag.x - nu_slice * f32(SCATTERING_MU_S);
    let uvwz = vec4<f32>(nu_slice, mu_s_coord, frag.y, frag.z)
        / vec4<f32>(f32(SCATTERING_NU - 1u), f32(SCATTERING_MU_S), f32(SCATTERING_MU), f32(SCATTERING_R));
    let t = b_scattering_texel(uvwz);
    let spread = sqrt((1.0 - t.mu * t.mu) * (1.0 - t.mu_s * t.mu_s));
    let nu = clamp(t.nu, t.mu * t.mu_s - spread, t.mu * t.mu_s + spread);
    let s = b_single_scattering(t.r, t.mu, t.mu_s, nu, t.hits_ground);
    textureStore(rayleigh_out, vec3<i32>(id), vec4<f32>(s[0], 1.0));
    textureStore(mie_out, vec3<i32>(id), vec4<f32>(s[1], 1.0));
}
