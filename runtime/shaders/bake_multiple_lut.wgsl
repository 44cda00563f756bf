// Hillaire's method, the multiple table: ∫ T(x→y)·σ_s(y)·Ψ(r_y, μs_y) dt along each texel's
// ray, σ_s = σ_R + σ_M, Ψ from bake_psi_ms.wgsl bilinear — the ray integral of
// bake_multiple_order.wgsl with another source, encoded the same way. One invocation per texel; twin of the
// MultipleMethod::Lut branch of bake_multiple_cpu (integrate_along_rays, PsiTable::lookup) in
// baker/src/bake/multiple.rs. Needs bake_multiple.wgsl.

@group(2) @binding(4) var<storage, read_write> radiance_out: array<vec4<f32>>;
@group(2) @binding(5) var<storage, read> psi_in: array<vec4<f32>>;
// The same radiance as a texture, which the irradiance pass reads as its `table_in`.
@group(2) @binding(6) var radiance_texture_out: texture_storage_3d<rgba32float, write>;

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
fn bake_multiple_lut(@builtin(global_invocation_id) id: vec3<u32>) {
    if (outside_multiple_table(id)) {
        return;
    }
    let texel = multiple_texel(id);
    let d = max(texel.ray_length, MIN_RAY_LENGTH);
    let t_low = clamp(-texel.r * texel.mu, 0.0, d);
    let tau_viewer = viewer_optical_depth(texel);
    var sum = vec3<f32>(0.0);
    for (var i = 0u; i < 2u * bake.view_nodes; i = i + 1u) {
        let node = view_ray_node(t_low, d, i);
        if (node.weight <= 0.0) {
            continue;
        }
        let y = ray_point(texel, tau_viewer, node.t);
        let source = (rayleigh_scattering_at(y.h) + mie_scattering_at(y.h)) * psi_lookup(y.h, y.mu_s);
        sum = sum + node.weight * y.transmittance * source;
    }
    let stored = vec4<f32>(encode_multiple(sum, sky_optical_depth_segment(texel.r, texel.mu, d, texel.hits_ground)), 0.0);
    radiance_out[multiple_index(id)] = stored;
    textureStore(radiance_texture_out, id, stored);
}
