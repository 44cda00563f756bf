//! Scene profiles: what a scene uses, and the smallest tables that serve it.
//!
//! A [`Profile`] says which viewer heights a scene has, whether its sun goes below the
//! horizon, which effects it shows (Mie haze, ozone, aerial perspective up to a distance) and
//! how accurate its sky must be. [`plan`] turns it into bake options and an atmosphere:
//! - effects the scene does not use are switched off, and what only they need is not baked
//!   (no Mie particles: no Mie table; see [`skylut::Luts::has_mie`]);
//! - the inscatter table covers only the viewer heights the scene has (plus, with
//!   table-based aerial perspective, the heights of the scene points it is applied to), and a
//!   scene that stays within a few metres of the ground gets a single height row;
//! - a day-only scene gets no twilight rows: the sun axis stops where the sun disk sets for
//!   the highest viewer, and its sizes need only meet the daytime target (a scene with
//!   twilight also keeps the twilight error no worse than the full default set's);
//! - the sizes are the smallest (in bytes) that the [`ErrorModel`], fitted to the `skylut
//!   eval` sweep (`docs/accuracy/sweep.csv`), predicts to meet the accuracy target.
//!
//! The model is first order (see [`ErrorModel`]); `skylut bake --profile … --verify` and the
//! profile table of `docs/ACCURACY.md` measure what each plan achieves.

use crate::accuracy::Query;
use crate::bake::BakeOptions;
use serde::Deserialize;
use skylut::mapping::{LutDomain, Parameterization};
use skylut::{AerialMode, Atmosphere, LutSizes, Precision};

/// Aerial perspective as a scene uses it.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AerialUse {
    /// Farthest scene point it is applied to (m).
    pub max_distance_m: f64,
    /// Highest scene point it is applied to (m above the ground).
    pub max_object_height_m: f64,
}

/// What a scene uses. Built-ins: [`Profile::builtin`]; files: [`Profile::from_toml_str`].
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    pub name: String,
    /// Highest viewer height (m above the ground). Viewers above the atmosphere (`orbit`)
    /// see it from its top, so any value ≥ the atmosphere's thickness means "the whole".
    pub max_view_height_m: f64,
    /// Whether the sun goes below the horizon (twilight, down to the atmosphere's
    /// `max_sun_zenith_deg`).
    pub twilight: bool,
    /// Whether Mie particles (haze, the sun's aureole) are modelled.
    pub mie: bool,
    /// Whether the ozone layer is modelled.
    pub ozone: bool,
    /// Aerial perspective, if the scene applies it to its geometry.
    pub aerial: Option<AerialUse>,
    /// Accuracy target: RMS relative error of the daytime sky radiance over the profile's
    /// domain (e.g. 0.01 = 1 %).
    pub target_rms: f64,
    /// Multiple scattering: `off`, `lut` or `orders-N`; absent, [`plan`] picks the cheapest
    /// measured configuration that meets the target against the path tracer.
    #[serde(default)]
    pub multiple_scattering: Option<String>,
}

/// A profile error naming the bad field and value.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("profile {field} = {value}: {reason}")]
pub struct ProfileError {
    pub field: String,
    pub value: String,
    pub reason: String,
}

fn bad(field: &str, value: impl std::fmt::Display, reason: &str) -> ProfileError {
    ProfileError { field: field.into(), value: value.to_string(), reason: reason.into() }
}

impl Profile {
    /// `ground` (viewers 0–100 m, aerial perspective to 20 km on terrain up to 2 km),
    /// `flight` (0–20 km, aerial perspective to 150 km), `orbit` (up to space, aerial
    /// perspective to 2 000 km); all with twilight, Mie and ozone and a 1 % target.
    pub fn builtin(name: &str) -> Result<Profile, ProfileError> {
        let base = |name: &str, h: f64, aerial: AerialUse| Profile {
            name: name.into(),
            max_view_height_m: h,
            twilight: true,
            mie: true,
            ozone: true,
            aerial: Some(aerial),
            target_rms: 0.01,
            multiple_scattering: None,
        };
        match name {
            "ground" => Ok(base("ground", 100.0, AerialUse { max_distance_m: 20_000.0, max_object_height_m: 2_000.0 })),
            "flight" => Ok(base("flight", 20_000.0, AerialUse { max_distance_m: 150_000.0, max_object_height_m: 20_000.0 })),
            "orbit" => Ok(base("orbit", f64::INFINITY, AerialUse { max_distance_m: 2_000_000.0, max_object_height_m: 100_000.0 })),
            other => Err(bad("name", other, "unknown built-in profile (known: ground, flight, orbit) and not a .toml file")),
        }
    }

