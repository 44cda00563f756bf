//! Sun position from UTC time and the observer's place, by NREL's Solar Position Algorithm
//! (Reda & Andreas 2003, NREL/TP-560-34302; stated uncertainty ±0.0003°, years −2000…6000),
//! as implemented by the [`solar_positioning`] crate.
//!
//! Angles are topocentric (seen from the observer, parallax included) in degrees: the zenith
//! angle from the local vertical, the azimuth from north, eastward (SPA's convention: 90° east,
//! 180° south). [`sun_direction_enu`] turns them into a unit vector in the local east-north-up
//! frame.
//!
//! ```
//! let time = skylut::sun::parse_rfc3339_utc("2003-10-17T12:30:30-07:00").unwrap();
//! let atmosphere = Some(skylut::sun::Refraction { pressure_hpa: 820.0, temperature_c: 11.0 });
//! let p = skylut::sun::sun_position(time, 39.742476, -105.1786, 1830.14, atmosphere, Some(67.0)).unwrap();
//! assert!((p.zenith_deg - 50.11162).abs() < 1e-4 && (p.azimuth_deg - 194.34024).abs() < 1e-4);
//! let d = skylut::sun::sun_direction_enu(&p); // x east, y north, z up
//! assert!(d.z > 0.0 && d.y < 0.0);
//! ```

use chrono::{DateTime, Utc};
use glam::DVec3;
use solar_positioning::{Location, RefractionCorrection, SolarPositions};

/// Topocentric sun angles in degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SunPosition {
    /// Angle from the local vertical, 0…180° (refraction-corrected when asked for).
    pub zenith_deg: f64,
    /// Angle from north, eastward, 0…360°.
    pub azimuth_deg: f64,
}

/// Local air at the observer, for SPA's refraction correction (Sæmundsson-type formula, applied
/// while the sun's centre is above about −0.83°).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refraction {
    /// Air pressure (hPa = mbar), in (0, 2000].
    pub pressure_hpa: f64,
    /// Air temperature (°C), in (−273, 100].
    pub temperature_c: f64,
}

/// Why a sun position could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SunError {
    /// An input number is non-finite or out of range; `field` is the parameter's name.
    #[error("{field} = {value}: {expected}")]
    Invalid { field: &'static str, value: f64, expected: &'static str },
    /// Text that is not an RFC 3339 timestamp.
    #[error("time {text:?} is not an RFC 3339 timestamp such as 2003-10-17T19:30:30Z ({reason})")]
    BadTime { text: String, reason: String },
    /// A time SPA (or the ΔT estimate) does not cover, or another failure inside SPA.
    #[error("time {time}: {reason}")]
    Spa { time: String, reason: String },
}

/// Largest |ΔT| accepted, in seconds (NREL's `spa.c` bound).
const MAX_DELTA_T_S: f64 = 8000.0;

/// `Ok` when `value` is finite and `in_range`, else [`SunError::Invalid`] naming `field`.
fn check(field: &'static str, value: f64, in_range: bool, expected: &'static str) -> Result<(), SunError> {
    match (value.is_finite(), in_range) {
        (true, true) => Ok(()),
        (false, _) => Err(SunError::Invalid { field, value, expected: "must be finite" }),
        (true, false) => Err(SunError::Invalid { field, value, expected }),
    }
}

/// Parses an RFC 3339 timestamp (any offset, e.g. `2003-10-17T12:30:30-07:00` or
/// `2003-10-17T19:30:30Z`) into UTC.
pub fn parse_rfc3339_utc(text: &str) -> Result<DateTime<Utc>, SunError> {
    DateTime::parse_from_rfc3339(text.trim())
        .map(|t| t.with_timezone(&Utc))
        .map_err(|e| SunError::BadTime { text: text.to_string(), reason: e.to_string() })
}

