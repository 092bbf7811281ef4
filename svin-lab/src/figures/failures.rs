//! The rollout-failure figure: one column per failed greedy rollout, with the
//! map (true impassable cells marked), the reward R and the value V_k, each
//! with the demonstrated path, the rollout, start, goal and the failure cell.

use std::path::Path;
use svin_core::model::MapChannel;
use svin_figures::{render_panels, FieldSpec, Panel};
use svin_figures::{Colormap, PathKind};

/// One failed rollout to draw; fields are `row * W + col`.
#[derive(Debug, Clone)]
pub struct FailureCase<'a> {
    /// Title of its map panel (which demo, how it failed).
    pub caption: String,
    /// The map layer drawn under the paths.
    pub layer: &'a [f32],
    /// Its channel (colour map and range).
    pub channel: MapChannel,
    /// The true hidden cost (non-finite = impassable, drawn over the layer).
    pub cost: &'a [f32],
    /// Reward map R.
    pub reward: &'a [f32],
    /// Value map V_k.
    pub value: &'a [f32],
    /// The demonstrated path.
    pub demo: &'a [(u16, u16)],
    /// The rollout, up to and including the cell it failed at.
    pub rollout: &'a [(u16, u16)],
    /// Goal cell.
    pub goal: (u16, u16),
    /// Where it failed.
    pub failed_at: (u16, u16),
}

/// Inputs of [`render_failure_figure`].
#[derive(Debug, Clone)]
pub struct FailureFigure<'a> {
    /// Overall title.
    pub title: String,
    /// Grid rows.
    pub height: usize,
    /// Grid columns.
    pub width: usize,
    /// The failures, one column each.
    pub cases: Vec<FailureCase<'a>>,
}

/// `layer` with the cells impassable under `cost` made non-finite (drawn in
/// the "impassable" colour, with its key under the colour bar).
fn mark_impassable(layer: &[f32], cost: &[f32]) -> Vec<f32> {
    layer
        .iter()
        .zip(cost)
        .map(|(&v, c)| if c.is_finite() { v } else { f32::INFINITY })
        .collect()
}

/// A panel of `field` with the case's paths and markers.
fn overlay<'b>(c: &FailureCase<'b>, title: String, field: FieldSpec<'b>) -> Panel<'b> {
    Panel {
        title,
        field: Some(field),
        paths: vec![
            (PathKind::Demonstrated, c.demo),
            (PathKind::RolledOut, c.rollout),
        ],
        starts: c.demo.first().copied().into_iter().collect(),
        goals: vec![c.goal],
        marks: vec![c.failed_at],
        ..Default::default()
    }
}

/// Draws the figure into a PNG: row 1 the map layers, row 2 the rewards, row 3
/// the values, one column per case; written atomically.
pub fn render_failure_figure(out: &Path, f: &FailureFigure) -> anyhow::Result<()> {
    let n = f.height * f.width;
    for (i, c) in f.cases.iter().enumerate() {
        anyhow::ensure!(
            [c.layer, c.cost, c.reward, c.value]
                .iter()
                .all(|x| x.len() == n),
            "figure {}: case {i} has fields not of {}x{} cells",
            out.display(),
            f.height,
            f.width
        );
    }
    let masked: Vec<Vec<f32>> = f
        .cases
        .iter()
        .map(|c| mark_impassable(c.layer, c.cost))
        .collect();
    let mut panels = Vec::new();
    for (c, m) in f.cases.iter().zip(&masked) {
        let (cmap, range) = Colormap::for_channel(c.channel);
        panels.push(overlay(c, c.caption.clone(), (&m[..], cmap, range)));
    }
    for c in &f.cases {
        let at = c.failed_at.0 as usize * f.width + c.failed_at.1 as usize;
        let title = format!("reward R (failure cell {:.3})", c.reward[at]);
        panels.push(overlay(c, title, (c.reward, Colormap::Viridis, None)));
    }
    for c in &f.cases {
        let at = c.failed_at.0 as usize * f.width + c.failed_at.1 as usize;
        let title = format!("value V_k (failure cell {:.3})", c.value[at]);
        panels.push(overlay(c, title, (c.value, Colormap::Viridis, None)));
    }
    render_panels(out, &f.title, f.height, f.width, &panels, f.cases.len())
}
