//! `skylut sun`: the topocentric sun position (NREL SPA) for a time and place.
//!
//! ```text
//! $ skylut sun --time 2003-10-17T12:30:30-07:00 --lat 39.742476 --lon -105.1786 \
//!       --elevation 1830.14 --pressure 820 --temperature 11 --delta-t 67
//! zenith_deg 50.11162
//! azimuth_deg 194.34024
//! direction_enu -0.190043 -0.743388 0.641294
//! ```
//!
//! Three `key value…` lines: zenith and azimuth (from north, eastward) in degrees to 5
//! decimals, then the unit vector towards the sun in east-north-up coordinates to 6 decimals.

use skylut::sun::{parse_rfc3339_utc, sun_direction_enu, sun_position, Refraction, SunError};

#[derive(clap::Args)]
pub struct SunArgs {
    /// The instant, RFC 3339 with an offset: `2003-10-17T19:30:30Z` or `2003-10-17T12:30:30-07:00`.
    #[arg(long)]
    time: String,
    /// Latitude in degrees, north positive, in [-90, 90].
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    lat: f64,
    /// Longitude in degrees, east positive, in [-180, 180].
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    lon: f64,
    /// Observer height above sea level in metres.
    #[arg(long, value_name = "M", default_value_t = 0.0, allow_negative_numbers = true)]
    elevation: f64,
    /// Air pressure in hPa for the refraction correction (with --temperature; without both,
    /// the position is unrefracted).
    #[arg(long, value_name = "HPA", allow_negative_numbers = true)]
    pressure: Option<f64>,
    /// Air temperature in °C for the refraction correction (with --pressure).
    #[arg(long, value_name = "C", allow_negative_numbers = true)]
    temperature: Option<f64>,
    /// ΔT = TT − UT1 in seconds; default: an estimate for the date (Espenak & Meeus, ~69 s in the 2020s).
    #[arg(long = "delta-t", value_name = "S", allow_negative_numbers = true)]
    delta_t: Option<f64>,
}

/// The command-line flag behind a [`SunError::Invalid`] field.
fn flag(field: &str) -> &str {
    match field {
        "latitude_deg" => "--lat",
        "longitude_deg" => "--lon",
        "elevation_m" => "--elevation",
        "pressure_hpa" => "--pressure",
        "temperature_c" => "--temperature",
        "delta_t_s" => "--delta-t",
        other => other,
    }
}

pub fn run(args: SunArgs) -> Result<(), String> {
    let time = parse_rfc3339_utc(&args.time).map_err(|e| format!("--time: {e}"))?;
    let atmosphere = match (args.pressure, args.temperature) {
        (Some(pressure_hpa), Some(temperature_c)) => Some(Refraction { pressure_hpa, temperature_c }),
        (None, None) => None,
        (Some(_), None) => return Err("--pressure needs --temperature too (or give neither for no refraction)".into()),
        (None, Some(_)) => return Err("--temperature needs --pressure too (or give neither for no refraction)".into()),
    };
    let p = sun_position(time, args.lat, args.lon, args.elevation, atmosphere, args.delta_t).map_err(|e| match e {
        SunError::Invalid { field, value, expected } => format!("{} {value}: {expected}", flag(field)),
        other => other.to_string(),
    })?;
    let d = sun_direction_enu(&p);
    outln!("zenith_deg {:.5}", p.zenith_deg);
    outln!("azimuth_deg {:.5}", p.azimuth_deg);
    outln!("direction_enu {:.6} {:.6} {:.6}", d.x, d.y, d.z);
    Ok(())
}
