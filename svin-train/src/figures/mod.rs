//! Figures as PNG: heat maps with colour bars, map panels, path overlays,
//! policies as vector fields, the paper-style multi-panel plan figure
//! (Fig. 1/6/7) and training curves (Fig. 8).
//!
//! Drawing goes through plotters into an in-memory RGB buffer (text with the
//! embedded DejaVu Sans font, so no system fonts are needed), then the PNG is
//! written atomically with [`crate::io::atomic_write`].

pub mod curves;

pub use curves::{read_metrics_log, render_curves, MetricRecord};

use anyhow::Context;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;
use svin_core::model::MapChannel;
use svin_core::ACTIONS;

/// Font family name registered for all figure text.
pub const FONT: &str = "sans-serif";

static FONT_INIT: Once = Once::new();

/// Registers the embedded font (idempotent; every renderer calls it).
pub fn init_font() {
    FONT_INIT.call_once(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
            .unwrap_or_else(|_| panic!("embedded DejaVu Sans is a valid font"));
        plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold())
            .unwrap_or_else(|_| panic!("embedded DejaVu Sans Bold is a valid font"));
    });
}

/// Colour maps for fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Colormap {
    /// Perceptually uniform blue-green-yellow (rewards, values).
    Viridis,
    /// Black to white (orbital images).
    Gray,
    /// White to black (obstacle masks: obstacles black).
    GrayInverted,
    /// Black-purple-orange-yellow (costs).
    Inferno,
    /// Dark to light earth tones (elevation).
    Earth,
}

const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];
const INFERNO: [(u8, u8, u8); 5] = [
    (0, 0, 4),
    (87, 16, 110),
    (188, 55, 84),
    (249, 142, 9),
    (252, 255, 164),
];
const EARTH: [(u8, u8, u8); 4] = [(35, 30, 60), (100, 75, 55), (180, 140, 90), (245, 235, 210)];

fn lerp_stops(stops: &[(u8, u8, u8)], t: f32) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (stops.len() - 1) as f32;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f32;
    let (a, b) = (stops[i], stops[i + 1]);
    let m = |p: u8, q: u8| (p as f32 + (q as f32 - p as f32) * f).round() as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

impl Colormap {
    /// Colour of `t` in 0..=1 (clamped).
    pub fn color(self, t: f32) -> RGBColor {
        match self {
            Colormap::Viridis => lerp_stops(&VIRIDIS, t),
            Colormap::Inferno => lerp_stops(&INFERNO, t),
            Colormap::Earth => lerp_stops(&EARTH, t),
            Colormap::Gray => lerp_stops(&[(0, 0, 0), (255, 255, 255)], t),
            Colormap::GrayInverted => lerp_stops(&[(255, 255, 255), (0, 0, 0)], t),
        }
    }

    /// The usual colour map and fixed range of a map channel.
    pub fn for_channel(ch: MapChannel) -> (Colormap, Option<(f32, f32)>) {
        match ch {
            MapChannel::Obstacle => (Colormap::GrayInverted, Some((0.0, 1.0))),
            MapChannel::OrbitalImage => (Colormap::Gray, Some((0.0, 1.0))),
            MapChannel::Elevation => (Colormap::Earth, None),
        }
    }
}

/// Colour of cells that are not finite (impassable costs, masked values).
pub const NON_FINITE: RGBColor = RGBColor(0, 150, 170);

/// What a drawn path is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathKind {
    /// The demonstration (the expert path in the dataset).
    Demonstrated,
    /// The learned policy's greedy rollout.
    RolledOut,
    /// An expert path computed for comparison (e.g. from the true cost).
    Expert,
}

impl PathKind {
    /// Line colour.
    pub fn color(self) -> RGBColor {
        match self {
            PathKind::Demonstrated => RGBColor(230, 30, 30),
            PathKind::RolledOut => RGBColor(20, 200, 255),
            PathKind::Expert => RGBColor(255, 60, 255),
        }
    }
    /// Legend label.
    pub fn label(self) -> &'static str {
        match self {
            PathKind::Demonstrated => "demonstrated",
            PathKind::RolledOut => "rolled out",
            PathKind::Expert => "expert",
        }
    }
}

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
}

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

