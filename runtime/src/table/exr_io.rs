//! Reading and writing "table images": one 2D float image with named channels
//! and text attributes, stored as a single-part, scan-line OpenEXR file.
//!
//! The file layout is deliberately plain so that any OpenEXR reader (including
//! the reference C++ library's `exrheader` / `exrinfo`) can open it:
//!
//! * one part, no layer name, scan-line blocks, increasing line order;
//! * lossless ZIP compression (16 scan lines per block);
//! * every channel has the same sample type (`half` or `float`) and no
//!   sub-sampling;
//! * each custom attribute is an EXR `string` attribute holding UTF-8 text.
//!
//! Writing is atomic (temporary file + rename) and deterministic: the same
//! [`TableImage`] always produces byte-identical files.

use std::collections::HashSet;
use std::fs::{self, File, OpenOptions};
use std::io::{Cursor, Write};
use std::panic::{self, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use exr::image::{AnyChannel, AnyChannels, Blocks, Encoding, FlatSamples, Image, Layer};
use exr::math::Vec2;
use exr::meta::attribute::{AttributeValue, LineOrder, Text};
use exr::meta::header::{standard_names, LayerAttributes};
use exr::prelude::{ReadChannels, ReadLayers, SmallVec, WritableImage};
use half::f16;

/// Sample storage in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Precision {
    /// 16-bit IEEE half floats (`half` channels). Values are rounded to
    /// nearest with [`f16::from_f32`] when written.
    Half,
    /// 32-bit IEEE floats (`float` channels), stored bit-exactly.
    Float,
}

/// One channel of a [`TableImage`].
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// Full EXR channel name, e.g. `"rayleigh.R"` or `"R"`.
    pub name: String,
    /// `width * height` samples, row-major, row 0 = top of the image.
    pub samples: Vec<f32>,
}

/// A 2D float image with named channels and text attributes.
#[derive(Clone, Debug, PartialEq)]
pub struct TableImage {
    pub width: usize,
    pub height: usize,
    pub precision: Precision,
    /// The channels. [`read_table`] returns them sorted by name (byte-wise),
    /// which is the order OpenEXR stores them in; the order given to
    /// [`write_table_atomic`] does not matter. Look channels up by name with
    /// [`TableImage::channel`].
    pub channels: Vec<Channel>,
    /// Custom header attributes, written as EXR string attributes, e.g.
    /// `("skylut.version", "1")`. [`read_table`] returns them sorted by key.
    pub attributes: Vec<(String, String)>,
}

