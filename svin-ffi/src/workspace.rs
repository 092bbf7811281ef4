//! Workspace kinds: the four svin-core workspace types a C caller can put in its own memory,
//! their sizes and alignment, `svin_workspace_init`, and the dispatch from a checked buffer
//! to the workspace behind it (per kind for planning, per backend for reading its results:
//! `View`, and `CScalar`, which pairs each backend with its C number and Q value types).

use core::ffi::c_void;
use core::marker::PhantomData;
use core::mem::{align_of, size_of};

use svin_core::{
    Goal, MapInput, Model, ModelError, PlanError, PlanOptions, PlanProgress, PlanReport, PlanView,
    PolicyView, QValues, Scalar, I16F16,
};

use crate::kinds::{GridWorldF32, GridWorldQ16, TerrainF32, TerrainQ16};

use crate::memory::{self, WsHeader, WsSlot, SVIN_ALIGN};
use crate::status::{status_of, SvinStatus};
use crate::types::{SvinQF32, SvinQQ16};

/// The workspace types a C caller can use (pass the value as `uint32_t kind`).
///
/// Stack per kind: measured on the Cortex-M4F (this library for thumbv7em-none-eabihf, the
/// c-lib profile) by tests/c/golden_cases.c under QEMU (scripts/test-c-api.sh prints it): the
/// free stack painted before each call, the bytes used below the caller's stack pointer,
/// largest over the golden cases of the kind; `svin_plan` stands for `svin_plan_border` too. `svin_rollout` holds its path on the stack
/// (`SVIN_MAX_PATH` cells, 2 KiB). Add the frames of any interrupt that may preempt a call.
///
/// Worst-case Cortex-M4F instructions of a plan and of each step, for every input: see
/// `svin_plan_advance`.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SvinWorkspaceKind {
    /// Grid world: grids up to 32x32, the shipped grid-world nets (18 line rows), f32.
    /// Stack on the Cortex-M4F: `svin_plan` 2 508 B, `svin_rollout` 2 308 B.
    GridWorldF32 = 1,
    /// Grid world, Q16.16 fixed point.
    /// Stack on the Cortex-M4F: `svin_plan` 2 368 B, `svin_rollout` 2 308 B.
    GridWorldQ16 = 2,
    /// Terrain: grids up to 64x64, the shipped terrain nets (119 line rows), f32.
    /// Stack on the Cortex-M4F: `svin_plan` 2 556 B, `svin_rollout` 2 308 B.
    TerrainF32 = 3,
    /// Terrain, Q16.16 fixed point: the flight configuration.
    /// Stack on the Cortex-M4F: `svin_plan` 2 672 B, `svin_rollout` 2 308 B.
    TerrainQ16 = 4,
}

/// Bytes of a grid-world workspace buffer (both backends), an upper bound on every target;
/// `svin_workspace_layout` gives this build's exact figure.
pub const SVIN_WS_GRID_WORLD_SIZE: usize = 16824;
/// Bytes of a terrain workspace buffer (both backends), an upper bound on every target.
pub const SVIN_WS_TERRAIN_SIZE: usize = 85432;
/// Most cells `svin_rollout` writes into a path (the rollout keeps its path on the stack).
pub const SVIN_MAX_PATH: usize = 512;

const _: () = assert!(size_of::<WsSlot<GridWorldF32>>() <= SVIN_WS_GRID_WORLD_SIZE);
const _: () = assert!(size_of::<WsSlot<GridWorldQ16>>() <= SVIN_WS_GRID_WORLD_SIZE);
const _: () = assert!(size_of::<WsSlot<TerrainF32>>() <= SVIN_WS_TERRAIN_SIZE);
const _: () = assert!(size_of::<WsSlot<TerrainQ16>>() <= SVIN_WS_TERRAIN_SIZE);
const _: () = assert!(align_of::<WsSlot<TerrainF32>>() <= SVIN_ALIGN);
const _: () = assert!(align_of::<WsSlot<TerrainQ16>>() <= SVIN_ALIGN);

/// Size and alignment, in bytes, of a workspace buffer.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SvinLayout {
    /// Bytes the buffer must have at least (0 for an unknown kind).
    pub size: usize,
    /// Alignment the buffer must have (`SVIN_ALIGN`; 0 for an unknown kind).
    pub align: usize,
}

/// `$f32` or `$q16` (by backend, or `$any` for both) with `$T` standing for the workspace type of `$kind`: the
/// one place that maps kinds to svin-core types (the table in the second rule).
macro_rules! by_kind {
    (@match $kind:expr, $T:ident; $($variant:ident: $ty:ty => $arm:expr),+) => {
        match $kind {
            $(SvinWorkspaceKind::$variant => {
                type $T = $ty;
                $arm
            })+
        }
    };
    ($kind:expr, $T:ident => $f32:expr, $q16:expr) => {
        by_kind!(@match $kind, $T;
            GridWorldF32: GridWorldF32 => $f32,
            GridWorldQ16: GridWorldQ16 => $q16,
            TerrainF32: TerrainF32 => $f32,
            TerrainQ16: TerrainQ16 => $q16)
    };
    ($kind:expr, $T:ident => $any:expr) => {
        by_kind!($kind, $T => $any, $any)
    };
}

