// Hillaire 2020's multiple-scattering LUT Ψ(r, μs), linear in μs over [−1, 1] and in height
// over the atmosphere (psi_size² texels): at each texel the second-order radiance L₂ with
// isotropic phase gathered over the sphere (sunlit air and the sunlit ground along each
// direction) and the transfer f_ms (the fraction of isotropically scattered light scattered
// again); Ψ = L₂ / (1 − f_ms) sums the geometric series of every order ≥ 2 (W m⁻² sr⁻¹ nm⁻¹ per
// unit scattering coefficient, m). One invocation per texel; twin of psi_ms in
// baker/src/bake/multiple.rs. Needs bake_multiple.wgsl.

@group(2) @binding(4) var<storage, read_write> psi_out: array<vec4<f32>>;

// Sunlight transmittance to altitude h (sun raised to the horizon there): twin of
// Luts::sun_transmittance, with the altitude kept exact in f32.
fn sun_transmittance_at(r: f32, h: f32, mu_s: f32) -> vec3<f32> {
    if (bake.sun_attenuation == 0u) {
        return vec3<f32>(1.0);
    }
    return exp(-sky_optical_depth_to_top(r, max(mu_s, horizon_mu_at_altitude(h, bake.atmosphere.bottom_radius))));
}

@compute @workgroup_size(8, 8, 1)
fn bake_psi_ms(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = multiple.psi_size;
    if (id.x >= n || id.y >= n) {
        return;
    }
    let a = bake.atmosphere;
    let bottom = a.bottom_radius;
    let mu_s = -1.0 + 2.0 * f32(id.x) / f32(n - 1u);
    let h0 = clamp((a.top_radius - bottom) * f32(id.y) / f32(n - 1u), 1.0, a.top_radius - bottom - 1.0);
    let r = bottom + h0;
    let isotropic = 1.0 / (4.0 * MULTIPLE_PI);
    var l2 = vec3<f32>(0.0);
    var f_ms = vec3<f32>(0.0);
    for (var k = 0u; k < multiple.direction_count; k = k + 1u) {
        let dir = direction(id.y, k);
        var ray: InscatterTexel;
        ray.r = r;
        ray.h0 = h0;
        ray.mu = dir.mu;
        ray.mu_s = mu_s;
        ray.nu = direction_nu(dir, mu_s);
        ray.hits_ground = ray_hits_ground(r, dir.mu, bottom);
        if (ray.hits_ground) {
            ray.ray_length = distance_to_bottom(r, dir.mu, bottom);
        } else {
            ray.ray_length = distance_to_top(r, dir.mu, a.top_radius);
        }
        let d = ray.ray_length;
        let t_low = clamp(-r * dir.mu, 0.0, d);
        let tau_viewer = viewer_optical_depth(ray);
        var l = vec3<f32>(0.0);
        var f = vec3<f32>(0.0);
        for (var i = 0u; i < 2u * bake.view_nodes; i = i + 1u) {
            let node = view_ray_node(t_low, d, i);
            if (node.weight <= 0.0) {
                continue;
            }
            let y = ray_point(ray, tau_viewer, node.t);
            let fraction = sun_disk_visible_fraction(y.r, y.h, y.mu_s, bottom, a.sun_angular_radius);
            let sun = sun_transmittance_at(y.r, y.h, y.mu_s);
            let carried = node.weight * y.transmittance * (rayleigh_scattering_at(y.h) + mie_scattering_at(y.h));
            l = l + carried * a.solar_irradiance.xyz * sun * fraction * isotropic;
            f = f + carried;
        }
        if (ray.hits_ground) {
            let mu_ground = clamp((r * dir.mu + d) / bottom, -1.0, 1.0);
            let t = exp(-max(sky_optical_depth_to_top(bottom, -mu_ground) - tau_viewer, vec3<f32>(0.0)));
            let mu_s_ground = sun_mu_along_ray(r, mu_s, ray.nu, d, bottom);
            l = l + t * sky.ground_albedo / MULTIPLE_PI * direct_ground_irradiance(mu_s_ground);
        }
        l2 = l2 + l * dir.solid_angle * isotropic;
        f_ms = f_ms + f * dir.solid_angle * isotropic;
    }
    psi_out[id.x + n * id.y] = vec4<f32>(l2 / max(vec3<f32>(1.0) - f_ms, vec3<f32>(1e-6)), 0.0);
}
