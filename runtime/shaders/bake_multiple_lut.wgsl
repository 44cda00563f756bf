// Hillaire's method, the multiple table: ∫ T(x→y)·σ_s(y)·Ψ(r_y, μs_y) dt along each texel's
// ray, σ_s = σ_R + σ_M, Ψ from bake_psi_ms.wgsl bilinear — the ray integral of
// bake_multiple_order.wgsl with another source (its sun-independent part from
// bake_ray_nodes.wgsl), encoded the same way. One invocation per texel (ray_pass_texel_id); twin of the
// MultipleMethod::Lut branch of bake_multiple_cpu (integrate_along_rays, PsiTable::lookup) in
// baker/src/bake/multiple.rs. Needs bake_multiple.wgsl.

@group(2) @binding(4) var<storage, read_write> radiance_out: array<vec4<f32>>;
@group(2) @binding(5) var<storage, read> psi_in: array<vec4<f32>>;
// The same radiance as a texture, which the irradiance pass reads as its `table_in`.
@group(2) @binding(6) var radiance_texture_out: texture_storage_3d<rgba32float, write>;
// bake_ray_nodes.wgsl's nodes of each (μ, r) ray.

// Ψ at altitude h and sun zenith cosine mu_s, bilinear: twin of PsiTable::lookup.
fn psi_lookup(h: f32, mu_s: f32) -> vec3<f32> {
    let n = multiple.psi_size;
    let top = f32(n - 1u);
    let x = clamp((mu_s + 1.0) * 0.5 * top, 0.0, top);
    let y = clamp(h / (bake.atmosphere.top_radius - bake.atmosphere.bottom_radius) * top, 0.0, top);
    let x0 = min(u32(floor(x)), n - 2u);
    let y0 = min(u32(floor(y)), n - 2u);
    let fx = x - f32(x0);
    let fy = y - f32(y0);
    let a = mix(psi_in[x0 + n * y0].rgb, psi_in[x0 + 1u + n * y0].rgb, fx);
    let b = mix(psi_in[x0 + n * (y0 + 1u)].rgb, psi_in[x0 + 1u + n * (y0 + 1u)].rgb, fx);
    return mix(a, b, fy);
}

@compute @workgroup_size(8, 8, 1)
fn bake_multiple_lut(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) local: u32) {
    let id = ray_pass_texel_id(group, local);
    if (outside_multiple_table(id)) {
        return;
    }
    let texel = multiple_texel(id);
    var sum = vec3<f32>(0.0);
    for (var i = 0u; i < 2u * bake.view_nodes; i = i + 1u) {
        let node = ray_node_data(i, id.y, id.z);
        if (!node.live) {
            continue;
        }
        let mu_s = sun_mu_along_ray(texel.r, texel.mu_s, texel.nu, node.t, node.r);
        sum = sum + (node.rayleigh + node.mie) * psi_lookup(node.h, mu_s);
    }
    let stored = vec4<f32>(encode_multiple(sum, ray_optical_depth(id.y, id.z)), 0.0);
    radiance_out[multiple_index(id)] = stored;
    textureStore(radiance_texture_out, id, stored);
}
