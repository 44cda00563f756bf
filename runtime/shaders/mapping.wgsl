// The LUT parameterization: the WGSL twin of runtime/src/table/mapping.rs (Bruneton 2017's
// distance-based mapping with texel-centre remap). See docs/FORMAT.md.
// Needs geometry.wgsl and the `Planet` values below.
//
// The inscatter table's parameterization (skylut::mapping::Parameterization) is chosen when
// the pipeline is built, not per pixel: the pipeline-overridable constant below is false for
// the default horizon-aware mapping and true for the linear one (skylut::Luts::wgsl_constants
// gives the value for a baked set). The optical-depth functions ignore it.
override SKYLUT_LINEAR_MAPPING: bool = false;

struct Planet {
    bottom_radius: f32,
    top_radius: f32,
    mu_s_min: f32,
    max_view_height: f32,   // m: the inscatter table's height axis spans [0, max_view_height]
}

// Axis sizes: optical depth (mu, r) and inscatter (nu, mu_s, mu, r).
struct LutSizes {
    optical_depth: vec4<u32>,   // x: mu, y: r
    inscatter: vec4<u32>,       // x: nu, y: mu_s, z: mu, w: r
}

fn horizon_length(p: Planet) -> f32 {
    return sqrt((p.top_radius - p.bottom_radius) * (p.top_radius + p.bottom_radius));
}

fn rho_of(p: Planet, r: f32) -> f32 {
    return sqrt(max((r - p.bottom_radius) * (r + p.bottom_radius), 0.0));
}

fn texel_centre_from_unit(x: f32, n: u32) -> f32 {
    return 0.5 / f32(n) + x * (1.0 - 1.0 / f32(n));
}

// A single texel (n = 1) stands for x = 0.
fn unit_from_texel_centre(u: f32, n: u32) -> f32 {
    if (n <= 1u) {
        return 0.0;
    }
    return (u - 0.5 / f32(n)) / (1.0 - 1.0 / f32(n));
}

// ρ at the top of the inscatter height range: √(h(2R + h)), h = max_view_height.
fn inscatter_rho_max(p: Planet) -> f32 {
    let h = p.max_view_height;
    return sqrt(h * (2.0 * p.bottom_radius + h));
}

// Unit height coordinate of the inscatter table, clamped to [0, 1]: twin of
// Planet::inscatter_unit_r.
fn inscatter_unit_r(p: Planet, r: f32) -> f32 {
    if (SKYLUT_LINEAR_MAPPING) {
        return clamp((r - p.bottom_radius) / p.max_view_height, 0.0, 1.0);
    }
    return clamp(rho_of(p, r) / inscatter_rho_max(p), 0.0, 1.0);
}

// Radius from ρ, computed as bottom + ρ²/(√(ρ² + R²) + R) so small heights keep their digits.
fn radius_from_rho(p: Planet, rho: f32) -> f32 {
    return min(p.bottom_radius + height_from_rho(p, rho), p.top_radius);
}

fn height_from_rho(p: Planet, rho: f32) -> f32 {
    return min(rho * rho / (sqrt(rho * rho + p.bottom_radius * p.bottom_radius) + p.bottom_radius),
               p.top_radius - p.bottom_radius);
}

fn optical_depth_uv(p: Planet, r: f32, mu: f32, sizes: LutSizes) -> vec2<f32> {
    let h = horizon_length(p);
    let rho = rho_of(p, r);
    let d = distance_to_top(r, mu, p.top_radius);
    let d_min = p.top_radius - r;
    let d_max = rho + h;
    var x_mu = 0.0;
    if (d_max > d_min) {
        x_mu = (d - d_min) / (d_max - d_min);
    }
    return vec2<f32>(
        texel_centre_from_unit(clamp(x_mu, 0.0, 1.0), sizes.optical_depth.x),
        texel_centre_from_unit(clamp(rho / h, 0.0, 1.0), sizes.optical_depth.y));
}

