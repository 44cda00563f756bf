// Multiple-scattering bake, step 2 of an order: the scattering density J_n = σ_R(h)·G_R +
// σ_M(h)·G_M over the multiple table's texels, stored as its two phase-weighted mean incoming
// radiances G_R = Σ P_R(ω·ω′)L(ω′)Δω′ / Σ P_R Δω′ and G_M (the same with P_M; W m⁻² sr⁻¹ nm⁻¹),
// interleaved per texel (G_R at 2i, G_M at 2i + 1), from the incoming radiance of
// bake_incoming.wgsl; the order pass multiplies them by the exact σ at its nodes. One
// invocation per texel; twin of scattering_density in baker/src/bake/multiple.rs. Needs
// bake_multiple.wgsl.

@group(2) @binding(4) var<storage, read_write> density_out: array<vec4<f32>>;
@group(2) @binding(5) var<storage, read> incoming_in: array<vec4<f32>>;

@compute @workgroup_size(8, 8, 1)
fn bake_scattering_density(@builtin(global_invocation_id) id: vec3<u32>) {
    if (outside_multiple_table(id)) {
        return;
    }
    let s = multiple.grid.inscatter;
    let t = multiple_texel(id);
    let pair = id.z * s.y + id.x % s.y;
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
    for (var k = 0u; k < n; k = k + 1u) {
        let dir = direction(id.z, k);
        let l = incoming_in[k * s.y * s.w + pair].rgb;
        let cos = clamp(sin_view * dir.sin * (cos_phi * dir.cos_phi + sin_phi * dir.sin_phi) + t.mu * dir.mu, -1.0, 1.0);
        let p_r = rayleigh_phase(cos) * dir.solid_angle;
        let p_m = sky_mie_phase(cos) * dir.solid_angle;
        sum_r = sum_r + p_r;
        sum_m = sum_m + p_m;
        jr = jr + p_r * l;
        jm = jm + p_m * l;
    }
    var g_m = vec3<f32>(0.0);
    if (sum_m > 0.0 && SKYLUT_HAS_MIE) {
        g_m = jm / sum_m;
    }
    let index = multiple_index(id);
    density_out[2u * index] = vec4<f32>(jr / sum_r, 0.0);
    density_out[2u * index + 1u] = vec4<f32>(g_m, 0.0);
}
