//! `firmware-sim rt`: build the RTIC app (`firmware-sim/rt`) with the shipped golden files
//! embedded, run it under QEMU `mps2-an386` with `-icount shift=3` (125 M instructions per
//! simulated second), check its golden digests against this host's run and print the
//! one-line verdict (the logic is [`firmware_sim::rt`]).

use std::time::Duration;

use anyhow::{anyhow, bail, Result};
use firmware_sim::parity::{qemu, report};
use firmware_sim::rt::{self as rt, ICOUNT};

use super::golden_source::{repo_root, GoldenSource};

/// The model the app's replans use (its golden tiles are the terrain).
const TERRAIN_MODEL: &str = "terrain-svin";

/// Arguments of `firmware-sim rt`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Golden files (model names, comma-separated) the app embeds and runs in its planner
    /// task; default: every file in weights/golden. Must include terrain-svin.
    #[arg(long, value_delimiter = ',', value_name = "MODEL,...")]
    pub models: Vec<String>,
    /// Seconds QEMU may run before it is killed.
    #[arg(long, default_value_t = 1200)]
    pub timeout: u64,
    /// Print the app's raw output and every golden case's line.
    #[arg(long, short)]
    pub verbose: bool,
}

/// `firmware-sim rt`.
pub fn run(args: Args) -> Result<bool> {
    if !qemu::qemu_available() {
        bail!("qemu-system-arm not found (apt-get install qemu-system-arm)");
    }
    let root = repo_root();
    let weights = root.join("weights");
    let mut entries = GoldenSource {
        dirs: vec![weights.clone()],
    }
    .entries()?;
    if !args.models.is_empty() {
        for m in &args.models {
            if !entries.iter().any(|e| &e.name == m) {
                bail!("{}: no golden file golden/{m}.golden", weights.display());
            }
        }
        entries.retain(|e| args.models.contains(&e.name));
    }
    if !entries.iter().any(|e| e.name == TERRAIN_MODEL) {
        bail!("--models must include {TERRAIN_MODEL}: its golden tiles are the replans' terrain");
    }
    let names: Vec<&str> = entries.iter().map(|e| e.name.as_str()).collect();
    let models = names.join(",");
    let elf = qemu::build_crate(
        &root,
        &qemu::rt_dir(&root),
        "svin-rt",
        &weights,
        &[("SVIN_RT_MODELS", &models)],
    )
    .map_err(|e| anyhow!(e))?;
    let (code, output) = qemu::run_qemu_icount(&elf, ICOUNT, Duration::from_secs(args.timeout))
        .map_err(|e| anyhow!(e))?;
    if args.verbose {
        eprint!("{output}");
    }
    let fw = report::parse_output(&output).map_err(|e| anyhow!(e))?;
    let cmp = report::compare(&entries, &fw, code);
    let app = rt::parse(&output).map_err(|e| anyhow!(e))?;
    for l in cmp
        .lines
        .iter()
        .filter(|l| args.verbose || !l.contains(" ok digest "))
    {
        println!("{l}");
    }
    let (Some(rec), Some(ipt)) = (&app.record, app.instructions_per_tick) else {
        bail!("the app printed no closing rt record (exit status {code:?}); rerun with -v");
    };
    print_figures(&app, rec, ipt);
    println!(
        "golden cases run inside the planner task: {}/{} ({})",
        cmp.matched, cmp.total, models
    );
    let golden = (cmp.matched, cmp.total);
    println!("{}", rt::verdict_line(rec, ipt, golden));
    Ok(rt::goal_met(rec, golden) && cmp.ok)
}

/// The figures behind the verdict line.
fn print_figures(app: &rt::RtReport, rec: &rt::RtRecord, ipt: f64) {
    let tick_hz = 25.0e6;
    println!(
        "simulated {:.1} s: -icount {ICOUNT}, {ipt:.2} instructions (cycles) per 25 MHz tick",
        rec.sim_ticks as f64 / tick_hz
    );
    let period = app.period_ticks.unwrap_or(0);
    println!(
        "control (SysTick, priority 2): {} periods of {} cycles, {} missed, worst latency {} \
         ticks = {} cycles (resolution one tick), worst due-to-end {} ticks = {} cycles",
        rec.periods,
        rt::cycles(period, ipt),
        rec.missed,
        rec.worst_latency_ticks,
        rt::cycles(rec.worst_latency_ticks, ipt),
        rec.worst_response_ticks,
        rt::cycles(rec.worst_response_ticks, ipt)
    );
    for backend in ["f32", "q16"] {
        let t: Vec<u64> = app
            .replans
            .iter()
            .filter(|r| r.backend == backend)
            .map(|r| r.ticks)
            .collect();
        if let (Some(lo), Some(hi)) = (t.iter().min(), t.iter().max()) {
            println!(
                "replans {backend} (planner, priority 1, {w}x{w} window): {} plans, {:.3}-{:.3} s \
                 each with preemption",
                t.len(),
                *lo as f64 / tick_hz,
                *hi as f64 / tick_hz,
                w = app.window.unwrap_or(0)
            );
        }
    }
    let reached = app
        .replans
        .iter()
        .filter(|r| r.outcome == "reached")
        .count();
    println!(
        "maps every {} ms, {} dropped (planner busy); {reached} of {} routes reach the window's \
         far corner; planner stack high-water {} B",
        app.map_periods.unwrap_or(0) * period * 1000 / tick_hz as u64,
        rec.maps_dropped,
        app.replans.len(),
        rec.planner_stack
    );
}
