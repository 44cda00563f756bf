//! Atmosphere parameters: a planet, its Rayleigh, Mie and absorbing (ozone) constituents,
//! and the sun that lights it.
//!
//! All lengths are in metres, all coefficients in m⁻¹, per RGB channel at the wavelengths
//! 680 nm, 550 nm and 440 nm ([`WAVELENGTHS_NM`]). An [`Atmosphere`] comes from a preset
//! ([`Atmosphere::earth`], [`Atmosphere::paper`]) or from a TOML file
//! ([`Atmosphere::from_toml_str`]); [`Atmosphere::validate`] checks every field and names
//! the bad one.

use serde::{Deserialize, Serialize};
use std::fmt;

/// The three wavelengths the RGB channels stand for, in nanometres.
pub const WAVELENGTHS_NM: [f64; 3] = [680.0, 550.0, 440.0];

/// One layer of a density profile, as in Bruneton 2017:
/// `density(h) = exp_term·exp(exp_scale·h) + linear_term·h + constant_term`, clamped to [0, 1],
/// where h is the altitude above the ground in metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DensityLayer {
    /// Thickness of the layer (m). The last layer extends to infinity whatever its width.
    pub width: f64,
    /// Multiplier of the exponential term (dimensionless).
    pub exp_term: f64,
    /// Rate of the exponential term (m⁻¹); −1/scale height for a decaying layer.
    pub exp_scale: f64,
    /// Slope of the linear term (m⁻¹).
    pub linear_term: f64,
    /// Constant term (dimensionless).
    pub constant_term: f64,
}

impl DensityLayer {
    /// Relative density of this layer at altitude `h` (m), clamped to [0, 1].
    pub fn density(&self, h: f64) -> f64 {
        (self.exp_term * (self.exp_scale * h).exp() + self.linear_term * h + self.constant_term)
            .clamp(0.0, 1.0)
    }

    const ZERO: DensityLayer =
        DensityLayer { width: 0.0, exp_term: 0.0, exp_scale: 0.0, linear_term: 0.0, constant_term: 0.0 };
}

/// A density profile: the relative density (in [0, 1]) of one constituent against altitude.
///
/// In TOML: `{ kind = "exponential", scale_height = 8000.0 }`,
/// `{ kind = "tent", bottom = 10000.0, peak = 25000.0, top = 40000.0 }`, or
/// `{ kind = "layers", layers = [ { width = …, exp_term = …, … }, … ] }` (at most two layers).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DensityProfile {
    /// `exp(−h / scale_height)`, clamped to 1 below the ground. `scale_height` in m.
    Exponential { scale_height: f64 },
    /// 0 below `bottom`, rising linearly to 1 at `peak`, falling linearly to 0 at `top` (m).
    Tent { bottom: f64, peak: f64, top: f64 },
    /// General clamped layers (Bruneton 2017): the first layer applies below its width, the
    /// second above it.
    Layers { layers: Vec<DensityLayer> },
}

impl DensityProfile {
    /// The profile as exactly two clamped layers: the form the shaders evaluate.
    pub fn layers(&self) -> [DensityLayer; 2] {
        match *self {
            DensityProfile::Exponential { scale_height } => {
                // One layer, in both slots so that altitudes below 0 (width 0) use it too.
                let layer = DensityLayer { exp_term: 1.0, exp_scale: -1.0 / scale_height, ..DensityLayer::ZERO };
                [layer, layer]
            }
            DensityProfile::Tent { bottom, peak, top } => {
                let up = 1.0 / (peak - bottom);
                let down = 1.0 / (top - peak);
                [
                    DensityLayer { width: peak, linear_term: up, constant_term: -bottom * up, ..DensityLayer::ZERO },
                    DensityLayer { linear_term: -down, constant_term: top * down, ..DensityLayer::ZERO },
                ]
            }
            DensityProfile::Layers { ref layers } => match layers.as_slice() {
                [] => [DensityLayer::ZERO, DensityLayer::ZERO],
                [only] => [*only, *only],
                [first, second, ..] => [*first, *second],
            },
        }
    }

