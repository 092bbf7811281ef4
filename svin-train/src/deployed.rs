//! Runs svin-core (the deployed planner) from the trainer: model metrics of the
//! exported backends and the reference-vs-core parity check.

use crate::reference::RefOutputs;
use anyhow::{anyhow, Result};
use svin_core::{Cell, MapInput, Model, PlanOptions, PlanReport, Workspace};
pub use svin_golden::RawBits;

/// Grid capacity of the trainer's workspaces (the largest shipped grid).
pub const CAP: usize = 64;
/// Line-buffer capacity (svin-core's bench-net figure, covers every preset).
pub const LINES: usize = svin_core::BENCH_LINES;
/// Longest rollout the trainer asks svin-core for.
pub const MAX_PATH: usize = CAP * CAP;

/// A heap-allocated svin-core workspace for backend `S`.
pub type Ws<S> = Workspace<S, CAP, CAP, LINES>;

/// A fresh boxed workspace.
pub fn workspace<S: RawBits>() -> Box<Ws<S>> {
    Box::new(Workspace::new())
}

/// `(row, col)` as a svin-core cell (grids are at most `CAP` wide, so it fits).
fn cell((r, c): (usize, usize)) -> Cell {
    Cell::new(r as u16, c as u16)
}

/// One svin-core plan with the default options, errors naming the backend.
fn plan<S: RawBits>(
    ws: &mut Ws<S>,
    model: &Model,
    h: usize,
    w: usize,
    maps: &[f32],
    goal: (usize, usize),
) -> Result<PlanReport> {
    ws.plan(
        model,
        &MapInput::new(h, w, maps),
        cell(goal),
        &PlanOptions::default(),
    )
    .map_err(|e| anyhow!("svin-core {} plan: {e:?}", S::BACKEND.name()))
}

#[allow(clippy::too_many_arguments)]
/// Plans with svin-core and rolls out, returning the same outputs the reference returns
/// (`q` left empty: svin-core's policy map is the output that matters).
pub fn run_core<S: RawBits>(
    ws: &mut Ws<S>,
    model: &Model,
    h: usize,
    w: usize,
    maps: &[f32],
    goal: (usize, usize),
    start: (usize, usize),
    max_rollout: usize,
) -> Result<RefOutputs> {
    let report = plan(ws, model, h, w, maps, goal)?;
    let mut reward = vec![S::ZERO; h * w];
    let mut value = vec![S::ZERO; h * w];
    let mut policy = vec![0u8; h * w];
    ws.copy_reward_map(&mut reward)
        .and_then(|_| ws.copy_value_map(&mut value))
        .and_then(|_| ws.copy_policy_map(&mut policy))
        .map_err(|e| anyhow!("svin-core outputs: {e:?}"))?;
    let mut path: heapless::Vec<Cell, MAX_PATH> = heapless::Vec::new();
    let outcome = ws
        .rollout(cell(start), max_rollout, &mut path)
        .map_err(|e| anyhow!("svin-core rollout: {e:?}"))?;
    Ok(RefOutputs {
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
pub fn core_policy<S: RawBits>(
    ws: &mut Ws<S>,
    model: &Model,
    h: usize,
    w: usize,
    maps: &[f32],
    goal: (usize, usize),
) -> Result<(Vec<u8>, u32)> {
    let report = plan(ws, model, h, w, maps, goal)?;
    let mut policy = vec![0u8; h * w];
    ws.copy_policy_map(&mut policy)
        .map_err(|e| anyhow!("svin-core policy: {e:?}"))?;
    Ok((policy, report.saturations))
}
