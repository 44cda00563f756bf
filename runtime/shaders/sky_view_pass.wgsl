// The sky-view mode of skylut::SkyPass: `fill_sky_view` (compute, once per frame) fills the
// table for the frame's viewer and sun; `fs_sky_view` (with `vs_sky_view`, which
// computes per vertex the per-frame values the fragments share) draws each pixel from two
// bilinear fetches per part (value and residual) plus the sun disk. Appended after geometry.wgsl,
// mapping.wgsl, atmosphere.wgsl, sky.wgsl, sun_disk.wgsl, frame.wgsl, sky_pass.wgsl and
// sky_view.wgsl. Group 0: 0–3 the tables, 4 the Frame, 5 the atmosphere, 6 the table being
// written (compute), 7 the table read (fragment; rgba16float, value and residual quarters),
// 8 its sampler (linear, clamped).

@group(0) @binding(6) var sky_view_out: texture_storage_2d<rgba16float, write>;
@group(0) @binding(7) var sky_view_table: texture_2d<f32>;
@group(0) @binding(8) var sky_view_sampler: sampler;

@compute @workgroup_size(8, 8, 1)
fn fill_sky_view(@builtin(global_invocation_id) id: vec3<u32>) {
    // The texture is 4w × h: each row w Rayleigh, w Mie, w Rayleigh-residual and w
    // Mie-residual texels (skylut::sky_view::SkyViewLut).
    let size = vec2<u32>(textureDimensions(sky_view_out).x / 4u, textureDimensions(sky_view_out).y);
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    // Texel centres at uv = i/(n − 1): the zenith and the sun's azimuth lie on texels.
    let uv = vec2<f32>(id.xy) / vec2<f32>(size - 1u);
    let mu_h = horizon_mu_at_altitude(max(frame.height_m, 0.0), sky.planet.bottom_radius);
    let angles = sky_view_angles(mu_h, uv);
    let texel = sky_view_march(frame.height_m, angles.x, frame.sun_direction.z, angles.y);
    // f16 parts: the value rounded to f16 and the residual, scaled (quantizeToF16 rounds to
    // the nearest f16 as the store does).
    let rayleigh = quantizeToF16(texel.rayleigh);
    let mie = quantizeToF16(texel.mie);
    textureStore(sky_view_out, id.xy, vec4<f32>(rayleigh, 1.0));
    textureStore(sky_view_out, vec2<u32>(id.x + size.x, id.y), vec4<f32>(mie, 1.0));
    textureStore(sky_view_out, vec2<u32>(id.x + 2u * size.x, id.y), vec4<f32>((texel.rayleigh - rayleigh) * SKY_VIEW_RESIDUAL_SCALE, 1.0));
    textureStore(sky_view_out, vec2<u32>(id.x + 3u * size.x, id.y), vec4<f32>((texel.mie - mie) * SKY_VIEW_RESIDUAL_SCALE, 1.0));
}


// What the sky-view fragments share, computed per vertex (three times a frame) and passed
// flat: the zenith cosine of the viewer's horizon (the table's mapping) and the sun disk's
// radiance at the centre seen from the viewer (its sunlight through the optical-depth table).
struct SkyViewOut {
    @builtin(position) position: vec4<f32>,
    @location(0) ndc: vec2<f32>,
    @location(1) @interpolate(flat) mu_h: f32,
    @location(2) @interpolate(flat) sun_radiance: vec3<f32>,
}

@vertex
fn vs_sky_view(@builtin(vertex_index) index: u32) -> SkyViewOut {
    let base = sky_pass_triangle(index);
    var out: SkyViewOut;
    out.position = base.position;
    out.ndc = base.ndc;
    out.mu_h = horizon_mu_at_altitude(max(frame.height_m, 0.0), sky.planet.bottom_radius);
    out.sun_radiance = sky_sun_radiance(frame.height_m, frame.sun_direction);
    return out;
}

// Radiance along view (unit) from the table (sun disk excluded): the phase functions of the
// view's own ν times the phase-free parts; and whether the view hits the ground (below the
// table's horizon row, μ ≤ μ_h). `mu_h` is the viewer's horizon zenith cosine. Twin of
// skylut::sky_view::SkyViewLut::radiance.
struct SkyViewLookup {
    radiance: vec3<f32>,
    hits_ground: bool,
}

fn sky_view_lookup(view: vec3<f32>, mu_h: f32) -> SkyViewLookup {
    let size = vec2<f32>(textureDimensions(sky_view_table)) * vec2<f32>(0.25, 1.0);
    let sun = frame.sun_direction;
    let uv = sky_view_uv(mu_h, view.z, sky_view_azimuth_cosine(view, sun));
    // Texel (i, j) at uv = (i, j)/(size − 1), its centre at ((i + ½)/4w, (j + ½)/h): one
    // hardware bilinear fetch per quarter, clamped to the quarter's edge texel centres so that
    // no quarter blends with its neighbour; each part is its value plus its residual / scale.
    let x = clamp(uv, vec2<f32>(0.0), vec2<f32>(1.0)) * (size - 1.0) + 0.5;
    let coord = x / (size * vec2<f32>(4.0, 1.0));
    let rayleigh = textureSampleLevel(sky_view_table, sky_view_sampler, coord, 0.0).rgb
        + textureSampleLevel(sky_view_table, sky_view_sampler, coord + vec2<f32>(0.5, 0.0), 0.0).rgb / SKY_VIEW_RESIDUAL_SCALE;
    let mie = textureSampleLevel(sky_view_table, sky_view_sampler, coord + vec2<f32>(0.25, 0.0), 0.0).rgb
        + textureSampleLevel(sky_view_table, sky_view_sampler, coord + vec2<f32>(0.75, 0.0), 0.0).rgb / SKY_VIEW_RESIDUAL_SCALE;
    let nu = clamp(dot(view, sun), -1.0, 1.0);
    var out: SkyViewLookup;
    out.radiance = rayleigh * rayleigh_phase(nu) + mie * sky_mie_phase(nu);
    out.hits_ground = uv.y > SKY_VIEW_HORIZON_V;
    return out;
}

@fragment
fn fs_sky_view(in: SkyViewOut) -> @location(0) vec4<f32> {
    let view = frame_direction(in.ndc);
    let sun = frame.sun_direction;
    let l = sky_view_lookup(view, in.mu_h);
    var radiance = l.radiance;
    // The sun disk, where the ray misses the ground: the angle only near the sun (cos α to
    // O(α⁴) ≈ 10⁻¹⁰; sun_disk_limb_darkening is 0 past the edge anyway).
    let alpha = sky.sun_angular_radius;
    if (!l.hits_ground && dot(view, sun) > 1.0 - 0.5 * alpha * alpha - 1e-6) {
        let x = sky_small_angle(view, sun) / sky.sun_angular_radius;
        radiance = radiance + in.sun_radiance * sun_disk_limb_darkening(x);
    }
    return vec4<f32>(max(radiance, vec3<f32>(0.0)) * frame.exposure, 1.0);
}
