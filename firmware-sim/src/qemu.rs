//! `firmware-sim qemu`: build the Cortex-M4F firmware with the golden files
//! embedded, run it under QEMU `mps2-an386` with `-icount shift=0`, compare
//! every case's digest with this host's own svin-core run, and report flash,
//! static RAM, stack and cost (the shared logic is in `tests/common/qemu.rs`).

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{anyhow, bail, Context, Result};
use object::{Object as _, ObjectSection as _};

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

/// Section sizes of the ELF that matter for flash and RAM.
#[derive(Default, Debug)]
pub struct Sizes {
    pub vector_table: u64,
    pub text: u64,
    pub rodata: u64,
    pub data: u64,
    pub bss: u64,
    pub uninit: u64,
}

impl Sizes {
    /// Bytes in flash: vectors, code, constants, and the .data load image.
    pub fn flash(&self) -> u64 {
        self.vector_table + self.text + self.rodata + self.data
    }
    /// Statically allocated RAM.
    pub fn static_ram(&self) -> u64 {
        self.data + self.bss + self.uninit
    }
}

/// Reads section sizes from an ELF file.
pub fn elf_sizes(elf: &Path) -> Result<Sizes> {
    let bytes = std::fs::read(elf).with_context(|| format!("{}", elf.display()))?;
    let file =
        object::File::parse(&*bytes).with_context(|| format!("{}: not an ELF", elf.display()))?;
    let mut s = Sizes::default();
    for section in file.sections() {
        let size = section.size();
        match section.name().unwrap_or("") {
            ".vector_table" => s.vector_table += size,
            ".text" => s.text += size,
            ".rodata" => s.rodata += size,
            ".data" => s.data += size,
            ".bss" => s.bss += size,
            ".uninit" => s.uninit += size,
            _ => {}
        }
    }
    Ok(s)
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
    let sizes = elf_sizes(&elf)?;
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
    print_measurements(&fw, &sizes);
    println!("{}/{} golden cases match", cmp.matched, cmp.total);
    Ok(cmp.ok)
}

fn print_measurements(fw: &qemu::FirmwareReport, s: &Sizes) {
    let weights: u64 = fw.models.values().map(|m| m.0).sum();
    let golden: u64 = fw.models.values().map(|m| m.1).sum();
    println!(
        "flash: {} B = .text {} + .vector_table {} + .rodata {} (model files {}, golden files {}, other {}) + .data {}",
        s.flash(),
        s.text,
        s.vector_table,
        s.rodata,
        weights,
        golden,
        s.rodata.saturating_sub(weights + golden),
        s.data
    );
    println!(
        "static RAM: {} B (.data {} + .bss {} + .uninit {})",
        s.static_ram(),
        s.data,
        s.bss,
        s.uninit
    );
    let plan_stack = fw.measures.values().map(|m| m.1).max().unwrap_or(0);
    let whole = fw.stack_high_water.unwrap_or(0);
    println!("stack: plan+rollout {plan_stack} B (largest case), whole run {whole} B");
    println!(
        "peak RAM: {} B (static RAM + whole-run stack)",
        s.static_ram() + whole
    );
    let Some(f) = fw.instructions_per_tick else {
        return;
    };
    println!("calibration: {f:.4} instructions per SysTick tick (-icount shift=0)");
    for model in fw.models.keys() {
        for backend in ["f32", "q16"] {
            let ticks: Vec<u64> = fw
                .measures
                .iter()
                .filter(|(k, _)| &k.0 == model && k.2 == backend)
                .map(|(_, v)| v.0)
                .collect();
            if let (Some(min), Some(max)) = (ticks.iter().min(), ticks.iter().max()) {
                println!(
                    "cost {model} {backend}: {:.3e}..{:.3e} instructions per plan+rollout ({} cases)",
                    *min as f64 * f,
                    *max as f64 * f,
                    ticks.len()
                );
            }
        }
    }
}