// (r, μ) of optical-depth texture coordinates uv.
fn optical_depth_r_mu(p: Planet, uv: vec2<f32>, sizes: LutSizes) -> vec2<f32> {
    let h = horizon_length(p);
    let x_mu = unit_from_texel_centre(uv.x, sizes.optical_depth.x);
    let x_r = unit_from_texel_centre(uv.y, sizes.optical_depth.y);
    let rho = h * x_r;
    let r = radius_from_rho(p, rho);
    let d_min = p.top_radius - r;
    let d_max = rho + h;
    let d = d_min + x_mu * (d_max - d_min);
    var mu = 1.0;
    if (d > 0.0) {
        mu = clamp((h * h - rho * rho - d * d) / (2.0 * r * d), -1.0, 1.0);
    }
    return vec2<f32>(r, mu);
}

// Twin of skylut::mapping::MU_S_WARP.
const MU_S_WARP: f32 = 0.6;

// Twin of skylut::mapping::warp_mu_s_unit.
fn warp_mu_s_unit(x: f32) -> f32 {
    return x + MU_S_WARP * x * (1.0 - x);
}

fn unwarp_mu_s_unit(w: f32) -> f32 {
    let k = MU_S_WARP;
    return 2.0 * w / ((1.0 + k) + sqrt(max((1.0 + k) * (1.0 + k) - 4.0 * k * w, 0.0)));
}

fn unit_from_mu_s(p: Planet, mu_s: f32) -> f32 {
    let h = horizon_length(p);
    let d_min = p.top_radius - p.bottom_radius;
    let d_max = h;
    let d = distance_to_top(p.bottom_radius, mu_s, p.top_radius);
    let a = (d - d_min) / (d_max - d_min);
    let big_d = distance_to_top(p.bottom_radius, p.mu_s_min, p.top_radius);
    let big_a = (big_d - d_min) / (d_max - d_min);
    return warp_mu_s_unit(clamp(max(1.0 - a / big_a, 0.0) / (1.0 + a), 0.0, 1.0));
}

fn mu_s_from_unit(p: Planet, unit: f32) -> f32 {
    let x = unwarp_mu_s_unit(unit);
    let h = horizon_length(p);
    let d_min = p.top_radius - p.bottom_radius;
    let d_max = h;
    let big_d = distance_to_top(p.bottom_radius, p.mu_s_min, p.top_radius);
    let big_a = (big_d - d_min) / (d_max - d_min);
    let a = (big_a - x * big_a) / (1.0 + x * big_a);
    let d = d_min + min(a, big_a) * (d_max - d_min);
    if (d <= 0.0) {
        return 1.0;
    }
    return clamp((h * h - d * d) / (2.0 * p.bottom_radius * d), -1.0, 1.0);
}

// Inscatter coordinates (u_nu, u_mu_s, u_mu, u_r) of (r, μ, μs, ν); ground rays in u_mu < 0.5.
// Linear parameterization: u_mu = (μ + 1)/2 over the whole axis, μs linear over [μs_min, 1].
fn inscatter_uvwz(p: Planet, r: f32, mu: f32, mu_s: f32, nu: f32, hits_ground: bool, sizes: LutSizes) -> vec4<f32> {
    return inscatter_uvwz_at(p, r, r - p.bottom_radius, mu, mu_s, nu, hits_ground, sizes);
}

