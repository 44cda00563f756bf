//! # skylut runtime
//!
//! Loads atmospheric-scattering lookup tables baked by `skylut-baker` and samples them on the
//! CPU: transmittance along a ray and single-scattered sky radiance (phase functions applied).
//!
//! Units throughout: metres, m⁻¹, radians unless a name says `_deg`, radiance in
//! W m⁻² sr⁻¹ nm⁻¹, irradiance in W m⁻² nm⁻¹, per RGB channel at 680/550/440 nm.
//!
//! ```no_run
//! let luts = skylut::load_luts(std::path::Path::new("runtime/luts/earth")).unwrap();
//! // Viewer at 1 km, looking 10° above the horizon, sun 45° high, 90° away in azimuth.
//! let mu = 80f64.to_radians().cos();
//! let mu_s = 45f64.to_radians().cos();
//! let nu = skylut::geometry::view_sun_cosine(mu, mu_s, 90f64.to_radians());
//! let s = luts.sample(1000.0, mu, mu_s, nu, None);
//! println!("radiance {:?} W m^-2 sr^-1 nm^-1, transmittance {:?}", s.radiance, s.transmittance);
//! ```

pub mod aerial;
pub mod aerial_gpu;
pub mod atmosphere;
pub mod exr_io;
pub mod format;
pub mod geometry;
pub mod lut;
pub mod mapping;
pub mod normalization;
pub mod phase;
pub mod sun;
pub mod sky;
pub mod render;

/// The vector types of the API.
pub use glam;
pub use aerial::{aerial_perspective, AerialError, AerialMode, AerialPerspective};
pub use aerial_gpu::AerialRenderer;
pub use atmosphere::{Atmosphere, ConfigError, DensityLayer, DensityProfile, MiePhase};
pub use exr_io::Precision;
pub use format::{load_luts, save_luts, LutError};
pub use lut::{Luts, RaySample};
pub use mapping::{LutDomain, LutSizes, Parameterization};
pub use normalization::InscatterEncoding;
pub use sun::{sun_direction_enu, sun_position, Refraction, SunError, SunPosition};
pub use sky::Sky;
pub use render::{render_cpu, render_to_image, Projection, RenderError, SkyRenderer, SkyView};
