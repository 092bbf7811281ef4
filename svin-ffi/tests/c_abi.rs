//! The C functions called as C would: each bad-argument class gets its status code, and a
//! good plan through the C ABI gives the same bits as the Rust API. Small grids, so the file
//! also runs under Miri (`cargo +nightly miri test -p svin-ffi --test c_abi`).

use core::ffi::{c_void, CStr};
use core::ptr::{null, null_mut};

use svin_core::{Cell, MapInput, Model, PlanOptions};
use svin_ffi::kinds::{GridWorldF32, GridWorldQ16};
use svin_ffi::*;

static GRID_MODEL: &[u8] = include_bytes!("../../weights/gridworld-svin.svin");
static TERRAIN_MODEL: &[u8] = include_bytes!("../../weights/terrain-vin.svin");

const GW_F32: u32 = SvinWorkspaceKind::GridWorldF32 as u32;
const GW_Q16: u32 = SvinWorkspaceKind::GridWorldQ16 as u32;

/// 8-byte aligned caller memory.
struct Buf(Vec<u64>);

impl Buf {
    fn new(bytes: usize) -> Self {
        Buf(vec![0; bytes.div_ceil(8) + 1])
    }
    fn ptr(&mut self) -> *mut c_void {
        self.0.as_mut_ptr().cast()
    }
    fn len(&self) -> usize {
        self.0.len() * 8
    }
}

fn model(bytes: &[u8]) -> Box<SvinModel> {
    let mut m = Box::new(SvinModel {
        opaque: [0; SVIN_MODEL_WORDS],
    });
    let s = unsafe { svin_model_parse(&mut *m, bytes.as_ptr(), bytes.len()) };
    assert_eq!(s, SvinStatus::Ok);
    m
}

fn workspace(kind: u32) -> Buf {
    let mut b = Buf::new(SVIN_WS_GRID_WORLD_SIZE);
    let len = b.len();
    assert_eq!(
        unsafe { svin_workspace_init(b.ptr(), len, kind) },
        SvinStatus::Ok
    );
    b
}

/// A 4x4 map with one obstacle.
fn map4() -> Vec<f32> {
    let mut m = vec![0.0f32; 16];
    m[5] = 1.0;
    m
}

fn plan4(ws: &mut Buf, m: &SvinModel, layers: &[f32]) -> SvinStatus {
    let map = SvinMap {
        layers: layers.as_ptr(),
        layers_len: layers.len(),
        height: 4,
        width: 4,
    };
    let goal = SvinCell { row: 3, col: 3 };
    unsafe { svin_plan(ws.ptr(), m, &map, goal, null(), null_mut()) }
}

fn cell(row: u16, col: u16) -> SvinCell {
    SvinCell { row, col }
}

#[test]
fn null_pointers() {
    let m = model(GRID_MODEL);
    let mut ws = workspace(GW_F32);
    let layers = map4();
    let mut out = 0f32;
    unsafe {
        assert_eq!(
            svin_model_parse(null_mut(), GRID_MODEL.as_ptr(), 9),
            SvinStatus::NullPointer
        );
        let mut fresh = SvinModel {
            opaque: [0; SVIN_MODEL_WORDS],
        };
        assert_eq!(
            svin_model_parse(&mut fresh, null(), 9),
            SvinStatus::NullPointer
        );
        assert_eq!(
            svin_workspace_init(null_mut(), 1 << 20, GW_F32),
            SvinStatus::NullPointer
        );
        let map = SvinMap {
            layers: null(),
            layers_len: 16,
            height: 4,
            width: 4,
        };
        assert_eq!(
            svin_plan(ws.ptr(), &*m, &map, cell(0, 0), null(), null_mut()),
            SvinStatus::NullPointer
        );
        assert_eq!(
            svin_plan(ws.ptr(), &*m, null(), cell(0, 0), null(), null_mut()),
            SvinStatus::NullPointer
        );
        assert_eq!(
            svin_plan(ws.ptr(), null(), null(), cell(0, 0), null(), null_mut()),
            SvinStatus::NullPointer
        );
        assert_eq!(
            svin_reward_f32(null(), cell(0, 0), &mut out),
            SvinStatus::NullPointer
        );
        assert_eq!(plan4(&mut ws, &m, &layers), SvinStatus::Ok);
        assert_eq!(
            svin_reward_f32(ws.ptr(), cell(0, 0), null_mut()),
            SvinStatus::NullPointer
        );
        assert_eq!(
            svin_copy_policy_map(ws.ptr(), null_mut(), 16),
            SvinStatus::NullPointer
        );
        let mut path = [SvinCell::default(); 8];
        assert_eq!(
            svin_rollout(ws.ptr(), cell(0, 0), 8, path.as_mut_ptr(), 8, null_mut()),
            SvinStatus::NullPointer
        );
        assert_eq!(svin_model_info(&*m, null_mut()), SvinStatus::NullPointer);
    }
}

