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

// The source tree: `model/` (physics), `table/` (the baked tables and their files),
// `sample/` (CPU sampling), `gpu/` (wgpu, WGSL). The modules are re-exported at the crate
// root under their own names, so that `skylut::normalization`, `crate::lut`, … name them
// wherever they live.
mod gpu;
mod model;
mod sample;
mod table;

pub use sample::aerial;
pub use sample::aerial_froxel;
#[cfg(feature = "gpu")]
pub use gpu::aerial_gpu;
pub use model::atmosphere;
// Bake plumbing, public for skylut-baker and the workspace tests, not part of the API an
// application uses (hidden from the docs; what applications need is re-exported below):
// table coordinates, normalization, EXR details, the raw table lookups.
#[doc(hidden)]
pub use table::exr_io;
#[doc(hidden)]
pub use table::format;
#[doc(hidden)]
pub use model::geometry;
#[doc(hidden)]
pub use table::lut;
#[doc(hidden)]
pub use table::mapping;
#[doc(hidden)]
pub use table::normalization;
pub use table::multiple;
pub use model::phase;
#[doc(hidden)]
pub use gpu::enums;
#[cfg(feature = "sun")]
pub use model::sun;
pub use model::sun_disk;
pub use sample::sky;
use sample::sky_f32;
use sample::sky_f32_sun_model;
#[cfg(feature = "gpu")]
pub use gpu::render;
#[cfg(feature = "gpu")]
pub use gpu::gpu_luts;
#[cfg(feature = "gpu")]
pub use gpu::sky_pass;
#[cfg(feature = "gpu")]
pub use gpu::shaders;
pub use sample::frame;
pub use sample::sky_view;
pub use sample::render_cpu;
pub use sample::view;

/// The vector types of the API.
pub use glam;
pub use aerial::{aerial_perspective, AerialError, AerialMode, AerialPerspective};
#[cfg(feature = "gpu")]
pub use aerial_gpu::AerialRenderer;
pub use atmosphere::{Atmosphere, ConfigError, DensityLayer, DensityProfile, MiePhase};
pub use exr_io::Precision;
pub use format::{load_luts, save_luts, LutError};
pub use lut::{LutParts, Luts, RaySample};
pub use mapping::{LutDomain, LutSizes, Parameterization};
pub use multiple::{IrradianceSizes, MultipleMethod, MultipleScattering, MultipleSizes};
pub use normalization::InscatterEncoding;
#[cfg(feature = "sun")]
pub use sun::{sun_direction_enu, sun_position, Refraction, SunError, SunPosition};
pub use sky::{AerialQuery, Sky};
pub use render_cpu::render_cpu;
pub use view::{Projection, RenderError, SkyView};
#[cfg(feature = "gpu")]
pub use render::{render_to_image, SkyRenderer};
#[cfg(feature = "gpu")]
pub use gpu_luts::GpuLuts;
#[cfg(feature = "gpu")]
pub use sky_pass::{DepthConvention, SkyMode, SkyPass, SkyPassTarget};
pub use frame::{Camera, Frame};
/// wgpu, re-exported (feature `gpu`) so that an application names the same version.
#[cfg(feature = "gpu")]
pub use wgpu;

#[cfg(test)]
mod package_tests {
    /// Every file the crate embeds (`include_str!`/`include_bytes!` in `src/`) must lie inside
    /// the crate's folder, under a path its `Cargo.toml` `include` list ships (src, shaders,
    /// luts), or `cargo package -p skylut` produces a crate that does not build.
    #[test]
    fn embedded_files_are_inside_the_crate() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).canonicalize().unwrap();
        let mut found = 0;
        let mut stack = vec![root.join("src")];
        while let Some(dir) = stack.pop() {
            for entry in std::fs::read_dir(&dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    stack.push(path);
                    continue;
                }
                let text = std::fs::read_to_string(&path).unwrap();
                for macro_name in ["include_str!(\"", "include_bytes!(\""] {
                    for piece in text.split(macro_name).skip(1) {
                        let relative = &piece[..piece.find('"').unwrap()];
                        let file = path.parent().unwrap().join(relative).canonicalize();
                        let file = file.unwrap_or_else(|e| panic!("{}: {relative}: {e}", path.display()));
                        let inside = file.strip_prefix(&root).unwrap_or_else(|_| {
                            panic!("{} embeds {relative}, outside the crate folder {}", path.display(), root.display())
                        });
                        let top = inside.components().next().unwrap().as_os_str().to_str().unwrap();
                        assert!(["src", "shaders", "luts"].contains(&top), "{} embeds {relative}: not in the package's include list", path.display());
                        found += 1;
                    }
                }
            }
        }
        // The two default tables at least (the test scans the sources, whatever the features).
        assert!(found >= 2, "found only {found} embedded files");
    }
}
