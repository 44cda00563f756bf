// skylut's user-facing WGSL library: sky radiance, transmittance and sunlight from the baked
// tables, the GPU twin of the CPU API (runtime/src/table/lut.rs `Luts`, runtime/src/sample/sky.rs `Sky`,
// runtime/src/model/phase.rs).
//
// It needs enums.wgsl, geometry.wgsl, mapping.wgsl, sun_disk.wgsl, normalization.wgsl (whose
// sun-attenuated model reads this file's optical-depth lookup) and optical_depth_texture.wgsl
// (binding 1); WGSL lets the files come in any order. `skylut::render::SKY_WGSL` is the
// concatenation (`skylut::shaders::compose(&["sky.wgsl"])`), ready to prepend to your shader.
//
// ## Bind group (group 0; copy these declarations' numbers if you need another group)
//
// | binding | WGSL | content |
// |---|---|---|
// | 0 | `var<uniform> sky: SkyUniforms` | below; `skylut::render::SkyUniforms::new(&luts)` fills it |
// | 1 | `texture_2d<f32>` | optical depth: rgba32float, RGB τ to the top, A the Rayleigh column (m); `optical_depth_mu × optical_depth_r` (declared in optical_depth_texture.wgsl; the bake passes bind a storage buffer of the same texels instead, optical_depth_buffer.wgsl) |
// | 2 | `texture_3d<f32>` | Rayleigh inscatter, phase-free, **unscaled** (W m⁻² nm⁻¹ / N): rgba32float or rgba16float, `(nu·mu_s) × mu × r` |
// | 3 | `texture_3d<f32>` | Mie inscatter, the same layout (any 1-texel texture when `SKYLUT_HAS_MIE` is false) |
// | 10 | `texture_3d<f32>` | multiple scattering (orders ≥ 2), radiance RGB, phase included, unscaled: `(nu·mu_s) × mu × r` of `multiple_sizes` (any 1-texel texture when `SKYLUT_HAS_MULTIPLE` is false) |
// | 11 | `texture_2d<f32>` | sky irradiance on a horizontal surface, RGB: `mu_s × r` of `irradiance_sizes` (likewise) |
//
// Bindings 4–9 are left to the passes' own data (skylut's sky, aerial and sky-view passes use them).
//
// Visibility: whichever stages call these functions. No sampler is bound.
//
// ## Pipeline-overridable constants: only the paths the baked set supports
//
// `SKYLUT_HAS_MIE` (below) and `SKYLUT_LINEAR_MAPPING` (mapping.wgsl) select the shader paths
// when the pipeline is built: build it with `skylut::Luts::wgsl_constants()` as the
// stage's `PipelineCompilationOptions::constants`. A set baked with Mie disabled has no Mie
// table: with `SKYLUT_HAS_MIE = false` the Mie texture is never read (bind a 1-texel dummy)
// and Mie inscatter is 0. The defaults (true, false) suit the default tables.
override SKYLUT_HAS_MIE: bool = true;
// `SKYLUT_HAS_MULTIPLE`: the set has multiple-scattering tables (bindings 10, 11); false: they
// are never read and the multiple scattering is 0.
override SKYLUT_HAS_MULTIPLE: bool = true;
//
// ## Filtering: always manual
//
// Every lookup is filtered in the shader with `textureLoad` — in the 2D table linear in μ and
// quadratic over the three nearest r rows, in the 3D table trilinear within each of the two
// nearest ν slices then linear between them,
// with the texel pairs clamped to the edge texel centres exactly like `texel_pair` in
// runtime/src/table/lut.rs. So no sampler and no `FLOAT32_FILTERABLE` feature is needed (rgba32float
// textures are not filterable without it), hardware filtering's 8-bit weights never cost
// accuracy, the ν blend never bleeds across slices, and GPU and CPU results agree to f32
// rounding. There is no hardware-filtered path to fall back from: skylut always filters
// manually, on every adapter.
//
// Units: metres, radiance W m⁻² sr⁻¹ nm⁻¹, irradiance W m⁻² nm⁻¹, RGB at 680/550/440 nm.
// Directions are in the viewer's local frame with z up (east-north-up) and need not be
// normalized.

struct SkyUniforms {
    planet: Planet,                    // bottom, top radius (m), mu_s_min, inscatter max view height (m)
    sizes: LutSizes,
    rayleigh_scattering: vec3<f32>,    // β_R at the ground (m⁻¹)
    reference_column: f32,             // Luts::reference_column() (m)
    solar_irradiance: vec3<f32>,       // E_sun at the top (W m⁻² nm⁻¹)
    sun_angular_radius: f32,           // rad
    ground_albedo: vec3<f32>,
    mie_g: f32,
    mie_phase_model: u32,              // 0 = Henyey–Greenstein, 1 = Cornette–Shanks
    sun_attenuation: u32,              // 1 if the tables attenuate sunlight before scattering
    _pad0: u32,
    _pad1: u32,
    multiple_sizes: vec4<u32>,         // the multiple-scattering table's nu, mu_s, mu, r
    irradiance_sizes: vec4<u32>,       // the sky-irradiance table's mu_s, r
    mie_extinction: vec4<f32>,         // β_M extinction (m⁻¹; 0 without Mie), w: vertical Mie column c_M (m)
}

