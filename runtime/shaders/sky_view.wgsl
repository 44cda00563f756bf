// The per-frame sky-view table (Hillaire 2020): its mapping, the march that fills a texel and
// the bilinear lookup. Twin of runtime/src/sample/sky_view.rs (read its module doc for the mapping
// and the march). Needs geometry.wgsl, mapping.wgsl, atmosphere.wgsl, sky.wgsl (bindings 0–3)
// and sun_disk.wgsl; declares binding 5, the atmosphere (skylut::atmosphere::AtmosphereUniforms).

@group(0) @binding(5) var<uniform> sky_view_atmosphere: Atmosphere;

// Simpson intervals per view ray (skylut::sky_view::SKY_VIEW_INTERVALS).
const SKY_VIEW_INTERVALS: u32 = 48u;

// v of the horizon (skylut::sky_view::HORIZON_V): the sky gets v ∈ [0, ⅔), the ground ⅓.
const SKY_VIEW_HORIZON_V: f32 = 0.6666666666666666;

// The scale of a texel's f16 residual part (skylut::sky_view::SKY_VIEW_RESIDUAL_SCALE).
const SKY_VIEW_RESIDUAL_SCALE: f32 = 2048.0;

// A texel: phase-free Rayleigh inscatter (+ the lit ground / P_R(ν)) and Mie inscatter.
struct SkyViewTexel {
    rayleigh: vec3<f32>,
    mie: vec3<f32>,
}

// Texture coordinates of the view with zenith cosine mu and azimuth cosine cos_phi to the sun,
// for a viewer whose horizon has zenith cosine mu_h (horizon_mu_at_altitude): square roots
// only (runtime/src/sample/sky_view.rs' module doc has the mapping).
fn sky_view_uv(mu_h: f32, mu_in: f32, cos_phi: f32) -> vec2<f32> {
    let mu = clamp(mu_in, -1.0, 1.0);
    var v: f32;
    if (mu > mu_h) {
        let x = 1.0 - sqrt(min((1.0 - mu) / (1.0 - mu_h), 1.0));
        v = SKY_VIEW_HORIZON_V * (1.0 - sqrt(max(sky_view_horizon_stretch(x), 0.0)));
    } else {
        let x = 1.0 - sqrt(min((1.0 + mu) / max(1.0 + mu_h, 1e-12), 1.0));
        v = SKY_VIEW_HORIZON_V + (1.0 - SKY_VIEW_HORIZON_V) * sqrt(max(sky_view_horizon_stretch(x), 0.0));
    }
    return vec2<f32>(sky_view_azimuth_u(cos_phi), v);
}

// k of the horizon stretch s(x) = kx/(1 + (k − 1)x): 2 (skylut::sky_view::HORIZON_STRETCH).
const SKY_VIEW_HORIZON_STRETCH: f32 = 2.0;

fn sky_view_horizon_stretch(x: f32) -> f32 {
    return SKY_VIEW_HORIZON_STRETCH * x / (1.0 + (SKY_VIEW_HORIZON_STRETCH - 1.0) * x);
}

fn sky_view_horizon_unstretch(y: f32) -> f32 {
    return y / (SKY_VIEW_HORIZON_STRETCH - (SKY_VIEW_HORIZON_STRETCH - 1.0) * y);
}

// u of the azimuth cosine: ½√(1 − cos φ) up to φ = π/2, 1 − ½√(1 + cos φ) beyond.
fn sky_view_azimuth_u(cos_phi: f32) -> f32 {
    let c = clamp(cos_phi, -1.0, 1.0);
    return select(1.0 - 0.5 * sqrt(1.0 + c), 0.5 * sqrt(1.0 - c), c >= 0.0);
}

// The inverse of sky_view_uv: (μ, cos φ) at uv.
fn sky_view_angles(mu_h: f32, uv: vec2<f32>) -> vec2<f32> {
    var mu: f32;
    if (uv.y < SKY_VIEW_HORIZON_V) {
        let c = 1.0 - uv.y / SKY_VIEW_HORIZON_V;
        let t = 1.0 - sky_view_horizon_unstretch(c * c);
        mu = 1.0 - t * t * (1.0 - mu_h);
    } else {
        let c = (uv.y - SKY_VIEW_HORIZON_V) / (1.0 - SKY_VIEW_HORIZON_V);
        let t = 1.0 - sky_view_horizon_unstretch(c * c);
        mu = t * t * (1.0 + mu_h) - 1.0;
    }
    let u = uv.x;
    let cos_phi = select(4.0 * (1.0 - u) * (1.0 - u) - 1.0, 1.0 - 4.0 * u * u, u <= 0.5);
    return clamp(vec2<f32>(mu, cos_phi), vec2<f32>(-1.0), vec2<f32>(1.0));
}

// Azimuth cosine between view and sun about the vertical, 1 where either is vertical.
fn sky_view_azimuth_cosine(view: vec3<f32>, sun: vec3<f32>) -> f32 {
    let n = length(view.xy) * length(sun.xy);
    if (n < 1e-12) {
        return 1.0;
    }
    return clamp(dot(view.xy, sun.xy) / n, -1.0, 1.0);
}

