//! Host replanning simulator and parity checker (see README).
//!
//! `firmware-sim check` compares svin-core on this host with every golden
//! file (`weights/` or `--data DIR`); `firmware-sim qemu` builds the Cortex-M4F
//! firmware, runs it under QEMU and compares its digests with the host; `firmware-sim rt`
//! runs the real-time app (control task beside the planner) under QEMU. With no
//! subcommand (or `sim`) it runs the replanning simulator ([`firmware_sim::sim`]).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cmd;

use cmd::{check, qemu, rt};

#[derive(Parser)]
#[command(version, about = "Rover SVIN replanning simulator and parity checker")]
#[command(args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Simulator options (the default command).
    #[command(flatten)]
    sim: firmware_sim::sim::Args,
}

#[derive(Subcommand)]
enum Command {
    /// The replanning simulator (also the default when no subcommand is given).
    Sim(firmware_sim::sim::Args),
    /// Host parity check: svin-core (both backends) against every golden file.
    Check(check::Args),
    /// Build the Cortex-M4F firmware, run it under QEMU mps2-an386, compare.
    Qemu(qemu::Args),
    /// Build the RTIC app (1 kHz control task beside the planner), run it under QEMU,
    /// print `rt: N replans, control deadlines missed D of M, ...`.
    Rt(rt::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Check(args)) => check::run(args),
        Some(Command::Qemu(args)) => qemu::run(args),
        Some(Command::Rt(args)) => rt::run(args),
        Some(Command::Sim(args)) => firmware_sim::sim::run(args),
        None => firmware_sim::sim::run(cli.sim),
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
