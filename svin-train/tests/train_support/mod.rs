//! Helpers of the trainer's CLI tests: the binary, one-line errors, tiny datasets.
#![allow(dead_code)]

use std::process::Command;
pub use svin_worlds::test_sets::tiny_gridworld;

/// The `svin-train` binary of this build.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_svin-train"))
}

/// Runs a command that must fail with one error line naming `needle`.
pub fn run_err(c: &mut Command, needle: &str) {
    let o = c.output().unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "not one line: {err}");
    assert!(err.contains(needle), "{err:?} does not name {needle:?}");
}
