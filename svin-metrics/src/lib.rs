//! Held-out metrics: loss, accuracy, tie-aware accuracy, rollout success and
//! cost ratio, as the paper defines them.
//!
//! - *loss*: mean Eq. 7 cross-entropy over all labelled states (as in training);
//!   NaN for a planner scored by its policy alone ([`PlanOut::policy_only`]).
//! - *accuracy*: share of labelled states where argmax_a Q_k (lowest index on
//!   ties) equals the demonstrated action (the goal's label is "stay").
//! - *tie-aware accuracy*: share where that action is one of the optimal
//!   actions under the expert's true cost-to-go ([`svin_worlds::planner::CostGrid::optimal_actions`]).
//! - *rollout success*: share of demos whose greedy rollout from the demo's
//!   start reaches the goal. A rollout fails when it takes "stay" before the
//!   goal, enters an impassable cell (true cost infinite) or revisits a cell;
//!   a deterministic greedy policy that revisits a cell loops forever, so
//!   this bounds the rollout by H*W moves.
//! - *cost ratio*: mean over successful rollouts of true path cost of the
//!   rollout over that of the demo (>= 1 up to float error, since the expert
//!   is optimal); `null` in JSON (NaN) when no rollout succeeds.
//! - *mean deviation*: mean over demos of [`deviation::mean_deviation`], the
//!   mean distance (metres; cells on a grid world) from each demonstrated cell
//!   to the nearest cell of the greedy rollout (the cells it reached if it failed).
//! - *ties*: accuracy on labels where the expert had a choice and where it
//!   had none, and the exact planner's score ([`ties`]).
//! - *rollout failures*: the failed rollouts by how they ended ([`RolloutFailure`]);
//!   where each one ended: [`trace`].

pub mod baselines;
pub mod bootstrap;
pub mod deviation;
pub mod ties;
pub mod trace;

use anyhow::{Context, Result};
use rayon::prelude::*;
use serde::Serialize;
use svin_nn::float_plan::{float_value_map, Setup};
use svin_nn::loss::cross_entropy;
use svin_nn::model::FloatModel;
pub use svin_nn::PlanOut;
use svin_worlds::{Dataset, Demo, Label, Map};
pub use ties::{TieBreakdown, TieCounts};
pub use trace::{demo_rollout, rollouts_with, trace_rollout, DemoRollout, Failed, RolloutTrace};

/// Metrics of a model on a set of demonstrations.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct EvalResult {
    /// Demonstrations evaluated.
    pub n: usize,
    /// Labelled states evaluated.
    pub states: usize,
    /// Mean cross-entropy per labelled state (NaN without Q values).
    pub loss: f64,
    /// Argmax equals the demonstrated action.
    pub accuracy: f64,
    /// Argmax is an optimal action under the true cost.
    pub tie_aware_accuracy: f64,
    /// Share of greedy rollouts reaching the goal.
    pub rollout_success: f64,
    /// Mean rollout/demo true cost over successful rollouts (NaN if none).
    pub cost_ratio: f64,
    /// Mean over demos of the mean distance from a demo cell to the rollout (m).
    pub mean_deviation_m: f64,
    /// Accuracy on tie and non-tie labels, and the exact planner's score.
    pub ties: TieBreakdown,
    /// Failed rollouts by how they ended.
    pub rollout_failures: FailureCounts,
    /// Each demo's own figures, in order (for confidence intervals over demos).
    #[serde(skip)]
    pub per_demo: Vec<DemoScore>,
}

/// One demo's figures in an [`EvalResult`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemoScore {
    /// Labelled states.
    pub states: usize,
    /// States where the planner's action is the demonstrated one.
    pub correct: usize,
    /// Whether the rollout reached the goal.
    pub success: bool,
    /// Mean distance from a demo cell to the rollout (m).
    pub deviation_m: f64,
}

/// How a greedy rollout failed (the module docs' three ways).
#[derive(Serialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum RolloutFailure {
    /// "Stay" before the goal: a value plateau or a local maximum of V.
    Blocked,
    /// The next cell was visited before: a cycle of the greedy policy.
    Loop,
    /// The next cell is impassable under the true cost (the reward did not see it).
    Impassable,
}

