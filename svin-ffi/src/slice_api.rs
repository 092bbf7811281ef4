//! Sliced planning from C: begin a plan, advance it by a budget of steps from a control loop
//! or a low-priority task, ask where it stands; once done, the query, copy and rollout calls
//! read the same results `svin_plan` gives, bit for bit, however the plan was sliced.

use core::ffi::c_void;

use crate::memory::{self, SvinModel};
use crate::plan_api::goal_of;
use crate::plan_inputs;
use crate::status::{status_of, SvinStatus};
use crate::types::{SvinCell, SvinMap, SvinPlanOptions, SvinPlanProgress};
use crate::workspace;

/// Writes `progress` to `out` unless `out` is NULL.
///
/// # Safety
/// `out`: NULL or valid for one write.
unsafe fn report(
    out: *mut SvinPlanProgress,
    progress: svin_core::PlanProgress,
) -> Result<(), SvinStatus> {
    if out.is_null() {
        return Ok(());
    }
    // SAFETY: forwarded contract.
    unsafe { memory::write_out(out, progress.into()) }
}

/// Begins a plan in `ws`: the checks of `svin_plan_border` (same arguments, same errors, in
/// the same order), no step run yet. The workspace then holds no plan until
/// `svin_plan_advance` has run every step. `progress` may be NULL. On error no plan is in
/// progress.
///
/// # Safety
/// As `svin_plan_border`; `progress`: NULL or valid for one write. `model`, the map's layers
/// and `border` must stay valid and unchanged until the plan is done: `svin_plan_advance`
/// reads them again.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn svin_plan_begin(
    ws: *mut c_void,
    model: *const SvinModel,
    map: *const SvinMap,
    border: *const f32,
    border_len: usize,
    goal: *const SvinCell,
    options: *const SvinPlanOptions,
    progress: *mut SvinPlanProgress,
) -> SvinStatus {
    let r = (|| -> Result<(), SvinStatus> {
        // SAFETY: forwarded contract.
        let (goal, mut ws) = unsafe { (goal_of(goal), workspace::workspace_mut(ws)?) };
        // SAFETY: forwarded contract.
        let (model, input) = unsafe { plan_inputs::model_and_map(model, map, border, border_len)? };
        // SAFETY: forwarded contract.
        let opts = unsafe { plan_inputs::options(options)? };
        let p = ws.plan_begin(model, &input, goal, opts)?;
        // SAFETY: forwarded contract.
        unsafe { report(progress, p) }
    })();
    status_of(r)
}

/// Runs up to `budget` more steps of the plan begun in `ws` (a step: one reward-net row
/// step, the preparation of value iteration, one sweep, or the policy map; the header states
/// the most instructions each takes) and writes where it stands to `progress` (may be NULL).
/// `model`, `map`, `border` and `border_len` must be those given to `svin_plan_begin`
/// (INPUTS_CHANGED otherwise). Errors: those of `svin_plan_border`, NOT_BEGUN,
/// INPUTS_CHANGED; on error the workspace holds no plan and none is in progress. A done plan
/// takes no more steps.
///
/// Worst case on the Cortex-M4F for every input, shipped models on their full grid
/// (instructions, f32 / Q16.16; a plan with border values or not, the begin included; one
/// step is the most any `budget` of 1 runs; the model cards state the same): the exact trip
/// counts of `Model::plan_bound` times per-trip costs fitted under QEMU plus a 4% margin for
/// the build-to-build spread (`svin_host::m4f`), checked against every golden and adversarial
/// plan by `firmware-sim -- qemu`, the worst measured 92-96% of it:
/// - terrain SVIN 64x64: plan <= 1.644e8 / 4.400e8, one step <= 1 415 448 / 3 970 996 (net row 336 283 / 818 612, sweep 812 300 / 2 828 555, policy 1 415 448 / 3 970 996)
/// - terrain VIN 64x64: plan <= 7.860e7 / 2.205e8, one step <= 1 398 494 / 3 971 013 (net row 336 283 / 818 612, sweep 240 557 / 1 178 230, policy 1 398 494 / 3 971 013)
/// - grid world SVIN 32x32: plan <= 1.500e7 / 4.323e7, one step <= 361 436 / 976 336 (net row 24 878 / 60 405, sweep 211 102 / 640 404, policy 361 436 / 976 336)
/// - grid world VIN 32x32: plan <= 5.831e6 / 2.373e7, one step <= 356 273 / 976 294 (net row 24 864 / 60 029, sweep 67 902 / 334 720, policy 356 273 / 976 294)
///
/// The Q16.16 worst case is a map beyond the Q16.16 range in every row that keeps changing
/// elsewhere: every reward-net row then sums in i64 and every one of the k sweeps counts
/// saturations. In f32 the cost hardly depends on the values; border values add the
/// bounds-checked edge path. The costs are fitted to one build's measurements (an
/// empirical bound): re-derive them for your flight image with `firmware-sim -- qemu`.
///
/// # Safety
/// As `svin_plan_begin`.
#[no_mangle]
pub unsafe extern "C" fn svin_plan_advance(
    ws: *mut c_void,
    model: *const SvinModel,
    map: *const SvinMap,
    border: *const f32,
    border_len: usize,
    budget: u32,
    progress: *mut SvinPlanProgress,
) -> SvinStatus {
    let r = (|| -> Result<(), SvinStatus> {
        // SAFETY: forwarded contract.
        let mut ws = unsafe { workspace::workspace_mut(ws)? };
        // SAFETY: forwarded contract.
        let (model, input) = unsafe { plan_inputs::model_and_map(model, map, border, border_len)? };
        let p = ws.plan_advance(model, &input, budget)?;
        // SAFETY: forwarded contract.
        unsafe { report(progress, p) }
    })();
    status_of(r)
}

/// Where the plan begun in `ws` stands (also after it is done). Errors: NULL_POINTER,
/// MISALIGNED, BAD_WORKSPACE, NOT_BEGUN (none begun, or the last one failed).
///
/// # Safety
/// `ws`: NULL or a buffer set up by `svin_workspace_init`, written by no call meanwhile;
/// `progress`: NULL or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn svin_plan_progress(
    ws: *const c_void,
    progress: *mut SvinPlanProgress,
) -> SvinStatus {
    // SAFETY: forwarded contract.
    let r = unsafe { workspace::plan_progress(ws) }.and_then(|p| {
        if progress.is_null() {
            return Err(SvinStatus::NullPointer);
        }
        // SAFETY: forwarded contract.
        unsafe { report(progress, p) }
    });
    status_of(r)
}