// inscatter_uvwz with the altitude h = r − bottom given exactly (f32 cannot hold it inside r:
// its spacing there is 0.5 m, a few per cent of ρ for a viewer a few metres up).
fn inscatter_uvwz_at(p: Planet, r: f32, h_in: f32, mu: f32, mu_s: f32, nu: f32, hits_ground: bool, sizes: LutSizes) -> vec4<f32> {
    let h0 = max(h_in, 0.0);
    let rho = sqrt(h0 * (2.0 * p.bottom_radius + h0));
    var x_r = clamp(rho / inscatter_rho_max(p), 0.0, 1.0);
    if (SKYLUT_LINEAR_MAPPING) {
        x_r = clamp(h0 / p.max_view_height, 0.0, 1.0);
    }
    let u_r = texel_centre_from_unit(x_r, sizes.inscatter.w);
    let u_nu = clamp((nu + 1.0) / 2.0, 0.0, 1.0);
    if (SKYLUT_LINEAR_MAPPING) {
        let u_mu_lin = texel_centre_from_unit(clamp((mu + 1.0) / 2.0, 0.0, 1.0), sizes.inscatter.z);
        let x_mu_s = clamp((mu_s - p.mu_s_min) / (1.0 - p.mu_s_min), 0.0, 1.0);
        return vec4<f32>(u_nu, texel_centre_from_unit(x_mu_s, sizes.inscatter.y), u_mu_lin, u_r);
    }
    let h = horizon_length(p);
    let r_mu = r * mu;
    let discriminant = r_mu * r_mu - rho * rho;
    let half_rows = sizes.inscatter.z / 2u;
    var u_mu: f32;
    if (hits_ground) {
        let d = -r_mu - sqrt(max(discriminant, 0.0));
        let d_min = h0;
        let d_max = rho;
        var x = 0.0;
        if (d_max != d_min) {
            x = (d - d_min) / (d_max - d_min);
        }
        u_mu = 0.5 - 0.5 * texel_centre_from_unit(clamp(x, 0.0, 1.0), half_rows);
    } else {
        let d = -r_mu + sqrt(max(discriminant + h * h, 0.0));
        let d_min = p.top_radius - r;
        let d_max = rho + h;
        var x = 0.0;
        if (d_max > d_min) {
            x = (d - d_min) / (d_max - d_min);
        }
        u_mu = 0.5 + 0.5 * texel_centre_from_unit(clamp(x, 0.0, 1.0), half_rows);
    }
    let u_mu_s = texel_centre_from_unit(unit_from_mu_s(p, mu_s), sizes.inscatter.y);
    return vec4<f32>(u_nu, u_mu_s, u_mu, u_r);
}

struct InscatterTexel {
    r: f32,
    h0: f32,           // r − bottom, exact (f32 cannot hold it inside r)
    mu: f32,
    mu_s: f32,
    nu: f32,
    hits_ground: bool,
    ray_length: f32,   // m, to the ground or the top: see InscatterTexel::ray_length in Rust
}

// What texel (x, y, z) of the inscatter table stands for; ν = μ·μs when there is one ν slice.
fn inscatter_texel(p: Planet, texel: vec3<u32>, sizes: LutSizes) -> InscatterTexel {
    let u_r = (f32(texel.z) + 0.5) / f32(sizes.inscatter.w);
    let x_r = unit_from_texel_centre(u_r, sizes.inscatter.w);
    var r: f32;
    var h0: f32;
    if (SKYLUT_LINEAR_MAPPING) {
        h0 = p.max_view_height * x_r;
        r = min(p.bottom_radius + h0, p.top_radius);
    } else {
        let rho = inscatter_rho_max(p) * x_r;
        r = radius_from_rho(p, rho);
        h0 = height_from_rho(p, rho);
    }
    return inscatter_texel_at(p, texel, sizes, r, h0, x_r);
}

