//! Mutation fuzzing of every parser of outside input (`skylut_baker::study::fuzz`): the table
//! loader, the atmosphere TOML, the query CSV of `skylut sample`, the reference CSV of `skylut
//! verify`. The smoke run (10⁴ inputs per target) runs with the suite; the long run is
//! `SKYLUT_FUZZ_INPUTS=1000000 cargo test --release -p skylut-baker --test fuzz -- --ignored
//! --nocapture` (README states its last result). `SKYLUT_FUZZ_SEED` picks another seed.
//!
//! Allocation is bounded: this binary's allocator refuses any single request over 1 GiB, which
//! aborts the run ("memory allocation of N bytes failed") — a header claiming a huge image must
//! be refused before anything is allocated for it. The largest request seen is reported.

use skylut_baker::study::fuzz::{fuzz, Target};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Largest single allocation the fuzzed code may make.
const ALLOCATION_LIMIT: usize = 1 << 30;

struct Capped;
static LARGEST: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Capped {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if layout.size() > ALLOCATION_LIMIT {
            return std::ptr::null_mut();
        }
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > ALLOCATION_LIMIT {
            return std::ptr::null_mut();
        }
        LARGEST.fetch_max(new_size, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Capped = Capped;

fn seed() -> u64 {
    std::env::var("SKYLUT_FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(0x5eed_f022)
}

fn run(target: Target, inputs: u64) {
    let report = fuzz(target, inputs, seed());
    println!("{} (seed {}), largest allocation so far {:.1} MB", report.summary(target), seed(), LARGEST.load(Ordering::Relaxed) as f64 / 1e6);
    for (problem, files) in &report.failures {
        let dir = std::env::temp_dir().join(format!("skylut-fuzz-failure-{}", target.name()));
        let _ = std::fs::create_dir_all(&dir);
        for (name, bytes) in files {
            let _ = std::fs::write(dir.join(name), bytes);
        }
        println!("  {problem} (input in {})", dir.display());
    }
    assert_eq!(report.failure_count, 0, "{}", report.summary(target));
    // Both outcomes must occur, or the mutations do not reach the parser's checks.
    assert!(report.accepted > 0 && report.rejected > 0, "{}", report.summary(target));
}

#[test]
fn smoke_loader() {
    run(Target::Loader, 10_000);
}

#[test]
fn smoke_config() {
    run(Target::Config, 10_000);
}

#[test]
fn smoke_sample_csv() {
    run(Target::SampleCsv, 10_000);
}

#[test]
fn smoke_reference_csv() {
    run(Target::ReferenceCsv, 10_000);
}

#[test]
#[ignore = "long: run on demand with SKYLUT_FUZZ_INPUTS"]
fn long_run() {
    let inputs = std::env::var("SKYLUT_FUZZ_INPUTS").ok().and_then(|s| s.parse().ok()).unwrap_or(1_000_000);
    for target in Target::ALL {
        run(target, inputs);
    }
}
