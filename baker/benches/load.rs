//! (e) Loading a baked set, and what the pixel-data checksum (`skylut.data_sha256`, checked on
//! load) costs: the default Earth set as committed (written before the checksum, so loaded
//! unchecked) against the same tables re-saved with their checksums, side by side, plus the
//! checksum alone over both tables.

mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use skylut::exr_io::{data_checksum, read_table};
use skylut::format::{DATA_CHECKSUM_ATTRIBUTE, INSCATTER_FILE, OPTICAL_DEPTH_FILE};
use std::hint::black_box;
use std::path::Path;

fn bench_load(c: &mut Criterion) {
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("../runtime/luts/earth");
    let luts = skylut::load_luts(&committed).unwrap();
    let checked = std::env::temp_dir().join(format!("skylut-bench-load-{}", std::process::id()));
    skylut::save_luts(&checked, &luts).unwrap();
    let unchecked = std::env::temp_dir().join(format!("skylut-bench-load-unchecked-{}", std::process::id()));
    std::fs::create_dir_all(&unchecked).unwrap();
    for file in [OPTICAL_DEPTH_FILE, INSCATTER_FILE] {
        let mut image = read_table(&checked.join(file)).unwrap();
        image.attributes.retain(|(k, _)| k != DATA_CHECKSUM_ATTRIBUTE && k != skylut::format::SET_ATTRIBUTE);
        skylut::exr_io::write_table_atomic(&unchecked.join(file), &image).unwrap();
    }
    let images = [read_table(&checked.join(OPTICAL_DEPTH_FILE)).unwrap(), read_table(&checked.join(INSCATTER_FILE)).unwrap()];
    let mut group = c.benchmark_group("load_default_set");
    group.bench_function("without_checksum", |b| b.iter(|| skylut::load_luts(black_box(&unchecked)).unwrap()));
    group.bench_function("with_checksum", |b| b.iter(|| skylut::load_luts(black_box(&checked)).unwrap()));
    group.bench_function("checksum_only", |b| b.iter(|| images.iter().map(|i| data_checksum(black_box(i)).len()).sum::<usize>()));
    group.finish();
    let _ = std::fs::remove_dir_all(&checked);
    let _ = std::fs::remove_dir_all(&unchecked);
}

criterion_group! { name = benches; config = common::quick(); targets = bench_load }
criterion_main!(benches);
