//! `svin-train plan`.

/// Options of `svin-train plan`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `svin-train plan`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`plan` is not implemented yet")
}
