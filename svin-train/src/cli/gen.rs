//! `svin-train gen`.

/// Options of `svin-train gen`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `svin-train gen`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`gen` is not implemented yet")
}
