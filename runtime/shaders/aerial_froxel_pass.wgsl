// The froxel mode of skylut::aerial_gpu::AerialRenderer (AerialRenderer::with_froxels):
// `fill_froxels` (compute, once per apply) marches one column of the volume per invocation and
// stores its slices; `fs_aerial_froxel` (with vs_fullscreen) reads each pixel's segment from
// three hardware trilinear fetches. Appended after aerial_pass.wgsl (group 1: colour,
// distance; render_view at binding 4) and aerial_froxel.wgsl (binding 6). Group 0: 7 the
// volume read (fragment; rgba16float), 8 its sampler (linear, clamped), 9 the volume written
// (compute). Twin of runtime/src/sample/aerial_froxel.rs (`froxel_column`, `FroxelVolume`).

@group(0) @binding(7) var froxel_volume: texture_3d<f32>;
@group(0) @binding(8) var froxel_sampler: sampler;
@group(0) @binding(9) var froxel_out: texture_storage_3d<rgba16float, write>;

fn froxel_none() -> Froxel {
    var f: Froxel;
    f.rayleigh = vec3<f32>(0.0);
    f.mie = vec3<f32>(0.0);
    f.transmittance = vec3<f32>(1.0);
    return f;
}

// Stores froxel f of column `column` at slice k: the three parts side by side along x.
fn froxel_store(column: vec2<u32>, k: u32, f: Froxel) {
    let w = froxel.size.x;
    textureStore(froxel_out, vec3<u32>(column.x, column.y, k), vec4<f32>(f.rayleigh, 1.0));
    textureStore(froxel_out, vec3<u32>(column.x + w, column.y, k), vec4<f32>(f.mie, 1.0));
    textureStore(froxel_out, vec3<u32>(column.x + 2u * w, column.y, k), vec4<f32>(f.transmittance, 1.0));
}

// One column: the ray through the image point (i/(w − 1)·width, j/(h − 1)·height), marched
// from the viewer (entered into the atmosphere) through every slice. Twin of froxel_column.
@compute @workgroup_size(8, 8, 1)
fn fill_froxels(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = froxel.size;
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    let point = vec2<f32>(f32(id.x) / f32(size.x - 1u) * render_view.width, f32(id.y) / f32(size.y - 1u) * render_view.height);
    let d = pixel_direction(point);
    var f = froxel_none();
    froxel_store(id.xy, 0u, f);
    let e = sky_enter(render_view.height_m, d.xyz, render_view.sun_direction);
    if (d.w == 0.0 || !e.valid) {
        for (var k = 1u; k < size.z; k++) {
            froxel_store(id.xy, k, f);
        }
        return;
    }
    let a = aerial.atmosphere;
    let p = sky.planet;
    let bottom = p.bottom_radius;
    let r = bottom + e.height;
    let hits_ground = ray_hits_ground(r, e.mu, bottom);
    // Past the top there is no air (a ray that hits the ground never leaves).
    var exit = 3.0e38;
    var ground = 3.0e38;
    if (hits_ground) {
        ground = distance_to_bottom(r, e.mu, bottom);
    } else {
        exit = distance_to_top(r, e.mu, p.top_radius);
    }
    let phase_r = rayleigh_phase(e.nu);
    var ratio_x = vec3<f32>(0.0);
    if (SKYLUT_HAS_MULTIPLE) {
        ratio_x = sky_multiple_ratio(r, e.height, e.mu, e.mu_s, e.nu, hits_ground);
    }
    let steps = size.w;
    var t = 0.0;
    for (var k = 1u; k < size.z; k++) {
        let end = min(max(froxel_slice_distance(k) - e.advanced, 0.0), exit);
        let dt = (end - t) / f32(steps);
        if (dt > 0.0) {
            for (var s = 0u; s < steps; s++) {
                let t_mid = t + (f32(s) + 0.5) * dt;
                let h = max(altitude_along_ray_from(r, e.height, e.mu, t_mid, bottom), 0.0);
                let r_t = bottom + h;
                let density_r = profile_density(a.rayleigh_density, h);
                let density_m = profile_density(a.mie_density, h);
                let extinction = a.rayleigh_scattering.xyz * density_r + a.mie_extinction.xyz * density_m
                    + a.absorption_extinction.xyz * profile_density(a.absorption_density, h);
                let sunlight = aerial_sun_irradiance(r_t, h, clamp(sun_mu_along_ray(r, e.mu_s, e.nu, t_mid, r_t), -1.0, 1.0));
                let step = exp(-extinction * dt);
                let integral = select(vec3<f32>(dt), (1.0 - step) / max(extinction, vec3<f32>(1e-30)), extinction > vec3<f32>(0.0));
                let weight = f.transmittance * sunlight * integral;
                f.rayleigh = f.rayleigh + weight * a.rayleigh_scattering.xyz * density_r;
                f.mie = f.mie + weight * a.mie_scattering.xyz * density_m;
                f.transmittance = f.transmittance * step;
            }
            t = end;
        }
        var out = f;
        if (SKYLUT_HAS_MULTIPLE && t > 0.0) {
            // The segment's multiple scattering, its end clamped to the ground.
            let dd = min(t, ground);
            let whole = dd >= min(exit, ground) * (1.0 - 1e-6);
            out.rayleigh = out.rayleigh + froxel_multiple(r, e.height, e.mu, e.mu_s, e.nu, hits_ground, ratio_x, dd, whole, f.transmittance) / phase_r;
        }
        froxel_store(id.xy, k, out);
    }
}

// The segment of the pixel at `pixel` (its centre, in pixels) along unit `view` up to
// `distance` m: bilinear between the columns, linear in the distance between the slices (one
// hardware trilinear fetch per part, clamped to each part's edge texel centres), the phases
// of the pixel's own ν. Twin of FroxelVolume::aerial_perspective.
fn froxel_lookup(pixel: vec2<f32>, view: vec3<f32>, distance: f32) -> AerialResult {
    let size = vec3<f32>(froxel.size.xyz);
    let uv = clamp(pixel / vec2<f32>(render_view.width, render_view.height), vec2<f32>(0.0), vec2<f32>(1.0));
    let c = uv * (size.xy - 1.0) + 0.5;
    let z = (froxel_slice_coordinate(distance) + 0.5) / size.z;
    let coord = vec3<f32>(c.x / (3.0 * size.x), c.y / size.y, z);
    let rayleigh = textureSampleLevel(froxel_volume, froxel_sampler, coord, 0.0).rgb;
    let mie = textureSampleLevel(froxel_volume, froxel_sampler, coord + vec3<f32>(1.0 / 3.0, 0.0, 0.0), 0.0).rgb;
    let transmittance = textureSampleLevel(froxel_volume, froxel_sampler, coord + vec3<f32>(2.0 / 3.0, 0.0, 0.0), 0.0).rgb;
    let nu = clamp(dot(view, sky_normalize_or_up(render_view.sun_direction)), -1.0, 1.0);
    var out: AerialResult;
    out.transmittance = clamp(transmittance, vec3<f32>(0.0), vec3<f32>(1.0));
    out.inscatter = max(rayleigh * rayleigh_phase(nu) + mie * sky_mie_phase(nu), vec3<f32>(0.0));
    return out;
}

@fragment
fn fs_aerial_froxel(in: VertexOut) -> @location(0) vec4<f32> {
    let px = aerial_pixel(in.position.xy);
    if (!px.fogged) {
        return px.colour;
    }
    let ap = froxel_lookup(in.position.xy, normalize(px.direction), px.depth);
    return vec4<f32>(ap.transmittance * px.colour.rgb + ap.inscatter * render_view.exposure, px.colour.a);
}
