// Multiple-scattering bake, step 2 of an order: the scattering density J_n = σ_R(h)·G_R +
// σ_M(h)·G_M over the multiple table's texels, stored as its two phase-weighted mean incoming
// radiances G_R = Σ P_R(ω·ω′)L(ω′)Δω′ / Σ P_R Δω′ and G_M (the same with P_M; W m⁻² sr⁻¹ nm⁻¹),
// in two storage buffers packed like the table (`density_rayleigh_out`, `density_mie_out`), from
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

// G_R and G_M as storage buffers, texel (x, y, z) of the table's packing at x + w·(y + h·z)
// (lavapipe reads a buffer faster than a texture; the order passes read them ~400 times a texel).
@group(2) @binding(4) var<storage, read_write> density_rayleigh_out: array<vec4<f32>>;
@group(2) @binding(5) var incoming_in: texture_2d<f32>;
@group(2) @binding(6) var<storage, read_write> density_mie_out: array<vec4<f32>>;
// The zenith bands of each height row's (y) half sphere: (sinθ′, μ′, each direction's solid
// angle, 0).
@group(2) @binding(7) var gathering_bands: texture_2d<f32>;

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
    // The directions are the sphere's half with azimuth φ′ in (0, π) (gpu_multiple.rs's
    // azimuth_half), each standing for itself and its mirror −φ′, whose incoming radiance is
    // the same: cosines with the view sinθ sinθ′ cos(φ ∓ φ′) + μ μ′. The azimuths are
    // φ′_j = (j + ½)·Δ, Δ = π/azimuths, so cos(φ ∓ φ′_j) follow by rotating by ∓Δ per step
    // (f32 rounding grows ~10⁻⁷ a step: ≤ 10⁻⁵ in the cosine for 64 bands).
    let azimuths = multiple.azimuths;
    let bands = n / azimuths;
    let step = MULTIPLE_PI / f32(azimuths);
    let c_step = cos(step);
    let s_step = sin(step);
    let c_half = cos(0.5 * step);
    let s_half = sin(0.5 * step);
    for (var band = 0u; band < bands; band = band + 1u) {
        let b = textureLoad(gathering_bands, vec2<u32>(band, row), 0);
        let across = sin_view * b.x;
        let along = t.mu * b.y;
        // cos and sin of φ − φ′_0 and of φ + φ′_0.
        var c_minus = cos_phi * c_half + sin_phi * s_half;
        var s_minus = sin_phi * c_half - cos_phi * s_half;
        var c_plus = cos_phi * c_half - sin_phi * s_half;
        var s_plus = sin_phi * c_half + cos_phi * s_half;
        for (var j = 0u; j < azimuths; j = j + 1u) {
            let l = textureLoad(incoming_in, vec2<u32>(pair, band * azimuths + j), 0).rgb;
            let cos = clamp(across * c_minus + along, -1.0, 1.0);
            let cos_mirror = clamp(across * c_plus + along, -1.0, 1.0);
            let p_r = (rayleigh_phase(cos) + rayleigh_phase(cos_mirror)) * b.z;
            let p_m = (sky_mie_phase(cos) + sky_mie_phase(cos_mirror)) * b.z;
            sum_r = sum_r + p_r;
            sum_m = sum_m + p_m;
            jr = jr + p_r * l;
            jm = jm + p_m * l;
            let c_m = c_minus * c_step + s_minus * s_step;
            s_minus = s_minus * c_step - c_minus * s_step;
            c_minus = c_m;
            let c_p = c_plus * c_step - s_plus * s_step;
            s_plus = s_plus * c_step + c_plus * s_step;
            c_plus = c_p;
        }
    }
    var g_m = vec3<f32>(0.0);
    if (sum_m > 0.0 && SKYLUT_HAS_MIE) {
        g_m = jm / sum_m;
    }
    if (inside) {
        let at = id.x + s.x * s.y * (id.y + s.z * id.z);
        density_rayleigh_out[at] = vec4<f32>(jr / sum_r, 0.0);
        density_mie_out[at] = vec4<f32>(g_m, 0.0);
    }
}
