// Bake pass 2: encoded single-scattering inscatter over (ν·μs, μ, r), Rayleigh and Mie into
// two 3D textures, in two dispatches:
// - 2a (bake_view_profile), one invocation per (μ, r) row: the row's view ray's optical depth
//   from the viewer, integrated along the ray once at VIEW_PROFILE_INTERVALS + 1 samples per
//   side of its lowest point, into a storage buffer;
// - 2b (bake_single_scattering), one invocation per texel: the view ray is cut at its lowest
//   point and at the planet's umbra and penumbra, each piece outside the umbra (where no
//   node sees the sun) integrated by Gauss–Legendre in x with t = a + L·x²; the sun's
//   transmittance to each node comes from the optical-depth table of pass 1 (a storage
//   buffer, optical_depth_buffer.wgsl, read with the runtime's interpolation), the view ray's
//   from the row's profile (linear between its samples).
// The twin of baker/src/bake/cpu.rs + quadrature.rs. Needs atmosphere, geometry, mapping,
// integrate (sun_visible_fraction), normalization, sky and bake_common.

@group(1) @binding(1) var rayleigh_out: texture_storage_3d<rgba32float, write>;
@group(1) @binding(2) var mie_out: texture_storage_3d<rgba32float, write>;
// The view-ray profiles of pass 2a, read by pass 2b.
@group(1) @binding(3) var<storage, read_write> view_profile: array<vec4<f32>>;

// Intervals per side of a view ray's profile: samples at x = k/VIEW_PROFILE_INTERVALS with
// t = t* ∓ L·x², as the pieces' nodes crowd. Set by the bake from
// skylut_baker::bake::quadrature::VIEW_PROFILE_INTERVALS (pipeline constant).
override VIEW_PROFILE_INTERVALS: u32 = 256u;

// The first sample of side `side` (0: before the lowest point t*, 1: after it) of the profile of
// the view ray of inscatter row (mu_index, r_index).
fn view_profile_base(mu_index: u32, r_index: u32, side: u32) -> u32 {
    return ((r_index * bake.sizes.inscatter.z + mu_index) * 2u + side) * (VIEW_PROFILE_INTERVALS + 1u);
}

// The view ray's geometry shared by both passes: its length d (floored) and its lowest point t*.
struct ViewRay {
    d: f32,
    t_low: f32,
}

fn view_ray(texel: InscatterTexel) -> ViewRay {
    var out: ViewRay;
    out.d = max(texel.ray_length, MIN_RAY_LENGTH);
    out.t_low = clamp(-texel.r * texel.mu, 0.0, out.d);
    return out;
}

// dτ/dx (per channel) of the view ray's optical depth at sample x of one side of its lowest
// point (t = t* ∓ L·x², dt/dx = 2L·x): the extinction there times the Jacobian.
fn view_extinction_dx(texel: InscatterTexel, ray: ViewRay, side: u32, x: f32) -> vec3<f32> {
    var length = ray.d - ray.t_low;
    var t = ray.t_low + length * x * x;
    if (side == 0u) {
        length = ray.t_low;
        t = ray.t_low - length * x * x;
    }
    let h = max(altitude_along_ray_from(texel.r, texel.h0, texel.mu, t, bake.atmosphere.bottom_radius), 0.0);
    return extinction_at(bake.atmosphere, h) * 2.0 * length * x;
}

// Pass 2a: the optical depth from the viewer along each inscatter row's view ray (the same for
// all its sun texels) at VIEW_PROFILE_INTERVALS + 1 samples per side of its lowest point,
// integrated along the ray by Simpson's rule over the samples (the one-interval form
// Δx/12·(5f₀ + 8f₁ − f₂) at odd samples): side 0 from the viewer (x = 1) down to t* (x = 0),
// then side 1 from t* on. One invocation per row; twin of
// skylut_baker::bake::quadrature::ViewProfile::new.
@compute @workgroup_size(8, 8, 1)
fn bake_view_profile(@builtin(global_invocation_id) id: vec3<u32>) {
    let s = bake.sizes.inscatter;
    if (id.x >= s.z || id.y >= s.w) {
        return;
    }
    let texel = inscatter_texel(bake_planet(), vec3<u32>(0u, id.x, id.y), bake.sizes);
    let ray = view_ray(texel);
    let n = VIEW_PROFILE_INTERVALS;
    let dx = 1.0 / f32(n);
    var tau = vec3<f32>(0.0);
    for (var side = 0u; side < 2u; side = side + 1u) {
        let base = view_profile_base(id.x, id.y, side);
        // Sample j of the walk is x = k/n with k = n − j on side 0 (walked from the viewer)
        // and k = j on side 1.
        var k0 = 0u;
        if (side == 0u) {
            k0 = n;
        }
        view_profile[base + k0] = vec4<f32>(tau, 0.0);
        var f0 = view_extinction_dx(texel, ray, side, f32(k0) * dx);
        for (var j = 1u; j < n; j = j + 2u) {
            var k1 = j;
            var k2 = j + 1u;
            if (side == 0u) {
                k1 = n - j;
                k2 = n - j - 1u;
            }
            let f1 = view_extinction_dx(texel, ray, side, f32(k1) * dx);
            let f2 = view_extinction_dx(texel, ray, side, f32(k2) * dx);
            view_profile[base + k1] = vec4<f32>(tau + dx / 12.0 * (5.0 * f0 + 8.0 * f1 - f2), 0.0);
            tau = tau + dx / 3.0 * (f0 + 4.0 * f1 + f2);
            view_profile[base + k2] = vec4<f32>(tau, 0.0);
            f0 = f2;
        }
    }
}