@group(0) @binding(0) var<uniform> sky: SkyUniforms;
// Binding 1, the optical-depth table: optical_depth_texture.wgsl (or, in the bake passes,
// optical_depth_buffer.wgsl), read through sky_optical_depth_texel.
@group(0) @binding(2) var sky_rayleigh_lut: texture_3d<f32>;
@group(0) @binding(3) var sky_mie_lut: texture_3d<f32>;
@group(0) @binding(10) var sky_multiple_lut: texture_3d<f32>;
@group(0) @binding(11) var sky_irradiance_lut: texture_2d<f32>;

const SKY_PI: f32 = 3.14159265358979;

// The normalization model of these tables (normalization.wgsl).
fn sky_normalization_model() -> NormalizationModel {
    return NormalizationModel(sky.reference_column, sky.mie_extinction.w, sky.sun_angular_radius, f32(sky.sun_attenuation),
                              sky.rayleigh_scattering, sky.mie_extinction.xyz);
}

// ---------------------------------------------------------------- phase functions (sr⁻¹)

fn rayleigh_phase(nu: f32) -> f32 {
    return 3.0 / (16.0 * SKY_PI) * (1.0 + nu * nu);
}

fn henyey_greenstein_phase(g: f32, nu: f32) -> f32 {
    let denominator = max(1.0 + g * g - 2.0 * g * nu, 1e-12);
    return (1.0 - g * g) / (4.0 * SKY_PI * denominator * sqrt(denominator));
}

fn cornette_shanks_phase(g: f32, nu: f32) -> f32 {
    let k = 3.0 / (8.0 * SKY_PI) * (1.0 - g * g) / (2.0 + g * g);
    let denominator = max(1.0 + g * g - 2.0 * g * nu, 1e-12);
    return k * (1.0 + nu * nu) / (denominator * sqrt(denominator));
}

fn sky_mie_phase(nu: f32) -> f32 {
    if (sky.mie_phase_model == MIE_PHASE_CORNETTE_SHANKS) {
        return cornette_shanks_phase(sky.mie_g, nu);
    }
    return henyey_greenstein_phase(sky.mie_g, nu);
}

// ---------------------------------------------------------------- manual filtering

// The two texels a linear filter blends at coordinate u over n texels and the second's weight,
// clamped to the edge texel centres: twin of texel_pair in runtime/src/table/lut.rs.
struct TexelPair {
    i0: u32,
    i1: u32,
    f: f32,
}

fn sky_texel_pair(u: f32, n: u32) -> TexelPair {
    let x = clamp(u * f32(n) - 0.5, 0.0, f32(n - 1u));
    var out: TexelPair;
    out.i0 = min(u32(floor(x)), max(n, 2u) - 2u);
    out.i1 = min(out.i0 + 1u, n - 1u);
    out.f = 0.0;
    if (out.i1 != out.i0) {
        out.f = x - f32(out.i0);
    }
    return out;
}

// Optical depth (RGB) and Rayleigh column (A) to the top for the ray (r, μ), which must not
// hit the ground; linear over the two nearest μ columns, quadratic (Lagrange) over the three
// nearest r rows (rows are even in ρ = √(r² − R²), τ is ~linear in h ≈ ρ²/2R), linear in r for
// tables under 3 rows; clamped at ≥ 0. Twin of Luts::optical_depth_to_top /
// rayleigh_column_to_top (Luts::optical_depth_texels).
fn sky_optical_depth_and_column(r_in: f32, mu: f32) -> vec4<f32> {
    let p = sky.planet;
    let r = clamp(r_in, p.bottom_radius, p.top_radius);
    let uv = optical_depth_uv(p, r, mu, sky.sizes);
    let x = sky_texel_pair(uv.x, sky.sizes.optical_depth.x);
    let h = sky.sizes.optical_depth.y;
    var rows: vec3<u32>;
    var wy: vec3<f32>;
    if (h >= 3u) {
        let y = clamp(uv.y * f32(h) - 0.5, 0.0, f32(h - 1u));
        let j = clamp(u32(floor(y + 0.5)), 1u, h - 2u); // Rust's round (WGSL's is half-to-even)
        let t = y - f32(j);
        rows = vec3<u32>(j - 1u, j, j + 1u);
        wy = vec3<f32>(0.5 * t * (t - 1.0), 1.0 - t * t, 0.5 * t * (t + 1.0));
    } else {
        let yp = sky_texel_pair(uv.y, h);
        rows = vec3<u32>(yp.i0, yp.i1, yp.i1);
        wy = vec3<f32>(1.0 - yp.f, yp.f, 0.0);
    }
    var sum = vec4<f32>(0.0);
    for (var k = 0u; k < 3u; k++) {
        let a = sky_optical_depth_texel(x.i0, rows[k], sky.sizes.optical_depth.x);
        let b = sky_optical_depth_texel(x.i1, rows[k], sky.sizes.optical_depth.x);
        sum = sum + wy[k] * ((1.0 - x.f) * a + x.f * b);
    }
    return max(sum, vec4<f32>(0.0));
}

