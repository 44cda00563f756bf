// Where sky.wgsl reads the optical-depth table's texels in the render passes: a 2D texture at
// group 0 binding 1 (rgba32float; RGB optical depth, A the Rayleigh column ∫ρ_R dt in m). The
// bake passes compose optical_depth_buffer.wgsl in its place (skylut::shaders::compose_for_bake).

@group(0) @binding(1) var sky_optical_depth_lut: texture_2d<f32>;

// Texel (x, y) of the optical-depth table (`width` texels a row; unused here).
fn sky_optical_depth_texel(x: u32, y: u32, width: u32) -> vec4<f32> {
    return textureLoad(sky_optical_depth_lut, vec2<u32>(x, y), 0);
}