#[test]
fn model_info_states_the_input_units_and_layer_kinds() {
    let mut info = SvinModelConfig::default();
    let t = model(TERRAIN_MODEL);
    assert_eq!(unsafe { svin_model_info(&*t, &mut info) }, SvinStatus::Ok);
    assert_eq!(
        (info.grid_height, info.grid_width, info.map_channels),
        (64, 64, 2)
    );
    assert_eq!((info.cell_size_m, info.elevation_unit_m), (1.0, 10.0));
    let kinds = [
        SvinMapChannel::OrbitalImage as u32,
        SvinMapChannel::Elevation as u32,
    ];
    assert_eq!(info.map_channel_kinds[..2], kinds);
    assert!(info.map_channel_kinds[2..].iter().all(|&k| k == 0));
    let g = model(GRID_MODEL);
    assert_eq!(unsafe { svin_model_info(&*g, &mut info) }, SvinStatus::Ok);
    assert_eq!((info.cell_size_m, info.elevation_unit_m), (0.0, 0.0));
    assert_eq!(info.map_channel_kinds[0], SvinMapChannel::Obstacle as u32);
}

#[test]
fn misaligned_pointers() {
    let m = model(GRID_MODEL);
    let mut b = Buf::new(SVIN_WS_GRID_WORLD_SIZE + 8);
    let len = b.len();
    let odd = unsafe { b.ptr().cast::<u8>().add(4) };
    unsafe {
        assert_eq!(
            svin_workspace_init(odd.cast(), len - 8, GW_F32),
            SvinStatus::Misaligned
        );
        let mut storage = Buf::new(SVIN_MODEL_SIZE + 8);
        let bad_model = storage.ptr().cast::<u8>().add(4).cast::<SvinModel>();
        assert_eq!(
            svin_model_parse(bad_model, GRID_MODEL.as_ptr(), GRID_MODEL.len()),
            SvinStatus::Misaligned
        );
        assert_eq!(
            svin_model_check_kind(bad_model, GW_F32),
            SvinStatus::Misaligned
        );
    }
    let mut ws = workspace(GW_F32);
    let layers = map4();
    assert_eq!(plan4(&mut ws, &m, &layers), SvinStatus::Ok);
    let mut words = [0u32; 20];
    unsafe {
        let odd_f32 = words.as_mut_ptr().cast::<u8>().add(1).cast::<f32>();
        assert_eq!(
            svin_reward_f32(ws.ptr(), cell(0, 0), odd_f32),
            SvinStatus::Misaligned
        );
        assert_eq!(
            svin_copy_value_map_f32(ws.ptr(), odd_f32, 16),
            SvinStatus::Misaligned
        );
        let odd_layers = SvinMap {
            layers: odd_f32,
            layers_len: 16,
            height: 4,
            width: 4,
        };
        assert_eq!(
            svin_plan(ws.ptr(), &*m, &odd_layers, cell(3, 3), null(), null_mut()),
            SvinStatus::Misaligned
        );
    }
}

