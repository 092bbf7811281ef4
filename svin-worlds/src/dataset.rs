//! Datasets: maps, hidden expert costs and demonstrated paths.
//!
//! A dataset holds maps (input layers plus the expert's hidden cost) and
//! demonstrations (a goal and a path on one map). Train and test
//! demonstrations refer to disjoint sets of maps (the split is by map).
//!
//! Planning model (DESIGN.md section 5): moving with action a from s costs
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

use crate::planner::CostGrid;
use svin_core::ACTIONS;

/// The default per-action step weights l_a of DESIGN.md section 5: 1 for stay
/// and straight moves, sqrt(2) for diagonals.
pub const DEFAULT_STEP_WEIGHTS: [f32; 9] = [
    1.0,
    1.0,
    std::f32::consts::SQRT_2,
    1.0,
    std::f32::consts::SQRT_2,
    1.0,
    std::f32::consts::SQRT_2,
    1.0,
    std::f32::consts::SQRT_2,
];

/// The action index (0..9) that moves from `from` to `to`, if they are one
/// action apart (0 = stay when they are equal).
pub fn action_between(from: (u16, u16), to: (u16, u16)) -> Option<usize> {
    let dr = to.0 as i32 - from.0 as i32;
    let dc = to.1 as i32 - from.1 as i32;
    ACTIONS
        .iter()
        .position(|&(r, c)| r as i32 == dr && c as i32 == dc)
}

/// A labelled state: (cell index `row * W + col`, demonstrated action).
pub type Label = (u32, u8);

impl Demo {
    /// The demo on map `map` toward `goal` along `path` (the planner's `usize` cells,
    /// start to goal).
    pub fn from_cells(map: usize, goal: (usize, usize), path: &[(usize, usize)]) -> Self {
        let cell = |(r, c): (usize, usize)| (r as u16, c as u16);
        Demo {
            map,
            goal: cell(goal),
            path: path.iter().copied().map(cell).collect(),
        }
    }

    /// The demonstrated (state, action) pairs of a validated demo on a grid `width`
    /// wide: the action to the next path state, and "stay" (0) at the goal. A path of
    /// n states gives n labels.
    pub fn labels(&self, width: usize) -> Vec<Label> {
        let cell = |(r, c): (u16, u16)| (r as usize * width + c as usize) as u32;
        let mut out: Vec<Label> = self
            .path
            .windows(2)
            .map(|p| (cell(p[0]), action_between(p[0], p[1]).unwrap_or(0) as u8))
            .collect();
        if let Some(&last) = self.path.last() {
            out.push((cell(last), 0));
        }
        out
    }

    /// The path as `usize` cells, the form [`crate::planner`] takes.
    pub fn path_usize(&self) -> Vec<(usize, usize)> {
        self.path
            .iter()
            .map(|&(r, c)| (r as usize, c as usize))
            .collect()
    }

    /// The start cell (first path state).
    pub fn start(&self) -> (u16, u16) {
        self.path[0]
    }
}

impl Map {
    /// Layer `ch` as a `row * W + col` slice.
    pub fn layer(&self, ch: usize, h: usize, w: usize) -> &[f32] {
        &self.layers[ch * h * w..(ch + 1) * h * w]
    }
}

impl Dataset {
    /// A terrain dataset of one `height` x `width` map (`layers`: orbital image then
    /// elevation, `row * W + col` each; unit expert cost) with `test` as its test split:
    /// the small worlds that tests of metrics and statistics score.
    pub fn one_terrain_map(height: usize, width: usize, layers: Vec<f32>, test: Vec<Demo>) -> Self {
        Dataset {
            meta: DatasetMeta {
                kind: DatasetKind::Terrain,
                height,
                width,
                map_channels: vec![
                    svin_core::model::MapChannel::OrbitalImage,
                    svin_core::model::MapChannel::Elevation,
                ],
                step_weights: DEFAULT_STEP_WEIGHTS,
                seed: 0,
                generator: "test".into(),
            },
            maps: vec![Map {
                layers,
                cost: vec![1.0; height * width],
            }],
            train: vec![],
            test,
        }
    }

    /// Number of map input layers (the goal layer not counted).
    pub fn channels(&self) -> usize {
        self.meta.map_channels.len()
    }