fn sky_optical_depth_to_top(r: f32, mu: f32) -> vec3<f32> {
    return sky_optical_depth_and_column(r, mu).rgb;
}

// Transmittance from (r, μ) to the top (a ray that misses the ground).
fn sky_transmittance_to_top(r: f32, mu: f32) -> vec3<f32> {
    return exp(-sky_optical_depth_to_top(r, mu));
}

// Optical depth of the first d metres of the ray (r, μ): twin of Luts::optical_depth_segment.
fn sky_optical_depth_segment(r: f32, mu: f32, d: f32, hits_ground: bool) -> vec3<f32> {
    let r_d = radius_along_ray(r, mu, d);
    var mu_d = mu;
    if (r_d > 0.0) {
        mu_d = clamp((r * mu + d) / r_d, -1.0, 1.0);
    }
    var tau: vec3<f32>;
    if (hits_ground) {
        tau = sky_optical_depth_to_top(r_d, -mu_d) - sky_optical_depth_to_top(r, -mu);
    } else {
        tau = sky_optical_depth_to_top(r, mu) - sky_optical_depth_to_top(r_d, mu_d);
    }
    return max(tau, vec3<f32>(0.0));
}

// Corner `corner` (bit 0: pair a, bit 1: y, bit 2: z) of a trilinear blend over the texel
// pairs a, y, z of a 3D texture whose x is a_offset + a_stride·(a's index): the texel and its
// weight. The 4D tables' blends (here, and the multiple-scattering bake's) walk their corners
// with it.
struct TableCorner {
    texel: vec3<u32>,
    weight: f32,
}

fn sky_table_corner(corner: u32, a: TexelPair, a_stride: u32, a_offset: u32, y: TexelPair, z: TexelPair) -> TableCorner {
    var ia = a.i0;
    var wa = 1.0 - a.f;
    if ((corner & 1u) != 0u) {
        ia = a.i1;
        wa = a.f;
    }
    var iy = y.i0;
    var wy = 1.0 - y.f;
    if ((corner & 2u) != 0u) {
        iy = y.i1;
        wy = y.f;
    }
    var iz = z.i0;
    var wz = 1.0 - z.f;
    if ((corner & 4u) != 0u) {
        iz = z.i1;
        wz = z.f;
    }
    return TableCorner(vec3<u32>(a_offset + a_stride * ia, iy, iz), wa * wy * wz);
}

// The stored ratio (rayleigh.rgb, mie.rgb) of one sun-zenith column ix: bilinear over (μ, r)
// in ν slices k0 and k1, linear between them.
struct InscatterPair {
    rayleigh: vec3<f32>,
    mie: vec3<f32>,
}

fn sky_inscatter_column(ix: u32, k0: u32, k1: u32, f_nu: f32, y: TexelPair, z: TexelPair) -> InscatterPair {
    var rayleigh = vec3<f32>(0.0);
    var mie = vec3<f32>(0.0);
    let slices = TexelPair(k0, k1, f_nu);
    for (var corner = 0u; corner < 8u; corner = corner + 1u) {
        let c = sky_table_corner(corner, slices, sky.sizes.inscatter.y, ix, y, z);
        rayleigh = rayleigh + c.weight * textureLoad(sky_rayleigh_lut, c.texel, 0).rgb;
        if (SKYLUT_HAS_MIE) {
            mie = mie + c.weight * textureLoad(sky_mie_lut, c.texel, 0).rgb;
        }
    }
    var out: InscatterPair;
    out.rayleigh = max(rayleigh, vec3<f32>(0.0));
    out.mie = max(mie, vec3<f32>(0.0));
    return out;
}

// The sunlight transmittance to radius r that normalizes ground rays: twin of
// Luts::sun_transmittance.
fn sky_sun_transmittance(r: f32, mu_s: f32) -> vec3<f32> {
    if (sky.sun_attenuation == 0u) {
        return vec3<f32>(1.0);
    }
    return exp(-sky_optical_depth_to_top(r, max(mu_s, horizon_mu(r, sky.planet.bottom_radius))));
}