#[test]
fn short_buffer_and_bad_kind() {
    let need = svin_workspace_layout(GW_Q16);
    assert_eq!(need.align, SVIN_ALIGN);
    assert!(need.size <= SVIN_WS_GRID_WORLD_SIZE);
    assert_eq!(svin_workspace_layout(0), SvinLayout { size: 0, align: 0 });
    let mut b = Buf::new(need.size);
    unsafe {
        assert_eq!(
            svin_workspace_init(b.ptr(), need.size - 1, GW_Q16),
            SvinStatus::BufferTooSmall
        );
        assert_eq!(
            svin_workspace_init(b.ptr(), need.size, 0),
            SvinStatus::BadKind
        );
        assert_eq!(
            svin_workspace_init(b.ptr(), need.size, 99),
            SvinStatus::BadKind
        );
        assert_eq!(
            svin_workspace_init(b.ptr(), need.size, GW_Q16),
            SvinStatus::Ok
        );
        let terrain = SvinWorkspaceKind::TerrainF32 as u32;
        assert_eq!(
            svin_workspace_init(b.ptr(), need.size, terrain),
            SvinStatus::BufferTooSmall
        );
    }
}

#[test]
fn wrong_lengths() {
    let m = model(GRID_MODEL);
    let mut ws = workspace(GW_F32);
    let layers = map4();
    assert_eq!(plan4(&mut ws, &m, &layers[..15]), SvinStatus::MapSize);
    // A claimed length beyond the map is refused without reading past it.
    let long = SvinMap {
        layers: layers.as_ptr(),
        layers_len: 1 << 40,
        height: 4,
        width: 4,
    };
    let s = unsafe { svin_plan(ws.ptr(), &*m, &long, cell(3, 3), null(), null_mut()) };
    assert_eq!(s, SvinStatus::MapSize);
    assert_eq!(plan4(&mut ws, &m, &layers), SvinStatus::Ok);
    let mut out = [0f32; 16];
    let mut policy = [0u8; 16];
    unsafe {
        assert_eq!(
            svin_copy_reward_map_f32(ws.ptr(), out.as_mut_ptr(), 15),
            SvinStatus::OutputSize
        );
        assert_eq!(
            svin_copy_policy_map(ws.ptr(), policy.as_mut_ptr(), 17),
            SvinStatus::OutputSize
        );
        // Longer than the buffer: refused before the buffer is touched (Miri checks this).
        assert_eq!(
            svin_copy_reward_map_f32(ws.ptr(), out.as_mut_ptr(), usize::MAX / 2),
            SvinStatus::OutputSize
        );
        let mut fresh = SvinModel {
            opaque: [0; SVIN_MODEL_WORDS],
        };
        let s = svin_model_parse(&mut fresh, GRID_MODEL.as_ptr(), usize::MAX);
        assert_eq!(s, SvinStatus::BadLength);
        assert_eq!(
            svin_model_parse(&mut fresh, GRID_MODEL.as_ptr(), 8),
            SvinStatus::ModelTooShort
        );
    }
}

#[test]
fn unparsed_or_garbage_model() {
    let mut ws = workspace(GW_F32);
    let layers = map4();
    let zeroed = SvinModel {
        opaque: [0; SVIN_MODEL_WORDS],
    };
    let garbage = SvinModel {
        opaque: [0xA5A5_A5A5_A5A5_A5A5; SVIN_MODEL_WORDS],
    };
    assert_eq!(plan4(&mut ws, &zeroed, &layers), SvinStatus::BadModel);
    assert_eq!(plan4(&mut ws, &garbage, &layers), SvinStatus::BadModel);
    let mut info = SvinModelConfig::default();
    assert_eq!(
        unsafe { svin_model_info(&zeroed, &mut info) },
        SvinStatus::BadModel
    );
    // A failed parse over a good model leaves storage that is refused.
    let mut m = model(GRID_MODEL);
    let mut corrupt = GRID_MODEL.to_vec();
    corrupt[20] ^= 1;
    let s = unsafe { svin_model_parse(&mut *m, corrupt.as_ptr(), corrupt.len()) };
    assert_eq!(s, SvinStatus::ModelBadCrc);
    assert_eq!(plan4(&mut ws, &m, &layers), SvinStatus::BadModel);
    corrupt[0] = b'X';
    let s = unsafe { svin_model_parse(&mut *m, corrupt.as_ptr(), corrupt.len()) };
    assert_eq!(s, SvinStatus::ModelBadMagic);
}

