//! Runs one embedded golden file on the target and prints its records.

use svin_core::{Model, PlanProgress, PlanStage, StageClock};
use svin_golden::{self as golden, CaseMismatch, GoldenCase, GoldenFile, GoldenRunner, Sliced};

use crate::steps::StepClock;
use crate::{deepest, paint, sp, ticks, Out};

/// Both backends' workspaces, the map buffer and the path, in static RAM.
static mut RUNNER: GoldenRunner = GoldenRunner::new();

/// The runner, borrowed once per golden file from `main`'s single thread.
fn runner() -> &'static mut GoldenRunner {
    // SAFETY: single-threaded firmware; `run_file` is the only user and the
    // previous borrow ends before the next call (no interrupt touches it).
    unsafe { &mut *core::ptr::addr_of_mut!(RUNNER) }
}

/// How far below the current stack pointer to paint before each plan.
const PLAN_PAINT: usize = 256 * 1024;

/// SysTick count at the end of each plan stage (index: `PlanStage as usize`).
#[derive(Default)]
struct StageTicks([u64; 4]);

impl StageClock for StageTicks {
    fn mark(&mut self, stage_done: PlanStage) {
        if let Some(t) = self.0.get_mut(stage_done as usize) {
            *t = ticks();
        }
    }
}

/// Prints the `stages` record of one case: ticks of the reward net, of value iteration and of
/// the rest of `t0..t1` (input checks, map decoding, policy map, rollout), with the case's
/// nominal MACs (sum over layers of h*w*cin*cout*k*k) and cell-iterations (h*w*k).
fn print_stages(
    out: &mut Out,
    key: (&str, usize, &str),
    model: &Model<'_>,
    case: &GoldenCase<'_>,
    clock: &StageTicks,
    (t0, t1): (u64, u64),
) {
    let [checked, net, vi, _] = clock.0;
    let cells = u64::from(case.height) * u64::from(case.width);
    let macs = cells * model.macs_per_cell();
    let cell_iterations = cells * u64::from(model.config().iterations);
    let (name, i, backend) = key;
    out.line(format_args!(
        "stages {name} {i} {backend} net {} vi {} rest {} macs {macs} cell_iterations {cell_iterations} cells {cells}",
        net - checked,
        vi - net,
        (t1 - t0) - (vi - checked)
    ));
}

/// Runs every case of one golden file; returns (cases, matched).
pub fn run_file(
    out: &mut Out,
    name: &str,
    model_bytes: &[u8],
    golden_bytes: &[u8],
) -> (usize, usize) {
    let file = match GoldenFile::parse(golden_bytes) {
        Ok(f) => f,
        Err(e) => {
            out.line(format_args!("error {name}: golden file: {e}"));
            return (1, 0);
        }
    };
    out.line(format_args!("cases {name} {}", file.cases.len()));
    if file.model != name || file.model_crc != golden::file_crc(model_bytes) {
        out.line(format_args!(
            "error {name}: golden file is for another model or a stale one"
        ));
        return (file.cases.len().max(1), 0);
    }
    let model = match Model::parse(model_bytes) {
        Ok(m) => m,
        Err(e) => {
            out.line(format_args!("error {name}: model: {e}"));
            return (file.cases.len().max(1), 0);
        }
    };
    let runner = runner();
    let mut matched = 0;
    for (i, case) in file.cases.iter().enumerate() {
        let backend = case.backend.name();
        // Stack of the run itself: from this frame's stack pointer down to
        // the deepest word the run (and any SysTick exception) overwrote.
        let painted = paint(PLAN_PAINT);
        let base = sp();
        let mut clock = StageTicks::default();
        let t0 = ticks();
        let result = runner.run_timed(&model, case, &mut clock);
        let t1 = ticks();
        let stack = base.saturating_sub(deepest(painted));
        match result {
            Ok(outputs) => {
                let digest = golden::digest(&outputs);
                let verdict = golden::compare(case, &outputs);
                out.line(format_args!(
                    "case {i} {backend} digest {digest:016x} {}",
                    if verdict.is_ok() { "ok" } else { "MISMATCH" }
                ));
                out.line(format_args!(
                    "measure {name} {i} {backend} ticks {} stack_bytes {stack} saturations {}",
                    t1 - t0,
                    golden::PlanOutputs::saturations(&outputs)
                ));
                print_stages(out, (name, i, backend), &model, case, &clock, (t0, t1));
                match verdict {
                    Ok(()) => matched += 1,
                    Err(mismatch) => out.line(format_args!(
                        "mismatch {}",
                        CaseMismatch {
                            model: name,
                            case: i,
                            case_name: case.name,
                            mismatch,
                        }
                    )),
                }
            }
            Err(e) => {
                out.line(format_args!(
                    "case {i} {backend} digest 0000000000000000 MISMATCH"
                ));
                out.line(format_args!("error {name} case {i} ({}): {e}", case.name));
            }
        }
    }
    // The sliced plan must give the same bits: a mismatch fails the case.
    let mut sliced_ok = 0;
    for (i, case) in file.cases.iter().enumerate() {
        if run_sliced(out, (name, i), &model, case, runner) {
            sliced_ok += 1;
        }
    }
    (file.cases.len(), matched.min(sliced_ok))
}

/// Runs one golden case again as a sliced plan, one step per slice, and prints its `slices`
/// record: the ticks of each kind of step and whether the outputs still match the golden
/// vector bit for bit. Returns that verdict.
fn run_sliced(
    out: &mut Out,
    (name, i): (&str, usize),
    model: &Model<'_>,
    case: &GoldenCase<'_>,
    runner: &mut GoldenRunner,
) -> bool {
    let net_steps = (model.layers().len() as u32 + 1) * u32::from(case.height);
    let mut clock = StepClock::start(net_steps);
    let mut drive = Sliced {
        budget: 1,
        on_slice: |p: &PlanProgress| clock.slice(p),
    };
    let ok = match runner.run_with(model, case, &mut drive) {
        Ok(outputs) => golden::compare(case, &outputs).is_ok(),
        Err(_) => false,
    };
    let (backend, h, w) = (case.backend.name(), case.height, case.width);
    let border = u8::from(case.border_len() > 0);
    let verdict = if ok { "ok" } else { "MISMATCH" };
    let key = format_args!("slices {name} {i} {backend} {h} {w} {border}");
    clock.t.print(out, key, verdict);
    ok
}
