//! `svin-train render routes`: one demonstration with every planner's greedy
//! route over the map's image layer (the orthoimage of a real drive's tile):
//! one panel per model given, then the straight-line and slope-cost
//! baselines ([`svin_metrics::baselines`]), each titled with its accuracy
//! and mean deviation on this demo, as `eval` scores them.

use super::eval_model::EvalModel;
use super::outputs;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use svin_core::model::MapChannel;
use svin_figures::{render_panels, Colormap, Panel, PathKind};
use svin_host::deployed::Arithmetic;
use svin_metrics::baselines::{slope_cost_plan, straight_line_plan};
use svin_metrics::{evaluate_with, rollouts_with, DemoRollout, EvalResult, PlanRequest};
use svin_worlds::{Dataset, Demo};

/// What `render routes` draws.
pub struct RoutesFigure<'a> {
    /// The dataset.
    pub dataset: &'a Path,
    /// Models to draw the routes of (float JSON or `.svin`, f32 backend).
    pub models: &'a [PathBuf],
    /// Index of the demo in the test split.
    pub demo: usize,
    /// Output PNG.
    pub out: &'a Path,
    /// Replace an existing --out.
    pub force: bool,
}

/// A planner's route and figures on the one demo.
struct Drawn {
    name: String,
    score: EvalResult,
    rollout: DemoRollout,
}

fn to_u16(p: &[(usize, usize)]) -> Vec<(u16, u16)> {
    p.iter().map(|&(r, c)| (r as u16, c as u16)).collect()
}

/// Draws the figure.
pub fn run(f: &RoutesFigure) -> Result<()> {
    let data = svin_worlds::dataset_file::load_dataset(f.dataset)?;
    let demo: Demo = data.test.get(f.demo).cloned().with_context(|| {
        format!(
            "{}: test demo {} does not exist ({} demos)",
            f.dataset.display(),
            f.demo,
            data.test.len()
        )
    })?;
    outputs::check_new_file(f.out, "--out", f.force)?;
    let one = std::slice::from_ref(&demo);
    let mut drawn = Vec::new();
    for m in f.models {
        let model = EvalModel::load(m, Arithmetic::F32)?;
        let name = m
            .file_name()
            .map_or_else(|| m.display().to_string(), |n| n.to_string_lossy().into());
        drawn.push(Drawn {
            name,
            score: model.evaluate(&data, one)?,
            rollout: model.rollouts(&data, one)?.remove(0),
        });
    }
    let straight = |req: PlanRequest| Ok(straight_line_plan(&data, req));
    drawn.push(Drawn {
        name: "straight line".into(),
        score: evaluate_with(&data, one, straight)?,
        rollout: rollouts_with(&data, one, straight)?.remove(0),
    });
    if data.meta.map_channels.contains(&MapChannel::Elevation) {
        let slope = |req: PlanRequest| slope_cost_plan(&data, req).context("no elevation layer");
        drawn.push(Drawn {
            name: "slope cost".into(),
            score: evaluate_with(&data, one, slope)?,
            rollout: rollouts_with(&data, one, slope)?.remove(0),
        });
    }
    draw(&data, &demo, &drawn, f)
}

fn draw(data: &Dataset, demo: &Demo, drawn: &[Drawn], f: &RoutesFigure) -> Result<()> {
    let (h, w) = (data.meta.height, data.meta.width);
    let chans = &data.meta.map_channels;
    let map = &data.maps[demo.map];
    let (ch, cmap) = match chans.iter().position(|&c| c == MapChannel::OrbitalImage) {
        Some(i) => (i, Colormap::Gray),
        None => (0, Colormap::Earth),
    };
    let field = map.layer(ch, h, w);
    let routes: Vec<Vec<(u16, u16)>> = drawn
        .iter()
        .map(|d| to_u16(&d.rollout.trace.path))
        .collect();
    let panels: Vec<Panel> = drawn
        .iter()
        .zip(&routes)
        .map(|(d, route)| Panel {
            title: format!(
                "{}: acc {:.0}%, dev {:.1} m{}",
                d.name,
                100.0 * d.score.accuracy,
                d.score.mean_deviation_m,
                if d.rollout.trace.failure.is_some() {
                    ", failed"
                } else {
                    ""
                }
            ),
            field: Some((field, cmap, None)),
            paths: vec![
                (PathKind::Demonstrated, demo.path.as_slice()),
                (PathKind::RolledOut, route.as_slice()),
            ],
            starts: vec![demo.start()],
            goals: vec![demo.goal],
            marks: d
                .rollout
                .trace
                .failure
                .map(|x| vec![(x.at.0 as u16, x.at.1 as u16)])
                .unwrap_or_default(),
            ..Default::default()
        })
        .collect();
    let title = format!(
        "test demo {} of {} ({} cells)",
        f.demo,
        f.dataset
            .file_name()
            .map_or("".into(), |n| n.to_string_lossy()),
        demo.path.len()
    );
    render_panels(f.out, &title, h, w, &panels, panels.len().min(4))?;
    eprintln!("wrote {}", f.out.display());
    Ok(())
}