#[test]
fn uninitialised_workspace_and_wrong_kind() {
    let m = model(GRID_MODEL);
    let layers = map4();
    let mut raw = Buf::new(SVIN_WS_GRID_WORLD_SIZE);
    assert_eq!(plan4(&mut raw, &m, &layers), SvinStatus::BadWorkspace);
    let mut out = 0f32;
    assert_eq!(
        unsafe { svin_value_f32(raw.ptr(), cell(0, 0), &mut out) },
        SvinStatus::BadWorkspace
    );
    let mut ws = workspace(GW_F32);
    assert_eq!(plan4(&mut ws, &m, &layers), SvinStatus::Ok);
    let (mut raw_q, mut q) = (0i32, SvinQQ16::default());
    let mut map = [0i32; 16];
    unsafe {
        assert_eq!(
            svin_reward_q16(ws.ptr(), cell(0, 0), &mut raw_q),
            SvinStatus::WrongKind
        );
        assert_eq!(
            svin_q_values_q16(ws.ptr(), cell(0, 0), &mut q),
            SvinStatus::WrongKind
        );
        assert_eq!(
            svin_copy_value_map_q16(ws.ptr(), map.as_mut_ptr(), 16),
            SvinStatus::WrongKind
        );
    }
    // The terrain model does not fit a grid-world workspace.
    let t = model(TERRAIN_MODEL);
    assert_eq!(
        unsafe { svin_model_check_kind(&*t, GW_F32) },
        SvinStatus::ModelGridTooLarge
    );
    assert_eq!(
        unsafe { svin_model_check_kind(&*t, 7) },
        SvinStatus::BadKind
    );
    let terrain = SvinWorkspaceKind::TerrainQ16 as u32;
    assert_eq!(
        unsafe { svin_model_check_kind(&*t, terrain) },
        SvinStatus::Ok
    );
    let mut config = SvinModelConfig::default();
    assert_eq!(unsafe { svin_model_info(&*t, &mut config) }, SvinStatus::Ok);
    let t_layers = vec![0.0f32; config.map_channels as usize * 16];
    let map = SvinMap {
        layers: t_layers.as_ptr(),
        layers_len: t_layers.len(),
        height: 4,
        width: 4,
    };
    let s = unsafe { svin_plan(ws.ptr(), &*t, &map, cell(0, 0), null(), null_mut()) };
    assert_eq!(s, SvinStatus::ModelGridTooLarge);
}

#[test]
fn out_of_range_cells_and_not_planned() {
    let m = model(GRID_MODEL);
    let mut ws = workspace(GW_Q16);
    let mut out = 0i32;
    let mut action = 0u8;
    unsafe {
        assert_eq!(
            svin_reward_q16(ws.ptr(), cell(0, 0), &mut out),
            SvinStatus::NotPlanned
        );
        assert_eq!(
            svin_greedy_action(ws.ptr(), cell(0, 0), &mut action),
            SvinStatus::NotPlanned
        );
    }
    let layers = map4();
    assert_eq!(plan4(&mut ws, &m, &layers), SvinStatus::Ok);
    let mut path = [SvinCell::default(); 4];
    let mut result = SvinRolloutResult {
        len: 9,
        outcome: SvinOutcome::Loop,
    };
    unsafe {
        assert_eq!(
            svin_value_q16(ws.ptr(), cell(4, 0), &mut out),
            SvinStatus::CellOutOfBounds
        );
        assert_eq!(
            svin_greedy_action(ws.ptr(), cell(0, 4), &mut action),
            SvinStatus::CellOutOfBounds
        );
        let s = svin_rollout(ws.ptr(), cell(9, 9), 4, path.as_mut_ptr(), 4, &mut result);
        assert_eq!(s, SvinStatus::CellOutOfBounds);
    }
    let map = SvinMap {
        layers: layers.as_ptr(),
        layers_len: 16,
        height: 4,
        width: 4,
    };
    let bad_goal = unsafe { svin_plan(ws.ptr(), &*m, &map, cell(4, 4), null(), null_mut()) };
    assert_eq!(bad_goal, SvinStatus::GoalOutOfBounds);
    // A failed plan leaves no plan behind.
    assert_eq!(
        unsafe { svin_reward_q16(ws.ptr(), cell(0, 0), &mut out) },
        SvinStatus::NotPlanned
    );
    let opts = SvinPlanOptions {
        early_stop: 1,
        early_stop_tol: -1.0,
    };
    let s = unsafe { svin_plan(ws.ptr(), &*m, &map, cell(3, 3), &opts, null_mut()) };
    assert_eq!(s, SvinStatus::BadTolerance);
    let empty = SvinMap {
        layers: layers.as_ptr(),
        layers_len: 0,
        height: 0,
        width: 4,
    };
    let s = unsafe { svin_plan(ws.ptr(), &*m, &empty, cell(0, 0), null(), null_mut()) };
    assert_eq!(s, SvinStatus::EmptyGrid);
}

