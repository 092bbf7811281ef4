//! The paper-style plan figure (Fig. 1/6/7).

use super::panel::{render_panels, Panel};
use super::style::{channel_title, Colormap, PathKind};
use std::path::Path;
use svin_core::model::MapChannel;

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
/// use svin_figures::{render_plan_figure, PathKind, PlanFigure};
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
    let marked = Marked { f, starts, goals };
    let mut panels = marked.layer_panels();
    panels.extend(marked.plan_panels());
    let ncols = if panels.len() <= 4 {
        panels.len()
    } else {
        panels.len().div_ceil(2)
    };
    render_panels(out, &f.title, h, w, &panels, ncols)
}

/// A plan figure with its path markers: what every panel draws from.
struct Marked<'f, 'a> {
    f: &'f PlanFigure<'a>,
    starts: Vec<(u16, u16)>,
    goals: Vec<(u16, u16)>,
}

impl<'a> Marked<'_, 'a> {
    /// One panel per map layer, the first with the paths and markers.
    fn layer_panels(&self) -> Vec<Panel<'a>> {
        let (f, starts, goals) = (self.f, &self.starts, &self.goals);
        let n = f.height * f.width;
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
                p.starts = starts.to_vec();
                p.goals = goals.to_vec();
            }
            panels.push(p);
        }
        panels
    }

    /// The cost, reward, value and policy panels that the figure has data for.
    fn plan_panels(&self) -> Vec<Panel<'a>> {
        let (f, starts, goals) = (self.f, &self.starts, &self.goals);
        let n = f.height * f.width;
        let mut panels = Vec::new();
        let field_panel = |title: &str, data, cmap| Panel {
            title: title.into(),
            field: Some((data, cmap, None)),
            goals: goals.to_vec(),
            ..Default::default()
        };
        if let Some(c) = f.cost {
            panels.push(field_panel("hidden expert cost", c, Colormap::Inferno));
        }
        if let Some(r) = f.reward {
            panels.push(field_panel("reward R", r, Colormap::Viridis));
        }
        if let Some(v) = f.value {
            panels.push(Panel {
                title: "value V_k".into(),
                field: Some((v, Colormap::Viridis, None)),
                paths: f.paths.clone(),
                starts: starts.to_vec(),
                goals: goals.to_vec(),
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
                goals: goals.to_vec(),
                ..Default::default()
            });
        }
        panels
    }
}
