// Multiple-scattering bake, step 1 of an order: the incoming radiance of the previous order at
// each (r, μs) pair of the multiple table (its height rows and sun-zenith columns) from each
// direction of the gathering sphere — the source (single scattering or `table_in`) plus the
// ground's reflection of the bounce's irradiance. It does not depend on the view, so it is
// computed once per pair, not per texel. One invocation per (direction, μs, r); twin of the
// `incoming_by_pair` step of scattering_density in baker/src/bake/multiple.rs. Needs
// bake_multiple.wgsl.

@group(2) @binding(4) var incoming_out: texture_storage_2d<rgba32float, write>;

@compute @workgroup_size(8, 8, 1)
fn bake_incoming(@builtin(global_invocation_id) id: vec3<u32>) {
    let s = multiple.grid.inscatter;
    if (id.x >= multiple.direction_count || id.y >= s.y || id.z >= s.w) {
        return;
    }
    // The pair's (r, μs) are those of texel (μs column id.y of ν slice 0, μ row 0, r row id.z).
    let texel = multiple_texel(vec3<u32>(id.y, 0u, id.z));
    let pair = id.z * s.y + id.y;
    let l = incoming_radiance(texel.r, texel.h0, texel.mu_s, direction(id.z, id.x));
    // x: the pair, y: the direction (a 2D texture, read with textureLoad by the density pass).
    textureStore(incoming_out, vec2<u32>(pair, id.x), vec4<f32>(l, 0.0));
}
