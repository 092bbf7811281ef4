//! Panels: one field with its colour bar, policy arrows, paths and markers; and
//! figures made of panels in a grid with a title and a legend.

use super::style::{init_font, Colormap, PathKind, FONT, NON_FINITE};
use anyhow::Context;

use crate::png_file::write_png;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use svin_core::ACTIONS;

/// A field to draw: values (`row * W + col`), colour map and range (None =
/// data min..max over the finite values).
pub type FieldSpec<'a> = (&'a [f32], Colormap, Option<(f32, f32)>);

/// One panel of a figure: a field with its colour bar, and overlays.
#[derive(Debug, Clone, Default)]
pub struct Panel<'a> {
    /// Title above the panel.
    pub title: String,
    /// Field (`row * W + col`), colour map and range (None = data min..max
    /// over the finite values). Non-finite cells are drawn in [`NON_FINITE`].
    pub field: Option<FieldSpec<'a>>,
    /// Policy actions per cell (`row * W + col`, 0..9) drawn as arrows
    /// (stay as a dot; values >= 9 mean "no action" and draw nothing),
    /// subsampled to at most ~32 per side, black or white for contrast.
    pub policy: Option<&'a [u8]>,
    /// Paths to overlay.
    pub paths: Vec<(PathKind, &'a [(u16, u16)])>,
    /// Start markers (green circles).
    pub starts: Vec<(u16, u16)>,
    /// Goal markers (yellow squares).
    pub goals: Vec<(u16, u16)>,
    /// Failure markers (orange crosses outlined in black): where a rollout failed.
    pub marks: Vec<(u16, u16)>,
}

/// Colour of the failure markers ([`Panel::marks`]).
const MARK: RGBColor = RGBColor(255, 140, 0);

const FIELD_PX: u32 = 320;
const TITLE_PX: u32 = 30;
const BAR_PX: u32 = 80;
const MARGIN: u32 = 12;
const LEGEND_PX: u32 = 30;

fn text_style(size: u32) -> TextStyle<'static> {
    init_font();
    TextStyle::from((FONT, size as f64).into_font()).color(&BLACK)
}

fn fmt_tick(v: f32) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-2..1e4).contains(&a) {
        format!("{v:.2e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.3}")
    }
}

type Area<'b> = DrawingArea<BitMapBackend<'b>, Shift>;

/// A drawing error as an error of ours.
fn drawing<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> anyhow::Error {
    anyhow::anyhow!("drawing: {e:?}")
}

/// Where a panel's field sits: scale (pixels per cell), size and origin.
struct Frame {
    s: f32,
    fw: i32,
    fh: i32,
    x0: i32,
    y0: i32,
}

impl Frame {
    fn new(h: usize, w: usize) -> Self {
        let s = (FIELD_PX as f32 / w.max(h) as f32).max(0.05);
        let (fw, fh) = ((w as f32 * s).round() as i32, (h as f32 * s).round() as i32);
        Frame {
            s,
            fw,
            fh,
            x0: MARGIN as i32,
            y0: TITLE_PX as i32,
        }
    }

    /// Pixel centre of cell `(r, c)`.
    fn center(&self, r: u16, c: u16) -> (i32, i32) {
        (
            self.x0 + ((c as f32 + 0.5) * self.s) as i32,
            self.y0 + ((r as f32 + 0.5) * self.s) as i32,
        )
    }
}

/// Colour of value `v` under a field's colour map and range.
fn field_color(v: f32, cmap: Colormap, lo: f32, hi: f32) -> RGBColor {
    if v.is_finite() {
        cmap.color((v - lo) / if hi > lo { hi - lo } else { 1.0 })
    } else {
        NON_FINITE
    }
}

fn draw_panel(area: &Area, h: usize, w: usize, p: &Panel) -> anyhow::Result<()> {
    area.draw_text(&p.title, &text_style(17), (MARGIN as i32, 6))
        .map_err(drawing)?;
    let fr = Frame::new(h, w);
    if let Some(field) = p.field {
        draw_field(area, &fr, h, w, &p.title, field)?;
    }
    area.draw(&Rectangle::new(
        [(fr.x0, fr.y0), (fr.x0 + fr.fw, fr.y0 + fr.fh)],
        BLACK.stroke_width(1),
    ))
    .map_err(drawing)?;
    if let Some(pol) = p.policy {
        draw_policy(area, &fr, h, w, pol, p.field)?;
    }
    draw_paths_and_markers(area, &fr, p)
}

