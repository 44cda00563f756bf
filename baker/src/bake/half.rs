//! The half-float storage policy of the inscatter table (see [`half_storage`]).

use half::f16;

/// Values further below the table's largest than this factor, 2⁻³⁰ ≈ 9.3·10⁻¹⁰, do not matter
/// for half storage: 2³⁰ is f16's whole normal dynamic range (6.1·10⁻⁵ to 65 504), so no scale
/// can keep them next to the maximum anyway, and for a sky they are below the natural night-sky
/// background (airglow and starlight, ~10⁻⁸ of the daytime sky) that single scattering leaves
/// out. Such values may round to f16 subnormals or to 0.
pub const HALF_NEGLIGIBLE: f32 = 1.0 / (1u64 << 30) as f32;

/// Largest relative rounding error half storage may give a value that matters:
/// 2⁻⁷ ≈ 0.8 %, under the ~1 % luminance step the eye starts to see as banding. Normal f16
/// values are within 2⁻¹¹; a subnormal v (scaled) within 2⁻²⁵/v, so this allows scaled values
/// down to 2⁻¹⁸. With the scale below every value that matters is at least 2⁻¹⁷ scaled.
pub const HALF_MAX_RELATIVE_ERROR: f32 = 1.0 / 128.0;

/// Share of the values that matter allowed to exceed [`HALF_MAX_RELATIVE_ERROR`] before the
/// table is stored as float instead (1 %); below it the table stays half and a notice says how
/// many values round coarsely.
pub const HALF_BANDED_LIMIT: f64 = 0.01;

/// How a half-float inscatter table is stored: see [`half_storage`].
#[derive(Clone, Debug, PartialEq)]
pub struct HalfStorage {
    /// The power of two the samples are multiplied by in the file, or `None`: store as float.
    pub scale: Option<f32>,
    /// What the bake report says about it, if anything.
    pub notice: Option<String>,
}

/// The half-storage policy for the inscatter samples `values` (W m⁻² nm⁻¹, normalized):
/// - the scale is the power of two (within f32's normal exponents, 2⁻¹²⁶..2¹²⁷) that brings
///   the largest value into (2¹³, 2¹⁴]: 4× headroom below f16's maximum 65 504 and every value
///   that matters (≥ max·[`HALF_NEGLIGIBLE`]) at ≥ 2⁻¹⁷, where its rounding error is at most
///   2⁻⁸ relative even when subnormal;
/// - a non-finite or negative value cannot be stored in half: float, with a notice (a finite
///   value never exceeds 65 504 after the scale: f32's largest, < 2¹²⁸, scales to ≤ 2¹⁴);
/// - values that matter but would round with a relative error above
///   [`HALF_MAX_RELATIVE_ERROR`] (f16 subnormals below 2⁻¹⁸, possible only when the exponent
///   clamps: tables whose largest value is under ~10⁻³⁴): float with a notice when they are
///   more than [`HALF_BANDED_LIMIT`] of the values that matter, else half with a notice.
pub fn half_storage(values: &[f32]) -> HalfStorage {
    let invalid = values.iter().filter(|v| !(v.is_finite() && **v >= 0.0)).count();
    if invalid > 0 {
        return HalfStorage {
            scale: None,
            notice: Some(format!(
                "inscatter has {invalid} non-finite or negative values, which half floats cannot hold: stored as float instead"
            )),
        };
    }
    let max = values.iter().fold(0.0f32, |m, v| m.max(*v));
    let scale = half_storage_scale(max);
    // f32 tops out at 2¹²⁸, so the scale (≥ 2⁻¹¹⁴ for any finite max) never leaves a finite
    // value above 65 504; the check stays as the guard of that reasoning.
    let overflow = values.iter().filter(|v| **v * scale > f16::MAX.to_f32()).count();
    if overflow > 0 {
        return HalfStorage {
            scale: None,
            notice: Some(format!(
                "inscatter reaches {max:e}: {overflow} values exceed half-float range (65504) even scaled by {scale:e}: stored as float instead"
            )),
        };
    }
    // A scaled value v rounds to a multiple of 2⁻²⁴ below f16::MIN_POSITIVE: error ≤ 2⁻²⁵/v.
    let coarse_below = f32::powi(2.0, -25) / HALF_MAX_RELATIVE_ERROR;
    let matter = values.iter().filter(|v| **v > 0.0 && **v >= max * HALF_NEGLIGIBLE);
    let (mut count, mut banded) = (0usize, 0usize);
    for v in matter {
        count += 1;
        if *v * scale < coarse_below {
            banded += 1;
        }
    }
    if banded == 0 {
        return HalfStorage { scale: Some(scale), notice: None };
    }
    let share = banded as f64 / count as f64;
    let what = format!(
        "{banded} of {count} inscatter values that matter ({:.2} %) would be half-float subnormals with > {:.1} % rounding error (table max {max:e}, scale {scale:e})",
        100.0 * share,
        100.0 * HALF_MAX_RELATIVE_ERROR
    );
    if share > HALF_BANDED_LIMIT {
        HalfStorage { scale: None, notice: Some(format!("{what}: stored as float instead")) }
    } else {
        HalfStorage { scale: Some(scale), notice: Some(format!("{what}: kept as half")) }
    }
}

/// The power of two that brings `max` into (2¹³, 2¹⁴] (see [`half_storage`]), its exponent
/// clamped to f32's normal range; 1 for an all-zero table.
fn half_storage_scale(max: f32) -> f32 {
    if !(max > 0.0) {
        return 1.0;
    }
    let exponent = (16384.0 / max as f64).log2().floor().clamp(-126.0, 127.0) as i32;
    2f32.powi(exponent)
}