    /// Relative density at altitude `h` (m), in [0, 1].
    pub fn density(&self, h: f64) -> f64 {
        let [lower, upper] = self.layers();
        if h < lower.width { lower.density(h) } else { upper.density(h) }
    }

    fn validate(&self, field: &str) -> Result<(), ConfigError> {
        let bad = |what: &str, value: f64, why: &str| ConfigError::new(format!("{field}.{what}"), value, why);
        match *self {
            DensityProfile::Exponential { scale_height } => {
                if !(scale_height.is_finite() && scale_height > 0.0) {
                    return Err(bad("scale_height", scale_height, "must be a finite length > 0 m"));
                }
            }
            DensityProfile::Tent { bottom, peak, top } => {
                for (name, v) in [("bottom", bottom), ("peak", peak), ("top", top)] {
                    if !v.is_finite() {
                        return Err(bad(name, v, "must be finite"));
                    }
                }
                if !(peak > bottom) {
                    return Err(bad("peak", peak, "must be above bottom"));
                }
                if !(top > peak) {
                    return Err(bad("top", top, "must be above peak"));
                }
            }
            DensityProfile::Layers { ref layers } => {
                if layers.len() > 2 {
                    return Err(bad("layers", layers.len() as f64, "at most 2 layers are supported"));
                }
                for (i, l) in layers.iter().enumerate() {
                    for (name, v) in [
                        ("width", l.width),
                        ("exp_term", l.exp_term),
                        ("exp_scale", l.exp_scale),
                        ("linear_term", l.linear_term),
                        ("constant_term", l.constant_term),
                    ] {
                        if !v.is_finite() {
                            return Err(bad(&format!("layers[{i}].{name}"), v, "must be finite"));
                        }
                    }
                    if l.width < 0.0 {
                        return Err(bad(&format!("layers[{i}].width"), l.width, "must be >= 0 m"));
                    }
                }
            }
        }
        Ok(())
    }
}

/// The Mie phase function model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MiePhase {
    /// Henyey–Greenstein, as in the seed paper (with its eq. 3's denominator corrected to
    /// (1 + g² − 2g·cos θ)^{3/2}).
    HenyeyGreenstein,
    /// Cornette–Shanks, which Bruneton 2017 uses: HG with a (1 + cos²θ) factor, renormalised.
    CornetteShanks,
}

/// A planet's atmosphere and its sun. Units: metres, m⁻¹, radians, W m⁻² nm⁻¹.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Atmosphere {
    /// Planet radius: distance from the centre to the ground (m).
    pub bottom_radius: f64,
    /// Distance from the centre to the top of the atmosphere (m); must exceed `bottom_radius`.
    pub top_radius: f64,
    /// Rayleigh scattering coefficient at density 1 (m⁻¹). Rayleigh extinction equals it.
    pub rayleigh_scattering: [f64; 3],
    /// Rayleigh density profile.
    pub rayleigh_density: DensityProfile,
    /// Whether Mie particles are modelled at all.
    pub mie_enabled: bool,
    /// Mie scattering coefficient at density 1 (m⁻¹).
    pub mie_scattering: [f64; 3],
    /// Mie extinction coefficient at density 1 (m⁻¹); at least the scattering coefficient.
    pub mie_extinction: [f64; 3],
    /// Mie density profile.
    pub mie_density: DensityProfile,
    /// Mie phase asymmetry g, in (−1, 1).
    pub mie_g: f64,
    /// Mie phase function model.
    pub mie_phase: MiePhase,
    /// Whether the absorbing layer (ozone) is modelled.
    pub ozone_enabled: bool,
    /// Absorption (ozone) extinction coefficient at density 1 (m⁻¹).
    pub absorption_extinction: [f64; 3],
    /// Absorption density profile.
    pub absorption_density: DensityProfile,
    /// Whether sunlight is attenuated on its way to each scattering point. `false` is the
    /// seed paper's eq. 5 assumption (sunlight reaches every point unattenuated).
    pub sun_attenuation: bool,
    /// Solar spectral irradiance at the top of the atmosphere (W m⁻² nm⁻¹).
    pub solar_irradiance: [f64; 3],
    /// Angular radius of the sun disk (rad).
    pub sun_angular_radius: f64,
    /// Ground albedo (dimensionless, in [0, 1]).
    pub ground_albedo: [f64; 3],
    /// Largest sun zenith angle the tables cover (degrees, in (90, 180]); the lowest covered
    /// sun cosine is `cos(max_sun_zenith_deg)`. Beyond it the tables give no inscatter.
    pub max_sun_zenith_deg: f64,
}