    /// A profile from TOML (every field of [`Profile`]; `aerial` a table or absent).
    pub fn from_toml_str(text: &str) -> Result<Profile, ProfileError> {
        let p: Profile = toml::from_str(text).map_err(|e| bad("file", "…", &e.to_string()))?;
        p.validate()?;
        Ok(p)
    }

    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<(), ProfileError> {
        if !(self.max_view_height_m >= 0.0) {
            return Err(bad("max_view_height_m", self.max_view_height_m, "must be ≥ 0 (use inf for space)"));
        }
        if !(self.target_rms > 0.0 && self.target_rms.is_finite()) {
            return Err(bad("target_rms", self.target_rms, "must be a positive fraction, e.g. 0.01 for 1 %"));
        }
        if let Some(m) = &self.multiple_scattering {
            if m != "off" {
                skylut::MultipleMethod::from_name(m).map_err(|e| bad("multiple_scattering", m, &e))?;
            }
        }
        if let Some(a) = self.aerial {
            if !(a.max_distance_m > 0.0) {
                return Err(bad("aerial.max_distance_m", a.max_distance_m, "must be > 0"));
            }
            if !(a.max_object_height_m >= 0.0) {
                return Err(bad("aerial.max_object_height_m", a.max_object_height_m, "must be ≥ 0"));
            }
        }
        Ok(())
    }

    /// Whether a query lies in this profile's domain (viewer height, sun range) for
    /// `atmosphere`'s thickness.
    pub fn covers(&self, q: &Query, thickness: f64) -> bool {
        q.height_m <= self.max_view_height_m.min(thickness) && (self.twilight || q.sun_zenith_deg <= 90.0)
    }
}

/// One measured point of the error model: sizes and the errors the sweep measured.
#[derive(Clone, Copy, Debug)]
struct SweepPoint {
    sizes: LutSizes,
    horizon_aware: bool,
    half: bool,
    default_samples: bool,
    sky_rms: f64,
    twilight_rms: f64,
}

/// The error model: the sweep's one-axis-at-a-time measurements around the default, read as
/// a product of per-axis factors. For each inscatter axis a ∈ {ν, μs, μ, r}, f_a(n) is
/// log E(n) − log E(default) from the sweep rows that vary only that axis, piecewise linear
/// in log n between measured sizes; beyond the largest size measured it stays flat (no gain
/// assumed), and below the smallest the model makes no prediction (no such plan is made). A prediction is
/// E(sizes) = E(default) · exp(Σ_a f_a(n_a^eff)), where n^eff is the size the axis would need
/// over the full domain for the same texel spacing: a table over fewer heights packs its rows
/// closer (even in ρ); the sun axis of a day-only table gets no such credit (see [`plan`]). Axes interact, so this is first order: it picks the
/// candidates, and `--verify` / ACCURACY.md measure the result.
#[derive(Clone, Debug)]
pub struct ErrorModel {
    default: SweepPoint,
    /// Per axis (ν, μs, μ, r): (log n, log E − log E_default), sorted by n.
    axes: [Vec<(f64, f64, f64)>; 4],
}

/// The sweep the default error model is fitted to (written by `skylut eval`).
pub const SWEEP_CSV: &str = include_str!("../../../docs/accuracy/sweep.csv");

impl ErrorModel {
    /// The model of the committed sweep ([`SWEEP_CSV`]).
    pub fn committed() -> Result<ErrorModel, String> {
        ErrorModel::from_sweep_csv(SWEEP_CSV)
    }

