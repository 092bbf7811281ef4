//! One PNG per traverse: the world's orbital image with the hidden hazards, the driven and
//! the expert path and the last tile's outline; beside it the last tile's value map, or for
//! a long-range method the global value map of the whole world with every tile the rover
//! planned on outlined.
//!
//! Cells are rastered straight into an RGB buffer (fast, exact); plotters (with the embedded
//! DejaVu font, no system fonts) draws paths and text over it; the PNG is written atomically.

use super::tile::Tile;
use super::traverse::TraverseResult;
use super::world::Scenario;
use anyhow::{anyhow, Result};
use plotters::prelude::*;
use std::path::Path;
use svin_figures::{finite_range, init_font, write_png, Colormap, FONT};

const PANEL: u32 = 512;
const MARGIN: u32 = 16;
const TOP: u32 = 58;
const BOTTOM: u32 = 34;

/// Viridis as an RGB triple (svin-train's figure colour map).
fn viridis(t: f32) -> (u8, u8, u8) {
    let c = Colormap::Viridis.color(t);
    (c.0, c.1, c.2)
}

const HAZARD: (u8, u8, u8) = (200, 30, 30);
const DRIVEN: RGBColor = RGBColor(20, 200, 255);
const EXPERT: RGBColor = RGBColor(255, 60, 255);
const TILE: RGBColor = RGBColor(255, 160, 0);

/// Draws the figure of one traverse into `out`; `global` is the method's global value map
/// (`row * world_w + col`), if it has one.
pub fn render_traverse(
    out: &Path,
    title: &str,
    scn: &Scenario,
    res: &TraverseResult,
    global: Option<&[f32]>,
) -> Result<()> {
    init_font();
    let mut canvas = Canvas::new(MARGIN * 3 + PANEL * 2, TOP + PANEL + BOTTOM);
    canvas.raster_world(scn);
    match (global, &res.last_tile) {
        (Some(g), _) => {
            let (h, w) = (scn.world.height, scn.world.width);
            let whole = Tile {
                row0: 0,
                col0: 0,
                h,
                w,
            };
            canvas.raster_value_map(scn, &whole, g)
        }
        (None, Some((tile, v, _))) => canvas.raster_value_map(scn, tile, v),
        (None, None) => {}
    }
    let (width, height) = (canvas.width, canvas.height);
    {
        let root = BitMapBackend::with_buffer(&mut canvas.buf, (width, height)).into_drawing_area();
        let e = |e| anyhow!("drawing: {e:?}");
        match global {
            Some(_) => draw_global_paths(&root, scn, res).map_err(e)?,
            None => draw_paths(&root, scn, res).map_err(e)?,
        }
        let right = match (global, &res.last_tile) {
            (Some(_), _) => "global value map V (ground), tiles planned on outlined",
            (None, Some(_)) => "last tile: value map V (dark = truly impassable)",
            (None, None) => "no value map: straight-line heuristic at the horizon",
        };
        draw_labels(&root, title, scn, right).map_err(e)?;
        draw_legend(&root).map_err(e)?;
        root.present().map_err(e)?;
    }
    write_png(out, width, height, &canvas.buf)
}

/// Left edge of the value-map panel.
const X2: u32 = MARGIN * 2 + PANEL;

/// The figure's RGB buffer, into which cells are rastered before plotters draws over it.
struct Canvas {
    width: u32,
    height: u32,
    buf: Vec<u8>,
}

impl Canvas {
    fn new(width: u32, height: u32) -> Canvas {
        Canvas {
            width,
            height,
            buf: vec![255u8; (width * height * 3) as usize],
        }
    }

    fn put(&mut self, x: u32, y: u32, c: (u8, u8, u8)) {
        let i = ((y * self.width + x) * 3) as usize;
        self.buf[i] = c.0;
        self.buf[i + 1] = c.1;
        self.buf[i + 2] = c.2;
    }

