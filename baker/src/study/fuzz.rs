//! In-process mutation fuzzing on stable Rust of everything that parses outside input: the
//! table loader (EXR bytes, header attributes, sizes), the atmosphere TOML parser, the query
//! CSV of `skylut sample` and the reference CSV of `skylut verify`.
//!
//! Each input is a seed (small valid files made here) with one to four mutations: bit flips,
//! interesting bytes, random runs, truncation, insertion, deletion, duplication, splicing with
//! another seed; for tables also header edits re-encoded into a valid EXR (attribute values,
//! sizes up to `u32::MAX`, image size, channels, precision, the header's data window); for text
//! numeric tokens replaced by extremes (`nan`, `1e308`, `-0`, 20-digit integers, …) and lines
//! deleted, duplicated or swapped. Every input must give `Ok` or an error that names its
//! context (the file, the line) — never a panic; accepted inputs are also used (tables sampled,
//! configs round-tripped, queries answered) and must give finite, non-negative results.
//! [`fuzz`] runs one target; a watchdog aborts the process, naming the input's file, if one
//! input runs over [`HANG_LIMIT`]. Allocation is bounded by the caller's allocator (the test
//! in `baker/tests/fuzz.rs` refuses any single allocation over 1 GiB).

use crate::accuracy::Query;
use crate::bake::{bake_cpu, BakeOptions};
use crate::reference::Samples;
use crate::study::sample_csv::parse_queries;
use crate::study::verify::{measure, ReferenceAnswers};
use skylut::exr_io::{encode_table, read_table_from_bytes, Precision};
use skylut::format::{load_luts_from_bytes, INSCATTER_FILE, OPTICAL_DEPTH_FILE};
use skylut::{Atmosphere, LutDomain, LutSizes, Luts, RaySample};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Longest one input may take before the watchdog aborts the run.
pub const HANG_LIMIT: Duration = Duration::from_secs(20);

/// What is fuzzed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// `skylut::format::load_luts_from_bytes` on two mutated table files.
    Loader,
    /// `Atmosphere::from_toml_str` on mutated configs.
    Config,
    /// `sample_csv::parse_queries` on mutated query files.
    SampleCsv,
    /// `ReferenceAnswers::from_csv` on mutated reference files.
    ReferenceCsv,
}

impl Target {
    pub const ALL: [Target; 4] = [Target::Loader, Target::Config, Target::SampleCsv, Target::ReferenceCsv];

    pub fn name(self) -> &'static str {
        match self {
            Target::Loader => "loader",
            Target::Config => "config",
            Target::SampleCsv => "sample-csv",
            Target::ReferenceCsv => "reference-csv",
        }
    }
}

/// The outcome of a run.
#[derive(Clone, Debug, Default)]
pub struct Report {
    pub inputs: u64,
    /// Inputs accepted (and then used without a problem).
    pub accepted: u64,
    /// Inputs refused with an error naming their context.
    pub rejected: u64,
    /// Problems: a panic, an error without context, or an accepted input giving a non-finite
    /// or negative result; each with the input (`name → bytes`) that caused it. At most 10 kept.
    pub failures: Vec<(String, Vec<(String, Vec<u8>)>)>,
    /// Failures in all (also those not kept).
    pub failure_count: u64,
    /// The slowest input.
    pub slowest: Duration,
    pub elapsed: Duration,
}

/// A small fast generator (xorshift64*).
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 { 0 } else { (self.next() % n as u64) as usize }
    }
    fn chance(&mut self, one_in: usize) -> bool {
        self.below(one_in) == 0
    }
}

const INTERESTING_BYTES: [u8; 8] = [0, 1, 0x7f, 0x80, 0xff, b'=', b' ', b','];
const INTERESTING_NUMBERS: [&str; 24] = [
    "0", "-0", "1", "-1", "nan", "NaN", "inf", "-inf", "1e308", "-1e308", "1e-320", "4294967295", "4294967296",
    "18446744073709551616", "99999999999999999999999", "0.5", "2", "65536", "4097", "1e9", "180", "180.0001", "-0.0", "",
];

