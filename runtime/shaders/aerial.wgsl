// Aerial perspective on the GPU: the WGSL twin of runtime/src/sample/aerial.rs (read its docs; every
// function here names its Rust twin). A scene point of radiance L₀ at distance S along a view
// ray is seen as T·L₀ + L_in; `aerial_perspective(mode, …)` returns T and L_in of the segment
// for the three modes of skylut::aerial::AerialMode (0 Paper, 1 Exponential, 2 Lut).
//
// Include it after geometry.wgsl, mapping.wgsl, atmosphere.wgsl and sky.wgsl (plain
// concatenation, in that order); `skylut::aerial_gpu::AERIAL_WGSL` is that concatenation.
//
// ## Bindings (group 0, next to sky.wgsl's 0–3)
//
// | binding | WGSL | content |
// |---|---|---|
// | 5 | `var<uniform> aerial: AerialParams` | below; `skylut::aerial_gpu::AerialUniforms::new(&luts)` fills it (320 bytes) |
//
// Units: metres, m⁻¹, radiance W m⁻² sr⁻¹ nm⁻¹, RGB at 680/550/440 nm. f32 throughout: the
// formulas are the Rust ones, with the f32-sensitive pieces ((1 − e⁻ˣ)/x, the attenuation
// centroid, the tent column, horizon cosines) written so that they keep their digits.

struct AerialParams {
    atmosphere: Atmosphere,          // atmosphere.wgsl; Mie/ozone off fold to zero coefficients
    profile_kinds: vec4<u32>,        // rayleigh, mie, ozone: DENSITY_* of enums.wgsl
    rayleigh_profile: vec4<f32>,     // exponential: (H, 0, 0, 0); tent: (bottom, peak, top, 0)
    mie_profile: vec4<f32>,
    ozone_profile: vec4<f32>,
    columns: vec4<f32>,              // x: vertical Rayleigh column c₀ (m), y: smallest scale height (m)
}

@group(0) @binding(5) var<uniform> aerial: AerialParams;

// AERIAL_PAPER, AERIAL_EXPONENTIAL, AERIAL_LUT and the DENSITY_* kinds: enums.wgsl.

// Twins of the constants of runtime/src/sample/aerial.rs (checked by tests/tests/aerial_gpu.rs).
const AERIAL_EXPONENTIAL_PIECES: u32 = 4u;
const AERIAL_HORIZON_BAND: f32 = 0.004;
const AERIAL_LOOKUP_ERROR: f32 = 0.005;
const AERIAL_OPTICAL_DEPTH_ERROR: f32 = 0.001;
const AERIAL_EXPONENTIAL_FLOOR: f32 = 0.0005;
const AERIAL_EXPONENTIAL_SLANT: f32 = 0.004;

struct AerialResult {
    transmittance: vec3<f32>,
    inscatter: vec3<f32>,
}

fn aerial_none() -> AerialResult {
    var out: AerialResult;
    out.transmittance = vec3<f32>(1.0);
    out.inscatter = vec3<f32>(0.0);
    return out;
}

// Twin of aerial.rs `Segment`.
struct AerialSegment {
    r: f32,
    height: f32,
    mu: f32,
    mu_s: f32,
    nu: f32,
    requested: f32,
    length: f32,
    hits_ground: bool,
}

fn aerial_segment(height_in: f32, mu_in: f32, mu_s: f32, nu: f32, distance: f32) -> AerialSegment {
    let p = sky.planet;
    var s: AerialSegment;
    s.height = clamp(height_in, 0.0, p.top_radius - p.bottom_radius);
    s.r = min(p.bottom_radius + s.height, p.top_radius);
    s.mu = clamp(mu_in, -1.0, 1.0);
    s.mu_s = clamp(mu_s, -1.0, 1.0);
    s.nu = clamp(nu, -1.0, 1.0);
    s.hits_ground = ray_hits_ground(s.r, s.mu, p.bottom_radius);
    var full: f32;
    if (s.hits_ground) {
        full = distance_to_bottom_from(s.r, s.height, s.mu, p.bottom_radius);
    } else {
        full = distance_to_top(s.r, s.mu, p.top_radius);
    }
    s.requested = distance;
    s.length = min(distance, full);
    return s;
}

