// One frame of the application's renderer as skylut's recording passes see it: the Frame
// uniform block (skylut::sky_pass::FrameUniforms, from skylut::frame::Frame), independent of the
// image size. The pass that includes it declares `frame`, its binding of Frame. Twin of
// runtime/src/sample/frame.rs.

struct Frame {
    clip_to_enu: mat4x4<f32>,  // inverse of projection × view rotation: clip space → ENU
    sun_direction: vec3<f32>,  // ENU, towards the sun, unit
    exposure: f32,
    height_m: f32,             // viewer height above the ground (m)
    far_depth: f32,            // the depth buffer's far value: 1 (standard) or 0 (reversed)
    _pad0: f32,
    _pad1: f32,
}

// Unit ENU view direction through normalized device coordinates `ndc` (x right, y up).
// Twin of skylut::frame::Camera::direction.
fn frame_direction(ndc: vec2<f32>) -> vec3<f32> {
    let h = frame.clip_to_enu * vec4<f32>(ndc, 0.5, 1.0);
    return normalize(h.xyz / h.w);
}
