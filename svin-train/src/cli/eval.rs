//! `svin-train eval`.

/// Options of `svin-train eval`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `svin-train eval`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`eval` is not implemented yet")
}
