//! Phase functions (units: sr⁻¹). `nu` is the cosine of the scattering angle θ between the
//! view direction and the direction towards the sun.

use crate::atmosphere::MiePhase;
use std::f64::consts::PI;

/// Rayleigh phase function 3/(16π)·(1 + ν²) (sr⁻¹).
pub fn rayleigh_phase(nu: f64) -> f64 {
    3.0 / (16.0 * PI) * (1.0 + nu * nu)
}

/// Henyey–Greenstein phase function (1 − g²) / (4π (1 + g² − 2gν)^{3/2}) (sr⁻¹).
///
/// The seed paper's eq. 3 prints the denominator without the 3/2 power; this is the correct
/// form, which integrates to 1 over the sphere.
pub fn henyey_greenstein_phase(g: f64, nu: f64) -> f64 {
    let denominator = (1.0 + g * g - 2.0 * g * nu).max(1e-12);
    (1.0 - g * g) / (4.0 * PI * denominator * denominator.sqrt())
}

/// Cornette–Shanks phase function 3/(8π)·(1 − g²)(1 + ν²) / ((2 + g²)(1 + g² − 2gν)^{3/2})
/// (sr⁻¹), as in Bruneton 2017.
pub fn cornette_shanks_phase(g: f64, nu: f64) -> f64 {
    let k = 3.0 / (8.0 * PI) * (1.0 - g * g) / (2.0 + g * g);
    let denominator = (1.0 + g * g - 2.0 * g * nu).max(1e-12);
    k * (1.0 + nu * nu) / (denominator * denominator.sqrt())
}

/// The Mie phase function of the chosen model (sr⁻¹).
pub fn mie_phase(model: MiePhase, g: f64, nu: f64) -> f64 {
    match model {
        MiePhase::HenyeyGreenstein => henyey_greenstein_phase(g, nu),
        MiePhase::CornetteShanks => cornette_shanks_phase(g, nu),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ p(ν) dΩ = 2π ∫ p(ν) dν over ν ∈ [−1, 1], by composite Simpson.
    fn integral(p: impl Fn(f64) -> f64) -> f64 {
        let n = 200_000;
        let h = 2.0 / n as f64;
        let mut sum = p(-1.0) + p(1.0);
        for i in 1..n {
            sum += p(-1.0 + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        2.0 * PI * sum * h / 3.0
    }

    #[test]
    fn phase_functions_are_normalised() {
        assert!((integral(rayleigh_phase) - 1.0).abs() < 1e-9);
        for g in [-0.5, 0.0, 0.76, 0.8] {
            // HG is normalised exactly; Cornette–Shanks is too (its (2+g²) factor does that).
            assert!((integral(|nu| henyey_greenstein_phase(g, nu)) - 1.0).abs() < 1e-6, "HG g={g}");
            assert!((integral(|nu| cornette_shanks_phase(g, nu)) - 1.0).abs() < 1e-6, "CS g={g}");
        }
        assert!((henyey_greenstein_phase(0.0, 0.3) - 1.0 / (4.0 * PI)).abs() < 1e-15);
    }
}
