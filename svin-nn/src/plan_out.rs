//! What a planner gives back for scoring: its greedy policy and, when it has them, its
//! Q values (the float planners, svin-core on the host).

use crate::vi::argmax9;

/// A planner's output on one map and goal: what the metrics score.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOut {
    /// Greedy action per cell (the planner's own argmax, ties to the lowest index).
    pub policy: Vec<u8>,
    /// Q_k for every cell, `q[cell * 9 + a]`, -inf for off-grid actions, for the
    /// loss; `None` for a planner scored by its policy alone.
    pub q: Option<Vec<f32>>,
}

impl PlanOut {
    /// Output with the policy taken as the argmax of `q`.
    pub fn from_q(q: Vec<f32>) -> Self {
        let policy = q.chunks_exact(9).map(|c| argmax9(c) as u8).collect();
        Self::with_q(q, policy)
    }

    /// Output of a planner with its own greedy policy and Q values.
    pub fn with_q(q: Vec<f32>, policy: Vec<u8>) -> Self {
        PlanOut { policy, q: Some(q) }
    }

    /// Output of a planner that exposes only its greedy policy (no loss).
    pub fn policy_only(policy: Vec<u8>) -> Self {
        PlanOut { policy, q: None }
    }
}
