//! The route figure: the route over the orthoimage (or a hillshade) and over
//! the value map it was planned on, each with a colour bar, plus a scale bar
//! and a north arrow. Rasters are sampled to at most 640 px a side, so any map
//! size gives a figure of about 1,400 x 800 px.

use super::panel::finite_range;
use super::png_file::write_png;
use super::style::{init_font, Colormap, FONT, NON_FINITE};
use plotters::prelude::*;
use std::path::Path;

/// Longest panel side in pixels.
const PANEL: usize = 640;
/// Margin around panels.
const M: usize = 24;
/// Space for the title above the panels.
const TOP: usize = 48;
/// Space for the colour bars below the panels.
const BOTTOM: usize = 80;

/// What [`render_route_figure`] draws; every field is `row * width + col`.
pub struct RouteFigure<'a> {
    /// Overall title.
    pub title: String,
    /// Map rows.
    pub height: usize,
    /// Map columns.
    pub width: usize,
    /// Cell size on the ground (metres), for the scale bar.
    pub cell_m: f64,
    /// Grey background 0..1 (orthoimage or hillshade), NaN for nodata.
    pub image: &'a [f32],
    /// What `image` is ("orthoimage", "hillshade").
    pub image_label: &'a str,
    /// The value map, NaN where impassable.
    pub value: &'a [f32],
    /// Route cells, start first.
    pub path: &'a [(usize, usize)],
}

/// A panel's placement: top-left pixel and size.
#[derive(Clone, Copy)]
struct Place {
    x: usize,
    y: usize,
    w: usize,
    h: usize,
}

fn paint(buf: &mut [u8], stride: usize, x: usize, y: usize, c: RGBColor) {
    let i = (y * stride + x) * 3;
    buf[i..i + 3].copy_from_slice(&[c.0, c.1, c.2]);
}

/// Draws `field` into the panel at `p`: each pixel the mean of the finite cells
/// it covers (up to 4 x 4 of them sampled evenly), so large maps do not alias.
fn raster(
    buf: &mut [u8],
    stride: usize,
    p: Place,
    f: &RouteFigure,
    field: &[f32],
    cm: Colormap,
    range: (f32, f32),
) {
    let span = (range.1 - range.0).max(f32::MIN_POSITIVE);
    let cells =
        |i: usize, n: usize, len: usize| (i * len / n, ((i + 1) * len / n).max(i * len / n + 1));
    for py in 0..p.h {
        let (r0, r1) = cells(py, p.h, f.height);
        for px in 0..p.w {
            let (c0, c1) = cells(px, p.w, f.width);
            let (mut sum, mut n) = (0f64, 0u32);
            for r in (r0..r1).step_by((r1 - r0).div_ceil(4)) {
                for c in (c0..c1).step_by((c1 - c0).div_ceil(4)) {
                    let v = field[r * f.width + c];
                    if v.is_finite() {
                        sum += v as f64;
                        n += 1;
                    }
                }
            }
            let c = if n > 0 {
                cm.color(((sum / n as f64) as f32 - range.0) / span)
            } else {
                NON_FINITE
            };
            paint(buf, stride, p.x + px, p.y + py, c);
        }
    }
}

/// A horizontal colour bar under the panel at `p`.
fn colour_bar(buf: &mut [u8], stride: usize, p: Place, cm: Colormap) {
    for px in 0..p.w {
        let c = cm.color(px as f32 / (p.w - 1).max(1) as f32);
        for py in 0..14 {
            paint(buf, stride, p.x + px, p.y + p.h + 12 + py, c);
        }
    }
}

/// A round length near a quarter of `span_m` (1, 2 or 5 times a power of 10).
fn nice_length(span_m: f64) -> f64 {
    let t = span_m / 4.0;
    let p = 10f64.powf(t.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|k| k * p)
        .find(|&l| l <= t)
        .unwrap_or(p)
}