#[test]
fn messages_are_static_and_distinct() {
    for s in SvinStatus::ALL {
        let msg = unsafe { CStr::from_ptr(svin_error_message(s as i32)) };
        assert!(!msg.is_empty());
        assert_eq!(SvinStatus::from_code(s as i32), Some(s));
        let same = SvinStatus::ALL
            .iter()
            .filter(|&&t| t as i32 == s as i32)
            .count();
        assert_eq!(same, 1, "{s:?}");
    }
    let unknown = unsafe { CStr::from_ptr(svin_error_message(-5)) };
    assert_eq!(unknown.to_str(), Ok("unknown status code"));
}

/// The C ABI gives the Rust API's bits on both backends.
#[test]
fn same_bits_as_the_rust_api() {
    let m = model(GRID_MODEL);
    let rust_model = Model::parse(GRID_MODEL).unwrap();
    let layers = map4();
    let input = MapInput::new(4, 4, &layers);
    let goal = Cell::new(3, 3);
    let mut f32_ws: Box<GridWorldF32> = Box::new(GridWorldF32::new());
    let mut q16_ws: Box<GridWorldQ16> = Box::new(GridWorldQ16::new());
    let rf = f32_ws
        .plan(&rust_model, &input, goal, &PlanOptions::default())
        .unwrap();
    let rq = q16_ws
        .plan(&rust_model, &input, goal, &PlanOptions::default())
        .unwrap();
    let (mut cf, mut cq) = (workspace(GW_F32), workspace(GW_Q16));
    let map = SvinMap {
        layers: layers.as_ptr(),
        layers_len: 16,
        height: 4,
        width: 4,
    };
    let mut report = SvinPlanReport::default();
    unsafe {
        assert_eq!(
            svin_plan(cf.ptr(), &*m, &map, cell(3, 3), null(), &mut report),
            SvinStatus::Ok
        );
        assert_eq!(u32::from(report.iterations), u32::from(rf.iterations));
        assert_eq!(
            svin_plan(cq.ptr(), &*m, &map, cell(3, 3), null(), &mut report),
            SvinStatus::Ok
        );
        assert_eq!(report.saturations, rq.saturations);
    }
    let (mut rmap, mut vmap) = ([0f32; 16], [0i32; 16]);
    unsafe {
        assert_eq!(
            svin_copy_reward_map_f32(cf.ptr(), rmap.as_mut_ptr(), 16),
            SvinStatus::Ok
        );
        assert_eq!(
            svin_copy_value_map_q16(cq.ptr(), vmap.as_mut_ptr(), 16),
            SvinStatus::Ok
        );
    }
    for i in 0..16u16 {
        let c = Cell::new(i / 4, i % 4);
        assert_eq!(
            rmap[usize::from(i)].to_bits(),
            f32_ws.reward(c).unwrap().to_bits()
        );
        assert_eq!(vmap[usize::from(i)], q16_ws.value(c).unwrap().to_bits());
        let (mut qf, mut qq, mut a) = (SvinQF32::default(), SvinQQ16::default(), 0u8);
        let mut v = 0f32;
        unsafe {
            assert_eq!(
                svin_value_f32(cf.ptr(), cell(c.row, c.col), &mut v),
                SvinStatus::Ok
            );
            assert_eq!(
                svin_q_values_f32(cf.ptr(), cell(c.row, c.col), &mut qf),
                SvinStatus::Ok
            );
            assert_eq!(
                svin_q_values_q16(cq.ptr(), cell(c.row, c.col), &mut qq),
                SvinStatus::Ok
            );
            assert_eq!(
                svin_greedy_action(cq.ptr(), cell(c.row, c.col), &mut a),
                SvinStatus::Ok
            );
        }
        assert_eq!(v.to_bits(), f32_ws.value(c).unwrap().to_bits());
        let rust_q = f32_ws.q_values(c).unwrap();
        assert_eq!(qf.q.map(f32::to_bits), rust_q.q.map(f32::to_bits));
        assert_eq!(qf.valid, rust_q.valid.map(u8::from));
        assert_eq!(qq.q, q16_ws.q_values(c).unwrap().q.map(|x| x.to_bits()));
        assert_eq!(a, q16_ws.greedy_action(c).unwrap());
    }
    let mut path = [SvinCell::default(); 16];
    let mut result = SvinRolloutResult {
        len: 0,
        outcome: SvinOutcome::Loop,
    };
    let s = unsafe { svin_rollout(cf.ptr(), cell(0, 0), 16, path.as_mut_ptr(), 16, &mut result) };
    assert_eq!(s, SvinStatus::Ok);
    let mut rust_path: heapless::Vec<Cell, 16> = heapless::Vec::new();
    let outcome = f32_ws
        .policy()
        .rollout(Cell::new(0, 0), 16, &mut rust_path)
        .unwrap();
    assert_eq!(result.outcome, SvinOutcome::from(outcome));
    let c_path: Vec<Cell> = path[..result.len].iter().map(|&c| c.into()).collect();
    assert_eq!(c_path.as_slice(), rust_path.as_slice());
    // A path buffer shorter than the path stops the rollout at its capacity.
    let s = unsafe { svin_rollout(cf.ptr(), cell(0, 0), 16, path.as_mut_ptr(), 2, &mut result) };
    assert_eq!(
        (s, result.len, result.outcome),
        (SvinStatus::Ok, 2, SvinOutcome::MaxLength)
    );
}

