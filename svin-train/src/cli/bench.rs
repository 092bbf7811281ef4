//! `svin-train bench`: milliseconds per full training step (see
//! [`crate::bench`] for the configurations). Build with `--release`.

use super::names;
use crate::bench::{BenchCase, BenchConfig};
use anyhow::Result;

/// Options of `svin-train bench`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// One JSON object per line: {"config", "ms_per_step" (wall clock),
    /// "cpu_ms_per_step" (CPU time of all threads), "steps", "threads"}.
    #[arg(long)]
    pub json: bool,
    /// Only this configuration [default: both].
    #[arg(long, value_parser = names::parser::<BenchConfig>(BenchConfig::NAMES))]
    pub config: Option<BenchConfig>,
    /// Measured steps per configuration.
    #[arg(long, default_value_t = 10)]
    pub steps: usize,
    /// Unmeasured warm-up steps.
    #[arg(long, default_value_t = 2)]
    pub warmup: usize,
}

/// Runs `svin-train bench`.
pub fn run(args: Args) -> Result<()> {
    let configs = match args.config {
        Some(c) => vec![c],
        None => vec![BenchConfig::Gridworld, BenchConfig::Terrain],
    };
    for c in configs {
        let mut case = BenchCase::new(c);
        let (ms, cpu) = case.measure(args.warmup, args.steps);
        let threads = rayon::current_num_threads();
        if args.json {
            println!(
                "{}",
                serde_json::json!({"config": c.name(), "ms_per_step": ms, "cpu_ms_per_step": cpu, "steps": args.steps, "threads": threads})
            );
        } else {
            println!(
                "{:<10} {:>9.2} ms/step wall, {:>9.2} ms/step CPU over all threads ({} steps, {} threads)",
                c.name(),
                ms,
                cpu,
                args.steps,
                threads
            );
        }
    }
    Ok(())
}