    /// Panel 1: orbital image, hidden hazards blended in red.
    fn raster_world(&mut self, scn: &Scenario) {
        let world = &scn.world;
        let (h, w) = (world.height, world.width);
        let s = world_scale(scn);
        for py in 0..PANEL {
            for px in 0..PANEL {
                let (r, c) = ((py as f32 / s) as usize, (px as f32 / s) as usize);
                if r >= h || c >= w {
                    continue;
                }
                let g = (world.image[r * w + c].clamp(0.0, 1.0) * 255.0) as u8;
                let col = if world.cost[r * w + c].is_finite() {
                    (g, g, g)
                } else {
                    let b = |a: u8, h: u8| ((a as u16 * 2 + h as u16 * 3) / 5) as u8;
                    (b(g, HAZARD.0), b(g, HAZARD.1), b(g, HAZARD.2))
                };
                self.put(MARGIN + px, TOP + py, col);
            }
        }
    }

    /// Panel 2: the value map `v` of `tile` (the last tile's, or the global map's with the
    /// whole world as the tile), truly impassable cells darkened.
    fn raster_value_map(&mut self, scn: &Scenario, tile: &Tile, v: &[f32]) {
        let w = scn.world.width;
        let (lo, hi) = finite_range(v);
        let span = if hi > lo { hi - lo } else { 1.0 };
        let ts = PANEL as f32 / tile.h.max(tile.w) as f32;
        for py in 0..PANEL {
            for px in 0..PANEL {
                let (r, c) = ((py as f32 / ts) as usize, (px as f32 / ts) as usize);
                if r >= tile.h || c >= tile.w {
                    continue;
                }
                let mut col = viridis((v[r * tile.w + c] - lo) / span);
                let (wr, wc) = tile.world((r, c));
                if !scn.world.cost[wr * w + wc].is_finite() {
                    col = (col.0 / 3, col.1 / 3, col.2 / 3);
                }
                self.put(X2 + px, TOP + py, col);
            }
        }
    }
}

/// Paths on both panels (panel 2 is the whole world too) and the outline of every tile the
/// rover planned on, on panel 1.
fn draw_global_paths<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    scn: &Scenario,
    res: &TraverseResult,
) -> DrawResult<DB> {
    for x0 in [MARGIN, X2] {
        let to = world_to_pixel(scn, x0);
        if x0 == MARGIN {
            for t in &res.tiles {
                let (a, b) = (
                    to(&(t.row0, t.col0)),
                    to(&(t.row0 + t.h - 1, t.col0 + t.w - 1)),
                );
                root.draw(&Rectangle::new([a, b], TILE.mix(0.35).stroke_width(1)))?;
            }
        }
        draw_routes(root, scn, res, &to)?;
        draw_ends(root, scn, &to)?;
    }
    Ok(())
}

/// World cell -> pixel centre of a whole-world panel whose left edge is `x0`.
fn world_to_pixel(scn: &Scenario, x0: u32) -> impl Fn(&(usize, usize)) -> (i32, i32) {
    let s = world_scale(scn);
    move |p| {
        (
            (x0 as f32 + (p.1 as f32 + 0.5) * s) as i32,
            (TOP as f32 + (p.0 as f32 + 0.5) * s) as i32,
        )
    }
}

/// The expert and the driven path on a whole-world panel (`to`: [`world_to_pixel`]).
fn draw_routes<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    scn: &Scenario,
    res: &TraverseResult,
    to: &impl Fn(&(usize, usize)) -> (i32, i32),
) -> DrawResult<DB> {
    let expert: Vec<(i32, i32)> = scn.expert_path.iter().map(to).collect();
    let driven: Vec<(i32, i32)> = res.path.iter().map(to).collect();
    root.draw(&PathElement::new(expert, EXPERT.stroke_width(2)))?;
    root.draw(&PathElement::new(driven, DRIVEN.stroke_width(2)))
}

/// The start (green dot) and the goal (yellow square) on a whole-world panel.
fn draw_ends<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    scn: &Scenario,
    to: &impl Fn(&(usize, usize)) -> (i32, i32),
) -> DrawResult<DB> {
    let (st, gl) = (to(&scn.start), to(&scn.goal));
    root.draw(&Circle::new(st, 6, RGBColor(40, 220, 40).filled()))?;
    root.draw(&Rectangle::new(
        [(gl.0 - 6, gl.1 - 6), (gl.0 + 6, gl.1 + 6)],
        RGBColor(255, 230, 0).filled(),
    ))
}