// The view ray's optical depth to distance t from its profile (linear in x between samples).
fn view_optical_depth(mu_index: u32, r_index: u32, ray: ViewRay, t: f32) -> vec3<f32> {
    var side = 1u;
    var s = 0.0;
    if (t < ray.t_low) {
        side = 0u;
        s = (ray.t_low - t) / ray.t_low;
    } else if (ray.d > ray.t_low) {
        s = (t - ray.t_low) / (ray.d - ray.t_low);
    }
    let x = sqrt(clamp(s, 0.0, 1.0)) * f32(VIEW_PROFILE_INTERVALS);
    let i = min(u32(x), VIEW_PROFILE_INTERVALS - 1u);
    let f = x - f32(i);
    let base = view_profile_base(mu_index, r_index, side) + i;
    return mix(view_profile[base].rgb, view_profile[base + 1u].rgb, f);
}

@compute @workgroup_size(8, 8, 1)
fn bake_single_scattering(@builtin(global_invocation_id) invocation: vec3<u32>) {
    let s = bake.sizes.inscatter;
    if (invocation.y >= s.x * s.y || invocation.x >= s.z || invocation.z >= s.w) {
        return;
    }
    // Invocation x is the view zenith μ, y the sun (ν-major: y = μs_index·Nν + ν_index, texel
    // x = ν_index·Nμs + μs_index), so lavapipe's SIMD lanes, consecutive in x, take neighbouring
    // view rays of one sun: their rays cross the shadow at nearly the same places and take the
    // same pieces. Lavapipe runs a branch for all lanes whenever any lane takes it, and a
    // loop while any lane is in it, so similar lanes waste less: 10 % less CPU time than lanes
    // across ν, which were 4 % faster than lanes across μs.
    let id = vec3<u32>((invocation.y % s.x) * s.y + invocation.y / s.x, invocation.x, invocation.z);
    let a = bake.atmosphere;
    let p = bake_planet();
    let bottom = a.bottom_radius;
    let texel = inscatter_texel(p, id, bake.sizes);
    let r = texel.r;
    let h0 = texel.h0;
    let mu = texel.mu;
    let mu_s = texel.mu_s;
    let nu = texel.nu;
    let ray = view_ray(texel);
    let d = ray.d;
    let t_low = ray.t_low;

    // Cuts: 0, t*, the umbra's and penumbra's ends, d.
    var cuts: array<f32, 8>; // 0, t*, d and up to 4 cone ends
    cuts[0] = 0.0;
    cuts[1] = t_low;
    cuts[2] = d;
    let cones = shadow_cones(r, h0, mu, mu_s, nu, bottom, d, a.sun_angular_radius);
    let count = add_cone_cuts(&cuts, 3u, cones);
    let umbra = cones.umbra;
    // The pieces [umbra_first, umbra_end) lie in the umbra, where no node sees the sun: the
    // loop below steps over them rather than meeting them (see sort_distinct_cuts).
    var umbra_first = 0u;
    var umbra_end = 0u;
    if (umbra.z > 0.0) {
        for (var i = 0u; i < count; i = i + 1u) {
            if (cuts[i] == umbra.x) {
                umbra_first = i;
            }
            if (cuts[i] == umbra.y) {
                umbra_end = i;
            }
        }
    }
    let pieces = count - 1u - (umbra_end - umbra_first);

    var rayleigh = vec3<f32>(0.0);
    var mie = vec3<f32>(0.0);
    for (var j = 0u; j < pieces; j = j + 1u) {
        var piece = j;
        if (j >= umbra_first) {
            piece = j + umbra_end - umbra_first;
        }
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
            let tau_view = view_optical_depth(id.y, id.z, ray, t);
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