/// The field's cells and its colour bar.
fn draw_field(
    area: &Area,
    fr: &Frame,
    h: usize,
    w: usize,
    title: &str,
    (data, cmap, range): FieldSpec,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        data.len() == h * w,
        "panel {:?}: {} values for {h}x{w}",
        title,
        data.len()
    );
    let (lo, hi) = range.unwrap_or_else(|| finite_range(data));
    let span = if hi > lo { hi - lo } else { 1.0 };
    for py in 0..fr.fh {
        let r = ((py as f32 + 0.5) / fr.s) as usize;
        for px in 0..fr.fw {
            let c = ((px as f32 + 0.5) / fr.s) as usize;
            let v = data[r.min(h - 1) * w + c.min(w - 1)];
            let col = if v.is_finite() {
                cmap.color((v - lo) / span)
            } else {
                NON_FINITE
            };
            area.draw_pixel((fr.x0 + px, fr.y0 + py), &col)
                .map_err(drawing)?;
        }
    }
    draw_colour_bar(area, fr, data, cmap, (lo, hi))
}

/// The colour bar right of the field, its ticks, and the "impassable" key when
/// the field has non-finite cells.
fn draw_colour_bar(
    area: &Area,
    fr: &Frame,
    data: &[f32],
    cmap: Colormap,
    (lo, hi): (f32, f32),
) -> anyhow::Result<()> {
    let (y0, fh) = (fr.y0, fr.fh);
    let bx = fr.x0 + fr.fw + 10;
    for py in 0..fh {
        let t = 1.0 - py as f32 / (fh - 1).max(1) as f32;
        area.draw(&Rectangle::new(
            [(bx, y0 + py), (bx + 14, y0 + py + 1)],
            cmap.color(t).filled(),
        ))
        .map_err(drawing)?;
    }
    area.draw(&Rectangle::new(
        [(bx, y0), (bx + 14, y0 + fh)],
        BLACK.stroke_width(1),
    ))
    .map_err(drawing)?;
    let ticks = if hi > lo { 5 } else { 1 };
    for k in 0..ticks {
        let t = if ticks > 1 { k as f32 / 4.0 } else { 1.0 };
        let y = y0 + ((1.0 - t) * (fh - 1) as f32) as i32;
        area.draw(&PathElement::new(vec![(bx + 14, y), (bx + 18, y)], BLACK))
            .map_err(drawing)?;
        area.draw_text(
            &fmt_tick(lo + t * (hi - lo)),
            &text_style(11),
            (bx + 20, y - 6),
        )
        .map_err(drawing)?;
    }
    if data.iter().any(|v| !v.is_finite()) {
        let y = y0 + fh + 6;
        area.draw(&Rectangle::new(
            [(bx, y), (bx + 10, y + 10)],
            NON_FINITE.filled(),
        ))
        .map_err(drawing)?;
        area.draw_text("impassable", &text_style(11), (bx + 13, y - 1))
            .map_err(drawing)?;
    }
    Ok(())
}

/// Policy arrows, subsampled to at most ~32 per side.
fn draw_policy(
    area: &Area,
    fr: &Frame,
    h: usize,
    w: usize,
    pol: &[u8],
    field: Option<FieldSpec>,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        pol.len() == h * w,
        "policy: {} actions for {h}x{w}",
        pol.len()
    );
    let stride = h.max(w).div_ceil(32).max(1);
    let len = 0.42 * stride as f32 * fr.s;
    let width = if fr.s * stride as f32 > 12.0 { 2 } else { 1 };
    for r in (stride / 2..h).step_by(stride) {
        for c in (stride / 2..w).step_by(stride) {
            let a = pol[r * w + c] as usize;
            if a >= 9 {
                continue;
            }
            // Black on light cells, white on dark ones.
            let arrow = match field {
                Some((data, cmap, range)) => {
                    let (lo, hi) = range.unwrap_or_else(|| finite_range(data));
                    let bg = field_color(data[r * w + c], cmap, lo, hi);
                    let lum = 0.299 * bg.0 as f32 + 0.587 * bg.1 as f32 + 0.114 * bg.2 as f32;
                    if lum > 140.0 {
                        BLACK
                    } else {
                        WHITE
                    }
                }
                None => BLACK,
            };
            draw_arrow(area, fr.center(r as u16, c as u16), a, len, arrow, width)?;
        }
    }
    Ok(())
}

