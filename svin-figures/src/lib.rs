//! Figures as PNG: heat maps with colour bars, map panels, path overlays,
//! policies as vector fields, the paper-style multi-panel plan figure
//! (Fig. 1/6/7), training curves (Fig. 8).
//!
//! Drawing goes through plotters into an in-memory RGB buffer (text with the
//! embedded DejaVu Sans font, so no system fonts are needed), then the PNG is
//! written atomically with [`svin_worlds::fs::atomic_write`].

pub mod curves;
mod global;
mod labels;
mod maps;
mod panel;
mod plan;
mod png_file;
mod route;
mod style;
pub mod xy;

pub use curves::{read_metrics_log, render_curves, MetricRecord};
pub use global::{render_global_figure, GlobalFigure};
pub use labels::labelled;
pub use maps::{render_dataset_map, render_expert_figure, render_world};
pub use panel::{finite_range, render_heatmap, render_panels, FieldSpec, Panel};
pub use plan::{render_plan_figure, PlanFigure};
pub use png_file::{read_png, write_png, RgbImage};
pub use route::{render_route_figure, RouteFigure};
pub use style::{channel_title, init_font, Colormap, PathKind, FONT, NON_FINITE};