    /// Map `map`'s expert cost on the dataset's grid, with its step weights.
    pub fn cost_grid(&self, map: usize) -> CostGrid<'_> {
        CostGrid::new(
            &self.maps[map].cost,
            self.meta.height,
            self.meta.width,
            &self.meta.step_weights,
        )
    }

    /// The cost-to-go of the expert toward `demo`'s goal on its map (see
    /// [`CostGrid::cost_to_go`]), for tie-aware metrics and cost ratios.
    pub fn cost_to_go(&self, demo: &Demo) -> Vec<f64> {
        self.cost_grid(demo.map)
            .cost_to_go((demo.goal.0 as usize, demo.goal.1 as usize))
    }

    /// Number of labelled states in a split (each path state, goal included).
    pub fn label_count(demos: &[Demo]) -> usize {
        demos.iter().map(|d| d.path.len()).sum()
    }

    /// Checks every invariant a consumer relies on: shapes consistent, input
    /// layers finite, costs positive (or +inf), paths inside the grid, on
    /// passable cells, one action per step, ending at the goal, and train and
    /// test on disjoint maps. The message names the first problem found.
    pub fn validate(&self) -> Result<(), String> {
        self.validate_meta()?;
        for (i, m) in self.maps.iter().enumerate() {
            self.validate_map(m).map_err(|e| format!("map {i}: {e}"))?;
        }
        let mut split_of = vec![0u8; self.maps.len()];
        for (name, bit, demos) in [("train", 1u8, &self.train), ("test", 2u8, &self.test)] {
            for (j, d) in demos.iter().enumerate() {
                let at = || format!("{name} demo {j}");
                self.validate_demo(d)
                    .map_err(|e| format!("{}: {e}", at()))?;
                split_of[d.map] |= bit;
                if split_of[d.map] == 3 {
                    return Err(format!("{}: map {} is used by both splits", at(), d.map));
                }
            }
        }
        Ok(())
    }

    /// Validates the dataset and returns the labels of `demos` (which need not be
    /// stored in it, e.g. a sample of the held-out split), one list per demo.
    pub fn labels_of(&self, demos: &[Demo]) -> anyhow::Result<Vec<Vec<Label>>> {
        self.validate().map_err(anyhow::Error::msg)?;
        demos
            .iter()
            .enumerate()
            .map(|(i, d)| {
                self.validate_demo(d)
                    .map_err(|e| anyhow::anyhow!("demo {i}: {e}"))?;
                Ok(d.labels(self.meta.width))
            })
            .collect()
    }

    fn validate_meta(&self) -> Result<(), String> {
        let (h, w) = (self.meta.height, self.meta.width);
        if h == 0 || w == 0 || h > u16::MAX as usize || w > u16::MAX as usize {
            return Err(format!("grid size {h}x{w} is out of range"));
        }
        if self.channels() == 0 {
            return Err("no map channels".into());
        }
        if let Some(a) = self
            .meta
            .step_weights
            .iter()
            .position(|l| !l.is_finite() || *l < 0.0)
        {
            return Err(format!("step weight l_{a} is not finite and >= 0"));
        }
        Ok(())
    }

    fn validate_map(&self, m: &Map) -> Result<(), String> {
        let (h, w, c) = (self.meta.height, self.meta.width, self.channels());
        if m.layers.len() != c * h * w {
            return Err(format!(
                "{} layer values, expected {c}x{h}x{w} = {}",
                m.layers.len(),
                c * h * w
            ));
        }
        if m.cost.len() != h * w {
            return Err(format!(
                "{} cost values, expected {h}x{w} = {}",
                m.cost.len(),
                h * w
            ));
        }
        if let Some(k) = m.layers.iter().position(|v| !v.is_finite()) {
            let (ch, rc) = (k / (h * w), k % (h * w));
            return Err(format!(
                "layer {ch} is not finite at (row {}, col {})",
                rc / w,
                rc % w
            ));
        }
        if let Some(k) = m.cost.iter().position(|v| v.is_nan() || *v <= 0.0) {
            return Err(format!(
                "cost {} at (row {}, col {}) is not > 0",
                m.cost[k],
                k / w,
                k % w
            ));
        }
        Ok(())
    }

    /// Checks one demo against the maps: its map exists, its path is not empty, ends
    /// at the goal, stays on passable grid cells and moves one action per step.
    fn validate_demo(&self, d: &Demo) -> Result<(), String> {
        let (h, w) = (self.meta.height, self.meta.width);
        if d.map >= self.maps.len() {
            return Err(format!(
                "map {} does not exist ({} maps)",
                d.map,
                self.maps.len()
            ));
        }
        let Some(&last) = d.path.last() else {
            return Err("empty path".into());
        };
        if last != d.goal {
            return Err(format!(
                "path ends at {:?}, not at the goal {:?}",
                last, d.goal
            ));
        }
        let cost = &self.maps[d.map].cost;
        for (k, &(r, cc)) in d.path.iter().enumerate() {
            if r as usize >= h || cc as usize >= w {
                return Err(format!("state {k} ({r}, {cc}) is outside the {h}x{w} grid"));
            }
            if !cost[r as usize * w + cc as usize].is_finite() {
                return Err(format!("state {k} ({r}, {cc}) is on an impassable cell"));
            }
            if k > 0 && !matches!(action_between(d.path[k - 1], (r, cc)), Some(a) if a != 0) {
                return Err(format!("states {} and {k} are not one move apart", k - 1));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_end_with_stay() {
        let d = Demo {
            map: 0,
            goal: (1, 2),
            path: vec![(0, 0), (0, 1), (1, 2)],
        };
        assert_eq!(d.labels(3), vec![(0, 3), (1, 4), (5, 0)]);
    }
}
