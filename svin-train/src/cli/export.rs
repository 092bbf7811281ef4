//! `svin-train export`: quantizes a trained float model into `weights/NAME.svin`
//! and writes its model card (`NAME.json` + `NAME.md`) and golden vectors
//! (`golden/NAME.golden` beside it).
//!
//! The card holds the held-out metrics (accuracy, tie-aware accuracy, rollout
//! success, cost ratio) of the float model, of svin-core's f32 backend and of
//! its Q16.16 backend on the exported file, and for each backend the share of
//! cells (every cell of every held-out (map, goal) plan) whose greedy action
//! equals the float model's. Deployed-backend metrics come from svin-core
//! itself (what the rover runs); the golden vectors from the independent
//! reference, and export refuses to write them unless svin-core reproduces
//! every golden case bit for bit.

use crate::data::{Dataset, Demo};
use crate::deployed;
use crate::golden_gen;
use crate::io::{atomic_write_bytes, load_dataset};
use crate::metrics::{evaluate_float, evaluate_with, float_q_map, EvalResult, PlanOut};
use crate::model::FloatModel;
use crate::quant;
use crate::train::{load_float_model, Checkpoint, Setup};
use crate::vi::argmax9;
use anyhow::{ensure, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use svin_core::{Model, I16F16};
use svin_golden::{self as golden, Backend};

/// Options of `svin-train export`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Example:\n  \
    svin-train export --model runs/grid-svin/model.json --dataset data/grid.svds \\\n    \
    --out weights/gridworld-svin.svin")]
pub struct Args {
    /// Trained float model (`model.json` written by `svin-train train`).
    #[arg(long)]
    pub model: PathBuf,
    /// Dataset the model was trained on (its held-out split is evaluated).
    #[arg(long)]
    pub dataset: PathBuf,
    /// Output model file, `weights/NAME.svin`; the card and golden file go beside it.
    #[arg(long)]
    pub out: PathBuf,
    /// Training checkpoint for the card's training facts [default: `checkpoint` beside
    /// `--model`, if present].
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// Evaluate only N held-out demonstrations, evenly spaced over the split (every
    /// (len / N)-th, so all held-out maps are represented) [default: all].
    #[arg(long)]
    pub max_test: Option<usize>,
    /// Skip the held-out metrics (card lists golden cases only); for quick checks.
    #[arg(long)]
    pub no_metrics: bool,
    /// Also draw paper-style plan figures (Fig. 1/6/7) of two held-out demos, from the
    /// deployed Q16.16 backend, into this folder (`NAME-demo-N.png`).
    #[arg(long)]
    pub figures: Option<PathBuf>,
}

/// Draws the plan figure of the golden case `case` (deployed Q16.16 outputs from the
/// reference, which svin-core matches bit for bit) with the demonstrated path.
fn plan_figure(
    out: &Path,
    title: String,
    data: &Dataset,
    demo: &Demo,
    model_bytes: &[u8],
) -> Result<()> {
    use crate::figures::{render_plan_figure, PathKind, PlanFigure};
    let (h, w) = (data.meta.height, data.meta.width);
    let map = &data.maps[demo.map];
    let model = crate::reference::RefModel::from_bytes(model_bytes)?;
    let input = crate::reference::RefInput {
        height: h,
        width: w,
        maps: &map.layers,
        goal: (demo.goal.0 as usize, demo.goal.1 as usize),
        start: (demo.path[0].0 as usize, demo.path[0].1 as usize),
        max_rollout: h * w,
    };
    let o = crate::reference::run_q16(&model, &input)?;
    let to_f = |v: &[u32]| -> Vec<f32> {
        v.iter()
            .map(|&b| svin_core::arith::q16_to_f32(b as i32))
            .collect()
    };
    let (reward, value) = (to_f(&o.reward), to_f(&o.value));
    render_plan_figure(
        out,
        &PlanFigure {
            title,
            height: h,
            width: w,
            layers: &map.layers,
            channels: &data.meta.map_channels,
            cost: Some(&map.cost),
            reward: Some(&reward),
            value: Some(&value),
            policy: Some(&o.policy),
            paths: vec![
                (PathKind::Demonstrated, &demo.path),
                (PathKind::RolledOut, &o.path),
            ],
            goal: Some(demo.goal),
        },
    )
}

/// Training facts for the card, from the checkpoint.
#[derive(Serialize, Debug, Clone)]
pub struct TrainingFacts {
    /// Optimizer steps.
    pub steps: u64,
    /// Epochs (steps * batch / training demos).
    pub epochs: f64,
    /// Seed of initialization and batch order.
    pub seed: u64,
    /// Adam learning rate.
    pub lr: f32,
    /// Batch size.
    pub batch: usize,
    /// Wall-clock training seconds.
    pub wall_s: f64,
}

/// Held-out metrics of one planner.
#[derive(Serialize, Debug, Clone)]
pub struct CardMetrics {
    /// Demonstrations.
    pub n: usize,
    /// Labelled states.
    pub states: usize,
    /// Mean cross-entropy (float model only; deployed backends report none).
    pub loss: Option<f64>,
    /// Paper accuracy.
    pub accuracy: f64,
    /// Tie-aware accuracy.
    pub tie_aware_accuracy: f64,
    /// Rollout success.
    pub rollout_success: f64,
    /// Cost ratio (None when no rollout succeeds).
    pub cost_ratio: Option<f64>,
    /// Share of cells whose greedy action equals the float model's (deployed backends).
    pub agreement_with_float: Option<f64>,
    /// Total Q16.16 saturations over all held-out plans (Q16.16 only).
    pub saturations: Option<u64>,
}

impl CardMetrics {
    fn from_eval(e: &EvalResult, with_loss: bool) -> Self {
        CardMetrics {
            n: e.n,
            states: e.states,
            loss: with_loss.then_some(e.loss),
            accuracy: e.accuracy,
            tie_aware_accuracy: e.tie_aware_accuracy,
            rollout_success: e.rollout_success,
            cost_ratio: e.cost_ratio.is_finite().then_some(e.cost_ratio),
            agreement_with_float: None,
            saturations: None,
        }
    }
}

/// One golden case in the card.
#[derive(Serialize, Debug, Clone)]
pub struct CardCase {
    /// Label.
    pub name: String,
    /// Backend.
    pub backend: &'static str,
    /// Grid.
    pub grid: (u16, u16),
    /// Goal.
    pub goal: (u16, u16),
    /// Start.
    pub start: (u16, u16),
    /// Rollout outcome.
    pub outcome: String,
    /// Path length (cells).
    pub path_len: usize,
    /// Q16.16 saturations.
    pub saturations: u32,
    /// FNV-1a 64 digest of the outputs.
    pub digest: String,
}

/// The model card (`weights/NAME.json`).
#[derive(Serialize, Debug, Clone)]
pub struct Card {
    /// Model name (file stem).
    pub name: String,
    /// Model file.
    pub file: String,
    /// Model file size (bytes).
    pub file_bytes: usize,
    /// CRC-32 trailer of the model file.
    pub model_crc: String,
    /// Dataset file name.
    pub dataset: String,
    /// Dataset generator description.
    pub dataset_generator: String,
    /// Dataset seed.
    pub dataset_seed: u64,
    /// Maps in the dataset.
    pub dataset_maps: usize,
    /// Training / held-out demonstrations.
    pub dataset_demos: (usize, usize),
    /// Training facts (None when no checkpoint was found).
    pub training: Option<TrainingFacts>,
    /// Update rule.
    pub update: String,
    /// Value-iteration updates.
    pub k: usize,
    /// Discount.
    pub gamma: f32,
    /// Inverse temperature.
    pub beta: f32,
    /// l_a.
    pub step_weights: [f32; 9],
    /// Map input layers.
    pub inputs: Vec<String>,
    /// Layers as `convKxK(in->out)+act`.
    pub architecture: Vec<String>,
    /// int8 weights in the file.
    pub weights: usize,
    /// Held-out metrics: float model, f32 backend, Q16.16 backend.
    pub metrics: Option<HashMap<String, CardMetrics>>,
    /// Golden cases.
    pub golden: Vec<CardCase>,
}

fn crafted_q(policy: &[u8], h: usize, w: usize) -> Vec<f32> {
    // A Q map whose argmax (lowest index on ties) is exactly `policy`: greedy 0, other
    // valid actions -1, invalid -inf. Lets the float metric code score a deployed policy.
    let mut q = vec![f32::NEG_INFINITY; h * w * 9];
    for r in 0..h {
        for c in 0..w {
            let s = r * w + c;
            for a in 0..9 {
                if crate::reference::target(h, w, r, c, a).is_some() {
                    q[s * 9 + a] = if a == usize::from(policy[s]) {
                        0.0
                    } else {
                        -1.0
                    };
                }
            }
        }
    }
    q
}

struct DemoPolicies {
    float: Vec<u8>,
    f32: Vec<u8>,
    q16: Vec<u8>,
    q16_sats: u32,
}

fn key(d: &Demo) -> (usize, (u16, u16)) {
    (d.map, d.goal)
}

/// Computes the card's metrics for the float model and both deployed backends.
pub fn deployed_metrics(
    m: &FloatModel,
    model_bytes: &[u8],
    data: &Dataset,
    demos: &[Demo],
) -> Result<HashMap<String, CardMetrics>> {
    let (h, w) = (data.meta.height, data.meta.width);
    let core = Model::parse(model_bytes).map_err(|e| anyhow::anyhow!("exported model: {e}"))?;
    let setup = Setup::from_model(m, h, w)?;
    let params = setup.net.params_of(m);
    // One plan per distinct (map, goal).
    let mut uniq: Vec<(usize, (u16, u16))> = demos.iter().map(key).collect();
    uniq.sort();
    uniq.dedup();
    let pb = ProgressBar::new(uniq.len() as u64);
    pb.set_style(
        ProgressStyle::with_template(
            "export: planning held-out maps {bar:40.cyan/blue} {pos}/{len} [ETA {eta}]",
        )
        .expect("valid template"),
    );
    let plans: Vec<DemoPolicies> = uniq
        .par_iter()
        .map_init(
            || {
                (
                    deployed::workspace::<f32>(),
                    deployed::workspace::<I16F16>(),
                )
            },
            |(wf, wq), &(mi, g)| -> Result<DemoPolicies> {
                let map = &data.maps[mi];
                let goal = (g.0 as usize, g.1 as usize);
                let q = float_q_map(&setup, &params, map, goal);
                let float = q.chunks_exact(9).map(|x| argmax9(x) as u8).collect();
                let (f32p, _) = deployed::core_policy(wf, &core, h, w, &map.layers, goal)?;
                let (q16p, sats) = deployed::core_policy(wq, &core, h, w, &map.layers, goal)?;
                pb.inc(1);
                Ok(DemoPolicies {
                    float,
                    f32: f32p,
                    q16: q16p,
                    q16_sats: sats,
                })
            },
        )
        .collect::<Result<_>>()?;
    pb.finish_and_clear();
    let index: HashMap<(usize, (u16, u16)), usize> =
        uniq.iter().enumerate().map(|(i, &k)| (k, i)).collect();
    let map_index = |map: &crate::data::Map| -> usize {
        // Maps are compared by address: evaluate_with hands back references into data.maps.
        (map as *const _ as usize - data.maps.as_ptr() as usize)
            / std::mem::size_of::<crate::data::Map>()
    };
    let mut out = HashMap::new();
    out.insert(
        "float".to_string(),
        CardMetrics::from_eval(&evaluate_float(m, data, demos)?, true),
    );
    for (name, pick) in [("f32", 0usize), ("q16", 1)] {
        let e = evaluate_with(data, demos, |map, goal| {
            let k = (map_index(map), (goal.0 as u16, goal.1 as u16));
            let p = &plans[*index.get(&k).context("plan cache miss")?];
            let dep = if pick == 0 { &p.f32 } else { &p.q16 };
            Ok(PlanOut {
                q: crafted_q(dep, h, w),
                policy: dep.clone(),
            })
        })?;
        let mut cm = CardMetrics::from_eval(&e, false);
        let (mut same, mut cells) = (0usize, 0usize);
        for d in demos {
            let p = &plans[index[&key(d)]];
            let dep = if pick == 0 { &p.f32 } else { &p.q16 };
            same += p.float.iter().zip(dep).filter(|(a, b)| a == b).count();
            cells += h * w;
        }
        cm.agreement_with_float = Some(same as f64 / cells.max(1) as f64);
        if pick == 1 {
            cm.saturations = Some(
                demos
                    .iter()
                    .map(|d| u64::from(plans[index[&key(d)]].q16_sats))
                    .sum(),
            );
        }
        out.insert(name.to_string(), cm);
    }
    Ok(out)
}

/// Checks svin-core (both backends) against every case of a golden file, bit for bit.
pub fn check_golden_with_core(model_bytes: &[u8], golden_bytes: &[u8]) -> Result<()> {
    let file =
        golden::GoldenFile::parse(golden_bytes).map_err(|e| anyhow::anyhow!("golden file: {e}"))?;
    let model = Model::parse(model_bytes).map_err(|e| anyhow::anyhow!("model: {e}"))?;
    let mut wf = deployed::workspace::<f32>();
    let mut wq = deployed::workspace::<I16F16>();
    for (i, case) in file.cases.iter().enumerate() {
        let maps: Vec<f32> = (0..case.maps.len() / 4)
            .map(|j| case.map_value(j))
            .collect();
        let (h, w) = (usize::from(case.height), usize::from(case.width));
        let goal = (usize::from(case.goal.0), usize::from(case.goal.1));
        let start = (usize::from(case.start.0), usize::from(case.start.1));
        let mr = usize::from(case.max_rollout);
        let out = match case.backend {
            Backend::F32 => deployed::run_core(&mut wf, &model, h, w, &maps, goal, start, mr),
            Backend::Q16 => deployed::run_core(&mut wq, &model, h, w, &maps, goal, start, mr),
        }
        .with_context(|| format!("case {i} ({})", case.name))?;
        golden::compare(case, &out).map_err(|m| {
            anyhow::anyhow!(
                "svin-core differs from the reference: {}",
                golden::CaseMismatch {
                    model: file.model,
                    case: i,
                    case_name: case.name,
                    mismatch: m
                }
            )
        })?;
    }
    Ok(())
}

fn arch(m: &FloatModel) -> Vec<String> {
    m.layers
        .iter()
        .map(|l| {
            format!(
                "conv{k}x{k}({}->{}){}",
                l.in_channels,
                l.out_channels,
                match l.activation {
                    svin_core::model::Activation::Relu => "+ReLU",
                    svin_core::model::Activation::Identity => "",
                },
                k = l.kernel
            )
        })
        .collect()
}

fn pct(x: f64) -> String {
    format!("{:.2}%", 100.0 * x)
}

/// The card as Markdown.
pub fn card_markdown(c: &Card) -> String {
    let mut s = format!("# Model card: {}\n\n", c.name);
    s += &format!(
        "- File: `{}` ({} bytes, CRC-32 {}), {} int8 weights\n",
        c.file, c.file_bytes, c.model_crc, c.weights
    );
    s += &format!(
        "- Architecture: {} ; inputs {:?} + goal layer\n",
        c.architecture.join(", "),
        c.inputs
    );
    s += &format!(
        "- Planning: {} update, k = {}, gamma = {}, beta = {}\n",
        c.update, c.k, c.gamma, c.beta
    );
    s += &format!(
        "- Dataset: `{}` (seed {}, {} maps, {} train / {} held-out demos; {})\n",
        c.dataset,
        c.dataset_seed,
        c.dataset_maps,
        c.dataset_demos.0,
        c.dataset_demos.1,
        c.dataset_generator
    );
    if let Some(t) = &c.training {
        s += &format!(
            "- Training: {} steps ({:.2} epochs), batch {}, Adam lr {}, seed {}, {:.0} s wall\n",
            t.steps, t.epochs, t.batch, t.lr, t.seed, t.wall_s
        );
    }
    if let Some(m) = &c.metrics {
        s += "\n## Held-out metrics\n\n| planner | accuracy | tie-aware acc. | rollout success | cost ratio | greedy = float | Q16 saturations |\n|---|---|---|---|---|---|---|\n";
        for k in ["float", "f32", "q16"] {
            if let Some(x) = m.get(k) {
                s += &format!(
                    "| {} | {} | {} | {} | {} | {} | {} |\n",
                    match k {
                        "float" => "float model (trainer)",
                        "f32" => "svin-core f32",
                        _ => "svin-core Q16.16",
                    },
                    pct(x.accuracy),
                    pct(x.tie_aware_accuracy),
                    pct(x.rollout_success),
                    x.cost_ratio.map_or("-".into(), |v| format!("{v:.4}")),
                    x.agreement_with_float.map_or("-".into(), pct),
                    x.saturations.map_or("-".into(), |v| v.to_string()),
                );
            }
        }
        if let Some(f) = m.get("float") {
            s += &format!(
                "\n{} held-out demonstrations, {} labelled states.\n",
                f.n, f.states
            );
        }
    }
    s += "\n## Golden cases (`golden/";
    s += &c.name;
    s += ".golden`)\n\n| case | backend | grid | goal | start | outcome | path | saturations | digest |\n|---|---|---|---|---|---|---|---|---|\n";
    for g in &c.golden {
        s += &format!(
            "| {} | {} | {}x{} | {:?} | {:?} | {} | {} | {} | `{}` |\n",
            g.name,
            g.backend,
            g.grid.0,
            g.grid.1,
            g.goal,
            g.start,
            g.outcome,
            g.path_len,
            g.saturations,
            g.digest
        );
    }
    s
}

/// Every `(len / n)`-th demonstration (all of them when `n` is `None` or >= len).
pub fn held_out_sample(test: &[Demo], n: Option<usize>) -> Vec<Demo> {
    match n {
        Some(n) if n > 0 && n < test.len() => {
            (0..n).map(|i| test[i * test.len() / n].clone()).collect()
        }
        _ => test.to_vec(),
    }
}

/// Runs `svin-train export`.
pub fn run(args: Args) -> Result<()> {
    let m = load_float_model(&args.model)?;
    let data = load_dataset(&args.dataset)?;
    ensure!(
        m.map_channels == data.meta.map_channels
            && (m.grid_height, m.grid_width) == (data.meta.height, data.meta.width),
        "{}: model inputs/grid do not match dataset {}",
        args.model.display(),
        args.dataset.display()
    );
    let name = args
        .out
        .file_stem()
        .and_then(|s| s.to_str())
        .with_context(|| format!("{}: not a file name", args.out.display()))?
        .to_string();
    let dir = args.out.parent().unwrap_or(Path::new(".")).to_path_buf();
    let bytes =
        quant::quantize(&m).with_context(|| format!("quantizing {}", args.model.display()))?;

    // Golden vectors from the reference, checked against svin-core before anything is written.
    let cases = golden_gen::select_cases(&data)?;
    let golden_bytes = golden_gen::golden_file(&name, &bytes, &cases)?;
    check_golden_with_core(&bytes, &golden_bytes)?;
    let gfile = golden::GoldenFile::parse(&golden_bytes)
        .map_err(|e| anyhow::anyhow!("golden file: {e}"))?;
    let golden_cases: Vec<CardCase> = gfile
        .cases
        .iter()
        .map(|c| CardCase {
            name: c.name.to_string(),
            backend: c.backend.name(),
            grid: (c.height, c.width),
            goal: c.goal,
            start: c.start,
            outcome: format!("{:?}", c.outcome),
            path_len: c.path_len(),
            saturations: c.saturations,
            digest: format!("{:016x}", c.digest),
        })
        .collect();

    let metrics = if args.no_metrics {
        None
    } else {
        let demos = held_out_sample(&data.test, args.max_test);
        Some(deployed_metrics(&m, &bytes, &data, &demos)?)
    };

    let ck_path = args
        .checkpoint
        .clone()
        .or_else(|| Some(args.model.with_file_name("checkpoint")).filter(|p| p.exists()));
    let training = match ck_path {
        Some(p) => {
            let ck = Checkpoint::load(&p)?;
            Some(TrainingFacts {
                steps: ck.step,
                epochs: ck.step as f64 * ck.config.batch as f64 / data.train.len().max(1) as f64,
                seed: ck.config.seed,
                lr: ck.config.lr,
                batch: ck.config.batch,
                wall_s: ck.wall_s,
            })
        }
        None => None,
    };
    let card = Card {
        name: name.clone(),
        file: format!("{name}.svin"),
        file_bytes: bytes.len(),
        model_crc: format!("{:#010x}", golden::file_crc(&bytes)),
        dataset: args
            .dataset
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        dataset_generator: data.meta.generator.clone(),
        dataset_seed: data.meta.seed,
        dataset_maps: data.maps.len(),
        dataset_demos: (data.train.len(), data.test.len()),
        training,
        update: format!("{:?}", m.update),
        k: m.iterations,
        gamma: m.gamma,
        beta: m.beta,
        step_weights: m.step_weights,
        inputs: m.map_channels.iter().map(|c| format!("{c:?}")).collect(),
        architecture: arch(&m),
        weights: m.layers.iter().map(|l| l.weights.len()).sum(),
        metrics,
        golden: golden_cases,
    };
    if let Some(fig_dir) = &args.figures {
        std::fs::create_dir_all(fig_dir)
            .with_context(|| format!("creating {}", fig_dir.display()))?;
        for (i, frac) in [0usize, 1].into_iter().enumerate() {
            let d = &data.test[data.test.len() * frac / 3];
            let out = fig_dir.join(format!("{name}-demo-{i}.png"));
            let title = format!("{name}: held-out demo, svin-core Q16.16 (reward, value, policy)");
            plan_figure(&out, title, &data, d, &bytes)?;
            println!("wrote {}", out.display());
        }
    }
    std::fs::create_dir_all(dir.join("golden"))
        .with_context(|| format!("creating {}", dir.join("golden").display()))?;
    atomic_write_bytes(&args.out, &bytes)?;
    atomic_write_bytes(
        &dir.join("golden").join(format!("{name}.golden")),
        &golden_bytes,
    )?;
    let json = serde_json::to_vec_pretty(&card).context("encoding card")?;
    atomic_write_bytes(&dir.join(format!("{name}.json")), &json)?;
    atomic_write_bytes(
        &dir.join(format!("{name}.md")),
        card_markdown(&card).as_bytes(),
    )?;
    println!(
        "wrote {} ({} bytes), {}.json/.md, golden/{}.golden ({} cases, svin-core matches the reference on all)",
        args.out.display(),
        bytes.len(),
        name,
        name,
        card.golden.len()
    );
    if let Some(mt) = &card.metrics {
        for k in ["float", "f32", "q16"] {
            let x = &mt[k];
            println!(
                "  {k:>5}: accuracy {} tie-aware {} rollout {} cost ratio {} agreement {}",
                pct(x.accuracy),
                pct(x.tie_aware_accuracy),
                pct(x.rollout_success),
                x.cost_ratio.map_or("-".into(), |v| format!("{v:.4}")),
                x.agreement_with_float.map_or("-".into(), pct)
            );
        }
    }
    Ok(())
}
