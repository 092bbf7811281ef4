//! The chosen failures as a figure: each one's reward and value maps (planned
//! again by the same model), its rollout and caption, drawn by
//! [`crate::figures::render_failure_figure`].

use super::select::failure_name;
use crate::figures::{render_failure_figure, FailureCase, FailureFigure};
use anyhow::{Context, Result};
use std::path::Path;
use svin_metrics::{DemoRollout, Failed, PlanRequest};
use svin_train::cli::eval_model::{EvalModel, PlanFields};
use svin_worlds::{Dataset, Demo};

/// A failed rollout to draw: its demo's index in the split, the demo, the rollout.
pub type Chosen<'a> = (usize, &'a Demo, &'a DemoRollout);

/// What one case owns: plan fields, the drawn rollout and the failure.
struct Owned {
    fields: PlanFields,
    rollout: Vec<(u16, u16)>,
    failed: Failed,
    caption: String,
}

fn cell16((r, c): (usize, usize)) -> (u16, u16) {
    (r as u16, c as u16)
}

/// Plans `demo` again for its fields and writes its caption.
fn prepare(model: &EvalModel, data: &Dataset, (i, demo, r): Chosen) -> Result<Owned> {
    let failed = r
        .trace
        .failure
        .with_context(|| format!("demo {i} did not fail"))?;
    let req = PlanRequest {
        map_index: demo.map,
        map: &data.maps[demo.map],
        goal: (demo.goal.0 as usize, demo.goal.1 as usize),
    };
    let fields = model.fields(data, req)?;
    let mut rollout: Vec<(u16, u16)> = r.trace.path.iter().map(|&c| cell16(c)).collect();
    // The failing move (into the impassable cell, or closing the loop) is drawn too.
    if r.trace.path.last() != Some(&failed.at) {
        rollout.push(cell16(failed.at));
    }
    // The failing move is the one after the moves made.
    let caption = format!(
        "demo {i}: {} at move {} (expert {} moves)",
        failure_name(failed.kind),
        r.trace.path.len(),
        demo.path.len() - 1
    );
    Ok(Owned {
        fields,
        rollout,
        failed,
        caption,
    })
}

/// Draws `chosen` (at least one) into `out` under `title`.
pub fn draw(
    out: &Path,
    title: String,
    model: &EvalModel,
    data: &Dataset,
    chosen: &[Chosen],
) -> Result<()> {
    let owned: Vec<Owned> = chosen
        .iter()
        .map(|&c| prepare(model, data, c))
        .collect::<Result<_>>()?;
    let (h, w) = (data.meta.height, data.meta.width);
    let cases = chosen
        .iter()
        .zip(&owned)
        .map(|(&(_, demo, _), o)| {
            let map = &data.maps[demo.map];
            FailureCase {
                caption: o.caption.clone(),
                layer: map.layer(0, h, w),
                channel: data.meta.map_channels[0],
                cost: &map.cost,
                reward: &o.fields.reward,
                value: &o.fields.value,
                demo: &demo.path,
                rollout: &o.rollout,
                goal: demo.goal,
                failed_at: cell16(o.failed.at),
            }
        })
        .collect();
    let fig = FailureFigure {
        title,
        height: h,
        width: w,
        cases,
    };
    render_failure_figure(out, &fig)
}
