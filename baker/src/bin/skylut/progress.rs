//! Progress on stderr (indicatif) for the long steps: reference answers, the eval's
//! configurations, bakes. Nothing is drawn when stderr is not a terminal (indicatif's stderr
//! target checks) or with `--quiet`; a spinner made with [`Progress::after_a_second`] appears
//! only once its step has taken a second.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

static QUIET: AtomicBool = AtomicBool::new(false);

/// `--quiet`: no progress at all.
pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

fn target() -> ProgressDrawTarget {
    if QUIET.load(Ordering::Relaxed) {
        ProgressDrawTarget::hidden()
    } else {
        ProgressDrawTarget::stderr()
    }
}

/// One progress display; cleared when finished or dropped.
pub struct Progress(ProgressBar);

impl Progress {
    /// A bar of `len` steps with counts, elapsed time and the time left.
    pub fn bar(len: u64, what: &str) -> Progress {
        let bar = ProgressBar::with_draw_target(Some(len), target());
        bar.set_style(
            ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len}, {elapsed} elapsed, {eta} left")
                .expect("valid template")
                .progress_chars("=> "),
        );
        bar.set_message(what.to_string());
        bar.enable_steady_tick(Duration::from_millis(200));
        Progress(bar)
    }

    /// A spinner with the elapsed time, for a step whose length is not known.
    /// A spinner that stays hidden for the first second (short steps show nothing).
    pub fn after_a_second(what: &str) -> Progress {
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
        bar.set_style(ProgressStyle::with_template("{spinner} {msg} ({elapsed})").expect("valid template"));
        bar.set_message(what.to_string());
        let shown = bar.clone();
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_secs(1));
            if !shown.is_finished() {
                shown.set_draw_target(target());
                shown.enable_steady_tick(Duration::from_millis(120));
            }
        });
        Progress(bar)
    }

    pub fn inc(&self, steps: u64) {
        self.0.inc(steps);
    }

    pub fn set_message(&self, what: &str) {
        self.0.set_message(what.to_string());
    }

    /// Prints a line on stderr above the bar (or plainly when the bar is not drawn).
    pub fn note(&self, line: &str) {
        if self.0.is_hidden() {
            eprintln!("{line}");
        } else {
            self.0.println(line);
        }
    }

    pub fn finish(&self) {
        self.0.finish_and_clear();
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if !self.0.is_finished() {
            self.0.finish_and_clear();
        }
    }
}
