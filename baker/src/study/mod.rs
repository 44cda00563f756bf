//! Measuring the tables: query sets and errors, the eval sweep and its report, scene
//! profiles, the ray-march baseline and image output.

pub mod accuracy;
pub mod bruneton;
pub mod eval;
pub mod eval_report;
pub mod image_out;
pub mod multiple_study;
pub mod profile;
pub mod raymarch;
pub mod raymarch_gpu;
pub mod fuzz;
pub mod sample_csv;
pub mod verify;
