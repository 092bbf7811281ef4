//! The global value map figure: orbital image, learned reward and global value
//! of a whole world with the goal marked, mean-pooled for big worlds.

use super::panel::{render_panels, Panel};
use super::style::Colormap;
use std::path::Path;

/// Largest side, in cells, of a drawn field: the panel is 320 px wide, so
/// more cells would only be subsampled; mean pooling keeps what they show.
const MAX_SIDE: usize = 320;

/// What [`render_global_figure`] draws; every field is `row * width + col`.
pub struct GlobalFigure<'a> {
    /// Overall title.
    pub title: String,
    /// World rows.
    pub height: usize,
    /// World columns.
    pub width: usize,
    /// Orbital image (0..1), if the model reads one.
    pub image: Option<&'a [f32]>,
    /// Learned reward R.
    pub reward: &'a [f32],
    /// Global value V.
    pub value: &'a [f32],
    /// Goal cell.
    pub goal: (usize, usize),
}

/// `data` mean-pooled by `f` x `f` cells (edge pools are partial).
fn pool(data: &[f32], h: usize, w: usize, f: usize) -> Vec<f32> {
    let (ph, pw) = (h.div_ceil(f), w.div_ceil(f));
    let mut sum = vec![0.0f64; ph * pw];
    let mut n = vec![0u32; ph * pw];
    for (i, &v) in data.iter().enumerate() {
        let k = (i / w / f) * pw + i % w / f;
        sum[k] += v as f64;
        n[k] += 1;
    }
    sum.iter()
        .zip(&n)
        .map(|(s, &c)| (s / c as f64) as f32)
        .collect()
}

/// Draws the figure into a PNG (about 1,250 x 420 px whatever the world size).
pub fn render_global_figure(out: &Path, fig: &GlobalFigure) -> anyhow::Result<()> {
    let (h, w) = (fig.height, fig.width);
    let f = h.max(w).div_ceil(MAX_SIDE).max(1);
    let (ph, pw) = (h.div_ceil(f), w.div_ceil(f));
    let goal = ((fig.goal.0 / f) as u16, (fig.goal.1 / f) as u16);
    let image = fig.image.map(|d| pool(d, h, w, f));
    let reward = pool(fig.reward, h, w, f);
    let value = pool(fig.value, h, w, f);
    let pooled = if f > 1 {
        format!(", {f}x{f} mean")
    } else {
        String::new()
    };
    let mut panels = Vec::new();
    if let Some(img) = &image {
        panels.push(Panel {
            title: "orbital image".into(),
            field: Some((img, Colormap::Gray, Some((0.0, 1.0)))),
            goals: vec![goal],
            ..Default::default()
        });
    }
    panels.push(Panel {
        title: format!("learned reward R{pooled}"),
        field: Some((&reward, Colormap::Viridis, None)),
        goals: vec![goal],
        ..Default::default()
    });
    panels.push(Panel {
        title: format!("global value V{pooled}"),
        field: Some((&value, Colormap::Viridis, None)),
        goals: vec![goal],
        ..Default::default()
    });
    render_panels(out, &fig.title, ph, pw, &panels, panels.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn global_pool_means_partial_blocks() {
        let d: Vec<f32> = (0..15).map(|i| i as f32).collect();
        // 3 x 5 by 2: {0,1,5,6} {2,3,7,8} {4,9} / {10,11} {12,13} {14}.
        assert_eq!(pool(&d, 3, 5, 2), vec![3.0, 5.0, 6.5, 10.5, 12.5, 14.0]);
    }
}
