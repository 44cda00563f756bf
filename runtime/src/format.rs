//! The baked directory on disk: `optical_depth.exr` and `inscatter.exr`, described in
//! `docs/FORMAT.md`. [`save_luts`] writes both atomically; [`load_luts`] validates version,
//! kind, sizes, config hash and finiteness, and reports what is wrong as a [`LutError`].

use crate::atmosphere::{Atmosphere, ConfigError};
use crate::exr_io::{read_table, read_table_from_bytes, write_table_atomic, Channel, ExrError, Precision, TableImage};
use crate::lut::Luts;
use crate::mapping::{LutDomain, LutSizes, Parameterization};
use crate::normalization::InscatterEncoding;
use std::path::{Path, PathBuf};

/// The format version written into every table; bumped on any incompatible change.
/// Version 2 (skylut 0.2) stores the inscatter normalized by the shadow-aware model of
/// [`crate::normalization`] and records its [`InscatterEncoding`] in `skylut.encoding`;
/// version-1 files (normalized by the ray-only model) are refused with a message to re-bake.
pub const FORMAT_VERSION: &str = "2";
/// The mapping identifier written into every table. For the default [`LutDomain`] the
/// `skylut.mapping` attribute is exactly this; otherwise it is followed by
/// ` parameterization=NAME` and/or ` max_view_height=METRES` for the inscatter table's
/// non-default settings (see [`mapping_attribute`]), so that readers predating them reject
/// such files instead of misreading them.
pub const MAPPING: &str = "bruneton2017-distance-texel-centre";

/// File name of the optical-depth table in a baked directory.
pub const OPTICAL_DEPTH_FILE: &str = "optical_depth.exr";
/// File name of the inscatter table in a baked directory.
pub const INSCATTER_FILE: &str = "inscatter.exr";

/// The `skylut.mapping` attribute of a set with inscatter domain `domain`: [`MAPPING`], then
/// its non-default keys.
pub fn mapping_attribute(domain: &LutDomain) -> String {
    let mut text = MAPPING.to_string();
    if domain.parameterization != Parameterization::default() {
        text += &format!(" parameterization={}", domain.parameterization.name());
    }
    if let Some(h) = domain.max_view_height {
        text += &format!(" max_view_height={h}");
    }
    text
}

/// Inverse of [`mapping_attribute`]: missing keys give the defaults (files written before the
/// domain existed); an unknown identifier, key or parameterization name is an error naming it.
/// The range of `max_view_height` is checked by the caller, which knows the atmosphere.
pub fn parse_mapping_attribute(text: &str) -> Result<LutDomain, String> {
    let mut words = text.split_whitespace();
    let id = words.next().unwrap_or("");
    if id != MAPPING {
        return Err(format!("mapping {id:?} is not supported (expected {MAPPING:?})"));
    }
    let mut domain = LutDomain::default();
    for pair in words {
        let (k, v) = pair.split_once('=').ok_or_else(|| format!("malformed skylut.mapping entry {pair:?}"))?;
        match k {
            "parameterization" => domain.parameterization = Parameterization::from_name(v)?,
            "max_view_height" => {
                domain.max_view_height =
                    Some(v.parse().map_err(|_| format!("skylut.mapping max_view_height {v:?} is not a number"))?)
            }
            _ => return Err(format!("unknown skylut.mapping key {k:?} (known: parameterization, max_view_height)")),
        }
    }
    Ok(domain)
}

/// The `skylut.encoding` attribute: `shadow_model=on|off sun_interpolation=geometric|linear`.
pub fn encoding_attribute(encoding: &InscatterEncoding) -> String {
    format!(
        "shadow_model={} sun_interpolation={}",
        if encoding.shadow_model { "on" } else { "off" },
        if encoding.geometric_sun { "geometric" } else { "linear" }
    )
}

/// Inverse of [`encoding_attribute`]; an unknown key or value is an error naming it, a missing
/// key takes its default.
pub fn parse_encoding_attribute(text: &str) -> Result<InscatterEncoding, String> {
    let mut encoding = InscatterEncoding::default();
    for pair in text.split_whitespace() {
        let (k, v) = pair.split_once('=').ok_or_else(|| format!("malformed skylut.encoding entry {pair:?}"))?;
        match (k, v) {
            ("shadow_model", "on") => encoding.shadow_model = true,
            ("shadow_model", "off") => encoding.shadow_model = false,
            ("sun_interpolation", "geometric") => encoding.geometric_sun = true,
            ("sun_interpolation", "linear") => encoding.geometric_sun = false,
            ("shadow_model" | "sun_interpolation", _) => return Err(format!("skylut.encoding {k} = {v:?} is not known")),
            _ => return Err(format!("unknown skylut.encoding key {k:?} (known: shadow_model, sun_interpolation)")),
        }
    }
    Ok(encoding)
}