// Sunlight transmittance to altitude h for a sun at zenith cosine mu_s, times the visible
// fraction of the disk (the optical-depth table along the sun's ray, grazing rays clamped to
// the horizon; the fraction alone without sun attenuation).
fn sky_view_sun_transmittance(h: f32, mu_s: f32) -> vec3<f32> {
    let p = sky.planet;
    let r = p.bottom_radius + h;
    let fraction = sun_disk_visible_fraction(r, h, mu_s, p.bottom_radius, sky.sun_angular_radius);
    if (fraction <= 0.0) {
        return vec3<f32>(0.0);
    }
    if (sky.sun_attenuation == 0u) {
        return vec3<f32>(fraction);
    }
    let mu = max(mu_s, horizon_mu_at_altitude(h, p.bottom_radius));
    return fraction * sky_transmittance_to_top(r, mu);
}

// Simpson's weight of node k of m intervals, in units of the interval: 1/3, 4/3, 2/3, …, 1/3.
fn sky_view_simpson_weight(k: u32, m: u32) -> f32 {
    if (k == 0u || k == m) {
        return 1.0 / 3.0;
    }
    return select(2.0 / 3.0, 4.0 / 3.0, k % 2u == 1u);
}

// The texel of one view ray: viewer at `height`, view zenith cosine mu, sun zenith cosine
// mu_s, azimuth cosine cos_phi. Twin of skylut::sky_view::sky_view_march.
fn sky_view_march(height: f32, mu: f32, mu_s: f32, cos_phi: f32) -> SkyViewTexel {
    let a = sky_view_atmosphere;
    let sin_view = sqrt(max(1.0 - mu * mu, 0.0));
    let sin_phi = sqrt(max(1.0 - cos_phi * cos_phi, 0.0));
    let view = vec3<f32>(sin_view * cos_phi, sin_view * sin_phi, mu);
    let sun = vec3<f32>(sqrt(max(1.0 - mu_s * mu_s, 0.0)), 0.0, mu_s);
    let e = sky_enter(height, view, sun);
    var out: SkyViewTexel;
    out.rayleigh = vec3<f32>(0.0);
    out.mie = vec3<f32>(0.0);
    if (!e.valid) {
        return out;
    }
    let bottom = sky.planet.bottom_radius;
    let r = bottom + e.height;
    let hits_ground = ray_hits_ground(r, e.mu, bottom);
    var d: f32;
    if (hits_ground) {
        d = distance_to_bottom(r, e.mu, bottom);
    } else {
        d = distance_to_top(r, e.mu, sky.planet.top_radius);
    }
    // Composite Simpson in x ∈ [0, 1] with t = d·x² (dt/dx = 2dx); the optical depth from
    // the viewer to each node by the three-point rule h/12·(−f₋₁ + 8f₀ + 5f₁) over the last
    // interval (the trapezoid on the first). f = σ·dt/dx.
    let m = SKY_VIEW_INTERVALS;
    let hx = 1.0 / f32(m);
    var tau = vec3<f32>(0.0);
    var f1 = vec3<f32>(0.0);
    var f2 = vec3<f32>(0.0);
    for (var k = 0u; k <= m; k++) {
        let x = f32(k) * hx;
        let t = d * x * x;
        let jacobian = 2.0 * d * x;
        let h = max(altitude_along_ray_from(r, e.height, e.mu, t, bottom), 0.0);
        let r_t = bottom + h;
        let density_r = profile_density(a.rayleigh_density, h);
        let density_m = profile_density(a.mie_density, h);
        // extinction_at (atmosphere.wgsl) with the two densities computed once.
        let extinction = a.rayleigh_scattering.xyz * density_r + a.mie_extinction.xyz * density_m
            + a.absorption_extinction.xyz * profile_density(a.absorption_density, h);
        let f = extinction * jacobian;
        if (k == 1u) {
            tau = tau + 0.5 * hx * (f1 + f);
        } else if (k > 1u) {
            tau = tau + hx / 12.0 * (-f2 + 8.0 * f1 + 5.0 * f);
        }
        f2 = f1;
        f1 = f;
        let mu_s_t = sun_mu_along_ray(r, e.mu_s, e.nu, t, r_t);
        let weight = sky_view_simpson_weight(k, m) * hx * jacobian;
        let scattered = weight * exp(-tau) * a.solar_irradiance.xyz * sky_view_sun_transmittance(h, mu_s_t);
        out.rayleigh = out.rayleigh + scattered * a.rayleigh_scattering.xyz * density_r;
        out.mie = out.mie + scattered * a.mie_scattering.xyz * density_m;
    }
    let transmittance = exp(-tau);
    // Light that reaches the viewer phase-included (the ground, the multiple scattering) joins
    // the Rayleigh part divided by its phase, which the per-pixel P_R(ν)·rayleigh restores.
    if (hits_ground) {
        let mu_s_ground = sun_mu_along_ray(r, e.mu_s, e.nu, d, bottom);
        var ground = sky.ground_albedo / SKY_PI * sky_irradiance_at(bottom, mu_s_ground);
        if (mu_s_ground > 0.0) {
            let sun_ground = sky_transmittance_to_top(bottom, mu_s_ground);
            ground = ground + sky.ground_albedo / SKY_PI * sky.solar_irradiance * sun_ground * mu_s_ground;
        }
        out.rayleigh = out.rayleigh + ground * transmittance / rayleigh_phase(e.nu);
    }
    if (SKYLUT_HAS_MULTIPLE) {
        out.rayleigh = out.rayleigh + sky_multiple_radiance(r, e.height, e.mu, e.mu_s, e.nu, hits_ground) / rayleigh_phase(e.nu);
    }
    return out;
}