/// One action as an arrow from `(cx, cy)` (stay as a dot).
fn draw_arrow(
    area: &Area,
    (cx, cy): (i32, i32),
    a: usize,
    len: f32,
    arrow: RGBColor,
    width: u32,
) -> anyhow::Result<()> {
    if a == 0 {
        area.draw(&Circle::new((cx, cy), 2, arrow.filled()))
            .map_err(drawing)?;
        return Ok(());
    }
    let (dr, dc) = ACTIONS[a];
    let n = ((dr as f32).powi(2) + (dc as f32).powi(2)).sqrt();
    let (ux, uy) = (dc as f32 / n, dr as f32 / n);
    let tip = (cx + (ux * len) as i32, cy + (uy * len) as i32);
    let tail = (cx - (ux * len * 0.6) as i32, cy - (uy * len * 0.6) as i32);
    let hl = (len * 0.45).max(3.0);
    let wing = |sgn: f32| {
        let (vx, vy) = (-ux * 0.8 + sgn * -uy * 0.6, -uy * 0.8 + sgn * ux * 0.6);
        (tip.0 + (vx * hl) as i32, tip.1 + (vy * hl) as i32)
    };
    let style = arrow.stroke_width(width);
    area.draw(&PathElement::new(vec![tail, tip], style))
        .map_err(drawing)?;
    area.draw(&PathElement::new(vec![wing(1.0), tip, wing(-1.0)], style))
        .map_err(drawing)?;
    Ok(())
}

/// Paths, then start circles, goal squares and failure crosses.
fn draw_paths_and_markers(area: &Area, fr: &Frame, p: &Panel) -> anyhow::Result<()> {
    let lw = if fr.s >= 6.0 { 3 } else { 2 };
    for (kind, path) in &p.paths {
        let pts: Vec<(i32, i32)> = path.iter().map(|&(r, c)| fr.center(r, c)).collect();
        area.draw(&PathElement::new(pts, kind.color().stroke_width(lw)))
            .map_err(drawing)?;
    }
    let mr = ((fr.s * 0.45) as i32).clamp(3, 7);
    for &(r, c) in &p.starts {
        let pt = fr.center(r, c);
        area.draw(&Circle::new(pt, mr, RGBColor(40, 220, 40).filled()))
            .map_err(drawing)?;
        area.draw(&Circle::new(pt, mr, BLACK.stroke_width(1)))
            .map_err(drawing)?;
    }
    for &(r, c) in &p.goals {
        let (x, y) = fr.center(r, c);
        let rect = [(x - mr, y - mr), (x + mr, y + mr)];
        area.draw(&Rectangle::new(rect, RGBColor(255, 230, 0).filled()))
            .map_err(drawing)?;
        area.draw(&Rectangle::new(rect, BLACK.stroke_width(1)))
            .map_err(drawing)?;
    }
    for &(r, c) in &p.marks {
        draw_cross(area, fr.center(r, c), mr + 3)?;
    }
    Ok(())
}

/// A failure cross of half-size `d` centred on `(x, y)`: orange over black.
fn draw_cross(area: &Area, (x, y): (i32, i32), d: i32) -> anyhow::Result<()> {
    for (colour, width) in [(BLACK, 6), (MARK, 3)] {
        for (a, b) in [
            ((x - d, y - d), (x + d, y + d)),
            ((x - d, y + d), (x + d, y - d)),
        ] {
            area.draw(&PathElement::new(vec![a, b], colour.stroke_width(width)))
                .map_err(drawing)?;
        }
    }
    Ok(())
}

/// Min and max over the finite values (0..1 when there are none).
pub fn finite_range(data: &[f32]) -> (f32, f32) {
    let (lo, hi) = data
        .iter()
        .filter(|v| v.is_finite())
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if lo.is_finite() {
        (lo, hi)
    } else {
        (0.0, 1.0)
    }
}

