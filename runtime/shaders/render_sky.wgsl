// The sky render pass of skylut::render::SkyRenderer: a fullscreen triangle whose fragment
// shader turns each pixel into a view direction (view.wgsl: perspective, fisheye or panorama,
// rotated by the camera orientation) and writes sky_view_radiance · exposure. Appended after
// geometry.wgsl, mapping.wgsl, sky.wgsl and view.wgsl; group 0 bindings 0–3 are sky.wgsl's,
// binding 4 is the per-frame view below (one 64-byte buffer write per frame).

@group(0) @binding(4) var<uniform> render_view: RenderView;

@fragment
fn fs_sky(in: VertexOut) -> @location(0) vec4<f32> {
    let d = pixel_direction(in.position.xy);
    if (d.w == 0.0) {
        return vec4<f32>(0.0);
    }
    let radiance = sky_view_radiance(render_view.height_m, d.xyz, render_view.sun_direction);
    return vec4<f32>(radiance * render_view.exposure, 1.0);
}

// ---------------------------------------------------------------- dome mesh (perspective only)
// The seed paper's sky dome: a tessellated unit sphere of ENU directions around the camera,
// drawn with a rotation-only camera (orientation quaternion, perspective projection). The
// direction is interpolated perspective-correctly over each planar triangle, so at a pixel it
// is the point where the pixel's ray crosses the triangle: normalized, exactly the pixel's
// view direction, whatever the tessellation. The image equals the fullscreen pass's.

struct DomeOut {
    @builtin(position) position: vec4<f32>,
    @location(0) direction: vec3<f32>,
}

@vertex
fn vs_dome(@location(0) direction: vec3<f32>) -> DomeOut {
    let q = render_view.orientation;
    let camera = rotate_by_quat(vec4<f32>(-q.xyz, q.w), direction);   // ENU → camera space
    let t = render_view.tan_half_fov;
    let aspect = render_view.width / render_view.height;
    var out: DomeOut;
    // Depth 0.5 everywhere; w = −z clips what is behind the camera.
    out.position = vec4<f32>(camera.x / (t * aspect), camera.y / t, -0.5 * camera.z, -camera.z);
    out.direction = direction;
    return out;
}

@fragment
fn fs_dome(in: DomeOut) -> @location(0) vec4<f32> {
    let radiance = sky_view_radiance(render_view.height_m, in.direction, render_view.sun_direction);
    return vec4<f32>(radiance * render_view.exposure, 1.0);
}
