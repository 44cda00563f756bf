//! The baked tables: how a ray maps to texels (`mapping`, twin `mapping.wgsl`), what the
//! inscatter table stores (`normalization`, twin `normalization.wgsl`), the tables in memory
//! and their f64 lookups (`lut`, `multiple`), and the files on disk (`format`, `exr_io`).

pub mod exr_io;
pub mod format;
pub mod lut;
pub mod mapping;
pub mod multiple;
pub mod normalization;
