// Bake pass 1: optical depth to the top of the atmosphere over (view zenith, view height).
// One invocation per texel; writes RGB optical depth (dimensionless) and, in alpha, the
// Rayleigh column ∫ρ_R dt (m) into a storage buffer, row after row, that the later passes read
// where it is (optical_depth_buffer.wgsl).

@group(1) @binding(1) var<storage, read_write> optical_depth_out: array<vec4<f32>>;

@compute @workgroup_size(8, 8, 1)
fn bake_optical_depth(@builtin(global_invocation_id) id: vec3<u32>) {
    let sizes = bake.sizes.optical_depth;
    if (id.x >= sizes.x || id.y >= sizes.y) {
        return;
    }
    let uv = (vec2<f32>(id.xy) + 0.5) / vec2<f32>(sizes.xy);
    let r_mu = optical_depth_r_mu(bake_planet(), uv, bake.sizes);
    let d = distance_to_top(r_mu.x, r_mu.y, bake.atmosphere.top_radius);
    let n = bake.optical_depth_intervals;
    optical_depth_out[id.y * sizes.x + id.x] = optical_depth_and_rayleigh_column(bake.atmosphere, r_mu.x, r_mu.y, d, n);
}
