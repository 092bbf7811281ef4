//! Runs a golden case with svin-core: plan on the case's backend, then roll out, exactly as
//! the golden file's producer did.

use core::fmt;

use svin_core::{
    Cell, Goal, MapInput, Model, NoClock, PlanError, PlanOptions, PlanProgress, PlanReport,
    RolloutOutcome, Scalar, StageClock, Workspace, I16F16,
};

use crate::bits::RawBits;
use crate::format::{GoldenCase, MAX_GOLDEN_BORDER, MAX_GOLDEN_PATH};
use crate::outputs::{Backend, PlanOutputs};

/// Why a golden case could not be run.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum RunError {
    /// The case has a different number of map layers than the model.
    MapChannels {
        /// Model's map layers.
        model: usize,
        /// Case's map layers.
        case: usize,
    },
    /// The case's maps or border values do not fit the runner's buffers (values needed).
    MapsTooLarge(usize),
    /// `max_rollout` above [`MAX_GOLDEN_PATH`].
    PathTooLong(u16),
    /// The planner refused the input.
    Plan(PlanError),
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::MapChannels { model, case } => {
                write!(f, "case has {case} map layers, the model {model}")
            }
            RunError::MapsTooLarge(n) => {
                write!(f, "case maps hold {n} values, more than the runner buffer")
            }
            RunError::PathTooLong(n) => {
                write!(f, "max_rollout {n} above {MAX_GOLDEN_PATH}")
            }
            RunError::Plan(e) => write!(f, "plan failed: {e}"),
        }
    }
}

impl From<PlanError> for RunError {
    fn from(e: PlanError) -> Self {
        RunError::Plan(e)
    }
}

/// Everything needed to run golden cases on both backends: one workspace
/// per backend, a decoded-map buffer of `M` values and the rollout path.
/// `const fn new()`, so the firmware keeps it in a `static`.
pub struct Runner<const H: usize, const W: usize, const L: usize, const M: usize> {
    f32_ws: Workspace<f32, H, W, L>,
    q16_ws: Workspace<I16F16, H, W, L>,
    maps: [f32; M],
    border: [f32; MAX_GOLDEN_BORDER],
    path: heapless::Vec<Cell, MAX_GOLDEN_PATH>,
}

/// Line rows of the largest shipped net, the terrain net conv5x5(3->16), conv3x3(16->16),
/// conv3x3(16->8), conv1x1(8->1): 5*3 + 3*16 + 3*16 + 1*8 (`svin_ffi::kinds::TERRAIN_LINES`,
/// checked equal by a test there).
pub const SHIPPED_LINES: usize = 119;

/// Runner for every shipped model: 64x64 grids, the terrain net's line
/// buffers, up to 4 map layers.
pub type GoldenRunner = Runner<64, 64, SHIPPED_LINES, { 4 * 64 * 64 }>;

impl<const H: usize, const W: usize, const L: usize, const M: usize> Default
    for Runner<H, W, L, M>
{
    fn default() -> Self {
        Self::new()
    }
}

enum Ws<'r, const H: usize, const W: usize, const L: usize> {
    F32(&'r Workspace<f32, H, W, L>),
    Q16(&'r Workspace<I16F16, H, W, L>),
}

/// Outputs of one golden case run, read from the runner's workspace.
pub struct RunOutputs<'r, const H: usize, const W: usize, const L: usize> {
    ws: Ws<'r, H, W, L>,
    dims: (u16, u16),
    path: &'r [Cell],
    outcome: RolloutOutcome,
    saturations: u32,
}

/// How a runner plans a case: in one call with its stages marked on a clock ([`Timed`]), or
/// in slices of a budget of steps ([`Sliced`]): the same outputs either way.
pub trait Drive {
    /// Plans `map` toward `goal` into `ws` with default [`PlanOptions`].
    fn plan<S: Scalar, const H: usize, const W: usize, const L: usize>(
        &mut self,
        ws: &mut Workspace<S, H, W, L>,
        model: &Model<'_>,
        map: &MapInput<'_>,
        goal: Goal,
    ) -> Result<PlanReport, PlanError>;
}

