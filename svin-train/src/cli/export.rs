//! `svin-train export`.

/// Options of `svin-train export`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `svin-train export`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`export` is not implemented yet")
}