    /// Fits the model to a `sweep.csv` written by `skylut eval`.
    pub fn from_sweep_csv(text: &str) -> Result<ErrorModel, String> {
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().ok_or("sweep.csv is empty")?.split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).ok_or(format!("sweep.csv has no column {name}"));
        let (c_nu, c_mu_s, c_mu, c_r) = (col("nu")?, col("mu_s")?, col("mu")?, col("r")?);
        let (c_od_mu, c_od_r, c_prec, c_sv) = (col("od_mu")?, col("od_r")?, col("precision")?, col("samples_view")?);
        let (c_sky, c_tw, c_axis) = (col("sky_all_rms")?, col("twilight_all_rms")?, col("axis")?);
        let c_map = header.iter().position(|h| *h == "mapping");
        let c_encoding = header.iter().position(|h| *h == "encoding");
        let mut points = Vec::new();
        let mut default = None;
        for line in lines.filter(|l| !l.trim().is_empty()) {
            let f: Vec<&str> = line.split(',').collect();
            let num = |c: usize| f.get(c).and_then(|v| v.parse::<f64>().ok()).ok_or(format!("sweep.csv: bad row {line:?}"));
            let sizes = LutSizes {
                optical_depth_mu: num(c_od_mu)? as u32,
                optical_depth_r: num(c_od_r)? as u32,
                inscatter_nu: num(c_nu)? as u32,
                inscatter_mu_s: num(c_mu_s)? as u32,
                inscatter_mu: num(c_mu)? as u32,
                inscatter_r: num(c_r)? as u32,
            };
            let p = SweepPoint {
                sizes,
                horizon_aware: c_map.map_or(true, |c| f.get(c) != Some(&"linear"))
                    && c_encoding.map_or(true, |c| f.get(c) == Some(&"default")),
                half: f.get(c_prec) == Some(&"half"),
                default_samples: num(c_sv)? as u32 == crate::Samples::BAKE.view,
                sky_rms: num(c_sky)?,
                twilight_rms: num(c_tw)?,
            };
            if f.get(c_axis) == Some(&"default") {
                default = Some(p);
            }
            points.push(p);
        }
        let default = default.ok_or("sweep.csv has no default row")?;
        let d = default.sizes;
        let axis_of = |s: &LutSizes| [s.inscatter_nu, s.inscatter_mu_s, s.inscatter_mu, s.inscatter_r];
        let dn = axis_of(&d);
        let mut axes: [Vec<(f64, f64, f64)>; 4] = Default::default();
        for p in points.iter().filter(|p| p.horizon_aware && p.half && p.default_samples) {
            let n = axis_of(&p.sizes);
            let same_od = p.sizes.optical_depth_mu == d.optical_depth_mu && p.sizes.optical_depth_r == d.optical_depth_r;
            let differing: Vec<usize> = (0..4).filter(|&a| n[a] != dn[a]).collect();
            let which = match differing.as_slice() {
                [] if same_od => (0..4).collect::<Vec<_>>(),
                [a] if same_od => vec![*a],
                _ => continue,
            };
            for a in which {
                let entry = ((n[a] as f64).ln(), (p.sky_rms / default.sky_rms).ln(), (p.twilight_rms / default.twilight_rms).ln());
                if !axes[a].iter().any(|e| e.0 == entry.0) {
                    axes[a].push(entry);
                }
            }
        }
        for a in &mut axes {
            a.sort_by(|x, y| x.0.total_cmp(&y.0));
        }
        Ok(ErrorModel { default, axes })
    }

    /// The default configuration's sizes and its measured (day sky, twilight) RMS.
    pub fn default_point(&self) -> (LutSizes, f64, f64) {
        (self.default.sizes, self.default.sky_rms, self.default.twilight_rms)
    }

    /// f_a(n) (see the type's doc), or `None` below the smallest size measured: extrapolating
    /// down was measured to be far too optimistic (μs = 8 by day: predicted 0.66 %, measured
    /// 2.3 %), since errors grow faster than any slope seen near the default.
    fn factor(&self, axis: usize, n_eff: f64, twilight: bool) -> Option<f64> {
        let pts = &self.axes[axis];
        let pick = |p: &(f64, f64, f64)| if twilight { p.2 } else { p.1 };
        if pts.len() < 2 {
            return (n_eff.ln() >= pts.first().map_or(f64::NEG_INFINITY, |p| p.0 - 1e-9)).then_some(0.0);
        }
        let x = n_eff.max(1.0).ln();
        if x < pts[0].0 - 1e-9 {
            return None;
        }
        if x >= pts[pts.len() - 1].0 {
            return Some(pick(&pts[pts.len() - 1]));
        }
        let i = pts.iter().rposition(|p| p.0 <= x).unwrap_or(0).min(pts.len() - 2);
        let (a, b) = (&pts[i], &pts[i + 1]);
        let t = (x - a.0) / (b.0 - a.0);
        Some(pick(a) + t * (pick(b) - pick(a)))
    }

    /// Predicted (day sky RMS, twilight RMS) for inscatter sizes given as effective sizes
    /// over the full domain, `[ν, μs, μ, r]`; `None` where an axis is below the sweep's
    /// smallest size (the model does not extrapolate down).
    pub fn predict(&self, n_eff: [f64; 4]) -> Option<(f64, f64)> {
        let mut sky = 0.0;
        let mut twilight = 0.0;
        for a in 0..4 {
            sky += self.factor(a, n_eff[a], false)?;
            twilight += self.factor(a, n_eff[a], true)?;
        }
        Some((self.default.sky_rms * sky.exp(), self.default.twilight_rms * twilight.exp()))
    }
}

