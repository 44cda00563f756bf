// The per-pixel ray-marching baseline (Nishita-style, no tables): the WGSL twin of
// baker/src/raymarch.rs (`RaymarchAtmosphere::view_radiance`), drawn as a fullscreen sky pass
// with the projections and view conventions of render_sky.wgsl, so the same frame can be
// rendered from the LUTs (skylut::SkyRenderer) and by ray marching. Appended after
// atmosphere.wgsl, geometry.wgsl and view.wgsl. Driver: baker/src/raymarch_gpu.rs.
//
// Per pixel: N midpoint steps along the view ray and, from each, M midpoint steps towards the
// sun (see raymarch.rs for the quadrature); N and M are uniforms. Output: radiance
// (W m⁻² sr⁻¹ nm⁻¹) × exposure, with the lit ground below the horizon and the limb-darkened sun
// disk, alpha 1 (0 outside a fisheye circle).
//
// Bindings (group 0): 0 the `Raymarch` uniform block, 1 the `RenderView` block of
// view.wgsl (64 bytes), which also gives the fullscreen triangle and pixel_direction.

struct Raymarch {
    atmosphere: Atmosphere,
    ground_albedo: vec3<f32>,
    mie_g: f32,
    view_steps: u32,
    sun_steps: u32,
    mie_phase_model: u32,   // 0 Henyey–Greenstein, 1 Cornette–Shanks
    sun_attenuation: u32,   // 1: sunlight attenuated before the scattering point
}


@group(0) @binding(0) var<uniform> rm: Raymarch;
@group(0) @binding(1) var<uniform> render_view: RenderView;

const RM_PI: f32 = 3.14159265358979;

fn rm_rayleigh_phase(nu: f32) -> f32 {
    return 3.0 / (16.0 * RM_PI) * (1.0 + nu * nu);
}

fn rm_mie_phase(nu: f32) -> f32 {
    let g = rm.mie_g;
    let denominator = max(1.0 + g * g - 2.0 * g * nu, 1e-12);
    if (rm.mie_phase_model == MIE_PHASE_CORNETTE_SHANKS) {
        let k = 3.0 / (8.0 * RM_PI) * (1.0 - g * g) / (2.0 + g * g);
        return k * (1.0 + nu * nu) / (denominator * sqrt(denominator));
    }
    return (1.0 - g * g) / (4.0 * RM_PI * denominator * sqrt(denominator));
}

// Transmittance of the ray from altitude h (radius r) along μ (below the horizon: grazing) to
// the top, by `steps` midpoints.
fn rm_transmittance_to_top(r: f32, h: f32, mu_in: f32, steps: u32) -> vec3<f32> {
    let a = rm.atmosphere;
    let mu = max(mu_in, horizon_mu_at_altitude(h, a.bottom_radius));
    let dt = distance_to_top(r, mu, a.top_radius) / f32(steps);
    var tau = vec3<f32>(0.0);
    for (var j = 0u; j < steps; j = j + 1u) {
        let t = (f32(j) + 0.5) * dt;
        tau = tau + extinction_at(a, altitude_along_ray_from(r, h, mu, t, a.bottom_radius)) * dt;
    }
    return exp(-tau);
}

fn rm_sun_transmittance(r: f32, h: f32, mu_s: f32, steps: u32) -> vec3<f32> {
    let fraction = sun_disk_visible_fraction(r, h, mu_s, rm.atmosphere.bottom_radius, rm.atmosphere.sun_angular_radius);
    if (fraction <= 0.0) {
        return vec3<f32>(0.0);
    }
    if (rm.sun_attenuation == 0u) {
        return vec3<f32>(fraction);
    }
    return fraction * rm_transmittance_to_top(r, h, mu_s, steps);
}

struct RmSample {
    radiance: vec3<f32>,
    transmittance: vec3<f32>,
}

// Sky radiance (phase applied, sun disk excluded) and transmittance of the whole ray from
// `height` along μ: twin of RaymarchAtmosphere::sample.
fn rm_sample(height: f32, mu_in: f32, mu_s: f32, nu: f32) -> RmSample {
    let a = rm.atmosphere;
    let bottom = a.bottom_radius;
    let h0 = clamp(height, 0.0, a.top_radius - bottom);
    let r = bottom + h0;
    let mu = clamp(mu_in, -1.0, 1.0);
    var d: f32;
    if (ray_hits_ground(r, mu, bottom)) {
        d = distance_to_bottom(r, mu, bottom);
    } else {
        d = distance_to_top(r, mu, a.top_radius);
    }
    let n = max(rm.view_steps, 1u);
    let m = max(rm.sun_steps, 1u);
    let dt = d / f32(n);
    var tau = vec3<f32>(0.0);
    var rayleigh = vec3<f32>(0.0);
    var mie = vec3<f32>(0.0);
    for (var i = 0u; i < n; i = i + 1u) {
        let t = (f32(i) + 0.5) * dt;
        let h = max(altitude_along_ray_from(r, h0, mu, t, bottom), 0.0);
        let r_t = max(radius_along_ray(r, mu, t), bottom);
        let mu_s_t = sun_mu_along_ray(r, mu_s, nu, t, r_t);
        let rho_r = profile_density(a.rayleigh_density, h);
        let rho_m = profile_density(a.mie_density, h);
        let rho_o = profile_density(a.absorption_density, h);
        let sigma = a.rayleigh_scattering.xyz * rho_r + a.mie_extinction.xyz * rho_m + a.absorption_extinction.xyz * rho_o;
        let sun = rm_sun_transmittance(r_t, h, mu_s_t, m);
        let weight = exp(-(tau + 0.5 * sigma * dt)) * sun * dt;
        rayleigh = rayleigh + weight * rho_r;
        mie = mie + weight * rho_m;
        tau = tau + sigma * dt;
    }
    var out: RmSample;
    out.radiance = a.solar_irradiance.xyz
        * (a.rayleigh_scattering.xyz * rayleigh * rm_rayleigh_phase(nu) + a.mie_scattering.xyz * mie * rm_mie_phase(nu));
    out.transmittance = exp(-tau);
    return out;
}

