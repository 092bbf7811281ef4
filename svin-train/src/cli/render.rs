//! `svin-train render`: figures as PNG.

use anyhow::{bail, Context};
use std::path::{Path, PathBuf};
use svin_figures::{self as figures, Colormap};

/// Options of `svin-train render`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    what: What,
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
        /// Metric key: loss, accuracy, tie_aware_accuracy, rollout_success, cost_ratio, ...
        #[arg(long, default_value = "accuracy")]
        metric: String,
        /// Records of this split only.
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
            render_curves(&logs, &labels, &metric, &split, by_epoch, title, &out)?;
        }
        What::Dataset {
            dataset,
            index,
            out,
        } => {
            let ds = svin_worlds::dataset_file::load_dataset(&dataset)?;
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
            render_expert(&dataset, demo, &split, &out)?;
        }
        What::World { seed, size, out } => {
            if !(8..=4096).contains(&size) {
                bail!("--size must be in 8..=4096, got {size}");
            }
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

/// `render curves`: one metric of several training logs on one axes.
#[allow(clippy::too_many_arguments)]
fn render_curves(
    logs: &[PathBuf],
    labels: &[String],
    metric: &str,
    split: &str,
    by_epoch: bool,
    title: Option<String>,
    out: &Path,
) -> anyhow::Result<()> {
    let mut runs = Vec::new();
    for (log, label) in figures::labelled(logs, labels, "--log")? {
        runs.push((label, figures::read_metrics_log(log)?));
    }
    let title = title.unwrap_or_else(|| format!("{split} {metric}"));
    figures::render_curves(out, &runs, metric, split, by_epoch, &title)?;
    eprintln!("wrote {}", out.display());
    Ok(())
}

/// `render expert`: the expert's own plan figure of one demonstration.
fn render_expert(dataset: &Path, demo: usize, split: &str, out: &Path) -> anyhow::Result<()> {
    let ds = svin_worlds::dataset_file::load_dataset(dataset)?;
    let demos = match split {
        "train" => &ds.train,
        "test" => &ds.test,
        s => bail!("--split must be train or test, got {s:?}"),
    };
    let d = demos.get(demo).with_context(|| {
        format!(
            "{}: {split} demo {demo} does not exist ({} demos)",
            dataset.display(),
            demos.len()
        )
    })?;
    figures::render_expert_figure(out, &ds, d, &format!("{split} demo {demo}"))?;
    eprintln!("wrote {}", out.display());
    Ok(())
}