/// What [`plan`] decided for a profile.
#[derive(Clone, Debug)]
pub struct Plan {
    pub profile: Profile,
    /// The atmosphere to bake: the preset with the profile's effects switched on/off and,
    /// for a day-only scene, the sun range cut where the sun sets for the highest viewer.
    pub atmosphere: Atmosphere,
    pub options: BakeOptions,
    /// The aerial-perspective mode the scene should use (none without aerial perspective).
    pub aerial_mode: Option<AerialMode>,
    /// Predicted day sky RMS and twilight RMS.
    pub predicted_sky_rms: f64,
    pub predicted_twilight_rms: f64,
    /// Stored bytes of the planned tables and of the full default set.
    pub bytes: u64,
    pub full_bytes: u64,
    /// Why each choice was made, one line each.
    pub reasons: Vec<String>,
}

/// The Exponential aerial mode's measured L RMS error by distance (docs/AERIAL.md and the
/// aerial table of ACCURACY.md: 0.04 % to 1 km, 0.2 % at 10 km, 1.6 % at 50 km, 9 % at 200 km),
/// interpolated in log distance: below the target it needs no inscatter table heights beyond
/// the viewers', since it integrates the densities in closed form.
fn exponential_mode_rms(distance_m: f64) -> f64 {
    const MEASURED: [(f64, f64); 4] = [(1_000.0, 0.0004), (10_000.0, 0.002), (50_000.0, 0.016), (200_000.0, 0.09)];
    let x = distance_m.max(1.0).ln();
    if x <= MEASURED[0].0.ln() {
        return MEASURED[0].1;
    }
    for w in MEASURED.windows(2) {
        if x <= w[1].0.ln() {
            let t = (x - w[0].0.ln()) / (w[1].0.ln() - w[0].0.ln());
            return (w[0].1.ln() + t * (w[1].1.ln() - w[0].1.ln())).exp();
        }
    }
    f64::INFINITY
}

/// Horizon-aware ρ = √(r² − R²) of a height h above a planet of radius R (m).
fn rho(bottom: f64, h: f64) -> f64 {
    (h * (2.0 * bottom + h)).max(0.0).sqrt()
}

/// Rows a table covering `range` m needs for the texel spacing `n_full` rows give over the
/// whole atmosphere (horizon-aware: even in ρ).
fn r_eff(a: &Atmosphere, range: f64, n: u32) -> f64 {
    let thickness = a.top_radius - a.bottom_radius;
    if n <= 1 {
        return f64::NAN;
    }
    (n as f64 - 1.0) * rho(a.bottom_radius, thickness) / rho(a.bottom_radius, range).max(1e-9) + 1.0
}

/// Plans the smallest bake of `base` (an atmosphere preset) for `profile`.
pub fn plan(base: &Atmosphere, profile: &Profile, model: &ErrorModel) -> Result<Plan, ProfileError> {
    plan_with_multiple_study(base, profile, model, MULTIPLE_CSV)
}

