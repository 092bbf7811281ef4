//! How an expert chooses among several optimal actions (`svin-train gen --ties`, grid worlds).
//!
//! On a grid world with unit costs and sqrt(2) diagonals about a third of the
//! path states have more than one optimal action, so the tie rule decides a
//! third of the labels. The rule is part of the data: a learner can only
//! copy it through the near-ties of its own Q values.

use super::{step, CostGrid};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// The expert's tie rule.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum TieRule {
    /// The optimal action with the lowest index (the greedy policy's own rule).
    Lowest,
    /// Uniformly at random among the optimal actions (seeded).
    Random,
    /// Follow the reverse-Dijkstra tree ([`CostGrid::reverse_dijkstra`]): the optimal
    /// successor settled first, like the public VIN generator's expert.
    Dijkstra,
}

impl std::str::FromStr for TieRule {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "lowest" => Ok(TieRule::Lowest),
            "random" => Ok(TieRule::Random),
            "dijkstra" => Ok(TieRule::Dijkstra),
            _ => Err(format!(
                "unknown tie rule {s:?}; valid: {}",
                TieRule::NAMES.join(", ")
            )),
        }
    }
}

impl TieRule {
    /// Every rule by name, as [`TieRule::name`] writes and `FromStr` reads it.
    pub const NAMES: &'static [&'static str] = &["lowest", "random", "dijkstra"];

    /// The name used on the command line and in dataset descriptions.
    pub fn name(self) -> &'static str {
        match self {
            TieRule::Lowest => "lowest",
            TieRule::Random => "random",
            TieRule::Dijkstra => "dijkstra",
        }
    }
}

/// The expert toward one goal on one cost map, under a tie rule.
pub struct Expert<'a> {
    grid: CostGrid<'a>,
    rule: TieRule,
    ctg: Vec<f64>,
    next: Vec<usize>,
}

impl<'a> Expert<'a> {
    /// Runs the reverse Dijkstra search toward `goal`.
    pub fn new(rule: TieRule, grid: CostGrid<'a>, goal: (usize, usize)) -> Self {
        let (ctg, next) = grid.reverse_dijkstra(goal);
        Expert {
            grid,
            rule,
            ctg,
            next,
        }
    }

    /// The minimum cost to the goal from every cell.
    pub fn cost_to_go(&self) -> &[f64] {
        &self.ctg
    }

    /// The expert path from `start` to the goal (both included), `None` if
    /// unreachable. Only [`TieRule::Random`] draws from `rng`, once per state
    /// with more than one optimal action.
    pub fn path(&self, start: (usize, usize), rng: &mut impl Rng) -> Option<Vec<(usize, usize)>> {
        let (h, w) = (self.grid.h, self.grid.w);
        self.grid
            .expert_path_with(&self.ctg, start, |cell, set| match self.rule {
                TieRule::Lowest => lowest(set),
                TieRule::Random if set.count_ones() > 1 => {
                    nth_set_bit(set, rng.random_range(0..set.count_ones()))
                }
                TieRule::Random => lowest(set),
                TieRule::Dijkstra => {
                    let n = self.next[cell.0 * w + cell.1];
                    (1..9).find(|&a| step(h, w, cell.0, cell.1, a) == Some((n / w, n % w)))
                }
            })
    }

    /// The optimal actions at `cell` as a bit set (see [`CostGrid::optimal_actions`]).
    pub fn optimal_actions(&self, cell: (usize, usize)) -> u16 {
        self.grid.optimal_actions(&self.ctg, cell)
    }
}

fn lowest(set: u16) -> Option<usize> {
    (1..9).find(|a| set & (1 << a) != 0)
}

fn nth_set_bit(set: u16, n: u32) -> Option<usize> {
    (0..16).filter(|a| set & (1 << a) != 0).nth(n as usize)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    const L: [f32; 9] = crate::DEFAULT_STEP_WEIGHTS;

    fn moves(path: &[(usize, usize)]) -> Vec<(isize, isize)> {
        path.windows(2)
            .map(|p| {
                (
                    p[1].0 as isize - p[0].0 as isize,
                    p[1].1 as isize - p[0].1 as isize,
                )
            })
            .collect()
    }

    #[test]
    fn rules_differ_on_an_open_grid_and_stay_optimal() {
        // From (4, 0) to (0, 2) on an open 5x7 grid: 2 NE and 2 N moves in
        // any order.
        let (h, w) = (5, 7);
        let cost = vec![1.0f32; h * w];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let grid = CostGrid::new(&cost, h, w, &L);
        let path =
            |rule, rng: &mut ChaCha8Rng| Expert::new(rule, grid, (0, 2)).path((4, 0), rng).unwrap();
        let lowest = path(TieRule::Lowest, &mut rng);
        let dijkstra = path(TieRule::Dijkstra, &mut rng);
        let ctg = grid.cost_to_go((0, 2));
        for p in [&lowest, &dijkstra] {
            let c = grid.path_cost(p);
            assert!((c - ctg[4 * w]).abs() < 1e-9);
        }
        // Lowest index: N (1) before NE (2), so the straight moves come first;
        // Dijkstra settles the diagonal neighbour (closer to the goal) first.
        assert_eq!(moves(&lowest)[0], (-1, 0));
        assert_eq!(moves(&dijkstra)[0], (-1, 1));
        let randoms: std::collections::BTreeSet<_> = (0..20)
            .map(|_| moves(&path(TieRule::Random, &mut rng)))
            .collect();
        assert!(
            randoms.len() >= 3,
            "random ties gave {} paths",
            randoms.len()
        );
    }
}
