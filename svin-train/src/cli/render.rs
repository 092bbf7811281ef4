//! `svin-train render`: figures as PNG. An output that already exists is refused
//! unless `--force`.

use super::names::unknown;
use super::outputs;
use anyhow::{bail, Context};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use svin_figures::{self as figures, Colormap};

/// Options of `svin-train render`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    what: What,
    /// Replace an existing output PNG (for `dataset`, the map's PNGs in the folder).
    #[arg(long, global = true)]
    force: bool,
}

#[derive(clap::Subcommand, Debug)]
enum What {
    /// Training curves of one or more runs on one axes (paper Fig. 8).
    ///
    /// Example: render curves --log svin.jsonl --label SVIN --log vin.jsonl --label VIN
    /// --metric accuracy --out fig8.png
    Curves {
        /// Metrics log (JSON lines); repeat for several runs.
        #[arg(long = "log", required = true)]
        logs: Vec<PathBuf>,
        /// Legend label per --log, in the same order (default: file stem).
        #[arg(long = "label")]
        labels: Vec<String>,
        /// Metric key of the log records: loss, accuracy, tie_aware_accuracy,
        /// rollout_success, cost_ratio, accuracy_on_ties, ... (any numeric key of the
        /// logs; another is refused with the list of them).
        #[arg(long, default_value = "accuracy")]
        metric: String,
        /// Records of this split only (`train` logs: val, test or train).
        #[arg(long, default_value = "test")]
        split: String,
        /// Epochs on the x axis instead of steps.
        #[arg(long)]
        by_epoch: bool,
        /// Figure title (default: the metric).
        #[arg(long)]
        title: Option<String>,
        /// Output PNG.
        #[arg(long)]
        out: PathBuf,
    },
    /// One map of a dataset: its layers, hidden cost and demonstrations.
    Dataset {
        /// Dataset file (.svds, or a VIN .npz).
        #[arg(long)]
        dataset: PathBuf,
        /// Map index.
        #[arg(long, default_value_t = 0)]
        index: usize,
        /// Output folder (created if missing).
        #[arg(long)]
        out: PathBuf,
    },
    /// The expert's own plan for one demonstration, in the plan-figure layout:
    /// reward = -cost, value = -cost-to-go, policy = lowest optimal action.
    Expert {
        /// Dataset file (.svds, or a VIN .npz).
        #[arg(long)]
        dataset: PathBuf,
        /// Demonstration index within the split.
        #[arg(long, default_value_t = 0)]
        demo: usize,
        /// Split: train or test.
        #[arg(long, default_value = "test")]
        split: String,
        /// Output PNG.
        #[arg(long)]
        out: PathBuf,
    },
    /// One test demo with every planner's greedy route over the map's image layer:
    /// each --model, then the straight-line and slope-cost baselines of `eval`.
    ///
    /// Example: render routes --dataset drives.svds --model weights/terrain-svin.svin
    /// --demo 3 --out drive3.png
    Routes {
        /// Dataset file (.svds, e.g. from `gen drives`).
        #[arg(long)]
        dataset: PathBuf,
        /// Model file (float JSON or .svin, f32); repeat for several.
        #[arg(long = "model")]
        models: Vec<PathBuf>,
        /// Demonstration index within the test split.
        #[arg(long, default_value_t = 0)]
        demo: usize,
        /// Output PNG.
        #[arg(long)]
        out: PathBuf,
    },
    /// A generated terrain world: image, elevation, classes, rocks, slope, cost.
    World {
        /// Seed (the world is item 0 of this seed's stream).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// World side (cells).
        #[arg(long, default_value_t = 256)]
        size: usize,
        /// Output PNG.
        #[arg(long)]
        out: PathBuf,
    },
    /// A heat map with a colour bar of any 2-D .npy field (reward, value, cost, ...).
    Heatmap {
        /// H x W .npy file (float or integer).
        #[arg(long)]
        npy: PathBuf,
        /// Colour map.
        #[arg(long, value_enum, default_value = "viridis")]
        cmap: Cmap,
        /// Title (default: the file name).
        #[arg(long)]
        title: Option<String>,
        /// Output PNG.
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum Cmap {
    Viridis,
    Gray,
    Inferno,
    Earth,
}

/// Runs `svin-train render`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let force = args.force;
    let new_png = |out: &Path| outputs::check_new_file(out, "--out", force);
    match args.what {
        What::Curves {
            logs,
            labels,
            metric,
            split,
            by_epoch,
            title,
            out,
        } => {
            let c = Curves {
                metric: &metric,
                split: &split,
                by_epoch,
                title,
            };
            render_curves(&logs, &labels, &c, &out, force)?;
        }
        What::Dataset {
            dataset,
            index,
            out,
        } => {
            let ds = svin_worlds::dataset_file::load_dataset(&dataset)?;
            if index >= ds.maps.len() {
                bail!(
                    "--index {index}: {} has {} maps",
                    dataset.display(),
                    ds.maps.len()
                );
            }
            let mut files: Vec<String> = (0..ds.meta.map_channels.len())
                .map(|i| format!("map{index}_layer{i}.png"))
                .collect();
            files.extend([format!("map{index}_cost.png"), format!("map{index}.png")]);
            let files: Vec<&str> = files.iter().map(String::as_str).collect();
            outputs::check_new_in_dir(&out, &files, "--out", force)?;
            std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
            for f in figures::render_dataset_map(&ds, index, &out)
                .with_context(|| format!("rendering map {index} of {}", dataset.display()))?
            {
                eprintln!("wrote {}", f.display());
            }
        }
        What::Expert {
            dataset,
            demo,
            split,
            out,
        } => {
            render_expert(&dataset, demo, &split, &out, force)?;
        }
        What::Routes {
            dataset,
            models,
            demo,
            out,
        } => super::render_routes::run(&super::render_routes::RoutesFigure {
            dataset: &dataset,
            models: &models,
            demo,
            out: &out,
            force,
        })?,
        What::World { seed, size, out } => {
            if !(8..=4096).contains(&size) {
                bail!("--size must be in 8..=4096, got {size}");
            }
            new_png(&out)?;
            let mut rng = svin_worlds::gridworld::item_rng(seed, 0);
            let p = svin_worlds::terrain::TerrainParams::default();
            let world = svin_worlds::terrain::generate_world(size, size, &p, &mut rng);
            figures::render_world(
                &out,
                &world,
                &format!("terrain world, seed {seed}, {size}x{size}"),
            )?;
            eprintln!("wrote {}", out.display());
        }
        What::Heatmap {
            npy,
            cmap,
            title,
            out,
        } => {
            let (h, w, v) = svin_worlds::npy::read_map_allow_nonfinite(&npy)?;
            if v.iter().any(|x| x.is_nan()) {
                bail!("{}: contains NaN", npy.display());
            }
            new_png(&out)?;
            let cmap = match cmap {
                Cmap::Viridis => Colormap::Viridis,
                Cmap::Gray => Colormap::Gray,
                Cmap::Inferno => Colormap::Inferno,
                Cmap::Earth => Colormap::Earth,
            };
            let title = title.unwrap_or_else(|| npy.display().to_string());
            figures::render_heatmap(&out, &title, &v, h, w, cmap)?;
            eprintln!("wrote {}", out.display());
        }
    }
    Ok(())
}

/// What `render curves` draws of the logs.
struct Curves<'a> {
    metric: &'a str,
    split: &'a str,
    by_epoch: bool,
    title: Option<String>,
}