// Phase-free inscatter (Rayleigh, Mie) of the whole ray (r, μ) to the ground or the top, sun at
// zenith cosine mu_s, view–sun cosine nu (W m⁻² nm⁻¹); Mie 0 without a Mie table. Above the
// table's max view height the height coordinate clamps to its top row. Twin of Luts::inscatter.
fn sky_inscatter(r_in: f32, mu: f32, mu_s: f32, nu: f32, hits_ground: bool) -> InscatterPair {
    let p = sky.planet;
    var out: InscatterPair;
    out.rayleigh = vec3<f32>(0.0);
    out.mie = vec3<f32>(0.0);
    if (mu_s < p.mu_s_min) {
        return out;
    }
    let r = clamp(r_in, p.bottom_radius, p.top_radius);
    let s = sky.sizes.inscatter;
    let u = inscatter_uvwz(p, r, mu, mu_s, nu, hits_ground, sky.sizes);
    let nu_coord = u.x * (f32(s.x) - 1.0);
    let k0 = min(u32(floor(nu_coord)), max(s.x, 2u) - 2u);
    let k1 = min(k0 + 1u, s.x - 1u);
    var f_nu = 0.0;
    if (k1 != k0) {
        f_nu = clamp(nu_coord - f32(k0), 0.0, 1.0);
    }
    let x = sky_texel_pair(u.y, s.y);
    let y = sky_texel_pair(u.z, s.z);
    let z = sky_texel_pair(u.w, s.w);
    let a = sky_inscatter_column(x.i0, k0, k1, f_nu, y, z);
    let b = sky_inscatter_column(x.i1, k0, k1, f_nu, y, z);
    var length: f32;
    if (hits_ground) {
        length = distance_to_bottom(r, mu, p.bottom_radius);
    } else {
        length = distance_to_top(r, mu, p.top_radius);
    }
    let norm = inscatter_normalization(p, sky_normalization_model(), r, r - p.bottom_radius, mu, mu_s, nu, hits_ground, length);
    out.rayleigh = decode_inscatter(sun_axis_blend(a.rayleigh, b.rayleigh, x.f), norm.rayleigh);
    out.mie = decode_inscatter(sun_axis_blend(a.mie, b.mie, x.f), norm.mie);
    return out;
}

// Radiance of the scattering orders ≥ 2 along the whole ray (r, μ), sun at (μs, ν)
// (W m⁻² sr⁻¹ nm⁻¹): quadrilinear over the multiple-scattering table, 0 without one or for a
// sun below the lowest covered zenith. Twin of MultipleScattering::radiance
// (runtime/src/table/multiple.rs).
// `h` is r's altitude, given exactly (f32 cannot hold it inside r).
fn sky_multiple_radiance(r_in: f32, h: f32, mu: f32, mu_s: f32, nu: f32, hits_ground: bool) -> vec3<f32> {
    let p = sky.planet;
    if (!SKYLUT_HAS_MULTIPLE || mu_s < p.mu_s_min) {
        return vec3<f32>(0.0);
    }
    let r = clamp(r_in, p.bottom_radius, p.top_radius);
    return sky_multiple_ratio(r, h, mu, mu_s, nu, hits_ground) * multiple_normalization(sky_whole_ray_optical_depth(r, h, mu, hits_ground));
}

// The stored ratio S = M / (1 − T) of the multiple-scattering table at the ray (r, μ) of
// altitude h: twin of MultipleScattering::ratio.
fn sky_multiple_ratio(r_in: f32, h: f32, mu: f32, mu_s: f32, nu: f32, hits_ground: bool) -> vec3<f32> {
    let p = sky.planet;
    if (!SKYLUT_HAS_MULTIPLE || mu_s < p.mu_s_min) {
        return vec3<f32>(0.0);
    }
    let r = clamp(r_in, p.bottom_radius, p.top_radius);
    var sizes = sky.sizes;
    sizes.inscatter = sky.multiple_sizes;
    let s = sky.multiple_sizes;
    let u = multiple_uvwz_at(p, r, clamp(h, 0.0, p.top_radius - p.bottom_radius), mu, mu_s, nu, hits_ground, sizes);
    let nu_coord = u.x * (f32(s.x) - 1.0);
    let k0 = min(u32(floor(nu_coord)), max(s.x, 2u) - 2u);
    let k1 = min(k0 + 1u, s.x - 1u);
    var f_nu = 0.0;
    if (k1 != k0) {
        f_nu = clamp(nu_coord - f32(k0), 0.0, 1.0);
    }
    let x = sky_texel_pair(u.y, s.y);
    let y = sky_texel_pair(u.z, s.z);
    let z = sky_texel_pair(u.w, s.w);
    var sum = vec3<f32>(0.0);
    for (var corner = 0u; corner < 16u; corner = corner + 1u) {
        var k = k0;
        var w = 1.0 - f_nu;
        if ((corner & 1u) != 0u) { k = k1; w = f_nu; }
        var ix = x.i0;
        var wx = 1.0 - x.f;
        if ((corner & 2u) != 0u) { ix = x.i1; wx = x.f; }
        var iy = y.i0;
        var wy = 1.0 - y.f;
        if ((corner & 4u) != 0u) { iy = y.i1; wy = y.f; }
        var iz = z.i0;
        var wz = 1.0 - z.f;
        if ((corner & 8u) != 0u) { iz = z.i1; wz = z.f; }
        sum = sum + (w * wx * wy * wz) * textureLoad(sky_multiple_lut, vec3<u32>(k * s.y + ix, iy, iz), 0).rgb;
    }
    return max(sum, vec3<f32>(0.0));
}

