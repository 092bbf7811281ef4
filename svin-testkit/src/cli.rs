//! Command-line tests: how a binary of the workspace must refuse bad input.

use std::process::Command;

/// Runs `c`, which must fail with exactly one line on stderr that names `needle` (the
/// file, flag or problem): the error rule of every command-line tool of the workspace.
pub fn run_err(c: &mut Command, needle: &str) {
    let o = c.output().unwrap();
    assert!(!o.status.success(), "{c:?} succeeded");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "not one line: {err}");
    assert!(err.contains(needle), "{err:?} does not name {needle:?}");
}