/// A configuration error naming the bad field and value.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    /// Dotted path of the field, e.g. `mie_density.scale_height`.
    pub field: String,
    /// The offending value as written.
    pub value: String,
    /// What the value must be.
    pub reason: String,
}

impl ConfigError {
    fn new(field: impl Into<String>, value: impl fmt::Display, reason: &str) -> Self {
        ConfigError { field: field.into(), value: value.to_string(), reason: reason.to_string() }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.value.is_empty() {
            write!(f, "invalid atmosphere config: {}: {}", self.field, self.reason)
        } else {
            write!(f, "invalid atmosphere config: {} = {}: {}", self.field, self.value, self.reason)
        }
    }
}

impl std::error::Error for ConfigError {}

impl Atmosphere {
    /// Earth, after Bruneton 2017's demo: Rayleigh, Cornette–Shanks Mie with g = 0.8, an ozone
    /// tent between 10 and 40 km, sun attenuation on; sun zenith covered up to 102°.
    pub fn earth() -> Atmosphere {
        Atmosphere {
            bottom_radius: 6_360_000.0,
            top_radius: 6_460_000.0,
            rayleigh_scattering: [5.802e-6, 13.558e-6, 33.1e-6],
            rayleigh_density: DensityProfile::Exponential { scale_height: 8000.0 },
            mie_enabled: true,
            mie_scattering: [3.996e-6; 3],
            mie_extinction: [4.44e-6; 3],
            mie_density: DensityProfile::Exponential { scale_height: 1200.0 },
            mie_g: 0.8,
            mie_phase: MiePhase::CornetteShanks,
            ozone_enabled: true,
            absorption_extinction: [0.650e-6, 1.881e-6, 0.085e-6],
            absorption_density: DensityProfile::Tent { bottom: 10_000.0, peak: 25_000.0, top: 40_000.0 },
            sun_attenuation: true,
            solar_irradiance: [1.474, 1.8504, 1.91198],
            sun_angular_radius: 0.004675,
            ground_albedo: [0.1; 3],
            max_sun_zenith_deg: 102.0,
        }
    }

    /// The seed paper's simplified model on the same planet: Rayleigh and Henyey–Greenstein
    /// Mie (g = 0.76), no ozone, and no attenuation of sunlight before the scattering point
    /// (its eq. 5 assumption).
    pub fn paper() -> Atmosphere {
        Atmosphere {
            mie_g: 0.76,
            mie_phase: MiePhase::HenyeyGreenstein,
            ozone_enabled: false,
            sun_attenuation: false,
            ..Atmosphere::earth()
        }
    }

    /// A preset by name: `earth` or `paper`.
    pub fn preset(name: &str) -> Result<Atmosphere, ConfigError> {
        match name {
            "earth" => Ok(Atmosphere::earth()),
            "paper" => Ok(Atmosphere::paper()),
            other => Err(ConfigError::new("preset", format!("{other:?}"), "known presets are \"earth\" and \"paper\"")),
        }
    }

    /// Parses and validates a TOML document with every field of [`Atmosphere`].
    pub fn from_toml_str(text: &str) -> Result<Atmosphere, ConfigError> {
        let atmosphere: Atmosphere = toml::from_str(text).map_err(|e| ConfigError {
            field: "toml".into(),
            value: String::new(),
            reason: e.to_string().trim().to_string(),
        })?;
        atmosphere.validate()?;
        Ok(atmosphere)
    }

