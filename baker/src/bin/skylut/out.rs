//! Standard output that ends quietly when its reader goes away.
//!
//! Rust ignores SIGPIPE, so a write to a pipe whose reader has closed (`skylut info DIR | head
//! -1`) fails with `BrokenPipe`, and `println!` turns that into a panic. Every command writes its
//! stdout through [`outln!`] instead: after a broken pipe the rest of the output is dropped and
//! the command goes on (a bake still writes its tables) and ends with success, as Unix tools do.
//! Any other write error (a full disk behind a redirect) is kept and reported by [`finish`].

use std::fmt;
use std::io::{ErrorKind, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// Set once stdout cannot take more: its reader closed it, or a write failed.
static CLOSED: AtomicBool = AtomicBool::new(false);
/// The first write error other than a broken pipe.
static FAILURE: Mutex<Option<String>> = Mutex::new(None);

fn settle(result: std::io::Result<()>) {
    if let Err(e) = result {
        CLOSED.store(true, Ordering::Relaxed);
        if e.kind() != ErrorKind::BrokenPipe {
            let mut failure = FAILURE.lock().unwrap_or_else(|p| p.into_inner());
            failure.get_or_insert_with(|| format!("writing to standard output: {e}"));
        }
    }
}

/// Writes `args` to stdout unless it is already closed.
pub fn write(args: fmt::Arguments) {
    if CLOSED.load(Ordering::Relaxed) {
        return;
    }
    settle(std::io::stdout().lock().write_fmt(args));
}

/// Flushes stdout; the first write error that was not a broken pipe, if any.
pub fn finish() -> Result<(), String> {
    if !CLOSED.load(Ordering::Relaxed) {
        settle(std::io::stdout().lock().flush());
    }
    match FAILURE.lock().unwrap_or_else(|p| p.into_inner()).take() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// `println!` through [`write`]: quiet on a closed pipe.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::out::write(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `print!` through [`write`].
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::out::write(format_args!($($arg)*))
    };
}

