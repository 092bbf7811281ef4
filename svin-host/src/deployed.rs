//! The one std-side adapter that runs svin-core (the deployed planner): the
//! evaluator, the exporter (card metrics, golden check), the reference parity
//! test and the simulator all plan through it, with one host workspace size
//! and one backend choice ([`Arithmetic`]).

use anyhow::{anyhow, Result};
use serde::Serialize;
use svin_core::{Cell, Goal, MapInput, Model, PlanOptions, PlanReport, Workspace, I16F16};
use svin_golden::Backend;
use svin_golden::PlanRecord;
pub use svin_golden::RawBits;
use svin_nn::PlanOut;

/// Grid capacity of the host workspaces (the largest shipped grid).
pub const CAP: usize = 64;
/// Line-buffer capacity: the 32-channel bench net conv5x5(3->32), conv3x3(32->32),
/// conv3x3(32->16), conv1x1(16->1) needs 15 + 96 + 96 + 16 = 223 rows, the largest model
/// family the host runs, so that one host workspace type runs grid-world, terrain and bench
/// models alike (the flight configurations are the smaller `svin_ffi::kinds`).
pub const LINES: usize = 224;
/// Longest rollout the trainer asks svin-core for.
pub const MAX_PATH: usize = CAP * CAP;

/// Which svin-core arithmetic runs an exported model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Arithmetic {
    /// svin-core's f32 backend.
    F32,
    /// svin-core's Q16.16 fixed-point backend.
    Q16,
}

impl Arithmetic {
    /// Every arithmetic by name, as [`Arithmetic::name`] writes and `FromStr` reads it.
    pub const NAMES: &'static [&'static str] = &["f32", "q16"];

    /// The arithmetic's name (`f32`, `q16`).
    pub fn name(self) -> &'static str {
        match self {
            Arithmetic::F32 => "f32",
            Arithmetic::Q16 => "q16",
        }
    }

    /// The golden backend tag of this arithmetic.
    pub fn backend(self) -> Backend {
        match self {
            Arithmetic::F32 => f32::BACKEND,
            Arithmetic::Q16 => I16F16::BACKEND,
        }
    }
}

impl std::str::FromStr for Arithmetic {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "f32" => Ok(Arithmetic::F32),
            "q16" => Ok(Arithmetic::Q16),
            _ => Err(format!(
                "unknown arithmetic {s:?}; valid: {}",
                Arithmetic::NAMES.join(", ")
            )),
        }
    }
}

impl std::fmt::Display for Arithmetic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A heap-allocated svin-core workspace for backend `S`.
pub type Ws<S> = Workspace<S, CAP, CAP, LINES>;

/// A fresh boxed workspace.
pub fn workspace<S: RawBits>() -> Box<Ws<S>> {
    Box::new(Workspace::new())
}

/// One host workspace per arithmetic, for callers that choose it at run time.
pub struct Workspaces {
    f32: Box<Ws<f32>>,
    q16: Box<Ws<I16F16>>,
}

impl Default for Workspaces {
    fn default() -> Self {
        Self::new()
    }
}

impl Workspaces {
    /// Fresh workspaces (boxed: ~110 KiB each).
    pub fn new() -> Self {
        Workspaces {
            f32: workspace(),
            q16: workspace(),
        }
    }

    /// [`value_map`] with the workspace of `arith`.
    pub fn value_map(
        &mut self,
        arith: Arithmetic,
        query: &Query,
        out: &mut Vec<f32>,
    ) -> Result<PlanReport> {
        match arith {
            Arithmetic::F32 => value_map(&mut self.f32, query, out),
            Arithmetic::Q16 => value_map(&mut self.q16, query, out),
        }
    }
}

/// One planning problem for svin-core: a parsed model, its map layers and the goal.
#[derive(Debug, Clone, Copy)]
pub struct Query<'a> {
    /// The model.
    pub model: &'a Model<'a>,
    /// The map layers in the model's channel order.
    pub map: MapInput<'a>,
    /// Goal cell, or beyond the grid ([`Query::beyond`]).
    pub goal: Goal,
}

impl<'a> Query<'a> {
    /// A query on an `h x w` grid.
    pub fn new(
        model: &'a Model<'a>,
        h: usize,
        w: usize,
        maps: &'a [f32],
        goal: (usize, usize),
    ) -> Self {
        Query {
            model,
            map: MapInput::new(h, w, maps),
            goal: Goal::Cell(cell(goal)),
        }
    }

    /// The same query with border values ([`MapInput::with_border`]).
    pub fn with_border(self, border: &'a [f32]) -> Self {
        Query {
            map: self.map.with_border(border),
            ..self
        }
    }

    /// The same query with its goal beyond the grid (needs border values).
    pub fn beyond(self) -> Self {
        Query {
            goal: Goal::Beyond,
            ..self
        }
    }

