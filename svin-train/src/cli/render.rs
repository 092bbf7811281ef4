//! `svin-train render`.

/// Options of `svin-train render`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `svin-train render`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`render` is not implemented yet")
}