/// One to four byte-level mutations of `input`; `other` may be spliced in.
pub fn mutate_bytes(rng: &mut Rng, input: &[u8], other: &[u8]) -> Vec<u8> {
    let mut b = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        let len = b.len();
        match rng.below(9) {
            0 if len > 0 => {
                let i = rng.below(len);
                b[i] ^= 1 << rng.below(8);
            }
            1 if len > 0 => {
                let i = rng.below(len);
                b[i] = INTERESTING_BYTES[rng.below(INTERESTING_BYTES.len())];
            }
            2 if len > 0 => {
                let start = rng.below(len);
                for x in b.iter_mut().skip(start).take(1 + rng.below(16)) {
                    *x = rng.next() as u8;
                }
            }
            3 => b.truncate(rng.below(len + 1)),
            4 => {
                let at = rng.below(len + 1);
                let n = 1 + rng.below(16);
                let run: Vec<u8> = (0..n).map(|_| rng.next() as u8).collect();
                b.splice(at..at, run);
            }
            5 if len > 0 => {
                let start = rng.below(len);
                let end = (start + 1 + rng.below(64)).min(len);
                b.drain(start..end);
            }
            6 if len > 0 => {
                let start = rng.below(len);
                let end = (start + 1 + rng.below(64)).min(len);
                let piece = b[start..end].to_vec();
                let at = rng.below(len + 1);
                b.splice(at..at, piece);
            }
            7 if !other.is_empty() => {
                let start = rng.below(other.len());
                let end = (start + 1 + rng.below(256)).min(other.len());
                let at = rng.below(len + 1);
                let cut = (at + (end - start)).min(len);
                b.splice(at..cut, other[start..end].iter().copied());
            }
            _ if len >= 4 => {
                // A little-endian i32 somewhere set to an extreme (sizes, offsets, counts).
                let i = rng.below(len - 3);
                let v: i32 = [0, -1, i32::MAX, i32::MIN, 1 << 20, 65536, 7][rng.below(7)];
                b[i..i + 4].copy_from_slice(&v.to_le_bytes());
            }
            _ => {}
        }
    }
    b
}

/// One to four text-level mutations: numeric tokens replaced, lines deleted, duplicated or
/// swapped, or byte-level mutations (then read back lossily as UTF-8).
pub fn mutate_text(rng: &mut Rng, input: &str, other: &str) -> String {
    let mut text = input.to_string();
    for _ in 0..1 + rng.below(4) {
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        match rng.below(6) {
            0 | 1 => {
                // Replace a number (a run of digits, signs, dots, exponents) by an extreme value.
                let numbers: Vec<(usize, usize)> = number_spans(&text);
                if !numbers.is_empty() {
                    let (s, e) = numbers[rng.below(numbers.len())];
                    text.replace_range(s..e, INTERESTING_NUMBERS[rng.below(INTERESTING_NUMBERS.len())]);
                }
                continue;
            }
            2 if !lines.is_empty() => {
                let i = rng.below(lines.len());
                lines.remove(i);
            }
            3 if !lines.is_empty() => {
                let i = rng.below(lines.len());
                let line = lines[i].clone();
                lines.insert(rng.below(lines.len() + 1), line);
            }
            4 if lines.len() > 1 => {
                let (i, j) = (rng.below(lines.len()), rng.below(lines.len()));
                lines.swap(i, j);
            }
            _ => {
                text = String::from_utf8_lossy(&mutate_bytes(rng, text.as_bytes(), other.as_bytes())).into_owned();
                continue;
            }
        }
        text = lines.join("\n");
        if rng.chance(2) {
            text.push('\n');
        }
    }
    text
}

/// Byte ranges of the numbers in `text`.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i].is_ascii_digit() {
            let mut s = i;
            if s > 0 && bytes[s - 1] == b'-' {
                s -= 1;
            }
            let mut e = i;
            while e < bytes.len() && (bytes[e].is_ascii_digit() || b".eE+-_".contains(&bytes[e])) {
                e += 1;
            }
            spans.push((s, e));
            i = e;
        } else {
            i += 1;
        }
    }
    spans
}