/// One call ([`Workspace::plan_timed`]) marking the stages on the clock.
pub struct Timed<'c, C>(pub &'c mut C);

impl<C: StageClock> Drive for Timed<'_, C> {
    fn plan<S: Scalar, const H: usize, const W: usize, const L: usize>(
        &mut self,
        ws: &mut Workspace<S, H, W, L>,
        model: &Model<'_>,
        map: &MapInput<'_>,
        goal: Goal,
    ) -> Result<PlanReport, PlanError> {
        ws.plan_timed(model, map, goal, &PlanOptions::default(), self.0)
    }
}

/// [`Workspace::plan_begin`], then [`Workspace::plan_advance`] by `budget` steps until done,
/// calling `on_slice` with the progress after the begin and after every slice (so that a
/// caller can time each slice).
pub struct Sliced<F> {
    /// Steps per slice (at least 1 is run per slice).
    pub budget: u32,
    /// Called after the begin and after each slice.
    pub on_slice: F,
}

impl<F: FnMut(&PlanProgress)> Drive for Sliced<F> {
    fn plan<S: Scalar, const H: usize, const W: usize, const L: usize>(
        &mut self,
        ws: &mut Workspace<S, H, W, L>,
        model: &Model<'_>,
        map: &MapInput<'_>,
        goal: Goal,
    ) -> Result<PlanReport, PlanError> {
        let mut p = ws.plan_begin(model, map, goal, &PlanOptions::default())?;
        (self.on_slice)(&p);
        // Bounded: each slice runs at least one of the plan's `steps_max` steps.
        for _ in 0..=p.steps_max {
            if let Some(r) = p.report {
                return Ok(r);
            }
            p = ws.plan_advance(model, map, self.budget.max(1))?;
            (self.on_slice)(&p);
        }
        p.report.ok_or(PlanError::Internal)
    }
}

fn plan_and_roll<S: RawBits, const H: usize, const W: usize, const L: usize>(
    ws: &mut Workspace<S, H, W, L>,
    model: &Model<'_>,
    map: &MapInput<'_>,
    case: &GoldenCase<'_>,
    path: &mut heapless::Vec<Cell, MAX_GOLDEN_PATH>,
    drive: &mut impl Drive,
) -> Result<(u32, RolloutOutcome), RunError> {
    let report = drive.plan(ws, model, map, case.plan_goal())?;
    let start = Cell::new(case.start.0, case.start.1);
    let outcome = ws
        .policy()
        .rollout(start, usize::from(case.max_rollout), path)?;
    Ok((report.saturations, outcome))
}

impl<const H: usize, const W: usize, const L: usize, const M: usize> Runner<H, W, L, M> {
    /// Zeroed workspaces and buffers.
    pub const fn new() -> Self {
        Self {
            f32_ws: Workspace::new(),
            q16_ws: Workspace::new(),
            maps: [0.0; M],
            border: [0.0; MAX_GOLDEN_BORDER],
            path: heapless::Vec::new(),
        }
    }

