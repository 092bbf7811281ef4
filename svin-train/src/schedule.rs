//! Learning-rate schedules over a run's planned length.
//!
//! The rate at step t (0-based, before the update of step t + 1) is the base
//! rate (`--lr`) times a factor that depends on t and the planned number of
//! steps T, stored with the schedule so a resumed run keeps its curve.

use serde::{Deserialize, Serialize};

/// The schedule kinds the command line offers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScheduleKind {
    /// The base rate throughout.
    Constant,
    /// Half a cosine from the base rate down to 1% of it at the last step.
    Cosine,
    /// The base rate, x0.1 from half of the steps, x0.01 from three quarters.
    Step,
}

impl ScheduleKind {
    /// Every kind by name, as `FromStr` reads them.
    pub const NAMES: &'static [&'static str] = &["constant", "cosine", "step"];
}

impl std::str::FromStr for ScheduleKind {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "constant" => Ok(ScheduleKind::Constant),
            "cosine" => Ok(ScheduleKind::Cosine),
            "step" => Ok(ScheduleKind::Step),
            _ => Err(format!(
                "unknown schedule {s:?}; valid: {}",
                ScheduleKind::NAMES.join(", ")
            )),
        }
    }
}

/// A learning-rate schedule with its horizon.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
pub enum LrSchedule {
    /// The base rate throughout (the trainer's behaviour before schedules).
    Constant,
    /// Cosine decay to 1% of the base rate over `steps` steps.
    Cosine {
        /// Planned steps T.
        steps: u64,
    },
    /// Step decay (x0.1 at T/2, x0.01 at 3T/4).
    Step {
        /// Planned steps T.
        steps: u64,
    },
}

/// The cosine schedule's final share of the base rate.
const COSINE_FLOOR: f64 = 0.01;

impl LrSchedule {
    /// The schedule of `kind` over `steps` planned steps.
    pub fn new(kind: ScheduleKind, steps: u64) -> Self {
        match kind {
            ScheduleKind::Constant => LrSchedule::Constant,
            ScheduleKind::Cosine => LrSchedule::Cosine { steps },
            ScheduleKind::Step => LrSchedule::Step { steps },
        }
    }

    /// The rate for the update that follows step `step`; steps past the horizon
    /// keep the last rate.
    pub fn lr_at(&self, base: f32, step: u64) -> f32 {
        match *self {
            LrSchedule::Constant => base,
            LrSchedule::Cosine { steps } => {
                let x = step.min(steps) as f64 / steps.max(1) as f64;
                let f = COSINE_FLOOR
                    + (1.0 - COSINE_FLOOR) * 0.5 * (1.0 + (std::f64::consts::PI * x).cos());
                (base as f64 * f) as f32
            }
            LrSchedule::Step { steps } => {
                let f = if 4 * step >= 3 * steps {
                    0.01
                } else if 2 * step >= steps {
                    0.1
                } else {
                    1.0
                };
                (base as f64 * f) as f32
            }
        }
    }

    /// Short description for logs.
    pub fn describe(&self) -> String {
        match self {
            LrSchedule::Constant => "constant".into(),
            LrSchedule::Cosine { steps } => format!("cosine over {steps} steps to 1%"),
            LrSchedule::Step { steps } => format!(
                "step decay x0.1 at {}, x0.01 at {}",
                steps / 2,
                3 * steps / 4
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes() {
        assert_eq!(LrSchedule::Constant.lr_at(0.5, 1000), 0.5);
        let c = LrSchedule::Cosine { steps: 100 };
        assert_eq!(c.lr_at(1.0, 0), 1.0);
        assert!((c.lr_at(1.0, 50) - 0.505).abs() < 1e-6);
        assert!((c.lr_at(1.0, 100) - 0.01).abs() < 1e-7);
        assert_eq!(c.lr_at(1.0, 500), c.lr_at(1.0, 100));
        let s = LrSchedule::Step { steps: 100 };
        assert_eq!(
            [s.lr_at(1.0, 49), s.lr_at(1.0, 50), s.lr_at(1.0, 75)],
            [1.0, 0.1, 0.01]
        );
    }
}
