//! # skylut-baker
//!
//! Precomputes the skylut lookup tables. The source folders follow the stages:
//! - [`bake`]: the bake passes, on the GPU (wgpu compute, WGSL in `runtime/shaders/`) or the
//!   CPU, the headless wgpu harness ([`gpu`]) and the half-float storage policy;
//! - [`reference`]: the float64 integrator every table is measured against;
//! - [`study`]: what measures the tables — the query sets and errors ([`accuracy`]), the
//!   speed/accuracy sweep ([`eval`], [`eval_report`]), scene profiles ([`profile`]), the
//!   ray-march baseline ([`raymarch`], [`raymarch_gpu`]), Bruneton 2017's first order re-implemented
//!   for comparison ([`bruneton`]) and image output ([`image_out`]);
//! - `bin/skylut/`: the command-line tool.

pub mod bake;
pub mod reference;
pub mod study;

pub use bake::gpu;
pub use bake::{bake_cpu, bake_cpu_reporting, bake_gpu, bake_gpu_reporting, half_storage, BakeOptions, BakeReport, HalfStorage};
pub use reference::Samples;
pub use study::{accuracy, bruneton, eval, eval_report, image_out, multiple_study, profile, raymarch, raymarch_gpu};