fn draw_panel(area: &Area, h: usize, w: usize, p: &Panel) -> anyhow::Result<()> {
    let e = |e: DrawingAreaErrorKind<_>| anyhow::anyhow!("drawing: {e:?}");
    area.draw_text(&p.title, &text_style(17), (MARGIN as i32, 6))
        .map_err(e)?;
    let s = (FIELD_PX as f32 / w.max(h) as f32).max(0.05);
    let (fw, fh) = ((w as f32 * s).round() as i32, (h as f32 * s).round() as i32);
    let (x0, y0) = (MARGIN as i32, TITLE_PX as i32);
    let center = |r: u16, c: u16| {
        (
            x0 + ((c as f32 + 0.5) * s) as i32,
            y0 + ((r as f32 + 0.5) * s) as i32,
        )
    };
    if let Some((data, cmap, range)) = p.field {
        anyhow::ensure!(
            data.len() == h * w,
            "panel {:?}: {} values for {h}x{w}",
            p.title,
            data.len()
        );
        let (lo, hi) = range.unwrap_or_else(|| finite_range(data));
        let span = if hi > lo { hi - lo } else { 1.0 };
        for py in 0..fh {
            let r = ((py as f32 + 0.5) / s) as usize;
            for px in 0..fw {
                let c = ((px as f32 + 0.5) / s) as usize;
                let v = data[r.min(h - 1) * w + c.min(w - 1)];
                let col = if v.is_finite() {
                    cmap.color((v - lo) / span)
                } else {
                    NON_FINITE
                };
                area.draw_pixel((x0 + px, y0 + py), &col).map_err(e)?;
            }
        }
        // Colour bar.
        let bx = x0 + fw + 10;
        for py in 0..fh {
            let t = 1.0 - py as f32 / (fh - 1).max(1) as f32;
            area.draw(&Rectangle::new(
                [(bx, y0 + py), (bx + 14, y0 + py + 1)],
                cmap.color(t).filled(),
            ))
            .map_err(e)?;
        }
        area.draw(&Rectangle::new(
            [(bx, y0), (bx + 14, y0 + fh)],
            BLACK.stroke_width(1),
        ))
        .map_err(e)?;
        let ticks = if hi > lo { 5 } else { 1 };
        for k in 0..ticks {
            let t = if ticks > 1 { k as f32 / 4.0 } else { 1.0 };
            let y = y0 + ((1.0 - t) * (fh - 1) as f32) as i32;
            area.draw(&PathElement::new(vec![(bx + 14, y), (bx + 18, y)], BLACK))
                .map_err(e)?;
            area.draw_text(
                &fmt_tick(lo + t * (hi - lo)),
                &text_style(11),
                (bx + 20, y - 6),
            )
            .map_err(e)?;
        }
        if data.iter().any(|v| !v.is_finite()) {
            let y = y0 + fh + 6;
            area.draw(&Rectangle::new(
                [(bx, y), (bx + 10, y + 10)],
                NON_FINITE.filled(),
            ))
            .map_err(e)?;
            area.draw_text("impassable", &text_style(11), (bx + 13, y - 1))
                .map_err(e)?;
        }
    }
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + fw, y0 + fh)],
        BLACK.stroke_width(1),
    ))
    .map_err(e)?;
    if let Some(pol) = p.policy {
        anyhow::ensure!(
            pol.len() == h * w,
            "policy: {} actions for {h}x{w}",
            pol.len()
        );
        let stride = h.max(w).div_ceil(32).max(1);
        let len = 0.42 * stride as f32 * s;
        for r in (stride / 2..h).step_by(stride) {
            for c in (stride / 2..w).step_by(stride) {
                let a = pol[r * w + c] as usize;
                if a >= 9 {
                    continue;
                }
                let (cx, cy) = center(r as u16, c as u16);
                // Black on light cells, white on dark ones.
                let arrow = match p.field {
                    Some((data, cmap, range)) => {
                        let (lo, hi) = range.unwrap_or_else(|| finite_range(data));
                        let v = data[r * w + c];
                        let bg = if v.is_finite() {
                            cmap.color((v - lo) / if hi > lo { hi - lo } else { 1.0 })
                        } else {
                            NON_FINITE
                        };
                        let lum = 0.299 * bg.0 as f32 + 0.587 * bg.1 as f32 + 0.114 * bg.2 as f32;
                        if lum > 140.0 {
                            BLACK
                        } else {
                            WHITE
                        }
                    }
                    None => BLACK,
                };
                if a == 0 {
                    area.draw(&Circle::new((cx, cy), 2, arrow.filled()))
                        .map_err(e)?;
                    continue;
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
                let style = arrow.stroke_width(if s * stride as f32 > 12.0 { 2 } else { 1 });
                area.draw(&PathElement::new(vec![tail, tip], style))
                    .map_err(e)?;
                area.draw(&PathElement::new(vec![wing(1.0), tip, wing(-1.0)], style))
                    .map_err(e)?;
            }
        }
    }
    let lw = if s >= 6.0 { 3 } else { 2 };
    for (kind, path) in &p.paths {
        let pts: Vec<(i32, i32)> = path.iter().map(|&(r, c)| center(r, c)).collect();
        area.draw(&PathElement::new(pts, kind.color().stroke_width(lw)))
            .map_err(e)?;
    }
    let mr = ((s * 0.45) as i32).clamp(3, 7);
    for &(r, c) in &p.starts {
        let pt = center(r, c);
        area.draw(&Circle::new(pt, mr, RGBColor(40, 220, 40).filled()))
            .map_err(e)?;
        area.draw(&Circle::new(pt, mr, BLACK.stroke_width(1)))
            .map_err(e)?;
    }
    for &(r, c) in &p.goals {
        let (x, y) = center(r, c);
        let rect = [(x - mr, y - mr), (x + mr, y + mr)];
        area.draw(&Rectangle::new(rect, RGBColor(255, 230, 0).filled()))
            .map_err(e)?;
        area.draw(&Rectangle::new(rect, BLACK.stroke_width(1)))
            .map_err(e)?;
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

/// Encodes an RGB buffer as PNG and writes it atomically.
pub fn write_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> anyhow::Result<()> {
    use image::ImageEncoder;
    crate::io::atomic_write(path, |w| {
        image::codecs::png::PngEncoder::new(w)
            .write_image(rgb, width, height, image::ExtendedColorType::Rgb8)
            .context("encoding PNG")
    })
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
        // Legend.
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
        let e = |e: DrawingAreaErrorKind<_>| anyhow::anyhow!("drawing: {e:?}");
        for k in kinds {
            root.draw(&PathElement::new(
                vec![(lx, ly + 7), (lx + 24, ly + 7)],
                k.color().stroke_width(3),
            ))
            .map_err(e)?;
            root.draw_text(k.label(), &text_style(13), (lx + 30, ly))
                .map_err(e)?;
            lx += 140;
        }
        if panels.iter().any(|p| !p.starts.is_empty()) {
            root.draw(&Circle::new(
                (lx + 6, ly + 7),
                5,
                RGBColor(40, 220, 40).filled(),
            ))
            .map_err(e)?;
            root.draw_text("start", &text_style(13), (lx + 16, ly))
                .map_err(e)?;
            lx += 80;
        }
        if panels.iter().any(|p| !p.goals.is_empty()) {
            root.draw(&Rectangle::new(
                [(lx, ly + 2), (lx + 10, ly + 12)],
                RGBColor(255, 230, 0).filled(),
            ))
            .map_err(e)?;
            root.draw_text("goal", &text_style(13), (lx + 16, ly))
                .map_err(e)?;
        }
        root.present()
            .map_err(|e| anyhow::anyhow!("drawing: {e:?}"))?;
    }
    write_png(out, width, height, &buf)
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

/// Inputs of [`render_plan_figure`], all plain slices (`row * W + col` for
/// fields, `(ch * H + row) * W + col` for `layers`).
#[derive(Debug, Clone, Default)]
pub struct PlanFigure<'a> {
    /// Overall title.
    pub title: String,
    /// Grid rows.
    pub height: usize,
    /// Grid columns.
    pub width: usize,
    /// Map input layers, one per entry of `channels`.
    pub layers: &'a [f32],
    /// The channels of `layers`.
    pub channels: &'a [MapChannel],
    /// The expert's hidden cost, if known (drawn as its own panel).
    pub cost: Option<&'a [f32]>,
    /// Reward map from the reward network.
    pub reward: Option<&'a [f32]>,
    /// Value map V_k.
    pub value: Option<&'a [f32]>,
    /// Greedy policy, action indices 0..9.
    pub policy: Option<&'a [u8]>,
    /// Paths (drawn over the first layer and over the value map).
    pub paths: Vec<(PathKind, &'a [(u16, u16)])>,
    /// Goal cell.
    pub goal: Option<(u16, u16)>,
}

/// The paper-style plan figure (Fig. 1/6/7): each map layer (the first with
/// the paths), the hidden cost, the reward, the value with the paths, and the
/// policy as a vector field over the first layer.
///
/// ```
/// use svin_core::model::MapChannel;
/// use svin_train::figures::{render_plan_figure, PathKind, PlanFigure};
/// let (h, w) = (8, 8);
/// let obstacles = vec![0.0f32; h * w];
/// let value: Vec<f32> = (0..h * w).map(|i| -((i % w) as f32)).collect();
/// let policy = vec![7u8; h * w]; // all west
/// let path = [(4u16, 6u16), (4, 5), (4, 4)];
/// let out = std::env::temp_dir().join(format!("svin-plan-doc-{}.png", std::process::id()));
/// render_plan_figure(&out, &PlanFigure {
///     title: "example".into(),
///     height: h,
///     width: w,
///     layers: &obstacles,
///     channels: &[MapChannel::Obstacle],
///     value: Some(&value),
///     policy: Some(&policy),
///     paths: vec![(PathKind::RolledOut, &path[..])],
///     goal: Some((4, 4)),
///     ..Default::default()
/// })
/// .unwrap();
/// # std::fs::remove_file(&out).unwrap();
/// ```
pub fn render_plan_figure(out: &Path, f: &PlanFigure) -> anyhow::Result<()> {
    let (h, w) = (f.height, f.width);
    let n = h * w;
    anyhow::ensure!(
        f.layers.len() == f.channels.len() * n,
        "figure {}: {} layer values for {} channels of {h}x{w}",
        out.display(),
        f.layers.len(),
        f.channels.len()
    );
    let starts: Vec<(u16, u16)> = f
        .paths
        .iter()
        .filter_map(|(_, p)| p.first().copied())
        .collect();
    let goals: Vec<(u16, u16)> = f.goal.into_iter().collect();
    let mut panels = Vec::new();
    for (i, ch) in f.channels.iter().enumerate() {
        let (cmap, range) = Colormap::for_channel(*ch);
        let mut p = Panel {
            title: channel_title(*ch).into(),
            field: Some((&f.layers[i * n..(i + 1) * n], cmap, range)),
            ..Default::default()
        };
        if i == 0 {
            p.paths = f.paths.clone();
            p.starts = starts.clone();
            p.goals = goals.clone();
        }
        panels.push(p);
    }
    if let Some(c) = f.cost {
        panels.push(Panel {
            title: "hidden expert cost".into(),
            field: Some((c, Colormap::Inferno, None)),
            goals: goals.clone(),
            ..Default::default()
        });
    }
    if let Some(r) = f.reward {
        panels.push(Panel {
            title: "reward R".into(),
            field: Some((r, Colormap::Viridis, None)),
            goals: goals.clone(),
            ..Default::default()
        });
    }
    if let Some(v) = f.value {
        panels.push(Panel {
            title: "value V_k".into(),
            field: Some((v, Colormap::Viridis, None)),
            paths: f.paths.clone(),
            starts: starts.clone(),
            goals: goals.clone(),
            ..Default::default()
        });
    }
    if let Some(pol) = f.policy {
        let (cmap, range) = f
            .channels
            .first()
            .map(|&c| Colormap::for_channel(c))
            .unwrap_or((Colormap::Gray, None));
        let field = if f.channels.is_empty() {
            f.value.map(|v| (v, Colormap::Viridis, None))
        } else {
            Some((&f.layers[..n], cmap, range))
        };
        panels.push(Panel {
            title: "greedy policy".into(),
            field,
            policy: Some(pol),
            goals: goals.clone(),
            ..Default::default()
        });
    }
    let ncols = if panels.len() <= 4 {
        panels.len()
    } else {
        panels.len().div_ceil(2)
    };
    render_panels(out, &f.title, h, w, &panels, ncols)
}

/// Panel title of a map channel.
pub fn channel_title(ch: MapChannel) -> &'static str {
    match ch {
        MapChannel::Obstacle => "obstacles",
        MapChannel::OrbitalImage => "orbital image",
        MapChannel::Elevation => "elevation (10 m, rel. mean)",
    }
}

/// Figures of one map of a dataset, into `dir`: `map{index}.png` (every
/// layer and the hidden cost, with all of the map's demonstrations) and one
/// heat map per layer and for the cost. Returns the files written.
pub fn render_dataset_map(
    ds: &crate::data::Dataset,
    index: usize,
    dir: &Path,
) -> anyhow::Result<Vec<std::path::PathBuf>> {
    let (h, w) = (ds.meta.height, ds.meta.width);
    let m = ds
        .maps
        .get(index)
        .with_context(|| format!("map {index} does not exist ({} maps)", ds.maps.len()))?;
    let demos: Vec<&crate::data::Demo> = ds
        .train
        .iter()
        .chain(ds.test.iter())
        .filter(|d| d.map == index)
        .collect();
    let split = if ds.test.iter().any(|d| d.map == index) {
        "test"
    } else {
        "train"
    };
    let paths: Vec<(PathKind, &[(u16, u16)])> = demos
        .iter()
        .map(|d| (PathKind::Demonstrated, &d.path[..]))
        .collect();
    let starts: Vec<(u16, u16)> = demos.iter().map(|d| d.path[0]).collect();
    let goals: Vec<(u16, u16)> = demos.iter().map(|d| d.goal).collect();
    let n = h * w;
    let mut panels = Vec::new();
    let mut files = Vec::new();
    for (i, ch) in ds.meta.map_channels.iter().enumerate() {
        let (cmap, range) = Colormap::for_channel(*ch);
        let layer = &m.layers[i * n..(i + 1) * n];
        panels.push(Panel {
            title: channel_title(*ch).into(),
            field: Some((layer, cmap, range)),
            paths: if i == 0 { paths.clone() } else { Vec::new() },
            starts: if i == 0 { starts.clone() } else { Vec::new() },
            goals: if i == 0 { goals.clone() } else { Vec::new() },
            ..Default::default()
        });
        let f = dir.join(format!("map{index}_layer{i}.png"));
        let p = Panel {
            title: format!("map {index}: {}", channel_title(*ch)),
            field: Some((layer, cmap, range)),
            ..Default::default()
        };
        render_panels(&f, "", h, w, &[p], 1)?;
        files.push(f);
    }
    panels.push(Panel {
        title: "hidden expert cost".into(),
        field: Some((&m.cost, Colormap::Inferno, None)),
        paths: paths.clone(),
        starts: starts.clone(),
        goals: goals.clone(),
        ..Default::default()
    });
    let f = dir.join(format!("map{index}_cost.png"));
    render_heatmap(
        &f,
        &format!("map {index}: hidden expert cost"),
        &m.cost,
        h,
        w,
        Colormap::Inferno,
    )?;
    files.push(f);
    let f = dir.join(format!("map{index}.png"));
    let title = format!(
        "{:?} map {index} ({split} split), {} demonstrations",
        ds.meta.kind,
        demos.len()
    );
    render_panels(&f, &title, h, w, &panels, panels.len())?;
    files.push(f);
    Ok(files)
}

/// All fields of a generated terrain world side by side, with the share of
/// each class and of impassable cells in the title.
pub fn render_world(
    out: &Path,
    world: &crate::data::terrain::TerrainWorld,
    title: &str,
) -> anyhow::Result<()> {
    use crate::data::terrain::TerrainClass;
    let (h, w) = (world.height, world.width);
    let n = (h * w) as f32;
    let class: Vec<f32> = world.class.iter().map(|&c| c as u8 as f32).collect();
    let shares: Vec<String> = TerrainClass::ALL
        .iter()
        .map(|&c| {
            let k = world.class.iter().filter(|&&x| x == c).count() as f32;
            format!("{} {:.0}%", c.name(), 100.0 * k / n)
        })
        .collect();
    let imp = world.cost.iter().filter(|c| !c.is_finite()).count() as f32 / n;
    let title = format!(
        "{title}: {}, impassable {:.0}%",
        shares.join(", "),
        100.0 * imp
    );
    let panels = [
        Panel {
            title: "orbital image".into(),
            field: Some((&world.image, Colormap::Gray, Some((0.0, 1.0)))),
            ..Default::default()
        },
        Panel {
            title: "elevation (m)".into(),
            field: Some((&world.elevation, Colormap::Earth, None)),
            ..Default::default()
        },
        Panel {
            title: "class (0 regolith, 1 rocky, 2 sand, 3 bedrock)".into(),
            field: Some((&class, Colormap::Viridis, Some((0.0, 3.0)))),
            ..Default::default()
        },
        Panel {
            title: "rock abundance".into(),
            field: Some((&world.rocks, Colormap::Inferno, None)),
            ..Default::default()
        },
        Panel {
            title: "slope (deg)".into(),
            field: Some((&world.slope_deg, Colormap::Inferno, None)),
            ..Default::default()
        },
        Panel {
            title: "hidden expert cost".into(),
            field: Some((&world.cost, Colormap::Inferno, None)),
            ..Default::default()
        },
    ];
    render_panels(out, &title, h, w, &panels, 3)
}

/// The plan figure of the expert itself for one demonstration: reward =
/// -cost (impassable cells non-finite), value = -cost-to-go, policy = the
/// lowest-index optimal action (none drawn where the goal is unreachable),
/// with the demonstrated path. What a perfect
/// learner would reproduce; also a check of the data.
pub fn render_expert_figure(
    out: &Path,
    ds: &crate::data::Dataset,
    demo: &crate::data::Demo,
    what: &str,
) -> anyhow::Result<()> {
    let (h, w) = (ds.meta.height, ds.meta.width);
    let m = ds
        .maps
        .get(demo.map)
        .with_context(|| format!("demo refers to missing map {}", demo.map))?;
    let ctg = ds.cost_to_go(demo);
    let reward: Vec<f32> = m.cost.iter().map(|&c| -c).collect();
    let value: Vec<f32> = ctg.iter().map(|&v| -(v as f32)).collect();
    let policy: Vec<u8> = (0..h * w)
        .map(|s| {
            let set = crate::planner::optimal_actions(
                &m.cost,
                &ctg,
                h,
                w,
                (s / w, s % w),
                &ds.meta.step_weights,
            );
            (0..9).find(|a| set & (1 << a) != 0).unwrap_or(255) as u8
        })
        .collect();
    let f = PlanFigure {
        title: format!("{:?} {what} (map {}): expert plan", ds.meta.kind, demo.map),
        height: h,
        width: w,
        layers: &m.layers,
        channels: &ds.meta.map_channels,
        cost: None,
        reward: Some(&reward),
        value: Some(&value),
        policy: Some(&policy),
        paths: vec![(PathKind::Demonstrated, &demo.path[..])],
        goal: Some(demo.goal),
    };
    render_plan_figure(out, &f)
}
