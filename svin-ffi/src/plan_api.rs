//! Plan calls: plan on caller map layers into a workspace, then read reward, value, Q values
//! and greedy actions per cell, copy whole maps out, roll out a path. `_f32` calls serve the
//! f32 kinds, `_q16` calls the Q16.16 kinds (raw `int32_t`, value = raw / 65536); the others
//! serve both.

use core::ffi::c_void;
use svin_core::{Cell, Goal, PlanError, PlanView, Scalar, I16F16};

use crate::memory::{self, SvinModel};
use crate::plan_inputs;
use crate::status::{status_of, SvinStatus};
use crate::types::{
    SvinCell, SvinMap, SvinPlanOptions, SvinPlanReport, SvinQF32, SvinQQ16, SvinRolloutResult,
};
use crate::workspace::{self, CScalar, View, SVIN_MAX_PATH};

/// Plans on `map` with the goal `goal` into the workspace `ws`: reward net, value iteration,
/// greedy policy. `options` and `report` may be NULL. On error the workspace holds no plan.
/// Errors: NULL_POINTER, MISALIGNED, BAD_LENGTH, BAD_WORKSPACE, BAD_MODEL, MODEL_GRID_TOO_LARGE,
/// MODEL_LINE_BUFFERS_TOO_SMALL, EMPTY_GRID, GRID_TOO_LARGE, MAP_SIZE, NON_FINITE_INPUT,
/// GOAL_OUT_OF_BOUNDS, BAD_TOLERANCE, NON_FINITE_* (f32 overflow).
///
/// # Safety
/// `ws`: NULL or a buffer set up by `svin_workspace_init`, used by no other call meanwhile.
/// `model`: NULL or readable `svin_model` storage (its file bytes still valid). `map`: NULL or
/// one readable `svin_map` whose `layers` is NULL or points to `layers_len` floats.
/// `options`: NULL or one readable `svin_plan_options`. `report`: NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn svin_plan(
    ws: *mut c_void,
    model: *const SvinModel,
    map: *const SvinMap,
    goal: SvinCell,
    options: *const SvinPlanOptions,
    report: *mut SvinPlanReport,
) -> SvinStatus {
    // SAFETY: forwarded contract (no border; `goal` lives across the call).
    unsafe { svin_plan_border(ws, model, map, core::ptr::null(), 0, &goal, options, report) }
}

/// `svin_plan` with border values: the `border_len = 2 * (height + width) + 4` values of the
/// ring of cells just outside the grid (row -1 from column -1 to width, row height likewise,
/// column -1 for rows 0..height, column width for rows 0..height), a fixed boundary condition
/// of value iteration (svin-core crate docs, "Border values"); `border` NULL: none, as
/// `svin_plan` (then `border_len` is ignored). `goal` NULL: the goal lies beyond the grid (no
/// goal layer; needs border values; a rollout may end with `SVIN_OUTCOME_EXITED`). Errors:
/// those of `svin_plan`, plus BORDER_SIZE, NON_FINITE_BORDER, MISSING_BORDER.
///
/// # Safety
/// As `svin_plan`; `border`: NULL or `border_len` readable floats; `goal`: NULL or one
/// readable `svin_cell`.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn svin_plan_border(
    ws: *mut c_void,
    model: *const SvinModel,
    map: *const SvinMap,
    border: *const f32,
    border_len: usize,
    goal: *const SvinCell,
    options: *const SvinPlanOptions,
    report: *mut SvinPlanReport,
) -> SvinStatus {
    // The checks and the call, with `?` (the C function returns their status).
    let r = (|| -> Result<(), SvinStatus> {
        // SAFETY: forwarded contract (each pointer as documented on `svin_plan`).
        let (goal, mut ws) = unsafe { (goal_of(goal), workspace::workspace_mut(ws)?) };
        // SAFETY: forwarded contract.
        let (model, input) = unsafe { plan_inputs::model_and_map(model, map, border, border_len)? };
        // SAFETY: forwarded contract.
        let opts = unsafe { plan_inputs::options(options)? };
        let r = ws.plan(model, &input, goal, opts)?;
        if report.is_null() {
            return Ok(());
        }
        // SAFETY: non-null, so writable (caller contract).
        unsafe { memory::write_out(report, r.into()) }
    })();
    status_of(r)
}

/// The goal of a plan call: NULL is a goal beyond the grid.
///
/// # Safety
/// `goal`: NULL or one readable `svin_cell`.
pub(crate) unsafe fn goal_of(goal: *const SvinCell) -> Goal {
    if goal.is_null() {
        Goal::Beyond
    } else {
        // SAFETY: non-null, so one readable `svin_cell` (caller contract); read unaligned,
        // so no alignment is asked of the caller.
        Goal::Cell(unsafe { goal.read_unaligned() }.into())
    }
}