/// The topocentric sun position at `time_utc` seen from latitude `latitude_deg` (north
/// positive, [−90, 90]), longitude `longitude_deg` (east positive, [−180, 180]) and
/// `elevation_m` metres above sea level, by NREL SPA.
///
/// `atmosphere`: `Some` applies SPA's refraction correction for that air (apparent position);
/// `None` gives the geometric (unrefracted) position.
///
/// `delta_t_s`: ΔT = TT − UT1 in seconds. `None` uses the `solar_positioning` estimate
/// (Espenak & Meeus polynomials, refitted to IERS data from 2015 on, evaluated at the middle of
/// the month; about 69 s in the 2020s, years −500…3000 only). SPA's published example uses
/// ΔT = 67 s for 2003. UTC stands in for UT1 (|UT1 − UTC| < 0.9 s, ≲ 0.004° of azimuth).
///
/// Errors name the offending parameter and value: non-finite inputs, latitude or longitude
/// outside their ranges, |ΔT| > 8000 s, pressure or temperature outside [`Refraction`]'s ranges,
/// a time outside SPA's years (or the ΔT estimate's, when `delta_t_s` is `None`). Never panics.
pub fn sun_position(
    time_utc: DateTime<Utc>,
    latitude_deg: f64,
    longitude_deg: f64,
    elevation_m: f64,
    atmosphere: Option<Refraction>,
    delta_t_s: Option<f64>,
) -> Result<SunPosition, SunError> {
    check("latitude_deg", latitude_deg, (-90.0..=90.0).contains(&latitude_deg), "must be in [-90, 90]")?;
    check("longitude_deg", longitude_deg, (-180.0..=180.0).contains(&longitude_deg), "must be in [-180, 180]")?;
    check("elevation_m", elevation_m, true, "")?;
    let spa_error = |e: solar_positioning::Error| SunError::Spa { time: time_utc.to_rfc3339(), reason: e.to_string() };
    let refraction = match atmosphere {
        None => None,
        Some(Refraction { pressure_hpa, temperature_c }) => {
            // The bounds `solar_positioning` enforces, checked here to name the field.
            check("pressure_hpa", pressure_hpa, pressure_hpa > 0.0 && pressure_hpa <= 2000.0, "must be in (0, 2000]")?;
            let t_ok = temperature_c > -273.0 && temperature_c <= 100.0;
            check("temperature_c", temperature_c, t_ok, "must be in (-273, 100]")?;
            Some(RefractionCorrection::new(pressure_hpa, temperature_c).map_err(spa_error)?)
        }
    };
    let delta_t = match delta_t_s {
        Some(dt) => {
            check("delta_t_s", dt, dt.abs() <= MAX_DELTA_T_S, "must be in [-8000, 8000] s")?;
            dt
        }
        None => solar_positioning::delta_t::estimate_from_date_like(&time_utc).map_err(|e| SunError::Spa {
            time: time_utc.to_rfc3339(),
            reason: format!("{e}; give ΔT explicitly"),
        })?,
    };
    let location = Location { latitude: latitude_deg, longitude: longitude_deg };
    let p = SolarPositions::new()
        .at(&time_utc, location, elevation_m, delta_t, refraction)
        .map_err(spa_error)?;
    Ok(SunPosition { zenith_deg: p.zenith_angle(), azimuth_deg: p.azimuth() })
}