/// Small valid sets, as (optical depth, inscatter) file bytes: Earth half, paper float with a
/// restricted domain, Earth without Mie.
pub fn loader_seeds() -> Vec<(Vec<u8>, Vec<u8>)> {
    let sizes = LutSizes { optical_depth_mu: 8, optical_depth_r: 4, inscatter_nu: 2, inscatter_mu_s: 4, inscatter_mu: 8, inscatter_r: 3 };
    let samples = Samples { optical_depth: 16, view: 6, sun: 6 };
    let no_mie = Atmosphere { mie_enabled: false, ..Atmosphere::earth() };
    let restricted = LutDomain { max_view_height: Some(5000.0), ..LutDomain::default() };
    let sets = [
        (Atmosphere::earth(), Precision::Half, LutDomain::default()),
        (Atmosphere::paper(), Precision::Float, restricted),
        (no_mie, Precision::Half, LutDomain::default()),
    ];
    let dir = std::env::temp_dir().join(format!("skylut-fuzz-seeds-{}", std::process::id()));
    let seeds = sets
        .iter()
        .map(|(atmosphere, precision, domain)| {
            let options = BakeOptions { sizes, precision: *precision, samples, domain: *domain, ..BakeOptions::default() };
            let (luts, _) = bake_cpu(atmosphere, &options);
            skylut::save_luts(&dir, &luts).expect("seed set saves");
            (std::fs::read(dir.join(OPTICAL_DEPTH_FILE)).unwrap(), std::fs::read(dir.join(INSCATTER_FILE)).unwrap())
        })
        .collect();
    let _ = std::fs::remove_dir_all(&dir);
    seeds
}

/// A header edit of one table, re-encoded as a valid EXR file (or the input unchanged when the
/// edit makes an image the encoder refuses).
fn mutate_header(rng: &mut Rng, bytes: &[u8]) -> Vec<u8> {
    let Ok(mut image) = read_table_from_bytes(Path::new("seed"), bytes) else { return bytes.to_vec() };
    match rng.below(7) {
        0 | 1 if !image.attributes.is_empty() => {
            let i = rng.below(image.attributes.len());
            let value = &mut image.attributes[i].1;
            *value = if value.contains('=') || rng.chance(2) {
                mutate_text(rng, value, "optical_depth_mu=4294967295 inscatter_r=65536 max_view_height=1e300")
            } else {
                INTERESTING_NUMBERS[rng.below(INTERESTING_NUMBERS.len())].to_string()
            };
        }
        2 => {
            // Sizes that disagree with the image, up to u32::MAX.
            let v = [0u64, 1, 3, 4096, 4097, 65536, u32::MAX as u64][rng.below(7)];
            let keys = ["optical_depth_mu", "optical_depth_r", "inscatter_nu", "inscatter_mu_s", "inscatter_mu", "inscatter_r"];
            let key = keys[rng.below(keys.len())];
            if let Some((_, sizes)) = image.attributes.iter_mut().find(|(k, _)| k == "skylut.sizes") {
                *sizes = sizes.split_whitespace().map(|p| if p.starts_with(key) { format!("{key}={v}") } else { p.to_string() }).collect::<Vec<_>>().join(" ");
            }
        }
        3 if !image.attributes.is_empty() => {
            let i = rng.below(image.attributes.len());
            image.attributes.remove(i);
        }
        4 if image.channels.len() > 1 => {
            let i = rng.below(image.channels.len());
            if rng.chance(2) {
                image.channels.remove(i);
            } else {
                image.channels[i].name = ["R", "mie.X", "rayleigh.R", "", "B"][rng.below(5)].to_string();
            }
        }
        5 => {
            // Another image shape with the same sample count, or another precision.
            let n = image.width * image.height;
            if rng.chance(2) && n % 2 == 0 {
                (image.width, image.height) = (n / 2, 2);
            } else {
                image.precision = if image.precision == Precision::Half { Precision::Float } else { Precision::Half };
            }
        }
        _ => {
            // Sample values a decoder gives back happily: NaN, infinities, negatives, huge.
            let k = rng.below(image.channels.len().max(1));
            if let Some(c) = image.channels.get_mut(k) {
                let i = rng.below(c.samples.len());
                c.samples[i] = [f32::NAN, f32::INFINITY, -1.0, 3e38, 0.0, 1e-45][rng.below(6)];
            }
        }
    }
    match encode_table(Path::new("seed"), &image) {
        Ok(b) => {
            if rng.chance(4) { patch_data_window(rng, b) } else { b }
        }
        Err(_) => bytes.to_vec(),
    }
}

