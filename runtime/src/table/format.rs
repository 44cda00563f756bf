//! The baked directory on disk: `optical_depth.exr` and `inscatter.exr`, plus `multiple.exr`
//! and `irradiance.exr` for a set baked with multiple scattering, described in
//! `docs/FORMAT.md`. [`save_luts`] replaces them as one set (a journal written last names the
//! new files until they are in place); [`load_luts`] validates version, kind, sizes, config
//! hash, the pixel data checksum, that all tables are of one set, and finiteness, and reports
//! what is wrong as a [`LutError`].

use crate::atmosphere::{Atmosphere, ConfigError};
use crate::exr_io::{data_checksum, encode_table, read_table, read_table_from_bytes, Channel, ExrError, Precision, TableImage};
use crate::lut::Luts;
use crate::mapping::{LutDomain, LutSizes, Parameterization};
use crate::multiple::{IrradianceSizes, MultipleMethod, MultipleScattering, MultipleSizes};
use crate::normalization::InscatterEncoding;
use std::path::{Path, PathBuf};

/// The format version written into every table; bumped on any incompatible change.
/// Version 2 (skylut 0.2) stores the inscatter normalized by the shadow-aware model of
/// [`crate::normalization`] and records its [`InscatterEncoding`] in `skylut.encoding`;
/// version-1 files (normalized by the ray-only model) are refused with a message to re-bake.
/// Version 3 (skylut 0.3) adds the optional multiple-scattering tables ([`MULTIPLE_FILE`],
/// [`IRRADIANCE_FILE`]); its optical-depth and inscatter tables are those of version 2, so a
/// version-2 set still loads (as a single-scattering set).
/// Version 4 (skylut 0.4) stretches the sun-zenith axis towards twilight
/// ([`crate::mapping::MU_S_WARP`]) and bakes the inscatter with the sun-attenuated model
/// ([`InscatterEncoding::sun_model`], `sun_model=on` in `skylut.encoding`) and a Mie table of
/// its own normalization: version-2 and -3 sets would be looked up at the wrong sun zeniths,
/// so they are refused with a message to re-bake.
/// Version 5 (skylut 0.5) takes the sun-attenuated model's sunlight from the set's own
/// optical-depth table ([`crate::normalization::model_sun_optical_depth`]) instead of a
/// Chapman-function model: a version-4 set would be decoded with the wrong N, so it is refused
/// with a message to re-bake too. Version 6 spaces the multiple-scattering table's ground rows
/// by [`crate::mapping::multiple_ground_unit`] (their length's logarithm blended with the
/// length) instead of linearly in the length: a version-5 set's ground rays would be looked up
/// at the wrong rows, so it is refused with a message to re-bake. Version 7 normalizes the
/// multiple-scattering table's ground rays shorter than 1 km by the model's optical depth
/// blended with the table's ([`crate::multiple::ground_ray_normalization_depth`]) instead of
/// the table's difference of two lookups alone (3–10 % off for the 1 m rays of the bottom
/// row): a version-6 set's low rows would be decoded with another opacity than they were
/// encoded with, so it is refused with a message to re-bake.
pub const FORMAT_VERSION: &str = "7";
/// Versions this skylut reads.
pub const READABLE_VERSIONS: [&str; 1] = ["7"];
/// Earlier versions, refused with what changed since them and a request to re-bake.
const RETIRED_VERSIONS: [(&str, &str); 6] = [
    ("1", "skylut 0.1, inscatter normalized without the shadow model"),
    ("2", "skylut 0.2–0.3: sun-zenith axis without the twilight stretch, inscatter normalized without the sun-attenuated model"),
    ("3", "skylut 0.2–0.3: sun-zenith axis without the twilight stretch, inscatter normalized without the sun-attenuated model"),
    ("4", "skylut 0.4: inscatter normalized by the sun-attenuated model with a Chapman-function sunlight"),
    ("5", "multiple-scattering table with ground rows linear in the ray's length"),
    ("6", "multiple-scattering table normalized by the optical-depth table's difference alone on short ground rays"),
];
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
/// File name of the multiple-scattering radiance table (sets with multiple scattering only).
pub const MULTIPLE_FILE: &str = "multiple.exr";
/// File name of the sky-irradiance table (sets with multiple scattering only).
pub const IRRADIANCE_FILE: &str = "irradiance.exr";
/// Every table file a set can have, in the order of [`SET_ATTRIBUTE`]'s hash.
pub const TABLE_FILES: [&str; 4] = [OPTICAL_DEPTH_FILE, INSCATTER_FILE, MULTIPLE_FILE, IRRADIANCE_FILE];