/// Why a baked directory cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum LutError {
    #[error(transparent)]
    Exr(#[from] ExrError),
    #[error("{path}: {reason}")]
    Invalid { path: PathBuf, reason: String },
    #[error("{path}: embedded atmosphere config: {source}")]
    Config { path: PathBuf, source: ConfigError },
    #[error("{0}: cannot create directory: {1}")]
    Io(PathBuf, std::io::Error),
}

fn invalid(path: &Path, reason: impl Into<String>) -> LutError {
    LutError::Invalid { path: path.to_path_buf(), reason: reason.into() }
}

fn common_attributes(luts: &Luts, kind: &str) -> Vec<(String, String)> {
    let s = &luts.sizes;
    vec![
        ("skylut.format_version".into(), FORMAT_VERSION.into()),
        ("skylut.kind".into(), kind.into()),
        ("skylut.mapping".into(), mapping_attribute(&luts.domain)),
        ("skylut.encoding".into(), encoding_attribute(&luts.encoding)),
        (
            "skylut.sizes".into(),
            format!(
                "optical_depth_mu={} optical_depth_r={} inscatter_nu={} inscatter_mu_s={} inscatter_mu={} inscatter_r={}",
                s.optical_depth_mu, s.optical_depth_r, s.inscatter_nu, s.inscatter_mu_s, s.inscatter_mu, s.inscatter_r
            ),
        ),
        ("skylut.atmosphere".into(), luts.atmosphere.to_toml_string()),
        ("skylut.config_hash".into(), luts.atmosphere.config_hash()),
    ]
}

fn rgb_channels(prefix: &str, data: &[[f32; 3]]) -> Vec<Channel> {
    ["R", "G", "B"]
        .iter()
        .enumerate()
        .map(|(c, name)| Channel {
            name: if prefix.is_empty() { name.to_string() } else { format!("{prefix}.{name}") },
            samples: data.iter().map(|v| v[c]).collect(),
        })
        .collect()
}

/// Writes `luts` into `dir` (created if missing) as two EXR files, each atomically. A set
/// without a Mie table ([`Luts::has_mie`]) is written without the `mie.*` channels.
pub fn save_luts(dir: &Path, luts: &Luts) -> Result<(), LutError> {
    luts.domain
        .validate(luts.atmosphere.bottom_radius, luts.atmosphere.top_radius)
        .map_err(|e| invalid(dir, e))?;
    if luts.atmosphere.mie_enabled && !luts.has_mie() {
        return Err(invalid(dir, "the atmosphere has Mie enabled but the set holds no Mie table"));
    }
    std::fs::create_dir_all(dir).map_err(|e| LutError::Io(dir.to_path_buf(), e))?;
    let s = &luts.sizes;
    let mut attributes = common_attributes(luts, "optical_depth");
    attributes.push(("skylut.layout".into(), format!(
        "x = view zenith axis ({} texels), y = view height axis ({} texels); R,G,B = extinction optical depth to the top of the atmosphere; rayleigh_column = integral of the Rayleigh density to the top, m",
        s.optical_depth_mu, s.optical_depth_r
    )));
    let optical_depth = TableImage {
        width: s.optical_depth_mu as usize,
        height: s.optical_depth_r as usize,
        precision: Precision::Float,
        channels: {
            let mut channels = rgb_channels("", &luts.optical_depth);
            channels.push(Channel { name: "rayleigh_column".into(), samples: luts.rayleigh_column.clone() });
            channels
        },
        attributes,
    };
    let [w, h, d] = s.inscatter_extent();
    let mut attributes = common_attributes(luts, "inscatter");
    attributes.push(("skylut.precision".into(), precision_name(luts.precision).into()));
    attributes.push(("skylut.storage_scale".into(), format!("{:e}", luts.storage_scale)));
    attributes.push(("skylut.layout".into(), format!(
        "3D table of {w}x{h}x{d} texels (x = {} nu slices of {} sun-zenith texels, y = view zenith, z = view height) \
         stored as {d} slices of {w}x{h} stacked top to bottom; {} = phase-free inscatter, W m^-2 nm^-1",
        s.inscatter_nu, s.inscatter_mu_s, if luts.has_mie() { "rayleigh.* and mie.*" } else { "rayleigh.* (no Mie table: Mie disabled)" }
    )));
    let mut channels = rgb_channels("rayleigh", &luts.rayleigh);
    if luts.has_mie() {
        channels.extend(rgb_channels("mie", &luts.mie));
    }
    for channel in &mut channels {
        for v in &mut channel.samples {
            *v *= luts.storage_scale;
        }
    }
    let inscatter = TableImage {
        width: w as usize,
        height: (h * d) as usize,
        precision: luts.precision,
        channels,
        attributes,
    };
    write_table_atomic(&dir.join(OPTICAL_DEPTH_FILE), &optical_depth)?;
    write_table_atomic(&dir.join(INSCATTER_FILE), &inscatter)?;
    Ok(())
}

