// The sky render pass of skylut::render::SkyRenderer: a fullscreen triangle whose fragment
// shader turns each pixel into a view direction (perspective, fisheye or panorama, rotated by
// the camera orientation) and writes sky_view_radiance · exposure. Appended after
// geometry.wgsl, mapping.wgsl and sky.wgsl; group 0 bindings 0–3 are sky.wgsl's, binding 4 is
// the per-frame view below (one 64-byte buffer write per frame).

struct RenderView {
    orientation: vec4<f32>,    // unit quaternion (x, y, z, w): camera space → east-north-up
    sun_direction: vec3<f32>,  // ENU, towards the sun
    exposure: f32,
    height_m: f32,             // viewer height above the ground
    tan_half_fov: f32,         // perspective: tan(vertical fov / 2)
    width: f32,                // image size (pixels)
    height: f32,
    projection: u32,           // 0 perspective, 1 fisheye (equidistant 180°), 2 panorama
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(4) var<uniform> render_view: RenderView;

struct VertexOut {
    @builtin(position) position: vec4<f32>,
}

@vertex
fn vs_fullscreen(@builtin(vertex_index) index: u32) -> VertexOut {
    // One triangle covering the viewport: (−1, −1), (3, −1), (−1, 3).
    let x = f32((index << 1u) & 2u) * 2.0 - 1.0;
    let y = f32(index & 2u) * 2.0 - 1.0;
    var out: VertexOut;
    out.position = vec4<f32>(x, y, 0.0, 1.0);
    return out;
}

fn rotate_by_quat(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    let t = 2.0 * cross(q.xyz, v);
    return v + q.w * t + cross(q.xyz, t);
}

// View direction (ENU) of the pixel centre `pixel` (x right, y down, in pixels), or w = 0 when
// the pixel is outside the fisheye circle. Twin of skylut::render::pixel_direction.
fn pixel_direction(pixel: vec2<f32>) -> vec4<f32> {
    let w = render_view.width;
    let h = render_view.height;
    var dir: vec3<f32>;
    if (render_view.projection == 0u) {
        let ndc = vec2<f32>(2.0 * pixel.x / w - 1.0, 1.0 - 2.0 * pixel.y / h);
        let t = render_view.tan_half_fov;
        dir = vec3<f32>(ndc.x * t * w / h, ndc.y * t, -1.0);
    } else if (render_view.projection == 1u) {
        let half_size = 0.5 * min(w, h);
        let q = vec2<f32>((pixel.x - 0.5 * w) / half_size, (0.5 * h - pixel.y) / half_size);
        let rho = length(q);
        if (rho > 1.0) {
            return vec4<f32>(0.0);
        }
        let theta = rho * 0.5 * SKY_PI;
        var across = vec2<f32>(0.0);
        if (rho > 0.0) {
            across = q / rho * sin(theta);
        }
        dir = vec3<f32>(across, -cos(theta));
    } else {
        let azimuth = 2.0 * SKY_PI * pixel.x / w;
        let zenith = SKY_PI * pixel.y / h;
        dir = vec3<f32>(sin(zenith) * sin(azimuth), sin(zenith) * cos(azimuth), cos(zenith));
    }
    return vec4<f32>(rotate_by_quat(render_view.orientation, dir), 1.0);
}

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
