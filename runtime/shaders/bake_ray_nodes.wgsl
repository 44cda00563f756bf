// Multiple-scattering bake, once per bake before the ray integrals: what the ray integral of
// every order (bake_multiple_order.wgsl) and of Hillaire's LUT (bake_multiple_lut.wgsl) needs
// at each node of each ray of the multiple table that does not depend on the sun. A texel's ray
// (r, μ, its length, whether it hits the ground) depends on its μ row and height row only, so
// the 2·bake.view_nodes nodes of one ray serve the table's ν·μs texels of that (μ, r) and
// every order: per node the node's distance t, radius r_t and altitude h_t, the table
// coordinates u_mu, u_r there, and the node's weight × the transmittance from the viewer ×
// the Rayleigh and Mie scattering coefficients (m⁻¹) at h_t — one optical-depth lookup and the
// density profiles per node and bake instead of per texel, node and order. Twin of the
// sun-independent part of integrate_along_rays in baker/src/bake/multiple.rs. Needs
// bake_multiple.wgsl.
//
// `ray_nodes_out` (a storage buffer indexed as a 3D table by ray_node_index, x: 3 entries per
// node then one for the ray, y: μ row, z: height row; see ray_node_data in bake_multiple.wgsl): node i at x = 3i (w·T·σ_R, t), 3i + 1 (w·T·σ_M, r_t),
// 3i + 2 (u_mu, u_r, h_t, 1 for a node of a non-empty piece, else 0); x = 3·2·view_nodes holds
// the optical depth of the whole ray (what the table is normalized by). One invocation per
// (node or the whole ray, μ row, height row): [2·view_nodes + 1, nμ, nr].

@group(2) @binding(4) var<storage, read_write> ray_nodes_out: array<vec4<f32>>;

@compute @workgroup_size(8, 8, 1)
fn bake_ray_nodes(@builtin(global_invocation_id) id: vec3<u32>) {
    let s = multiple.grid.inscatter;
    let n = 2u * bake.view_nodes;
    if (id.x > n || id.y >= s.z || id.z >= s.w) {
        return;
    }
    // The ray of the (μ, r) texels: that of ν·μs column 0.
    let texel = multiple_texel(vec3<u32>(0u, id.y, id.z));
    let d = max(texel.ray_length, MIN_RAY_LENGTH);
    if (id.x == n) {
        var tau: vec3<f32>;
        if (texel.hits_ground) {
            tau = ground_ray_optical_depth(sky_normalization_model(), sky.planet, texel.r, texel.h0, texel.mu, d);
        } else {
            tau = sky_optical_depth_segment(texel.r, texel.mu, d, false);
        }
        ray_nodes_out[ray_node_index(3u * n, id.y, id.z)] = vec4<f32>(tau, 0.0);
        return;
    }
    let t_low = clamp(-texel.r * texel.mu, 0.0, d);
    let node = view_ray_node(t_low, d, id.x);
    var a = vec4<f32>(0.0);
    var b = vec4<f32>(0.0);
    var c = vec4<f32>(0.0);
    if (node.weight > 0.0) {
        let y = ray_point(texel, viewer_optical_depth(texel), node.t);
        let u = multiple_uvwz(y.r, y.h, y.mu, 0.0, 0.0, texel.hits_ground);
        let carried = node.weight * y.transmittance;
        a = vec4<f32>(carried * rayleigh_scattering_at(y.h), node.t);
        b = vec4<f32>(carried * mie_scattering_at(y.h), y.r);
        c = vec4<f32>(u.z, u.w, y.h, 1.0);
    }
    ray_nodes_out[ray_node_index(3u * id.x, id.y, id.z)] = a;
    ray_nodes_out[ray_node_index(3u * id.x + 1u, id.y, id.z)] = b;
    ray_nodes_out[ray_node_index(3u * id.x + 2u, id.y, id.z)] = c;
}
