// Multiple-scattering bake, step 3 of an order: the order-n radiance L_n = ∫ T(x→y)·J_n(y) dt
// along each texel's ray (Gauss–Legendre pieces split at the lowest point; T from the
// optical-depth table; J_n = σ_R(h)·G_R + σ_M(h)·G_M with the gathered radiances interpolated
// in their table, bound as `table_in`, and the exact σ at the node), encoded for the table
// (divided by the ray's opacity) and written to `order_out` and added to `total`. One invocation per texel; twin of integrate_along_rays
// with the density lookup in baker/src/bake/multiple.rs. Needs bake_multiple.wgsl.

@group(2) @binding(4) var<storage, read_write> order_out: array<vec4<f32>>;
@group(2) @binding(5) var<storage, read_write> total: array<vec4<f32>>;

@compute @workgroup_size(8, 8, 1)
fn bake_multiple_order(@builtin(global_invocation_id) id: vec3<u32>) {
    if (outside_multiple_table(id)) {
        return;
    }
    let p = bake_planet();
    let texel = multiple_texel(id);
    let d = max(texel.ray_length, MIN_RAY_LENGTH);
    let t_low = clamp(-texel.r * texel.mu, 0.0, d);
    let tau_viewer = viewer_optical_depth(texel);
    var sum = vec3<f32>(0.0);
    for (var i = 0u; i < 2u * bake.view_nodes; i = i + 1u) {
        let node = view_ray_node(t_low, d, i);
        if (node.weight <= 0.0) {
            continue;
        }
        let y = ray_point(texel, tau_viewer, node.t);
        let u = multiple_uvwz(y.r, y.h, y.mu, y.mu_s, texel.nu, texel.hits_ground);
        let g = table_4d_pair(u, 2u);
        let j = rayleigh_scattering_at(y.h) * g.first + mie_scattering_at(y.h) * g.second;
        sum = sum + node.weight * y.transmittance * j;
    }
    let stored = vec4<f32>(encode_multiple(sum, sky_optical_depth_segment(texel.r, texel.mu, d, texel.hits_ground)), 0.0);
    let index = multiple_index(id);
    order_out[index] = stored;
    total[index] = total[index] + stored;
}
