//! Held-out metrics: loss, accuracy, tie-aware accuracy, rollout success and
//! cost ratio (issue 3, "Metrics").
//!
//! - *loss*: mean Eq. 7 cross-entropy over all labelled states (as in training).
//! - *accuracy*: share of labelled states where argmax_a Q_k (lowest index on
//!   ties) equals the demonstrated action (the goal's label is "stay").
//! - *tie-aware accuracy*: share where that action is one of the optimal
//!   actions under the expert's true cost-to-go ([`crate::planner::optimal_actions`]).
//! - *rollout success*: share of demos whose greedy rollout from the demo's
//!   start reaches the goal. A rollout fails when it takes "stay" before the
//!   goal, enters an impassable cell (true cost infinite) or revisits a cell;
//!   a deterministic greedy policy that revisits a cell loops forever, so
//!   this bounds the rollout by H*W moves.
//! - *cost ratio*: mean over successful rollouts of true path cost of the
//!   rollout over that of the demo (>= 1 up to float error, since the expert
//!   is optimal); `null` in JSON (NaN) when no rollout succeeds.

use crate::data::{Dataset, Demo, Map};
use crate::model::FloatModel;
use crate::nn::make_input;
use crate::planner::{cost_to_go, optimal_actions, path_cost, step};
use crate::train::{cross_entropy, demo_labels, prepare, Setup};
use crate::vi::{argmax9, q_map, value_iteration};
use anyhow::{Context, Result};
use rayon::prelude::*;
use serde::Serialize;

/// Metrics of a model on a set of demonstrations.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct EvalResult {
    /// Demonstrations evaluated.
    pub n: usize,
    /// Labelled states evaluated.
    pub states: usize,
    /// Mean cross-entropy per labelled state.
    pub loss: f64,
    /// Argmax equals the demonstrated action.
    pub accuracy: f64,
    /// Argmax is an optimal action under the true cost.
    pub tie_aware_accuracy: f64,
    /// Share of greedy rollouts reaching the goal.
    pub rollout_success: f64,
    /// Mean rollout/demo true cost over successful rollouts (NaN if none).
    pub cost_ratio: f64,
}

#[derive(Default)]
struct DemoStats {
    states: usize,
    loss: f64,
    correct: usize,
    tie_correct: usize,
    success: bool,
    ratio: f64,
}

/// A planner's output on one map and goal.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOut {
    /// Q_k for every cell, `q[cell * 9 + a]`, -inf for off-grid actions.
    pub q: Vec<f32>,
    /// Greedy action per cell (the planner's own argmax, ties to the lowest index).
    pub policy: Vec<u8>,
}

impl PlanOut {
    /// Output with the policy taken as the argmax of `q`.
    pub fn from_q(q: Vec<f32>) -> Self {
        let policy = q.chunks_exact(9).map(|c| argmax9(c) as u8).collect();
        PlanOut { q, policy }
    }
}

/// Greedy rollout of a policy (`policy[cell]`) from `start`; `None` on
/// failure (see the module docs).
pub fn rollout(
    policy: &[u8],
    cost: &[f32],
    h: usize,
    w: usize,
    start: (usize, usize),
    goal: (usize, usize),
) -> Option<Vec<(usize, usize)>> {
    let mut seen = vec![false; h * w];
    let mut cur = start;
    let mut path = vec![cur];
    seen[cur.0 * w + cur.1] = true;
    while cur != goal {
        let s = cur.0 * w + cur.1;
        let a = policy[s] as usize;
        if a == 0 {
            return None;
        }
        let next = step(h, w, cur.0, cur.1, a)?;
        let n = next.0 * w + next.1;
        if seen[n] || !cost[n].is_finite() {
            return None;
        }
        seen[n] = true;
        path.push(next);
        cur = next;
    }
    Some(path)
}

