//! The closed replanning loop: an onboard SVIN value map from orbit guides a local
//! planner that knows the true cost near the rover, driving across Mars-like worlds much
//! larger than the model's tiles; measured against baselines.
//!
//! One traverse: [`world`] (scenarios), [`tile`] (tile cutting and tile goal), [`backend`]
//! (svin-core Q16.16 / f32 and the float model), [`local`] (the local planner),
//! [`traverse`] (the loop), [`calibrate`] (the value scale), [`render`] (PNG per traverse).
//! The batch and the command: [`args`] (options, model files, method selection),
//! [`methods`] (the compared methods), [`batch`] ([`simulate`]), [`summary`] (results),
//! [`table`](mod@table) (the printed report); [`run`] is the command line.

pub mod args;
pub mod backend;
pub mod batch;
pub mod calibrate;
pub mod local;
pub mod methods;
pub mod render;
pub mod summary;
pub mod table;
pub mod tile;
pub mod traverse;
pub mod world;

pub use args::{cli_methods, Args, DEFAULT_SEED};
pub use batch::{simulate, SimSetup};
pub use methods::MethodSpec;
pub use summary::{MethodSummary, RunSummary, ScenarioSummary, Summary, Timing};
pub use table::table;

use anyhow::{bail, Result};

/// Default l_a (1 straight and stay, sqrt 2 diagonal), the true-cost model of the expert.
pub const STEP_WEIGHTS: [f32; 9] = svin_worlds::DEFAULT_STEP_WEIGHTS;

/// The command: loads the shipped models, simulates, prints the table (or the JSON summary)
/// and writes the PNGs and `summary.json`.
pub fn run(args: Args) -> Result<bool> {
    if let Some(t) = args.threads {
        // Ignore "already initialised" (only possible when embedded).
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global();
    }
    let (methods, skipped) = cli_methods(&args)?;
    if methods.is_empty() {
        bail!("no methods to run");
    }
    let setup = args::batch_setup(&args, methods)?;
    if !args.quiet && !args.json {
        table::print_start(&setup, &skipped);
    }
    let (mut summary, _, _) = simulate(&setup)?;
    summary.skipped = skipped;
    let summary_path = summary.write_json(&args.out)?;
    if args.json {
        println!("{}", summary.to_json()?);
    } else {
        let png_dir = (!args.no_png).then_some(args.out.as_path());
        print!("{}", table::report(&summary, &summary_path, png_dir));
    }
    Ok(summary.hazard_entries() == 0)
}