fn layout_of<T>() -> SvinLayout {
    SvinLayout {
        size: size_of::<WsSlot<T>>(),
        align: SVIN_ALIGN,
    }
}

impl SvinWorkspaceKind {
    pub(crate) fn from_u32(kind: u32) -> Option<Self> {
        use SvinWorkspaceKind::*;
        [GridWorldF32, GridWorldQ16, TerrainF32, TerrainQ16]
            .into_iter()
            .find(|&k| k as u32 == kind)
    }

    /// This build's exact buffer layout.
    pub(crate) fn layout(self) -> SvinLayout {
        by_kind!(self, T => layout_of::<T>())
    }

    /// Whether `model` fits this kind's grid and line buffers.
    pub(crate) fn fits(self, model: &Model<'_>) -> Result<(), ModelError> {
        by_kind!(self, T => model.check_capacity(T::CAPACITY))
    }
}

/// The last plan of a checked workspace, by backend: svin-core's capacity-free view, so the
/// reads are compiled once per backend whatever the workspace kind.
#[derive(Clone, Copy)]
pub(crate) enum View<'a> {
    F32(PlanView<'a, f32>),
    Q16(PlanView<'a, I16F16>),
}

impl<'a> View<'a> {
    /// The backend-free part: grid, goal, greedy policy, rollout.
    pub(crate) fn policy(self) -> PolicyView<'a> {
        match self {
            View::F32(v) => v.policy(),
            View::Q16(v) => v.policy(),
        }
    }
}

/// A backend and the C types that carry its numbers and Q values: what lets one generic
/// function serve an `_f32` call and its `_q16` twin.
pub(crate) trait CScalar: Scalar {
    /// The C struct of one cell's Q values.
    type Q;
    fn q_to_c(q: QValues<Self>) -> Self::Q;
    /// This backend's view of a workspace's last plan, or WRONG_KIND.
    fn pick(v: View<'_>) -> Result<PlanView<'_, Self>, SvinStatus>;
}

impl CScalar for f32 {
    type Q = SvinQF32;
    fn q_to_c(q: QValues<f32>) -> SvinQF32 {
        SvinQF32 {
            q: q.q,
            valid: q.valid.map(u8::from),
        }
    }
    fn pick(v: View<'_>) -> Result<PlanView<'_, f32>, SvinStatus> {
        match v {
            View::F32(p) => Ok(p),
            View::Q16(_) => Err(SvinStatus::WrongKind),
        }
    }
}

impl CScalar for I16F16 {
    type Q = SvinQQ16;
    fn q_to_c(q: QValues<I16F16>) -> SvinQQ16 {
        SvinQQ16 {
            q: q.q.map(I16F16::to_bits),
            valid: q.valid.map(u8::from),
            saturations: q.saturations,
        }
    }
    fn pick(v: View<'_>) -> Result<PlanView<'_, I16F16>, SvinStatus> {
        match v {
            View::Q16(p) => Ok(p),
            View::F32(_) => Err(SvinStatus::WrongKind),
        }
    }
}

/// A checked workspace buffer, for planning: its kind and exclusive access for `'a`.
pub(crate) struct WsMut<'a> {
    buf: *mut u8,
    kind: SvinWorkspaceKind,
    _exclusive: PhantomData<&'a mut u8>,
}

impl WsMut<'_> {
    /// `Workspace::plan` of the workspace type of this buffer's kind.
    pub(crate) fn plan(
        &mut self,
        model: &Model<'_>,
        map: &MapInput<'_>,
        goal: Goal,
        opts: PlanOptions,
    ) -> Result<PlanReport, PlanError> {
        // SAFETY (all arms): `workspace_mut` checked that the header names this kind, whose
        // type `svin_workspace_init` wrote; its caller grants exclusive access for 'a.
        unsafe {
            by_kind!(self.kind, T =>
                memory::slot_mut::<T>(self.buf).plan(model, map, goal, &opts))
        }
    }

    /// `Workspace::plan_begin` of the workspace type of this buffer's kind.
    pub(crate) fn plan_begin(
        &mut self,
        model: &Model<'_>,
        map: &MapInput<'_>,
        goal: Goal,
        opts: PlanOptions,
    ) -> Result<PlanProgress, PlanError> {
        // SAFETY (all arms): as in `plan`.
        unsafe {
            by_kind!(self.kind, T =>
                memory::slot_mut::<T>(self.buf).plan_begin(model, map, goal, &opts))
        }
    }

