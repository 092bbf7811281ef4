//! `svin-lab frontier`: the accuracy-rollout frontier figure of `ceiling` outputs.

use crate::figures::{read_ceiling_json, render_frontier};
use std::path::PathBuf;
use svin_train::cli::outputs;

/// The accuracy-rollout frontier of `ceiling --json --mix-model` outputs: ceilings
/// (b) and (c) as points, each file's (d) rows as a line labelled with lambda (the
/// first file's), and the terrain goal region shaded.
///
/// Example: svin-lab frontier --ceiling vin.json --label VIN --ceiling svin.json
/// --label SVIN --out frontier.png
#[derive(clap::Args, Debug)]
pub struct Args {
    /// `ceiling --json` output with (d) rows; repeat for several models.
    #[arg(long = "ceiling", required = true)]
    files: Vec<PathBuf>,
    /// Legend label per --ceiling, in the same order (default: file stem).
    #[arg(long = "label")]
    labels: Vec<String>,
    /// Figure title.
    #[arg(long, default_value = "held-out accuracy against rollout success")]
    title: String,
    /// Output PNG; an existing one is refused unless --force.
    #[arg(long)]
    out: PathBuf,
    /// Replace an existing --out file.
    #[arg(long)]
    force: bool,
}

/// Runs `svin-lab frontier`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let files = svin_figures::labelled(&args.files, &args.labels, "--ceiling")?
        .into_iter()
        .map(|(path, label)| read_ceiling_json(path, label))
        .collect::<anyhow::Result<Vec<_>>>()?;
    outputs::check_new_file(&args.out, "--out", args.force)?;
    render_frontier(&args.out, &files, &args.title)?;
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