/// [`plan`] with the multiple-scattering choice read from `multiple_csv` (the CSV
/// `skylut eval` writes, [`MULTIPLE_CSV`] being the committed one): the eval plans its profiles
/// with the study it has just run, so that its report quotes that study's figures.
pub fn plan_with_multiple_study(base: &Atmosphere, profile: &Profile, model: &ErrorModel, multiple_csv: &str) -> Result<Plan, ProfileError> {
    profile.validate()?;
    let mut reasons = Vec::new();
    let mut a = base.clone();
    a.mie_enabled = profile.mie;
    a.ozone_enabled = profile.ozone;
    if !profile.mie {
        reasons.push("no Mie particles: no Mie table is baked or bound".into());
    }
    let thickness = a.top_radius - a.bottom_radius;
    let viewer_top = profile.max_view_height_m.min(thickness);
    // Aerial perspective: the closed-form Exponential mode where it meets the target at the
    // farthest distance (it needs no table rows above the viewers), else the Lut mode, whose
    // second lookup sits at the scene point, so the table must reach the highest one.
    let (aerial_mode, covered) = match profile.aerial {
        None => (None, viewer_top),
        Some(u) if exponential_mode_rms(u.max_distance_m) <= profile.target_rms => {
            reasons.push(format!(
                "aerial perspective to {} km: the exponential mode's measured {:.2} % meets the target, so no table rows above the viewers",
                u.max_distance_m / 1e3,
                100.0 * exponential_mode_rms(u.max_distance_m)
            ));
            (Some(AerialMode::Exponential), viewer_top)
        }
        Some(u) => {
            let top = viewer_top.max(u.max_object_height_m.min(thickness));
            reasons.push(format!(
                "aerial perspective to {} km needs the lut mode; the table covers scene points up to {:.0} m",
                u.max_distance_m / 1e3,
                top
            ));
            (Some(AerialMode::Lut), top)
        }
    };
    if !profile.twilight {
        // The sun disk sets for the highest viewer at 90° + the horizon's dip + its radius.
        let dip = (a.bottom_radius / (a.bottom_radius + viewer_top)).acos().to_degrees();
        let zenith = 90.0 + dip + a.sun_angular_radius.to_degrees() + 0.05;
        if zenith < a.max_sun_zenith_deg {
            reasons.push(format!("day only: sun zeniths up to {zenith:.2}° (the disk sets there for the highest viewer), no twilight rows"));
            a.max_sun_zenith_deg = zenith;
        }
    }
    a.validate().map_err(|e| bad(&e.field, &e.value, &e.reason))?;

    let (default_sizes, _, default_twilight) = model.default_point();
    let full_bytes = crate::eval::table_bytes(&default_sizes, Precision::Half, true);
    let bytes_of = |s: &LutSizes| crate::eval::table_bytes(s, Precision::Half, a.mie_enabled);
    let single_row_ok = covered <= 0.0125 * rayleigh_scale_height(&a);
    let mut best: Option<(u64, LutSizes, f64, f64)> = None;
    for nu in [1, 2, 4, 8, 16] {
        for mu_s in [8, 12, 16, 24, 32, 48, 64] {
            for mu in [32, 48, 64, 96, 128, 192] {
                for r in [1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48] {
                    let n_r = if r == 1 {
                        if !single_row_ok {
                            continue;
                        }
                        f64::INFINITY
                    } else {
                        r_eff(&a, covered, r)
                    };
                    // No credit for a day-only sun axis: its μs mapping (Bruneton's, with μs_min
                    // near the horizon) spreads texels differently, and crediting it with the
                    // full table's density over the day range (n / fraction of the axis) was
                    // measured to miss the target 3× (2.3–2.6 % RMS vs 1 %). A day-only plan
                    // gains from dropping the twilight requirement instead.
                    let n_mu_s = mu_s as f64;
                    let Some((sky, twilight)) = model.predict([nu as f64, n_mu_s, mu as f64, n_r]) else { continue };
                    // A single row reads the sky at the ground for every viewer: over a range
                    // of h the Rayleigh column above changes by ≈ h/H, half of it on average.
                    let sky = if r == 1 { sky + 0.5 * covered / rayleigh_scale_height(&a) } else { sky };
                    // Margin: the model is first order; twilight no worse than the default set.
                    if sky > 0.8 * profile.target_rms || (profile.twilight && twilight > default_twilight * 1.05) {
                        continue;
                    }
                    let sizes = LutSizes { inscatter_nu: nu, inscatter_mu_s: mu_s, inscatter_mu: mu, inscatter_r: r, ..default_sizes };
                    let bytes = bytes_of(&sizes);
                    if best.as_ref().map_or(true, |b| bytes < b.0) {
                        best = Some((bytes, sizes, sky, twilight));
                    }
                }
            }
        }
    }
    let (bytes, sizes, predicted_sky_rms, predicted_twilight_rms) = best.ok_or_else(|| {
        bad("target_rms", profile.target_rms, "no table size the error model knows meets it (the largest measured sizes set the limit)")
    })?;
    if sizes.inscatter_r == 1 {
        reasons.push(format!("viewers and scene points within {covered:.0} m: a single height row"));
    }
    let domain = LutDomain {
        parameterization: Parameterization::HorizonAware,
        max_view_height: (covered < thickness).then_some(covered.max(1.0)),
    };
    let (mut multiple, _) = choose_multiple(profile, multiple_csv, &mut reasons)?;
    // A table over fewer heights: the multiple-scattering table covers the same heights as the
    // inscatter table (its mapping's domain), with no more height rows than it (at least 2).
    // First order, like the sizes: the errors of `choose_multiple` are of the full table.
    if multiple.method.is_some() && sizes.inscatter_r < multiple.sizes.r {
        multiple.sizes.r = sizes.inscatter_r.max(2);
        reasons.push(format!("multiple-scattering table: {} height rows over the same heights as the inscatter table", multiple.sizes.r));
    }
    // Tables as held in memory (half radiance, float irradiance), like the single-scattering
    // bytes above; the full default set has the default multiple scattering.
    let bytes = bytes + multiple_table_bytes(&multiple);
    let full_bytes = full_bytes + multiple_table_bytes(&crate::bake::MultipleOptions::default_orders());
    let options = BakeOptions { sizes, precision: Precision::Half, samples: crate::Samples::BAKE, domain, multiple, ..BakeOptions::default() };
    Ok(Plan {
        profile: profile.clone(),
        atmosphere: a,
        options,
        aerial_mode,
        predicted_sky_rms,
        predicted_twilight_rms,
        bytes,
        full_bytes,
        reasons,
    })
}

