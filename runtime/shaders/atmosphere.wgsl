// Atmosphere parameters and the density of each constituent: the WGSL twin of
// runtime/src/model/atmosphere.rs. Units: metres, m⁻¹, W m⁻² nm⁻¹. RGB channels are 680/550/440 nm.
// Model switches are folded into the coefficients on upload: Mie off zeroes the Mie
// coefficients, ozone off zeroes `absorption_extinction`.

// One clamped density layer: exp_term·exp(exp_scale·h) + linear_term·h + constant_term,
// packed as (exp_term, exp_scale m⁻¹, linear_term m⁻¹, constant_term).
struct DensityProfile {
    lower: vec4<f32>,       // the layer below `width.x`
    upper: vec4<f32>,       // the layer above it
    width: vec4<f32>,       // x: thickness of the lower layer (m)
}

struct Atmosphere {
    bottom_radius: f32,     // m
    top_radius: f32,        // m
    mu_s_min: f32,          // lowest sun zenith cosine the tables cover
    sun_angular_radius: f32, // rad
    rayleigh_scattering: vec4<f32>,   // m⁻¹ at density 1 (= Rayleigh extinction)
    mie_scattering: vec4<f32>,        // m⁻¹
    mie_extinction: vec4<f32>,        // m⁻¹
    absorption_extinction: vec4<f32>, // m⁻¹
    solar_irradiance: vec4<f32>,      // W m⁻² nm⁻¹
    rayleigh_density: DensityProfile,
    mie_density: DensityProfile,
    absorption_density: DensityProfile,
}

fn layer_density(layer: vec4<f32>, h: f32) -> f32 {
    return clamp(layer.x * exp(layer.y * h) + layer.z * h + layer.w, 0.0, 1.0);
}

// Relative density (0..1) of a profile at altitude h (m).
fn profile_density(profile: DensityProfile, h: f32) -> f32 {
    if (h < profile.width.x) {
        return layer_density(profile.lower, h);
    }
    return layer_density(profile.upper, h);
}

// Total extinction coefficient at altitude h (m⁻¹).
fn extinction_at(atmosphere: Atmosphere, h: f32) -> vec3<f32> {
    return atmosphere.rayleigh_scattering.xyz * profile_density(atmosphere.rayleigh_density, h)
        + atmosphere.mie_extinction.xyz * profile_density(atmosphere.mie_density, h)
        + atmosphere.absorption_extinction.xyz * profile_density(atmosphere.absorption_density, h);
}