    /// Plans the case on its backend (reward net, k updates, policy map)
    /// and rolls out from its start, exactly as the golden file's
    /// producer did: default [`PlanOptions`] (no early stop).
    pub fn run<'r>(
        &'r mut self,
        model: &Model<'_>,
        case: &GoldenCase<'_>,
    ) -> Result<RunOutputs<'r, H, W, L>, RunError> {
        self.run_timed(model, case, &mut NoClock)
    }

    /// [`Runner::run`] with the plan's stages marked on `clock`
    /// ([`Workspace::plan_timed`]); the rollout follows [`svin_core::PlanStage::Policy`].
    pub fn run_timed<'r>(
        &'r mut self,
        model: &Model<'_>,
        case: &GoldenCase<'_>,
        clock: &mut impl StageClock,
    ) -> Result<RunOutputs<'r, H, W, L>, RunError> {
        self.run_with(model, case, &mut Timed(clock))
    }

    /// [`Runner::run`] with the plan run as `drive` says (one call or slices).
    pub fn run_with<'r>(
        &'r mut self,
        model: &Model<'_>,
        case: &GoldenCase<'_>,
        drive: &mut impl Drive,
    ) -> Result<RunOutputs<'r, H, W, L>, RunError> {
        if usize::from(case.map_channels) != model.map_channels() {
            return Err(RunError::MapChannels {
                model: model.map_channels(),
                case: usize::from(case.map_channels),
            });
        }
        if usize::from(case.max_rollout) > MAX_GOLDEN_PATH {
            return Err(RunError::PathTooLong(case.max_rollout));
        }
        let n = case.maps.len() / 4 + case.border_len();
        let maps = decode_f32(case.maps, &mut self.maps).ok_or(RunError::MapsTooLarge(n))?;
        let border = decode_f32(case.border, &mut self.border).ok_or(RunError::MapsTooLarge(n))?;
        let mut map = MapInput::new(usize::from(case.height), usize::from(case.width), maps);
        if !border.is_empty() {
            map = map.with_border(border);
        }
        let (saturations, outcome, ws) = match case.backend {
            Backend::F32 => {
                let (s, o) =
                    plan_and_roll(&mut self.f32_ws, model, &map, case, &mut self.path, drive)?;
                (s, o, Ws::F32(&self.f32_ws))
            }
            Backend::Q16 => {
                let (s, o) =
                    plan_and_roll(&mut self.q16_ws, model, &map, case, &mut self.path, drive)?;
                (s, o, Ws::Q16(&self.q16_ws))
            }
        };
        Ok(RunOutputs {
            ws,
            dims: (case.height, case.width),
            path: &self.path,
            outcome,
            saturations,
        })
    }
}

/// Decodes little-endian f32 `bytes` into the front of `buf`; `None` when it does not fit.
fn decode_f32<'b>(bytes: &[u8], buf: &'b mut [f32]) -> Option<&'b [f32]> {
    let dst = buf.get_mut(..bytes.len() / 4)?;
    for (d, src) in dst.iter_mut().zip(bytes.chunks_exact(4)) {
        if let [a, b, c, e] = *src {
            *d = f32::from_le_bytes([a, b, c, e]);
        }
    }
    Some(dst)
}

impl<const H: usize, const W: usize, const L: usize> RunOutputs<'_, H, W, L> {
    fn cell(&self, index: usize) -> Cell {
        let w = usize::from(self.dims.1).max(1);
        Cell::new((index / w) as u16, (index % w) as u16)
    }
}

impl<const H: usize, const W: usize, const L: usize> PlanOutputs for RunOutputs<'_, H, W, L> {
    fn backend(&self) -> Backend {
        match self.ws {
            Ws::F32(_) => Backend::F32,
            Ws::Q16(_) => Backend::Q16,
        }
    }
    fn dims(&self) -> (u16, u16) {
        self.dims
    }
    fn reward_bits(&self, cell: usize) -> u32 {
        let c = self.cell(cell);
        match self.ws {
            Ws::F32(ws) => ws.reward(c).map_or(0, RawBits::raw),
            Ws::Q16(ws) => ws.reward(c).map_or(0, RawBits::raw),
        }
    }
    fn value_bits(&self, cell: usize) -> u32 {
        let c = self.cell(cell);
        match self.ws {
            Ws::F32(ws) => ws.value(c).map_or(0, RawBits::raw),
            Ws::Q16(ws) => ws.value(c).map_or(0, RawBits::raw),
        }
    }
    fn action(&self, cell: usize) -> u8 {
        let c = self.cell(cell);
        match self.ws {
            Ws::F32(ws) => ws.greedy_action(c).unwrap_or(u8::MAX),
            Ws::Q16(ws) => ws.greedy_action(c).unwrap_or(u8::MAX),
        }
    }
    fn path_len(&self) -> usize {
        self.path.len()
    }
    fn path_cell(&self, i: usize) -> (u16, u16) {
        self.path
            .get(i)
            .map_or((u16::MAX, u16::MAX), |c| (c.row, c.col))
    }
    fn outcome(&self) -> RolloutOutcome {
        self.outcome
    }
    fn saturations(&self) -> u32 {
        self.saturations
    }
}
