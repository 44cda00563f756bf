// The camera of a SkyView on the GPU, shared by every fullscreen pass that draws one
// (render_sky.wgsl, raymarch.wgsl): the RenderView uniform block (skylut::render::
// RenderViewUniforms), the fullscreen triangle and the pixel → view-direction mapping. The pass
// that includes it declares `render_view`, its binding of RenderView.

const VIEW_PI: f32 = 3.14159265358979;

struct RenderView {
    orientation: vec4<f32>,    // unit quaternion (x, y, z, w): camera space → east-north-up
    sun_direction: vec3<f32>,  // ENU, towards the sun
    exposure: f32,
    height_m: f32,             // viewer height above the ground
    tan_half_fov: f32,         // perspective: tan(vertical fov / 2)
    width: f32,                // image size (pixels)
    height: f32,
    projection: u32,           // PROJECTION_* of enums.wgsl (perspective, fisheye 180°, panorama)
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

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
    if (render_view.projection == PROJECTION_PERSPECTIVE) {
        let ndc = vec2<f32>(2.0 * pixel.x / w - 1.0, 1.0 - 2.0 * pixel.y / h);
        let t = render_view.tan_half_fov;
        dir = vec3<f32>(ndc.x * t * w / h, ndc.y * t, -1.0);
    } else if (render_view.projection == PROJECTION_FISHEYE) {
        let half_size = 0.5 * min(w, h);
        let q = vec2<f32>((pixel.x - 0.5 * w) / half_size, (0.5 * h - pixel.y) / half_size);
        let rho = length(q);
        if (rho > 1.0) {
            return vec4<f32>(0.0);
        }
        let theta = rho * 0.5 * VIEW_PI;
        var across = vec2<f32>(0.0);
        if (rho > 0.0) {
            across = q / rho * sin(theta);
        }
        dir = vec3<f32>(across, -cos(theta));
    } else {
        let azimuth = 2.0 * VIEW_PI * pixel.x / w;
        let zenith = VIEW_PI * pixel.y / h;
        dir = vec3<f32>(sin(zenith) * sin(azimuth), sin(zenith) * cos(azimuth), cos(zenith));
    }
    return vec4<f32>(rotate_by_quat(render_view.orientation, dir), 1.0);
}