// Optical depth of the whole ray (r, μ) from altitude h (given exactly: f32 cannot hold it
// inside r) to the ground or the top, what the multiple-scattering table is normalized by:
// twin of Luts::whole_ray_optical_depth.
fn sky_whole_ray_optical_depth(r: f32, h: f32, mu: f32, hits_ground: bool) -> vec3<f32> {
    if (hits_ground) {
        let d = distance_to_bottom_from(r, h, mu, sky.planet.bottom_radius);
        return ground_ray_optical_depth(sky_normalization_model(), sky.planet, r, h, mu, d);
    }
    return sky_optical_depth_to_top(r, mu);
}

// Ground rays shorter than this (m) are normalized by the model's optical depth, longer than
// twice it by the table's: twin of multiple::SHORT_GROUND_RAY.
const SHORT_GROUND_RAY: f32 = 500.0;

// Optical depth of the first d metres of the ray (r, μ) from altitude h in the normalization
// model's exponential atmosphere (β_R e^{−h/H_R} + β_M e^{−h/H_M}), by 2-node Gauss–Legendre:
// a sum without the table difference's cancellation. w = 0: the model has no column. Twin of
// multiple::short_ray_optical_depth.
fn short_ray_optical_depth(model: NormalizationModel, p: Planet, r: f32, h: f32, mu: f32, d: f32) -> vec4<f32> {
    let has_mie = model.mie_column > 0.0;
    if (model.reference_column <= 0.0 && !has_mie) {
        return vec4<f32>(0.0);
    }
    let inv_h = vec2<f32>(1.0 / max(model_scale_height(p, max(model.reference_column, 0.0)), 1e-9),
                          1.0 / max(model_mie_scale_height(p, max(model.mie_column, 0.0)), 1e-9));
    let beta_r = select(vec3<f32>(0.0), model.rayleigh_scattering, model.reference_column > 0.0);
    let beta_m = select(vec3<f32>(0.0), model.mie_extinction, has_mie);
    let offset = 0.5 / sqrt(3.0);
    var tau = vec3<f32>(0.0);
    for (var i = 0u; i < 2u; i++) {
        let x = select(0.5 + offset, 0.5 - offset, i == 0u);
        let h_t = max(altitude_along_ray_from(r, h, mu, x * d, p.bottom_radius), 0.0);
        tau = tau + 0.5 * d * (beta_r * exp(-h_t * inv_h.x) + beta_m * exp(-h_t * inv_h.y));
    }
    return vec4<f32>(tau, 1.0);
}

// The weight of the table's optical depth in a ground ray's normalization: 0 below
// SHORT_GROUND_RAY, 1 from twice it, a raised cosine in the length d between. Twin of
// multiple::ground_ray_table_weight.
fn ground_ray_table_weight(d: f32) -> f32 {
    let x = clamp((d - SHORT_GROUND_RAY) / SHORT_GROUND_RAY, 0.0, 1.0);
    return 0.5 - 0.5 * cos(SKY_PI * x);
}

// The optical depth the multiple-scattering table normalizes the ground ray (r, μ) from
// altitude h of length d by: the table's segment blended towards the model's by
// ground_ray_table_weight, each looked up only where its weight is not 0. Twin of
// Luts::ground_ray_optical_depth (multiple::ground_ray_normalization_depth).
fn ground_ray_optical_depth(model: NormalizationModel, p: Planet, r: f32, h: f32, mu: f32, d: f32) -> vec3<f32> {
    if (d >= 2.0 * SHORT_GROUND_RAY) {
        return sky_optical_depth_segment(r, mu, d, true);
    }
    let short = short_ray_optical_depth(model, p, r, h, mu, d);
    if (short.w == 0.0) {
        return sky_optical_depth_segment(r, mu, d, true);
    }
    let w = ground_ray_table_weight(d);
    if (w == 0.0) {
        return short.xyz;
    }
    return (1.0 - w) * short.xyz + w * sky_optical_depth_segment(r, mu, d, true);
}

// Multiple scattering of the segment x→p, M(x) − T·M(p), from the two rays' stored ratios, the
// segment's transmittance and the optical depth of the whole ray from p, without differencing
// either whole ray's opacity: twin of multiple::multiple_segment.
fn multiple_segment(ratio_x: vec3<f32>, ratio_p: vec3<f32>, transmittance: vec3<f32>, tau_p: vec3<f32>) -> vec3<f32> {
    let n_p = multiple_normalization(tau_p);
    return max(ratio_x * (1.0 - transmittance) + transmittance * n_p * (ratio_x - ratio_p), vec3<f32>(0.0));
}

