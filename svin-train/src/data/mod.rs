//! Datasets: maps, hidden expert costs and demonstrated paths.
//!
//! A dataset holds maps (input layers plus the expert's hidden cost) and
//! demonstrations (a goal and a path on one map). Train and test
//! demonstrations refer to disjoint sets of maps (the split is by map).
//!
//! Planning model (DESIGN.md section 3): moving with action a from s costs
//! `l_a * cost(s)`; a cell with infinite cost is impassable. Expert paths are
//! shortest paths under that cost. The demonstrated label at each path state
//! is the action to the next state; the goal state contributes a "stay"
//! (action 0) label, so a path of n states gives n labelled states.

use serde::{Deserialize, Serialize};

/// Which generator made a dataset.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
pub enum DatasetKind {
    /// Random rectangular obstacles with a border (the paper's grid world).
    GridWorld,
    /// Mars-like terrain tiles (our stand-in for the paper's Jezero set).
    Terrain,
}

/// Facts about a dataset as a whole.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct DatasetMeta {
    /// Generator.
    pub kind: DatasetKind,
    /// Grid height (cells).
    pub height: usize,
    /// Grid width (cells).
    pub width: usize,
    /// Map input layers, in order (the goal layer is not stored; it follows them).
    pub map_channels: Vec<svin_core::model::MapChannel>,
    /// Per-action step weights l_a the expert used.
    pub step_weights: [f32; 9],
    /// Seed the dataset was generated from.
    pub seed: u64,
    /// Free-form description of generator parameters.
    pub generator: String,
}

/// One map: the learner's input layers and the expert's hidden cost.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Map {
    /// Input layers, `index = (ch * H + row) * W + col`.
    pub layers: Vec<f32>,
    /// Expert cost per cell (> 0), `f32::INFINITY` where impassable; `row * W + col`.
    pub cost: Vec<f32>,
}

/// One demonstration: a goal and the expert path to it.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Demo {
    /// Index into [`Dataset::maps`].
    pub map: usize,
    /// Goal cell (row, col); equals the last path cell.
    pub goal: (u16, u16),
    /// States from the start to the goal, both included; consecutive states
    /// differ by one of the 9 actions.
    pub path: Vec<(u16, u16)>,
}

/// A whole dataset.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Dataset {
    /// Description.
    pub meta: DatasetMeta,
    /// All maps of both splits.
    pub maps: Vec<Map>,
    /// Training demonstrations.
    pub train: Vec<Demo>,
    /// Held-out demonstrations (on maps no training demo uses).
    pub test: Vec<Demo>,
}
