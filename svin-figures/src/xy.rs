//! One x-y chart as a PNG, the frame that training curves and the
//! accuracy-rollout frontier share: caption, axes with their descriptions,
//! the caller's series, a legend.

use super::png_file::write_png;
use super::style::{init_font, FONT};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;

/// The chart a caller draws its series on.
pub type XyChart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// What frames the chart.
pub struct Frame<'a> {
    /// Caption.
    pub title: &'a str,
    /// Image size in pixels.
    pub size: (u32, u32),
    /// Range of the x axis.
    pub x: Range<f64>,
    /// Range of the y axis.
    pub y: Range<f64>,
    /// Description of the x axis.
    pub x_desc: String,
    /// Description of the y axis.
    pub y_desc: String,
    /// Tick labels of the x axis.
    pub x_labels: &'a dyn Fn(&f64) -> String,
    /// Where the legend goes.
    pub legend: SeriesLabelPosition,
}

/// A drawing error as the message of the figure at `out`.
pub fn drawing_error<E: std::error::Error + Send + Sync>(
    out: &Path,
) -> impl Fn(DrawingAreaErrorKind<E>) -> anyhow::Error + '_ {
    move |e| anyhow::anyhow!("drawing {}: {e:?}", out.display())
}

/// Draws `frame`, then `series` on it, then the legend of the labelled series, and
/// writes the PNG to `out` atomically.
pub fn render_xy(
    out: &Path,
    frame: &Frame,
    series: impl FnOnce(&mut XyChart) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    init_font();
    let (w, h) = frame.size;
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let e = drawing_error(out);
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(&e)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(frame.title, (FONT, 22))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(frame.x.clone(), frame.y.clone())
            .map_err(&e)?;
        chart
            .configure_mesh()
            .x_desc(frame.x_desc.as_str())
            .y_desc(frame.y_desc.as_str())
            .x_label_formatter(frame.x_labels)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 15))
            .draw()
            .map_err(&e)?;
        series(&mut chart)?;
        chart
            .configure_series_labels()
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(frame.legend.clone())
            .draw()
            .map_err(&e)?;
        root.present().map_err(&e)?;
    }
    write_png(out, w, h, &buf)
}
