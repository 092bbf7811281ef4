//! `svin-train plan`: value iteration on a reward map, or a reward net then
//! value iteration on a map; writes `value.npy` (float32 H x W) and
//! `policy.npy` (uint8 H x W greedy actions, DESIGN.md section 3 order)
//! into `--out`, plus `reward.npy` and `plan.png` (map, reward, value and
//! policy panels) when a model made the reward. `--global` is the global value
//! map of a whole world ([`super::plan_global`]). Every input is checked before
//! anything is written; an output file that already exists is refused unless
//! `--force`.

use super::outputs;
use super::plan_global::{self, GlobalArgs};
use anyhow::{bail, ensure, Context, Result};
use std::path::{Path, PathBuf};
use svin_core::model::MapChannel;
use svin_figures::{render_plan_figure, PlanFigure};
use svin_host::conventions::input_conventions;
use svin_host::global::WorldLayers;
use svin_nn::float_model::load_float_model;
use svin_nn::float_plan::{float_value_map, vi_params, Setup};
use svin_nn::model::FloatModel;
use svin_nn::net::Net;
use svin_nn::vi::{greedy_policy, value_iteration, ViParams, DEFAULT_STEP_WEIGHTS};
use svin_worlds::npy::{read_layers, read_map, write_map_f32, write_map_u8};

/// Options of `svin-train plan`.
#[derive(clap::Args, Debug)]
#[command(group = clap::ArgGroup::new("source").required(true).args(["reward", "model"]))]
#[command(after_help = "Global value map of a whole world (any size):\n  \
    svin-train gen terrain-world --size 4096 --seed 1 --out world.npy\n  \
    svin-train plan --global --model weights/terrain-svin.float.json --map world.npy \\\n    \
    --goal 3000,3500 --out out/global\n\
--map is C x H x W float32 in the model's map-channel order (terrain models: \
orbital image 0..1, then elevation) in physical units, with and without --global: \
the elevation layer is ABSOLUTE elevation in metres, made relative to the window \
mean and scaled by the model's input conventions inside (svin_host::conventions), \
as the training tiles. With --global writes global.svgl, value.npy, reward.npy and \
global.png into --out. A map larger than the model's tile is better planned with \
--global (or `svin-train route`): k updates reach only k cells from the goal.")]
pub struct Args {
    /// H x W reward map (.npy, float32 or float64).
    #[arg(long, conflicts_with_all = ["model", "map"])]
    pub reward: Option<PathBuf>,
    /// Float model file (model.json from `train`).
    #[arg(long, requires = "map")]
    pub model: Option<PathBuf>,
    /// Map layers for --model: C x H x W (or H x W for one layer) .npy, image
    /// 0..1 and elevation in absolute metres (see below).
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Global value map of the whole --map world toward --goal: the reward net
    /// per block (goal-free), then the exact gamma = 1 hard value by Dijkstra.
    #[arg(
        long,
        requires_all = ["model", "map"],
        conflicts_with_all = ["reward", "k", "gamma", "hard", "beta"]
    )]
    pub global: bool,
    /// --global: side of the reward-mosaic blocks (1..=the model grid side),
    /// each computed on the model-grid window centred on it [default: 32].
    #[arg(long, requires = "global")]
    pub block: Option<usize>,
    /// Goal cell as ROW,COL.
    #[arg(long, value_parser = parse_cell)]
    pub goal: (usize, usize),
    /// Value-iteration updates [--reward: required; --model: the model's].
    #[arg(long)]
    pub k: Option<usize>,
    /// Discount [--reward: required; --model: the model's].
    #[arg(long)]
    pub gamma: Option<f32>,
    /// Hard max instead of the soft update.
    #[arg(long)]
    pub hard: bool,
    /// Soft-update inverse temperature [default: 1, or the model's].
    #[arg(long)]
    pub beta: Option<f32>,
    /// Output folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Replace the files of an earlier plan in --out (without it, an existing output
    /// file is refused).
    #[arg(long)]
    pub force: bool,
    /// --global: no progress of the reward mosaic.
    #[arg(long)]
    pub quiet: bool,
}