/// Failed rollouts per [`RolloutFailure`].
#[derive(Serialize, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FailureCounts {
    /// "Stay" before the goal.
    pub blocked: usize,
    /// Revisited a cell.
    pub looped: usize,
    /// Entered an impassable cell.
    pub impassable: usize,
}

impl FailureCounts {
    /// Counts one more failure of kind `f`.
    pub fn add(&mut self, f: RolloutFailure) {
        match f {
            RolloutFailure::Blocked => self.blocked += 1,
            RolloutFailure::Loop => self.looped += 1,
            RolloutFailure::Impassable => self.impassable += 1,
        }
    }
}

#[derive(Default)]
struct DemoStats {
    states: usize,
    loss: f64,
    correct: usize,
    tie_correct: usize,
    ties: TieCounts,
    success: bool,
    failure: Option<RolloutFailure>,
    ratio: f64,
    deviation_m: f64,
}

/// One plan that [`evaluate_with`] asks for: a map of the dataset and a goal.
#[derive(Debug, Clone, Copy)]
pub struct PlanRequest<'a> {
    /// Index of the map in [`Dataset::maps`].
    pub map_index: usize,
    /// The map.
    pub map: &'a Map,
    /// Goal cell.
    pub goal: (usize, usize),
}

/// Greedy rollout of a policy (`policy[cell]`) from `start`: the path, or how it failed
/// (see the module docs; [`trace_rollout`] also says where).
pub fn rollout(
    policy: &[u8],
    cost: &[f32],
    h: usize,
    w: usize,
    start: (usize, usize),
    goal: (usize, usize),
) -> Result<Vec<(usize, usize)>, RolloutFailure> {
    let t = trace_rollout(policy, cost, (h, w), start, goal);
    match t.failure {
        None => Ok(t.path),
        Some(f) => Err(f.kind),
    }
}

/// The plan request of `demo`: its map and goal.
pub fn request<'a>(data: &'a Dataset, demo: &Demo) -> PlanRequest<'a> {
    PlanRequest {
        map_index: demo.map,
        map: &data.maps[demo.map],
        goal: (demo.goal.0 as usize, demo.goal.1 as usize),
    }
}

fn demo_stats(data: &Dataset, demo: &Demo, labels: &[Label], out: &PlanOut) -> DemoStats {
    let w = data.meta.width;
    let grid = data.cost_grid(demo.map);
    let goal = (demo.goal.0 as usize, demo.goal.1 as usize);
    let ctg = grid.cost_to_go(goal);
    let mut st = DemoStats::default();
    for &(cell, a) in labels {
        let cell = cell as usize;
        st.loss += out.q.as_ref().map_or(f64::NAN, |q| {
            let qs: [f32; 9] = q[cell * 9..cell * 9 + 9].try_into().expect("9 actions");
            cross_entropy(&qs, a as usize).0
        });
        let best = out.policy[cell] as usize;
        st.states += 1;
        st.correct += (best == a as usize) as usize;
        let opt = grid.optimal_actions(&ctg, (cell / w, cell % w));
        st.tie_correct += (opt & (1 << best) != 0) as usize;
        st.ties.add(opt, a as usize, best);
    }
    let r = demo_rollout(data, demo, &out.policy);
    st.deviation_m =
        deviation::mean_deviation(&demo.path, &r.trace.path, deviation::cell_size_m(data));
    st.failure = r.trace.failure.map(|f| f.kind);
    if let Some(ratio) = r.cost_ratio {
        st.success = true;
        st.ratio = ratio;
    }
    st
}