/// Unit vector towards the sun in the local east-north-up frame (x east, y north, z up):
/// (sin z · sin a, sin z · cos a, cos z) for zenith z and azimuth a.
pub fn sun_direction_enu(p: &SunPosition) -> DVec3 {
    let (sin_z, cos_z) = p.zenith_deg.to_radians().sin_cos();
    let (sin_a, cos_a) = p.azimuth_deg.to_radians().sin_cos();
    DVec3::new(sin_z * sin_a, sin_z * cos_a, cos_z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use chrono::TimeZone;

    /// NREL SPA's example (NREL/TP-560-34302, Appendix A.5, and `spa_tester.c`).
    const SPA_LAT: f64 = 39.742476;
    const SPA_LON: f64 = -105.1786;
    const SPA_ELEVATION: f64 = 1830.14;
    const SPA_AIR: Refraction = Refraction { pressure_hpa: 820.0, temperature_c: 11.0 };
    const SPA_DELTA_T: f64 = 67.0;
    const SPA_ZENITH: f64 = 50.11162;
    const SPA_AZIMUTH: f64 = 194.34024;
    /// SPA's stated uncertainty is ±0.0003° and the example is published to 1e-5° (1e-6° in
    /// `spa_tester`'s output); the same algorithm must reproduce it to that rounding, so 1e-4°
    /// leaves room only for rounding, not for a different algorithm or a wrong ΔT / time zone
    /// (1 s of time is ~0.004° of azimuth here).
    const TOL_DEG: f64 = 1e-4;

    fn spa_time() -> DateTime<Utc> {
        Utc.with_ymd_and_hms(2003, 10, 17, 19, 30, 30).unwrap()
    }

    #[test]
    fn sun_spa_published_example() {
        let p = sun_position(spa_time(), SPA_LAT, SPA_LON, SPA_ELEVATION, Some(SPA_AIR), Some(SPA_DELTA_T)).unwrap();
        let (dz, da) = (p.zenith_deg - SPA_ZENITH, p.azimuth_deg - SPA_AZIMUTH);
        eprintln!("SPA example: zenith {:.7} (Δ {dz:+.2e}), azimuth {:.7} (Δ {da:+.2e})", p.zenith_deg, p.azimuth_deg);
        assert!(dz.abs() < TOL_DEG, "zenith {} vs {SPA_ZENITH}", p.zenith_deg);
        assert!(da.abs() < TOL_DEG, "azimuth {} vs {SPA_AZIMUTH}", p.azimuth_deg);
    }

    #[test]
    fn sun_rfc3339_local_time_is_the_same_instant() {
        let t = parse_rfc3339_utc("2003-10-17T12:30:30-07:00").unwrap();
        assert_eq!(t, spa_time());
        assert_eq!(parse_rfc3339_utc("2003-10-17T19:30:30Z").unwrap(), spa_time());
        for bad in ["2003-10-17 19:30:30", "2003-10-17T19:30:30", "yesterday", ""] {
            let e = parse_rfc3339_utc(bad).unwrap_err();
            assert!(matches!(e, SunError::BadTime { .. }), "{bad:?}: {e}");
            assert!(e.to_string().contains(&format!("{bad:?}")), "{e}");
        }
    }

    #[test]
    fn sun_without_refraction_is_lower() {
        // Table A5.1: topocentric elevation without refraction e0 = 39.872046°, correction
        // Δe = 0.016332°; azimuth is unaffected by refraction.
        let p = sun_position(spa_time(), SPA_LAT, SPA_LON, SPA_ELEVATION, None, Some(SPA_DELTA_T)).unwrap();
        assert!((p.zenith_deg - (90.0 - 39.872046)).abs() < TOL_DEG, "{}", p.zenith_deg);
        assert!((p.azimuth_deg - SPA_AZIMUTH).abs() < TOL_DEG, "{}", p.azimuth_deg);
    }

    #[test]
    fn sun_default_delta_t_is_close() {
        // The estimate for October 2003 is ~64.6 s; 2.4 s of ΔT moves the sun by ~0.01°.
        let p = sun_position(spa_time(), SPA_LAT, SPA_LON, SPA_ELEVATION, Some(SPA_AIR), None).unwrap();
        assert!((p.zenith_deg - SPA_ZENITH).abs() < 0.05 && (p.azimuth_deg - SPA_AZIMUTH).abs() < 0.05, "{p:?}");
    }

    #[test]
    fn sun_direction_enu_axes() {
        let close = |a: DVec3, b: DVec3| (a - b).length() < 1e-12;
        assert!(close(sun_direction_enu(&SunPosition { zenith_deg: 0.0, azimuth_deg: 123.0 }), DVec3::Z));
        assert!(close(sun_direction_enu(&SunPosition { zenith_deg: 90.0, azimuth_deg: 90.0 }), DVec3::X));
        assert!(close(sun_direction_enu(&SunPosition { zenith_deg: 90.0, azimuth_deg: 0.0 }), DVec3::Y));
        assert!(close(sun_direction_enu(&SunPosition { zenith_deg: 90.0, azimuth_deg: 180.0 }), -DVec3::Y));
        let p = sun_position(spa_time(), SPA_LAT, SPA_LON, SPA_ELEVATION, Some(SPA_AIR), Some(SPA_DELTA_T)).unwrap();
        let d = sun_direction_enu(&p);
        assert!((d.length() - 1.0).abs() < 1e-12);
        assert!((d.z - SPA_ZENITH.to_radians().cos()).abs() < 1e-6);
        // Azimuth 194°: south and a little west.
        assert!(d.y < 0.0 && d.x < 0.0 && d.x.abs() < d.y.abs(), "{d:?}");
    }

    #[test]
    fn sun_bad_inputs_name_the_field() {
        let t = spa_time();
        let cases: [(Result<SunPosition, SunError>, &str, &str); 9] = [
            (sun_position(t, 90.5, 0.0, 0.0, None, None), "latitude_deg", "90.5"),
            (sun_position(t, -91.0, 0.0, 0.0, None, None), "latitude_deg", "-91"),
            (sun_position(t, f64::NAN, 0.0, 0.0, None, None), "latitude_deg", "NaN"),
            (sun_position(t, 0.0, 180.1, 0.0, None, None), "longitude_deg", "180.1"),
            (sun_position(t, 0.0, f64::NEG_INFINITY, 0.0, None, None), "longitude_deg", "-inf"),
            (sun_position(t, 0.0, 0.0, f64::INFINITY, None, None), "elevation_m", "inf"),
            (sun_position(t, 0.0, 0.0, 0.0, None, Some(f64::NAN)), "delta_t_s", "NaN"),
            (
                sun_position(t, 0.0, 0.0, 0.0, Some(Refraction { pressure_hpa: -1.0, temperature_c: 10.0 }), None),
                "pressure_hpa",
                "-1",
            ),
            (
                sun_position(t, 0.0, 0.0, 0.0, Some(Refraction { pressure_hpa: 1000.0, temperature_c: -300.0 }), None),
                "temperature_c",
                "-300",
            ),
        ];
        for (result, field, value) in cases {
            let e = result.unwrap_err();
            let text = e.to_string();
            assert!(matches!(e, SunError::Invalid { field: f, .. } if f == field), "{text}");
            assert!(text.starts_with(&format!("{field} = {value}:")), "{text}");
        }
        // Poles and the antimeridian are valid.
        for (lat, lon) in [(90.0, 180.0), (-90.0, -180.0)] {
            sun_position(t, lat, lon, 0.0, Some(SPA_AIR), None).unwrap();
        }
        // Outside SPA's years: an error, not a panic.
        let far = Utc.with_ymd_and_hms(7000, 1, 1, 0, 0, 0).unwrap();
        let e = sun_position(far, 0.0, 0.0, 0.0, None, Some(0.0)).unwrap_err();
        assert!(matches!(e, SunError::Spa { .. }), "{e}");
        let e = sun_position(far, 0.0, 0.0, 0.0, None, None).unwrap_err();
        assert!(matches!(e, SunError::Spa { .. }), "{e}");
    }
}