/// Draws the figure into a PNG at `out`.
pub fn render_route_figure(out: &Path, f: &RouteFigure) -> anyhow::Result<()> {
    init_font();
    let s = PANEL as f64 / f.height.max(f.width) as f64;
    let (pw, ph) = (
        ((f.width as f64 * s).round() as usize).max(1),
        ((f.height as f64 * s).round() as usize).max(1),
    );
    let (cw, chh) = (3 * M + 2 * pw, TOP + ph + BOTTOM);
    let mut buf = vec![255u8; cw * chh * 3];
    let left = Place {
        x: M,
        y: TOP,
        w: pw,
        h: ph,
    };
    let right = Place {
        x: 2 * M + pw,
        ..left
    };
    let vr = finite_range(f.value);
    raster(&mut buf, cw, left, f, f.image, Colormap::Gray, (0.0, 1.0));
    raster(&mut buf, cw, right, f, f.value, Colormap::Viridis, vr);
    colour_bar(&mut buf, cw, left, Colormap::Gray);
    colour_bar(&mut buf, cw, right, Colormap::Viridis);
    {
        let root =
            BitMapBackend::with_buffer(&mut buf, (cw as u32, chh as u32)).into_drawing_area();
        let font = |px: f64| TextStyle::from((FONT, px).into_font()).color(&BLACK);
        let err = |e: DrawingAreaErrorKind<_>| anyhow::anyhow!("drawing the route figure: {e:?}");
        root.draw(&Text::new(f.title.clone(), (M as i32, 12), font(20.0)))
            .map_err(err)?;
        let to_px = |p: Place, (r, c): (usize, usize)| {
            let x = p.x as f64 + (c as f64 + 0.5) * p.w as f64 / f.width as f64;
            let y = p.y as f64 + (r as f64 + 0.5) * p.h as f64 / f.height as f64;
            (x as i32, y as i32)
        };
        for p in [left, right] {
            let line: Vec<(i32, i32)> = f.path.iter().map(|&c| to_px(p, c)).collect();
            root.draw(&PathElement::new(
                line,
                ShapeStyle::from(&RED).stroke_width(3),
            ))
            .map_err(err)?;
            if let (Some(&a), Some(&b)) = (f.path.first(), f.path.last()) {
                root.draw(&Circle::new(
                    to_px(p, a),
                    6,
                    ShapeStyle::from(&GREEN).filled(),
                ))
                .map_err(err)?;
                root.draw(&Circle::new(
                    to_px(p, b),
                    6,
                    ShapeStyle::from(&MAGENTA).filled(),
                ))
                .map_err(err)?;
            }
            let y = (p.y + p.h + 30) as i32;
            root.draw(&Text::new(
                if p.x == left.x {
                    format!("{}: 0 .. 1   (start green, goal magenta)", f.image_label)
                } else {
                    format!("value: {:.3} .. {:.3} (0 at the goal)", vr.0, vr.1)
                },
                (p.x as i32, y),
                font(15.0),
            ))
            .map_err(err)?;
        }
        // Scale bar (bottom left of the image panel) and north arrow (top right).
        let len_m = nice_length(f.width as f64 * f.cell_m);
        let bar = (len_m / f.cell_m * pw as f64 / f.width as f64) as i32;
        let (bx, by) = ((left.x + 12) as i32, (left.y + ph - 16) as i32);
        root.draw(&Rectangle::new(
            [(bx - 4, by - 22), (bx + bar + 4, by + 6)],
            ShapeStyle::from(&WHITE.mix(0.8)).filled(),
        ))
        .map_err(err)?;
        root.draw(&Rectangle::new(
            [(bx, by - 3), (bx + bar, by + 3)],
            ShapeStyle::from(&BLACK).filled(),
        ))
        .map_err(err)?;
        let label = if len_m >= 1000.0 {
            format!("{} km", len_m / 1000.0)
        } else {
            format!("{len_m} m")
        };
        root.draw(&Text::new(label, (bx, by - 20), font(14.0)))
            .map_err(err)?;
        let (nx, ny) = ((left.x + pw - 24) as i32, (left.y + 14) as i32);
        root.draw(&Polygon::new(
            vec![(nx, ny), (nx - 9, ny + 26), (nx + 9, ny + 26)],
            ShapeStyle::from(&BLACK).filled(),
        ))
        .map_err(err)?;
        root.draw(&Text::new("N", (nx - 6, ny + 28), font(16.0)))
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    write_png(out, cw as u32, chh as u32, &buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn route_figure_is_written_for_tall_and_wide_maps() {
        let dir = tempfile::tempdir().unwrap();
        for (h, w) in [(30, 80), (90, 20)] {
            let img: Vec<f32> = (0..h * w).map(|i| (i % 7) as f32 / 7.0).collect();
            let mut val: Vec<f32> = (0..h * w).map(|i| -(i as f32)).collect();
            val[3] = f32::NAN;
            let path: Vec<(usize, usize)> = (0..h.min(w)).map(|i| (i, i)).collect();
            let fig = RouteFigure {
                title: "t".into(),
                height: h,
                width: w,
                cell_m: 1.0,
                image: &img,
                image_label: "hillshade",
                value: &val,
                path: &path,
            };
            let p = dir.path().join(format!("r{h}.png"));
            render_route_figure(&p, &fig).unwrap();
            let im = crate::read_png(&p).unwrap();
            assert!(im.width > 2 * 20 && im.height > 20);
        }
        assert_eq!(nice_length(348.0), 50.0);
        assert_eq!(nice_length(20000.0), 5000.0);
    }
}
