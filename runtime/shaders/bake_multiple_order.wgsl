// Multiple-scattering bake, step 3 of an order: the order-n radiance L_n = ∫ T(x→y)·J_n(y) dt
// along each texel's ray (Gauss–Legendre pieces split at the lowest point; T from the
// optical-depth table; J_n = σ_R(h)·G_R + σ_M(h)·G_M with the gathered radiances interpolated
// in their tables, the storage buffers `density_rayleigh` and `density_mie` of
// bake_scattering_density.wgsl, and the exact σ at the node), encoded for the table (divided
// by the ray's opacity) and written to `order_out` and added to `total`. The sun-independent
// part of each node (weight × T × σ, the table coordinates over μ and r) comes from
// bake_ray_nodes.wgsl's `ray_nodes`. Twin of integrate_along_rays with the density lookup in
// baker/src/bake/multiple.rs. Needs bake_multiple.wgsl.
//
// Two entry points. A texel whose ν slice lies outside the cone of view–sun cosines its (μ, μs)
// allow, [μμs − s, μμs + s], is baked at the cone's edge (inscatter_texel clamps its ν), so
// every such texel of one (μ, μs, r) on one side holds the same value, and its ν, between two
// slices, needs both slices' lookups (twice a texel on its slice's). `bake_multiple_order_edges`
// integrates the two edges of each (μ, μs, r) once, into `order_edges_out` (x: μs column, + nμs
// for the upper edge; one invocation per column of one (μ, r) ray, ray_pass_texel_id);
// `bake_multiple_order` runs over `order_texels`, the table's texels listed by the CPU
// (gpu_multiple.rs's order_texel_list) with those on their slices first, so that the lanes
// that integrate and those that copy an edge's value are not mixed.

@group(2) @binding(4) var order_out: texture_storage_3d<rgba32float, write>;
@group(2) @binding(5) var<storage, read_write> total: array<vec4<f32>>;
@group(2) @binding(6) var<storage, read> density_rayleigh: array<vec4<f32>>;
@group(2) @binding(7) var<storage, read> density_mie: array<vec4<f32>>;
@group(2) @binding(9) var order_edges_out: texture_storage_3d<rgba32float, write>;
@group(2) @binding(10) var order_edges_in: texture_3d<f32>;
// Entries: the texel's index in the table (bits 0–29), bit 31 set for a texel at its cone's
// edge (copied; bit 30: the upper edge), 0xffffffff for padding.
@group(2) @binding(11) var<storage, read> order_texels: array<u32>;

// table_4d_texture (bake_multiple.wgsl) over the two density buffers at once (the Mie one
// where SKYLUT_HAS_MIE): the same corners and weights (sky.wgsl's sky_table_corner), read from
// the buffers. `two_slices` false reads slice nu.k0 alone (for a caller whose ν lies on a
// slice; a constant at each call, so that such a pass carries no code for the second slice:
// on lavapipe the code's size alone, run or not, costs a pass of the order integral ~40 %).
fn density_4d(nu: NuPair, u: vec4<f32>, two_slices: bool) -> TablePair {
    let s = multiple.grid.inscatter;
    let x = sky_texel_pair(u.y, s.y);
    let y = sky_texel_pair(u.z, s.z);
    let z = sky_texel_pair(u.w, s.w);
    var out = density_slice(nu.k0 * s.y, 1.0 - nu.f, x, y, z);
    if (two_slices && nu.f != 0.0) {
        let b = density_slice(nu.k1 * s.y, nu.f, x, y, z);
        out.first = out.first + b.first;
        out.second = out.second + b.second;
    }
    out.first = max(out.first, vec3<f32>(0.0));
    out.second = max(out.second, vec3<f32>(0.0));
    return out;
}

