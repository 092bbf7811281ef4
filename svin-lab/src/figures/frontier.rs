//! The accuracy-rollout frontier of `svin-lab ceiling --json` outputs: ceilings
//! (b) and (c) as points, each file's ceiling (d) rows (a trained model's reward
//! plus lambda times (b)'s cost) as a line labelled with lambda, and the terrain
//! goal region (accuracy >= 75%, rollout success >= 95%) shaded.

use anyhow::{bail, Context};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use svin_figures::xy::{drawing_error, render_xy, Frame};
use svin_figures::FONT;

/// One point of the figure: accuracy and rollout success, in percent.
type Point = (f64, f64);

/// What the figure draws of one `ceiling --json` output.
#[derive(Debug, Clone, PartialEq)]
pub struct CeilingPoints {
    /// Legend label of the (d) line.
    pub label: String,
    /// Ceiling (b), if it ran.
    pub regressed: Option<Point>,
    /// Ceiling (c).
    pub visible: Point,
    /// Ceiling (d): (lambda, point) in the file's order.
    pub mixed: Vec<(f64, Point)>,
    /// What (d)'s second cost is: `(b)`, or `-R2` of a partner model.
    pub second: String,
}

fn point(v: &serde_json::Value, what: &str) -> anyhow::Result<Point> {
    let get = |k: &str| {
        v.get(k)
            .and_then(|x| x.as_f64())
            .with_context(|| format!("{what}: no number \"{k}\""))
    };
    Ok((100.0 * get("accuracy")?, 100.0 * get("rollout_success")?))
}

/// Reads a `ceiling --json` output that has ceiling (d) rows; errors name the file.
pub fn read_ceiling_json(path: &Path, label: String) -> anyhow::Result<CeilingPoints> {
    let name = path.display();
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {name}"))?;
    let v: serde_json::Value =
        serde_json::from_str(text.trim()).with_context(|| format!("{name}: not JSON"))?;
    let Some(rows) = v.get("mixed").and_then(|m| m.as_array()) else {
        bail!("{name}: no ceiling (d) rows (run `ceiling --json --mix-model M`)");
    };
    let mut mixed = Vec::with_capacity(rows.len());
    for (i, r) in rows.iter().enumerate() {
        let what = format!("{name}: mixed row {i}");
        let lambda = r["lambda"]
            .as_f64()
            .with_context(|| format!("{what}: no number \"lambda\""))?;
        mixed.push((lambda, point(&r["result"], &what)?));
    }
    let regressed = match &v["regressed_cost"] {
        serde_json::Value::Null => None,
        r => Some(point(r, &format!("{name}: regressed_cost"))?),
    };
    let second = match v["mix_partner"].as_str() {
        None | Some("(b)") => "(b)".to_string(),
        Some(p) => {
            let stem = Path::new(p).file_stem().map(|s| s.to_string_lossy());
            format!("-R2 ({})", stem.unwrap_or_default())
        }
    };
    Ok(CeilingPoints {
        label,
        second,
        regressed,
        visible: point(&v["visible_formula"], &format!("{name}: visible_formula"))?,
        mixed,
    })
}

const COLOURS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

/// Draws the frontier of `files` into a PNG at `out`.
pub fn render_frontier(out: &Path, files: &[CeilingPoints], title: &str) -> anyhow::Result<()> {
    let mut all: Vec<Point> = vec![(75.0, 95.0)];
    for f in files {
        all.extend(f.regressed);
        all.push(f.visible);
        all.extend(f.mixed.iter().map(|m| m.1));
    }
    let lo = |i: fn(&Point) -> f64| all.iter().map(i).fold(f64::INFINITY, f64::min);
    let hi = |i: fn(&Point) -> f64| all.iter().map(i).fold(f64::NEG_INFINITY, f64::max);
    let (x0, x1) = (lo(|p| p.0) - 1.0, hi(|p| p.0) + 1.0);
    let (y0, y1) = (lo(|p| p.1) - 0.5, hi(|p| p.1) + 0.5);
    let frame = Frame {
        title,
        size: (900, 600),
        x: x0..x1,
        y: y0..y1,
        x_desc: "accuracy (%)".into(),
        y_desc: "rollout success (%)".into(),
        x_labels: &|x| format!("{x:.0}"),
        legend: SeriesLabelPosition::MiddleLeft,
    };
    let e = drawing_error(out);
    render_xy(out, &frame, |chart| {
        let goal = RGBColor(255, 200, 80).mix(0.35);
        chart
            .draw_series([Rectangle::new([(75.0, 95.0), (x1, y1)], goal.filled())])
            .map_err(&e)?
            .label("goal: accuracy >= 75%, rollout >= 95%")
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], goal.filled()));
        for (i, f) in files.iter().enumerate() {
            let c = COLOURS[i % COLOURS.len()];
            let pts: Vec<Point> = f.mixed.iter().map(|m| m.1).collect();
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
                .map_err(&e)?
                .label(format!("(d) {}: -R + lambda x {}", f.label, f.second))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
                .map_err(&e)?;
            if i == 0 {
                chart
                    .draw_series(f.mixed.iter().map(|&(l, p)| {
                        Text::new(format!("{l}"), (p.0 + 0.1, p.1 - 0.08), (FONT, 12))
                    }))
                    .map_err(&e)?;
            }
        }
        let Some(first) = files.first() else {
            return Ok(());
        };
        let mut marks = vec![(first.visible, "(c) formula on visible layers")];
        marks.extend(
            first
                .regressed
                .map(|p| (p, "(b) net regressed on true cost")),
        );
        let mid = (x0 + x1) / 2.0;
        for (p, name) in marks {
            chart
                .draw_series([Cross::new(p, 6, BLACK.stroke_width(2))])
                .map_err(&e)?;
            // Right of a point in the left half, left of one in the right half.
            let (dx, h) = match p.0 < mid {
                true => (0.2, HPos::Left),
                false => (-0.2, HPos::Right),
            };
            let style = TextStyle::from((FONT, 13).into_font()).pos(Pos::new(h, VPos::Bottom));
            chart
                .draw_series([Text::new(name, (p.0 + dx, p.1 + 0.1), style)])
                .map_err(&e)?;
        }
        Ok(())
    })
}
