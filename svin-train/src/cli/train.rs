//! `svin-train train`.

/// Options of `svin-train train`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `svin-train train`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`train` is not implemented yet")
}
