//! Progress is drawn on a terminal only: not when stderr is a pipe or a file, not with
//! `--quiet`. A terminal is given by util-linux's `script`, which runs the command in a pty.

use std::path::Path;
use std::process::Command;

fn luts() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../runtime/luts/earth").to_str().unwrap().to_string()
}

/// Reference answers for 16 queries: about a second of work, with a progress bar.
fn verify_args(quiet: bool) -> String {
    let bin = env!("CARGO_BIN_EXE_skylut");
    format!("'{bin}' verify '{}' --queries 16 --target day=100%{}", luts(), if quiet { " --quiet" } else { "" })
}

/// What a terminal shows while `command` runs in a pty (stdout and stderr together).
fn on_a_terminal(command: &str) -> Option<String> {
    let out = Command::new("script").args(["-qec", command, "/dev/null"]).output().ok()?;
    assert!(out.status.success(), "{command}: {}", String::from_utf8_lossy(&out.stderr));
    Some(String::from_utf8_lossy(&out.stdout).into_owned())
}

#[test]
fn progress_shows_on_a_terminal_only() {
    let Some(shown) = on_a_terminal(&verify_args(false)) else {
        assert_ne!(std::env::var("CI").as_deref(), Ok("true"), "CI=true but `script` (util-linux) cannot be run");
        eprintln!("skipping: no `script` to give a terminal");
        return;
    };
    assert!(shown.contains("reference answers [") && shown.contains("left"), "no progress bar on a terminal:\n{shown}");
    let quiet = on_a_terminal(&verify_args(true)).unwrap();
    assert!(!quiet.contains("reference answers [") && quiet.contains("targets met"), "--quiet still draws:\n{quiet}");

    let piped = Command::new("bash").arg("-c").arg(verify_args(false)).output().unwrap();
    let stderr = String::from_utf8_lossy(&piped.stderr);
    assert!(piped.status.success() && stderr.is_empty(), "progress drawn into a pipe: {stderr:?}");
}
