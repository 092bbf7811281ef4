//! Every C function of svin-ffi, called as C firmware would, on inputs hidden from the
//! optimizer: the no-panic proof covers the C ABI too.

use core::ffi::c_void;
use core::hint::black_box;
use core::ptr::addr_of_mut;

use svin_ffi::*;

/// One workspace buffer for every kind (as the C test uses it) and one model storage.
static mut WS: [u64; SVIN_WS_TERRAIN_SIZE / 8] = [0; SVIN_WS_TERRAIN_SIZE / 8];
static mut MODEL: SvinModel = SvinModel {
    opaque: [0; SVIN_MODEL_WORDS],
};
static mut MAP_OUT: [f32; 64 * 64] = [0.0; 64 * 64];
static mut POLICY_OUT: [u8; 64 * 64] = [0; 64 * 64];

/// Parses, plans (kind, grid and cells opaque) and reads every output through the C ABI.
pub fn exercise(model_bytes: &[u8], layers: &[f32]) {
    let ws = addr_of_mut!(WS).cast::<c_void>();
    let model = addr_of_mut!(MODEL);
    let map_out = addr_of_mut!(MAP_OUT).cast::<f32>();
    let policy_out = addr_of_mut!(POLICY_OUT).cast::<u8>();
    let cell = SvinCell {
        row: black_box(3),
        col: black_box(7),
    };
    let n = black_box(64 * 64);
    let mut report = SvinPlanReport::default();
    let mut config = SvinModelConfig::default();
    let (mut f, mut q, mut a) = (0f32, 0i32, 0u8);
    let (mut qf, mut qq) = (SvinQF32::default(), SvinQQ16::default());
    let mut path = [SvinCell::default(); 64];
    let mut roll = SvinRolloutResult {
        len: 0,
        outcome: SvinOutcome::Reached,
    };
    let map = SvinMap {
        layers: black_box(layers.as_ptr()),
        layers_len: black_box(layers.len()),
        height: black_box(64),
        width: black_box(64),
    };
    let opts = SvinPlanOptions {
        early_stop: black_box(1),
        early_stop_tol: black_box(0.001),
    };
    // SAFETY: every pointer is NULL-free and points to memory of the stated size that
    // nothing else uses (the statics are only used here, once); the model bytes are static.
    unsafe {
        black_box(svin_model_parse(
            model,
            model_bytes.as_ptr(),
            model_bytes.len(),
        ));
        black_box(svin_model_info(model, &mut config));
        black_box(svin_model_check_kind(model, black_box(4)));
        let kind = black_box(3);
        black_box(svin_workspace_layout(kind));
        black_box(svin_workspace_init(ws, SVIN_WS_TERRAIN_SIZE, kind));
        black_box(svin_plan(
            ws,
            model,
            &map,
            cell,
            black_box(&opts),
            &mut report,
        ));
        // The sliced plan: begin (border values opaque), slices of an opaque budget, progress.
        let mut progress = SvinPlanProgress::default();
        let border = black_box(layers.as_ptr());
        let blen = black_box(260);
        black_box(svin_plan_begin(
            ws,
            model,
            &map,
            border,
            blen,
            black_box(&cell),
            black_box(&opts),
            &mut progress,
        ));
        while black_box(progress.done) == 0 {
            let budget = black_box(3);
            if svin_plan_advance(ws, model, &map, border, blen, budget, &mut progress)
                != SvinStatus::Ok
            {
                break;
            }
        }
        black_box(svin_plan_progress(ws, &mut progress));
        black_box(&progress);
        black_box(svin_reward_f32(ws, cell, &mut f));
        black_box(svin_reward_q16(ws, cell, &mut q));
        black_box(svin_value_f32(ws, cell, &mut f));
        black_box(svin_value_q16(ws, cell, &mut q));
        black_box(svin_q_values_f32(ws, cell, &mut qf));
        black_box(svin_q_values_q16(ws, cell, &mut qq));
        black_box(svin_greedy_action(ws, cell, &mut a));
        black_box(svin_copy_reward_map_f32(ws, map_out, n));
        black_box(svin_copy_reward_map_q16(ws, map_out.cast(), n));
        black_box(svin_copy_value_map_f32(ws, map_out, n));
        black_box(svin_copy_value_map_q16(ws, map_out.cast(), n));
        black_box(svin_copy_policy_map(ws, policy_out, n));
        black_box(svin_rollout(
            ws,
            cell,
            black_box(400),
            path.as_mut_ptr(),
            64,
            &mut roll,
        ));
        black_box(svin_error_message(black_box(62)));
        black_box(svin_version());
    }
    black_box((&report, &config, f, q, a, &qf, &qq, &path, &roll));
}

