//! The integer codes by which the Rust enums cross to WGSL in uniform blocks, and their WGSL
//! twin `runtime/shaders/enums.wgsl`, which is generated from this file ([`enums_wgsl`]; the
//! test `enums_wgsl_is_generated_from_rust` fails, printing the text to commit, when the two
//! differ). Shaders compare against the named constants (`PROJECTION_FISHEYE`, …), never
//! against bare integers.

use crate::aerial::AerialMode;
use crate::atmosphere::{DensityProfile, MiePhase};
use crate::view::Projection;

/// The code of a projection (`RenderView.projection` of `view.wgsl`).
pub fn projection_code(projection: &Projection) -> u32 {
    match projection {
        Projection::Perspective { .. } => 0,
        Projection::Fisheye => 1,
        Projection::Panorama => 2,
    }
}

/// The code of a Mie phase function (`mie_phase_model` of `sky.wgsl` and `raymarch.wgsl`).
pub fn mie_phase_code(phase: MiePhase) -> u32 {
    match phase {
        MiePhase::HenyeyGreenstein => 0,
        MiePhase::CornetteShanks => 1,
    }
}

/// The code of a density profile, or of a switched-off one (`None`), in `aerial.wgsl`'s
/// `profile_kinds`.
pub fn density_code(profile: Option<&DensityProfile>) -> u32 {
    match profile {
        Some(DensityProfile::Exponential { .. }) => 0,
        Some(DensityProfile::Tent { .. }) => 1,
        Some(DensityProfile::Layers { .. }) => 2,
        None => 3,
    }
}

/// The code of an aerial-perspective mode (`AERIAL_MODE` of `aerial_pass.wgsl`).
pub fn aerial_mode_code(mode: AerialMode) -> u32 {
    match mode {
        AerialMode::Paper => 0,
        AerialMode::Exponential => 1,
        AerialMode::Lut => 2,
    }
}

/// Every named code: (WGSL constant, value), in the order `enums.wgsl` declares them.
pub fn named_codes() -> Vec<(&'static str, u32)> {
    vec![
        ("PROJECTION_PERSPECTIVE", projection_code(&Projection::Perspective { vertical_fov_rad: 1.0 })),
        ("PROJECTION_FISHEYE", projection_code(&Projection::Fisheye)),
        ("PROJECTION_PANORAMA", projection_code(&Projection::Panorama)),
        ("MIE_PHASE_HENYEY_GREENSTEIN", mie_phase_code(MiePhase::HenyeyGreenstein)),
        ("MIE_PHASE_CORNETTE_SHANKS", mie_phase_code(MiePhase::CornetteShanks)),
        ("DENSITY_EXPONENTIAL", density_code(Some(&DensityProfile::Exponential { scale_height: 1.0 }))),
        ("DENSITY_TENT", density_code(Some(&DensityProfile::Tent { bottom: 0.0, peak: 1.0, top: 2.0 }))),
        ("DENSITY_LAYERS", density_code(Some(&DensityProfile::Layers { layers: Vec::new() }))),
        ("DENSITY_OFF", density_code(None)),
        ("AERIAL_PAPER", aerial_mode_code(AerialMode::Paper)),
        ("AERIAL_EXPONENTIAL", aerial_mode_code(AerialMode::Exponential)),
        ("AERIAL_LUT", aerial_mode_code(AerialMode::Lut)),
    ]
}

/// The text of `runtime/shaders/enums.wgsl`.
pub fn enums_wgsl() -> String {
    let mut out = String::from(
        "// Generated from runtime/src/gpu/enums.rs (skylut::enums::enums_wgsl); do not edit: the test\n\
         // enums_wgsl_is_generated_from_rust checks this file and prints it when they differ.\n\
         // The integer codes of the Rust enums in the uniform blocks.\n",
    );
    for (name, value) in named_codes() {
        out.push_str(&format!("const {name}: u32 = {value}u;\n"));
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn enums_wgsl_is_generated_from_rust() {
        let committed = include_str!("../../shaders/enums.wgsl");
        let generated = super::enums_wgsl();
        assert!(committed == generated, "runtime/shaders/enums.wgsl is stale; commit this text:\n{generated}");
    }
}
