// Multiple-scattering bake, step 4 of an order: the irradiance of the source (single
// scattering or `table_in`) on a horizontal surface, Σ L(ω′)·μ′·Δω′ over the upper hemisphere
// (hemisphere_directions) (W m⁻² nm⁻¹), over the irradiance table; written to `irradiance_out`
// (the next bounce reads it at the ground) and added to `irradiance_total`. One invocation
// per irradiance texel (μs, r); twin of order_irradiance in baker/src/bake/multiple.rs.
// Needs bake_multiple.wgsl.

@group(2) @binding(4) var<storage, read_write> irradiance_out: array<vec4<f32>>;
@group(2) @binding(5) var<storage, read_write> irradiance_total: array<vec4<f32>>;

@compute @workgroup_size(8, 8, 1)
fn bake_irradiance(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = multiple.irradiance_sizes;
    if (id.x >= n.x || id.y >= n.y) {
        return;
    }
    let texel = irradiance_texel(id.xy);
    var e = vec3<f32>(0.0);
    for (var k = 0u; k < multiple.direction_count; k = k + 1u) {
        let dir = direction(0u, k);
        e = e + incoming_radiance(texel.x, texel.y, texel.z, dir) * dir.mu * dir.solid_angle;
    }
    let index = id.x + n.x * id.y;
    irradiance_out[index] = vec4<f32>(e, 0.0);
    irradiance_total[index] = irradiance_total[index] + vec4<f32>(e, 0.0);
}
