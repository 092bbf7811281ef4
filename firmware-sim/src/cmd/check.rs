//! `firmware-sim check`: svin-core on this host against every golden case.

use anyhow::Result;
use svin_golden::host;

use super::golden_source::GoldenSource;

/// Arguments of `firmware-sim check`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub source: GoldenSource,
    /// Print one line per case, not only failures.
    #[arg(long, short)]
    pub verbose: bool,
}

/// Runs the check; `Ok(false)` on any mismatch.
pub fn run(args: Args) -> Result<bool> {
    let entries = args.source.entries()?;
    let (results, errors) = host::check_all(&entries);
    if args.verbose {
        for r in &results {
            let rollout = r.rollout.map_or_else(String::new, |(o, n, s)| {
                format!(" ({o:?}, path {n} cells, {s} saturations)")
            });
            println!(
                "case {} {} {} {} digest {} {}{rollout}",
                r.model,
                r.index,
                r.backend.name(),
                r.name,
                r.digest.map_or_else(|| "-".into(), |d| format!("{d:016x}")),
                if r.result.is_ok() { "ok" } else { "MISMATCH" }
            );
        }
    }
    let (ok, text) = host::report(&results, &errors);
    print!("{text}");
    Ok(ok)
}
