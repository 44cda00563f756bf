// The recording sky pass of skylut::SkyPass: a fullscreen triangle at the far depth of the
// application's depth buffer (Frame.far_depth), drawn inside the application's own render pass
// with a depth test that keeps the sky behind everything already drawn and writes no depth.
// The fragment shader turns the interpolated NDC into a view direction (frame.wgsl) and writes
// sky_view_radiance · exposure. Appended after geometry.wgsl, mapping.wgsl, sky.wgsl and
// frame.wgsl; group 0 bindings 0–3 are sky.wgsl's (skylut::GpuLuts), binding 4 the Frame.

@group(0) @binding(4) var<uniform> frame: Frame;

struct SkyPassOut {
    @builtin(position) position: vec4<f32>,
    @location(0) ndc: vec2<f32>,
}

@vertex
fn vs_sky_pass(@builtin(vertex_index) index: u32) -> SkyPassOut {
    return sky_pass_triangle(index);
}

// Vertex `index` of the fullscreen triangle at the far depth (shared with vs_sky_view).
fn sky_pass_triangle(index: u32) -> SkyPassOut {
    // One triangle covering the viewport: (−1, −1), (3, −1), (−1, 3).
    let x = f32((index << 1u) & 2u) * 2.0 - 1.0;
    let y = f32(index & 2u) * 2.0 - 1.0;
    var out: SkyPassOut;
    out.position = vec4<f32>(x, y, frame.far_depth, 1.0);
    out.ndc = vec2<f32>(x, y);
    return out;
}

@fragment
fn fs_sky_pass(in: SkyPassOut) -> @location(0) vec4<f32> {
    let radiance = sky_view_radiance(frame.height_m, frame_direction(in.ndc), frame.sun_direction);
    return vec4<f32>(radiance * frame.exposure, 1.0);
}