/// The multiple-scattering study the choice of [`choose_multiple`] reads (written by
/// `skylut eval`: error of the total sky radiance against the path tracer and CPU bake time
/// per configuration of [`crate::multiple_study::multiple_sweep`]).
pub const MULTIPLE_CSV: &str = include_str!("../../../docs/accuracy/multiple.csv");

/// The multiple scattering of a profile: the one it names, else the cheapest configuration
/// ([`bake_work`], not the measured CPU time, which a shared machine blurs by ±20 %) of the
/// study `multiple_csv` (the committed [`MULTIPLE_CSV`] outside the eval) whose measured
/// daytime RMS against the path tracer
/// meets the target, whose sunset RMS is within twice it (issue 9's ratio of the two bounds),
/// and — for a scene with twilight — whose twilight RMS is no worse than the default's by more
/// than 5 %. The errors are of the default single-scattering tables plus that multiple
/// scattering; a smaller single-scattering table adds its own error (the sizes' model).
/// Returns the options and the measured bytes of their tables (0 when unknown or off).
pub fn choose_multiple(profile: &Profile, multiple_csv: &str, reasons: &mut Vec<String>) -> Result<(crate::bake::MultipleOptions, u64), ProfileError> {
    use crate::bake::MultipleOptions;
    let configs = crate::multiple_study::multiple_sweep(false);
    let options_of = |name: &str| configs.iter().find(|c| c.name == name).map(|c| c.options);
    if let Some(name) = &profile.multiple_scattering {
        reasons.push(format!("multiple scattering {name}, as the profile says"));
        if name == "off" {
            return Ok((MultipleOptions::default(), 0));
        }
        let method = skylut::MultipleMethod::from_name(name).map_err(|e| bad("multiple_scattering", name, &e))?;
        let bytes = multiple_rows(multiple_csv).ok().and_then(|rows| rows.iter().find(|r| r.name == *name).map(|r| r.bytes)).unwrap_or(0);
        return Ok((MultipleOptions { method: Some(method), ..MultipleOptions::default_orders() }, bytes));
    }
    let rows = multiple_rows(multiple_csv).map_err(|e| bad("multiple_scattering", "(auto)", &e))?;
    let default_name = format!("orders-{}", crate::bake::multiple::DEFAULT_ORDERS);
    let default = rows.iter().find(|r| r.name == default_name).ok_or_else(|| bad("multiple_scattering", "(auto)", "the committed study has no default row"))?;
    let mut candidates: Vec<(&MultipleRow, f64)> = rows.iter().filter_map(|r| options_of(&r.name).map(|o| (r, bake_work(&o)))).collect();
    candidates.sort_by(|a, b| a.1.total_cmp(&b.1));
    let candidates = candidates.into_iter().map(|(r, _)| r);
    let chosen = candidates.into_iter().find(|r| {
        r.day_rms <= profile.target_rms && r.sunset_rms <= 2.0 * profile.target_rms && (!profile.twilight || r.twilight_rms <= 1.05 * default.twilight_rms)
    });
    let Some(row) = chosen else {
        return Err(bad("target_rms", profile.target_rms, "no measured multiple-scattering configuration meets it against the path tracer"));
    };
    reasons.push(format!(
        "multiple scattering {}: the cheapest measured ({:.1} s of CPU bake) with day RMS {:.2} % (target {:.2} %), sunset {:.2} %{} against the path tracer",
        row.name,
        row.cpu_s,
        100.0 * row.day_rms,
        100.0 * profile.target_rms,
        100.0 * row.sunset_rms,
        if profile.twilight { format!(", twilight {:.1} % (default {:.1} %)", 100.0 * row.twilight_rms, 100.0 * default.twilight_rms) } else { String::new() }
    ));
    Ok((options_of(&row.name).expect("filtered above"), row.bytes))
}