/// The same work as [`exercise`] through the Rust API (the four workspace kinds, core's map
/// copies): built instead of it with `--features locate,measure-direct`, so that the flash
/// of the C layer is the `.text` difference of the `measure-ffi` and `measure-direct`
/// builds.
#[cfg(feature = "measure-direct")]
pub fn exercise_direct(model_bytes: &[u8], layers: &[f32]) {
    use svin_core::Model;
    use svin_ffi::kinds::{GridWorldF32, GridWorldQ16, TerrainF32, TerrainQ16};
    static mut GW_F32: GridWorldF32 = GridWorldF32::new();
    static mut GW_Q16: GridWorldQ16 = GridWorldQ16::new();
    static mut T_F32: TerrainF32 = TerrainF32::new();
    static mut T_Q16: TerrainQ16 = TerrainQ16::new();
    let Ok(model) = Model::parse(model_bytes) else {
        return;
    };
    black_box((model.config(), model.line_rows()));
    black_box(model.check_capacity(TerrainQ16::CAPACITY));
    // SAFETY: the only references to these statics, taken once.
    unsafe {
        match black_box(3u32) {
            1 => direct(&mut *addr_of_mut!(GW_F32), &model, layers),
            2 => direct(&mut *addr_of_mut!(GW_Q16), &model, layers),
            3 => direct(&mut *addr_of_mut!(T_F32), &model, layers),
            _ => direct(&mut *addr_of_mut!(T_Q16), &model, layers),
        }
    }
}

#[cfg(feature = "measure-direct")]
fn direct<S: svin_core::Scalar, const H: usize, const W: usize, const L: usize>(
    ws: &mut svin_core::Workspace<S, H, W, L>,
    model: &svin_core::Model<'_>,
    layers: &[f32],
) {
    use svin_core::{Cell, MapInput, PlanOptions};
    let map = MapInput::new(black_box(64), black_box(64), black_box(layers));
    let opts = PlanOptions {
        early_stop_tol: black_box(Some(0.001)),
    };
    let at = Cell::new(black_box(3), black_box(7));
    let _ = black_box(ws.plan(model, &map, at, &opts));
    if ws.plan_begin(model, &map, at, &opts).is_ok() {
        while let Ok(p) = ws.plan_advance(model, &map, black_box(3)) {
            if p.is_done() {
                break;
            }
        }
    }
    let _ = black_box(ws.plan_progress());
    let _ = black_box((
        ws.reward(at),
        ws.value(at),
        ws.q_values(at),
        ws.greedy_action(at),
    ));
    let mut out = [S::ZERO; 64 * 64];
    let n = black_box(64 * 64);
    let _ = black_box(ws.copy_reward_map(&mut out[..n]));
    let _ = black_box(ws.copy_value_map(&mut out[..n]));
    black_box(&out);
    // SAFETY: the only reference to this static, taken once.
    let policy = unsafe { &mut *addr_of_mut!(POLICY_OUT) };
    let _ = black_box(ws.copy_policy_map(&mut policy[..n]));
    let mut path: heapless::Vec<Cell, 64> = heapless::Vec::new();
    let _ = black_box(ws.policy().rollout(at, black_box(400), &mut path));
    black_box(&path);
}