/// Keys of the log records that are not metrics.
const NOT_METRICS: [&str; 3] = ["step", "epoch", "split"];

/// Refuses a `--split` or `--metric` that no record of the logs has, listing those they
/// have.
fn check_curve_keys(
    runs: &[(String, Vec<figures::MetricRecord>)],
    c: &Curves,
) -> anyhow::Result<()> {
    let recs = || runs.iter().flat_map(|(_, r)| r.iter());
    let splits: BTreeSet<&str> = recs().map(|r| r.split.as_str()).collect();
    if !splits.contains(c.split) {
        let valid: Vec<&str> = splits.into_iter().collect();
        bail!("--split: {}", unknown("split", c.split, &valid));
    }
    let metrics: BTreeSet<&str> = recs()
        .filter(|r| r.split == c.split)
        .flat_map(|r| r.values.iter())
        .filter(|(k, v)| v.is_number() && !NOT_METRICS.contains(&k.as_str()))
        .map(|(k, _)| k.as_str())
        .collect();
    if !metrics.contains(c.metric) {
        let valid: Vec<&str> = metrics.into_iter().collect();
        bail!("--metric: {}", unknown("metric", c.metric, &valid));
    }
    Ok(())
}

/// `render curves`: one metric of several training logs on one axes.
fn render_curves(
    logs: &[PathBuf],
    labels: &[String],
    c: &Curves,
    out: &Path,
    force: bool,
) -> anyhow::Result<()> {
    let mut runs = Vec::new();
    for (log, label) in figures::labelled(logs, labels, "--log")? {
        runs.push((label, figures::read_metrics_log(log)?));
    }
    check_curve_keys(&runs, c)?;
    outputs::check_new_file(out, "--out", force)?;
    let (metric, split) = (c.metric, c.split);
    let title = c
        .title
        .clone()
        .unwrap_or_else(|| format!("{split} {metric}"));
    figures::render_curves(out, &runs, metric, split, c.by_epoch, &title)?;
    eprintln!("wrote {}", out.display());
    Ok(())
}

/// `render expert`: the expert's own plan figure of one demonstration.
fn render_expert(
    dataset: &Path,
    demo: usize,
    split: &str,
    out: &Path,
    force: bool,
) -> anyhow::Result<()> {
    const SPLITS: [&str; 2] = ["train", "test"];
    if !SPLITS.contains(&split) {
        bail!("--split: {}", unknown("split", split, &SPLITS));
    }
    let ds = svin_worlds::dataset_file::load_dataset(dataset)?;
    let demos = if split == "train" {
        &ds.train
    } else {
        &ds.test
    };
    let d = demos.get(demo).with_context(|| {
        format!(
            "{}: {split} demo {demo} does not exist ({} demos)",
            dataset.display(),
            demos.len()
        )
    })?;
    outputs::check_new_file(out, "--out", force)?;
    figures::render_expert_figure(out, &ds, d, &format!("{split} demo {demo}"))?;
    eprintln!("wrote {}", out.display());
    Ok(())
}