/// Overwrites the `dataWindow` box of an EXR header with extreme coordinates (a header that
/// claims a huge image).
fn patch_data_window(rng: &mut Rng, mut bytes: Vec<u8>) -> Vec<u8> {
    let key = b"dataWindow\0box2i\0";
    if let Some(p) = bytes.windows(key.len()).position(|w| w == key) {
        let at = p + key.len() + 4;
        if at + 16 <= bytes.len() {
            let v: [i32; 4] = [0, 0, [1 << 30, i32::MAX, 65535, -5, 1 << 16][rng.below(5)], [1 << 30, i32::MAX, 16, 1 << 20][rng.below(4)]];
            for (k, x) in v.iter().enumerate() {
                bytes[at + 4 * k..at + 4 * k + 4].copy_from_slice(&x.to_le_bytes());
            }
        }
    }
    bytes
}

/// A few rays of `luts` must give finite, non-negative radiance and transmittance in [0, 1].
fn sampled_ok(luts: &Luts) -> Result<(), String> {
    for (h, mu, mu_s, nu) in [(0.0, 1.0, 1.0, 1.0), (1000.0, 0.01, 0.2, -0.3), (50_000.0, -0.5, -0.1, 0.0), (1e9, -1.0, -1.0, -1.0)] {
        let s = luts.sample(h, mu, mu_s, nu, None);
        if !sample_ok(&s) {
            return Err(format!("a loaded set samples {s:?} at h {h} mu {mu} mu_s {mu_s} nu {nu}"));
        }
    }
    Ok(())
}

fn sample_ok(s: &RaySample) -> bool {
    s.radiance.iter().all(|v| v.is_finite() && *v >= 0.0) && s.transmittance.iter().all(|v| (0.0..=1.0).contains(v))
}

/// One input's outcome: accepted, rejected, or a problem to report.
enum Outcome {
    Accepted,
    Rejected,
    Problem(String),
}

fn loader_input(rng: &mut Rng, seeds: &[(Vec<u8>, Vec<u8>)]) -> Vec<(String, Vec<u8>)> {
    let (od, inscatter) = &seeds[rng.below(seeds.len())];
    let (mut od, mut inscatter) = (od.clone(), inscatter.clone());
    // Mostly one file, sometimes both; header edits a third of the time.
    let which = rng.below(5);
    for (k, file) in [&mut od, &mut inscatter].into_iter().enumerate() {
        if which == k || which >= 2 && rng.chance(2) {
            let other = &seeds[rng.below(seeds.len())];
            let other = if k == 0 { &other.0 } else { &other.1 };
            *file = if rng.chance(3) { mutate_header(rng, file) } else { mutate_bytes(rng, file, other) };
        }
    }
    if which == 4 && rng.chance(4) {
        std::mem::swap(&mut od, &mut inscatter);
    }
    vec![(OPTICAL_DEPTH_FILE.into(), od), (INSCATTER_FILE.into(), inscatter)]
}

fn loader_outcome(input: &[(String, Vec<u8>)]) -> Outcome {
    match load_luts_from_bytes("fuzz", &input[0].1, &input[1].1) {
        Ok(luts) => match sampled_ok(&luts) {
            Ok(()) => Outcome::Accepted,
            Err(e) => Outcome::Problem(e),
        },
        Err(e) => {
            let e = e.to_string();
            if e.contains("fuzz/") { Outcome::Rejected } else { Outcome::Problem(format!("error without the file's name: {e}")) }
        }
    }
}

