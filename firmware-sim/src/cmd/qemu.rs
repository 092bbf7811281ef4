//! `firmware-sim qemu`: build the Cortex-M4F firmware with the golden files embedded, run it
//! under QEMU `mps2-an386` with `-icount shift=0`, compare every case's digest with this
//! host's own svin-core run, and report flash, static RAM, stack and cost (the logic is
//! [`firmware_sim::parity`]).

use std::time::Duration;

use anyhow::{anyhow, Result};
use firmware_sim::parity::{measure, qemu, report, slices};

use super::golden_source::{repo_root, GoldenSource};

/// Arguments of `firmware-sim qemu`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub source: GoldenSource,
    /// Seconds QEMU may run before it is killed.
    #[arg(long, default_value_t = 1800)]
    pub timeout: u64,
    /// Print the firmware's raw output.
    #[arg(long, short)]
    pub verbose: bool,
    /// Write the per-trip costs fitted on this run, plus the margin, as the worst-case table
    /// `svin_host::m4f` compiles in (`svin-host/src/m4f/costs.rs`); then rebuild and run
    /// again to check the docs and model cards against it.
    #[arg(long, value_name = "FILE")]
    pub write_costs: Option<std::path::PathBuf>,
}

/// `firmware-sim qemu`.
pub fn run(args: Args) -> Result<bool> {
    let root = repo_root();
    let [data_dir] = args
        .source
        .folders()
        .try_into()
        .map_err(|_| anyhow!("the firmware embeds one --data folder at a time"))?;
    let entries = GoldenSource {
        dirs: vec![data_dir.clone()],
    }
    .entries()?;
    let elf = qemu::build(&root, &data_dir).map_err(|e| anyhow!(e))?;
    let sizes = measure::elf_sizes(&elf).map_err(|e| anyhow!(e))?;
    let (code, output) =
        qemu::run_qemu(&elf, Duration::from_secs(args.timeout)).map_err(|e| anyhow!(e))?;
    if args.verbose {
        eprint!("{output}");
    }
    let fw = report::parse_output(&output).map_err(|e| anyhow!(e))?;
    let cmp = report::compare(&entries, &fw, code);
    for l in &cmp.lines {
        println!("{l}");
    }
    print!("{}", measure::measurements(&fw, &sizes));
    let records = slices::parse(&output).map_err(|e| anyhow!(e))?;
    let f = fw
        .instructions_per_tick
        .ok_or_else(|| anyhow!("the firmware printed no calibration line"))?;
    let sliced = slices::report(&records, &data_dir, f);
    print!("{}", sliced.text);
    println!("{}/{} golden cases match", cmp.matched, cmp.total);
    if let Some(path) = &args.write_costs {
        let text = svin_host::m4f::table_source(&sliced.fitted);
        svin_worlds::fs::atomic_write_bytes(path, text.as_bytes())?;
        println!("wrote {} ({} entries)", path.display(), sliced.fitted.len());
        // The table written here is checked by the next build's run.
        return Ok(cmp.ok);
    }
    Ok(cmp.ok && sliced.ok)
}
