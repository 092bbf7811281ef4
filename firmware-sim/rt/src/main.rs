//! RTIC app on the Cortex-M4F (QEMU `mps2-an386`): a hard real-time control task beside the
//! svin-core planner.
//!
//! - `control`, bound to SysTick, priority 2 (highest): the 1 kHz drive loop
//!   ([`control::Drive`]); it must finish within its period. Every [`MAP_PERIODS`] periods
//!   it hands the planner a new local map (spawns `planner`).
//! - `planner`, software task, priority 1: first every embedded golden case, then one
//!   replan per map ([`planner`]), each a one-shot plan that the control task preempts.
//! - idle: sleeps (WFI) until the next interrupt.
//!
//! Records over semihosting, one per line (parsed by `firmware-sim rt`):
//!
//! ```text
//! calibration ticks_small <t1> ticks_large <t2> instructions <n>
//! setup period_ticks <p> map_periods <m> replans <n> window <w> tiles <t>
//! model <name> model_bytes <b> golden_bytes <b>
//! cases <name> <n>
//! case <i> <backend> digest <hex> ok|MISMATCH
//! measure <model> <i> <backend> ticks <t> stack_bytes <s>
//! replan <seq> <backend> tile <t> origin <r> <c> ticks <t> outcome <o> path <n> stack_bytes <s>
//! rt periods <M> missed <D> worst_latency_ticks <L> worst_response_ticks <R> replans <N>
//!    maps_dropped <X> planner_stack <S> stack_exceeded_paint <0|1> sim_ticks <T>
//! summary <matched>/<total>
//! ```
//!
//! (the `rt` record is one line). The app exits 0 only when every golden case matched, no
//! control deadline was missed and every replan produced a route.
#![no_std]
#![no_main]

// The vector table, reset handler and linker script (RTIC generates `main`).
use cortex_m_rt as _;

mod control;
mod hw;
mod out;
mod pac;
mod planner;
mod stack;

include!(concat!(env!("OUT_DIR"), "/embedded.rs"));

/// Control periods between two new maps: 600 ms (a 32x32 Q16.16 replan takes about 0.5 s).
pub const MAP_PERIODS: u32 = 600;

/// Replans before the app reports and exits.
pub const REPLANS: u32 = 12;

/// The model replans use (its golden tiles are the terrain).
const TERRAIN_MODEL: &str = "terrain-svin";

/// Simulated time the run must stay under: TIMER0 wraps after 2^32 ticks (171 s).
const MAX_SIM_TICKS: u32 = 160 * hw::TICK_HZ;

#[rtic::app(device = crate::pac, peripherals = false, dispatchers = [I2S])]
mod app {
    use core::sync::atomic::{AtomicBool, Ordering};

    use crate::control::{Drive, Timing, Waypoint};
    use crate::planner::{self as plan, Job, Planner, Terrain};
    use crate::{hw, out, EMBEDDED, MAP_PERIODS, MAX_SIM_TICKS, REPLANS};

    /// Set once the golden cases are done: from then on the control task hands out maps.
    static REPLANNING: AtomicBool = AtomicBool::new(false);

    #[shared]
    struct Shared {
        /// Where the latest route heads (written by the planner, read every period).
        waypoint: Waypoint,
        /// The control task's timing record (read by the planner at the end).
        timing: Timing,
        /// Maps the control task could not hand out because the planner was busy.
        dropped: u32,
    }

    #[local]
    struct Local {
        terrain: Terrain,
        out: out::Out,
        golden: (usize, usize),
        replans: u32,
    }