// (1 − e^{−x})/x, 1 at x = 0: the series below |x| = 0.05 (next term x⁵/720 < 5·10⁻¹⁰), else
// direct (relative error ≲ 6·10⁻⁸/|x| ≤ 1.2·10⁻⁶). Twin of aerial.rs `one_minus_exp_over`.
fn aerial_one_minus_exp_over(x: f32) -> f32 {
    if (abs(x) < 0.05) {
        return 1.0 - x * (0.5 - x * (1.0 / 6.0 - x * (1.0 / 24.0 - x / 120.0)));
    }
    return (1.0 - exp(-x)) / x;
}

fn aerial_one_minus_exp_over3(x: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(aerial_one_minus_exp_over(x.x), aerial_one_minus_exp_over(x.y), aerial_one_minus_exp_over(x.z));
}

// 1/x − 1/(eˣ − 1): the series below x = 1 (next term x⁹/47900160 < 2.1·10⁻⁸; f32 has no
// expm1, so the direct form would cancel there), else direct. Twin of `attenuation_centroid`.
fn aerial_attenuation_centroid(x: f32) -> f32 {
    if (x < 1.0) {
        let x2 = x * x;
        return 0.5 - x * (1.0 / 12.0 - x2 * (1.0 / 720.0 - x2 * (1.0 / 30240.0 - x2 / 1209600.0)));
    }
    return 1.0 / x - 1.0 / (exp(x) - 1.0);
}

// Mean relative density of a tent profile over the altitudes [h0, h0 + dh]: each linear piece
// crossed contributes its length times its midpoint density (exact on a linear piece, and
// without the cancellation of the antiderivative's difference in f32).
fn aerial_tent_mean(q: vec4<f32>, profile: DensityProfile, h0: f32, dh: f32) -> f32 {
    let lo = min(h0, h0 + dh);
    let hi = max(h0, h0 + dh);
    if (hi - lo < 1e-3) {
        return profile_density(profile, 0.5 * (lo + hi));
    }
    var sum = 0.0;
    let bounds = array<vec2<f32>, 2>(vec2<f32>(q.x, q.y), vec2<f32>(q.y, q.z));
    for (var i = 0; i < 2; i = i + 1) {
        let a = clamp(lo, bounds[i].x, bounds[i].y);
        let b = clamp(hi, bounds[i].x, bounds[i].y);
        if (b > a) {
            sum = sum + (b - a) * profile_density(profile, 0.5 * (a + b));
        }
    }
    return sum / (hi - lo);
}

// ∫₀^length ρ(h₀ + y·μ) dy (m) along the flat-Earth line. Twin of aerial.rs `flat_column`.
fn aerial_flat_column(kind: u32, q: vec4<f32>, profile: DensityProfile, h0: f32, mu: f32, length: f32) -> f32 {
    if (kind == DENSITY_EXPONENTIAL) {
        // From the line's lower end, exponent capped: see aerial.rs `flat_column`. The cap is 40
        // here (e⁴⁰ ≈ 2·10¹⁷): times a length (≤ 10⁸ m), a coefficient (≤ 10 m⁻¹) and the blend's
        // relative error factor it stays inside f32, whose infinities WGSL does not promise.
        var h_low = h0;
        var x = length * mu / q.x;
        if (mu < 0.0) {
            h_low = h0 + length * mu;
            x = -x;
        }
        return length * exp(min(-h_low / q.x, 40.0)) * aerial_one_minus_exp_over(x);
    }
    if (kind == DENSITY_TENT) {
        return length * aerial_tent_mean(q, profile, h0, length * mu);
    }
    if (kind == DENSITY_LAYERS) {
        let dh = length * mu;
        let f0 = profile_density(profile, h0);
        let f1 = profile_density(profile, h0 + 0.25 * dh);
        let f2 = profile_density(profile, h0 + 0.5 * dh);
        let f3 = profile_density(profile, h0 + 0.75 * dh);
        let f4 = profile_density(profile, h0 + dh);
        return length * (f0 + 4.0 * f1 + 2.0 * f2 + 4.0 * f3 + f4) / 12.0;
    }
    return 0.0;
}

fn aerial_phases(nu: f32) -> vec2<f32> {
    return vec2<f32>(rayleigh_phase(nu), sky_mie_phase(nu));
}

