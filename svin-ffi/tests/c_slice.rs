//! Sliced planning through the C functions: `svin_plan_begin` + `svin_plan_advance` give the
//! bits of `svin_plan` for several slicings and both backends (with border values and early
//! stop too), and misuse gets its status code. Small grids, so the file also runs under Miri.

use core::ffi::c_void;
use core::ptr::{null, null_mut};

use svin_ffi::*;

static GRID_MODEL: &[u8] = include_bytes!("../../weights/gridworld-svin.svin");

/// 8-byte aligned caller memory.
struct Buf(Vec<u64>);

impl Buf {
    fn ptr(&mut self) -> *mut c_void {
        self.0.as_mut_ptr().cast()
    }
}

fn model() -> Box<SvinModel> {
    let mut m = Box::new(SvinModel {
        opaque: [0; SVIN_MODEL_WORDS],
    });
    let s = unsafe { svin_model_parse(&mut *m, GRID_MODEL.as_ptr(), GRID_MODEL.len()) };
    assert_eq!(s, SvinStatus::Ok);
    m
}

fn workspace(kind: SvinWorkspaceKind) -> Buf {
    let mut b = Buf(vec![0; SVIN_WS_GRID_WORLD_SIZE / 8 + 1]);
    let len = b.0.len() * 8;
    assert_eq!(
        unsafe { svin_workspace_init(b.ptr(), len, kind as u32) },
        SvinStatus::Ok
    );
    b
}

/// A 6x5 map with a few obstacles, its border values, and the map struct.
fn map() -> (Vec<f32>, Vec<f32>) {
    let layers = (0..30).map(|i| f32::from(i % 7 == 3)).collect();
    let border = (0..2 * (6 + 5) + 4).map(|i| -(i as f32) * 0.25).collect();
    (layers, border)
}

fn svin_map(layers: &[f32]) -> SvinMap {
    SvinMap {
        layers: layers.as_ptr(),
        layers_len: layers.len(),
        height: 6,
        width: 5,
    }
}

/// Value and policy bits of the last plan in `ws`.
fn results(ws: &mut Buf, q16: bool) -> (Vec<u32>, Vec<u8>) {
    let mut values = vec![0u32; 30];
    let mut policy = vec![0u8; 30];
    unsafe {
        let s = if q16 {
            svin_copy_value_map_q16(ws.ptr(), values.as_mut_ptr().cast(), 30)
        } else {
            svin_copy_value_map_f32(ws.ptr(), values.as_mut_ptr().cast(), 30)
        };
        assert_eq!(s, SvinStatus::Ok);
        assert_eq!(
            svin_copy_policy_map(ws.ptr(), policy.as_mut_ptr(), 30),
            SvinStatus::Ok
        );
    }
    (values, policy)
}