/// Bytes of a set's multiple-scattering tables as held in memory: the radiance table in half
/// (RGB), the sky irradiance in float (RGB); 0 without multiple scattering.
pub fn multiple_table_bytes(o: &crate::bake::MultipleOptions) -> u64 {
    if o.method.is_none() {
        return 0;
    }
    (o.sizes.texel_count() * 3 * 2 + o.irradiance_sizes.texel_count() * 3 * 4) as u64
}

/// A deterministic measure of a multiple-scattering bake's work, in table texels × gathering
/// directions: per order after the first, the scattering density gathers every direction of
/// the sphere at every texel and the ray integral reads the density at ~3 pieces × the
/// Gauss–Legendre nodes; Hillaire's LUT does one ray integral (its Ψ table is negligible).
fn bake_work(o: &crate::bake::MultipleOptions) -> f64 {
    let texels = o.sizes.texel_count() as f64;
    let directions = (2 * o.directions * o.directions) as f64;
    let integral = 3.0 * crate::Samples::BAKE.view as f64;
    match o.method {
        None => 0.0,
        Some(skylut::MultipleMethod::Lut) => texels * integral,
        Some(skylut::MultipleMethod::Orders(n)) => (n - 1) as f64 * texels * (directions + integral),
    }
}

/// One row of [`MULTIPLE_CSV`].
#[derive(Clone, Debug)]
struct MultipleRow {
    name: String,
    cpu_s: f64,
    day_rms: f64,
    sunset_rms: f64,
    twilight_rms: f64,
    bytes: u64,
}

fn multiple_rows(text: &str) -> Result<Vec<MultipleRow>, String> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().ok_or("multiple.csv is empty")?.split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).ok_or(format!("multiple.csv has no column {name}"));
    let (c_name, c_cpu, c_day, c_sunset, c_twilight, c_bytes) = (col("config")?, col("bake_cpu_s")?, col("day_rms")?, col("sunset_rms")?, col("twilight_rms")?, col("bytes")?);
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let num = |c: usize| f.get(c).and_then(|v| v.parse::<f64>().ok()).ok_or(format!("multiple.csv: bad row {l:?}"));
            Ok(MultipleRow { name: f[c_name].to_string(), cpu_s: num(c_cpu)?, day_rms: num(c_day)?, sunset_rms: num(c_sunset)?, twilight_rms: num(c_twilight)?, bytes: num(c_bytes)? as u64 })
        })
        .collect()
}

/// Scale height of the Rayleigh density near the ground (m), from its profile: the height
/// over which the density falls by e.
fn rayleigh_scale_height(a: &Atmosphere) -> f64 {
    let (d0, d1) = (a.rayleigh_density.density(0.0), a.rayleigh_density.density(1000.0));
    if d0 > 0.0 && d1 > 0.0 && d1 < d0 {
        1000.0 / (d0 / d1).ln()
    } else {
        8_000.0
    }
}

