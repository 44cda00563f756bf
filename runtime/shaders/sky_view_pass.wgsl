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
    let size = textureDimensions(sky_view_out);
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    let uv = (vec2<f32>(id.xy) + 0.5) / vec2<f32>(size);
    let p = sky.planet;
    let h = max(frame.height_m, 0.0);
    let angles = sky_view_angles(p.bottom_radius + h, h, p.bottom_radius, uv);
    let radiance = sky_view_march(frame.height_m, angles.x, frame.sun_direction.z, angles.y);
    textureStore(sky_view_out, id.xy, vec4<f32>(radiance, 1.0));
}

// Radiance along view from the table (sun disk excluded): bilinear between the four nearest
// texel centres, clamped to the edge ones. Twin of skylut::sky_view::SkyViewLut::radiance.
fn sky_view_lookup(view: vec3<f32>) -> vec3<f32> {
    let p = sky.planet;
    let h = max(frame.height_m, 0.0);
    let size = textureDimensions(sky_view_table);
    let uv = sky_view_uv(p.bottom_radius + h, h, p.bottom_radius, view.z, sky_view_azimuth_cosine(view, frame.sun_direction));
    let x = clamp(uv * vec2<f32>(size) - 0.5, vec2<f32>(0.0), vec2<f32>(size - 1u));
    let i0 = min(vec2<u32>(floor(x)), size - 1u);
    let i1 = min(i0 + 1u, size - 1u);
    let f = x - vec2<f32>(i0);
    let top = mix(textureLoad(sky_view_table, vec2<u32>(i0.x, i0.y), 0).rgb, textureLoad(sky_view_table, vec2<u32>(i1.x, i0.y), 0).rgb, f.x);
    let below = mix(textureLoad(sky_view_table, vec2<u32>(i0.x, i1.y), 0).rgb, textureLoad(sky_view_table, vec2<u32>(i1.x, i1.y), 0).rgb, f.x);
    return mix(top, below, f.y);
}

@fragment
fn fs_sky_view(in: SkyPassOut) -> @location(0) vec4<f32> {
    let view = frame_direction(in.ndc);
    let sun = frame.sun_direction;
    var radiance = sky_view_lookup(view);
    if (!sky_view_hits_ground(frame.height_m, view)) {
        let x = sky_small_angle(view, sun) / sky.sun_angular_radius;
        if (x <= 1.0) {
            radiance = radiance + sky_sun_radiance(frame.height_m, sun) * sun_disk_limb_darkening(x);
        }
    }
    return vec4<f32>(max(radiance, vec3<f32>(0.0)) * frame.exposure, 1.0);
}
