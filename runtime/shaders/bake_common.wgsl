// Uniforms shared by the bake passes (bake_optical_depth.wgsl, bake_inscatter.wgsl), bind
// group 1 binding 0; the Rust twin is `BakeUniforms` in baker/src/bake/gpu_bake.rs.
// Needs atmosphere.wgsl, mapping.wgsl and normalization.wgsl.

struct Bake {
    atmosphere: Atmosphere,
    sizes: LutSizes,
    optical_depth_intervals: u32, // Simpson intervals per piece of an optical-depth ray
    view_nodes: u32,              // Gauss–Legendre nodes per piece of a view ray (≤ 32)
    sun_attenuation: u32,         // 1: sunlight is attenuated before scattering
    _pad0: u32,
    max_view_height: f32,         // m: the inscatter table's height axis spans [0, this]
    _pad1: f32,
    _pad2: f32,
    _pad3: f32,
    gauss_legendre: array<vec4<f32>, 32>, // x: node in (0, 1), y: weight (the rule on [0, 1])
}

@group(1) @binding(0) var<uniform> bake: Bake;

fn bake_planet() -> Planet {
    return Planet(bake.atmosphere.bottom_radius, bake.atmosphere.top_radius, bake.atmosphere.mu_s_min, bake.max_view_height);
}

// The normalization model of the set being baked (normalization.wgsl), given the vertical
// Rayleigh column c₀ (pass 1's column channel).
fn bake_normalization_model(reference_column: f32) -> NormalizationModel {
    let a = bake.atmosphere;
    return NormalizationModel(reference_column, a.mie_extinction.w, a.sun_angular_radius, f32(bake.sun_attenuation),
                              a.rayleigh_scattering.xyz, a.mie_extinction.xyz);
}