impl TableImage {
    /// The samples of the channel called `name`, if present.
    pub fn channel(&self, name: &str) -> Option<&[f32]> {
        self.channels
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.samples.as_slice())
    }

    /// The value of the custom attribute `key`, if present.
    pub fn attribute(&self, key: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ExrError {
    /// The file could not be opened or decoded.
    #[error("{path}: cannot read EXR file: {reason}")]
    Read { path: PathBuf, reason: String },
    /// The file could not be encoded or written to disk.
    #[error("{path}: cannot write EXR file: {reason}")]
    Write { path: PathBuf, reason: String },
    /// The image (to write) or the file contents (read) do not form a valid
    /// table image.
    #[error("{path}: {reason}")]
    Invalid { path: PathBuf, reason: String },
}

/// EXR names (channel and attribute names) are at most 255 bytes long.
const MAX_NAME_LEN: usize = 255;

/// Writes `image` to `path` atomically.
///
/// The file is first written to a temporary file `.<name>.tmp-<pid>-<n>` in
/// the same directory, flushed to disk and then renamed onto `path`, so `path`
/// either keeps its old contents or gets the complete new file. On error the
/// temporary file is removed.
///
/// Fails with [`ExrError::Invalid`] if the image is malformed: zero width or
/// height, no channels, a channel with the wrong number of samples, an empty,
/// over-long or duplicate channel/attribute name, or an attribute key that is
/// a standard EXR attribute name (such as `"owner"` or `"comments"`). Sample
/// values are not checked (NaN and infinities are stored as they are).
pub fn write_table_atomic(path: &Path, image: &TableImage) -> Result<(), ExrError> {
    let invalid = |reason: String| ExrError::Invalid {
        path: path.to_owned(),
        reason,
    };
    let write_err = |reason: String| ExrError::Write {
        path: path.to_owned(),
        reason,
    };

    let bytes = encode_table(path, image)?;

    let file_name = path
        .file_name()
        .ok_or_else(|| invalid("the path does not name a file".to_owned()))?;
    let dir = match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir,
        _ => Path::new("."),
    };
    // The counter keeps concurrent writers in one process apart.
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let tmp_name = format!(
        ".{}.tmp-{}-{}",
        file_name.to_string_lossy(),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    );
    let tmp = dir.join(tmp_name);

    let result = (|| -> std::io::Result<()> {
        let mut file = OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(true)
            .open(&tmp)?;
        file.write_all(&bytes)?;
        file.sync_all()?;
        drop(file);
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(write_err(format!("{e} (temporary file {})", tmp.display())));
    }
    // Make the rename itself durable. Best effort: directories cannot be
    // opened as files on every platform.
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// The bytes of the EXR file [`write_table_atomic`] would write for `image` (same checks;
/// `path` only labels errors), for callers that place the file themselves.
pub fn encode_table(path: &Path, image: &TableImage) -> Result<Vec<u8>, ExrError> {
    validate(image).map_err(|reason| ExrError::Invalid { path: path.to_owned(), reason })?;
    encode(image).map_err(|reason| ExrError::Write { path: path.to_owned(), reason })
}

/// SHA-256 (lower-case hex) of an image's pixel data as the file stores it: for each channel in
/// name order, its name, a NUL byte, then every sample's little-endian bits in the image's
/// precision (`f16` bits for [`Precision::Half`], rounded as [`write_table_atomic`] rounds, so
/// an image read back from its file hashes the same as the one written; `f32` bits for
/// [`Precision::Float`]). Width, height and attributes are not included.
pub fn data_checksum(image: &TableImage) -> String {
    use half::slice::HalfFloatSliceExt;
    use sha2::{Digest, Sha256};
    const CHUNK: usize = 4096;
    let mut channels: Vec<&Channel> = image.channels.iter().collect();
    channels.sort_by(|a, b| a.name.cmp(&b.name));
    let mut hasher = Sha256::new();
    let mut halves = vec![f16::ZERO; CHUNK];
    let mut bytes = Vec::with_capacity(4 * CHUNK);
    for channel in channels {
        hasher.update(channel.name.as_bytes());
        hasher.update([0]);
        for chunk in channel.samples.chunks(CHUNK) {
            bytes.clear();
            match image.precision {
                Precision::Float => bytes.extend(chunk.iter().flat_map(|v| v.to_bits().to_le_bytes())),
                Precision::Half => {
                    let halves = &mut halves[..chunk.len()];
                    halves.convert_from_f32_slice(chunk);
                    bytes.extend(halves.iter().flat_map(|h| h.to_bits().to_le_bytes()));
                }
            }
            hasher.update(&bytes);
        }
    }
    hasher.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Reads a table image written by [`write_table_atomic`] (or any single-part,
/// flat, non-sub-sampled OpenEXR file whose channels are all `half` or all
/// `float`).
///
/// Channels are returned sorted by name and attributes sorted by key. Only
/// custom `string` attributes are returned; standard EXR attributes and
/// custom attributes of other types are ignored.
///
/// Every failure (missing, truncated or corrupt file, unsupported layout) is
/// an `Err`; this function does not panic, even if the decoder does.
pub fn read_table(path: &Path) -> Result<TableImage, ExrError> {
    let bytes = fs::read(path).map_err(|e| ExrError::Read {
        path: path.to_owned(),
        reason: e.to_string(),
    })?;
    read_table_from_bytes(path, &bytes)
}

/// [`read_table`] for a file already in memory (e.g. embedded with `include_bytes!`);
/// `path` only labels errors.
pub fn read_table_from_bytes(path: &Path, bytes: &[u8]) -> Result<TableImage, ExrError> {
    let read_err = |reason: String| ExrError::Read {
        path: path.to_owned(),
        reason,
    };

    // exr can panic on some corrupt input; catch that as a last resort.
    let image = match panic::catch_unwind(AssertUnwindSafe(|| decode(bytes))) {
        Ok(result) => result.map_err(read_err)?,
        Err(_) => {
            return Err(read_err(
                "the EXR decoder panicked (corrupt file?)".to_owned(),
            ))
        }
    };

    let invalid = |reason: String| ExrError::Invalid {
        path: path.to_owned(),
        reason,
    };
    let [layer] = image.layer_data.as_slice() else {
        return Err(invalid(format!(
            "expected 1 layer, found {}",
            image.layer_data.len()
        )));
    };
    let (width, height) = (layer.size.x(), layer.size.y());

    let mut precision = None;
    let mut channels = Vec::with_capacity(layer.channel_data.list.len());
    for channel in &layer.channel_data.list {
        let name = String::from_utf8(channel.name.as_slice().to_vec())
            .map_err(|_| invalid("a channel name is not valid UTF-8".to_owned()))?;
        let (this_precision, samples) = match &channel.sample_data {
            FlatSamples::F16(v) => (Precision::Half, v.iter().map(|h| h.to_f32()).collect()),
            FlatSamples::F32(v) => (Precision::Float, v.clone()),
            FlatSamples::U32(_) => {
                return Err(invalid(format!(
                    "channel {name:?} has unsupported type uint"
                )))
            }
        };
        if *precision.get_or_insert(this_precision) != this_precision {
            return Err(invalid(format!(
                "channel {name:?} mixes half and float sample types"
            )));
        }
        if channel.sampling != Vec2(1, 1) || samples.len() != width * height {
            return Err(invalid(format!("channel {name:?} is sub-sampled")));
        }
        channels.push(Channel { name, samples });
    }
    let precision = precision.ok_or_else(|| invalid("the file has no channels".to_owned()))?;
    channels.sort_by(|a, b| a.name.cmp(&b.name));

    let mut attributes = Vec::new();
    for (key, value) in layer
        .attributes
        .other
        .iter()
        .chain(image.attributes.other.iter())
    {
        if let AttributeValue::Text(text) = value {
            let utf8 = |t: &Text| String::from_utf8(t.as_slice().to_vec());
            match (utf8(key), utf8(text)) {
                (Ok(k), Ok(v)) => attributes.push((k, v)),
                _ => return Err(invalid("an attribute is not valid UTF-8".to_owned())),
            }
        }
    }
    attributes.sort();

    Ok(TableImage {
        width,
        height,
        precision,
        channels,
        attributes,
    })
}

/// Deflate (EXR's ZIP codec) cannot expand data more than about 1032:1, so a
/// file whose header claims more pixel data than `MAX_EXPANSION * file size`
/// is corrupt. (Files from other tools are held to the same limit.)
const MAX_EXPANSION: u64 = 1100;

/// Decodes an in-memory EXR file with all layers, channels and attributes.
fn decode(bytes: &[u8]) -> Result<exr::image::FlatImage, String> {
    // exr allocates the full sample buffers before decoding any block, so a
    // corrupt size in the header would abort the process (out of memory).
    // Check the claimed size against the file size first.
    let meta = exr::meta::MetaData::read_from_buffered(bytes, false).map_err(|e| e.to_string())?;
    for header in &meta.headers {
        let size = header.layer_size;
        let claimed = (size.x() as u64)
            .checked_mul(size.y() as u64)
            .and_then(|pixels| pixels.checked_mul(header.channels.bytes_per_pixel as u64));
        if claimed.is_none_or(|c| c > MAX_EXPANSION * bytes.len() as u64) {
            return Err(format!(
                "header claims {}x{} pixels, more than a {}-byte file can hold (corrupt file?)",
                size.x(),
                size.y(),
                bytes.len()
            ));
        }
    }
    // Decode on this thread (`non_parallel`): a panic inside exr's worker
    // thread pool would abort the process instead of reaching catch_unwind.
    exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .non_parallel()
        .from_buffered(Cursor::new(bytes))
        .map_err(|e| e.to_string())
}

/// Checks everything about `image` that would make the file invalid or make
/// it read back differently. Returns a message naming the offending value.
fn validate(image: &TableImage) -> Result<(), String> {
    if image.width == 0 || image.height == 0 {
        return Err(format!(
            "image size {}x{} is empty",
            image.width, image.height
        ));
    }
    // EXR coordinates are i32; the reference library limits them to i32::MAX / 2.
    let max_dim = (i32::MAX / 2) as usize;
    if image.width > max_dim || image.height > max_dim {
        return Err(format!(
            "image size {}x{} is too large",
            image.width, image.height
        ));
    }
    if image.channels.is_empty() {
        return Err("the image has no channels".to_owned());
    }
    let expected = image.width * image.height;
    let mut names = HashSet::new();
    for c in &image.channels {
        check_name("channel", &c.name)?;
        if !names.insert(c.name.as_str()) {
            return Err(format!("duplicate channel name {:?}", c.name));
        }
        if c.samples.len() != expected {
            return Err(format!(
                "channel {:?} has {} samples, expected {}x{} = {expected}",
                c.name,
                c.samples.len(),
                image.width,
                image.height
            ));
        }
    }
    let mut keys = HashSet::new();
    for (key, _) in &image.attributes {
        check_name("attribute", key)?;
        if standard_names::ALL.contains(&key.as_bytes()) {
            return Err(format!(
                "attribute name {key:?} is reserved by the EXR format"
            ));
        }
        if !keys.insert(key.as_str()) {
            return Err(format!("duplicate attribute name {key:?}"));
        }
    }
    Ok(())
}

fn check_name(what: &str, name: &str) -> Result<(), String> {
    if name.is_empty() || name.len() > MAX_NAME_LEN || name.contains('\0') {
        return Err(format!(
            "{what} name {name:?} must be 1 to {MAX_NAME_LEN} bytes long without NUL bytes"
        ));
    }
    Ok(())
}

/// Strings are stored as raw UTF-8 bytes. (`Text::from(&str)` would instead
/// store one byte per `char` and panic on characters above U+00FF.)
fn text(s: &str) -> Text {
    Text::from_slice_unchecked(s.as_bytes())
}

/// Encodes a validated image into the bytes of an EXR file.
fn encode(image: &TableImage) -> Result<Vec<u8>, String> {
    let channels: SmallVec<[_; 4]> = image
        .channels
        .iter()
        .map(|c| AnyChannel {
            name: text(&c.name),
            sample_data: match image.precision {
                Precision::Half => {
                    FlatSamples::F16(c.samples.iter().map(|&v| f16::from_f32(v)).collect())
                }
                Precision::Float => FlatSamples::F32(c.samples.clone()),
            },
            // Only a hint for lossy codecs; table data is linear.
            quantize_linearly: true,
            sampling: Vec2(1, 1),
        })
        .collect();

    let mut attributes = LayerAttributes::default();
    for (key, value) in &image.attributes {
        attributes
            .other
            .insert(text(key), AttributeValue::Text(text(value)));
    }

    let encoding = Encoding {
        compression: exr::compression::Compression::ZIP16,
        blocks: Blocks::ScanLines,
        // Increasing order makes the parallel compressor emit blocks in order.
        line_order: LineOrder::Increasing,
    };
    let layer = Layer::new(
        (image.width, image.height),
        attributes,
        encoding,
        AnyChannels::sort(channels),
    );

    let mut bytes = Vec::new();
    Image::from_layer(layer)
        .write()
        .to_buffered(Cursor::new(&mut bytes))
        .map_err(|e| e.to_string())?;

    let custom: HashSet<&[u8]> = image.attributes.iter().map(|(k, _)| k.as_bytes()).collect();
    sort_header_attributes(&mut bytes, &custom)?;
    Ok(bytes)
}

/// exr keeps custom attributes in a `HashMap` and writes them in its
/// (randomly seeded) iteration order. To make files reproducible, rewrite the
/// header of the single-part file in `bytes` so that the attributes named in
/// `custom` come last, sorted by name. The header keeps its length, so the
/// offset table that follows it stays valid.
///
/// Header layout after the 4-byte magic number and 4-byte version field:
/// a sequence of `name\0 type\0 size:i32le value[size]`, ended by a `\0`.
fn sort_header_attributes(bytes: &mut [u8], custom: &HashSet<&[u8]>) -> Result<(), String> {
    let malformed = || "exr produced an unexpected header layout".to_owned();
    let until_nul = |pos: usize| -> Result<usize, String> {
        let len = bytes[pos..]
            .iter()
            .position(|&b| b == 0)
            .ok_or_else(malformed)?;
        Ok(pos + len + 1)
    };

    const HEADER_START: usize = 8;
    let mut entries = Vec::new(); // (name, byte range)
    let mut pos = HEADER_START;
    while *bytes.get(pos).ok_or_else(malformed)? != 0 {
        let start = pos;
        let name_end = until_nul(start)?;
        let size_pos = until_nul(name_end)?;
        let size = bytes.get(size_pos..size_pos + 4).ok_or_else(malformed)?;
        let size = usize::try_from(i32::from_le_bytes(size.try_into().unwrap()))
            .map_err(|_| malformed())?;
        pos = size_pos + 4 + size;
        if pos > bytes.len() {
            return Err(malformed());
        }
        entries.push((&bytes[start..name_end - 1], start..pos));
    }
    let header_end = pos;

    // Stable sort: standard attributes keep exr's order (key None), custom
    // ones follow, ordered by name.
    entries.sort_by_key(|(name, _)| custom.contains(name).then_some(*name));
    let sorted: Vec<u8> = entries
        .iter()
        .flat_map(|(_, range)| bytes[range.clone()].iter().copied())
        .collect();
    debug_assert_eq!(sorted.len(), header_end - HEADER_START);
    bytes[HEADER_START..header_end].copy_from_slice(&sorted);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty directory for one test.
    fn test_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("skylut-exr-io-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    const TOML: &str =
        "[atmosphere]\nname = \"Earth \\\"clear\\\"\"\nradius_km = 6360.0\n\n# é ü ✓\n";

    fn sample_image(precision: Precision) -> TableImage {
        let (w, h) = (7, 5);
        let special = [1e-30_f32, 3e5, 0.0, -0.0, 1.0 / 3.0, -2.5e-7, 65504.0, 1e-5];
        let channel = |name: &str, k: usize| Channel {
            name: name.to_owned(),
            samples: (0..w * h)
                .map(|i| match i % 4 {
                    0 => special[(i / 4 + k) % special.len()],
                    _ => (i as f32 * 0.37 + k as f32).sin() * 10f32.powi((i % 7) as i32 - 3),
                })
                .collect(),
        };
        TableImage {
            width: w,
            height: h,
            precision,
            // Deliberately not in alphabetical order.
            channels: vec![
                channel("rayleigh.R", 0),
                channel("mie.G", 1),
                channel("B", 2),
            ],
            attributes: vec![
                ("skylut.version".to_owned(), "1".to_owned()),
                ("skylut.config".to_owned(), TOML.to_owned()),
                ("skylut.kind".to_owned(), "transmittance".to_owned()),
                ("skylut.a".to_owned(), "".to_owned()),
                ("skylut.b".to_owned(), "b".to_owned()),
                ("skylut.c".to_owned(), "c".to_owned()),
            ],
        }
    }

    fn sorted_channels(image: &TableImage) -> Vec<&Channel> {
        let mut channels: Vec<_> = image.channels.iter().collect();
        channels.sort_by(|a, b| a.name.cmp(&b.name));
        channels
    }

    fn check_round_trip(precision: Precision, expected: impl Fn(f32) -> u32) {
        let dir = test_dir(&format!("round-trip-{precision:?}"));
        let path = dir.join("table.exr");
        let image = sample_image(precision);
        write_table_atomic(&path, &image).unwrap();
        let back = read_table(&path).unwrap();

        assert_eq!((back.width, back.height, back.precision), (7, 5, precision));
        let names: Vec<_> = back.channels.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(
            names,
            ["B", "mie.G", "rayleigh.R"],
            "channels come back sorted"
        );
        for (want, got) in sorted_channels(&image).into_iter().zip(&back.channels) {
            let want: Vec<u32> = want.samples.iter().map(|&v| expected(v)).collect();
            let got: Vec<u32> = got.samples.iter().map(|v| v.to_bits()).collect();
            assert_eq!(want, got, "channel {}", back.channels[0].name);
        }
        let mut attributes = image.attributes.clone();
        attributes.sort();
        assert_eq!(back.attributes, attributes);
        assert_eq!(back.attribute("skylut.config"), Some(TOML));
        assert_eq!(
            back.channel("mie.G"),
            Some(back.channels[1].samples.as_slice())
        );
        assert_eq!(back.channel("G"), None);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn round_trip_float() {
        check_round_trip(Precision::Float, f32::to_bits);
    }

    #[test]
    fn round_trip_half() {
        check_round_trip(Precision::Half, |v| f16::from_f32(v).to_f32().to_bits());
    }

    #[test]
    fn writes_are_deterministic() {
        let dir = test_dir("determinism");
        for precision in [Precision::Half, Precision::Float] {
            let mut image = sample_image(precision);
            // Enough rows for several ZIP blocks (compressed in parallel).
            image.height = 100;
            for c in &mut image.channels {
                c.samples = (0..7 * 100).map(|i| (i as f32).sqrt()).collect();
            }
            let (a, b) = (dir.join("a.exr"), dir.join("b.exr"));
            write_table_atomic(&a, &image).unwrap();
            write_table_atomic(&b, &image).unwrap();
            assert_eq!(
                fs::read(&a).unwrap(),
                fs::read(&b).unwrap(),
                "{precision:?}"
            );
            assert_eq!(read_table(&a).unwrap().height, 100);
        }
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn corrupt_and_missing_files_are_errors() {
        let dir = test_dir("corrupt");
        let good = dir.join("good.exr");
        write_table_atomic(&good, &sample_image(Precision::Float)).unwrap();
        let bytes = fs::read(&good).unwrap();

        let truncated = dir.join("truncated.exr");
        fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
        assert!(read_table(&truncated).is_err());

        // Every truncation length and some byte flips must fail cleanly or
        // decode to something; never panic or abort.
        for len in 0..bytes.len() {
            fs::write(&truncated, &bytes[..len]).unwrap();
            assert!(read_table(&truncated).is_err(), "truncated to {len} bytes");
        }
        let flipped = dir.join("flipped.exr");
        for i in (0..bytes.len()).step_by(3) {
            let mut b = bytes.clone();
            b[i] ^= 0x5a;
            fs::write(&flipped, &b).unwrap();
            let _ = read_table(&flipped);
        }

        let garbage = dir.join("garbage.exr");
        let mut x = 0x2545_f491_u32;
        let noise: Vec<u8> = (0..4096)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                x as u8
            })
            .collect();
        fs::write(&garbage, &noise).unwrap();
        assert!(matches!(read_table(&garbage), Err(ExrError::Read { .. })));

        let missing = dir.join("missing.exr");
        assert!(matches!(read_table(&missing), Err(ExrError::Read { .. })));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn invalid_images_are_rejected() {
        let path = std::env::temp_dir().join("skylut-exr-io-never-written.exr");
        let check = |edit: &dyn Fn(&mut TableImage), needle: &str| {
            let mut image = sample_image(Precision::Half);
            edit(&mut image);
            match write_table_atomic(&path, &image) {
                Err(ExrError::Invalid { reason, .. }) => {
                    assert!(
                        reason.contains(needle),
                        "{reason:?} should mention {needle:?}"
                    )
                }
                other => panic!("expected Invalid, got {other:?}"),
            }
        };
        check(&|i| i.width = 0, "0x5");
        check(&|i| i.channels.clear(), "no channels");
        check(&|i| i.channels[1].samples.pop().map(drop).unwrap(), "mie.G");
        check(&|i| i.channels[2].name = "mie.G".into(), "mie.G");
        check(&|i| i.channels[0].name.clear(), "channel name");
        check(
            &|i| i.attributes.push(("owner".into(), "me".into())),
            "owner",
        );
        check(
            &|i| i.attributes.push(("skylut.kind".into(), "x".into())),
            "skylut.kind",
        );
        assert!(!path.exists());
    }

    #[test]
    fn writes_are_atomic() {
        let dir = test_dir("atomic");
        let image = sample_image(Precision::Half);

        let nowhere = dir.join("no-such-dir").join("table.exr");
        assert!(matches!(
            write_table_atomic(&nowhere, &image),
            Err(ExrError::Write { .. })
        ));
        assert!(!dir.join("no-such-dir").exists());

        let path = dir.join("table.exr");
        fs::write(&path, b"old contents").unwrap();
        write_table_atomic(&path, &image).unwrap();
        write_table_atomic(&path, &image).unwrap(); // replaces an existing file
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["table.exr"], "no temporary file is left behind");
        assert_eq!(read_table(&path).unwrap().channels.len(), 3);
        fs::remove_dir_all(&dir).unwrap();
    }

    /// Checks that the reference OpenEXR library accepts the file. Runs
    /// `exrheader` (Debian package `openexr`) when it is installed; on CI
    /// (`CI=true`) it must be installed.
    #[test]
    fn reference_library_reads_the_file() {
        let dir = test_dir("exrheader");
        let path = dir.join("table.exr");
        write_table_atomic(&path, &sample_image(Precision::Half)).unwrap();

        let output = match std::process::Command::new("exrheader").arg(&path).output() {
            Ok(output) => output,
            Err(e) if std::env::var("CI").as_deref() != Ok("true") => {
                eprintln!("skipping: cannot run exrheader ({e})");
                fs::remove_dir_all(&dir).unwrap();
                return;
            }
            Err(e) => panic!("CI=true but exrheader cannot be run: {e}"),
        };
        let stdout = String::from_utf8_lossy(&output.stdout);
        assert!(
            output.status.success(),
            "{stdout}{}",
            String::from_utf8_lossy(&output.stderr)
        );
        for needle in [
            "zip",
            "skylut.version",
            "skylut.config",
            "rayleigh.R",
            "16-bit floating-point",
        ] {
            assert!(
                stdout.contains(needle),
                "exrheader output lacks {needle:?}:\n{stdout}"
            );
        }
        fs::remove_dir_all(&dir).unwrap();
    }
}
