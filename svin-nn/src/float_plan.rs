//! The float planner: a trainer-side model's reward net and value iteration, in f32
//! as trained. The one place that turns map layers and a goal into the float reward
//! and value maps, for training, evaluation, `plan`, export and the simulator.

use crate::model::FloatModel;
use crate::net::{make_input, Net, NetWorkspace};
use crate::vi::{q_map, value_iteration, ViParams};
use anyhow::Result;
use svin_core::model::UpdateRule;

/// Everything fixed about a float model on one grid: architecture and VI settings.
#[derive(Debug, Clone)]
pub struct Setup {
    /// Architecture.
    pub net: Net,
    /// Value-iteration settings.
    pub vi: ViParams,
}

impl Setup {
    /// Architecture and VI settings of a float model, validated.
    pub fn from_model(m: &FloatModel, h: usize, w: usize) -> Result<Self> {
        let net = Net::from_model(m)?;
        let vi = vi_params(m, h, w);
        vi.validate()?;
        Ok(Setup { net, vi })
    }
}

/// The model's VI settings on an `h x w` grid.
pub fn vi_params(m: &FloatModel, h: usize, w: usize) -> ViParams {
    ViParams {
        h,
        w,
        k: m.iterations,
        gamma: m.gamma,
        beta: m.beta,
        l: m.step_weights,
        hard: m.update == UpdateRule::Hard,
    }
}

/// Reusable buffers of [`float_reward`]: the net input and the net's activations
/// (which the training backward reads).
#[derive(Default)]
pub struct FloatScratch {
    /// Map layers plus the one-hot goal layer.
    pub input: Vec<f32>,
    /// Activations of the last forward.
    pub net: NetWorkspace,
}

/// The reward map R (`row * W + col`) of `layers` (the map input layers, goal not
/// included) for `goal`: the reward net on the layers plus a one-hot goal layer.
pub fn float_reward(
    setup: &Setup,
    params: &[f32],
    layers: &[f32],
    goal: (usize, usize),
    scratch: &mut FloatScratch,
) -> Vec<f32> {
    float_reward_opt(setup, params, layers, Some(goal), scratch)
}

/// [`float_reward`] with an optional goal: `None` leaves the goal layer all
/// zero, for the global reward mosaic (`svin_host::global::reward_mosaic`),
/// where the goal is the global value map's terminal instead.
pub fn float_reward_opt(
    setup: &Setup,
    params: &[f32],
    layers: &[f32],
    goal: Option<(usize, usize)>,
    scratch: &mut FloatScratch,
) -> Vec<f32> {
    let p = &setup.vi;
    make_input(layers, p.h, p.w, goal, &mut scratch.input);
    setup
        .net
        .forward(params, &scratch.input, p.h, p.w, &mut scratch.net)
        .to_vec()
}

/// What the float planner computes for one map and goal.
#[derive(Debug, Clone, PartialEq)]
pub struct FloatPlan {
    /// Reward map R (`row * W + col`).
    pub reward: Vec<f32>,
    /// Value map V_k (`row * W + col`).
    pub value: Vec<f32>,
}

impl FloatPlan {
    /// Q_k for every cell, `q[cell * 9 + a]`, off-grid actions -inf.
    pub fn q_map(&self, setup: &Setup) -> Vec<f32> {
        q_map(&setup.vi, &self.reward, &self.value)
    }
}

/// The float value map: R from the reward net, then k value-iteration updates.
pub fn float_value_map(
    setup: &Setup,
    params: &[f32],
    layers: &[f32],
    goal: (usize, usize),
) -> FloatPlan {
    let reward = float_reward(setup, params, layers, goal, &mut FloatScratch::default());
    let value = value_iteration(&setup.vi, &reward);
    FloatPlan { reward, value }
}
