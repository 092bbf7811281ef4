//! Host replanning simulator and parity checker (see README).
//!
//! `firmware-sim check` compares svin-core on this host with every golden
//! file; `firmware-sim qemu` builds the Cortex-M4F firmware, runs it under
//! QEMU and compares its digests with the host; `firmware-sim fixture` writes
//! the self-made fixture used until shipped golden files exist.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod check;
#[path = "../../tests/common/mod.rs"]
mod common;
mod data;
mod qemu;

#[derive(Parser)]
#[command(version, about = "Rover SVIN replanning simulator and parity checker")]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Host parity check: svin-core (both backends) against every golden file.
    Check(check::Args),
    /// Build the Cortex-M4F firmware, run it under QEMU mps2-an386, compare.
    Qemu(qemu::Args),
    /// Write the self-made fixture models and golden files to a folder.
    Fixture(data::FixtureArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Check(args)) => check::run(args),
        Some(Command::Qemu(args)) => qemu::run(args),
        Some(Command::Fixture(args)) => data::write_fixture(args),
        None => {
            eprintln!(
                "firmware-sim: the replanning simulator is not implemented yet; see `--help`"
            );
            Ok(false)
        }
    };
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("firmware-sim: {e:#}");
            ExitCode::FAILURE
        }
    }
}