// The multiple-scattering table's normalization, the whole ray's opacity 1 − e^{−τ} per
// channel (its series below 10⁻³, where f32 would cancel). Twin of multiple_normalization in
// runtime/src/table/multiple.rs.
fn multiple_normalization(tau_in: vec3<f32>) -> vec3<f32> {
    let tau = max(tau_in, vec3<f32>(0.0));
    return select(1.0 - exp(-tau), tau * (1.0 - 0.5 * tau), tau < vec3<f32>(1e-3));
}

// Sky irradiance on a horizontal surface at radius r, sun at zenith cosine μs (W m⁻² nm⁻¹), no
// direct sun; 0 without an irradiance table. Twin of MultipleScattering::sky_irradiance.
fn sky_irradiance_at(r: f32, mu_s: f32) -> vec3<f32> {
    let p = sky.planet;
    if (!SKYLUT_HAS_MULTIPLE || mu_s < p.mu_s_min) {
        return vec3<f32>(0.0);
    }
    let n = sky.irradiance_sizes;
    let x_mu_s = clamp((mu_s - p.mu_s_min) / (1.0 - p.mu_s_min), 0.0, 1.0);
    let rc = clamp(r, p.bottom_radius, p.top_radius);
    let x_r = clamp(sqrt(max((rc - p.bottom_radius) * (rc + p.bottom_radius), 0.0)) / horizon_length(p), 0.0, 1.0);
    let x = sky_texel_pair(texel_centre_from_unit(x_mu_s, n.x), n.x);
    let y = sky_texel_pair(texel_centre_from_unit(x_r, n.y), n.y);
    let a = mix(textureLoad(sky_irradiance_lut, vec2<u32>(x.i0, y.i0), 0).rgb, textureLoad(sky_irradiance_lut, vec2<u32>(x.i1, y.i0), 0).rgb, x.f);
    let b = mix(textureLoad(sky_irradiance_lut, vec2<u32>(x.i0, y.i1), 0).rgb, textureLoad(sky_irradiance_lut, vec2<u32>(x.i1, y.i1), 0).rgb, x.f);
    return max(mix(a, b, y.f), vec3<f32>(0.0));
}

// ---------------------------------------------------------------- ray samples

struct SkySample {
    radiance: vec3<f32>,       // single + multiple scattering, phase applied, sun disk excluded
    transmittance: vec3<f32>,  // of the ray (to the ground, the top, or the segment's end)
}

// Radiance and transmittance for a viewer at height (m, clamped to [0, top − bottom]) looking
// along zenith cosine mu, sun at mu_s, view–sun cosine nu. distance < 0: the whole ray; else
// only its first `distance` metres. Twin of Luts::sample.
fn sky_luts_sample(height: f32, mu_in: f32, mu_s: f32, nu: f32, distance: f32) -> SkySample {
    let p = sky.planet;
    let r = min(p.bottom_radius + max(height, 0.0), p.top_radius);
    let mu = clamp(mu_in, -1.0, 1.0);
    let hits_ground = ray_hits_ground(r, mu, p.bottom_radius);
    var full_length: f32;
    if (hits_ground) {
        full_length = distance_to_bottom(r, mu, p.bottom_radius);
    } else {
        full_length = distance_to_top(r, mu, p.top_radius);
    }
    var d = full_length;
    if (distance >= 0.0) {
        d = clamp(distance, 0.0, full_length);
    }
    let transmittance = exp(-sky_optical_depth_segment(r, mu, d, hits_ground));
    var s = sky_inscatter(r, mu, mu_s, nu, hits_ground);
    if (d < full_length) {
        let r_p = radius_along_ray(r, mu, d);
        let mu_p = clamp((r * mu + d) / r_p, -1.0, 1.0);
        let mu_s_p = sun_mu_along_ray(r, mu_s, nu, d, r_p);
        let s_p = sky_inscatter(r_p, mu_p, mu_s_p, nu, hits_ground);
        s.rayleigh = max(s.rayleigh - transmittance * s_p.rayleigh, vec3<f32>(0.0));
        s.mie = max(s.mie - transmittance * s_p.mie, vec3<f32>(0.0));
    }
    var out: SkySample;
    out.radiance = s.rayleigh * rayleigh_phase(nu) + s.mie * sky_mie_phase(nu);
    if (SKYLUT_HAS_MULTIPLE) {
        let h = min(max(height, 0.0), p.top_radius - p.bottom_radius);
        var m: vec3<f32>;
        if (d < full_length) {
            let r_p = radius_along_ray(r, mu, d);
            let h_p = altitude_along_ray_from(r, h, mu, d, p.bottom_radius);
            let mu_p = clamp((r * mu + d) / r_p, -1.0, 1.0);
            let mu_s_p = sun_mu_along_ray(r, mu_s, nu, d, r_p);
            m = multiple_segment(sky_multiple_ratio(r, h, mu, mu_s, nu, hits_ground), sky_multiple_ratio(r_p, h_p, mu_p, mu_s_p, nu, hits_ground),
                                 transmittance, sky_whole_ray_optical_depth(clamp(r_p, p.bottom_radius, p.top_radius), h_p, mu_p, hits_ground));
        } else {
            m = sky_multiple_radiance(r, h, mu, mu_s, nu, hits_ground);
        }
        out.radiance = out.radiance + m;
    }
    out.transmittance = transmittance;
    return out;
}