    /// `Workspace::plan_advance` of the workspace type of this buffer's kind.
    pub(crate) fn plan_advance(
        &mut self,
        model: &Model<'_>,
        map: &MapInput<'_>,
        budget: u32,
    ) -> Result<PlanProgress, PlanError> {
        // SAFETY (all arms): as in `plan`.
        unsafe {
            by_kind!(self.kind, T =>
                memory::slot_mut::<T>(self.buf).plan_advance(model, map, budget))
        }
    }
}

/// `Workspace::plan_progress` of the workspace in a buffer.
///
/// # Safety
/// As [`workspace_view`].
pub(crate) unsafe fn plan_progress(buf: *const c_void) -> Result<PlanProgress, SvinStatus> {
    // SAFETY (all arms): as in `workspace_view`.
    let p =
        unsafe { by_kind!(kind_of(buf)?, T => memory::slot_ref::<T>(buf.cast()).plan_progress()) };
    Ok(p?)
}

/// The kind of an initialised workspace buffer.
///
/// # Safety
/// Unless NULL or misaligned, `buf` must be readable for 8 bytes.
unsafe fn kind_of(buf: *const c_void) -> Result<SvinWorkspaceKind, SvinStatus> {
    // SAFETY: forwarded contract.
    let h = unsafe { memory::header(buf.cast())? };
    h.kind()
        .and_then(SvinWorkspaceKind::from_u32)
        .ok_or(SvinStatus::BadWorkspace)
}

/// The workspace in a buffer, for planning.
///
/// # Safety
/// Unless NULL or misaligned, `buf` must be readable for 8 bytes and, if it holds a workspace
/// header, be the buffer `svin_workspace_init` set up, not accessed by anything else during
/// `'a`.
pub(crate) unsafe fn workspace_mut<'a>(buf: *mut c_void) -> Result<WsMut<'a>, SvinStatus> {
    Ok(WsMut {
        // SAFETY: forwarded contract.
        kind: unsafe { kind_of(buf)? },
        buf: buf.cast(),
        _exclusive: PhantomData,
    })
}

/// The last plan in a buffer, for queries.
///
/// # Safety
/// As [`workspace_mut`], except that others may read (not write) the buffer meanwhile.
// Not inlined: one copy serves every C function (flash of the C layer).
#[inline(never)]
pub(crate) unsafe fn workspace_view<'a>(buf: *const c_void) -> Result<View<'a>, SvinStatus> {
    // SAFETY (all arms): the header names the type `svin_workspace_init` wrote; no writer
    // during 'a is the caller's contract.
    let view = unsafe {
        by_kind!(kind_of(buf)?, T =>
            View::F32(memory::slot_ref::<T>(buf.cast()).view()),
            View::Q16(memory::slot_ref::<T>(buf.cast()).view()))
    };
    Ok(view)
}

/// Size and alignment of a workspace buffer of `kind` in this build (at most
/// `SVIN_WS_GRID_WORLD_SIZE` / `SVIN_WS_TERRAIN_SIZE`); `{0, 0}` for an unknown kind.
#[no_mangle]
pub extern "C" fn svin_workspace_layout(kind: u32) -> SvinLayout {
    SvinWorkspaceKind::from_u32(kind).map_or(SvinLayout { size: 0, align: 0 }, |k| k.layout())
}

/// Sets up a workspace of `kind` (a `svin_workspace_kind` value) in the caller's buffer
/// `buf` of `len` bytes (at least `svin_workspace_layout(kind).size`, aligned to
/// `SVIN_ALIGN`). The buffer then holds no plan. Call it again to reuse the buffer for
/// another kind. Errors: NULL_POINTER, MISALIGNED, BAD_KIND, BUFFER_TOO_SMALL.
///
/// # Safety
/// `buf` must be NULL or valid for writes of `len` bytes, and not used by another call
/// meanwhile.
#[no_mangle]
pub unsafe extern "C" fn svin_workspace_init(
    buf: *mut c_void,
    len: usize,
    kind: u32,
) -> SvinStatus {
    // SAFETY: forwarded contract.
    status_of(unsafe { init(buf.cast(), len, kind) })
}

/// # Safety
/// As [`svin_workspace_init`].
unsafe fn init(buf: *mut u8, len: usize, kind: u32) -> Result<(), SvinStatus> {
    let kind = SvinWorkspaceKind::from_u32(kind).ok_or(SvinStatus::BadKind)?;
    memory::check_buffer(buf, len, kind.layout().size)?;
    let header = WsHeader::new(kind as u32);
    // SAFETY (all arms): the buffer passed `check_buffer` for this kind, whose layout is that
    // of the slot type written; exclusive access is the caller's contract.
    unsafe { by_kind!(kind, T => memory::init_slot(buf, header, T::new())) }
    Ok(())
}
