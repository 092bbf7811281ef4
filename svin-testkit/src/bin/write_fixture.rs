//! Writes the self-made fixture (models and host-computed golden files) to a folder:
//! `<DIR>/<model>.svin` and `<DIR>/golden/<model>.golden`.
//!
//! `cargo run --release -p svin-testkit --bin write-fixture -- --out DIR`
//! (`scripts/test-all.sh` writes it with x86-64 and checks it on big-endian PowerPC and on
//! the Cortex-M4F firmware).

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut args = std::env::args_os().skip(1);
    let out = match (args.next(), args.next(), args.next()) {
        (Some(flag), Some(dir), None) if flag == "--out" => PathBuf::from(dir),
        _ => {
            eprintln!("usage: write-fixture --out DIR");
            return ExitCode::FAILURE;
        }
    };
    match svin_testkit::fixture::write_dir(&out) {
        Ok(()) => {
            eprintln!("fixture written to {}", out.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("write-fixture: {}: {e}", out.display());
            ExitCode::FAILURE
        }
    }
}