// A view ray prepared for the tables: a viewer above the top is moved to where its ray enters
// the atmosphere. Twin of Sky::enter (runtime/src/sample/sky.rs).
struct SkyEntry {
    valid: bool,       // false: the ray never enters the atmosphere
    height: f32,       // of the (possibly advanced) viewer, in [0, top − bottom]
    mu: f32,
    mu_s: f32,
    nu: f32,
    advanced: f32,     // m travelled from the real viewer to the entry point
}

fn sky_enter(height_in: f32, view_in: vec3<f32>, sun_in: vec3<f32>) -> SkyEntry {
    let p = sky.planet;
    let view = sky_normalize_or_up(view_in);
    let sun = sky_normalize_or_up(sun_in);
    let height = max(height_in, 0.0);
    var e: SkyEntry;
    e.valid = true;
    e.height = height;
    e.mu = view.z;
    e.mu_s = sun.z;
    e.nu = clamp(dot(view, sun), -1.0, 1.0);
    e.advanced = 0.0;
    let top_height = p.top_radius - p.bottom_radius;
    if (height <= top_height) {
        return e;
    }
    let r = p.bottom_radius + height;
    let mu = view.z;
    let discriminant = (r * mu) * (r * mu) - (r - p.top_radius) * (r + p.top_radius);
    if (mu >= 0.0 || discriminant < 0.0) {
        e.valid = false;
        return e;
    }
    let root = sqrt(discriminant);
    let t = max(-r * mu - root, 0.0);
    e.height = top_height;
    // r·μ + t = −√disc: written so, f32 keeps the entry zenith of grazing rays exact.
    e.mu = clamp(-root / p.top_radius, -1.0, 1.0);
    e.mu_s = clamp((r * sun.z + t * e.nu) / p.top_radius, -1.0, 1.0);
    e.advanced = t;
    return e;
}

fn sky_normalize_or_up(v: vec3<f32>) -> vec3<f32> {
    let l = length(v);
    if (!(l > 0.0) || l > 3.0e38) {
        return vec3<f32>(0.0, 0.0, 1.0);
    }
    return v / l;
}

// Radiance and transmittance along a view ray (viewer anywhere, in space too), to the ground or
// the top, or over its first `distance` metres (distance < 0: the whole ray). Sun disk
// excluded. Twin of Sky::sample.
fn sky_sample(height: f32, view: vec3<f32>, sun: vec3<f32>, distance: f32) -> SkySample {
    let e = sky_enter(height, view, sun);
    if (!e.valid) {
        var out: SkySample;
        out.radiance = vec3<f32>(0.0);
        out.transmittance = vec3<f32>(1.0);
        return out;
    }
    var d = -1.0;
    if (distance >= 0.0) {
        d = max(distance - e.advanced, 0.0);
    }
    return sky_luts_sample(e.height, e.mu, e.mu_s, e.nu, d);
}

// Sky radiance along view (W m⁻² sr⁻¹ nm⁻¹), sun disk excluded. Twin of Sky::sky_radiance.
fn sky_radiance(height: f32, view: vec3<f32>, sun: vec3<f32>) -> vec3<f32> {
    return sky_sample(height, view, sun, -1.0).radiance;
}

// Transmittance of the view ray to the ground or the top. Twin of Sky::transmittance.
fn sky_transmittance(height: f32, view: vec3<f32>, distance: f32) -> vec3<f32> {
    return sky_sample(height, view, vec3<f32>(0.0, 0.0, 1.0), distance).transmittance;
}

// Whether the view ray hits the ground. Twin of Sky::view_hits_ground.
fn sky_view_hits_ground(height: f32, view: vec3<f32>) -> bool {
    let e = sky_enter(height, view, vec3<f32>(0.0, 0.0, 1.0));
    if (!e.valid) {
        return false;
    }
    let bottom = sky.planet.bottom_radius;
    return ray_hits_ground(bottom + e.height, e.mu, bottom);
}