/// The journal of a save in progress: while it exists, the set in the directory is the one it
/// names (see [`save_luts`]). Hidden, so it does not clutter listings.
pub const PENDING_FILE: &str = ".skylut-pending";
/// First line of a [`PENDING_FILE`].
const PENDING_HEADER: &str = "skylut pending set 1";

/// Header attribute holding [`data_checksum`] of the table's pixel data, checked on load.
pub const DATA_CHECKSUM_ATTRIBUTE: &str = "skylut.data_sha256";
/// Header attribute naming the bake a table belongs to (the same in both files of a set: a
/// hash of both tables' data checksums); a loader refuses two tables of different sets.
pub const SET_ATTRIBUTE: &str = "skylut.set";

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

/// The `skylut.encoding` attribute:
/// `shadow_model=on|off sun_interpolation=geometric|linear sun_model=on|off`.
pub fn encoding_attribute(encoding: &InscatterEncoding) -> String {
    format!(
        "shadow_model={} sun_interpolation={} sun_model={}",
        if encoding.shadow_model { "on" } else { "off" },
        if encoding.geometric_sun { "geometric" } else { "linear" },
        if encoding.sun_model { "on" } else { "off" }
    )
}

/// Inverse of [`encoding_attribute`]; an unknown key or value is an error naming it, a missing
/// key takes its default — except `sun_model`, which sets of format versions 2 and 3 do not
/// name and were baked without: missing, it is off.
pub fn parse_encoding_attribute(text: &str) -> Result<InscatterEncoding, String> {
    let mut encoding = InscatterEncoding { sun_model: false, ..InscatterEncoding::default() };
    for pair in text.split_whitespace() {
        let (k, v) = pair.split_once('=').ok_or_else(|| format!("malformed skylut.encoding entry {pair:?}"))?;
        match (k, v) {
            ("shadow_model", "on") => encoding.shadow_model = true,
            ("shadow_model", "off") => encoding.shadow_model = false,
            ("sun_interpolation", "geometric") => encoding.geometric_sun = true,
            ("sun_interpolation", "linear") => encoding.geometric_sun = false,
            ("sun_model", "on") => encoding.sun_model = true,
            ("sun_model", "off") => encoding.sun_model = false,
            ("shadow_model" | "sun_interpolation" | "sun_model", _) => return Err(format!("skylut.encoding {k} = {v:?} is not known")),
            _ => return Err(format!("unknown skylut.encoding key {k:?} (known: shadow_model, sun_interpolation, sun_model)")),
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

/// Writes `luts` into `dir` (created if missing) as two EXR files, replacing any set there as
/// a whole ([`commit_set`]: a process killed at any moment leaves the old set or the new one).
/// Each table's header gets its [`DATA_CHECKSUM_ATTRIBUTE`] and both the same
/// [`SET_ATTRIBUTE`]. A set without a Mie table ([`Luts::has_mie`]) is written without the `mie.*` channels.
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
    let mut images = vec![(OPTICAL_DEPTH_FILE, optical_depth), (INSCATTER_FILE, inscatter)];
    if let Some(multiple) = &luts.multiple {
        let (radiance, irradiance) = multiple_images(luts, multiple).map_err(|e| invalid(dir, e))?;
        images.push((MULTIPLE_FILE, radiance));
        images.push((IRRADIANCE_FILE, irradiance));
    }
    let checksums: Vec<String> = images.iter().map(|(_, image)| data_checksum(image)).collect();
    let set = set_id(&checksums);
    let mut files = Vec::new();
    for ((name, mut image), checksum) in images.into_iter().zip(checksums) {
        image.attributes.push((DATA_CHECKSUM_ATTRIBUTE.into(), checksum));
        image.attributes.push((SET_ATTRIBUTE.into(), set.clone()));
        files.push((name, Some(encode_table(&dir.join(name), &image)?)));
    }
    // A single-scattering set replacing one with multiple scattering removes its tables.
    if luts.multiple.is_none() {
        files.push((MULTIPLE_FILE, None));
        files.push((IRRADIANCE_FILE, None));
    }
    commit_set(dir, &files)
}

/// The images of the multiple-scattering radiance and sky-irradiance tables, in the inscatter
/// table's storage precision and scale.
fn multiple_images(luts: &Luts, multiple: &MultipleScattering) -> Result<(TableImage, TableImage), String> {
    multiple.sizes.validate()?;
    multiple.irradiance_sizes.validate()?;
    let [w, h, d] = multiple.sizes.extent();
    if multiple.radiance.len() != multiple.sizes.texel_count() || multiple.irradiance.len() != multiple.irradiance_sizes.texel_count() {
        return Err("the multiple-scattering tables' lengths do not match their sizes".into());
    }
    let scaled = |data: &[[f32; 3]], prefix: &str| {
        let mut channels = rgb_channels(prefix, data);
        for channel in &mut channels {
            for v in &mut channel.samples {
                *v *= luts.storage_scale;
            }
        }
        channels
    };
    let mut attributes = common_attributes(luts, "multiple");
    attributes.extend(multiple_attributes(multiple));
    attributes.push(("skylut.precision".into(), precision_name(luts.precision).into()));
    attributes.push(("skylut.storage_scale".into(), format!("{:e}", luts.storage_scale)));
    attributes.push(("skylut.layout".into(), format!(
        "3D table of {w}x{h}x{d} texels packed like the inscatter table (x = {} nu slices of {} sun-zenith texels, y = view zenith, z = view height) \
         stored as {d} slices of {w}x{h} stacked top to bottom; R,G,B = radiance of the scattering orders >= 2, phase included, W m^-2 sr^-1 nm^-1",
        multiple.sizes.nu, multiple.sizes.mu_s
    )));
    let radiance = TableImage { width: w as usize, height: (h * d) as usize, precision: luts.precision, channels: scaled(&multiple.radiance, ""), attributes };
    let s = multiple.irradiance_sizes;
    let mut attributes = common_attributes(luts, "irradiance");
    attributes.extend(multiple_attributes(multiple));
    attributes.push(("skylut.precision".into(), precision_name(Precision::Float).into()));
    attributes.push(("skylut.layout".into(), format!(
        "x = sun zenith cosine, linear from the lowest covered to 1 ({} texels), y = height, linear from the ground to the top ({} texels); R,G,B = sky irradiance on a horizontal surface (no direct sun), W m^-2 nm^-1",
        s.mu_s, s.r
    )));
    let irradiance = TableImage { width: s.mu_s as usize, height: s.r as usize, precision: Precision::Float, channels: rgb_channels("", &multiple.irradiance), attributes };
    Ok((radiance, irradiance))
}

/// The attributes describing a set's multiple scattering (in both of its tables).
fn multiple_attributes(multiple: &MultipleScattering) -> Vec<(String, String)> {
    let (m, i) = (multiple.sizes, multiple.irradiance_sizes);
    vec![
        ("skylut.multiple_method".into(), multiple.method.name()),
        ("skylut.multiple_sizes".into(), format!("nu={} mu_s={} mu={} r={} irradiance_mu_s={} irradiance_r={}", m.nu, m.mu_s, m.mu, m.r, i.mu_s, i.r)),
    ]
}

/// The method and sizes of a multiple-scattering table's header.
fn parse_multiple_attributes(path: &Path, image: &TableImage) -> Result<(MultipleMethod, MultipleSizes, IrradianceSizes), LutError> {
    let attribute = |key: &str| image.attribute(key).ok_or_else(|| invalid(path, format!("not a skylut multiple-scattering table: no {key} attribute")));
    let method = MultipleMethod::from_name(attribute("skylut.multiple_method")?).map_err(|e| invalid(path, e))?;
    let text = attribute("skylut.multiple_sizes")?;
    let mut values = std::collections::HashMap::new();
    for pair in text.split_whitespace() {
        let (k, v) = pair.split_once('=').ok_or_else(|| invalid(path, format!("malformed skylut.multiple_sizes entry {pair:?}")))?;
        let v: u32 = v.parse().map_err(|_| invalid(path, format!("malformed skylut.multiple_sizes value {pair:?}")))?;
        values.insert(k.to_string(), v);
    }
    let get = |k: &str| values.get(k).copied().ok_or_else(|| invalid(path, format!("skylut.multiple_sizes lacks {k}")));
    let sizes = MultipleSizes { nu: get("nu")?, mu_s: get("mu_s")?, mu: get("mu")?, r: get("r")? };
    let irradiance = IrradianceSizes { mu_s: get("irradiance_mu_s")?, r: get("irradiance_r")? };
    sizes.validate().map_err(|e| invalid(path, e))?;
    irradiance.validate().map_err(|e| invalid(path, e))?;
    Ok((method, sizes, irradiance))
}

/// The [`SET_ATTRIBUTE`] of a set whose tables have these data checksums (in
/// [`TABLE_FILES`] order).
fn set_id(checksums: &[String]) -> String {
    use sha2::{Digest, Sha256};
    let digest = Sha256::digest(checksums.join(" ").as_bytes());
    digest.iter().take(16).map(|b| format!("{b:02x}")).collect()
}

fn io_error(path: &Path, e: std::io::Error) -> LutError {
    LutError::Exr(ExrError::Write { path: path.to_path_buf(), reason: e.to_string() })
}

/// Writes `bytes` to a new file at `path` and flushes it to disk.
fn write_synced(path: &Path, bytes: &[u8]) -> Result<(), LutError> {
    use std::io::Write;
    let result = (|| {
        let mut file = std::fs::OpenOptions::new().write(true).create_new(true).open(path)?;
        file.write_all(bytes)?;
        file.sync_all()
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(path);
        io_error(path, e)
    })
}

/// Makes the renames in `dir` durable. Best effort: not every platform opens directories.
fn sync_dir(dir: &Path) {
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Replaces the set in `dir` by `files` (name, bytes) as a whole:
///
/// 1. each file is written to a hidden temporary sibling and flushed;
/// 2. the journal [`PENDING_FILE`], naming each temporary file and its final name, is written
///    (atomically: temporary file, flush, rename) — the commit point;
/// 3. the temporary files are renamed onto their final names, then the journal is removed.
///
/// A process killed before step 2 leaves the old set (and stray hidden files, removed by a
/// later save); killed after it, a loader reads the new set through the journal
/// ([`load_luts`]) and the next save completes the renames.
///
/// A file given without bytes is removed with the renames (journal line `- NAME`).
fn commit_set(dir: &Path, files: &[(&str, Option<Vec<u8>>)]) -> Result<(), LutError> {
    recover_pending(dir)?;
    remove_stale_temporaries(dir);
    static COUNTER: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let stamp = format!("{}-{}", std::process::id(), COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed));
    let mut journal = format!("{PENDING_HEADER}\n");
    let mut written = Vec::new();
    for (name, bytes) in files {
        let Some(bytes) = bytes else {
            if dir.join(name).exists() {
                journal += &format!("- {name}\n");
            }
            continue;
        };
        let tmp_name = format!(".{name}.pending-{stamp}");
        let tmp = dir.join(&tmp_name);
        if let Err(e) = write_synced(&tmp, bytes) {
            written.iter().for_each(|p| drop(std::fs::remove_file(p)));
            return Err(e);
        }
        written.push(tmp);
        journal += &format!("{tmp_name} {name}\n");
    }
    let journal_tmp = dir.join(format!("{PENDING_FILE}.tmp-{stamp}"));
    let journal_path = dir.join(PENDING_FILE);
    let committed = write_synced(&journal_tmp, journal.as_bytes())
        .and_then(|()| std::fs::rename(&journal_tmp, &journal_path).map_err(|e| io_error(&journal_path, e)));
    if let Err(e) = committed {
        let _ = std::fs::remove_file(&journal_tmp);
        written.iter().for_each(|p| drop(std::fs::remove_file(p)));
        return Err(e);
    }
    sync_dir(dir);
    recover_pending(dir)
}

/// Completes the renames of a journal left in `dir` (by [`commit_set`], possibly killed), then
/// removes it. Nothing to do without a journal.
fn recover_pending(dir: &Path) -> Result<(), LutError> {
    let journal_path = dir.join(PENDING_FILE);
    let Some(entries) = read_pending(dir)? else { return Ok(()) };
    // A file or journal already gone was moved by another save completing the same journal.
    let gone = |e: &std::io::Error| e.kind() == std::io::ErrorKind::NotFound;
    for (tmp, target) in entries {
        let done = match tmp {
            Some(tmp) => std::fs::rename(&tmp, &target),
            None => std::fs::remove_file(&target),
        };
        match done {
            Err(e) if !gone(&e) => return Err(io_error(&target, e)),
            _ => {}
        }
    }
    sync_dir(dir);
    match std::fs::remove_file(&journal_path) {
        Err(e) if !gone(&e) => return Err(io_error(&journal_path, e)),
        _ => {}
    }
    sync_dir(dir);
    Ok(())
}

/// The (temporary file, final file) pairs of the journal in `dir`, or `None` without one; a
/// final file to be removed has no temporary file. A journal may only name hidden plain files
/// of `dir` and the set's file names ([`TABLE_FILES`]).
fn read_pending(dir: &Path) -> Result<Option<Vec<(Option<PathBuf>, PathBuf)>>, LutError> {
    let path = dir.join(PENDING_FILE);
    let text = match std::fs::read(&path) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(LutError::Exr(ExrError::Read { path, reason: e.to_string() })),
    };
    let bad = |reason: String| invalid(&path, format!("{reason} (a damaged journal of an interrupted save: remove it to keep the files as they are)"));
    let text = String::from_utf8(text).map_err(|_| bad("not UTF-8 text".into()))?;
    let mut lines = text.lines();
    if lines.next() != Some(PENDING_HEADER) {
        return Err(bad(format!("first line is not {PENDING_HEADER:?}")));
    }
    let mut entries = Vec::new();
    for line in lines {
        let (tmp, target) = line.split_once(' ').ok_or_else(|| bad(format!("line {line:?} is not \"TEMPORARY FINAL\"")))?;
        if !TABLE_FILES.contains(&target) {
            return Err(bad(format!("unknown table file {target:?}")));
        }
        let plain = tmp.starts_with('.') && tmp.len() > 2 && tmp.len() <= 255 && !tmp.contains(['/', '\\', '\0']) && tmp != "..";
        if !plain && tmp != "-" {
            return Err(bad(format!("temporary file name {tmp:?} is not a hidden file of the directory")));
        }
        if entries.iter().any(|(_, t): &(Option<PathBuf>, PathBuf)| t.ends_with(target)) {
            return Err(bad(format!("{target} is named twice")));
        }
        entries.push(((tmp != "-").then(|| dir.join(tmp)), dir.join(target)));
    }
    Ok(Some(entries))
}

/// Removes the hidden temporary files of saves whose process is gone (killed before their
/// commit point). Only where that can be told (Linux's /proc); elsewhere they stay.
fn remove_stale_temporaries(dir: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let owner = TABLE_FILES.iter().chain([&PENDING_FILE]).find_map(|f| {
            let rest = name.strip_prefix('.')?.strip_prefix(f.trim_start_matches('.'))?;
            let stamp = rest.strip_prefix(".pending-").or_else(|| rest.strip_prefix(".tmp-"))?;
            stamp.split('-').next()?.parse::<u32>().ok()
        });
        if let Some(pid) = owner {
            if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
                let _ = std::fs::remove_file(entry.path());
            }
        }
    }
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
    if let Some((_, what)) = RETIRED_VERSIONS.iter().find(|(v, _)| *v == version) {
        return Err(invalid(path, format!("format version {version:?} ({what}) is no longer read: re-bake it with `skylut bake` (this skylut reads {FORMAT_VERSION:?})")));
    }
    if !READABLE_VERSIONS.contains(&version) {
        return Err(invalid(path, format!("format version {version:?} is not supported (this skylut reads {READABLE_VERSIONS:?})")));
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

/// Loads a baked directory, validating both tables and that they belong together. While the
/// journal of an interrupted save ([`PENDING_FILE`]) is there, the set is the one it names. A
/// save running beside the load can make the two files it reads belong to different sets; that
/// is retried, twice.
pub fn load_luts(dir: &Path) -> Result<Luts, LutError> {
    let mut attempt = 0;
    loop {
        attempt += 1;
        let retry = attempt < 3;
        // Each table file, or the temporary file the journal names for it (None: to be removed).
        let mut paths: Vec<Option<PathBuf>> = TABLE_FILES.iter().map(|f| Some(dir.join(f))).collect();
        for (tmp, target) in read_pending(dir)?.unwrap_or_default() {
            if let Some(i) = TABLE_FILES.iter().position(|f| target.ends_with(f)) {
                match tmp {
                    Some(tmp) if tmp.exists() => paths[i] = Some(tmp),
                    Some(_) => {}
                    None => paths[i] = None,
                }
            }
        }
        let mut images = Vec::new();
        let mut vanished = false;
        let mut error = None;
        for (i, path) in paths.iter().enumerate() {
            let optional = i >= 2;
            let image = match path {
                None => None,
                Some(p) if optional && !p.exists() => None,
                Some(p) => match read_table(p) {
                    Ok(image) => Some(image),
                    // A temporary file renamed away by a concurrent save: look again.
                    Err(_) if retry && !TABLE_FILES.iter().any(|f| p.ends_with(f)) && !p.exists() => {
                        vanished = true;
                        None
                    }
                    Err(e) => {
                        error.get_or_insert(e);
                        None
                    }
                },
            };
            images.push(image);
        }
        if vanished {
            continue;
        }
        if let Some(e) = error {
            return Err(e.into());
        }
        if retry && same_set(&images).is_err() {
            std::thread::sleep(std::time::Duration::from_millis(20));
            continue;
        }
        // Errors name the final files, as the user knows them.
        let named = TABLE_FILES.iter().zip(images).map(|(f, image)| (dir.join(f), image)).collect();
        return luts_from_tables(named);
    }
}

/// Whether the tables present carry the same [`SET_ATTRIBUTE`] (or, all written before it
/// existed, none).
fn same_set(images: &[Option<TableImage>]) -> Result<(), String> {
    let sets: Vec<(usize, Option<&str>)> = images.iter().enumerate().filter_map(|(i, im)| im.as_ref().map(|im| (i, im.attribute(SET_ATTRIBUTE)))).collect();
    for &(i, set) in &sets[1..] {
        if set != sets[0].1 {
            return Err(format!(
                "{} and {} come from different bakes ({SET_ATTRIBUTE} {} vs {})",
                TABLE_FILES[sets[0].0],
                TABLE_FILES[i],
                sets[0].1.unwrap_or("absent"),
                set.unwrap_or("absent")
            ));
        }
    }
    Ok(())
}

/// Loads tables held in memory (the two files' bytes of a single-scattering set), with the same
/// validation as [`load_luts`]; `label` names them in errors.
pub fn load_luts_from_bytes(label: &str, optical_depth: &[u8], inscatter: &[u8]) -> Result<Luts, LutError> {
    load_set_from_bytes(label, optical_depth, inscatter, None)
}

/// [`load_luts_from_bytes`] for any set: `multiple` holds the bytes of [`MULTIPLE_FILE`] and
/// [`IRRADIANCE_FILE`] for a set with multiple scattering.
pub fn load_set_from_bytes(label: &str, optical_depth: &[u8], inscatter: &[u8], multiple: Option<(&[u8], &[u8])>) -> Result<Luts, LutError> {
    let path = |f: &str| Path::new(label).join(f);
    let mut tables = vec![
        (path(OPTICAL_DEPTH_FILE), Some(read_table_from_bytes(&path(OPTICAL_DEPTH_FILE), optical_depth)?)),
        (path(INSCATTER_FILE), Some(read_table_from_bytes(&path(INSCATTER_FILE), inscatter)?)),
    ];
    match multiple {
        Some((radiance, irradiance)) => {
            tables.push((path(MULTIPLE_FILE), Some(read_table_from_bytes(&path(MULTIPLE_FILE), radiance)?)));
            tables.push((path(IRRADIANCE_FILE), Some(read_table_from_bytes(&path(IRRADIANCE_FILE), irradiance)?)));
        }
        None => {
            tables.push((path(MULTIPLE_FILE), None));
            tables.push((path(IRRADIANCE_FILE), None));
        }
    }
    luts_from_tables(tables)
}

/// Builds a set from its tables in [`TABLE_FILES`] order (the last two optional, together).
fn luts_from_tables(mut tables: Vec<(PathBuf, Option<TableImage>)>) -> Result<Luts, LutError> {
    let (irr_path, irradiance) = tables.pop().expect("four tables");
    let (ms_path, multiple) = tables.pop().expect("four tables");
    let (in_path, inscatter) = tables.pop().expect("four tables");
    let (od_path, od) = tables.pop().expect("four tables");
    let missing = |p: &Path| LutError::Invalid { path: p.to_path_buf(), reason: "missing table file".into() };
    let od = od.ok_or_else(|| missing(&od_path))?;
    let inscatter = inscatter.ok_or_else(|| missing(&in_path))?;
    let set_images = [Some(od.clone()), Some(inscatter.clone()), multiple.clone(), irradiance.clone()];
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
    let luts = Luts {
        mie_column: crate::normalization::mie_vertical_column(&atmosphere),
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
        multiple: None,
    };
    let mut luts = luts;
    luts.multiple = match (multiple, irradiance) {
        (None, None) => None,
        (Some(_), None) => return Err(invalid(&irr_path, format!("missing: {} needs it", ms_path.display()))),
        (None, Some(_)) => return Err(invalid(&ms_path, format!("missing: {} needs it", irr_path.display()))),
        (Some(ms), Some(irr)) => {
            let ms = checked_table(&ms_path, ms, "multiple", (&luts.atmosphere, &sizes, &domain, &encoding), &od_path)?;
            let irr = checked_table(&irr_path, irr, "irradiance", (&luts.atmosphere, &sizes, &domain, &encoding), &od_path)?;
            let (method, m_sizes, i_sizes) = parse_multiple_attributes(&ms_path, &ms)?;
            if parse_multiple_attributes(&irr_path, &irr)? != (method, m_sizes, i_sizes) {
                return Err(invalid(&irr_path, format!("skylut.multiple_method or skylut.multiple_sizes differ from those of {}", ms_path.display())));
            }
            let [w, h, d] = m_sizes.extent();
            if (ms.width, ms.height) != (w as usize, (h * d) as usize) {
                return Err(invalid(&ms_path, format!("image is {}x{}, sizes say {}x{}", ms.width, ms.height, w, h * d)));
            }
            if (irr.width, irr.height) != (i_sizes.mu_s as usize, i_sizes.r as usize) {
                return Err(invalid(&irr_path, format!("image is {}x{}, sizes say {}x{}", irr.width, irr.height, i_sizes.mu_s, i_sizes.r)));
            }
            let ms_scale = ms.attribute("skylut.storage_scale").ok_or_else(|| invalid(&ms_path, "not a skylut table: no skylut.storage_scale attribute"))?;
            let ms_scale: f32 = ms_scale.parse().map_err(|_| invalid(&ms_path, format!("skylut.storage_scale {ms_scale:?} is not a number")))?;
            if !(ms_scale.is_finite() && ms_scale > 0.0 && ms_scale.log2().fract() == 0.0) {
                return Err(invalid(&ms_path, format!("skylut.storage_scale {ms_scale} must be a positive power of two")));
            }
            let mut radiance = rgb_from(&ms_path, &ms, "", m_sizes.texel_count())?;
            for v in radiance.iter_mut().flatten() {
                *v /= ms_scale;
            }
            let irradiance = rgb_from(&irr_path, &irr, "", i_sizes.texel_count())?;
            verified_checksum(&ms_path, &ms)?;
            verified_checksum(&irr_path, &irr)?;
            Some(MultipleScattering { method, sizes: m_sizes, radiance, irradiance_sizes: i_sizes, irradiance })
        }
    };
    // Last, so that the more specific errors above name what is wrong first.
    same_set(&set_images).map_err(|e| invalid(&in_path, format!("{e}: not one set")))?;
    verified_checksum(&od_path, &od)?;
    verified_checksum(&in_path, &inscatter)?;
    Ok(luts)
}

/// Checks a multiple-scattering table's header against the set's optical-depth table (named
/// `od_path` in errors).
fn checked_table(
    path: &Path,
    image: TableImage,
    kind: &str,
    (atmosphere, sizes, domain, encoding): (&Atmosphere, &LutSizes, &LutDomain, &InscatterEncoding),
    od_path: &Path,
) -> Result<TableImage, LutError> {
    let c = checked(path, image, kind)?;
    if c.atmosphere.config_hash() != atmosphere.config_hash() {
        return Err(invalid(path, format!("baked from a different atmosphere than {}", od_path.display())));
    }
    if c.sizes != *sizes || c.domain != *domain || c.encoding != *encoding {
        return Err(invalid(path, format!("skylut.sizes, skylut.mapping or skylut.encoding differ from those of {}", od_path.display())));
    }
    Ok(c.image)
}

/// Checks a table's pixel data against its [`DATA_CHECKSUM_ATTRIBUTE`], so corruption that
/// still decodes (a flipped bit in a value) is caught. Tables written before the checksum
/// existed have none and load unchecked.
fn verified_checksum(path: &Path, image: &TableImage) -> Result<(), LutError> {
    if let Some(expected) = image.attribute(DATA_CHECKSUM_ATTRIBUTE) {
        let found = data_checksum(image);
        if found != expected {
            return Err(invalid(
                path,
                format!("pixel data checksum {found} does not match the header's {DATA_CHECKSUM_ATTRIBUTE} {expected}: the file is corrupt"),
            ));
        }
    }
    Ok(())
}