// inscatter_texel with the texel's radius given as r, its altitude h0 (exact) and its unit
// height coordinate x_r: the multiple-scattering bake evaluates the ground rays of the bottom
// row slightly above the ground. Twin of skylut::mapping::inscatter_texel_at.
fn inscatter_texel_at(p: Planet, texel: vec3<u32>, sizes: LutSizes, r_in: f32, h0_in: f32, x_r: f32) -> InscatterTexel {
    let h = horizon_length(p);
    let nu_index = texel.x / sizes.inscatter.y;
    let mu_s_index = texel.x % sizes.inscatter.y;
    let u_mu_s = (f32(mu_s_index) + 0.5) / f32(sizes.inscatter.y);
    let u_mu = (f32(texel.y) + 0.5) / f32(sizes.inscatter.z);
    var out: InscatterTexel;
    var sin_view: f32;
    out.r = r_in;
    out.h0 = h0_in;
    if (SKYLUT_LINEAR_MAPPING) {
        // Height linear over [0, max_view_height]; μ = 2x − 1 (1 − μ² = 4x(1 − x)); the ray's
        // own μ decides ground or sky; μs linear over [μs_min, 1].
        let x = unit_from_texel_centre(u_mu, sizes.inscatter.z);
        out.mu = 2.0 * x - 1.0;
        sin_view = 2.0 * sqrt(max(x * (1.0 - x), 0.0));
        out.hits_ground = ray_hits_ground(out.r, out.mu, p.bottom_radius);
        if (out.hits_ground) {
            out.ray_length = distance_to_bottom(out.r, out.mu, p.bottom_radius);
        } else {
            out.ray_length = distance_to_top(out.r, out.mu, p.top_radius);
        }
        out.mu_s = p.mu_s_min + unit_from_texel_centre(u_mu_s, sizes.inscatter.y) * (1.0 - p.mu_s_min);
    } else {
        let rho = inscatter_rho_max(p) * x_r;
        let r = out.r;
        let half_rows = sizes.inscatter.z / 2u;
        // μ through 1 ± μ, exact near straight down/up (see mapping.rs).
        let h0 = out.h0;
        if (u_mu < 0.5) {
            let d_min = h0;
            let d_max = rho;
            let d = d_min + (d_max - d_min) * clamp(unit_from_texel_centre(1.0 - 2.0 * u_mu, half_rows), 0.0, 1.0);
            var one_plus_mu = 0.0;
            if (d > 0.0) {
                one_plus_mu = clamp((d - d_min) * (2.0 * p.bottom_radius + h0 - d) / (2.0 * r * d), 0.0, 2.0);
            }
            out.mu = one_plus_mu - 1.0;
            sin_view = sqrt(one_plus_mu * (2.0 - one_plus_mu));
            out.hits_ground = true;
            out.ray_length = d;
        } else {
            let d_min = p.top_radius - r;
            let d_max = rho + h;
            let d = d_min + (d_max - d_min) * clamp(unit_from_texel_centre(2.0 * u_mu - 1.0, half_rows), 0.0, 1.0);
            var one_minus_mu = 0.0;
            if (d > 0.0) {
                one_minus_mu = clamp((d - d_min) * (r + d + p.top_radius) / (2.0 * r * d), 0.0, 2.0);
            }
            out.mu = 1.0 - one_minus_mu;
            sin_view = sqrt(one_minus_mu * (2.0 - one_minus_mu));
            out.hits_ground = false;
            out.ray_length = d;
        }
        out.mu_s = mu_s_from_unit(p, unit_from_texel_centre(u_mu_s, sizes.inscatter.y));
    }
    let spread = sin_view * sqrt(max(1.0 - out.mu_s * out.mu_s, 0.0));
    if (sizes.inscatter.x == 1u) {
        out.nu = out.mu * out.mu_s;
    } else {
        let u_nu = f32(nu_index) / f32(sizes.inscatter.x - 1u);
        out.nu = clamp(2.0 * u_nu - 1.0, out.mu * out.mu_s - spread, out.mu * out.mu_s + spread);
    }
    return out;
}

// Unit coordinate of a ground ray of length d in the multiple-scattering table's ground half
// (d_min = r − bottom, d_max = ρ): the mean of the linear and the logarithmic coordinates; 0
// where the half is degenerate. Twin of skylut::mapping::multiple_ground_unit.
fn multiple_ground_unit(d: f32, d_min: f32, d_max: f32) -> f32 {
    if (!(d_min > 0.0 && d_max > d_min)) {
        return 0.0;
    }
    let linear = clamp((d - d_min) / (d_max - d_min), 0.0, 1.0);
    let log_unit = clamp(log(max(d, d_min) / d_min) / log(d_max / d_min), 0.0, 1.0);
    return 0.5 * (linear + log_unit);
}

