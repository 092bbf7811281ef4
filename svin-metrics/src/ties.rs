//! Where the expert had a choice: accuracy split by tie and non-tie labels,
//! and the score of the exact planner (the ceiling any learned planner is held to).
//!
//! A label is a *tie* when more than one action is optimal under the
//! expert's true cost ([`svin_worlds::planner::CostGrid::optimal_actions`]). On a tie the
//! paper's accuracy rewards only the one optimal action the expert happened
//! to take, so it measures how well a model copies the expert's tie rule.
//! The *exact planner* is the argmax of the true Q values with the lowest
//! action index on ties (what any planner with a perfect reward and exactly
//! equal tied Q values does): its accuracy is the share of labels that the
//! lowest-index rule reproduces, 100% on data whose expert uses that rule.
//! The *move accuracy* leaves out the goal's "stay" label, the label set
//! VIN's own code scores.

use serde::Serialize;

/// Label counts of one evaluation, summed over demonstrations.
#[derive(Default, Debug, Clone, Copy, PartialEq, Eq)]
pub struct TieCounts {
    labels: usize,
    ties: usize,
    correct_on_ties: usize,
    correct_off_ties: usize,
    moves: usize,
    correct_moves: usize,
    exact_correct: usize,
    exact_correct_on_ties: usize,
}

/// The tie analysis of an evaluation (shares in 0..=1; NaN, `null` in JSON,
/// where a share has no labels).
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct TieBreakdown {
    /// Labels where the expert had more than one optimal action.
    pub tie_labels: usize,
    /// Their share of all labels.
    pub tie_share: f64,
    /// Model accuracy on tie labels.
    pub accuracy_on_ties: f64,
    /// Model accuracy on the other labels (one optimal action, goal included).
    pub accuracy_off_ties: f64,
    /// Model accuracy without the goal's "stay" labels (VIN's label set).
    pub move_accuracy: f64,
    /// Accuracy of the exact planner on the true cost, lowest index on ties.
    pub exact_planner_accuracy: f64,
    /// The exact planner's accuracy on tie labels.
    pub exact_planner_accuracy_on_ties: f64,
}

fn share(n: usize, of: usize) -> f64 {
    if of == 0 {
        f64::NAN
    } else {
        n as f64 / of as f64
    }
}

impl TieCounts {
    /// Counts one label: `optimal` is the bit set of optimal actions (bit 0
    /// alone at the goal), `label` the expert's action, `predicted` the model's.
    pub fn add(&mut self, optimal: u16, label: usize, predicted: usize) {
        let correct = predicted == label;
        let tie = optimal.count_ones() > 1;
        // Lowest set bit = lowest-index optimal action; 0 ("stay") when empty.
        let exact = if optimal == 0 {
            0
        } else {
            optimal.trailing_zeros() as usize
        };
        self.labels += 1;
        if tie {
            self.ties += 1;
            self.correct_on_ties += correct as usize;
            self.exact_correct_on_ties += (exact == label) as usize;
        } else {
            self.correct_off_ties += correct as usize;
        }
        if optimal != 1 {
            self.moves += 1;
            self.correct_moves += correct as usize;
        }
        self.exact_correct += (exact == label) as usize;
    }

    /// Adds the counts of another set of labels.
    pub fn merge(&mut self, o: &TieCounts) {
        self.labels += o.labels;
        self.ties += o.ties;
        self.correct_on_ties += o.correct_on_ties;
        self.correct_off_ties += o.correct_off_ties;
        self.moves += o.moves;
        self.correct_moves += o.correct_moves;
        self.exact_correct += o.exact_correct;
        self.exact_correct_on_ties += o.exact_correct_on_ties;
    }

    /// The shares.
    pub fn breakdown(&self) -> TieBreakdown {
        TieBreakdown {
            tie_labels: self.ties,
            tie_share: share(self.ties, self.labels),
            accuracy_on_ties: share(self.correct_on_ties, self.ties),
            accuracy_off_ties: share(self.correct_off_ties, self.labels - self.ties),
            move_accuracy: share(self.correct_moves, self.moves),
            exact_planner_accuracy: share(self.exact_correct, self.labels),
            exact_planner_accuracy_on_ties: share(self.exact_correct_on_ties, self.ties),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_ties_goal_and_exact_planner() {
        let mut c = TieCounts::default();
        c.add(0b110, 2, 2); // tie N/NE, expert NE, model NE (exact planner: N)
        c.add(0b110, 1, 2); // tie N/NE, expert N, model NE (exact planner: N)
        c.add(0b1000, 3, 3); // E alone is optimal, model right
        c.add(1, 0, 5); // goal "stay", model wrong
        let b = c.breakdown();
        assert_eq!(b.tie_labels, 2);
        assert_eq!(b.tie_share, 0.5);
        assert_eq!(b.accuracy_on_ties, 0.5);
        assert_eq!(b.accuracy_off_ties, 0.5);
        assert_eq!(b.move_accuracy, 2.0 / 3.0);
        // The exact planner is wrong only on the first label.
        assert_eq!(b.exact_planner_accuracy, 0.75);
        assert_eq!(b.exact_planner_accuracy_on_ties, 0.5);
    }
}