fn config_outcome(text: &str) -> Outcome {
    match Atmosphere::from_toml_str(text) {
        Ok(a) => match Atmosphere::from_toml_str(&a.to_toml_string()) {
            Ok(b) if b == a => Outcome::Accepted,
            Ok(_) => Outcome::Problem("an accepted config does not round-trip through to_toml_string".into()),
            Err(e) => Outcome::Problem(format!("an accepted config's own TOML is refused: {e}")),
        },
        Err(e) if !e.to_string().trim().is_empty() => Outcome::Rejected,
        Err(_) => Outcome::Problem("an empty error message".into()),
    }
}

fn sample_csv_outcome(text: &str, luts: &Luts) -> Outcome {
    match parse_queries(text) {
        Ok(queries) => {
            for q in queries.iter().take(64) {
                let mu = q.view_zenith_deg.to_radians().cos();
                let mu_s = q.sun_zenith_deg.to_radians().cos();
                let nu = skylut::geometry::view_sun_cosine(mu, mu_s, q.azimuth_deg.to_radians());
                let s = match q.distance {
                    None => luts.sample(q.height, mu, mu_s, nu, None),
                    Some(d) => match skylut::aerial_perspective(luts, skylut::AerialMode::Lut, q.height, mu, mu_s, nu, d) {
                        Ok(ap) => RaySample { radiance: ap.inscatter, transmittance: ap.transmittance },
                        Err(e) if !e.to_string().is_empty() => continue,
                        Err(_) => return Outcome::Problem("an empty aerial error".into()),
                    },
                };
                if !sample_ok(&s) {
                    return Outcome::Problem(format!("query {q:?} gives {s:?}"));
                }
            }
            Outcome::Accepted
        }
        Err(e) if e.starts_with("line ") => Outcome::Rejected,
        Err(e) => Outcome::Problem(format!("error without its line: {e}")),
    }
}

fn reference_csv_outcome(text: &str, luts: &Luts) -> Outcome {
    match ReferenceAnswers::from_csv(text) {
        Ok(r) => {
            let (results, _) = measure(luts, &r);
            if results.iter().all(|g| !(g.errors.rms < 0.0)) { Outcome::Accepted } else { Outcome::Problem("negative RMS".into()) }
        }
        Err(e) if e.starts_with("line ") || e == "empty file" => Outcome::Rejected,
        Err(e) => Outcome::Problem(format!("error without its line: {e}")),
    }
}

/// A small reference CSV (the format of `docs/accuracy/reference.csv`).
fn reference_seed() -> String {
    let queries: Vec<Query> = crate::accuracy::standard_queries(6, 6_360_000.0);
    let answers = queries
        .iter()
        .enumerate()
        .map(|(i, _)| RaySample { radiance: [0.01 * i as f64, 0.02, 0.03], transmittance: [0.5, 0.25, 0.125] })
        .collect();
    let r = ReferenceAnswers { config_hash: Atmosphere::earth().config_hash(), queries, low_sun: 2, answers, samples: [4096, 1024, 512] };
    r.to_csv()
}

const SAMPLE_SEED: &str = "height_m,view_zenith_deg,sun_zenith_deg,azimuth_deg\n# comment\n0,0,0,0\n1000,90,45,180,5000\n100000,180,120,30\n2.5,89.9,95,0.5,1e6\n";

