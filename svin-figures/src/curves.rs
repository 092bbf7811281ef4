//! Training curves from metrics logs (JSON lines, one object per
//! evaluation, written by the trainer):
//! `{"step":u64,"epoch":f64,"split":"test"|"train","loss":f64,"accuracy":f64,
//! "tie_aware_accuracy":f64,"rollout_success":f64,"cost_ratio":f64,"wall_s":f64}`.
//! Unknown keys are ignored; a metric that is missing or null in a record is
//! skipped for that record.

use super::xy::{drawing_error, render_xy, Frame};
use anyhow::{bail, Context};
use plotters::prelude::*;
use std::path::Path;

/// One evaluation record of a metrics log.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricRecord {
    /// Training step.
    pub step: u64,
    /// Epoch (fractional), if logged.
    pub epoch: Option<f64>,
    /// "test" or "train".
    pub split: String,
    /// The whole JSON object, for any metric.
    pub values: serde_json::Map<String, serde_json::Value>,
}

impl MetricRecord {
    /// A numeric metric, if present.
    pub fn get(&self, metric: &str) -> Option<f64> {
        self.values.get(metric).and_then(|v| v.as_f64())
    }
}

/// Reads a metrics log; errors name the file and line.
pub fn read_metrics_log(path: &Path) -> anyhow::Result<Vec<MetricRecord>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let at = || format!("{} line {}", path.display(), i + 1);
        let v: serde_json::Value = serde_json::from_str(line).with_context(at)?;
        let serde_json::Value::Object(values) = v else {
            bail!("{}: not a JSON object", at());
        };
        let step = values
            .get("step")
            .and_then(|s| s.as_u64())
            .with_context(|| format!("{}: no integer \"step\"", at()))?;
        let split = values
            .get("split")
            .and_then(|s| s.as_str())
            .unwrap_or("test")
            .to_string();
        let epoch = values.get("epoch").and_then(|e| e.as_f64());
        out.push(MetricRecord {
            step,
            epoch,
            split,
            values,
        });
    }
    Ok(out)
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// One labelled series of (x, y) points per run: records of `split` with `metric`.
type Series = Vec<(String, Vec<(f64, f64)>)>;

fn curve_series(
    runs: &[(String, Vec<MetricRecord>)],
    metric: &str,
    split: &str,
    by_epoch: bool,
) -> anyhow::Result<Series> {
    let series: Series = runs
        .iter()
        .map(|(label, recs)| {
            let pts = recs
                .iter()
                .filter(|r| r.split == split)
                .filter_map(|r| {
                    let x = if by_epoch { r.epoch? } else { r.step as f64 };
                    Some((x, r.get(metric)?))
                })
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            (label.clone(), pts)
        })
        .collect();
    for (label, pts) in &series {
        if pts.is_empty() {
            bail!("run {label:?}: no {split} records with \"{metric}\"");
        }
    }
    Ok(series)
}

/// x and y ranges over all points, never empty, y padded by 5%.
fn axis_ranges(series: &Series) -> (f64, f64, f64, f64) {
    let all = series.iter().flat_map(|(_, p)| p.iter());
    let (x0, x1) = all
        .clone()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let (y0, y1) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
        (a.min(p.1), b.max(p.1))
    });
    let (x1, y1) = (
        if x1 > x0 { x1 } else { x0 + 1.0 },
        if y1 > y0 { y1 } else { y0 + 1.0 },
    );
    let pad = (y1 - y0) * 0.05;
    let (y0, y1) = (y0 - pad, y1 + pad);
    (x0, x1, y0, y1)
}

/// Draws `metric` of several runs on one axes (x = step, or epoch when
/// `by_epoch`), only records of `split`, into a PNG.
pub fn render_curves(
    out: &Path,
    runs: &[(String, Vec<MetricRecord>)],
    metric: &str,
    split: &str,
    by_epoch: bool,
    title: &str,
) -> anyhow::Result<()> {
    let series = curve_series(runs, metric, split, by_epoch)?;
    let (x0, x1, y0, y1) = axis_ranges(&series);
    let x_labels = |x: &f64| match by_epoch {
        true => format!("{x:.1}"),
        false => format!("{x:.0}"),
    };
    let frame = Frame {
        title,
        size: (900, 560),
        x: x0..x1,
        y: y0..y1,
        x_desc: if by_epoch { "epoch" } else { "training step" }.into(),
        y_desc: format!("{split} {metric}"),
        x_labels: &x_labels,
        legend: SeriesLabelPosition::LowerRight,
    };
    let e = drawing_error(out);
    render_xy(out, &frame, |chart| {
        for (i, (label, pts)) in series.iter().enumerate() {
            let c = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
                .map_err(&e)?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            if pts.len() <= 60 {
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
                    .map_err(&e)?;
            }
        }
        Ok(())
    })
}
