//! A baked set is replaced as a whole: `skylut bake` killed with SIGKILL at any moment while it
//! re-bakes into a directory holding a different set leaves either the old complete set or the
//! new one, never a mix.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

// Two sets that differ in atmosphere and in sizes, so a mix of their files is a mix of
// everything; small enough that one bake takes a fraction of a second.
const OLD: (&str, &str) = ("paper", "od_mu=16,od_r=8,nu=2,mu_s=8,mu=16,r=4");
const NEW: (&str, &str) = ("earth", "od_mu=32,od_r=16,nu=4,mu_s=16,mu=32,r=8");
const SAMPLES: &str = "optical_depth=32,view=8,sun=8";

/// Small multiple-scattering tables (the set holds four files, replaced as one).
const SMALL_MULTIPLE: &str = "nu=2,mu_s=4,mu=8,r=4,irradiance_mu_s=8,irradiance_r=4,directions=4";

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skylut-atomic-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn bake_command(set: (&str, &str), dir: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_skylut"));
    c.args(["bake", "--preset", set.0, "--backend", "cpu", "--sizes", set.1, "--samples", SAMPLES, "--orders", "2", "--multiple-sizes", SMALL_MULTIPLE, "--out"])
        .arg(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    c
}

/// xorshift64: the kill moments, reproducible from the seed printed by the test.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n.max(1)
    }
}

/// Whether `dir` holds an entry that a save in progress creates (its hidden temporary files).
fn save_started(dir: &Path) -> bool {
    std::fs::read_dir(dir).map_or(false, |entries| entries.flatten().any(|e| e.file_name().to_string_lossy().starts_with('.')))
}

#[test]
fn sigkill_during_a_rebake_leaves_a_complete_set() {
    let reference = temp("reference");
    let sets: Vec<skylut::Luts> = [OLD, NEW]
        .iter()
        .enumerate()
        .map(|(i, set)| {
            let d = reference.join(i.to_string());
            assert!(bake_command(*set, &d).status().unwrap().success());
            skylut::load_luts(&d).unwrap()
        })
        .collect();
    let dir = temp("target");
    assert!(bake_command(OLD, &dir).status().unwrap().success());
    let start = Instant::now();
    assert!(bake_command(NEW, &temp("timing")).status().unwrap().success());
    let bake_time = start.elapsed();

    let seed = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_nanos() as u64 | 1;
    println!("seed {seed}, one bake {:.0} ms", bake_time.as_secs_f64() * 1e3);
    let mut rng = Rng(seed);
    let mut current = 0; // index into `sets` of what `dir` holds
    let (mut killed, mut killed_while_saving, mut completed, mut left_journal) = (0, 0, 0, 0);
    for run in 0..80 {
        let target = 1 - current;
        let mut child = bake_command([OLD, NEW][target], &dir).spawn().unwrap();
        let spawned = Instant::now();
        if run % 2 == 0 {
            // A uniformly random moment of the whole run (start-up, bake, save, exit).
            let at = Duration::from_micros(rng.below(bake_time.as_micros() as u64 * 13 / 10));
            while spawned.elapsed() < at {
                std::thread::sleep(Duration::from_micros(200));
            }
        } else {
            // A random moment of the save, which starts when its temporary files appear.
            while !save_started(&dir) && spawned.elapsed() < bake_time * 4 && child.try_wait().unwrap().is_none() {}
            let at = Instant::now() + Duration::from_micros(rng.below(3000));
            while Instant::now() < at {}
        }
        let was_running = child.try_wait().unwrap().is_none();
        child.kill().unwrap(); // SIGKILL
        let status = child.wait().unwrap();
        if was_running {
            killed += 1;
            killed_while_saving += (run % 2 == 1) as u32;
        } else {
            assert!(status.success(), "run {run}: the bake failed on its own");
            completed += 1;
        }

        left_journal += dir.join(skylut::format::PENDING_FILE).exists() as u32;
        let info = Command::new(env!("CARGO_BIN_EXE_skylut")).arg("info").arg(&dir).output().unwrap();
        assert!(info.status.success(), "run {run} (seed {seed}): skylut info fails: {}", String::from_utf8_lossy(&info.stderr));
        let loaded = skylut::load_luts(&dir).unwrap();
        let holds = sets.iter().position(|s| *s == loaded);
        let holds = holds.unwrap_or_else(|| panic!("run {run} (seed {seed}): the directory holds neither complete set"));
        assert!(holds == current || holds == target);
        let hash = loaded.atmosphere().config_hash();
        assert!(String::from_utf8_lossy(&info.stdout).contains(&hash), "run {run}: info names another set than load_luts");
        current = holds;
    }
    println!(
        "{killed} bakes killed ({killed_while_saving} of them after the save began, {left_journal} after its commit point), {completed} finished first"
    );
    assert!(killed >= 50, "only {killed} of the runs were killed while baking; the test did not test");
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&reference);
}

mod journal_and_checksums {
    use skylut::exr_io::{read_table, write_table_atomic};
    use skylut::format::{DATA_CHECKSUM_ATTRIBUTE, INSCATTER_FILE, OPTICAL_DEPTH_FILE, PENDING_FILE, SET_ATTRIBUTE};
    use skylut::{load_luts, save_luts, Atmosphere, LutSizes, Luts, Precision};
    use skylut_baker::{bake_cpu, BakeOptions, Samples};
    use std::path::{Path, PathBuf};

    fn small(samples: u32) -> BakeOptions {
        BakeOptions {
            sizes: LutSizes { optical_depth_mu: 16, optical_depth_r: 8, inscatter_nu: 2, inscatter_mu_s: 4, inscatter_mu: 8, inscatter_r: 4 },
            precision: Precision::Half,
            samples: Samples { optical_depth: 32, view: samples, sun: 8 },
            ..BakeOptions::default()
        }
    }