/// Parses `ROW,COL`.
fn parse_cell(s: &str) -> Result<(usize, usize), String> {
    let (r, c) = s
        .split_once(',')
        .ok_or_else(|| format!("expected ROW,COL, got {s:?}"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<usize>()
            .map_err(|_| format!("expected ROW,COL with non-negative integers, got {s:?}"))
    };
    Ok((p(r)?, p(c)?))
}

/// A computed plan: VI settings, reward and value maps, and for `--model` the map
/// layers and their channels (for the figure).
struct Planned {
    p: ViParams,
    reward: Vec<f32>,
    value: Vec<f32>,
    model_input: Option<(Vec<f32>, Vec<MapChannel>)>,
}

/// Value iteration on `--reward` with settings all from the command line.
fn reward_source(args: &Args, path: &Path) -> Result<Planned> {
    let (h, w, r) = read_map(path)?;
    let Some(k) = args.k else {
        bail!("--k is required with --reward")
    };
    let Some(gamma) = args.gamma else {
        bail!("--gamma is required with --reward")
    };
    let p = ViParams {
        h,
        w,
        k,
        gamma,
        beta: args.beta.unwrap_or(1.0),
        l: DEFAULT_STEP_WEIGHTS,
        hard: args.hard,
    };
    ensure!(
        args.goal.0 < p.h && args.goal.1 < p.w,
        "goal ({}, {}) is outside the {}x{} map",
        args.goal.0,
        args.goal.1,
        p.h,
        p.w
    );
    p.validate()?;
    let value = value_iteration(&p, &r);
    Ok(Planned {
        p,
        reward: r,
        value,
        model_input: None,
    })
}

/// `--map`'s layers (physical units) as the model reads them, by its input
/// conventions: the image checked to be 0..1, the elevation relative to the map
/// mean and scaled (exactly as a window of the global mosaic).
fn model_input(
    m: &FloatModel,
    map: &Path,
    h: usize,
    w: usize,
    layers: Vec<f32>,
) -> Result<Vec<f32>> {
    let conv = input_conventions(m);
    if let Some(i) = conv.image_channel {
        let n = h * w;
        let img = layers.get(i * n..(i + 1) * n).unwrap_or(&[]);
        if let Some(v) = img.iter().find(|v| !(0.0..=1.0).contains(*v)) {
            bail!(
                "{}: layer {i} is the orbital image, reflectance 0..1, but holds {v}",
                map.display()
            );
        }
    }
    let world = WorldLayers::new(h, w, m.map_channels.clone(), layers)
        .with_context(|| format!("{}", map.display()))?;
    Ok(world.window(0, 0, h, w, m.units().elevation_unit_m))
}

/// The float planner on `--map` with the model's VI settings, overridden by the
/// command line.
fn model_source(args: &Args, mpath: &Path, map: &Path) -> Result<Planned> {
    let m = load_float_model(mpath)?;
    let (c, h, w, layers) = read_layers(map)?;
    ensure!(
        c == m.map_channels.len(),
        "{}: has {c} layers but model {} reads {} ({:?})",
        map.display(),
        mpath.display(),
        m.map_channels.len(),
        m.map_channels
    );
    ensure!(
        args.goal.0 < h && args.goal.1 < w,
        "goal ({}, {}) is outside the {h}x{w} map {}",
        args.goal.0,
        args.goal.1,
        map.display()
    );
    let layers = model_input(&m, map, h, w, layers)?;
    if h > m.grid_height || w > m.grid_width {
        eprintln!(
            "note: {}: the {h}x{w} map is larger than the model's {}x{} tile; k = {} updates \
             reach only that far from the goal: --global (or `svin-train route`) plans the whole map",
            map.display(),
            m.grid_height,
            m.grid_width,
            args.k.unwrap_or(m.iterations)
        );
    }
    let mut p = vi_params(&m, h, w);
    if let Some(k) = args.k {
        p.k = k;
    }
    if let Some(g) = args.gamma {
        p.gamma = g;
    }
    if let Some(b) = args.beta {
        p.beta = b;
    }
    if args.hard {
        p.hard = true;
    }
    p.validate()?;
    let net = Net::from_model(&m).with_context(|| format!("running {}", mpath.display()))?;
    let params = net.params_of(&m);
    let setup = Setup { net, vi: p };
    let plan = float_value_map(&setup, &params, &layers, args.goal);
    Ok(Planned {
        p: setup.vi,
        reward: plan.reward,
        value: plan.value,
        model_input: Some((layers, m.map_channels)),
    })
}

/// Runs `svin-train plan`.
pub fn run(args: Args) -> Result<()> {
    if args.global {
        let (Some(model), Some(map)) = (&args.model, &args.map) else {
            bail!("--global needs --model and --map");
        };
        return plan_global::run(&GlobalArgs {
            model: model.clone(),
            map: map.clone(),
            goal: args.goal,
            block: args.block,
            out: args.out.clone(),
            force: args.force,
            quiet: args.quiet,
        });
    }
    let planned = match (&args.reward, &args.model, &args.map) {
        (Some(path), _, _) => reward_source(&args, path)?,
        (None, Some(mpath), Some(map)) => model_source(&args, mpath, map)?,
        _ => bail!("clap requires --reward, or --model with --map"),
    };
    let Planned {
        p,
        reward: r,
        value: v,
        model_input,
    } = planned;
    ensure!(
        v.iter().all(|x| x.is_finite()),
        "value iteration overflowed (non-finite values); reduce the reward magnitude or k"
    );
    let mut files = vec!["value.npy", "policy.npy"];
    if model_input.is_some() {
        files.extend(["reward.npy", "plan.png"]);
    }
    outputs::check_new_in_dir(&args.out, &files, "--out", args.force)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating output folder {}", args.out.display()))?;
    let pol = greedy_policy(&p, &r, &v);
    write_map_f32(&args.out.join("value.npy"), p.h, p.w, &v)?;
    write_map_u8(&args.out.join("policy.npy"), p.h, p.w, &pol)?;
    if let Some((layers, channels)) = &model_input {
        write_map_f32(&args.out.join("reward.npy"), p.h, p.w, &r)?;
        let goal = (args.goal.0 as u16, args.goal.1 as u16);
        let fig = PlanFigure {
            title: format!("plan to ({}, {})", args.goal.0, args.goal.1),
            height: p.h,
            width: p.w,
            layers,
            channels,
            cost: None,
            reward: Some(&r),
            value: Some(&v),
            policy: Some(&pol),
            paths: Vec::new(),
            goal: Some(goal),
        };
        render_plan_figure(&args.out.join("plan.png"), &fig)?;
    }
    eprintln!(
        "planned {}x{} (k {}, gamma {}, {}); wrote {}",
        p.h,
        p.w,
        p.k,
        p.gamma,
        if p.hard { "hard" } else { "soft" },
        args.out.display()
    );
    Ok(())
}
