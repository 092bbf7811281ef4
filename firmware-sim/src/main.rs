//! Host replanning simulator and parity checker (see README).
//!
//! With no subcommand (or `sim`), runs the replanning simulator ([`firmware_sim::sim`]).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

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
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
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
