//! Paper-style plan figures of held-out demos for `svin-train export --figures`.

use anyhow::Result;
use std::path::Path;
use svin_figures::{render_plan_figure, PathKind, PlanFigure};
use svin_reference::{run_q16, RefInput, RefModel};
use svin_worlds::{Dataset, Demo};

/// Draws the plan figure of the golden case `case` (deployed Q16.16 outputs from the
/// reference, which svin-core matches bit for bit) with the demonstrated path.
pub fn plan_figure(
    out: &Path,
    title: String,
    data: &Dataset,
    demo: &Demo,
    model_bytes: &[u8],
) -> Result<()> {
    let (h, w) = (data.meta.height, data.meta.width);
    let map = &data.maps[demo.map];
    let model = RefModel::from_bytes(model_bytes)?;
    let input = RefInput {
        height: h,
        width: w,
        maps: &map.layers,
        border: None,
        goal: Some((demo.goal.0 as usize, demo.goal.1 as usize)),
        start: (demo.path[0].0 as usize, demo.path[0].1 as usize),
        max_rollout: h * w,
    };
    let o = run_q16(&model, &input)?;
    let to_f = |v: &[u32]| -> Vec<f32> {
        v.iter()
            .map(|&b| svin_core::arith::q16_to_f32(b as i32))
            .collect()
    };
    let (reward, value) = (to_f(&o.reward), to_f(&o.value));
    render_plan_figure(
        out,
        &PlanFigure {
            title,
            height: h,
            width: w,
            layers: &map.layers,
            channels: &data.meta.map_channels,
            cost: Some(&map.cost),
            reward: Some(&reward),
            value: Some(&value),
            policy: Some(&o.policy),
            paths: vec![
                (PathKind::Demonstrated, &demo.path),
                (PathKind::RolledOut, &o.path),
            ],
            goal: Some(demo.goal),
        },
    )
}