// Solar irradiance reaching the viewer (W m⁻² nm⁻¹): E_sun times the sun ray's transmittance
// and the visible fraction of the disk above the horizon. Twin of Sky::sun_irradiance.
fn sky_sun_irradiance(height_in: f32, sun_in: vec3<f32>) -> vec3<f32> {
    let p = sky.planet;
    let sun = sky_normalize_or_up(sun_in);
    let height = max(height_in, 0.0);
    let r = p.bottom_radius + height;
    let mu_s = sun.z;
    let fraction = sun_disk_visible_fraction(r, height, mu_s, p.bottom_radius, sky.sun_angular_radius);
    if (fraction <= 0.0) {
        return vec3<f32>(0.0);
    }
    var transmittance = vec3<f32>(1.0);
    if (!(r >= p.top_radius && mu_s >= 0.0)) {
        let e = sky_enter(height, sun, sun);
        if (e.valid) {
            let r_e = p.bottom_radius + e.height;
            let mu = max(e.mu, horizon_mu_at_altitude(e.height, p.bottom_radius));
            transmittance = sky_transmittance_to_top(r_e, mu);
        }
    }
    return sky.solar_irradiance * transmittance * fraction;
}

// Sky light on a horizontal surface at `height` (W m⁻² nm⁻¹): the irradiance from the whole sky,
// all baked orders, without the direct sun; 0 for a set without multiple scattering. The
// ambient light of the ground and of scene objects. Twin of Sky::sky_irradiance.
fn sky_sky_irradiance(height: f32, sun_in: vec3<f32>) -> vec3<f32> {
    let p = sky.planet;
    let sun = sky_normalize_or_up(sun_in);
    let r = min(p.bottom_radius + max(height, 0.0), p.top_radius);
    return sky_irradiance_at(r, sun.z);
}

// Mean radiance of the sun disk seen through the atmosphere (W m⁻² sr⁻¹ nm⁻¹). Multiply by a
// limb-darkening profile of mean 1 (sun_disk_limb_darkening) to draw the disk. Twin of
// Sky::sun_radiance.
fn sky_sun_radiance(height: f32, sun: vec3<f32>) -> vec3<f32> {
    let alpha = sky.sun_angular_radius;
    return sky_sun_irradiance(height, sun) / (SKY_PI * alpha * alpha);
}

// Angle (rad) between two unit vectors, accurate for small angles: 2·asin(|a − b|/2).
fn sky_small_angle(a: vec3<f32>, b: vec3<f32>) -> f32 {
    return 2.0 * asin(clamp(0.5 * length(a - b), 0.0, 1.0));
}

// Radiance of the lit ground seen along a view ray that hits it: albedo/π · (E_sun ·
// T_sun(ground point) · max(μs at the ground point, 0) + the sky irradiance there) ·
// T(viewer → ground point), plus the ray's inscatter. `e` is the entered ray; `s` its sample.
fn sky_ground_radiance(e: SkyEntry, s: SkySample) -> vec3<f32> {
    let p = sky.planet;
    let r = p.bottom_radius + e.height;
    let d = distance_to_bottom(r, e.mu, p.bottom_radius);
    let mu_s_ground = clamp((r * e.mu_s + d * e.nu) / p.bottom_radius, -1.0, 1.0);
    var lit = vec3<f32>(0.0);
    if (mu_s_ground > 0.0) {
        let sun_t = sky_transmittance_to_top(p.bottom_radius, mu_s_ground);
        lit = sky.ground_albedo / SKY_PI * sky.solar_irradiance * sun_t * mu_s_ground;
    }
    lit = lit + sky.ground_albedo / SKY_PI * sky_irradiance_at(p.bottom_radius, mu_s_ground);
    return lit * s.transmittance + s.radiance;
}

// Everything seen along one view ray: the sky (or the lit ground below the horizon, or black
// space), plus the limb-darkened sun disk where the view is within the sun's angular radius
// and the ray does not hit the ground. The per-pixel function of render_sky.wgsl and of
// skylut::render::render_cpu.
fn sky_view_radiance(height: f32, view_in: vec3<f32>, sun_in: vec3<f32>) -> vec3<f32> {
    let view = sky_normalize_or_up(view_in);
    let sun = sky_normalize_or_up(sun_in);
    let e = sky_enter(height, view, sun);
    var hits_ground = false;
    var radiance = vec3<f32>(0.0);
    if (e.valid) {
        let s = sky_luts_sample(e.height, e.mu, e.mu_s, e.nu, -1.0);
        let bottom = sky.planet.bottom_radius;
        hits_ground = ray_hits_ground(bottom + e.height, e.mu, bottom);
        if (hits_ground) {
            radiance = sky_ground_radiance(e, s);
        } else {
            radiance = s.radiance;
        }
    }
    if (!hits_ground) {
        let x = sky_small_angle(view, sun) / sky.sun_angular_radius;
        if (x <= 1.0) {
            radiance = radiance + sky_sun_radiance(height, sun) * sun_disk_limb_darkening(x);
        }
    }
    return max(radiance, vec3<f32>(0.0));
}
