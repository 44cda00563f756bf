// Hillaire 2020's multiple-scattering LUT Ψ(r, μs), linear in μs over [−1, 1] and in height
// over the atmosphere (psi_size² texels): at each texel the second-order radiance L₂ with
// isotropic phase gathered over the sphere (sunlit air and the sunlit ground along each
// direction) and the transfer f_ms (the fraction of isotropically scattered light scattered
// again); Ψ = L₂ / (1 − f_ms) sums the geometric series of every order ≥ 2 (W m⁻² sr⁻¹ nm⁻¹ per
// unit scattering coefficient, m). The sun-independent part of each ray (its nodes' weight ×
// transmittance × σ_s, the ground's transmittance) comes from bake_psi_rays.wgsl's
// `psi_rays`, one ray per zenith band of the row's sphere, whose half with azimuth in (0, π)
// is bound as `directions` (each direction counted twice: gpu_multiple.rs's azimuth_half).
// One invocation per texel; twin of psi_ms in baker/src/bake/multiple.rs. Needs
// bake_multiple.wgsl.

@group(2) @binding(4) var<storage, read_write> psi_out: array<vec4<f32>>;
@group(2) @binding(6) var<storage, read> psi_rays: array<vec4<f32>>;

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
    let r = bottom + psi_row_altitude(id.y);
    let isotropic = 1.0 / (4.0 * MULTIPLE_PI);
    let nodes = 2u * bake.view_nodes;
    let bands = multiple.direction_count / multiple.azimuths;
    var l2 = vec3<f32>(0.0);
    var f_ms = vec3<f32>(0.0);
    for (var band = 0u; band < bands; band = band + 1u) {
        let ground = psi_rays[psi_ray_index(2u * nodes, band, id.y)];
        let f = psi_rays[psi_ray_index(2u * nodes + 1u, band, id.y)].rgb;
        for (var k = band * multiple.azimuths; k < (band + 1u) * multiple.azimuths; k = k + 1u) {
            let dir = direction(id.y, k);
            let nu = direction_nu(dir, mu_s);
            var l = vec3<f32>(0.0);
            for (var i = 0u; i < nodes; i = i + 1u) {
                let at = psi_rays[psi_ray_index(2u * i + 1u, band, id.y)];
                if (at.w == 0.0) {
                    continue;
                }
                let carried = psi_rays[psi_ray_index(2u * i, band, id.y)];
                let mu_s_t = sun_mu_along_ray(r, mu_s, nu, carried.w, at.x);
                let fraction = sun_disk_visible_fraction(at.x, at.y, mu_s_t, bottom, a.sun_angular_radius);
                l = l + carried.rgb * sun_transmittance_at(at.x, at.y, mu_s_t) * fraction;
            }
            l = l * a.solar_irradiance.xyz * isotropic;
            if (ground.w >= 0.0) {
                let mu_s_ground = sun_mu_along_ray(r, mu_s, nu, ground.w, bottom);
                l = l + ground.rgb * sky.ground_albedo / MULTIPLE_PI * direct_ground_irradiance(mu_s_ground);
            }
            l2 = l2 + l * dir.solid_angle * isotropic;
            f_ms = f_ms + f * dir.solid_angle * isotropic;
        }
    }
    psi_out[id.x + n * id.y] = vec4<f32>(l2 / max(vec3<f32>(1.0) - f_ms, vec3<f32>(1e-6)), 0.0);
}