/// Checks `ws` and writes one value read from its last plan to `*out`.
///
/// # Safety
/// `ws` as documented on the query calls; `out` NULL or valid for one write.
unsafe fn query<T>(
    ws: *const c_void,
    out: *mut T,
    get: impl FnOnce(View<'_>) -> Result<T, SvinStatus>,
) -> SvinStatus {
    // SAFETY: forwarded contract.
    let r = unsafe { workspace::workspace_view(ws).and_then(get) };
    // SAFETY: forwarded contract.
    status_of(r.and_then(|v| unsafe { memory::write_out(out, v) }))
}

/// The two maps of numbers a query or copy reads.
#[derive(Clone, Copy)]
enum Map {
    Reward,
    Value,
}

impl Map {
    fn at<S: Scalar>(self, v: PlanView<'_, S>, c: Cell) -> Result<S, PlanError> {
        match self {
            Map::Reward => v.reward(c),
            Map::Value => v.value(c),
        }
    }
    fn copy<S: Scalar>(self, v: PlanView<'_, S>, out: &mut [S]) -> Result<(), PlanError> {
        match self {
            Map::Reward => v.copy_reward_map(out),
            Map::Value => v.copy_value_map(out),
        }
    }
}

/// R or V_k at `cell` as the 32 bits the C caller gets (`float` bits or raw Q16.16), for the
/// backend `q16` names: the one path of `svin_{reward,value}_{f32,q16}`.
///
/// # Safety
/// `ws` as documented on `svin_reward_f32`.
// Not inlined: one copy serves the four calls (flash of the C layer).
#[inline(never)]
unsafe fn number_bits(
    ws: *const c_void,
    cell: SvinCell,
    map: Map,
    q16: bool,
) -> Result<u32, SvinStatus> {
    let c = cell.into();
    // SAFETY: forwarded contract.
    match (unsafe { workspace::workspace_view(ws)? }, q16) {
        (View::F32(v), false) => Ok(map.at(v, c)?.to_bits()),
        (View::Q16(v), true) => Ok(map.at(v, c)?.to_bits() as u32),
        _ => Err(SvinStatus::WrongKind),
    }
}

/// Writes a query's 32 bits to the caller's `float` or `int32_t` (same size and alignment).
///
/// # Safety
/// `out` NULL or valid for one 4-byte write.
// Not inlined: one copy serves the four calls (flash of the C layer).
#[inline(never)]
unsafe fn write_bits(out: *mut u32, bits: Result<u32, SvinStatus>) -> SvinStatus {
    // SAFETY: forwarded contract.
    status_of(bits.and_then(|b| unsafe { memory::write_out(out, b) }))
}

/// R(cell) of the last plan, f32 kinds. Errors: NULL_POINTER, MISALIGNED, BAD_WORKSPACE,
/// WRONG_KIND, NOT_PLANNED, CELL_OUT_OF_BOUNDS.
///
/// # Safety
/// `ws`: NULL or a buffer set up by `svin_workspace_init`, written by no call meanwhile;
/// `out`: NULL or valid for one write (the same holds for every query call).
#[no_mangle]
pub unsafe extern "C" fn svin_reward_f32(
    ws: *const c_void,
    cell: SvinCell,
    out: *mut f32,
) -> SvinStatus {
    // SAFETY: forwarded contract.
    unsafe { write_bits(out.cast(), number_bits(ws, cell, Map::Reward, false)) }
}

/// R(cell) of the last plan, Q16.16 kinds (raw). Errors as `svin_reward_f32`.
///
/// # Safety
/// As `svin_reward_f32`.
#[no_mangle]
pub unsafe extern "C" fn svin_reward_q16(
    ws: *const c_void,
    cell: SvinCell,
    out: *mut i32,
) -> SvinStatus {
    // SAFETY: forwarded contract.
    unsafe { write_bits(out.cast(), number_bits(ws, cell, Map::Reward, true)) }
}

/// V_k(cell) of the last plan, f32 kinds. Errors as `svin_reward_f32`.
///
/// # Safety
/// As `svin_reward_f32`.
#[no_mangle]
pub unsafe extern "C" fn svin_value_f32(
    ws: *const c_void,
    cell: SvinCell,
    out: *mut f32,
) -> SvinStatus {
    // SAFETY: forwarded contract.
    unsafe { write_bits(out.cast(), number_bits(ws, cell, Map::Value, false)) }
}

/// V_k(cell) of the last plan, Q16.16 kinds (raw). Errors as `svin_reward_f32`.
///
/// # Safety
/// As `svin_reward_f32`.
#[no_mangle]
pub unsafe extern "C" fn svin_value_q16(
    ws: *const c_void,
    cell: SvinCell,
    out: *mut i32,
) -> SvinStatus {
    // SAFETY: forwarded contract.
    unsafe { write_bits(out.cast(), number_bits(ws, cell, Map::Value, true)) }
}

/// Q_k(cell, .) into `*out`: the one path of `svin_q_values_{f32,q16}`.
///
/// # Safety
/// As `svin_reward_f32`.
unsafe fn q_values_at<S: CScalar>(ws: *const c_void, cell: SvinCell, out: *mut S::Q) -> SvinStatus {
    // SAFETY: forwarded contract.
    unsafe {
        query(ws, out, |w| {
            Ok(S::q_to_c(S::pick(w)?.q_values(cell.into())?))
        })
    }
}

/// Q_k(cell, .) of the last plan, f32 kinds. Errors as `svin_reward_f32`.
///
/// # Safety
/// As `svin_reward_f32`.
#[no_mangle]
pub unsafe extern "C" fn svin_q_values_f32(
    ws: *const c_void,
    cell: SvinCell,
    out: *mut SvinQF32,
) -> SvinStatus {
    // SAFETY: forwarded contract.
    unsafe { q_values_at::<f32>(ws, cell, out) }
}

/// Q_k(cell, .) of the last plan, Q16.16 kinds (raw). Errors as `svin_reward_f32`.
///
/// # Safety
/// As `svin_reward_f32`.
#[no_mangle]
pub unsafe extern "C" fn svin_q_values_q16(
    ws: *const c_void,
    cell: SvinCell,
    out: *mut SvinQQ16,
) -> SvinStatus {
    // SAFETY: forwarded contract.
    unsafe { q_values_at::<I16F16>(ws, cell, out) }
}

/// Greedy action (0..=8: stay, N, NE, E, SE, S, SW, W, NW) at `cell`, any kind. Errors: NULL_POINTER,
/// MISALIGNED, BAD_WORKSPACE, NOT_PLANNED, CELL_OUT_OF_BOUNDS.
///
/// # Safety
/// As `svin_reward_f32`.
#[no_mangle]
pub unsafe extern "C" fn svin_greedy_action(
    ws: *const c_void,
    cell: SvinCell,
    out: *mut u8,
) -> SvinStatus {
    // SAFETY: forwarded contract.
    unsafe { query(ws, out, |w| Ok(w.policy().greedy_action(cell.into())?)) }
}

/// Checks `ws` and the length of a map copy: the view of the last plan, if `len` is its
/// height * width. A wrong length is refused before any slice is made of the caller's buffer.
///
/// # Safety
/// `ws` as documented on the copy calls.
// Not inlined: one copy serves every copy call (flash of the C layer).
#[inline(never)]
unsafe fn copy_source<'a>(ws: *const c_void, len: usize) -> Result<View<'a>, SvinStatus> {
    // SAFETY: forwarded contract.
    let w = unsafe { workspace::workspace_view(ws)? };
    let (h, wd) = w.policy().grid()?;
    if len != h.saturating_mul(wd) {
        return Err(SvinStatus::OutputSize);
    }
    Ok(w)
}

/// Copies the reward or value map into the caller's `float` or raw Q16.16 array, for the
/// backend `q16` names: the one path of `svin_copy_{reward,value}_map_{f32,q16}`.
///
/// # Safety
/// As `svin_copy_reward_map_f32`, `out` valid for `len` 4-byte writes.
// Not inlined: one copy serves the four calls (flash of the C layer).
#[inline(never)]
unsafe fn copy_numbers(
    ws: *const c_void,
    map: Map,
    out: *mut u32,
    len: usize,
    q16: bool,
) -> SvinStatus {
    // SAFETY: forwarded contract.
    let r = unsafe { copy_source(ws, len) }.and_then(|w| match (w, q16) {
        // SAFETY (both arms): forwarded contract; f32 and I16F16 have the size and alignment
        // of u32 (asserted in types.rs) and are valid for every bit pattern.
        (View::F32(v), false) => Ok(map.copy(v, unsafe { memory::slice_out(out.cast(), len)? })?),
        (View::Q16(v), true) => Ok(map.copy(v, unsafe { memory::slice_out(out.cast(), len)? })?),
        // The array is checked before the backend, as on the matching one.
        _ => memory::check_array(out, len).and(Err(SvinStatus::WrongKind)),
    });
    status_of(r)
}

/// Copies the reward map of the last plan (row-major, `len` = height * width), f32 kinds.
/// Errors: NULL_POINTER, MISALIGNED, BAD_LENGTH, BAD_WORKSPACE, WRONG_KIND, NOT_PLANNED,
/// OUTPUT_SIZE.
///
/// # Safety
/// `ws`: NULL or a buffer set up by `svin_workspace_init`, written by no call meanwhile;
/// `out`: NULL or valid for `len` writes, not overlapping `ws` (same for every copy call).
#[no_mangle]
pub unsafe extern "C" fn svin_copy_reward_map_f32(
    ws: *const c_void,
    out: *mut f32,
    len: usize,
) -> SvinStatus {
    // SAFETY: forwarded contract.
    unsafe { copy_numbers(ws, Map::Reward, out.cast(), len, false) }
}

/// Copies the reward map, Q16.16 kinds (raw). Errors as `svin_copy_reward_map_f32`.
///
/// # Safety
/// As `svin_copy_reward_map_f32`.
#[no_mangle]
pub unsafe extern "C" fn svin_copy_reward_map_q16(
    ws: *const c_void,
    out: *mut i32,
    len: usize,
) -> SvinStatus {
    // SAFETY: forwarded contract.
    unsafe { copy_numbers(ws, Map::Reward, out.cast(), len, true) }
}

/// Copies V_k of the last plan (row-major), f32 kinds. Errors as `svin_copy_reward_map_f32`.
///
/// # Safety
/// As `svin_copy_reward_map_f32`.
#[no_mangle]
pub unsafe extern "C" fn svin_copy_value_map_f32(
    ws: *const c_void,
    out: *mut f32,
    len: usize,
) -> SvinStatus {
    // SAFETY: forwarded contract.
    unsafe { copy_numbers(ws, Map::Value, out.cast(), len, false) }
}

/// Copies V_k, Q16.16 kinds (raw). Errors as `svin_copy_reward_map_f32`.
///
/// # Safety
/// As `svin_copy_reward_map_f32`.
#[no_mangle]
pub unsafe extern "C" fn svin_copy_value_map_q16(
    ws: *const c_void,
    out: *mut i32,
    len: usize,
) -> SvinStatus {
    // SAFETY: forwarded contract.
    unsafe { copy_numbers(ws, Map::Value, out.cast(), len, true) }
}

/// Copies the greedy policy map (action 0..=8 per cell, row-major), any kind. Errors as
/// `svin_copy_reward_map_f32` except WRONG_KIND.
///
/// # Safety
/// As `svin_copy_reward_map_f32`.
#[no_mangle]
pub unsafe extern "C" fn svin_copy_policy_map(
    ws: *const c_void,
    out: *mut u8,
    len: usize,
) -> SvinStatus {
    // SAFETY: forwarded contract.
    let r = unsafe { copy_source(ws, len) }.and_then(|w| {
        // SAFETY: forwarded contract.
        let dst = unsafe { memory::slice_out(out, len)? };
        Ok(w.policy().copy_policy_map(dst)?)
    });
    status_of(r)
}

/// Follows the greedy policy of the last plan from `start`, writing the visited cells (start
/// first) into `path`: at most `min(max_len, path_cap, SVIN_MAX_PATH)` cells. Stops at the
/// goal (REACHED), at a "stay" action (BLOCKED), before revisiting a cell (LOOP) or when full
/// (MAX_LENGTH). Errors: NULL_POINTER, MISALIGNED, BAD_LENGTH, BAD_WORKSPACE, NOT_PLANNED,
/// CELL_OUT_OF_BOUNDS.
///
/// # Safety
/// `ws`: NULL or a buffer set up by `svin_workspace_init`, written by no call meanwhile;
/// `path`: NULL or valid for `path_cap` writes; `result`: NULL or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn svin_rollout(
    ws: *const c_void,
    start: SvinCell,
    max_len: usize,
    path: *mut SvinCell,
    path_cap: usize,
    result: *mut SvinRolloutResult,
) -> SvinStatus {
    // The checks and the call, with `?` (the C function returns their status).
    let r = (|| -> Result<(), SvinStatus> {
        // SAFETY: forwarded contract.
        let (ws, dst) = unsafe {
            (
                workspace::workspace_view(ws)?,
                // Only the part of the path buffer the rollout may fill.
                memory::cells_out(path, max_len.min(path_cap).min(SVIN_MAX_PATH))?,
            )
        };
        if result.is_null() {
            return Err(SvinStatus::NullPointer);
        }
        let limit = dst.len();
        let mut cells = heapless::Vec::<Cell, SVIN_MAX_PATH>::new();
        let outcome = ws.policy().rollout(start.into(), limit, &mut cells)?;
        // The rollout wrote at most `limit` = `dst.len()` cells.
        let n = cells.len().min(limit);
        if let (Some(d), Some(c)) = (dst.get_mut(..n), cells.get(..n)) {
            d.copy_from_slice(c);
        }
        let value = SvinRolloutResult {
            len: cells.len(),
            outcome: outcome.into(),
        };
        // SAFETY: forwarded contract.
        unsafe { memory::write_out(result, value) }
    })();
    status_of(r)
}
