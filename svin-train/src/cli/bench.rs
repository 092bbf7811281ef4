//! `svin-train bench`.

/// Options of `svin-train bench`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `svin-train bench`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`bench` is not implemented yet")
}
