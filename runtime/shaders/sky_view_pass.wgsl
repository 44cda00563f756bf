// The sky-view mode of skylut::SkyPass: `fill_sky_view` (compute, once per frame) fills the
// table for the frame's viewer and sun; `fs_sky_view` (with vs_sky_pass of sky_pass.wgsl)
// draws each pixel from one bilinear lookup plus the sun disk. Appended after geometry.wgsl,
// mapping.wgsl, atmosphere.wgsl, sky.wgsl, sun_disk.wgsl, frame.wgsl, sky_pass.wgsl and
// sky_view.wgsl. Group 0: 0–3 the tables, 4 the Frame, 5 the atmosphere, 6 the table being
// written (compute), 7 the table read (fragment; rgba32float, loaded, no sampler).

@group(0) @binding(6) var sky_view_out: texture_storage_2d<rgba32float, write>;
@group(0) @binding(7) var sky_view_table: texture_2d<f32>;

@compute @workgroup_size(8, 8, 1)
fn fill_sky_view(@builtin(global_invocation_id) id: vec3<u32>) {
    // The texture is 2w × h: each row w Rayleigh texels, then w Mie texels.
    let size = vec2<u32>(textureDimensions(sky_view_out).x / 2u, textureDimensions(sky_view_out).y);
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    // Texel centres at uv = i/(n − 1): the zenith and the sun's azimuth lie on texels.
    let uv = vec2<f32>(id.xy) / vec2<f32>(size - 1u);
    let p = sky.planet;
    let h = max(frame.height_m, 0.0);
    let angles = sky_view_angles(p.bottom_radius + h, h, p.bottom_radius, uv);
    let texel = sky_view_march(frame.height_m, angles.x, frame.sun_direction.z, angles.y);
    textureStore(sky_view_out, id.xy, vec4<f32>(texel.rayleigh, 1.0));
    textureStore(sky_view_out, vec2<u32>(id.x + size.x, id.y), vec4<f32>(texel.mie, 1.0));
}

// One part (offset 0: Rayleigh, w: Mie) bilinear between the four nearest texels.
fn sky_view_part(i0: vec2<u32>, f: vec2<f32>, offset: u32) -> vec3<f32> {
    let a = textureLoad(sky_view_table, vec2<u32>(offset + i0.x, i0.y), 0).rgb;
    let b = textureLoad(sky_view_table, vec2<u32>(offset + i0.x + 1u, i0.y), 0).rgb;
    let c = textureLoad(sky_view_table, vec2<u32>(offset + i0.x, i0.y + 1u), 0).rgb;
    let d = textureLoad(sky_view_table, vec2<u32>(offset + i0.x + 1u, i0.y + 1u), 0).rgb;
    return mix(mix(a, b, f.x), mix(c, d, f.x), f.y);
}

// Radiance along view (unit) from the table (sun disk excluded): the phase functions of the
// view's own ν times the phase-free parts; and whether the view hits the ground (below the
// table's horizon row, θ > θ_h). Twin of skylut::sky_view::SkyViewLut::radiance.
struct SkyViewLookup {
    radiance: vec3<f32>,
    hits_ground: bool,
}

fn sky_view_lookup(view: vec3<f32>) -> SkyViewLookup {
    let p = sky.planet;
    let h = max(frame.height_m, 0.0);
    let size = vec2<u32>(textureDimensions(sky_view_table).x / 2u, textureDimensions(sky_view_table).y);
    let sun = frame.sun_direction;
    let uv = sky_view_uv(p.bottom_radius + h, h, p.bottom_radius, view.z, sky_view_azimuth_cosine(view, sun));
    let x = clamp(uv * vec2<f32>(size - 1u), vec2<f32>(0.0), vec2<f32>(size - 1u));
    let i0 = min(vec2<u32>(floor(x)), size - 2u);
    let f = x - vec2<f32>(i0);
    let nu = clamp(dot(view, sun), -1.0, 1.0);
    var out: SkyViewLookup;
    out.radiance = sky_view_part(i0, f, 0u) * rayleigh_phase(nu) + sky_view_part(i0, f, size.x) * sky_mie_phase(nu);
    out.hits_ground = uv.y > 0.5;
    return out;
}

@fragment
fn fs_sky_view(in: SkyPassOut) -> @location(0) vec4<f32> {
    let view = frame_direction(in.ndc);
    let sun = frame.sun_direction;
    let l = sky_view_lookup(view);
    var radiance = l.radiance;
    // The sun disk, where the ray misses the ground: the angle only near the sun (cos α to
    // O(α⁴) ≈ 10⁻¹⁰; sun_disk_limb_darkening is 0 past the edge anyway).
    let alpha = sky.sun_angular_radius;
    if (!l.hits_ground && dot(view, sun) > 1.0 - 0.5 * alpha * alpha - 1e-6) {
        let x = sky_small_angle(view, sun) / sky.sun_angular_radius;
        radiance = radiance + sky_sun_radiance(frame.height_m, sun) * sun_disk_limb_darkening(x);
    }
    return vec4<f32>(max(radiance, vec3<f32>(0.0)) * frame.exposure, 1.0);
}