/// Draws `panels` of an `h` x `w` grid in rows of `ncols`, with an overall
/// title and a legend of the path kinds and markers used, into a PNG.
pub fn render_panels(
    out: &Path,
    title: &str,
    h: usize,
    w: usize,
    panels: &[Panel],
    ncols: usize,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        h > 0 && w > 0,
        "figure {}: empty {h}x{w} grid",
        out.display()
    );
    anyhow::ensure!(!panels.is_empty(), "figure {}: no panels", out.display());
    let ncols = ncols.clamp(1, panels.len());
    let nrows = panels.len().div_ceil(ncols);
    let s = FIELD_PX as f32 / w.max(h) as f32;
    let fh = (h as f32 * s).round() as u32;
    let pw = MARGIN + FIELD_PX + BAR_PX + MARGIN;
    let ph = TITLE_PX + fh + 24;
    let top = if title.is_empty() { 0 } else { 36 };
    let (width, height) = (pw * ncols as u32, top + ph * nrows as u32 + LEGEND_PX);
    let mut buf = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| anyhow::anyhow!("drawing: {e:?}"))?;
        if !title.is_empty() {
            init_font();
            let st = TextStyle::from((FONT, 21.0, FontStyle::Bold).into_font()).color(&BLACK);
            root.draw_text(title, &st, (MARGIN as i32, 8))
                .map_err(|e| anyhow::anyhow!("drawing: {e:?}"))?;
        }
        for (i, p) in panels.iter().enumerate() {
            let (r, c) = (i / ncols, i % ncols);
            let x = (c as u32 * pw) as i32;
            let y = (top + r as u32 * ph) as i32;
            let sub = root.clone().shrink((x, y), (pw, ph));
            draw_panel(&sub, h, w, p).with_context(|| format!("figure {}", out.display()))?;
        }
        draw_legend(&root, height, panels)?;
        root.present()
            .map_err(|e| anyhow::anyhow!("drawing: {e:?}"))?;
    }
    write_png(out, width, height, &buf)
}

/// The legend at the bottom: the path kinds used, then start and goal markers.
fn draw_legend(root: &Area, height: u32, panels: &[Panel]) -> anyhow::Result<()> {
    let mut kinds: Vec<PathKind> = Vec::new();
    for p in panels {
        for (k, _) in &p.paths {
            if !kinds.contains(k) {
                kinds.push(*k);
            }
        }
    }
    let ly = (height - LEGEND_PX + 8) as i32;
    let mut lx = MARGIN as i32;
    for k in kinds {
        root.draw(&PathElement::new(
            vec![(lx, ly + 7), (lx + 24, ly + 7)],
            k.color().stroke_width(3),
        ))
        .map_err(drawing)?;
        root.draw_text(k.label(), &text_style(13), (lx + 30, ly))
            .map_err(drawing)?;
        lx += 140;
    }
    if panels.iter().any(|p| !p.starts.is_empty()) {
        root.draw(&Circle::new(
            (lx + 6, ly + 7),
            5,
            RGBColor(40, 220, 40).filled(),
        ))
        .map_err(drawing)?;
        root.draw_text("start", &text_style(13), (lx + 16, ly))
            .map_err(drawing)?;
        lx += 80;
    }
    if panels.iter().any(|p| !p.goals.is_empty()) {
        root.draw(&Rectangle::new(
            [(lx, ly + 2), (lx + 10, ly + 12)],
            RGBColor(255, 230, 0).filled(),
        ))
        .map_err(drawing)?;
        root.draw_text("goal", &text_style(13), (lx + 16, ly))
            .map_err(drawing)?;
        lx += 70;
    }
    if panels.iter().any(|p| !p.marks.is_empty()) {
        draw_cross(root, (lx + 6, ly + 7), 6)?;
        root.draw_text("rollout failed here", &text_style(13), (lx + 18, ly))
            .map_err(drawing)?;
    }
    Ok(())
}

/// A single heat map of an `h` x `w` field with a colour bar and a title.
pub fn render_heatmap(
    out: &Path,
    title: &str,
    data: &[f32],
    h: usize,
    w: usize,
    cmap: Colormap,
) -> anyhow::Result<()> {
    let p = Panel {
        title: title.to_string(),
        field: Some((data, cmap, None)),
        ..Default::default()
    };
    render_panels(out, "", h, w, &[p], 1)
}
