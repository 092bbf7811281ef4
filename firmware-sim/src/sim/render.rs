//! One PNG per traverse: the world's orbital image with the hidden hazards, the driven and
//! the expert path and the last tile's outline; beside it the last tile's value map.
//!
//! Cells are rastered straight into an RGB buffer (fast, exact); plotters (with the embedded
//! DejaVu font, no system fonts) draws paths and text over it; the PNG is written atomically.

use super::tile::Tile;
use super::traverse::TraverseResult;
use super::world::Scenario;
use anyhow::{anyhow, Result};
use plotters::prelude::*;
use std::path::Path;
use svin_train::figures::{finite_range, init_font, write_png, Colormap, FONT};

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

/// Draws the figure of one traverse into `out`.
pub fn render_traverse(
    out: &Path,
    title: &str,
    scn: &Scenario,
    res: &TraverseResult,
) -> Result<()> {
    init_font();
    let world = &scn.world;
    let (h, w) = (world.height, world.width);
    let s = PANEL as f32 / h.max(w) as f32;
    let width = MARGIN * 3 + PANEL * 2;
    let height = TOP + PANEL + BOTTOM;
    let mut buf = vec![255u8; (width * height * 3) as usize];
    let put = |buf: &mut [u8], x: u32, y: u32, c: (u8, u8, u8)| {
        let i = ((y * width + x) * 3) as usize;
        buf[i] = c.0;
        buf[i + 1] = c.1;
        buf[i + 2] = c.2;
    };
    // Panel 1: orbital image, hidden hazards blended in red.
    let (x1, y1) = (MARGIN, TOP);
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
            put(&mut buf, x1 + px, y1 + py, col);
        }
    }
    // Panel 2: last tile's value map.
    let x2 = MARGIN * 2 + PANEL;
    let tile_info = res.last_tile.as_ref();
    if let Some((tile, v, _)) = tile_info {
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
                if !world.cost[wr * w + wc].is_finite() {
                    col = (col.0 / 3, col.1 / 3, col.2 / 3);
                }
                put(&mut buf, x2 + px, y1 + py, col);
            }
        }
    }
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        let e = |e| anyhow!("drawing: {e:?}");
        let to1 = |p: &(usize, usize)| {
            (
                (x1 as f32 + (p.1 as f32 + 0.5) * s) as i32,
                (y1 as f32 + (p.0 as f32 + 0.5) * s) as i32,
            )
        };
        let expert: Vec<(i32, i32)> = scn.expert_path.iter().map(to1).collect();
        let driven: Vec<(i32, i32)> = res.path.iter().map(to1).collect();
        root.draw(&PathElement::new(expert, EXPERT.stroke_width(2)))
            .map_err(e)?;
        root.draw(&PathElement::new(driven, DRIVEN.stroke_width(2)))
            .map_err(e)?;
        if let Some((tile, _, tg)) = tile_info {
            let a = to1(&(tile.row0, tile.col0));
            let b = to1(&(tile.row0 + tile.h - 1, tile.col0 + tile.w - 1));
            root.draw(&Rectangle::new([a, b], TILE.stroke_width(2)))
                .map_err(e)?;
            draw_tile_overlay(&root, tile, *tg, scn, res, x2, y1).map_err(e)?;
        }
        let st = to1(&scn.start);
        let gl = to1(&scn.goal);
        root.draw(&Circle::new(st, 6, RGBColor(40, 220, 40).filled()))
            .map_err(e)?;
        root.draw(&Rectangle::new(
            [(gl.0 - 6, gl.1 - 6), (gl.0 + 6, gl.1 + 6)],
            RGBColor(255, 230, 0).filled(),
        ))
        .map_err(e)?;
        let text = |size: f64| TextStyle::from((FONT, size).into_font()).color(&BLACK);
        root.draw_text(title, &text(18.0), (MARGIN as i32, 8))
            .map_err(e)?;
        root.draw_text(
            &format!("{h}x{w} world: orbital image, hidden impassable cells in red"),
            &text(14.0),
            (x1 as i32, (TOP - 20) as i32),
        )
        .map_err(e)?;
        let right = if tile_info.is_some() {
            "last tile: value map V (dark = truly impassable)"
        } else {
            "no value map: straight-line heuristic at the horizon"
        };
        root.draw_text(right, &text(14.0), (x2 as i32, (TOP - 20) as i32))
            .map_err(e)?;
        // Legend.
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
            ))
            .map_err(e)?;
            root.draw_text(label, &text(13.0), (lx + 30, ly))
                .map_err(e)?;
            lx += 60 + 7 * label.len() as i32;
        }
        root.draw(&Circle::new(
            (lx + 6, ly + 7),
            5,
            RGBColor(40, 220, 40).filled(),
        ))
        .map_err(e)?;
        root.draw_text("start", &text(13.0), (lx + 16, ly))
            .map_err(e)?;
        lx += 70;
        root.draw(&Rectangle::new(
            [(lx, ly + 2), (lx + 10, ly + 12)],
            RGBColor(255, 230, 0).filled(),
        ))
        .map_err(e)?;
        root.draw_text("goal / tile goal", &text(13.0), (lx + 16, ly))
            .map_err(e)?;
        root.present().map_err(e)?;
    }
    write_png(out, width, height, &buf)
}

fn draw_tile_overlay<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    tile: &Tile,
    tg: (usize, usize),
    scn: &Scenario,
    res: &TraverseResult,
    x0: u32,
    y0: u32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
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
