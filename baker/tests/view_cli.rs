//! `skylut view` in a real window: under Xvfb (an X server without a screen) on whatever
//! Vulkan driver wgpu finds (lavapipe on CI), scripted with `--frames N --exit --screenshot`.
//! Checks a clean exit, a plausible sky in the screenshot (blue zenith by day, a redder horizon
//! towards a setting sun) and the hot reload of `--config`. Without Xvfb the tests print
//! `skipping`, except with `CI=true`, where they fail (`.ci/run` installs xvfb).
#![cfg(feature = "viewer")]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

/// A private X server on a free display, stopped when dropped.
struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    fn start() -> Option<Xvfb> {
        let spawned = Command::new("Xvfb")
            .args(["-displayfd", "1", "-screen", "0", "1024x768x24", "-nolisten", "tcp"])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn();
        let mut child = match spawned {
            Ok(child) => child,
            Err(e) if std::env::var("CI").as_deref() == Ok("true") => panic!("CI=true but Xvfb cannot be run: {e}"),
            Err(e) => {
                eprintln!("skipping: cannot run Xvfb ({e})");
                return None;
            }
        };
        // Xvfb writes the display number it took once it accepts connections.
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
        let display = format!(":{}", line.trim());
        assert!(line.trim().parse::<u32>().is_ok(), "Xvfb gave no display number: {line:?}");
        Some(Xvfb { child, display })
    }

    fn view(&self, args: &[&str]) -> Command {
        let mut c = Command::new(env!("CARGO_BIN_EXE_skylut"));
        let runtime = std::env::temp_dir().join("skylut-xdg-runtime");
        let _ = std::fs::create_dir_all(&runtime);
        c.arg("view").args(args).env("DISPLAY", &self.display).env("XDG_RUNTIME_DIR", &runtime).env_remove("WAYLAND_DISPLAY");
        c
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skylut-view-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// Mean HDR colour of the screenshot's rows `rows` (fractions of the height, 0 = top).
fn mean_rgb(exr: &Path, rows: std::ops::Range<f64>) -> [f64; 3] {
    let image = skylut::exr_io::read_table(exr).expect("the screenshot's EXR reads back");
    let (w, h) = (image.width, image.height);
    let (y0, y1) = ((rows.start * h as f64) as usize, ((rows.end * h as f64) as usize).max(1));
    std::array::from_fn(|c| {
        let channel = image.channel(["R", "G", "B"][c]).expect("R, G, B channels");
        let values: Vec<f64> = (y0..y1).flat_map(|y| (0..w).map(move |x| y * w + x)).map(|i| channel[i] as f64).collect();
        values.iter().sum::<f64>() / values.len() as f64
    })
}

fn assert_clean_exit(o: &Output) {
    assert!(o.status.success(), "skylut view failed: {}", text(o));
    let all = text(o);
    assert!(all.contains("ready") && all.contains("frames, last frame"), "{all}");
    assert!(!all.contains("panicked") && !all.contains("error"), "{all}");
}

#[test]
fn scripted_screenshots_show_a_plausible_sky() {
    let Some(x) = Xvfb::start() else { return };
    let dir = temp("shots");
    // Looking up by day: the sky is blue.
    let day = dir.join("day.png");
    let o = x
        .view(&["--size", "320x180", "--sun-zenith", "40", "--look-elevation", "70", "--frames", "3", "--exit", "--screenshot", day.to_str().unwrap()])
        .output()
        .unwrap();
    assert_clean_exit(&o);
    let png = std::fs::read(&day).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
    let [r, g, b] = mean_rgb(&day.with_extension("exr"), 0.0..0.3);
    // Rayleigh scattering goes as λ⁻⁴: by day the zenith's blue (440 nm) radiance is well above
    // its red (680 nm), ~3× on the reference; 1.5× leaves room for any exposure or Mie haze.
    assert!(b > 1.5 * r && b > g && r > 0.0, "zenith is not blue: {r} {g} {b}");
    // Tone mapped 1 − e^(−x): neither black nor white at the default exposure (10).
    let brightness = 1.0 - (-(r + g + b) / 3.0).exp();
    assert!((0.1..0.95).contains(&brightness), "implausible brightness {brightness}");

    // Towards a sun on the horizon: the low sky is redder than the high sky.
    let dusk = dir.join("dusk.png");
    let o = x
        .view(&[
            "--size", "320x180", "--sun-zenith", "89", "--sun-azimuth", "270", "--look-azimuth", "270", "--look-elevation", "20",
            "--fov", "50", "--frames", "2", "--exit", "--screenshot", dusk.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_clean_exit(&o);
    let exr = dusk.with_extension("exr");
    let (high, low) = (mean_rgb(&exr, 0.0..0.2), mean_rgb(&exr, 0.85..1.0));
    assert!(low[0] / low[2] > high[0] / high[2], "horizon not redder than the sky above: low {low:?} high {high:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_changed_config_is_baked_and_swapped_in() {
    let Some(x) = Xvfb::start() else { return };
    let dir = temp("reload");
    std::fs::create_dir_all(&dir).unwrap();
    let config = dir.join("sky.toml");
    let earth = skylut::Atmosphere::earth();
    std::fs::write(&config, earth.to_toml_string()).unwrap();
    let shot = dir.join("after.png");
    let mut child = x
        .view(&[
            "--config", config.to_str().unwrap(), "--sizes", "nu=4,mu_s=16,mu=32,r=8,od_mu=64,od_r=16", "--size", "320x180",
            "--sun-zenith", "40", "--look-elevation", "70", "--frames", "3", "--exit", "--screenshot", shot.to_str().unwrap(),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut seen = String::new();
    while !seen.contains("ready") {
        let mut line = String::new();
        assert!(stdout.read_line(&mut line).unwrap() > 0, "the viewer ended before its first frame: {seen}");
        seen += &line;
    }
    // Red light scattered most: the same sky with Rayleigh's red and blue swapped.
    let mut red = earth.clone();
    red.rayleigh_scattering.swap(0, 2);
    std::fs::write(&config, red.to_toml_string()).unwrap();
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut stdout, &mut rest).unwrap();
    let o = child.wait_with_output().unwrap();
    let o = Output { stdout: (seen + &rest).into_bytes(), ..o };
    assert_clean_exit(&o);
    assert!(text(&o).contains("reloaded") && text(&o).contains("baked on the GPU"), "{}", text(&o));
    let [r, _, b] = mean_rgb(&shot.with_extension("exr"), 0.0..0.3);
    assert!(r > b, "the screenshot after the reload still shows the old (blue) sky: r {r} b {b}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_arguments_are_named() {
    let bin = env!("CARGO_BIN_EXE_skylut");
    for (args, needle) in [
        (&["--size", "0x10"][..], "--size"),
        (&["--sun-zenith", "200"][..], "--sun-zenith 200"),
        (&["--fov", "0"][..], "--fov 0"),
        (&["--frames", "0", "--exit"][..], "--frames 0"),
        (&["--luts", "/nonexistent/skylut"][..], "/nonexistent/skylut"),
        (&["--sizes", "nu=2"][..], "--sizes"),
    ] {
        let o = Command::new(bin).arg("view").args(args).env_remove("DISPLAY").output().unwrap();
        assert!(!o.status.success() && text(&o).contains(needle), "{args:?}: {}", text(&o));
    }
    // Without a display: a clear error, not a panic.
    let o = Command::new(bin).args(["view", "--frames", "1", "--exit"]).env_remove("DISPLAY").env_remove("WAYLAND_DISPLAY").output().unwrap();
    assert!(!o.status.success() && text(&o).contains("DISPLAY") && !text(&o).contains("panicked"), "{}", text(&o));
}
