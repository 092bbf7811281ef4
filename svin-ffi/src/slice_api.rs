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
/// Worst case on the Cortex-M4F, shipped models on their full grid (instructions; derived
/// from trip counts and per-step costs measured under QEMU, checked against every golden
/// and adversarial plan by `firmware-sim -- qemu`; svin-core README, "Worst case"):
/// - one step: terrain SVIN <= 1 361 007 (f32) / 3 818 262 (Q16.16), terrain VIN
///   <= 1 344 704 / 3 818 262, grid world SVIN <= 347 558 / 938 784 (the largest step is the
///   policy map; a reward-net row <= 514 481 / 736 483, a sweep <= 781 056 / 2 719 763 for
///   terrain SVIN);
/// - a whole plan (the begin included): terrain SVIN <= 1.744e8 / 4.067e8, terrain VIN
///   <= 9.19e7 / 1.993e8, grid world SVIN <= 1.470e7 / 4.158e7, grid world VIN
///   <= 5.89e6 / 2.283e7. The Q16.16 worst case is a map that saturates somewhere yet keeps
///   changing: every sweep then counts saturations, for all k sweeps. The per-step costs are
///   fitted to measurements of one build (an empirical bound): re-derive them for your
///   flight image with `firmware-sim -- qemu`.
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
