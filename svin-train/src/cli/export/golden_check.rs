//! The export's gate: svin-core must reproduce every golden case bit for bit.

use anyhow::{Context, Result};
use svin_core::{Model, I16F16};
use svin_golden::{self as golden, Backend};
use svin_host::deployed::{self, Query};
use svin_reference::golden_gen::CaseInput;

/// Checks svin-core (both backends) against every case of a golden file, bit for bit.
pub fn check_golden_with_core(model_bytes: &[u8], golden_bytes: &[u8]) -> Result<()> {
    let file =
        golden::GoldenFile::parse(golden_bytes).map_err(|e| anyhow::anyhow!("golden file: {e}"))?;
    let model = Model::parse(model_bytes).map_err(|e| anyhow::anyhow!("model: {e}"))?;
    let mut wf = deployed::workspace::<f32>();
    let mut wq = deployed::workspace::<I16F16>();
    for (i, case) in file.cases.iter().enumerate() {
        let input = CaseInput::of_case(case);
        let (start, mr) = (input.start, input.max_rollout);
        let goal = input.goal.unwrap_or((0, 0));
        let mut query = Query::new(&model, input.height, input.width, &input.maps, goal);
        if let Some(border) = &input.border {
            query = query.with_border(border);
        }
        if input.goal.is_none() {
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
