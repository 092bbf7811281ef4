use clap::{Parser, Subcommand};
use svin_train::cli;

/// Train and evaluate Soft Value Iteration Networks for rover path planning.
#[derive(Parser)]
#[command(name = "svin-train", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Generate a dataset: seeded grid worlds or Mars-like terrain, or a rover's real drives.
    Gen(cli::gen::Args),
    /// Train an SVIN or VIN reward network on a dataset.
    Train(cli::train::Args),
    /// Evaluate a model (float checkpoint or exported .svin) on a dataset.
    Eval(cli::eval::Args),
    /// Draw figures: maps, rewards, values, paths, policies, training curves.
    Render(cli::render::Args),
    /// Run value iteration on a reward map, or a model on a map, and write value/policy.
    Plan(cli::plan::Args),
    /// Plan a route from a start to a goal on a terrain model (GeoTIFF, PDS3 DTM).
    Route(cli::route::Args),
    /// Measure milliseconds per training step.
    Bench(cli::bench::Args),
    /// Quantize a trained model into a .svin file with its card and golden vectors.
    Export(cli::export::Args),
    /// Rebuild a model's golden vectors from its golden file's inputs (no dataset needed).
    Golden(cli::golden::Args),
    /// Rewrite a model file of an earlier format version in the current one (same weights).
    Upgrade(cli::upgrade::Args),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Gen(a) => cli::gen::run(a),
        Command::Train(a) => cli::train::run(a),
        Command::Eval(a) => cli::eval::run(a),
        Command::Render(a) => cli::render::run(a),
        Command::Plan(a) => cli::plan::run(a),
        Command::Route(a) => cli::route::run(a),
        Command::Bench(a) => cli::bench::run(a),
        Command::Export(a) => cli::export::run(a),
        Command::Golden(a) => cli::golden::run(a),
        Command::Upgrade(a) => cli::upgrade::run(a),
    };
    if let Err(e) = result {
        // One line: the context chain joined, e.g. "reading data/x.bin: unexpected end of file".
        eprintln!("svin-train: error: {e:#}");
        std::process::exit(1);
    }
}
