// Uniforms shared by the bake passes (bake_optical_depth.wgsl, bake_inscatter.wgsl).
// Needs atmosphere.wgsl and mapping.wgsl.

struct Bake {
    atmosphere: Atmosphere,
    sizes: LutSizes,
    samples: vec4<u32>, // x: optical depth, y: view, z: sun (Simpson intervals per piece), w: 1 = sun attenuation on
    reference_column: vec4<f32>, // x: vertical Rayleigh column from the ground (m), from the optical-depth pass; y: the inscatter table's max view height (m)
}

@group(0) @binding(0) var<uniform> bake: Bake;

fn bake_planet() -> Planet {
    return Planet(bake.atmosphere.bottom_radius, bake.atmosphere.top_radius, bake.atmosphere.mu_s_min, bake.reference_column.y);
}
