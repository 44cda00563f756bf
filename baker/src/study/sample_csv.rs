//! The query CSV of `skylut sample`: rows `height_m,view_zenith_deg,sun_zenith_deg,azimuth_deg[,distance_m]`;
//! a header line (first line starting with a letter), blank lines and `#` comments are skipped.
//! Every bad row is an error naming its line and the bad value.

/// One CSV query of `skylut sample`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Query {
    pub height: f64,
    pub view_zenith_deg: f64,
    pub sun_zenith_deg: f64,
    pub azimuth_deg: f64,
    pub distance: Option<f64>,
}

/// Parses one data row; `line_number` (1-based) names it in errors.
pub fn parse_query(line_number: usize, line: &str) -> Result<Query, String> {
    const NAMES: [&str; 5] = ["height_m", "view_zenith_deg", "sun_zenith_deg", "azimuth_deg", "distance_m"];
    let fields: Vec<&str> = line.split(',').map(str::trim).collect();
    if fields.len() != 4 && fields.len() != 5 {
        return Err(format!("line {line_number}: expected 4 or 5 comma-separated values, found {}", fields.len()));
    }
    let mut values = [0.0; 5];
    for (i, field) in fields.iter().enumerate() {
        let v: f64 = field
            .parse()
            .map_err(|_| format!("line {line_number}: {} = {field:?} is not a number", NAMES[i]))?;
        if !v.is_finite() {
            return Err(format!("line {line_number}: {} = {field} is not finite", NAMES[i]));
        }
        values[i] = v;
    }
    for i in [1, 2] {
        if !(0.0..=180.0).contains(&values[i]) {
            return Err(format!("line {line_number}: {} = {} must be in [0, 180]", NAMES[i], values[i]));
        }
    }
    if fields.len() == 5 && values[4] < 0.0 {
        return Err(format!("line {line_number}: distance_m = {} must be >= 0", values[4]));
    }
    Ok(Query {
        height: values[0],
        view_zenith_deg: values[1],
        sun_zenith_deg: values[2],
        azimuth_deg: values[3],
        distance: (fields.len() == 5).then_some(values[4]),
    })
}


/// Parses a whole file's text into its queries.
pub fn parse_queries(text: &str) -> Result<Vec<Query>, String> {
    let mut queries = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        let is_header = i == 0 && line.starts_with(|c: char| c.is_ascii_alphabetic());
        if line.is_empty() || line.starts_with('#') || is_header {
            continue;
        }
        queries.push(parse_query(i + 1, line)?);
    }
    Ok(queries)
}
