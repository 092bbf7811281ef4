//! `firmware-sim qemu`: build the Cortex-M4F firmware with the golden files
//! embedded, run it under QEMU `mps2-an386` with `-icount shift=0`, compare
//! every case's digest with this host's own svin-core run, and report flash,
//! static RAM, stack and cost (the shared logic is in `tests/common/qemu.rs`).

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{anyhow, bail, Context, Result};

use crate::common::{fixture, qemu};
use crate::data::{self, Source};

/// Arguments of `firmware-sim qemu`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub source: Source,
    /// Seconds QEMU may run before it is killed.
    #[arg(long, default_value_t = 1800)]
    pub timeout: u64,
    /// Print the firmware's raw output.
    #[arg(long, short)]
    pub verbose: bool,
}

/// `firmware-sim qemu`.
pub fn run(args: Args) -> Result<bool> {
    let root = data::repo_root();
    let data_dir: PathBuf = match data::folders(&args.source)?.as_deref() {
        Some([one]) => one.clone(),
        Some(_) => bail!("the firmware embeds one --data folder at a time"),
        None => {
            let dir = qemu::firmware_dir(&root).join("target").join("fixture");
            fixture::write_dir(&dir).with_context(|| format!("{}", dir.display()))?;
            dir
        }
    };
    let entries = data::entries(&Source {
        dirs: vec![data_dir.clone()],
        fixture: false,
    })?;
    let elf = qemu::build(&root, &data_dir).map_err(|e| anyhow!(e))?;
    let sizes = qemu::elf_sizes(&elf).map_err(|e| anyhow!(e))?;
    let (code, output) =
        qemu::run_qemu(&elf, Duration::from_secs(args.timeout)).map_err(|e| anyhow!(e))?;
    if args.verbose {
        eprint!("{output}");
    }
    let fw = qemu::parse_output(&output).map_err(|e| anyhow!(e))?;
    let cmp = qemu::compare(&entries, &fw, code);
    for l in &cmp.lines {
        println!("{l}");
    }
    print!("{}", qemu::measurements(&fw, &sizes));
    println!("{}/{} golden cases match", cmp.matched, cmp.total);
    Ok(cmp.ok)
}
