// Where sky.wgsl reads the optical-depth table's texels in the bake passes: a storage buffer at
// group 0 binding 1, row after row, written by bake_optical_depth.wgsl. Same texels as
// optical_depth_texture.wgsl's texture; lavapipe (llvmpipe) reads a storage buffer several
// times faster than a texture, and the bake reads this table ~60 times per texel.

@group(0) @binding(1) var<storage, read> sky_optical_depth_texels: array<vec4<f32>>;

// Texel (x, y) of the optical-depth table, `width` texels a row.
fn sky_optical_depth_texel(x: u32, y: u32, width: u32) -> vec4<f32> {
    return sky_optical_depth_texels[y * width + x];
}
