//! Ticks of each step of a sliced plan, by kind of step: the per-row and per-sweep figures
//! and the measurements the worst-case bound is derived from and checked against.

use svin_core::PlanProgress;

use crate::{ticks, Out};

/// SysTick ticks of the steps of one sliced plan, run one step per slice.
#[derive(Default, Clone, Copy)]
pub struct StepTicks {
    /// `plan_begin` (the input checks and conversions).
    pub begin: u64,
    /// Largest reward-net step, and all of them.
    pub net_max: u64,
    pub net_sum: u64,
    /// Preparing value iteration.
    pub prepare: u64,
    /// Largest sweep, all of them, and how many ran.
    pub sweep_max: u64,
    pub sweep_sum: u64,
    pub sweeps: u32,
    /// The policy map.
    pub policy: u64,
    /// Steps the plan took.
    pub steps: u32,
}

/// Times each slice of a plan from the progress after it: the step it ran is the one
/// `progress.steps` counts (a plan of `net_steps` net steps: net steps, the preparation,
/// sweeps, then the policy map, which ends the plan).
pub struct StepClock {
    pub t: StepTicks,
    last: u64,
    net_steps: u32,
}

impl StepClock {
    /// Starts timing now, for a plan of `net_steps` reward-net steps.
    pub fn start(net_steps: u32) -> Self {
        Self {
            t: StepTicks::default(),
            net_steps,
            last: ticks(),
        }
    }

    /// Records the slice that has just ended with `p`; its own bookkeeping is not counted.
    pub fn slice(&mut self, p: &PlanProgress) {
        let d = ticks() - self.last;
        let t = &mut self.t;
        t.steps = p.steps;
        match p.steps.checked_sub(1) {
            None => t.begin = d,
            Some(i) if i < self.net_steps => {
                t.net_max = t.net_max.max(d);
                t.net_sum += d;
            }
            Some(i) if i == self.net_steps => t.prepare = d,
            Some(_) if p.is_done() => t.policy = d,
            Some(_) => {
                t.sweep_max = t.sweep_max.max(d);
                t.sweep_sum += d;
                t.sweeps += 1;
            }
        }
        self.last = ticks();
    }
}

impl StepTicks {
    /// Total ticks of the plan's steps.
    pub fn total(&self) -> u64 {
        self.begin + self.net_sum + self.prepare + self.sweep_sum + self.policy
    }

    /// The record's fields after its key.
    pub fn print(&self, out: &mut Out, key: core::fmt::Arguments<'_>, verdict: &str) {
        out.line(format_args!(
            "{key} begin {} net_max {} net_sum {} prepare {} sweep_max {} sweep_sum {} sweeps {} policy {} steps {} total {} {verdict}",
            self.begin,
            self.net_max,
            self.net_sum,
            self.prepare,
            self.sweep_max,
            self.sweep_sum,
            self.sweeps,
            self.policy,
            self.steps,
            self.total()
        ));
    }
}
