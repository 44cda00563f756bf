// The aerial-perspective froxel volume: its slices, the march that fills one column of it and
// the trilinear lookup of a pixel. Twin of runtime/src/sample/aerial_froxel.rs (read its module doc
// for the layout and the march). Needs geometry.wgsl, atmosphere.wgsl, sky.wgsl (bindings 0–3,
// 10, 11) and aerial.wgsl (binding 5, the atmosphere and the sunlight); declares binding 6, the
// volume's parameters (skylut::aerial_gpu::FroxelUniforms).

struct FroxelParams {
    size: vec4<u32>,        // columns x, y, slices z; w: march segments per slice interval
    max_distance: f32,      // m, the last slice's distance
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

@group(0) @binding(6) var<uniform> froxel: FroxelParams;

// One froxel: phase-free Rayleigh (+ multiple / P_R) and Mie inscatter, transmittance.
struct Froxel {
    rayleigh: vec3<f32>,
    mie: vec3<f32>,
    transmittance: vec3<f32>,
}

// Distance of slice k from the viewer (m): max_distance·(k/(d − 1))².
fn froxel_slice_distance(k: u32) -> f32 {
    let x = f32(k) / f32(froxel.size.z - 1u);
    return froxel.max_distance * x * x;
}

// The depth coordinate (in slices, 0 … d − 1) of distance s: between the two slices around s,
// linear in s; the last slice beyond max_distance. Twin of FroxelConfig::slice_pair.
fn froxel_slice_coordinate(s: f32) -> f32 {
    let n = froxel.size.z;
    let x = sqrt(max(s, 0.0) / froxel.max_distance) * f32(n - 1u);
    let k0 = min(u32(floor(x)), n - 2u);
    let d0 = froxel_slice_distance(k0);
    let d1 = froxel_slice_distance(k0 + 1u);
    return f32(k0) + clamp((s - d0) / (d1 - d0), 0.0, 1.0);
}

// The segment's multiple scattering from the entered ray (r at altitude h, mu, mu_s, nu) to
// distance d along it (clamped to the ground by the caller), with the segment's transmittance.
fn froxel_multiple(r: f32, h: f32, mu: f32, mu_s: f32, nu: f32, hits_ground: bool, ratio_x: vec3<f32>, d: f32, whole: bool, transmittance: vec3<f32>) -> vec3<f32> {
    let p = sky.planet;
    var ratio_p = vec3<f32>(0.0);
    var tau_p = vec3<f32>(0.0);
    if (!whole) {
        let h_p = clamp(altitude_along_ray_from(r, h, mu, d, p.bottom_radius), 0.0, p.top_radius - p.bottom_radius);
        let r_p = p.bottom_radius + h_p;
        let mu_p = clamp((r * mu + d) / r_p, -1.0, 1.0);
        let mu_s_p = clamp(sun_mu_along_ray(r, mu_s, nu, d, r_p), -1.0, 1.0);
        ratio_p = sky_multiple_ratio(r_p, h_p, mu_p, mu_s_p, nu, hits_ground);
        tau_p = sky_whole_ray_optical_depth(r_p, h_p, mu_p, hits_ground);
    }
    return multiple_segment(ratio_x, ratio_p, transmittance, tau_p);
}
