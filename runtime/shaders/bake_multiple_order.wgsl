// Multiple-scattering bake, step 3 of an order: the order-n radiance L_n = ∫ T(x→y)·J_n(y) dt
// along each texel's ray (Gauss–Legendre pieces split at the lowest point; T from the
// optical-depth table; J_n = σ_R(h)·G_R + σ_M(h)·G_M with the gathered radiances interpolated
// in their tables, the textures `density_rayleigh` and `density_mie` of
// bake_scattering_density.wgsl, and the exact σ at the node), encoded for the table (divided
// by the ray's opacity) and written to `order_out` and added to `total`. The sun-independent
// part of each node (weight × T × σ, the table coordinates over μ and r) comes from
// bake_ray_nodes.wgsl's `ray_nodes`. One invocation per texel (ray_pass_texel_id); twin of
// integrate_along_rays with the density lookup in baker/src/bake/multiple.rs. Needs
// bake_multiple.wgsl.

@group(2) @binding(4) var order_out: texture_storage_3d<rgba32float, write>;
@group(2) @binding(5) var<storage, read_write> total: array<vec4<f32>>;
@group(2) @binding(6) var density_rayleigh: texture_3d<f32>;
@group(2) @binding(7) var density_mie: texture_3d<f32>;
@group(2) @binding(8) var ray_nodes_in: texture_3d<f32>;

@compute @workgroup_size(8, 8, 1)
fn bake_multiple_order(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) local: u32) {
    let id = ray_pass_texel_id(group, local);
    if (outside_multiple_table(id)) {
        return;
    }
    let texel = multiple_texel(id);
    let nu = nu_pair(clamp((texel.nu + 1.0) / 2.0, 0.0, 1.0), multiple.grid.inscatter.x);
    var sum = vec3<f32>(0.0);
    for (var i = 0u; i < 2u * bake.view_nodes; i = i + 1u) {
        let node = ray_node_data(ray_nodes_in, i, id.y, id.z);
        if (!node.live) {
            continue;
        }
        let mu_s = sun_mu_along_ray(texel.r, texel.mu_s, texel.nu, node.t, node.r);
        let u = vec4<f32>(0.0, multiple_u_mu_s(mu_s), node.u_mu, node.u_r);
        let g = table_4d_textures(density_rayleigh, density_mie, SKYLUT_HAS_MIE, nu, u);
        sum = sum + node.rayleigh * g.first + node.mie * g.second;
    }
    let stored = vec4<f32>(encode_multiple(sum, ray_optical_depth(ray_nodes_in, id.y, id.z)), 0.0);
    textureStore(order_out, id, stored);
    let index = multiple_index(id);
    total[index] = total[index] + stored;
}