    #[init]
    fn init(cx: init::Context) -> (Shared, Local) {
        let mut core = cx.core;
        let mut out = out::Out::open();
        hw::start_timer0();
        let (small, large, instructions) = hw::calibrate();
        out.line(format_args!(
            "calibration ticks_small {small} ticks_large {large} instructions {instructions}"
        ));
        let Some(terrain) = Terrain::load(EMBEDDED, crate::TERRAIN_MODEL) else {
            out.line(format_args!(
                "error {}: model or golden tiles missing",
                crate::TERRAIN_MODEL
            ));
            out::exit(false)
        };
        out.line(format_args!(
            "setup period_ticks {} map_periods {MAP_PERIODS} replans {REPLANS} window {} tiles {}",
            hw::PERIOD_TICKS,
            plan::WINDOW,
            terrain.tiles.len()
        ));
        hw::start_systick(&mut core.SYST);
        // Period k of SysTick falls due at TIMER0 time origin + k * PERIOD_TICKS.
        let origin = hw::now().wrapping_sub(hw::since_due());
        if planner::spawn(Job::Golden).is_err() {
            out::exit(false)
        }
        (
            Shared {
                waypoint: Waypoint::default(),
                timing: Timing::new(origin),
                dropped: 0,
            },
            Local {
                terrain,
                out,
                golden: (0, 0),
                replans: 0,
            },
        )
    }

    #[task(binds = SysTick, priority = 2, local = [drive: Drive = Drive::new(), seq: u32 = 0],
           shared = [waypoint, timing, dropped])]
    fn control(mut cx: control::Context) {
        let latency = hw::since_due();
        let now = hw::now();
        let wp = cx.shared.waypoint.lock(|w| *w);
        let speed = cx.local.drive.step(wp);
        core::hint::black_box(speed);
        let timing = cx.shared.timing.lock(|t| *t);
        let next = timing.periods;
        if REPLANNING.load(Ordering::Relaxed) && next.is_multiple_of(MAP_PERIODS) {
            *cx.local.seq += 1;
            if planner::spawn(Job::Replan(*cx.local.seq)).is_err() {
                cx.shared.dropped.lock(|d| *d += 1);
            }
        }
        let response = hw::since_due();
        let overran = hw::systick_pending();
        cx.shared
            .timing
            .lock(|t| t.record(now, latency, response, overran));
    }

    #[task(priority = 1, local = [planner: Planner = Planner::new(), terrain, out, golden,
           replans], shared = [waypoint, timing, dropped])]
    async fn planner(mut cx: planner::Context, job: Job) {
        let p = cx.local.planner;
        let out = cx.local.out;
        match job {
            Job::Golden => {
                *cx.local.golden = plan::golden_cases(p, out, EMBEDDED);
                REPLANNING.store(true, Ordering::Relaxed);
            }
            Job::Replan(seq) => {
                let r = plan::replan(p, cx.local.terrain, seq, cx.local.replans.is_multiple_of(2));
                cx.shared.waypoint.lock(|w| *w = r.waypoint);
                *cx.local.replans += u32::from(r.outcome.is_some());
                out.line(format_args!(
                    "replan {seq} {} tile {} origin {} {} ticks {} outcome {} path {} stack_bytes {}",
                    r.backend,
                    r.tile,
                    r.origin.0,
                    r.origin.1,
                    r.ticks,
                    r.outcome.map_or("refused", outcome_name),
                    r.path,
                    r.stack
                ));
                if r.outcome.is_none() {
                    out::exit(false)
                }
            }
        }
        let sim = hw::now();
        if *cx.local.replans >= REPLANS || sim > MAX_SIM_TICKS {
            let t = cx.shared.timing.lock(|t| *t);
            let dropped = cx.shared.dropped.lock(|d| *d);
            let (total, matched) = *cx.local.golden;
            out.line(format_args!(
                "rt periods {} missed {} worst_latency_ticks {} worst_response_ticks {} replans {} \
                 maps_dropped {dropped} planner_stack {} stack_exceeded_paint {} sim_ticks {sim}",
                t.periods,
                t.missed,
                t.worst_latency,
                t.worst_response,
                *cx.local.replans,
                p.stack_high_water,
                u8::from(p.stack_overflowed_paint)
            ));
            out.line(format_args!("summary {matched}/{total}"));
            out::exit(
                total > 0 && matched == total && t.missed == 0 && *cx.local.replans >= REPLANS,
            )
        }
    }

    fn outcome_name(o: svin_core::RolloutOutcome) -> &'static str {
        use svin_core::RolloutOutcome::*;
        match o {
            Reached => "reached",
            Loop => "loop",
            Blocked => "blocked",
            MaxLength => "max_length",
            Exited => "exited",
        }
    }
}