/// The name of a precision as written in headers and on the command line.
pub fn precision_name(p: Precision) -> &'static str {
    match p {
        Precision::Half => "half",
        Precision::Float => "float",
    }
}

fn parse_sizes(path: &Path, text: &str) -> Result<LutSizes, LutError> {
    let mut values = std::collections::HashMap::new();
    for pair in text.split_whitespace() {
        let (k, v) = pair.split_once('=').ok_or_else(|| invalid(path, format!("malformed skylut.sizes entry {pair:?}")))?;
        let v: u32 = v.parse().map_err(|_| invalid(path, format!("malformed skylut.sizes value {pair:?}")))?;
        values.insert(k.to_string(), v);
    }
    let get = |k: &str| values.get(k).copied().ok_or_else(|| invalid(path, format!("skylut.sizes lacks {k}")));
    let sizes = LutSizes {
        optical_depth_mu: get("optical_depth_mu")?,
        optical_depth_r: get("optical_depth_r")?,
        inscatter_nu: get("inscatter_nu")?,
        inscatter_mu_s: get("inscatter_mu_s")?,
        inscatter_mu: get("inscatter_mu")?,
        inscatter_r: get("inscatter_r")?,
    };
    sizes.validate().map_err(|e| invalid(path, e))?;
    Ok(sizes)
}

/// Checks one table's header: version, kind, mapping (and inscatter domain), config hash,
/// sizes.
fn checked(path: &Path, image: TableImage, kind: &str) -> Result<Checked, LutError> {
    let attribute = |key: &str| image.attribute(key).ok_or_else(|| invalid(path, format!("not a skylut table: no {key} attribute")));
    let version = attribute("skylut.format_version")?;
    if version == "1" {
        return Err(invalid(
            path,
            format!("format version \"1\" (skylut 0.1, inscatter normalized without the shadow model) is no longer read: re-bake it with `skylut bake` (this skylut reads {FORMAT_VERSION:?})"),
        ));
    }
    if version != FORMAT_VERSION {
        return Err(invalid(path, format!("format version {version:?} is not supported (this skylut reads {FORMAT_VERSION:?})")));
    }
    let found_kind = attribute("skylut.kind")?;
    if found_kind != kind {
        return Err(invalid(path, format!("table kind {found_kind:?}, expected {kind:?}")));
    }
    let domain = parse_mapping_attribute(attribute("skylut.mapping")?).map_err(|e| invalid(path, e))?;
    let encoding = parse_encoding_attribute(attribute("skylut.encoding")?).map_err(|e| invalid(path, e))?;
    let atmosphere = Atmosphere::from_toml_str(attribute("skylut.atmosphere")?)
        .map_err(|source| LutError::Config { path: path.to_path_buf(), source })?;
    let hash = attribute("skylut.config_hash")?;
    if hash != atmosphere.config_hash() {
        return Err(invalid(path, format!("config hash {hash} does not match the embedded config ({})", atmosphere.config_hash())));
    }
    domain
        .validate(atmosphere.bottom_radius, atmosphere.top_radius)
        .map_err(|e| invalid(path, format!("skylut.mapping: {e}")))?;
    let sizes = parse_sizes(path, attribute("skylut.sizes")?)?;
    Ok(Checked { image, atmosphere, sizes, domain, encoding })
}

/// One table's validated header.
struct Checked {
    image: TableImage,
    atmosphere: Atmosphere,
    sizes: LutSizes,
    domain: LutDomain,
    encoding: InscatterEncoding,
}

/// The samples of channel `name`, checked for count and for finite, non-negative values.
fn checked_channel<'a>(path: &Path, image: &'a TableImage, name: &str, texels: usize) -> Result<&'a [f32], LutError> {
    let samples = image.channel(name).ok_or_else(|| invalid(path, format!("missing channel {name}")))?;
    if samples.len() != texels {
        return Err(invalid(path, format!("channel {name} has {} samples, expected {texels}", samples.len())));
    }
    if let Some((i, v)) = samples.iter().enumerate().find(|(_, v)| !(v.is_finite() && **v >= 0.0)) {
        return Err(invalid(path, format!("channel {name} sample {i} is {v}: tables must be finite and non-negative")));
    }
    Ok(samples)
}

