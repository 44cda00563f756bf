// Hillaire's LUT, step 1: what the Ψ pass (bake_psi_ms.wgsl) needs along each ray of its
// gathering spheres that does not depend on the sun. The rays from a height row of the Ψ table
// depend on their zenith band only (not on the azimuth nor the sun), so each ray's nodes serve
// the row's μs texels and the band's azimuths: per node its distance t, radius r_t, altitude
// h_t and its weight × the transmittance from the viewer × the scattering coefficient
// σ_R + σ_M (m⁻¹) there; per ray the transmittance to the ground (a ground ray) and the sum
// over its nodes (the transfer f_ms's part). Twin of the sun-independent part of psi_ms in
// baker/src/bake/multiple.rs. Needs bake_multiple.wgsl.
//
// `psi_rays_out` (a storage buffer indexed as a 3D table by psi_ray_index, y: zenith band, z:
// height row of the Ψ table): node i at x = 2i
// (w·T·σ_s, t) and 2i + 1 (r_t, h_t, 0, 1 for a node of a non-empty piece, else 0); at
// x = 4·view_nodes (T to the ground, the ray's length d; −1 for a ray to the top), at
// 4·view_nodes + 1 (Σ w·T·σ_s, 0). One invocation per (band, height row).

@group(2) @binding(4) var<storage, read_write> psi_rays_out: array<vec4<f32>>;

@compute @workgroup_size(8, 8, 1)
fn bake_psi_rays(@builtin(global_invocation_id) id: vec3<u32>) {
    let bands = multiple.direction_count / multiple.azimuths;
    if (id.x >= bands || id.y >= multiple.psi_size) {
        return;
    }
    let a = bake.atmosphere;
    let bottom = a.bottom_radius;
    let h0 = psi_row_altitude(id.y);
    let r = bottom + h0;
    let dir = direction(id.y, id.x * multiple.azimuths);
    var ray: InscatterTexel;
    ray.r = r;
    ray.h0 = h0;
    ray.mu = dir.mu;
    ray.mu_s = 0.0; // the nodes' μs are the Ψ pass's
    ray.nu = 0.0;
    ray.hits_ground = ray_hits_ground(r, dir.mu, bottom);
    if (ray.hits_ground) {
        ray.ray_length = distance_to_bottom(r, dir.mu, bottom);
    } else {
        ray.ray_length = distance_to_top(r, dir.mu, a.top_radius);
    }
    let d = ray.ray_length;
    let t_low = clamp(-r * dir.mu, 0.0, d);
    let tau_viewer = viewer_optical_depth(ray);
    let n = 2u * bake.view_nodes;
    var f = vec3<f32>(0.0);
    for (var i = 0u; i < n; i = i + 1u) {
        let node = view_ray_node(t_low, d, i);
        var carried = vec4<f32>(0.0);
        var at = vec4<f32>(0.0);
        if (node.weight > 0.0) {
            let y = ray_point(ray, tau_viewer, node.t);
            let c = node.weight * y.transmittance * (rayleigh_scattering_at(y.h) + mie_scattering_at(y.h));
            f = f + c;
            carried = vec4<f32>(c, node.t);
            at = vec4<f32>(y.r, y.h, 0.0, 1.0);
        }
        psi_rays_out[psi_ray_index(2u * i, id.x, id.y)] = carried;
        psi_rays_out[psi_ray_index(2u * i + 1u, id.x, id.y)] = at;
    }
    var ground = vec4<f32>(0.0, 0.0, 0.0, -1.0);
    if (ray.hits_ground) {
        let mu_ground = clamp((r * dir.mu + d) / bottom, -1.0, 1.0);
        ground = vec4<f32>(exp(-max(sky_optical_depth_to_top(bottom, -mu_ground) - tau_viewer, vec3<f32>(0.0))), d);
    }
    psi_rays_out[psi_ray_index(2u * n, id.x, id.y)] = ground;
    psi_rays_out[psi_ray_index(2u * n + 1u, id.x, id.y)] = vec4<f32>(f, 0.0);
}
