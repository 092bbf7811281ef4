//! Helpers of the lab's CLI tests: the binary, one-line errors, tiny datasets.
#![allow(dead_code, unused_imports)]

use std::process::Command;
pub use svin_testkit::cli::run_err;
pub use svin_worlds::test_sets::tiny_gridworld;

/// The `svin-lab` binary of this build.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_svin-lab"))
}