#[test]
fn sliced_plan_is_the_one_shot_plan() {
    let m = model();
    let (layers, border) = map();
    let map = svin_map(&layers);
    let goal = SvinCell { row: 5, col: 0 };
    for kind in [
        SvinWorkspaceKind::GridWorldF32,
        SvinWorkspaceKind::GridWorldQ16,
    ] {
        let q16 = kind == SvinWorkspaceKind::GridWorldQ16;
        for (b, tol) in [
            (null(), 0.0f32),
            (border.as_ptr(), 0.0),
            (border.as_ptr(), 0.05),
        ] {
            let opts = SvinPlanOptions {
                early_stop: u8::from(tol > 0.0),
                early_stop_tol: tol,
            };
            let blen = if b.is_null() { 0 } else { border.len() };
            let mut one = workspace(kind);
            let mut want = SvinPlanReport::default();
            let s =
                unsafe { svin_plan_border(one.ptr(), &*m, &map, b, blen, &goal, &opts, &mut want) };
            assert_eq!(s, SvinStatus::Ok);
            let want_maps = results(&mut one, q16);
            for budget in [1u32, 2, 7, u32::MAX] {
                let mut ws = workspace(kind);
                let mut p = SvinPlanProgress::default();
                unsafe {
                    let s = svin_plan_begin(ws.ptr(), &*m, &map, b, blen, &goal, &opts, &mut p);
                    assert_eq!(s, SvinStatus::Ok);
                    assert_eq!((p.steps, p.done), (0, 0));
                    // No plan until it is done.
                    let mut out = 0u8;
                    assert_eq!(
                        svin_greedy_action(ws.ptr(), goal, &mut out),
                        SvinStatus::NotPlanned
                    );
                    while p.done == 0 {
                        let before = p.steps;
                        let s = svin_plan_advance(ws.ptr(), &*m, &map, b, blen, budget, &mut p);
                        assert_eq!(s, SvinStatus::Ok);
                        assert!(p.steps - before <= budget && p.steps <= p.steps_max);
                    }
                    let mut again = SvinPlanProgress::default();
                    assert_eq!(svin_plan_progress(ws.ptr(), &mut again), SvinStatus::Ok);
                    assert_eq!(again, p);
                }
                assert_eq!(p.report, want);
                assert_eq!(results(&mut ws, q16), want_maps, "budget {budget}");
            }
        }
    }
}

#[test]
fn misuse_gets_its_status() {
    let m = model();
    let (layers, border) = map();
    let map = svin_map(&layers);
    let other_layers = layers.clone();
    let other = svin_map(&other_layers);
    let goal = SvinCell { row: 0, col: 0 };
    let mut ws = workspace(SvinWorkspaceKind::GridWorldQ16);
    let mut p = SvinPlanProgress::default();
    unsafe {
        let w = ws.ptr();
        assert_eq!(
            svin_plan_advance(w, &*m, &map, null(), 0, 1, &mut p),
            SvinStatus::NotBegun
        );
        assert_eq!(svin_plan_progress(w, &mut p), SvinStatus::NotBegun);
        assert_eq!(svin_plan_progress(null(), &mut p), SvinStatus::NullPointer);
        let s = svin_plan_begin(w, &*m, &map, null(), 0, &goal, null(), null_mut());
        assert_eq!(s, SvinStatus::Ok);
        assert_eq!(svin_plan_progress(w, null_mut()), SvinStatus::NullPointer);
        // Another map, or border values the plan did not begin with.
        let s = svin_plan_advance(w, &*m, &other, null(), 0, 1, &mut p);
        assert_eq!(s, SvinStatus::InputsChanged);
        let s = svin_plan_begin(w, &*m, &map, null(), 0, &goal, null(), null_mut());
        assert_eq!(s, SvinStatus::Ok);
        let s = svin_plan_advance(w, &*m, &map, border.as_ptr(), border.len(), 1, &mut p);
        assert_eq!(s, SvinStatus::InputsChanged);
        assert_eq!(
            svin_plan_advance(w, &*m, &map, null(), 0, 1, &mut p),
            SvinStatus::NotBegun
        );
        // Begin checks as svin_plan does.
        let far = SvinCell { row: 6, col: 0 };
        let s = svin_plan_begin(w, &*m, &map, null(), 0, &far, null(), &mut p);
        assert_eq!(s, SvinStatus::GoalOutOfBounds);
        let s = svin_plan_begin(w, &*m, &map, border.as_ptr(), 3, &goal, null(), &mut p);
        assert_eq!(s, SvinStatus::BorderSize);
        let s = svin_plan_begin(w, &*m, &map, null(), 0, null(), null(), &mut p);
        assert_eq!(s, SvinStatus::MissingBorder);
        assert_eq!(
            svin_plan_advance(w, &*m, &map, null(), 0, 1, &mut p),
            SvinStatus::NotBegun
        );
        let msg = core::ffi::CStr::from_ptr(svin_error_message(SvinStatus::InputsChanged as i32));
        assert!(msg.to_str().unwrap().contains("another model or map"));
    }
}