#[test]
fn border_values() {
    let m = model(GRID_MODEL);
    let mut ws = workspace(GW_F32);
    let layers = map4();
    let map = SvinMap {
        layers: layers.as_ptr(),
        layers_len: layers.len(),
        height: 4,
        width: 4,
    };
    let ring = vec![-1.0f32; 2 * (4 + 4) + 4];
    let goal = cell(3, 3);
    let plan = |ws: &mut Buf, b: &[f32], len: usize, g: *const SvinCell| unsafe {
        svin_plan_border(ws.ptr(), &*m, &map, b.as_ptr(), len, g, null(), null_mut())
    };
    assert_eq!(
        plan(&mut ws, &ring, ring.len() - 1, &goal),
        SvinStatus::BorderSize
    );
    // A claimed length beyond the ring is refused without reading past it.
    assert_eq!(plan(&mut ws, &ring, 1 << 40, &goal), SvinStatus::BorderSize);
    // No border values and no goal cell: nothing to plan toward.
    let s =
        unsafe { svin_plan_border(ws.ptr(), &*m, &map, null(), 20, null(), null(), null_mut()) };
    assert_eq!(s, SvinStatus::MissingBorder);
    let mut nan = ring.clone();
    nan[7] = f32::NAN;
    assert_eq!(
        plan(&mut ws, &nan, nan.len(), &goal),
        SvinStatus::NonFiniteBorder
    );
    // Goal beyond the grid: no goal cell, and the rollout leaves the grid.
    let mut high = ring.clone();
    high[0] = 50.0; // the top-left corner outside the grid is the best exit
    assert_eq!(plan(&mut ws, &high, high.len(), null()), SvinStatus::Ok);
    let mut path = [cell(0, 0); 16];
    let mut roll = SvinRolloutResult {
        len: 0,
        outcome: SvinOutcome::Reached,
    };
    let s = unsafe { svin_rollout(ws.ptr(), cell(2, 2), 16, path.as_mut_ptr(), 16, &mut roll) };
    assert_eq!(s, SvinStatus::Ok);
    assert_eq!(roll.outcome, SvinOutcome::Exited);
    // It ends at (0, 0), whose greedy move is onto the high corner value at (-1, -1).
    assert_eq!((path[0], path[roll.len - 1]), (cell(2, 2), cell(0, 0)));
    // With a goal cell the same border still plans.
    assert_eq!(plan(&mut ws, &high, high.len(), &goal), SvinStatus::Ok);
}