// The ground ray length whose multiple_ground_unit is x, by bisection over s = ln(d/d_min).
// Twin of skylut::mapping::multiple_ground_distance.
const MULTIPLE_GROUND_BISECTIONS: u32 = 40u;
fn multiple_ground_distance(x_in: f32, d_min: f32, d_max: f32) -> f32 {
    if (!(d_min > 0.0 && d_max > d_min)) {
        return d_min + x_in * (d_max - d_min);
    }
    let x = clamp(x_in, 0.0, 1.0);
    let l = log(d_max / d_min);
    var lo = 0.0;
    var hi = l;
    for (var i = 0u; i < MULTIPLE_GROUND_BISECTIONS; i = i + 1u) {
        let mid = 0.5 * (lo + hi);
        let unit = 0.5 * (min(d_min * (exp(mid) - 1.0) / (d_max - d_min), 1.0) + mid / l);
        if (unit < x) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return clamp(d_min * exp(0.5 * (lo + hi)), d_min, d_max);
}

// inscatter_uvwz_at of the multiple-scattering table: horizon-aware ground rays spaced by
// multiple_ground_unit, the ray's length d = ρ²/(−rμ + √D) (no cancellation a few metres up).
// Twin of skylut::mapping::multiple_uvwz.
fn multiple_uvwz_at(p: Planet, r: f32, h_in: f32, mu: f32, mu_s: f32, nu: f32, hits_ground: bool, sizes: LutSizes) -> vec4<f32> {
    var u = inscatter_uvwz_at(p, r, h_in, mu, mu_s, nu, hits_ground, sizes);
    if (SKYLUT_LINEAR_MAPPING || !hits_ground) {
        return u;
    }
    let h0 = max(h_in, 0.0);
    let rho2 = h0 * (2.0 * p.bottom_radius + h0);
    let r_mu = r * mu;
    let denominator = -r_mu + sqrt(max(r_mu * r_mu - rho2, 0.0));
    var d = 0.0;
    if (denominator > 0.0) {
        d = rho2 / denominator;
    }
    let x = multiple_ground_unit(d, h0, sqrt(rho2));
    u.z = 0.5 - 0.5 * texel_centre_from_unit(x, sizes.inscatter.z / 2u);
    return u;
}

// inscatter_texel_at of the multiple-scattering table, whose horizon-aware ground rows are
// spaced by multiple_ground_unit. Twin of skylut::mapping::multiple_texel_at.
fn multiple_texel_at(p: Planet, texel: vec3<u32>, sizes: LutSizes, r_in: f32, h0_in: f32, x_r: f32) -> InscatterTexel {
    var out = inscatter_texel_at(p, texel, sizes, r_in, h0_in, x_r);
    let u_mu = (f32(texel.y) + 0.5) / f32(sizes.inscatter.z);
    if (SKYLUT_LINEAR_MAPPING || u_mu >= 0.5) {
        return out;
    }
    let rho = inscatter_rho_max(p) * x_r;
    let h0 = out.h0;
    let d_min = h0;
    let d = multiple_ground_distance(clamp(unit_from_texel_centre(1.0 - 2.0 * u_mu, sizes.inscatter.z / 2u), 0.0, 1.0), d_min, rho);
    var one_plus_mu = 0.0;
    if (d > 0.0) {
        one_plus_mu = clamp((d - d_min) * (2.0 * p.bottom_radius + h0 - d) / (2.0 * out.r * d), 0.0, 2.0);
    }
    out.mu = one_plus_mu - 1.0;
    let sin_view = sqrt(one_plus_mu * (2.0 - one_plus_mu));
    out.ray_length = d;
    let spread = sin_view * sqrt(max(1.0 - out.mu_s * out.mu_s, 0.0));
    if (sizes.inscatter.x == 1u) {
        out.nu = out.mu * out.mu_s;
    } else {
        let u_nu = f32(texel.x / sizes.inscatter.y) / f32(sizes.inscatter.x - 1u);
        out.nu = clamp(2.0 * u_nu - 1.0, out.mu * out.mu_s - spread, out.mu * out.mu_s + spread);
    }
    return out;
}

// multiple_texel_at at the texel's own height row (inscatter_texel's).
fn multiple_texel_of(p: Planet, texel: vec3<u32>, sizes: LutSizes) -> InscatterTexel {
    let t = inscatter_texel(p, texel, sizes);
    let x_r = unit_from_texel_centre((f32(texel.z) + 0.5) / f32(sizes.inscatter.w), sizes.inscatter.w);
    return multiple_texel_at(p, texel, sizes, t.r, t.h0, x_r);
}

// Twin of skylut::mapping::model_scale_height: at least (top − bottom)/50, so the model
// density never underflows.
const MODEL_MAX_SCALE_HEIGHTS: f32 = 50.0;
fn model_scale_height(p: Planet, scale_height: f32) -> f32 {
    return max(scale_height, (p.top_radius - p.bottom_radius) / MODEL_MAX_SCALE_HEIGHTS);
}

