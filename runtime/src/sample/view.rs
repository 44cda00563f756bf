//! The camera of a frame on the CPU: how pixels map to view directions ([`Projection`],
//! [`SkyView`], [`pixel_direction`]). The twin of `runtime/shaders/view.wgsl` (same f32
//! formulas). Part of the CPU core: no GPU needed.

use glam::{Mat3, Quat, Vec3};

/// What can go wrong creating a device, building the pipeline or rendering.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("no GPU adapter found (wgpu tried: {0})")]
    NoAdapter(String),
    #[error("cannot open GPU device on {adapter}: {reason}")]
    Device { adapter: String, reason: String },
    #[error("GPU shader/pipeline error: {0}")]
    Pipeline(String),
    #[error("GPU render error: {0}")]
    Render(String),
    #[error("GPU readback failed: {0}")]
    Readback(String),
    #[error("{what} of {size:?} texels exceeds the device's limit of {limit}")]
    TooLarge { what: &'static str, size: [u32; 3], limit: u32 },
    #[error("bad view: {0}")]
    BadView(String),
}

/// How pixels map to view directions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Pinhole camera looking along −Z of camera space, +Y up, +X right; square pixels.
    Perspective { vertical_fov_rad: f32 },
    /// Equidistant fisheye of 180°, the circle inscribed in the image, centred on the camera's
    /// −Z; with [`SkyView::look_up`] the zenith is at the image centre and north at the top.
    /// Pixels outside the circle are (0, 0, 0, 0).
    Fisheye,
    /// Equirectangular: x is the azimuth 0..360° (from north, +y, towards east, +x), y the
    /// zenith angle 0..180°, in the ENU frame rotated by the orientation (identity: level).
    Panorama,
}

/// One frame's camera, sun and image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SkyView {
    pub projection: Projection,
    /// Image size in pixels (the render target must have this size).
    pub width: u32,
    pub height: u32,
    /// Viewer height above the ground (m); above the top of the atmosphere it sees it from
    /// space.
    pub height_m: f32,
    /// Rotation from camera space (looking along −Z, +Y up) to east-north-up (z up).
    pub orientation: Quat,
    /// Direction towards the sun, ENU (need not be normalized).
    pub sun_direction: Vec3,
    /// Factor the radiance (W m⁻² sr⁻¹ nm⁻¹) is multiplied by.
    pub exposure: f32,
}

impl SkyView {
    /// The orientation of a camera looking along `forward` with `up` towards the image top
    /// (both ENU; `up` need not be orthogonal to `forward`, only not parallel to it).
    pub fn look_orientation(forward: Vec3, up: Vec3) -> Quat {
        let back = -forward.normalize();
        let right = up.cross(back).normalize();
        let up = back.cross(right);
        Quat::from_mat3(&Mat3::from_cols(right, up, back)).normalize()
    }

    /// Looking straight up, north at the image top (so east is on the left, as on a sky map).
    pub fn look_up() -> Quat {
        Self::look_orientation(Vec3::Z, Vec3::Y)
    }

    /// Looking horizontally towards the compass azimuth `azimuth_rad` (0 north, π/2 east),
    /// tilted up by `elevation_rad`.
    pub fn look_towards(azimuth_rad: f32, elevation_rad: f32) -> Quat {
        let (sa, ca) = azimuth_rad.sin_cos();
        let (se, ce) = elevation_rad.sin_cos();
        let forward = Vec3::new(ce * sa, ce * ca, se);
        let horizontal = Vec3::new(sa, ca, 0.0);
        let up = Vec3::Z * ce - horizontal * se;
        Self::look_orientation(forward, up)
    }

    /// The checks every pass makes on a view before any GPU work (also for passes of your
    /// own that take a `SkyView`, such as the baker's ray-march baseline).
    pub fn validate(&self) -> Result<(), RenderError> {
        if self.width == 0 || self.height == 0 {
            return Err(RenderError::BadView(format!("image size {}x{} has a zero side", self.width, self.height)));
        }
        if let Projection::Perspective { vertical_fov_rad } = self.projection {
            if !(vertical_fov_rad > 0.0 && vertical_fov_rad < std::f32::consts::PI) {
                return Err(RenderError::BadView(format!("vertical_fov_rad = {vertical_fov_rad}: must be in (0, π)")));
            }
        }
        let finite = self.height_m.is_finite()
            && self.exposure.is_finite()
            && self.sun_direction.is_finite()
            && self.orientation.is_finite();
        if !finite {
            return Err(RenderError::BadView("height, exposure, sun direction and orientation must be finite".into()));
        }
        Ok(())
    }
}

/// The ENU view direction of the centre of pixel (x, y) (x right, y down from the top-left),
/// or `None` outside the fisheye circle. The twin of `pixel_direction` in render_sky.wgsl (same
/// f32 formulas).
pub fn pixel_direction(view: &SkyView, x: u32, y: u32) -> Option<Vec3> {
    image_direction(view, x as f32 + 0.5, y as f32 + 0.5)
}

/// The ENU view direction through the image point (px, py) (pixels, x right, y down from the
/// top-left corner; pixel centres at half-integers), or `None` outside the fisheye circle: the
/// same f32 formulas as [`pixel_direction`] and render_sky.wgsl's `pixel_direction`, which
/// takes the point likewise.
pub fn image_direction(view: &SkyView, px: f32, py: f32) -> Option<Vec3> {
    let (w, h) = (view.width as f32, view.height as f32);
    let dir = match view.projection {
        Projection::Perspective { vertical_fov_rad } => {
            let t = (0.5 * vertical_fov_rad).tan();
            let (nx, ny) = (2.0 * px / w - 1.0, 1.0 - 2.0 * py / h);
            Vec3::new(nx * t * w / h, ny * t, -1.0)
        }
        Projection::Fisheye => {
            let half = 0.5 * w.min(h);
            let (qx, qy) = ((px - 0.5 * w) / half, (0.5 * h - py) / half);
            let rho = (qx * qx + qy * qy).sqrt();
            if rho > 1.0 {
                return None;
            }
            let theta = rho * 0.5 * std::f32::consts::PI;
            let s = if rho > 0.0 { theta.sin() / rho } else { 0.0 };
            Vec3::new(qx * s, qy * s, -theta.cos())
        }
        Projection::Panorama => {
            let azimuth = 2.0 * std::f32::consts::PI * px / w;
            let zenith = std::f32::consts::PI * py / h;
            Vec3::new(zenith.sin() * azimuth.sin(), zenith.sin() * azimuth.cos(), zenith.cos())
        }
    };
    Some(rotate(view.orientation.normalize(), dir))
}

fn rotate(q: Quat, v: Vec3) -> Vec3 {
    let u = Vec3::new(q.x, q.y, q.z);
    let t = 2.0 * u.cross(v);
    v + q.w * t + u.cross(t)
}

