//! One frame of an application's renderer as the sky passes see it, independent of the image
//! size: a [`Camera`] (the inverse of projection × view rotation, and the viewer's height) and
//! a [`Frame`] (camera, sun, exposure). The twin of `runtime/shaders/frame.wgsl`: the same f32
//! formula turns a pixel's normalized device coordinates into its view direction. Part of the
//! CPU core.
//!
//! Coordinates: skylut's world frame is the viewer's local east-north-up (x east, y north,
//! z up), centred on the camera. An application whose world is y-up multiplies its view matrix
//! by the basis change first (see [`Camera::from_view_projection`]).

use crate::render_cpu::view_radiance;
use crate::sky::Sky;
use crate::view::RenderError;
use glam::{Mat4, Vec3, Vec4};

/// Where a perspective camera looks from: the matrix from clip space to ENU directions and the
/// viewer's height above the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Inverse of `projection × view_rotation`: clip space → ENU, camera at the origin (any
    /// translation of the view matrix removed). Any depth convention (standard, reversed,
    /// infinite far plane): the direction is taken at NDC depth 0.5.
    pub clip_to_enu: Mat4,
    /// Viewer height above the ground (m); above the top of the atmosphere it sees it from
    /// space.
    pub height_m: f32,
}

impl Camera {
    /// The camera of an application's `view` (world → camera; its translation is ignored) and
    /// `projection` (camera → clip, perspective) matrices, with `world_to_enu` the rotation from
    /// the app's world axes to east-north-up (`Mat4::IDENTITY` for a z-up ENU world; for a y-up
    /// world with −z north, `Mat4::from_cols(X, -Z, Y, W)` style basis changes), at `height_m`.
    pub fn from_view_projection(view: Mat4, projection: Mat4, world_to_enu: Mat4, height_m: f32) -> Camera {
        let mut rotation = view;
        rotation.w_axis = Vec4::W;
        // clip = P · V · E⁻¹ · enu  ⇒  enu = (P · V · E⁻¹)⁻¹ · clip.
        let clip_from_enu = projection * rotation * world_to_enu.inverse();
        Camera { clip_to_enu: clip_from_enu.inverse(), height_m }
    }

    /// The ENU view direction (unit) through normalized device coordinates `ndc` (x right,
    /// y up, both in [−1, 1]). Twin of `frame_direction` in frame.wgsl.
    pub fn direction(&self, ndc: [f32; 2]) -> Vec3 {
        let h = self.clip_to_enu * Vec4::new(ndc[0], ndc[1], 0.5, 1.0);
        (h.truncate() / h.w).normalize_or(Vec3::Z)
    }
}

/// NDC of the centre of pixel (x, y) of a `width × height` viewport (x right, y down from the
/// top-left), as the rasterizer interpolates them over a fullscreen triangle.
pub fn pixel_ndc(x: u32, y: u32, width: u32, height: u32) -> [f32; 2] {
    [2.0 * (x as f32 + 0.5) / width as f32 - 1.0, 1.0 - 2.0 * (y as f32 + 0.5) / height as f32]
}

/// The camera, the sun and the exposure of one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub camera: Camera,
    /// Direction towards the sun, ENU (need not be normalized).
    pub sun_direction: Vec3,
    /// Factor the radiance (W m⁻² sr⁻¹ nm⁻¹) is multiplied by.
    pub exposure: f32,
}

impl Frame {
    /// Finite matrix (invertible: no NaN after inversion), height, sun and exposure.
    pub fn validate(&self) -> Result<(), RenderError> {
        let ok = self.camera.clip_to_enu.is_finite()
            && self.camera.height_m.is_finite()
            && self.sun_direction.is_finite()
            && self.exposure.is_finite();
        if !ok {
            return Err(RenderError::BadView(format!(
                "frame: clip_to_enu, height_m = {}, sun_direction = {}, exposure = {} must all be finite (is the view-projection invertible?)",
                self.camera.height_m, self.sun_direction, self.exposure
            )));
        }
        Ok(())
    }
}

/// The CPU twin of the sky pass ([`crate::SkyPass`], 4D-table mode): the pixels of a
/// `width × height` viewport, row by row from the top, radiance × exposure in rgb, alpha 1.
pub fn render_frame_cpu(sky: &Sky, frame: &Frame, width: u32, height: u32) -> Vec<[f32; 4]> {
    let mut out = Vec::with_capacity(width as usize * height as usize);
    for y in 0..height {
        for x in 0..width {
            let dir = frame.camera.direction(pixel_ndc(x, y, width, height));
            let l = view_radiance(sky, frame.camera.height_m, dir, frame.sun_direction) * frame.exposure;
            out.push([l.x, l.y, l.z, 1.0]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_centre_looks_along_the_view_forward() {
        // A z-up ENU world; camera at 1 km looking north (+y), tilted 10° up.
        let eye = Vec3::new(5.0, -3.0, 1000.0);
        let forward = Vec3::new(0.0, 10f32.to_radians().cos(), 10f32.to_radians().sin());
        let view = Mat4::look_to_rh(eye, forward, Vec3::Z);
        let projection = Mat4::perspective_rh(1.0, 16.0 / 9.0, 0.1, 1e4);
        let camera = Camera::from_view_projection(view, projection, Mat4::IDENTITY, 1000.0);
        assert!((camera.direction([0.0, 0.0]) - forward).length() < 1e-5);
        // Reversed, infinite depth gives the same directions.
        let reversed = Mat4::perspective_infinite_reverse_rh(1.0, 16.0 / 9.0, 0.1);
        let camera_r = Camera::from_view_projection(view, reversed, Mat4::IDENTITY, 1000.0);
        for ndc in [[0.0, 0.0], [0.9, -0.7], [-1.0, 1.0]] {
            assert!((camera.direction(ndc) - camera_r.direction(ndc)).length() < 1e-5, "{ndc:?}");
        }
        // The top edge is higher than the bottom edge by the vertical field of view.
        let (top, bottom) = (camera.direction([0.0, 1.0]), camera.direction([0.0, -1.0]));
        assert!((top.angle_between(bottom) - 1.0).abs() < 1e-5);
        assert!(top.z > bottom.z);
    }
}