fn demo_stats(data: &Dataset, demo: &Demo, out: &PlanOut) -> Result<DemoStats> {
    let q = &out.q;
    let (h, w) = (data.meta.height, data.meta.width);
    let map = &data.maps[demo.map];
    let l = &data.meta.step_weights;
    let goal = (demo.goal.0 as usize, demo.goal.1 as usize);
    let labels = demo_labels(demo, h, w)?;
    let ctg = cost_to_go(&map.cost, h, w, goal, l);
    let mut st = DemoStats::default();
    for &(cell, a) in &labels {
        let cell = cell as usize;
        let qs: [f32; 9] = q[cell * 9..cell * 9 + 9].try_into().expect("9 actions");
        let (lv, _) = cross_entropy(&qs, a as usize);
        let best = out.policy[cell] as usize;
        st.states += 1;
        st.loss += lv;
        st.correct += (best == a as usize) as usize;
        let opt = optimal_actions(&map.cost, &ctg, h, w, (cell / w, cell % w), l);
        st.tie_correct += (opt & (1 << best) != 0) as usize;
    }
    let start = (demo.path[0].0 as usize, demo.path[0].1 as usize);
    if let Some(path) = rollout(&out.policy, &map.cost, h, w, start, goal) {
        let demo_path: Vec<(usize, usize)> = demo
            .path
            .iter()
            .map(|&(r, c)| (r as usize, c as usize))
            .collect();
        let dc = path_cost(&map.cost, w, &demo_path, l);
        let rc = path_cost(&map.cost, w, &path, l);
        st.success = true;
        st.ratio = if dc > 0.0 { rc / dc } else { 1.0 };
    }
    Ok(st)
}

/// Evaluates any planner given as `q_fn(map, goal) -> PlanOut` on `demos` of `data`.
pub fn evaluate_with<F>(data: &Dataset, demos: &[Demo], q_fn: F) -> Result<EvalResult>
where
    F: Fn(&Map, (usize, usize)) -> Result<PlanOut> + Sync,
{
    prepare(data, demos)?;
    let stats: Vec<DemoStats> = demos
        .par_iter()
        .enumerate()
        .map(|(i, d)| {
            let goal = (d.goal.0 as usize, d.goal.1 as usize);
            let q = q_fn(&data.maps[d.map], goal).with_context(|| format!("demo {i}"))?;
            demo_stats(data, d, &q).with_context(|| format!("demo {i}"))
        })
        .collect::<Result<_>>()?;
    let mut states = 0;
    let (mut loss, mut correct, mut tie, mut succ, mut ratio) = (0.0, 0, 0, 0, 0.0);
    for s in &stats {
        states += s.states;
        loss += s.loss;
        correct += s.correct;
        tie += s.tie_correct;
        if s.success {
            succ += 1;
            ratio += s.ratio;
        }
    }
    let ns = states.max(1) as f64;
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
    })
}

/// Q_k map of a float model on one map and goal.
pub fn float_q_map(setup: &Setup, params: &[f32], map: &Map, goal: (usize, usize)) -> Vec<f32> {
    let p = &setup.vi;
    let mut input = Vec::new();
    make_input(&map.layers, p.h, p.w, goal, &mut input);
    let mut ws = crate::nn::NetWorkspace::default();
    let r = setup
        .net
        .forward(params, &input, p.h, p.w, &mut ws)
        .to_vec();
    let v = value_iteration(p, &r);
    q_map(p, &r, &v)
}

/// Evaluates a float model on `demos` of `data`.
pub fn evaluate_float(model: &FloatModel, data: &Dataset, demos: &[Demo]) -> Result<EvalResult> {
    let (h, w) = (data.meta.height, data.meta.width);
    anyhow::ensure!(
        model.map_channels == data.meta.map_channels,
        "model inputs {:?} do not match the dataset's {:?}",
        model.map_channels,
        data.meta.map_channels
    );
    let setup = Setup::from_model(model, h, w)?;
    let params = setup.net.params_of(model);
    evaluate_with(data, demos, |map, goal| {
        Ok(PlanOut::from_q(float_q_map(&setup, &params, map, goal)))
    })
}