    /// The configuration as a TOML document; `from_toml_str` reads it back exactly.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("an Atmosphere always serialises to TOML")
    }

    /// Checks every field; the error names the first bad field and its value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let length = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 { Ok(()) } else { Err(ConfigError::new(name, v, "must be a finite length > 0 m")) }
        };
        length("bottom_radius", self.bottom_radius)?;
        length("top_radius", self.top_radius)?;
        if self.top_radius <= self.bottom_radius {
            return Err(ConfigError::new(
                "top_radius",
                self.top_radius,
                &format!("must exceed bottom_radius ({})", self.bottom_radius),
            ));
        }
        let bounded = |name: &str, v: [f64; 3], max: f64, why: &str| {
            for (i, c) in v.iter().enumerate() {
                if !(c.is_finite() && *c >= 0.0) {
                    return Err(ConfigError::new(format!("{name}[{i}]"), c, "must be finite and >= 0"));
                }
                if *c > max {
                    return Err(ConfigError::new(format!("{name}[{i}]"), c, &format!("must be <= {max:e} ({why})")));
                }
            }
            Ok(())
        };
        // The tables are float32: optical depths (coefficient × path, paths up to ~10⁸ m) and
        // inscatter (∝ the solar irradiance) must stay far inside its range (3.4·10³⁸), or
        // table differences become ∞ − ∞. The bounds are far beyond any physical atmosphere:
        // 10 m⁻¹ is a 10 cm mean free path (the thickest fog is ~0.4 m⁻¹), and the Sun gives
        // ~2 W m⁻² nm⁻¹ at Earth.
        const COEFFICIENT: (f64, &str) = (10.0, "a 10 cm mean free path; the tables are float32");
        const IRRADIANCE: (f64, &str) = (1e20, "the tables are float32; the Sun gives ~2 W m-2 nm-1 at Earth");
        bounded("rayleigh_scattering", self.rayleigh_scattering, COEFFICIENT.0, COEFFICIENT.1)?;
        bounded("mie_scattering", self.mie_scattering, COEFFICIENT.0, COEFFICIENT.1)?;
        bounded("mie_extinction", self.mie_extinction, COEFFICIENT.0, COEFFICIENT.1)?;
        bounded("absorption_extinction", self.absorption_extinction, COEFFICIENT.0, COEFFICIENT.1)?;
        bounded("solar_irradiance", self.solar_irradiance, IRRADIANCE.0, IRRADIANCE.1)?;
        bounded("ground_albedo", self.ground_albedo, f64::MAX, "")?;
        for i in 0..3 {
            if self.mie_extinction[i] < self.mie_scattering[i] {
                return Err(ConfigError::new(
                    format!("mie_extinction[{i}]"),
                    self.mie_extinction[i],
                    &format!("must be >= mie_scattering[{i}] ({})", self.mie_scattering[i]),
                ));
            }
            if self.ground_albedo[i] > 1.0 {
                return Err(ConfigError::new(format!("ground_albedo[{i}]"), self.ground_albedo[i], "must be <= 1"));
            }
        }
        self.rayleigh_density.validate("rayleigh_density")?;
        self.mie_density.validate("mie_density")?;
        self.absorption_density.validate("absorption_density")?;
        if !(self.mie_g.is_finite() && self.mie_g > -1.0 && self.mie_g < 1.0) {
            return Err(ConfigError::new("mie_g", self.mie_g, "must lie strictly between -1 and 1"));
        }
        if !(self.sun_angular_radius.is_finite() && self.sun_angular_radius > 0.0 && self.sun_angular_radius < 0.5) {
            return Err(ConfigError::new("sun_angular_radius", self.sun_angular_radius, "must be in (0, 0.5) rad"));
        }
        if !(self.max_sun_zenith_deg.is_finite() && self.max_sun_zenith_deg > 90.0 && self.max_sun_zenith_deg <= 180.0) {
            return Err(ConfigError::new("max_sun_zenith_deg", self.max_sun_zenith_deg, "must be in (90, 180] degrees"));
        }
        Ok(())
    }

    /// Lowest sun zenith cosine the tables cover: `cos(max_sun_zenith_deg)`.
    pub fn mu_s_min(&self) -> f64 {
        self.max_sun_zenith_deg.to_radians().cos()
    }

    /// Rayleigh scattering coefficient at altitude `h` (m⁻¹).
    pub fn rayleigh_scattering_at(&self, h: f64) -> [f64; 3] {
        scale(self.rayleigh_scattering, self.rayleigh_density.density(h))
    }

    /// Mie scattering coefficient at altitude `h` (m⁻¹); zero when Mie is disabled.
    pub fn mie_scattering_at(&self, h: f64) -> [f64; 3] {
        if self.mie_enabled { scale(self.mie_scattering, self.mie_density.density(h)) } else { [0.0; 3] }
    }

    /// Total extinction coefficient at altitude `h` (m⁻¹): Rayleigh + Mie + absorption,
    /// honouring the model switches.
    pub fn extinction_at(&self, h: f64) -> [f64; 3] {
        let rayleigh = self.rayleigh_density.density(h);
        let mie = if self.mie_enabled { self.mie_density.density(h) } else { 0.0 };
        let ozone = if self.ozone_enabled { self.absorption_density.density(h) } else { 0.0 };
        std::array::from_fn(|i| {
            self.rayleigh_scattering[i] * rayleigh + self.mie_extinction[i] * mie + self.absorption_extinction[i] * ozone
        })
    }

    /// Hex SHA-256 of the canonical TOML form: identifies the config a table was baked from.
    pub fn config_hash(&self) -> String {
        use sha2::{Digest, Sha256};
        let digest = Sha256::digest(self.to_toml_string().as_bytes());
        digest.iter().map(|b| format!("{b:02x}")).collect()
    }
}

