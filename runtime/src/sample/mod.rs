//! Sampling the tables on the CPU: the application's API (`sky`: [`crate::Sky`]), its f32 hot
//! path (`sky_f32`), aerial perspective per point (`aerial`, twin `aerial.wgsl`) and from a
//! froxel volume (`aerial_froxel`), the per-sun sky-view table (`sky_view`), and the CPU twin
//! of the sky render pass with its camera (`render_cpu`, `view`, `frame`).

pub mod aerial;
pub mod aerial_froxel;
pub mod frame;
pub mod render_cpu;
pub mod sky;
pub(crate) mod sky_f32;
pub(crate) mod sky_f32_sun_model;
pub mod sky_view;
pub mod view;