/// Evaluates any planner, given as `plan(request) -> PlanOut`, on `demos` of `data`.
pub fn evaluate_with<F>(data: &Dataset, demos: &[Demo], plan: F) -> Result<EvalResult>
where
    F: Fn(PlanRequest) -> Result<PlanOut> + Sync,
{
    let labels = data.labels_of(demos)?;
    let stats: Vec<DemoStats> = demos
        .par_iter()
        .zip(&labels)
        .enumerate()
        .map(|(i, (d, labels))| {
            let out = plan(request(data, d)).with_context(|| format!("demo {i}"))?;
            Ok(demo_stats(data, d, labels, &out))
        })
        .collect::<Result<_>>()?;
    let mut states = 0;
    let (mut loss, mut correct, mut tie, mut succ, mut ratio) = (0.0, 0, 0, 0, 0.0);
    let mut ties = TieCounts::default();
    let mut failures = FailureCounts::default();
    for s in &stats {
        if let Some(f) = s.failure {
            failures.add(f);
        }
        states += s.states;
        ties.merge(&s.ties);
        loss += s.loss;
        correct += s.correct;
        tie += s.tie_correct;
        if s.success {
            succ += 1;
            ratio += s.ratio;
        }
    }
    let ns = states.max(1) as f64;
    let per_demo: Vec<DemoScore> = stats
        .iter()
        .map(|s| DemoScore {
            states: s.states,
            correct: s.correct,
            success: s.success,
            deviation_m: s.deviation_m,
        })
        .collect();
    Ok(EvalResult {
        n: demos.len(),
        states,
        loss: loss / ns,
        accuracy: correct as f64 / ns,
        tie_aware_accuracy: tie as f64 / ns,
        rollout_success: succ as f64 / demos.len().max(1) as f64,
        cost_ratio: if succ > 0 {
            ratio / succ as f64
        } else {
            f64::NAN
        },
        mean_deviation_m: bootstrap::mean_deviation(per_demo.iter()),
        ties: ties.breakdown(),
        rollout_failures: failures,
        per_demo,
    })
}

/// A planner as [`evaluate_with`] and [`rollouts_with`] call it: one map and goal to
/// a [`PlanOut`].
pub type Planner<'a> = dyn Fn(PlanRequest) -> Result<PlanOut> + Sync + 'a;

/// A float model's setup on `data`'s grid, its inputs checked against the dataset's.
pub fn float_setup(model: &FloatModel, data: &Dataset) -> Result<Setup> {
    anyhow::ensure!(
        model.map_channels == data.meta.map_channels,
        "model inputs {:?} do not match the dataset's {:?}",
        model.map_channels,
        data.meta.map_channels
    );
    Setup::from_model(model, data.meta.height, data.meta.width)
}

/// Runs `run` with the float model's planner on `data`'s maps: the trainer's forward
/// pass and VI, the policy the argmax of Q_k.
pub fn with_float_planner<R>(
    model: &FloatModel,
    data: &Dataset,
    run: impl FnOnce(&Planner) -> Result<R>,
) -> Result<R> {
    let setup = float_setup(model, data)?;
    let params = setup.net.params_of(model);
    run(&|req: PlanRequest| {
        let plan = float_value_map(&setup, &params, &req.map.layers, req.goal);
        Ok(PlanOut::from_q(plan.q_map(&setup)))
    })
}

/// Evaluates a float model on `demos` of `data`.
pub fn evaluate_float(model: &FloatModel, data: &Dataset, demos: &[Demo]) -> Result<EvalResult> {
    with_float_planner(model, data, |plan| evaluate_with(data, demos, plan))
}

#[cfg(test)]
mod tests {
    use super::{rollout, RolloutFailure};

    /// A 1x4 corridor, goal at column 3: E = action 3, W = action 7.
    fn run(policy: [u8; 4], cost: [f32; 4]) -> Result<Vec<(usize, usize)>, RolloutFailure> {
        rollout(&policy, &cost, 1, 4, (0, 0), (0, 3))
    }

    #[test]
    fn rollout_failures_are_classified() {
        let free = [1.0; 4];
        assert_eq!(
            run([3, 3, 3, 0], free),
            Ok(vec![(0, 0), (0, 1), (0, 2), (0, 3)])
        );
        assert_eq!(run([3, 0, 3, 0], free), Err(RolloutFailure::Blocked));
        assert_eq!(run([3, 7, 3, 0], free), Err(RolloutFailure::Loop));
        let wall = [1.0, 1.0, f32::INFINITY, 1.0];
        assert_eq!(run([3, 3, 3, 0], wall), Err(RolloutFailure::Impassable));
        // An action off the grid counts as not moving.
        assert_eq!(run([1, 3, 3, 0], free), Err(RolloutFailure::Blocked));
    }
}