/// Runs `inputs` inputs of `target` from `seed`. Panics are caught (and silenced) per input.
pub fn fuzz(target: Target, inputs: u64, seed: u64) -> Report {
    let mut rng = Rng::new(seed);
    let loader = if target == Target::Loader { loader_seeds() } else { Vec::new() };
    let small = load_luts_from_bytes("seed", &loader_seeds_first(&loader).0, &loader_seeds_first(&loader).1).expect("seed set loads");
    let texts: Vec<String> = match target {
        Target::Config => vec![Atmosphere::earth().to_toml_string(), Atmosphere::paper().to_toml_string()],
        Target::SampleCsv => vec![SAMPLE_SEED.to_string()],
        Target::ReferenceCsv => vec![reference_seed()],
        Target::Loader => Vec::new(),
    };

    // The panic hook keeps the message of the last panic of this thread, silently.
    let last_panic: Arc<Mutex<String>> = Arc::new(Mutex::new(String::new()));
    let previous_hook = std::panic::take_hook();
    {
        let last_panic = last_panic.clone();
        std::panic::set_hook(Box::new(move |info| *last_panic.lock().unwrap_or_else(|p| p.into_inner()) = info.to_string()));
    }
    // Watchdog: aborts with the input written to a file when one input runs too long.
    let started_ms = Arc::new(AtomicU64::new(u64::MAX));
    let current: Arc<Mutex<Vec<(String, Vec<u8>)>>> = Arc::default();
    let epoch = Instant::now();
    let done = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let watchdog = {
        let (started_ms, current, done) = (started_ms.clone(), current.clone(), done.clone());
        std::thread::spawn(move || {
            while !done.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(250));
                let s = started_ms.load(Ordering::Relaxed);
                if s != u64::MAX && epoch.elapsed().as_millis() as u64 > s + HANG_LIMIT.as_millis() as u64 {
                    let dir = std::env::temp_dir().join("skylut-fuzz-hang");
                    let _ = std::fs::create_dir_all(&dir);
                    for (name, bytes) in current.lock().unwrap().iter() {
                        let _ = std::fs::write(dir.join(name), bytes);
                    }
                    eprintln!("fuzz: an input ran over {HANG_LIMIT:?}; written to {}", dir.display());
                    std::process::abort();
                }
            }
        })
    };

    let mut report = Report::default();
    let start = Instant::now();
    for _ in 0..inputs {
        let input: Vec<(String, Vec<u8>)> = match target {
            Target::Loader => loader_input(&mut rng, &loader),
            _ => {
                let base = &texts[rng.below(texts.len())];
                let other = &texts[rng.below(texts.len())];
                vec![("input.txt".into(), mutate_text(&mut rng, base, other).into_bytes())]
            }
        };
        *current.lock().unwrap() = input.clone();
        let t0 = Instant::now();
        started_ms.store(epoch.elapsed().as_millis() as u64, Ordering::Relaxed);
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            let text = || String::from_utf8_lossy(&input[0].1).into_owned();
            match target {
                Target::Loader => loader_outcome(&input),
                Target::Config => config_outcome(&text()),
                Target::SampleCsv => sample_csv_outcome(&text(), &small),
                Target::ReferenceCsv => reference_csv_outcome(&text(), &small),
            }
        }));
        started_ms.store(u64::MAX, Ordering::Relaxed);
        report.slowest = report.slowest.max(t0.elapsed());
        report.inputs += 1;
        let problem = match outcome {
            Ok(Outcome::Accepted) => {
                report.accepted += 1;
                None
            }
            Ok(Outcome::Rejected) => {
                report.rejected += 1;
                None
            }
            Ok(Outcome::Problem(p)) => Some(p),
            Err(_) => Some(format!("panic: {}", last_panic.lock().unwrap_or_else(|p| p.into_inner()))),
        };
        if let Some(p) = problem {
            report.failure_count += 1;
            if report.failures.len() < 10 {
                report.failures.push((p, input));
            }
        }
    }
    report.elapsed = start.elapsed();
    done.store(true, Ordering::Relaxed);
    let _ = watchdog.join();
    std::panic::set_hook(previous_hook);
    report
}

/// The first loader seed, baked when the target did not need them all.
fn loader_seeds_first(seeds: &[(Vec<u8>, Vec<u8>)]) -> (Vec<u8>, Vec<u8>) {
    match seeds.first() {
        Some(s) => s.clone(),
        None => loader_seeds().swap_remove(0),
    }
}

impl Report {
    /// One line: inputs, accepted, rejected, failures, time.
    pub fn summary(&self, target: Target) -> String {
        format!(
            "{}: {} inputs ({} accepted, {} rejected with an error naming the file or line), {} failures, slowest input {:.1} ms, {:.1} s in all ({:.0} inputs/s)",
            target.name(),
            self.inputs,
            self.accepted,
            self.rejected,
            self.failure_count,
            self.slowest.as_secs_f64() * 1e3,
            self.elapsed.as_secs_f64(),
            self.inputs as f64 / self.elapsed.as_secs_f64().max(1e-9)
        )
    }
}

