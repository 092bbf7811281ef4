//! The export's gate: svin-core must reproduce every golden case bit for bit.

use crate::deployed::{self, Query};
use anyhow::{Context, Result};
use svin_core::{Model, I16F16};
use svin_golden::{self as golden, Backend};

/// Checks svin-core (both backends) against every case of a golden file, bit for bit.
pub fn check_golden_with_core(model_bytes: &[u8], golden_bytes: &[u8]) -> Result<()> {
    let file =
        golden::GoldenFile::parse(golden_bytes).map_err(|e| anyhow::anyhow!("golden file: {e}"))?;
    let model = Model::parse(model_bytes).map_err(|e| anyhow::anyhow!("model: {e}"))?;
    let mut wf = deployed::workspace::<f32>();
    let mut wq = deployed::workspace::<I16F16>();
    for (i, case) in file.cases.iter().enumerate() {
        let maps: Vec<f32> = (0..case.maps.len() / 4)
            .map(|j| case.map_value(j))
            .collect();
        let (h, w) = (usize::from(case.height), usize::from(case.width));
        let border: Vec<f32> = (0..case.border_len())
            .map(|j| case.border_value(j))
            .collect();
        let start = (usize::from(case.start.0), usize::from(case.start.1));
        let mr = usize::from(case.max_rollout);
        let (gr, gc) = case.goal.unwrap_or((0, 0));
        let mut query = Query::new(&model, h, w, &maps, (usize::from(gr), usize::from(gc)));
        if !border.is_empty() {
            query = query.with_border(&border);
        }
        if case.goal.is_none() {
            query = query.beyond();
        }
        let out = match case.backend {
            Backend::F32 => deployed::run_core(&mut wf, &query, start, mr),
            Backend::Q16 => deployed::run_core(&mut wq, &query, start, mr),
        }
        .with_context(|| format!("case {i} ({})", case.name))?;
        golden::compare(case, &out).map_err(|m| {
            anyhow::anyhow!(
                "svin-core differs from the reference: {}",
                golden::CaseMismatch {
                    model: file.model,
                    case: i,
                    case_name: case.name,
                    mismatch: m
                }
            )
        })?;
    }
    Ok(())
}
