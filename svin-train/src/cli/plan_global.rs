//! `svin-train plan --global`: the global value map of a whole world toward a
//! goal. Writes `global.svgl` ([`GlobalMap`]), `value.npy`, `reward.npy`
//! (float32 H x W) and `global.png` into `--out`, all atomically and only
//! after everything is computed, so bad input leaves no files behind. Existing
//! outputs are refused (unless `--force`) before the long reward mosaic starts.

use super::outputs;
use anyhow::{ensure, Context, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;
use svin_core::model::MapChannel;
use svin_figures::{render_global_figure, GlobalFigure};
use svin_host::global::{
    block_count, cost_floor, global_value, reward_mosaic, GlobalMap, WorldLayers, DEFAULT_BLOCK,
};
use svin_host::progress::Progress;
use svin_nn::float_model::load_float_model_with_crc;
use svin_nn::model::FloatModel;
use svin_worlds::npy::{read_layers, write_map_f32};

/// The world file, checked against the model and the goal (errors name it).
fn load_world(path: &Path, m: &FloatModel, goal: (usize, usize)) -> Result<WorldLayers> {
    let (c, h, w, data) = read_layers(path)?;
    ensure!(
        c == m.map_channels.len(),
        "{}: has {c} layers but the model reads {} ({:?}, elevation in absolute metres)",
        path.display(),
        m.map_channels.len(),
        m.map_channels
    );
    ensure!(
        goal.0 < h && goal.1 < w,
        "{}: goal ({}, {}) is outside the {h}x{w} world",
        path.display(),
        goal.0,
        goal.1
    );
    WorldLayers::new(h, w, m.map_channels.clone(), data)
        .with_context(|| format!("{}", path.display()))
}

/// The options of `plan --global` (`svin-train plan` checks their combination).
#[derive(Debug, Clone)]
pub struct GlobalArgs {
    /// Float model file.
    pub model: PathBuf,
    /// The world: C x H x W layers, elevation in absolute metres.
    pub map: PathBuf,
    /// Goal cell (row, col).
    pub goal: (usize, usize),
    /// Side of the reward-mosaic blocks [default: `DEFAULT_BLOCK`].
    pub block: Option<usize>,
    /// Output folder.
    pub out: PathBuf,
    /// Replace existing outputs.
    pub force: bool,
    /// No progress.
    pub quiet: bool,
}

/// The files written into `--out`.
const OUTPUT_FILES: [&str; 4] = ["global.svgl", "value.npy", "reward.npy", "global.png"];

/// Share of cells with R >= 0, and min, median and max of R.
fn reward_stats(r: &[f32]) -> (f64, f32, f32, f32) {
    let nonneg = r.iter().filter(|&&v| v >= 0.0).count() as f64 / r.len() as f64;
    let mut s = r.to_vec();
    let mid = s.len() / 2;
    let (_, med, _) = s.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    let med = *med;
    let (lo, hi) = r
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    (nonneg, lo, med, hi)
}

/// Writes the four outputs into `out`.
fn write_outputs(
    out: &Path,
    world: &WorldLayers,
    map: &GlobalMap,
    reward: &[f32],
    title: String,
) -> Result<()> {
    let (h, w) = (world.height, world.width);
    std::fs::create_dir_all(out)
        .with_context(|| format!("creating output folder {}", out.display()))?;
    map.save(&out.join("global.svgl"))?;
    write_map_f32(&out.join("value.npy"), h, w, &map.values)?;
    write_map_f32(&out.join("reward.npy"), h, w, reward)?;
    let n = h * w;
    let image = world
        .channels
        .iter()
        .position(|&c| c == MapChannel::OrbitalImage)
        .map(|i| &world.data[i * n..(i + 1) * n]);
    let fig = GlobalFigure {
        title,
        height: h,
        width: w,
        image,
        reward,
        value: &map.values,
        goal: (map.goal.0 as usize, map.goal.1 as usize),
    };
    render_global_figure(&out.join("global.png"), &fig)
}

/// Runs `svin-train plan --global`.
pub fn run(args: &GlobalArgs) -> Result<()> {
    let t0 = Instant::now();
    let (mpath, wpath) = (&args.model, &args.map);
    let (m, model_crc) = load_float_model_with_crc(mpath)?;
    let world = load_world(wpath, &m, args.goal)?;
    let (h, w) = (world.height, world.width);
    let block = args.block.unwrap_or(DEFAULT_BLOCK);
    let side = m.grid_height.min(m.grid_width);
    ensure!(
        (1..=side).contains(&block),
        "--block {block} must be in 1..={side} (the grid side of model {})",
        mpath.display()
    );
    outputs::check_new_in_dir(&args.out, &OUTPUT_FILES, "--out", args.force)?;
    let pb = Progress::new(
        "plan --global: reward-mosaic block",
        block_count(h, w, block) as u64,
        args.quiet,
    );
    let reward = reward_mosaic(&m, &world, block, &|| pb.inc(1))
        .with_context(|| format!("running {}", mpath.display()))?;
    pb.finish();
    let t_mosaic = t0.elapsed().as_secs_f64();
    let values = global_value(&reward, h, w, args.goal, &m.step_weights);
    let map = GlobalMap::new((h, w), args.goal, block, model_crc, values)
        .map_err(|e| anyhow::anyhow!("global value map: {e}"))?;
    let (nonneg, lo, med, hi) = reward_stats(&reward);
    let title = format!(
        "global value map {h}x{w} to ({}, {}), block {block}",
        args.goal.0, args.goal.1
    );
    write_outputs(&args.out, &world, &map, &reward, title)?;
    eprintln!(
        "global {h}x{w} to ({}, {}): R >= 0 on {:.2}% of cells, R min {lo:.4} median {med:.4} \
         max {hi:.4}, cost floor {:.3e}; mosaic {t_mosaic:.1} s, total {:.1} s; wrote {}",
        args.goal.0,
        args.goal.1,
        100.0 * nonneg,
        cost_floor(&reward),
        t0.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn global_reward_stats() {
        let (nn, lo, med, hi) = reward_stats(&[-3.0, 0.0, -1.0, 2.0, -2.0]);
        assert_eq!((nn, lo, med, hi), (0.4, -3.0, -1.0, 2.0));
    }
}