/// The `Atmosphere` struct of `runtime/shaders/atmosphere.wgsl`, laid out as WGSL expects (f32,
/// 16-byte rows): the model switches are folded into the coefficients (Mie off zeroes the Mie
/// coefficients, ozone off the absorption), each density profile is packed as its two layers
/// (exp_term, exp_scale, linear_term, constant_term) and (lower layer's width, 0, 0, 0).
/// Shared by the bake passes and the aerial-perspective pass.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct AtmosphereUniforms {
    pub bottom_radius: f32,
    pub top_radius: f32,
    pub mu_s_min: f32,
    pub sun_angular_radius: f32,
    pub rayleigh_scattering: [f32; 4],
    pub mie_scattering: [f32; 4],
    pub mie_extinction: [f32; 4],
    pub absorption_extinction: [f32; 4],
    pub solar_irradiance: [f32; 4],
    /// Rayleigh, Mie, ozone.
    pub densities: [[[f32; 4]; 3]; 3],
}

impl AtmosphereUniforms {
    pub fn new(a: &Atmosphere) -> AtmosphereUniforms {
        let rgb4 = |v: [f64; 3], on: bool| if on { [v[0] as f32, v[1] as f32, v[2] as f32, 0.0] } else { [0.0; 4] };
        let layers = |p: &DensityProfile| {
            let [lower, upper] = p.layers();
            let pack = |l: DensityLayer| [l.exp_term as f32, l.exp_scale as f32, l.linear_term as f32, l.constant_term as f32];
            [pack(lower), pack(upper), [lower.width as f32, 0.0, 0.0, 0.0]]
        };
        AtmosphereUniforms {
            bottom_radius: a.bottom_radius as f32,
            top_radius: a.top_radius as f32,
            mu_s_min: a.mu_s_min() as f32,
            sun_angular_radius: a.sun_angular_radius as f32,
            rayleigh_scattering: rgb4(a.rayleigh_scattering, true),
            mie_scattering: rgb4(a.mie_scattering, a.mie_enabled),
            // .w: the vertical Mie column c_M (m), the normalization model's Mie scale height.
            mie_extinction: {
                let mut v = rgb4(a.mie_extinction, a.mie_enabled);
                v[3] = crate::normalization::mie_vertical_column(a) as f32;
                v
            },
            absorption_extinction: rgb4(a.absorption_extinction, a.ozone_enabled),
            solar_irradiance: rgb4(a.solar_irradiance, true),
            densities: [layers(&a.rayleigh_density), layers(&a.mie_density), layers(&a.absorption_density)],
        }
    }
}