// Solar irradiance at radius r (m), altitude `altitude` (m, the same point; f32 cannot hold
// it inside r), sun at zenith cosine mu_s: E_sun · T_sun (sun raised to the horizon) · visible
// fraction. Twin of aerial.rs `sun_irradiance`.
fn aerial_sun_irradiance(r: f32, altitude: f32, mu_s: f32) -> vec3<f32> {
    let p = sky.planet;
    let sin_h = min(p.bottom_radius / r, 1.0);
    let half_width = sin_h * sky.sun_angular_radius;
    let mu_h = horizon_mu_at_altitude(altitude, p.bottom_radius);
    let t = clamp((mu_s - mu_h + half_width) / (2.0 * half_width), 0.0, 1.0);
    let fraction = t * t * (3.0 - 2.0 * t);
    if (fraction <= 0.0) {
        return vec3<f32>(0.0);
    }
    var transmittance = vec3<f32>(1.0);
    if (sky.sun_attenuation != 0u) {
        transmittance = exp(-sky_optical_depth_to_top(r, max(mu_s, mu_h)));
    }
    return sky.solar_irradiance * fraction * transmittance;
}

// AerialMode::Paper: the medium of the viewer's altitude. Twin of aerial.rs `paper`.
fn aerial_paper(s: AerialSegment) -> AerialResult {
    let a = aerial.atmosphere;
    let extinction = extinction_at(a, s.height);
    let rayleigh = a.rayleigh_scattering.xyz * profile_density(a.rayleigh_density, s.height);
    let mie = a.mie_scattering.xyz * profile_density(a.mie_density, s.height);
    let ph = aerial_phases(s.nu);
    let sun = aerial_sun_irradiance(s.r, s.height, s.mu_s);
    let x = extinction * s.length;
    var out: AerialResult;
    out.transmittance = exp(-x);
    out.inscatter = sun * (rayleigh * ph.x + mie * ph.y) * s.length * aerial_one_minus_exp_over3(x);
    return out;
}

struct AerialParts {
    transmittance: vec3<f32>,
    tau: vec3<f32>,
    inscatter: vec3<f32>,
}

// AerialMode::Exponential's transmittance, optical depth and inscatter. Twin of aerial.rs
// `exponential_parts` with EXPONENTIAL_PIECES pieces.
fn aerial_exponential_parts(s: AerialSegment) -> AerialParts {
    let a = aerial.atmosphere;
    let k = aerial.profile_kinds;
    let bottom = sky.planet.bottom_radius;
    let ph = aerial_phases(s.nu);
    var out: AerialParts;
    out.tau = vec3<f32>(0.0);
    out.transmittance = vec3<f32>(1.0);
    out.inscatter = vec3<f32>(0.0);
    var y0 = 0.0;
    for (var piece = 1u; piece <= AERIAL_EXPONENTIAL_PIECES; piece = piece + 1u) {
        let f = f32(piece) / f32(AERIAL_EXPONENTIAL_PIECES);
        var y1 = s.length * f * f;
        if (piece == AERIAL_EXPONENTIAL_PIECES) {
            y1 = s.length;
        }
        let length = y1 - y0;
        let h0 = s.height + y0 * s.mu;
        let rayleigh = aerial_flat_column(k.x, aerial.rayleigh_profile, a.rayleigh_density, h0, s.mu, length);
        let mie = aerial_flat_column(k.y, aerial.mie_profile, a.mie_density, h0, s.mu, length);
        let ozone = aerial_flat_column(k.z, aerial.ozone_profile, a.absorption_density, h0, s.mu, length);
        let dtau = a.rayleigh_scattering.xyz * rayleigh + a.mie_extinction.xyz * mie + a.absorption_extinction.xyz * ozone;
        let y_sun = y0 + length * aerial_attenuation_centroid(dtau.y);
        let r_sun = radius_along_ray(s.r, s.mu, y_sun);
        let altitude_sun = altitude_along_ray_from(s.r, s.height, s.mu, y_sun, bottom);
        let sun = aerial_sun_irradiance(r_sun, altitude_sun, sun_mu_along_ray(s.r, s.mu_s, s.nu, y_sun, r_sun));
        let scattering = a.rayleigh_scattering.xyz * rayleigh * ph.x + a.mie_scattering.xyz * mie * ph.y;
        out.inscatter = out.inscatter + out.transmittance * sun * scattering * aerial_one_minus_exp_over3(dtau);
        out.tau = out.tau + dtau;
        out.transmittance = exp(-out.tau);
        y0 = y1;
    }
    return out;
}

// Twin of aerial.rs `Difference`.
struct AerialDifference {
    optical_depth: vec3<f32>,
    inscatter: vec3<f32>,
    magnitude: vec3<f32>,
    // The multiple-scattering ratios at x and p and the optical depth of the whole ray from p
    // (ratio_p, tau_p zero for a whole ray): multiple_segment of them with the final blended
    // transmittance is added after the blend (the closed form is single only).
    ratio_x: vec3<f32>,
    ratio_p: vec3<f32>,
    tau_p: vec3<f32>,
}