fn rgb_from(path: &Path, image: &TableImage, prefix: &str, texels: usize) -> Result<Vec<[f32; 3]>, LutError> {
    let mut planes = Vec::new();
    for c in ["R", "G", "B"] {
        let name = if prefix.is_empty() { c.to_string() } else { format!("{prefix}.{c}") };
        planes.push(checked_channel(path, image, &name, texels)?);
    }
    Ok((0..texels).map(|i| [planes[0][i], planes[1][i], planes[2][i]]).collect())
}

/// Loads a baked directory, validating both tables and that they belong together.
pub fn load_luts(dir: &Path) -> Result<Luts, LutError> {
    let od_path = dir.join(OPTICAL_DEPTH_FILE);
    let in_path = dir.join(INSCATTER_FILE);
    let od = read_table(&od_path)?;
    let inscatter = read_table(&in_path)?;
    luts_from_tables((&od_path, od), (&in_path, inscatter))
}

/// Loads tables held in memory (the two files' bytes), with the same validation as
/// [`load_luts`]; `label` names them in errors.
pub fn load_luts_from_bytes(label: &str, optical_depth: &[u8], inscatter: &[u8]) -> Result<Luts, LutError> {
    let od_path = Path::new(label).join(OPTICAL_DEPTH_FILE);
    let in_path = Path::new(label).join(INSCATTER_FILE);
    let od = read_table_from_bytes(&od_path, optical_depth)?;
    let table = read_table_from_bytes(&in_path, inscatter)?;
    luts_from_tables((&od_path, od), (&in_path, table))
}

fn luts_from_tables((od_path, od): (&Path, TableImage), (in_path, inscatter): (&Path, TableImage)) -> Result<Luts, LutError> {
    let (od_path, in_path) = (od_path.to_path_buf(), in_path.to_path_buf());
    let Checked { image: od, atmosphere, sizes, domain, encoding } = checked(&od_path, od, "optical_depth")?;
    let Checked { image: inscatter, atmosphere: atmosphere_in, sizes: sizes_in, domain: domain_in, encoding: encoding_in } =
        checked(&in_path, inscatter, "inscatter")?;
    if domain_in != domain {
        return Err(invalid(&in_path, format!("skylut.mapping differs from that of {}", od_path.display())));
    }
    if encoding_in != encoding {
        return Err(invalid(&in_path, format!("skylut.encoding differs from that of {}", od_path.display())));
    }
    if atmosphere_in.config_hash() != atmosphere.config_hash() {
        return Err(invalid(&in_path, format!("baked from a different atmosphere than {}", od_path.display())));
    }
    if sizes_in != sizes {
        return Err(invalid(&in_path, format!("sizes differ from those of {}", od_path.display())));
    }
    if (od.width, od.height) != (sizes.optical_depth_mu as usize, sizes.optical_depth_r as usize) {
        return Err(invalid(&od_path, format!("image is {}x{}, sizes say {}x{}", od.width, od.height, sizes.optical_depth_mu, sizes.optical_depth_r)));
    }
    let [w, h, d] = sizes.inscatter_extent();
    if (inscatter.width, inscatter.height) != (w as usize, (h * d) as usize) {
        return Err(invalid(&in_path, format!("image is {}x{}, sizes say {}x{}", inscatter.width, inscatter.height, w, h * d)));
    }
    let texels = (w * h * d) as usize;
    let scale_text = inscatter.attribute("skylut.storage_scale").ok_or_else(|| invalid(&in_path, "not a skylut table: no skylut.storage_scale attribute"))?;
    let storage_scale: f32 = scale_text.parse().map_err(|_| invalid(&in_path, format!("skylut.storage_scale {scale_text:?} is not a number")))?;
    if !(storage_scale.is_finite() && storage_scale > 0.0 && (storage_scale.log2().fract() == 0.0)) {
        return Err(invalid(&in_path, format!("skylut.storage_scale {scale_text} must be a positive power of two")));
    }
    let unscale = |mut v: Vec<[f32; 3]>| {
        for x in v.iter_mut().flatten() {
            *x /= storage_scale;
        }
        v
    };
    Ok(Luts {
        optical_depth: rgb_from(&od_path, &od, "", od.width * od.height)?,
        rayleigh_column: checked_channel(&od_path, &od, "rayleigh_column", od.width * od.height)?.to_vec(),
        rayleigh: unscale(rgb_from(&in_path, &inscatter, "rayleigh", texels)?),
        // Sets baked with Mie disabled have no Mie channels (older ones hold zeros: ignored).
        mie: if atmosphere.mie_enabled { unscale(rgb_from(&in_path, &inscatter, "mie", texels)?) } else { Vec::new() },
        precision: inscatter.precision,
        storage_scale,
        atmosphere,
        sizes,
        domain,
        encoding,
    })
}
