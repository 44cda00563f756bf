//! Drawing with wgpu (feature `gpu`): the tables uploaded once (`gpu_luts`), the sky pass
//! inside the application's render pass (`sky_pass`), the headless renderer (`render`), the
//! aerial-perspective passes (`aerial_gpu`) and the WGSL modules with their dependencies
//! (`shaders`). `enums` (always built) holds the integer codes by which Rust enums cross to
//! WGSL, the generator of `enums.wgsl`.

#[cfg(feature = "gpu")]
pub mod aerial_gpu;
pub mod enums;
#[cfg(feature = "gpu")]
pub mod gpu_luts;
#[cfg(feature = "gpu")]
pub mod render;
#[cfg(feature = "gpu")]
pub mod shaders;
#[cfg(feature = "gpu")]
pub mod sky_pass;