    /// Grid cells.
    fn cells(&self) -> usize {
        self.map.height * self.map.width
    }
}

/// `(row, col)` as a svin-core cell (grids are at most `CAP` wide, so it fits).
fn cell((r, c): (usize, usize)) -> Cell {
    Cell::new(r as u16, c as u16)
}

/// One svin-core plan with the default options, errors naming the backend.
fn plan<S: RawBits>(ws: &mut Ws<S>, query: &Query) -> Result<PlanReport> {
    ws.plan(query.model, &query.map, query.goal, &PlanOptions::default())
        .map_err(|e| anyhow!("svin-core {} plan: {e:?}", S::BACKEND.name()))
}

/// Plans with svin-core and rolls out, returning the same outputs the reference returns
/// (`q` left empty: svin-core's policy map is the output that matters).
pub fn run_core<S: RawBits>(
    ws: &mut Ws<S>,
    query: &Query,
    start: (usize, usize),
    max_rollout: usize,
) -> Result<PlanRecord> {
    let report = plan(ws, query)?;
    let (h, w) = (query.map.height, query.map.width);
    let mut reward = vec![S::ZERO; h * w];
    let mut value = vec![S::ZERO; h * w];
    let mut policy = vec![0u8; h * w];
    ws.copy_reward_map(&mut reward)
        .and_then(|_| ws.copy_value_map(&mut value))
        .and_then(|_| ws.copy_policy_map(&mut policy))
        .map_err(|e| anyhow!("svin-core outputs: {e:?}"))?;
    let mut path: heapless::Vec<Cell, MAX_PATH> = heapless::Vec::new();
    let outcome = ws
        .policy()
        .rollout(cell(start), max_rollout, &mut path)
        .map_err(|e| anyhow!("svin-core rollout: {e:?}"))?;
    Ok(PlanRecord {
        backend: S::BACKEND,
        height: h,
        width: w,
        reward: reward.iter().map(|&x| x.raw()).collect(),
        value: value.iter().map(|&x| x.raw()).collect(),
        q: Vec::new(),
        policy,
        path: path.iter().map(|c| (c.row, c.col)).collect(),
        outcome,
        saturations: report.saturations,
    })
}

/// Plans with svin-core and returns only the greedy policy map and the saturation count.
pub fn core_policy<S: RawBits>(ws: &mut Ws<S>, query: &Query) -> Result<(Vec<u8>, u32)> {
    let report = plan(ws, query)?;
    let mut policy = vec![0u8; query.cells()];
    ws.copy_policy_map(&mut policy)
        .map_err(|e| anyhow!("svin-core policy: {e:?}"))?;
    Ok((policy, report.saturations))
}

/// Plans with svin-core and appends the value map V_k (`row * w + col`, as f32) to `out`.
pub fn value_map<S: RawBits>(
    ws: &mut Ws<S>,
    query: &Query,
    out: &mut Vec<f32>,
) -> Result<PlanReport> {
    let report = plan(ws, query)?;
    let mut value = vec![S::ZERO; query.cells()];
    ws.copy_value_map(&mut value)
        .map_err(|e| anyhow!("svin-core value map: {e:?}"))?;
    out.extend(value.iter().map(|v| v.to_f32()));
    Ok(report)
}

/// Plans with svin-core and returns Q_k of every cell (as f32, for the loss) with
/// svin-core's own greedy policy (so Q16.16 ties break exactly as on the rover).
pub fn q_and_policy<S: RawBits>(ws: &mut Ws<S>, query: &Query) -> Result<PlanOut> {
    plan(ws, query)?;
    let (h, w) = (query.map.height, query.map.width);
    let mut q = Vec::with_capacity(9 * h * w);
    let mut policy = Vec::with_capacity(h * w);
    for r in 0..h {
        for c in 0..w {
            let qv = ws
                .q_values(cell((r, c)))
                .map_err(|e| anyhow!("svin-core q_values: {e}"))?;
            q.extend((0..9).map(|a| qv.get(a).map_or(f32::NEG_INFINITY, |v| v.to_f32())));
            policy.push(qv.greedy());
        }
    }
    Ok(PlanOut::with_q(q, policy))
}

/// Plans with svin-core and returns the reward map R and the value map V_k (`row * w +
/// col`, as f32), for figures of a plan.
pub fn reward_and_value<S: RawBits>(ws: &mut Ws<S>, query: &Query) -> Result<(Vec<f32>, Vec<f32>)> {
    plan(ws, query)?;
    let mut reward = vec![S::ZERO; query.cells()];
    let mut value = vec![S::ZERO; query.cells()];
    ws.copy_reward_map(&mut reward)
        .and_then(|_| ws.copy_value_map(&mut value))
        .map_err(|e| anyhow!("svin-core outputs: {e:?}"))?;
    let f = |v: &[S]| v.iter().map(|x| x.to_f32()).collect();
    Ok((f(&reward), f(&value)))
}
