//! # skylut-baker
//!
//! Precomputes the skylut lookup tables: [`bake`] runs the passes on the GPU (wgpu compute,
//! WGSL in `shaders/`) or the CPU; [`reference`] is the float64 integrator every table is
//! measured against; [`gpu`] is the headless wgpu harness.

pub mod accuracy;
pub mod bake;
pub mod eval;
pub mod eval_report;
pub mod profile;
pub mod gpu;
pub mod image_out;
pub mod raymarch;
pub mod raymarch_gpu;
pub mod reference;

pub use bake::{bake_cpu, bake_gpu, half_storage, BakeOptions, BakeReport, HalfStorage};
pub use reference::Samples;
