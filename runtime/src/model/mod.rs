//! The physics, without tables: the atmosphere's constituents and their phase functions, ray
//! geometry on a spherical planet, the sun disk and (feature `sun`) the sun's position. Each
//! file with a WGSL twin has it under the same name in `runtime/shaders/`
//! (`atmosphere.wgsl`, `geometry.wgsl`, `sun_disk.wgsl`).

pub mod atmosphere;
pub mod geometry;
pub mod phase;
#[cfg(feature = "sun")]
pub mod sun;
pub mod sun_disk;