/// The measured result of a plan: its bake times and its errors over the profile's domain.
#[derive(Clone, Debug)]
pub struct Verified {
    pub bake_gpu_s: Option<f64>,
    pub bake_cpu_s: Option<f64>,
    /// Queries of the standard set inside the profile's domain.
    pub queries: usize,
    pub errors: crate::eval::GroupErrors,
}

/// The standard queries inside `plan`'s domain and their reference answers: taken from
/// `base` (queries and reference of `base_atmosphere`) when the plan's atmosphere has the same
/// physics (the covered sun range does not change the reference), else computed.
pub fn domain_reference(
    plan: &Plan,
    base_atmosphere: &Atmosphere,
    base: (&[Query], &[skylut::RaySample]),
) -> (Vec<Query>, Vec<skylut::RaySample>) {
    let a = &plan.atmosphere;
    let thickness = a.top_radius - a.bottom_radius;
    let same_physics = Atmosphere { max_sun_zenith_deg: base_atmosphere.max_sun_zenith_deg, ..a.clone() } == *base_atmosphere;
    let keep = |q: &Query| plan.profile.covers(q, thickness);
    if same_physics {
        base.0.iter().zip(base.1).filter(|(q, _)| keep(q)).map(|(q, r)| (*q, *r)).unzip()
    } else {
        let queries: Vec<Query> = base.0.iter().filter(|q| keep(q)).copied().collect();
        let reference = crate::accuracy::reference_samples(a, &queries, crate::Samples::REFERENCE);
        (queries, reference)
    }
}

/// Bakes `plan` (on the GPU if given, and on the CPU if `cpu` or no GPU) and measures the
/// tables against `reference` over `queries` (see [`domain_reference`]). Returns the tables
/// of the GPU bake when there is one.
pub fn verify(
    plan: &Plan,
    gpu: Option<&crate::gpu::Gpu>,
    cpu: bool,
    queries: &[Query],
    reference: &[skylut::RaySample],
) -> Result<(skylut::Luts, Verified), String> {
    let (luts, bake_gpu_s, bake_cpu_s) = crate::eval::bake_timed(&plan.atmosphere, &plan.options, gpu, cpu)?;
    let errors = crate::eval::group_errors(&luts, queries, reference);
    Ok((luts, Verified { bake_gpu_s, bake_cpu_s, queries: queries.len(), errors }))
}

impl Plan {
    /// The plan as TOML-like text (written as `plan.toml` next to the tables).
    pub fn describe(&self) -> String {
        let s = &self.options.sizes;
        let mut out = format!(
            "# skylut bake --profile {}: what was baked and why\nprofile = \"{}\"\nmax_view_height_m = {}\ntwilight = {}\nmie = {}\nozone = {}\ntarget_rms = {}\n",
            self.profile.name,
            self.profile.name,
            self.profile.max_view_height_m,
            self.profile.twilight,
            self.profile.mie,
            self.profile.ozone,
            self.profile.target_rms
        );
        out += &format!(
            "aerial_mode = \"{}\"\ntable_max_view_height_m = {}\nmax_sun_zenith_deg = {:.3}\nsizes = {{ optical_depth_mu = {}, optical_depth_r = {}, inscatter_nu = {}, inscatter_mu_s = {}, inscatter_mu = {}, inscatter_r = {} }}\n",
            self.aerial_mode.map_or("none", |m| m.name()),
            self.options.domain.max_view_height.map_or("full".to_string(), |h| format!("{h}")),
            self.atmosphere.max_sun_zenith_deg,
            s.optical_depth_mu,
            s.optical_depth_r,
            s.inscatter_nu,
            s.inscatter_mu_s,
            s.inscatter_mu,
            s.inscatter_r
        );
        out += &format!(
            "bytes = {}\nfull_default_bytes = {}\npredicted_sky_rms = {:.5}\npredicted_twilight_rms = {:.5}\n",
            self.bytes, self.full_bytes, self.predicted_sky_rms, self.predicted_twilight_rms
        );
        for r in &self.reasons {
            out += &format!("# {r}\n");
        }
        out
    }
}
