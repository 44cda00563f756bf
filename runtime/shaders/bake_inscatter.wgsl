// Bake pass 2: encoded single-scattering inscatter over (ν·μs, μ, r), Rayleigh and Mie into
// two 3D textures. One invocation per texel: the view ray is cut at its lowest point and at the
// planet's umbra and penumbra, each piece integrated by Gauss–Legendre in x with t = a + L·x²;
// the view ray's and the sun's transmittance to each node come from the optical-depth table of
// pass 1 (a storage buffer, optical_depth_buffer.wgsl, read with the runtime's interpolation).
// The twin of baker/src/bake/cpu.rs + quadrature.rs. Needs atmosphere, geometry, mapping,
// integrate (sun_visible_fraction), normalization, sky and bake_common.

@group(1) @binding(1) var rayleigh_out: texture_storage_3d<rgba32float, write>;
@group(1) @binding(2) var mie_out: texture_storage_3d<rgba32float, write>;

@compute @workgroup_size(8, 8, 1)
fn bake_single_scattering(@builtin(global_invocation_id) id: vec3<u32>) {
    let s = bake.sizes.inscatter;
    if (id.x >= s.x * s.y || id.y >= s.z || id.z >= s.w) {
        return;
    }
    let a = bake.atmosphere;
    let p = bake_planet();
    let bottom = a.bottom_radius;
    let texel = inscatter_texel(p, id, bake.sizes);
    let r = texel.r;
    let h0 = texel.h0;
    let mu = texel.mu;
    let mu_s = texel.mu_s;
    let nu = texel.nu;
    let d = max(texel.ray_length, MIN_RAY_LENGTH);
    let t_low = clamp(-r * mu, 0.0, d);

    // Cuts: 0, t*, the umbra's and penumbra's ends, d.
    var cuts: array<f32, 8>; // 0, t*, d and up to 4 cone ends
    cuts[0] = 0.0;
    cuts[1] = t_low;
    cuts[2] = d;
    var count = 3u;
    for (var side = 0u; side < 2u; side = side + 1u) {
        var alpha = a.sun_angular_radius;
        if (side == 1u) {
            alpha = -alpha;
        }
        let cone = shadow_cone_interval(r, h0, mu, mu_s, nu, bottom, d, alpha);
        if (cone.z > 0.0) {
            cuts[count] = cone.x;
            cuts[count + 1u] = cone.y;
            count = count + 2u;
        }
    }
    sort_cuts(&cuts, count);

    var mu_viewer = mu;
    if (texel.hits_ground) {
        mu_viewer = -mu;
    }
    let tau_viewer = sky_optical_depth_to_top(r, mu_viewer);
    var rayleigh = vec3<f32>(0.0);
    var mie = vec3<f32>(0.0);
    for (var piece = 0u; piece + 1u < count; piece = piece + 1u) {
        let pa = cuts[piece];
        let pb = cuts[piece + 1u];
        let length = pb - pa;
        if (length <= 0.0) {
            continue;
        }
        for (var i = 0u; i < bake.view_nodes; i = i + 1u) {
            let rule = bake.gauss_legendre[i];
            let x = rule.x;
            var t = pa + length * x * x;
            if (pb <= t_low) {
                t = pb - length * x * x;
            }
            let weight = rule.y * 2.0 * length * x;
            let r_t = max(radius_along_ray(r, mu, t), bottom);
            let h_t = max(altitude_along_ray_from(r, h0, mu, t, bottom), 0.0);
            let mu_s_t = sun_mu_along_ray(r, mu_s, nu, t, r_t);
            let fraction = sun_visible_fraction(a, r_t, h_t, mu_s_t);
            if (fraction <= 0.0) {
                continue;
            }
            var sun = vec3<f32>(1.0);
            if (bake.sun_attenuation == 1u) {
                sun = exp(-model_sun_optical_depth(r_t, h_t, mu_s_t, bottom));
            }
            let mu_t = clamp((r * mu + t) / r_t, -1.0, 1.0);
            var tau_view: vec3<f32>;
            if (texel.hits_ground) {
                tau_view = max(sky_optical_depth_to_top(r_t, -mu_t) - tau_viewer, vec3<f32>(0.0));
            } else {
                tau_view = max(tau_viewer - sky_optical_depth_to_top(r_t, mu_t), vec3<f32>(0.0));
            }
            let carried = weight * fraction * sun * exp(-tau_view);
            rayleigh = rayleigh + carried * profile_density(a.rayleigh_density, h_t);
            mie = mie + carried * profile_density(a.mie_density, h_t);
        }
    }
    rayleigh = rayleigh * a.rayleigh_scattering.xyz * a.solar_irradiance.xyz;
    mie = mie * a.mie_scattering.xyz * a.solar_irradiance.xyz;

    // A ray wholly in the umbra stores 0 whatever its model (encode_inscatter): skip the model.
    if (all(rayleigh == vec3<f32>(0.0)) && all(mie == vec3<f32>(0.0))) {
        textureStore(rayleigh_out, id, vec4<f32>(0.0));
        textureStore(mie_out, id, vec4<f32>(0.0));
        return;
    }
    // The vertical Rayleigh column c₀ is texel 0 of pass 1's column channel, as on load.
    let reference_column = sky_optical_depth_texel(0u, 0u, bake.sizes.optical_depth.x).a;
    let norm = inscatter_normalization(p, bake_normalization_model(reference_column), r, h0, mu, mu_s, nu,
                                       texel.hits_ground, texel.ray_length);
    textureStore(rayleigh_out, id, vec4<f32>(encode_inscatter(rayleigh, norm.rayleigh), 0.0));
    textureStore(mie_out, id, vec4<f32>(encode_inscatter(mie, norm.mie), 0.0));
}
