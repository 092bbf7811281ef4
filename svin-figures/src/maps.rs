//! Figures of datasets and worlds: a dataset map with its demonstrations, a whole
//! generated terrain world, and the expert's own plan of a demonstration.

use super::panel::{render_heatmap, render_panels, Panel};
use super::plan::{render_plan_figure, PlanFigure};
use super::style::{channel_title, Colormap, PathKind};
use anyhow::Context;
use std::path::Path;

/// Figures of one map of a dataset, into `dir`: `map{index}.png` (every
/// layer and the hidden cost, with all of the map's demonstrations) and one
/// heat map per layer and for the cost. Returns the files written.
pub fn render_dataset_map(
    ds: &svin_worlds::Dataset,
    index: usize,
    dir: &Path,
) -> anyhow::Result<Vec<std::path::PathBuf>> {
    let (h, w) = (ds.meta.height, ds.meta.width);
    let m = ds
        .maps
        .get(index)
        .with_context(|| format!("map {index} does not exist ({} maps)", ds.maps.len()))?;
    let demos: Vec<&svin_worlds::Demo> = ds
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
    world: &svin_worlds::terrain::TerrainWorld,
    title: &str,
) -> anyhow::Result<()> {
    use svin_worlds::terrain::TerrainClass;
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
    ds: &svin_worlds::Dataset,
    demo: &svin_worlds::Demo,
    what: &str,
) -> anyhow::Result<()> {
    let (h, w) = (ds.meta.height, ds.meta.width);
    let m = ds
        .maps
        .get(demo.map)
        .with_context(|| format!("demo refers to missing map {}", demo.map))?;
    let grid = ds.cost_grid(demo.map);
    let ctg = ds.cost_to_go(demo);
    let reward: Vec<f32> = m.cost.iter().map(|&c| -c).collect();
    let value: Vec<f32> = ctg.iter().map(|&v| -(v as f32)).collect();
    let policy: Vec<u8> = (0..h * w)
        .map(|s| {
            let set = grid.optimal_actions(&ctg, (s / w, s % w));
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
