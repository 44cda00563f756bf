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
    var inscatter: Inscatter;
    if (stores_per_metre(texel.hits_ground) && texel.ray_length <= 0.0) {
        inscatter = scattering_rate(a, texel.r, texel.mu_s, bake.samples.z, attenuate);
    } else {
        inscatter = single_scattering(a, texel.r, texel.mu, texel.mu_s, texel.nu, texel.ray_length,
                                      bake.samples.y, bake.samples.z, attenuate);
        if (stores_per_metre(texel.hits_ground)) {
            inscatter.rayleigh = inscatter.rayleigh / texel.ray_length;
            inscatter.mie = inscatter.mie / texel.ray_length;
        }
    }
    textureStore(rayleigh_out, id, vec4<f32>(inscatter.rayleigh, 0.0));
    textureStore(mie_out, id, vec4<f32>(inscatter.mie, 0.0));
}
