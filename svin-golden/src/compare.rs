//! Bit-for-bit comparison of expected and actual outputs, and its report.

use core::fmt;

use crate::outputs::{outcome_code, Backend, PlanOutputs};

/// Which output differs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum OutputName {
    /// Backend or grid dimensions.
    Shape,
    /// Reward map.
    Reward,
    /// Value map.
    Value,
    /// Policy map.
    Policy,
    /// Rollout path length.
    PathLength,
    /// A rollout path cell.
    Path,
    /// Rollout outcome.
    Outcome,
    /// Saturation count.
    Saturations,
}

impl OutputName {
    /// Lower-case name as printed.
    pub const fn name(self) -> &'static str {
        match self {
            OutputName::Shape => "shape",
            OutputName::Reward => "reward",
            OutputName::Value => "value",
            OutputName::Policy => "policy",
            OutputName::PathLength => "path-length",
            OutputName::Path => "path",
            OutputName::Outcome => "outcome",
            OutputName::Saturations => "saturations",
        }
    }
}

/// First difference between expected and actual outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Mismatch {
    /// Backend of the case (decides how values print).
    pub backend: Backend,
    /// Output that differs.
    pub output: OutputName,
    /// Flat cell index (maps), path index (path), else 0.
    pub index: usize,
    /// (row, col) of the cell for map outputs.
    pub cell: Option<(u16, u16)>,
    /// Expected raw value (bits, action, cell packed `row << 16 | col`, code).
    pub expected: u32,
    /// Actual raw value, same encoding.
    pub actual: u32,
}

struct Raw(Backend, OutputName, u32);

impl fmt::Display for Raw {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Raw(backend, output, v) = *self;
        match output {
            OutputName::Reward | OutputName::Value => match backend {
                Backend::F32 => write!(f, "0x{v:08x} ({:e})", f32::from_bits(v)),
                Backend::Q16 => write!(f, "0x{v:08x} ({})", f64::from(v as i32) / 65536.0),
            },
            OutputName::Path => write!(f, "({}, {})", v >> 16, v & 0xFFFF),
            _ => write!(f, "{v}"),
        }
    }
}

impl fmt::Display for Mismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.backend.name(), self.output.name())?;
        match self.output {
            OutputName::Reward | OutputName::Value | OutputName::Policy => {
                write!(f, " first differs at cell {}", self.index)?;
                if let Some((r, c)) = self.cell {
                    write!(f, " (row {r}, col {c})")?;
                }
            }
            OutputName::Path => write!(f, " first differs at step {}", self.index)?,
            _ => {}
        }
        write!(
            f,
            ": expected {}, got {}",
            Raw(self.backend, self.output, self.expected),
            Raw(self.backend, self.output, self.actual)
        )
    }
}

/// A [`Mismatch`] with the model and case it belongs to, for reports.
#[derive(Debug, Clone, Copy)]
pub struct CaseMismatch<'a> {
    /// Model name.
    pub model: &'a str,
    /// Case index in its file.
    pub case: usize,
    /// Case label.
    pub case_name: &'a str,
    /// The difference.
    pub mismatch: Mismatch,
}

impl fmt::Display for CaseMismatch<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "model {} case {} ({}): {}",
            self.model, self.case, self.case_name, self.mismatch
        )
    }
}

/// Compares every output bit for bit; returns the first difference in the
/// order shape, reward, value, policy, path length, path, outcome,
/// saturations.
pub fn compare(expected: &impl PlanOutputs, actual: &impl PlanOutputs) -> Result<(), Mismatch> {
    let backend = expected.backend();
    let fail = |output, index, cell, e, a| {
        Err(Mismatch {
            backend,
            output,
            index,
            cell,
            expected: e,
            actual: a,
        })
    };
    let (h, w) = expected.dims();
    let (ah, aw) = actual.dims();
    if backend != actual.backend() {
        let (e, a) = (backend.code(), actual.backend().code());
        return fail(OutputName::Shape, 0, None, e.into(), a.into());
    }
    if (h, w) != (ah, aw) {
        let pack = |h: u16, w: u16| u32::from(h) << 16 | u32::from(w);
        return fail(OutputName::Shape, 0, None, pack(h, w), pack(ah, aw));
    }
    let cells = usize::from(h) * usize::from(w);
    // w >= 1 whenever there is a cell to report; max(1) keeps this total.
    let wd = usize::from(w).max(1);
    let rc = |i: usize| Some(((i / wd) as u16, (i % wd) as u16));
    for i in 0..cells {
        let (e, a) = (expected.reward_bits(i), actual.reward_bits(i));
        if e != a {
            return fail(OutputName::Reward, i, rc(i), e, a);
        }
    }
    for i in 0..cells {
        let (e, a) = (expected.value_bits(i), actual.value_bits(i));
        if e != a {
            return fail(OutputName::Value, i, rc(i), e, a);
        }
    }
    for i in 0..cells {
        let (e, a) = (expected.action(i), actual.action(i));
        if e != a {
            return fail(OutputName::Policy, i, rc(i), e.into(), a.into());
        }
    }
    let (en, an) = (expected.path_len(), actual.path_len());
    for i in 0..en.min(an) {
        let pack = |(r, c): (u16, u16)| u32::from(r) << 16 | u32::from(c);
        let (e, a) = (pack(expected.path_cell(i)), pack(actual.path_cell(i)));
        if e != a {
            return fail(OutputName::Path, i, None, e, a);
        }
    }
    if en != an {
        return fail(OutputName::PathLength, 0, None, en as u32, an as u32);
    }
    let (e, a) = (
        outcome_code(expected.outcome()),
        outcome_code(actual.outcome()),
    );
    if e != a {
        return fail(OutputName::Outcome, 0, None, e.into(), a.into());
    }
    let (e, a) = (expected.saturations(), actual.saturations());
    if e != a {
        return fail(OutputName::Saturations, 0, None, e, a);
    }
    Ok(())
}