/// Pixels per world cell in panel 1.
fn world_scale(scn: &Scenario) -> f32 {
    PANEL as f32 / scn.world.height.max(scn.world.width) as f32
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Expert and driven path, the last tile (outline and overlay), start and goal.
fn draw_paths<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    scn: &Scenario,
    res: &TraverseResult,
) -> DrawResult<DB> {
    let to1 = world_to_pixel(scn, MARGIN);
    draw_routes(root, scn, res, &to1)?;
    if let Some((tile, _, tg)) = &res.last_tile {
        let a = to1(&(tile.row0, tile.col0));
        let b = to1(&(tile.row0 + tile.h - 1, tile.col0 + tile.w - 1));
        root.draw(&Rectangle::new([a, b], TILE.stroke_width(2)))?;
        draw_tile_overlay(root, tile, *tg, scn, res, X2, TOP)?;
    }
    draw_ends(root, scn, &to1)
}

fn text(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font()).color(&BLACK)
}

/// The title and the two panels' captions.
fn draw_labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    scn: &Scenario,
    right: &str,
) -> DrawResult<DB> {
    let (h, w) = (scn.world.height, scn.world.width);
    root.draw_text(title, &text(18.0), (MARGIN as i32, 8))?;
    root.draw_text(
        &format!("{h}x{w} world: orbital image, hidden impassable cells in red"),
        &text(14.0),
        (MARGIN as i32, (TOP - 20) as i32),
    )?;
    root.draw_text(right, &text(14.0), (X2 as i32, (TOP - 20) as i32))?;
    Ok(())
}

/// The legend below the panels.
fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
) -> DrawResult<DB> {
    let ly = (TOP + PANEL + 12) as i32;
    let mut lx = MARGIN as i32;
    for (c, label) in [
        (DRIVEN, "driven"),
        (EXPERT, "expert (optimal, true cost)"),
        (TILE, "last tile"),
    ] {
        root.draw(&PathElement::new(
            vec![(lx, ly + 7), (lx + 24, ly + 7)],
            c.stroke_width(3),
        ))?;
        root.draw_text(label, &text(13.0), (lx + 30, ly))?;
        lx += 60 + 7 * label.len() as i32;
    }
    root.draw(&Circle::new(
        (lx + 6, ly + 7),
        5,
        RGBColor(40, 220, 40).filled(),
    ))?;
    root.draw_text("start", &text(13.0), (lx + 16, ly))?;
    lx += 70;
    root.draw(&Rectangle::new(
        [(lx, ly + 2), (lx + 10, ly + 12)],
        RGBColor(255, 230, 0).filled(),
    ))?;
    root.draw_text("goal / tile goal", &text(13.0), (lx + 16, ly))?;
    Ok(())
}

/// Paths and the tile goal over the value-map panel (top-left at `x0`, `y0`).
fn draw_tile_overlay<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    tile: &Tile,
    tg: (usize, usize),
    scn: &Scenario,
    res: &TraverseResult,
    x0: u32,
    y0: u32,
) -> DrawResult<DB> {
    let ts = PANEL as f32 / tile.h.max(tile.w) as f32;
    let to = |l: (usize, usize)| {
        (
            (x0 as f32 + (l.1 as f32 + 0.5) * ts) as i32,
            (y0 as f32 + (l.0 as f32 + 0.5) * ts) as i32,
        )
    };
    // Paths inside the tile, drawn as runs (a path may leave and re-enter the tile).
    for (path, color, width) in [(&scn.expert_path, EXPERT, 2), (&res.path, DRIVEN, 3)] {
        let mut run: Vec<(i32, i32)> = Vec::new();
        for &p in path.iter() {
            if tile.contains(p) {
                run.push(to(tile.local(p)));
            } else if !run.is_empty() {
                root.draw(&PathElement::new(
                    std::mem::take(&mut run),
                    color.stroke_width(width),
                ))?;
            }
        }
        if !run.is_empty() {
            root.draw(&PathElement::new(run, color.stroke_width(width)))?;
        }
    }
    let g = to(tg);
    root.draw(&Rectangle::new(
        [(g.0 - 7, g.1 - 7), (g.0 + 7, g.1 + 7)],
        RGBColor(255, 230, 0).filled(),
    ))?;
    Ok(())
}