fn density_slice(x0: u32, wk: f32, x: TexelPair, y: TexelPair, z: TexelPair) -> TablePair {
    let s = multiple.grid.inscatter;
    let w = s.x * s.y;
    let h = s.z;
    var out: TablePair;
    out.first = vec3<f32>(0.0);
    out.second = vec3<f32>(0.0);
    for (var corner = 0u; corner < 8u; corner = corner + 1u) {
        let c = sky_table_corner(corner, x, 1u, x0, y, z);
        let weight = wk * c.weight;
        let at = c.texel.x + w * (c.texel.y + h * c.texel.z);
        out.first = out.first + weight * density_rayleigh[at].rgb;
        if (SKYLUT_HAS_MIE) {
            out.second = out.second + weight * density_mie[at].rgb;
        }
    }
    return out;
}

// The order's radiance of `texel` (of μ row mu_row, height row r_row) encoded for the table, its
// ν between the slices `nu` (`on_slice`: on slice nu.k0, a constant at each call).
fn order_radiance(texel: InscatterTexel, mu_row: u32, r_row: u32, nu: NuPair, on_slice: bool) -> vec4<f32> {
    var sum = vec3<f32>(0.0);
    for (var i = 0u; i < 2u * bake.view_nodes; i = i + 1u) {
        let node = ray_node_data(i, mu_row, r_row);
        if (!node.live) {
            continue;
        }
        let mu_s = sun_mu_along_ray(texel.r, texel.mu_s, texel.nu, node.t, node.r);
        let u = vec4<f32>(0.0, multiple_u_mu_s(mu_s), node.u_mu, node.u_r);
        let g = density_4d(nu, u, !on_slice);
        sum = sum + node.rayleigh * g.first + node.mie * g.second;
    }
    return vec4<f32>(encode_multiple(sum, ray_optical_depth(mu_row, r_row)), 0.0);
}

@compute @workgroup_size(8, 8, 1)
fn bake_multiple_order_edges(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) local: u32) {
    let s = multiple.grid.inscatter;
    let id = ray_pass_texel_id(group, local);
    if (id.x >= 2u * s.y || id.y >= s.z || id.z >= s.w) {
        return;
    }
    // The lower edge is where slice 0 is clamped to, the upper where slice nν − 1 is (where
    // they are on their slices, no texel of that side is copied).
    var k = 0u;
    if (id.x >= s.y) {
        k = s.x - 1u;
    }
    let texel = multiple_texel(vec3<u32>(k * s.y + id.x % s.y, id.y, id.z));
    let nu = nu_pair(clamp((texel.nu + 1.0) / 2.0, 0.0, 1.0), s.x);
    textureStore(order_edges_out, id, order_radiance(texel, id.y, id.z, nu, false));
}

@compute @workgroup_size(8, 8, 1)
fn bake_multiple_order(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) local: u32) {
    let entry = order_texels[group.x * 64u + local];
    if (entry == 0xffffffffu) {
        return;
    }
    let s = multiple.grid.inscatter;
    let index = entry & 0x3fffffffu;
    let w = s.x * s.y;
    let id = vec3<u32>(index % w, (index / w) % s.z, index / (w * s.z));
    var stored: vec4<f32>;
    if ((entry & 0x80000000u) == 0u) {
        // On its slice (to within gpu_multiple.rs's EDGE_TOLERANCE in ν: the one slice's
        // lookup then differs from the blend of two by ≤ 4·10⁻⁵ of their difference).
        var nu: NuPair;
        nu.k0 = id.x / s.y;
        nu.k1 = nu.k0;
        nu.f = 0.0;
        stored = order_radiance(multiple_texel(id), id.y, id.z, nu, true);
    } else {
        var edge = id.x % s.y;
        if ((entry & 0x40000000u) != 0u) {
            edge = edge + s.y;
        }
        stored = textureLoad(order_edges_in, vec3<u32>(edge, id.y, id.z), 0);
    }
    textureStore(order_out, id, stored);
    total[index] = total[index] + stored;
}
