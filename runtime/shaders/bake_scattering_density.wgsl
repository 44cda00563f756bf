// Multiple-scattering bake, step 2 of an order: the scattering density J_n = σ_R(h)·G_R +
// σ_M(h)·G_M over the multiple table's texels, stored as its two phase-weighted mean incoming
// radiances G_R = Σ P_R(ω·ω′)L(ω′)Δω′ / Σ P_R Δω′ and G_M (the same with P_M; W m⁻² sr⁻¹ nm⁻¹),
// in two 3D textures packed like the table (`density_rayleigh_out`, `density_mie_out`), from
// the incoming radiance of bake_incoming.wgsl; the order pass multiplies them by the exact σ at
// its nodes. Twin of scattering_density in baker/src/bake/multiple.rs. Needs
// bake_multiple.wgsl.
//
// One workgroup per (r, μs) pair and 64 of its (ν, μ) texels: workgroup (i, j, z) holds the
// texels (ν, μ) = flat % nν, flat / nν for flat = 64·i + the invocation's local index, at μs
// column j and height row z. The pair's incoming radiance and gathering sphere are then the
// same for every invocation of the workgroup, so the direction loop's reads are uniform (one
// load for the workgroup instead of one per invocation on a CPU driver such as lavapipe).
// Dispatched over invocations [8·⌈nν·nμ/64⌉, 8·nμs, nr].

@group(2) @binding(4) var density_rayleigh_out: texture_storage_3d<rgba32float, write>;
@group(2) @binding(5) var incoming_in: texture_2d<f32>;
@group(2) @binding(6) var density_mie_out: texture_storage_3d<rgba32float, write>;
// The gathering sphere of each height row (y) as texels (ω′ in the sun's frame, solid angle).
@group(2) @binding(7) var gathering_vectors: texture_2d<f32>;

@compute @workgroup_size(8, 8, 1)
fn bake_scattering_density(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) local: u32) {
    let s = multiple.grid.inscatter;
    let flat = group.x * 64u + local;
    let inside = flat < s.x * s.z;
    // Texels past the table's end compute the last texel again and store nothing.
    let f = min(flat, s.x * s.z - 1u);
    let mu_s_index = group.y;
    let row = group.z;
    let id = vec3<u32>((f % s.x) * s.y + mu_s_index, f / s.x, row);
    let t = multiple_texel(id);
    let pair = row * s.y + mu_s_index;
    // The view direction in the sun's frame: azimuth from ν = sinθ sinθs cosφ + μ μs.
    let sin_view = sqrt(max(1.0 - t.mu * t.mu, 0.0));
    let sin_sun = sqrt(max(1.0 - t.mu_s * t.mu_s, 0.0));
    var cos_phi = 1.0;
    if (sin_view * sin_sun > 1e-12) {
        cos_phi = clamp((t.nu - t.mu * t.mu_s) / (sin_view * sin_sun), -1.0, 1.0);
    }
    let sin_phi = sqrt(max(1.0 - cos_phi * cos_phi, 0.0));
    var sum_r = 0.0;
    var sum_m = 0.0;
    var jr = vec3<f32>(0.0);
    var jm = vec3<f32>(0.0);
    let n = multiple.direction_count;
    let view = vec3<f32>(sin_view * cos_phi, sin_view * sin_phi, t.mu);
    // The directions are the sphere's half with azimuth in (0, π) (gpu_multiple.rs's
    // azimuth_half): each stands for itself and its mirror (y → −y), whose incoming radiance is
    // the same.
    for (var k = 0u; k < n; k = k + 1u) {
        let dir = textureLoad(gathering_vectors, vec2<u32>(k, row), 0);
        let l = textureLoad(incoming_in, vec2<u32>(pair, k), 0).rgb;
        let cos = clamp(dot(view, dir.xyz), -1.0, 1.0);
        let cos_mirror = clamp(dot(view, dir.xyz * vec3<f32>(1.0, -1.0, 1.0)), -1.0, 1.0);
        let p_r = (rayleigh_phase(cos) + rayleigh_phase(cos_mirror)) * dir.w;
        let p_m = (sky_mie_phase(cos) + sky_mie_phase(cos_mirror)) * dir.w;
        sum_r = sum_r + p_r;
        sum_m = sum_m + p_m;
        jr = jr + p_r * l;
        jm = jm + p_m * l;
    }
    var g_m = vec3<f32>(0.0);
    if (sum_m > 0.0 && SKYLUT_HAS_MIE) {
        g_m = jm / sum_m;
    }
    if (inside) {
        textureStore(density_rayleigh_out, id, vec4<f32>(jr / sum_r, 0.0));
        textureStore(density_mie_out, id, vec4<f32>(g_m, 0.0));
    }
}
