// Bake pass 2: phase-free single-scattering inscatter over (ν·μs, μ, r), Rayleigh and Mie
// into two 3D textures. One invocation per texel, integrating the view ray to the ground or
// the top with the sun's transmittance at each node.

@group(0) @binding(1) var rayleigh_out: texture_storage_3d<rgba32float, write>;
@group(0) @binding(2) var mie_out: texture_storage_3d<rgba32float, write>;

@compute @workgroup_size(8, 8, 1)
fn bake_inscatter(@builtin(global_invocation_id) id: vec3<u32>) {
    let s = bake.sizes.inscatter;
    if (id.x >= s.x * s.y || id.y >= s.z || id.z >= s.w) {
        return;
    }
    let a = bake.atmosphere;
    let texel = inscatter_texel(bake_planet(), id, bake.sizes);
    let attenuate = bake.samples.w == 1u;
    let scattered = single_scattering(a, texel.r, texel.h0, texel.mu, texel.mu_s, texel.nu, texel.ray_length,
                              bake.samples.y, bake.samples.z, attenuate);
    let reference_column = bake.reference_column.x;
    let p = bake_planet();
    var sun = vec3<f32>(1.0);
    if (texel.hits_ground && attenuate) {
        let mu_sun = sun_normalization_mu(p, texel.r, texel.mu_s);
        sun = exp(-optical_depth_to_top(a, texel.r, mu_sun, bake.samples.x));
    }
    let norm = inscatter_normalization(p, texel.r, texel.mu, texel.hits_ground, texel.ray_length,
                                       sun, reference_column, a.rayleigh_scattering.xyz);
    // Where the normalization is 0 (a zero-length ray), store its limit (see
    // inscatter_texel_value in baker/src/reference.rs).
    let rate = scattering_rate(a, texel.r, texel.mu_s, bake.samples.z, attenuate);
    var k = 1.0 / max(sun, vec3<f32>(MIN_SUN_TRANSMITTANCE));
    if (!texel.hits_ground) {
        k = vec3<f32>(reference_column / model_rayleigh_density(p, texel.r, reference_column));
    }
    var inscatter: Inscatter;
    inscatter.rayleigh = select(rate.rayleigh * k, scattered.rayleigh / max(norm, vec3<f32>(1e-37)), norm > vec3<f32>(0.0));
    inscatter.mie = select(rate.mie * k, scattered.mie / max(norm, vec3<f32>(1e-37)), norm > vec3<f32>(0.0));
    textureStore(rayleigh_out, id, vec4<f32>(inscatter.rayleigh, 0.0));
    textureStore(mie_out, id, vec4<f32>(inscatter.mie, 0.0));
}