// Twin of aerial.rs `lut_difference`.
// `height` is the altitude of r (m).
fn aerial_lut_difference(r: f32, height: f32, mu: f32, mu_s: f32, nu: f32, distance: f32, hits_ground: bool) -> AerialDifference {
    let p = sky.planet;
    var full: f32;
    if (hits_ground) {
        full = distance_to_bottom_from(r, height, mu, p.bottom_radius);
    } else {
        full = distance_to_top(r, mu, p.top_radius);
    }
    let d = min(distance, full);
    var out: AerialDifference;
    out.optical_depth = sky_optical_depth_segment(r, mu, d, hits_ground);
    let ph = aerial_phases(nu);
    let s = sky_inscatter(r, mu, mu_s, nu, hits_ground);
    if (d >= full) {
        let l = s.rayleigh * ph.x + s.mie * ph.y;
        out.inscatter = l;
        out.magnitude = l;
        out.ratio_x = sky_multiple_ratio(r, height, mu, mu_s, nu, hits_ground);
        out.ratio_p = vec3<f32>(0.0);
        out.tau_p = vec3<f32>(0.0);
        return out;
    }
    let t = exp(-out.optical_depth);
    let r_p = radius_along_ray(r, mu, d);
    let mu_p = clamp((r * mu + d) / r_p, -1.0, 1.0);
    let mu_s_p = sun_mu_along_ray(r, mu_s, nu, d, r_p);
    let s_p = sky_inscatter(r_p, mu_p, mu_s_p, nu, hits_ground);
    let h_p = altitude_along_ray_from(r, height, mu, d, p.bottom_radius);
    out.ratio_x = sky_multiple_ratio(r, height, mu, mu_s, nu, hits_ground);
    out.ratio_p = sky_multiple_ratio(r_p, h_p, mu_p, mu_s_p, nu, hits_ground);
    out.tau_p = vec3<f32>(0.0);
    if (SKYLUT_HAS_MULTIPLE) {
        out.tau_p = sky_whole_ray_optical_depth(clamp(r_p, p.bottom_radius, p.top_radius), max(h_p, 0.0), mu_p, hits_ground);
    }
    out.inscatter = max(s.rayleigh - t * s_p.rayleigh, vec3<f32>(0.0)) * ph.x + max(s.mie - t * s_p.mie, vec3<f32>(0.0)) * ph.y;
    out.magnitude = (s.rayleigh + t * s_p.rayleigh) * ph.x + (s.mie + t * s_p.mie) * ph.y;
    return out;
}

// Twin of aerial.rs `lut_segment`: the difference, interpolated across the horizon band.
fn aerial_lut_segment(s: AerialSegment) -> AerialDifference {
    let p = sky.planet;
    let rho = sqrt(max(s.height * (2.0 * p.bottom_radius + s.height), 0.0));
    if (s.requested < rho) {
        let mu_h = horizon_mu_at_altitude(s.height, p.bottom_radius);
        let d = s.requested;
        let epsilon = min(AERIAL_HORIZON_BAND, (rho - d) * (rho - d) / (2.0 * s.r * d));
        if (epsilon > 0.0 && abs(s.mu - mu_h) < epsilon) {
            let below = aerial_lut_difference(s.r, s.height, mu_h - epsilon, s.mu_s, s.nu, d, true);
            let above = aerial_lut_difference(s.r, s.height, mu_h + epsilon, s.mu_s, s.nu, d, false);
            let t = (s.mu - (mu_h - epsilon)) / (2.0 * epsilon);
            var out: AerialDifference;
            out.optical_depth = mix(below.optical_depth, above.optical_depth, t);
            out.inscatter = mix(below.inscatter, above.inscatter, t);
            out.magnitude = mix(below.magnitude, above.magnitude, t);
            // The multiple scattering: the query ray's own parts (twin of aerial.rs lut_segment).
            let own = aerial_lut_difference(s.r, s.height, s.mu, s.mu_s, s.nu, s.length, s.hits_ground);
            out.ratio_x = own.ratio_x;
            out.ratio_p = own.ratio_p;
            out.tau_p = own.tau_p;
            return out;
        }
    }
    return aerial_lut_difference(s.r, s.height, s.mu, s.mu_s, s.nu, s.length, s.hits_ground);
}

struct AerialWeights {
    inscatter: vec3<f32>,
    optical_depth: vec3<f32>,
}

