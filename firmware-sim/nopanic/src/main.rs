//! Link-time proof that svin-core has no panic path.
//!
//! This binary calls `Model::parse`, `Workspace::plan` and the sliced plan
//! (`plan_begin`, `plan_advance`, `plan_progress`) on both backends, the
//! output queries and the rollout (`PolicyView::rollout`), plus the golden-file parser,
//! runner, digest and comparison, on inputs hidden from the optimizer by
//! `core::hint::black_box`, and every C function of svin-ffi (`ffi.rs`). Its `#[panic_handler]` calls
//! `svin_core_panic_path_reached`, a function that exists nowhere: if any
//! panic path survives optimisation, the panic handler is referenced and the
//! link fails with an undefined symbol. A successful release link of this
//! crate is the proof; it is never run.
//!
//! `cargo build --release` (in this folder; target thumbv7em-none-eabihf).
#![no_std]
#![no_main]

use core::hint::black_box;

use cortex_m_rt::entry;

mod ffi;
use svin_core::{Cell, MapInput, Model, PlanBound, PlanOptions, I16F16};
use svin_ffi::kinds::{TerrainF32, TerrainQ16};
use svin_golden::{self as golden, GoldenFile, GoldenRunner};

#[cfg(not(feature = "locate"))]
extern "C" {
    /// Deliberately undefined: referencing it breaks the link.
    fn svin_core_panic_path_reached() -> !;
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    // SAFETY: never called when the proof holds; the link fails otherwise.
    unsafe { svin_core_panic_path_reached() }
}

static mut WS_F32: TerrainF32 = TerrainF32::new();
static mut WS_Q16: TerrainQ16 = TerrainQ16::new();
static mut RUNNER: GoldenRunner = GoldenRunner::new();

/// Stand-ins for uplinked bytes and sensor maps: their contents (and, through
/// `black_box`, their addresses and lengths) are unknown at compile time.
static BLOB: [u8; 4096] = [0; 4096];
static MAPS: [f32; 4 * 64 * 64] = [0.0; 4 * 64 * 64];

/// Plans, queries and rolls out on one workspace with opaque inputs.
fn exercise<S: svin_core::Scalar, const H: usize, const W: usize, const L: usize>(
    ws: &mut svin_core::Workspace<S, H, W, L>,
    model: &Model<'_>,
) {
    let layers = MAPS.get(..black_box(3 * 64 * 64)).unwrap_or(&[]);
    let map = MapInput::new(black_box(64), black_box(64), black_box(layers));
    let goal = Cell::new(black_box(5), black_box(60));
    let opts = PlanOptions {
        early_stop_tol: black_box(Some(0.001)),
    };
    let _ = black_box(ws.plan(model, &map, goal, &opts));
    // The sliced plan, with border values and slices of an opaque budget.
    let border = MAPS.get(..black_box(260)).unwrap_or(&[]);
    let bordered = map.with_border(border);
    if ws.plan_begin(model, &bordered, goal, &opts).is_ok() {
        while let Ok(p) = ws.plan_advance(model, &bordered, black_box(5)) {
            if p.is_done() {
                break;
            }
        }
    }
    let _ = black_box(ws.plan_progress());
    let at = Cell::new(black_box(63), black_box(0));
    let _ = black_box(ws.reward(at));
    let _ = black_box(ws.value(at));
    let _ = black_box(ws.q_values(at));
    let _ = black_box(ws.greedy_action(at));
    let _ = black_box(ws.grid());
    let _ = black_box(ws.goal());
    // The worst-case bound of an opaque grid and opaque costs.
    let b = model.plan_bound::<I16F16>(black_box(64), black_box(64), black_box(true));
    let c = black_box(svin_core::StepCosts {
        begin: (1, 2, 3),
        net: (3, 4, 5),
        net_column: 6,
        prepare: (5, 6, 7),
        sweep: (7, 8, 9),
        policy: (9, 10, 11),
    });
    black_box((
        b.plan_cost(&c),
        b.slice_cost(&c, black_box(4)),
        b.step_costs(&c),
    ));
    let _ = black_box(PlanBound::new(
        &[(3, 16, 5)],
        2,
        black_box(150),
        (64, 64),
        false,
        black_box(8),
    ));
    let mut path: heapless::Vec<Cell, 512> = heapless::Vec::new();
    let _ = black_box(ws.policy().rollout(at, black_box(400), &mut path));
    black_box(&path);
}

#[entry]
fn main() -> ! {
    // SAFETY: the only references to these statics, taken once.
    let (ws_f32, ws_q16, runner) = unsafe {
        (
            &mut *core::ptr::addr_of_mut!(WS_F32),
            &mut *core::ptr::addr_of_mut!(WS_Q16),
            &mut *core::ptr::addr_of_mut!(RUNNER),
        )
    };
    let split = black_box(2048).min(BLOB.len());
    let (model_bytes, golden_bytes) = black_box(BLOB.split_at(split));
    let layers = MAPS.get(..black_box(3 * 64 * 64)).unwrap_or(&[]);
    #[cfg(not(feature = "measure-direct"))]
    ffi::exercise(model_bytes, layers);
    #[cfg(feature = "measure-direct")]
    ffi::exercise_direct(model_bytes, layers);
    #[cfg(not(any(feature = "measure-ffi", feature = "measure-direct")))]
    if let Ok(model) = Model::parse(model_bytes) {
        exercise(ws_f32, &model);
        exercise(ws_q16, &model);
        if let Ok(file) = GoldenFile::parse(golden_bytes) {
            for case in &file.cases {
                if let Ok(out) = runner.run(&model, case) {
                    black_box(golden::digest(&out));
                    let _ = black_box(golden::compare(case, &out));
                }
            }
        }
    }
    loop {
        cortex_m::asm::wfi();
    }
}

/// With `--features locate`: lets the binary link so the call sites of the
/// panic machinery can be found in its disassembly.
///
/// # Safety
///
/// Always safe to call (it spins forever); `unsafe` only to match the
/// declaration the proof build uses.
#[cfg(feature = "locate")]
#[no_mangle]
pub unsafe extern "C" fn svin_core_panic_path_reached() -> ! {
    loop {
        cortex_m::asm::nop();
    }
}