struct RmEntry {
    valid: bool,
    height: f32,
    mu: f32,
    mu_s: f32,
    nu: f32,
}

// A viewer above the top moved along its ray to where it enters the atmosphere (twin of
// sky_enter in sky.wgsl); view and sun unit vectors.
fn rm_enter(height_in: f32, view: vec3<f32>, sun: vec3<f32>) -> RmEntry {
    let a = rm.atmosphere;
    let height = max(height_in, 0.0);
    var e: RmEntry;
    e.valid = true;
    e.height = height;
    e.mu = view.z;
    e.mu_s = sun.z;
    e.nu = clamp(dot(view, sun), -1.0, 1.0);
    if (height <= a.top_radius - a.bottom_radius) {
        return e;
    }
    let r = a.bottom_radius + height;
    let mu = view.z;
    let discriminant = (r * mu) * (r * mu) - (r - a.top_radius) * (r + a.top_radius);
    if (mu >= 0.0 || discriminant < 0.0) {
        e.valid = false;
        return e;
    }
    let root = sqrt(discriminant);
    let t = max(-r * mu - root, 0.0);
    e.height = a.top_radius - a.bottom_radius;
    e.mu = clamp(-root / a.top_radius, -1.0, 1.0);
    e.mu_s = clamp((r * sun.z + t * e.nu) / a.top_radius, -1.0, 1.0);
    return e;
}

fn rm_sun_irradiance(height_in: f32, sun: vec3<f32>) -> vec3<f32> {
    let a = rm.atmosphere;
    let height = max(height_in, 0.0);
    let r = a.bottom_radius + height;
    let fraction = sun_disk_visible_fraction(r, height, sun.z, rm.atmosphere.bottom_radius, rm.atmosphere.sun_angular_radius);
    if (fraction <= 0.0) {
        return vec3<f32>(0.0);
    }
    var transmittance = vec3<f32>(1.0);
    if (rm.sun_attenuation == 1u && !(r >= a.top_radius && sun.z >= 0.0)) {
        let e = rm_enter(height, sun, sun);
        if (e.valid) {
            transmittance = rm_transmittance_to_top(a.bottom_radius + e.height, e.height, e.mu, max(rm.sun_steps, 1u));
        }
    }
    return a.solar_irradiance.xyz * transmittance * fraction;
}

fn rm_normalize_or_up(v: vec3<f32>) -> vec3<f32> {
    let l = length(v);
    if (!(l > 0.0) || l > 3.0e38) {
        return vec3<f32>(0.0, 0.0, 1.0);
    }
    return v / l;
}

// Everything seen along one view ray, ray-marched: twin of RaymarchAtmosphere::view_radiance.
fn rm_view_radiance(height: f32, view_in: vec3<f32>, sun_in: vec3<f32>) -> vec3<f32> {
    let a = rm.atmosphere;
    let view = rm_normalize_or_up(view_in);
    let sun = rm_normalize_or_up(sun_in);
    let bottom = a.bottom_radius;
    var radiance = vec3<f32>(0.0);
    var hits_ground = false;
    let e = rm_enter(height, view, sun);
    if (e.valid) {
        let s = rm_sample(e.height, e.mu, e.mu_s, e.nu);
        radiance = s.radiance;
        let r = bottom + e.height;
        hits_ground = ray_hits_ground(r, e.mu, bottom);
        if (hits_ground) {
            let d = distance_to_bottom(r, e.mu, bottom);
            let mu_s_ground = clamp((r * e.mu_s + d * e.nu) / bottom, -1.0, 1.0);
            if (mu_s_ground > 0.0) {
                let sun_t = rm_sun_transmittance(bottom, 0.0, mu_s_ground, max(rm.sun_steps, 1u));
                let lit = rm.ground_albedo / RM_PI * a.solar_irradiance.xyz * sun_t * mu_s_ground;
                radiance = radiance + lit * s.transmittance;
            }
        }
    }
    if (!hits_ground) {
        let alpha = a.sun_angular_radius;
        let x = 2.0 * asin(clamp(0.5 * length(view - sun), 0.0, 1.0)) / alpha;
        if (x <= 1.0) {
            radiance = radiance + rm_sun_irradiance(height, sun) / (RM_PI * alpha * alpha) * sun_disk_limb_darkening(x);
        }
    }
    return max(radiance, vec3<f32>(0.0));
}

// ---------------------------------------------------------------- the fullscreen pass

@fragment
fn fs_raymarch(in: VertexOut) -> @location(0) vec4<f32> {
    let d = pixel_direction(in.position.xy);
    if (d.w == 0.0) {
        return vec4<f32>(0.0);
    }
    let radiance = rm_view_radiance(render_view.height_m, d.xyz, render_view.sun_direction);
    return vec4<f32>(radiance * render_view.exposure, 1.0);
}
