use clap::{Parser, Subcommand};
use svin_lab::cli;

/// Research tools of Rover SVIN: ceilings of a terrain dataset and of real drives, on-policy demonstrations,
/// how a reward net uses its ReLUs, datasets' input statistics, and the figures of failed rollouts and of the
/// accuracy-rollout frontier.
#[derive(Parser)]
#[command(name = "svin-lab", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Ceilings of a terrain dataset: the planner on the true cost, on the cost the terrain
    /// net regresses from the visible layers with the true cost as supervision, and on the
    /// generator's cost formula fed with only the visible layers; with --mix-model, also a
    /// trained model's reward plus lambda times the regressed cost.
    Ceiling(cli::ceiling::Args),
    /// Add on-policy demonstrations (one DAgger round): the expert's paths from the
    /// states where a trained model's greedy rollouts on the training demos went wrong.
    Augment(cli::augment::Args),
    /// How a float model's reward net uses its ReLUs on a dataset's maps: the share of
    /// cells each channel is active on, and the reward's spread.
    Inspect(cli::inspect::Args),
    /// Failed held-out greedy rollouts of a model, one column each: map with the true
    /// impassable cells, reward and value, with paths and the failure cell.
    ///
    /// Example: svin-lab failures --model weights/terrain-vin.svin --dataset terrain.svds
    /// --kind impassable:4 --kind blocked:2 --out failures.png
    Failures(cli::failures::Args),
    /// Input statistics of datasets' maps side by side (image histogram, slope,
    /// roughness, relief, slope under the demos): synthetic terrain against real tiles.
    ///
    /// Example: svin-lab stats --dataset terrain.svds --dataset drives.svds
    Stats(cli::stats::Args),
    /// The accuracy-rollout frontier of `ceiling --json --mix-model` outputs.
    Frontier(cli::frontier::Args),
    /// What bounds planners on real drives: the drives' ties under a uniform and the
    /// slope cost, the exact planner with lowest-index and bearing tie-breaks, the best
    /// DTM-slope cost fitted on the drives (an upper bound), and learned planners read
    /// out with the bearing tie-break at an eps chosen on synthetic tiles.
    ///
    /// Example: svin-lab drives-ceiling --drives drives.svds --synthetic terrain500.svds
    /// --model weights/terrain-svin.svin --model weights/terrain-vin.svin
    DrivesCeiling(cli::drives_ceiling::Args),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Ceiling(a) => cli::ceiling::run(a),
        Command::Augment(a) => cli::augment::run(a),
        Command::Inspect(a) => cli::inspect::run(a),
        Command::Failures(a) => cli::failures::run(a),
        Command::Frontier(a) => cli::frontier::run(a),
        Command::Stats(a) => cli::stats::run(a),
        Command::DrivesCeiling(a) => cli::drives_ceiling::run(a),
    };
    if let Err(e) = result {
        // One line: the context chain joined, e.g. "reading data/x.bin: unexpected end of file".
        eprintln!("svin-lab: error: {e:#}");
        std::process::exit(1);
    }
}