    fn saved(name: &str, luts: &Luts) -> PathBuf {
        let dir = super::temp(name);
        save_luts(&dir, luts).unwrap();
        dir
    }

    fn error_of(dir: &Path) -> String {
        load_luts(dir).expect_err("must not load").to_string()
    }

    #[test]
    fn a_flipped_value_that_still_decodes_is_caught_by_the_checksum() {
        let (luts, _) = bake_cpu(&Atmosphere::earth(), &small(8));
        for file in [OPTICAL_DEPTH_FILE, INSCATTER_FILE] {
            let dir = saved(&format!("flip-{file}"), &luts);
            let path = dir.join(file);
            let mut image = read_table(&path).unwrap();
            assert!(image.attribute(DATA_CHECKSUM_ATTRIBUTE).is_some_and(|c| c.len() == 64));
            // A finite, positive, plausible value: only the checksum can tell.
            let sample = &mut image.channels[0].samples[3];
            *sample = (*sample * 1.5).max(1e-3);
            write_table_atomic(&path, &image).unwrap(); // keeps the header, old checksum
            let e = error_of(&dir);
            assert!(e.contains(file) && e.contains("checksum") && e.contains("corrupt"), "{e}");
        }
    }

    #[test]
    fn tables_of_two_bakes_with_equal_configs_and_sizes_are_refused() {
        // Equal atmosphere and sizes, other sample counts: only the set attribute differs.
        let a = saved("set-a", &bake_cpu(&Atmosphere::earth(), &small(8)).0);
        let b = saved("set-b", &bake_cpu(&Atmosphere::earth(), &small(16)).0);
        std::fs::copy(b.join(INSCATTER_FILE), a.join(INSCATTER_FILE)).unwrap();
        let e = error_of(&a);
        assert!(e.contains("different bakes") && e.contains(SET_ATTRIBUTE), "{e}");
    }

    #[test]
    fn tables_without_checksum_or_set_still_load() {
        // Files written before the checksum and the set attribute existed (format version 1).
        let (luts, _) = bake_cpu(&Atmosphere::earth(), &small(8));
        let dir = saved("old", &luts);
        for file in [OPTICAL_DEPTH_FILE, INSCATTER_FILE] {
            let mut image = read_table(&dir.join(file)).unwrap();
            image.attributes.retain(|(k, _)| k != DATA_CHECKSUM_ATTRIBUTE && k != SET_ATTRIBUTE);
            write_table_atomic(&dir.join(file), &image).unwrap();
        }
        assert_eq!(load_luts(&dir).unwrap(), luts);
    }

    #[test]
    fn a_journal_left_by_a_killed_save_names_the_new_set_until_the_next_save() {
        let old = bake_cpu(&Atmosphere::paper(), &small(8)).0;
        let new = bake_cpu(&Atmosphere::earth(), &small(8)).0;
        let newer = bake_cpu(&Atmosphere::earth(), &small(16)).0;
        let dir = saved("journal", &old);
        let staged = saved("journal-staged", &new);
        // The state of a save killed after its commit point, before its renames.
        std::fs::copy(staged.join(OPTICAL_DEPTH_FILE), dir.join(".optical_depth.exr.pending-1-0")).unwrap();
        std::fs::copy(staged.join(INSCATTER_FILE), dir.join(".inscatter.exr.pending-1-0")).unwrap();
        let journal = "skylut pending set 1\n.optical_depth.exr.pending-1-0 optical_depth.exr\n.inscatter.exr.pending-1-0 inscatter.exr\n";
        std::fs::write(dir.join(PENDING_FILE), journal).unwrap();
        assert_eq!(load_luts(&dir).unwrap(), new);
        // Killed after the first rename.
        std::fs::rename(dir.join(".optical_depth.exr.pending-1-0"), dir.join(OPTICAL_DEPTH_FILE)).unwrap();
        assert_eq!(load_luts(&dir).unwrap(), new);
        // The next save completes the old one, then replaces it, and leaves no hidden file.
        save_luts(&dir, &newer).unwrap();
        assert_eq!(load_luts(&dir).unwrap(), newer);
        let names: Vec<String> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
    }

    #[test]
    fn concurrent_saves_into_one_directory_leave_one_complete_set() {
        let sets: Vec<Luts> = (0..4).map(|k| bake_cpu(&Atmosphere::earth(), &small(6 + 2 * k)).0).collect();
        let dir = super::temp("concurrent");
        std::thread::scope(|scope| {
            for luts in &sets {
                let dir = &dir;
                scope.spawn(move || {
                    for _ in 0..5 {
                        save_luts(dir, luts).expect("a save beside others succeeds");
                    }
                });
            }
        });
        let loaded = load_luts(&dir).unwrap();
        assert!(sets.contains(&loaded), "the directory holds none of the saved sets");
    }

    #[test]
    fn a_damaged_journal_is_an_error_naming_it() {
        let dir = saved("bad-journal", &bake_cpu(&Atmosphere::earth(), &small(8)).0);
        for (text, needle) in [
            ("garbage", "first line"),
            ("skylut pending set 1\n../../etc/passwd optical_depth.exr\n", "not a hidden file"),
            ("skylut pending set 1\n.x plan.toml\n", "unknown table file"),
            ("skylut pending set 1\nno-space-here\n", "TEMPORARY FINAL"),
        ] {
            std::fs::write(dir.join(PENDING_FILE), text).unwrap();
            let e = error_of(&dir);
            assert!(e.contains(PENDING_FILE) && e.contains(needle), "{text:?}: {e}");
        }
    }
}