// Twin of aerial.rs `blend_weights` (`tau` is the closed form's optical depth, or the
// difference's before the closed form is evaluated).
fn aerial_blend_weights(s: AerialSegment, difference: AerialDifference, tau: vec3<f32>) -> AerialWeights {
    let c0 = aerial.columns.x;
    let d = s.length;
    let drop = d * d * (1.0 - s.mu * s.mu) / (2.0 * s.r);
    let climb = d * abs(s.mu) / c0;
    let e_exp = AERIAL_EXPONENTIAL_FLOOR + drop / (2.0 * c0) + AERIAL_EXPONENTIAL_SLANT * climb * climb;
    var w: AerialWeights;
    for (var c = 0; c < 3; c = c + 1) {
        let l = difference.inscatter[c];
        let m = difference.magnitude[c];
        if (l > 0.0 && m < 3.0e38) {
            let e_lut = AERIAL_LOOKUP_ERROR * sqrt(max(m / l, 1.0));
            w.inscatter[c] = aerial_inverse_variance_weight(e_exp, e_lut);
        } else {
            w.inscatter[c] = 0.0;
        }
    }
    let relative = drop / (3.0 * aerial.columns.y);
    let e_tau = tau * relative;
    for (var c = 0; c < 3; c = c + 1) {
        w.optical_depth[c] = aerial_inverse_variance_weight(e_tau[c], AERIAL_OPTICAL_DEPTH_ERROR);
    }
    return w;
}

// e_exp²/(e_exp² + e_lut²) as 1/(1 + (e_lut/e_exp)²): 1 for a huge e_exp instead of ∞/∞,
// 0 for e_exp = 0 (tested, not divided: WGSL promises no infinities). Twin of aerial.rs
// `inverse_variance_weight`.
fn aerial_inverse_variance_weight(e_exp: f32, e_lut: f32) -> f32 {
    if (e_exp <= 0.0) {
        return 0.0;
    }
    let ratio = e_lut / e_exp;
    return 1.0 / (1.0 + ratio * ratio);
}

// AerialMode::Lut. Twin of aerial.rs `lut`.
fn aerial_lut(s: AerialSegment) -> AerialResult {
    let difference = aerial_lut_segment(s);
    let w0 = aerial_blend_weights(s, difference, difference.optical_depth);
    var out: AerialResult;
    let threshold = vec3<f32>(1.0 - 1e-6);
    if (all(w0.inscatter >= threshold) && all(w0.optical_depth >= threshold)) {
        out.transmittance = exp(-difference.optical_depth);
        out.inscatter = difference.inscatter + multiple_segment(difference.ratio_x, difference.ratio_p, out.transmittance, difference.tau_p);
        return out;
    }
    let closed = aerial_exponential_parts(s);
    let w = aerial_blend_weights(s, difference, closed.tau);
    out.transmittance = exp(-(w.optical_depth * difference.optical_depth + (1.0 - w.optical_depth) * closed.tau));
    out.inscatter = w.inscatter * difference.inscatter + (1.0 - w.inscatter) * closed.inscatter
        + multiple_segment(difference.ratio_x, difference.ratio_p, out.transmittance, difference.tau_p);
    return out;
}

// Transmittance and inscatter (W m⁻² sr⁻¹ nm⁻¹, phase applied, sun disk excluded) of the
// first `distance` metres (≥ 0, finite; beyond the ray's end means the whole ray) of the view
// ray from a viewer at `height` (m, clamped to [0, top − bottom]; move a viewer above the top
// to the entry point with sky_enter first) along zenith cosine mu, sun at zenith cosine mu_s,
// view–sun cosine nu. mode: AERIAL_PAPER, AERIAL_EXPONENTIAL or AERIAL_LUT. Twin of
// skylut::aerial::aerial_perspective (distance 0 gives exactly T = 1, L_in = 0).
fn aerial_perspective(mode: u32, height: f32, mu: f32, mu_s: f32, nu: f32, distance: f32) -> AerialResult {
    let s = aerial_segment(height, mu, mu_s, nu, distance);
    if (!(s.length > 0.0)) {
        return aerial_none();
    }
    if (mode == AERIAL_PAPER) {
        return aerial_paper(s);
    }
    if (mode == AERIAL_EXPONENTIAL) {
        let parts = aerial_exponential_parts(s);
        var out: AerialResult;
        out.transmittance = parts.transmittance;
        out.inscatter = parts.inscatter;
        return out;
    }
    return aerial_lut(s);
}
