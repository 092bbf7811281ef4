//! Evaluation of exported `.svin` models through svin-core's backends.

use super::eval::Backend;
use crate::data::{Dataset, Demo};
use crate::metrics::EvalResult;
use anyhow::{bail, Result};

/// Metrics of an exported model on `demos`.
pub fn evaluate_svin(
    _bytes: &[u8],
    _backend: Backend,
    _data: &Dataset,
    _demos: &[Demo],
) -> Result<EvalResult> {
    bail!("evaluating exported .svin models needs svin-core's planner API, which this build does not include yet")
}
