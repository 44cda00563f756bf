// Generated from runtime/src/gpu/enums.rs (skylut::enums::enums_wgsl); do not edit: the test
// enums_wgsl_is_generated_from_rust checks this file and prints it when they differ.
// The integer codes of the Rust enums in the uniform blocks.
const PROJECTION_PERSPECTIVE: u32 = 0u;
const PROJECTION_FISHEYE: u32 = 1u;
const PROJECTION_PANORAMA: u32 = 2u;
const MIE_PHASE_HENYEY_GREENSTEIN: u32 = 0u;
const MIE_PHASE_CORNETTE_SHANKS: u32 = 1u;
const DENSITY_EXPONENTIAL: u32 = 0u;
const DENSITY_TENT: u32 = 1u;
const DENSITY_LAYERS: u32 = 2u;
const DENSITY_OFF: u32 = 3u;
const AERIAL_PAPER: u32 = 0u;
const AERIAL_EXPONENTIAL: u32 = 1u;
const AERIAL_LUT: u32 = 2u;
