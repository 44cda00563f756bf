// The aerial-perspective pass of skylut::aerial_gpu::AerialRenderer: a fullscreen triangle
// whose fragment shader reads a scene colour and its distance per pixel and writes
// T·L₀ + L_in·exposure, the view direction of each pixel being render_sky.wgsl's
// pixel_direction for the same SkyView.
//
// Appended after geometry.wgsl, mapping.wgsl, atmosphere.wgsl, sky.wgsl, render_sky.wgsl
// (for RenderView at group 0 binding 4, vs_fullscreen and pixel_direction) and aerial.wgsl
// (group 0 binding 5). Group 1 is per call:
//
// | binding | WGSL | content |
// |---|---|---|
// | 0 | `texture_2d<f32>` | scene colour, radiance × exposure in rgb (rgba32float or rgba16float); alpha is kept |
// | 1 | `texture_2d<f32>` | r32float: the distance (m) from the viewer to the scene point **along the view ray** — not NDC or view-space z depth; ≥ 1e30 or +inf for sky pixels |
//
// Pixels with a distance ≥ 1e30 (sky), NaN, ≤ 0, outside the fisheye circle, whose ray never
// enters the atmosphere or whose point lies before the ray enters it are passed through
// unchanged. A viewer above the atmosphere is moved to the entry point (sky_enter) and the
// distance travelled there is subtracted from the pixel's distance.

@group(1) @binding(0) var aerial_colour: texture_2d<f32>;
@group(1) @binding(1) var aerial_distance: texture_2d<f32>;

// AERIAL_PAPER, AERIAL_EXPONENTIAL or AERIAL_LUT; set when the pipeline is built.
override AERIAL_MODE: u32 = 2u;

const AERIAL_SKY_DISTANCE: f32 = 1e30;

// A pixel's colour, distance (m) and view direction (not normalized); `fogged` is false for
// the pixels passed through unchanged (sky, NaN or non-positive distance, outside the
// fisheye circle). Shared by fs_aerial and aerial_froxel_pass.wgsl's fs_aerial_froxel.
struct AerialPixel {
    colour: vec4<f32>,
    depth: f32,
    direction: vec3<f32>,
    fogged: bool,
}

fn aerial_pixel(position: vec2<f32>) -> AerialPixel {
    var out: AerialPixel;
    let pixel = vec2<u32>(position);
    out.colour = textureLoad(aerial_colour, pixel, 0);
    out.depth = textureLoad(aerial_distance, pixel, 0).r;
    out.fogged = false;
    if (!(out.depth < AERIAL_SKY_DISTANCE) || !(out.depth > 0.0)) {
        return out;
    }
    let d = pixel_direction(position);
    out.direction = d.xyz;
    out.fogged = d.w != 0.0;
    return out;
}

@fragment
fn fs_aerial(in: VertexOut) -> @location(0) vec4<f32> {
    let px = aerial_pixel(in.position.xy);
    let colour = px.colour;
    if (!px.fogged) {
        return colour;
    }
    let e = sky_enter(render_view.height_m, px.direction, render_view.sun_direction);
    if (!e.valid) {
        return colour;
    }
    let distance = px.depth - e.advanced;
    if (!(distance > 0.0)) {
        return colour;
    }
    let ap = aerial_perspective(AERIAL_MODE, e.height, e.mu, e.mu_s, e.nu, distance);
    return vec4<f32>(ap.transmittance * colour.rgb + ap.inscatter * render_view.exposure, colour.a);
}