fn scale(v: [f64; 3], s: f64) -> [f64; 3] {
    [v[0] * s, v[1] * s, v[2] * s]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_round_trip_through_toml() {
        for a in [Atmosphere::earth(), Atmosphere::paper()] {
            a.validate().unwrap();
            let back = Atmosphere::from_toml_str(&a.to_toml_string()).unwrap();
            assert_eq!(a, back);
            assert_eq!(a.config_hash(), back.config_hash());
        }
        assert_ne!(Atmosphere::earth().config_hash(), Atmosphere::paper().config_hash());
    }

    #[test]
    fn density_profiles() {
        let e = DensityProfile::Exponential { scale_height: 8000.0 };
        assert!((e.density(8000.0) - (-1.0f64).exp()).abs() < 1e-15);
        assert_eq!(e.density(-10.0), 1.0);
        let t = DensityProfile::Tent { bottom: 10_000.0, peak: 25_000.0, top: 40_000.0 };
        assert_eq!(t.density(5_000.0), 0.0);
        assert!((t.density(17_500.0) - 0.5).abs() < 1e-12);
        assert!((t.density(25_000.0) - 1.0).abs() < 1e-12);
        assert!((t.density(32_500.0) - 0.5).abs() < 1e-12);
        assert_eq!(t.density(45_000.0), 0.0);
    }

    fn field_of(toml_edit: impl Fn(&mut Atmosphere)) -> String {
        let mut a = Atmosphere::earth();
        toml_edit(&mut a);
        a.validate().unwrap_err().field
    }

    #[test]
    fn bad_fields_are_named() {
        assert_eq!(field_of(|a| a.rayleigh_scattering[1] = -1.0), "rayleigh_scattering[1]");
        assert_eq!(field_of(|a| a.mie_scattering[0] = f64::NAN), "mie_scattering[0]");
        assert_eq!(field_of(|a| a.top_radius = a.bottom_radius), "top_radius");
        assert_eq!(field_of(|a| a.mie_g = 1.0), "mie_g");
        assert_eq!(field_of(|a| a.mie_g = -1.5), "mie_g");
        assert_eq!(field_of(|a| a.mie_density = DensityProfile::Exponential { scale_height: 0.0 }), "mie_density.scale_height");
        assert_eq!(field_of(|a| a.mie_extinction[2] = 1e-6), "mie_extinction[2]");
        assert_eq!(field_of(|a| a.solar_irradiance[2] = f64::INFINITY), "solar_irradiance[2]");
        assert_eq!(field_of(|a| a.solar_irradiance[0] = 1e21), "solar_irradiance[0]");
        assert_eq!(field_of(|a| a.absorption_extinction[1] = 11.0), "absorption_extinction[1]");
        assert_eq!(field_of(|a| a.max_sun_zenith_deg = 80.0), "max_sun_zenith_deg");
        assert_eq!(
            field_of(|a| a.absorption_density = DensityProfile::Tent { bottom: 1.0, peak: 1.0, top: 2.0 }),
            "absorption_density.peak"
        );
        let err = Atmosphere::from_toml_str("bottom_radius = 1.0").unwrap_err();
        assert_eq!(err.field, "toml");
        let mut text = Atmosphere::earth().to_toml_string();
        text = text.replace("mie_g = 0.8", "mie_g = 2.0");
        let err = Atmosphere::from_toml_str(&text).unwrap_err();
        assert_eq!((err.field.as_str(), err.value.as_str()), ("mie_g", "2"));
        assert!(err.to_string().contains("mie_g = 2"), "{err}");
    }
}
