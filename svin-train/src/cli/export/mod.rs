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
//!
//! Export replaces nothing without `--force`: the model file, its card, its golden file
//! and the figures are checked before the work starts (the weights folder holds the
//! shipped models).

pub mod card;
pub mod card_bound;
mod card_metrics;
mod figure;
mod golden_check;

pub use card::{card_markdown, golden_table, Card, CardCase, CardMetrics, TrainingFacts};
pub use card_metrics::{deployed_metrics, held_out_sample};
pub use golden_check::check_golden_with_core;

use super::names;
use super::outputs;
use super::train_log::{BEST_LINE_FILE, BEST_MODEL_FILE, INIT_FILE};
use crate::checkpoint::Checkpoint;
use crate::quant;
use anyhow::{ensure, Context, Result};
use card::{arch, pct, SelectedStep};
use std::path::{Path, PathBuf};
use svin_golden as golden;
use svin_nn::float_model::load_float_model;
use svin_nn::model::FloatModel;
use svin_reference::golden_gen;
use svin_worlds::dataset_file::load_dataset;
use svin_worlds::fs::atomic_write_bytes;
use svin_worlds::Dataset;

/// Options of `svin-train export`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Example:\n  \
    svin-train export --model runs/grid-svin/best-model.json --dataset data/grid.svds \\\n    \
    --out out/gridworld-svin.svin\n\n\
Writes NAME.svin, NAME.json, NAME.md and golden/NAME.golden (and with --figures \
NAME-demo-0.png, NAME-demo-1.png); any of them that exists is refused unless --force, \
so that re-exporting a shipped model in weights/ is a deliberate act.")]
pub struct Args {
    /// The float model to quantize: `model.json` or `best-model.json` of a `train` run
    /// (the run folder's `checkpoint`, `best.json` and `init.json` fill the card's
    /// training facts).
    #[arg(long)]
    pub model: PathBuf,
    /// The dataset the model was trained on (`.svds`, or a VIN `.npz`): its held-out
    /// split gives the card's metrics and the golden cases, its training demos the bias
    /// correction.
    #[arg(long)]
    pub dataset: PathBuf,
    /// Output model file, `DIR/NAME.svin`; the card (`NAME.json`, `NAME.md`) and
    /// `golden/NAME.golden` go beside it.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing model file, card, golden file or figure of the same NAME.
    #[arg(long)]
    pub force: bool,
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
    /// How each output channel's int8 scale is chosen: `max-abs` (max |w| / 127, nothing
    /// clipped) or `mse` (the clip ratio, 60-100% of that, with the least squared weight
    /// error).
    #[arg(
        long,
        value_parser = names::parser::<quant::ScaleRule>(quant::ScaleRule::NAMES),
        default_value = "max-abs"
    )]
    pub scales: quant::ScaleRule,
    /// Correct each output channel's bias for the mean shift that int8 rounding causes,
    /// measured on this many training demonstrations (evenly spaced; their maps and
    /// goals); 0 = off.
    #[arg(long, default_value_t = 0)]
    pub bias_correction: usize,
    /// No progress of the held-out metrics.
    #[arg(long)]
    pub quiet: bool,
    /// Also draw paper-style plan figures (Fig. 1/6/7) of two held-out demos, from the
    /// deployed Q16.16 backend, into this folder (`NAME-demo-N.png`).
    #[arg(long)]
    pub figures: Option<PathBuf>,
}

/// Golden vectors from the reference for `bytes`, checked against svin-core before
/// anything is written: the file and its cases as the card lists them.
fn golden_vectors(name: &str, bytes: &[u8], data: &Dataset) -> Result<(Vec<u8>, Vec<CardCase>)> {
    let cases = golden_gen::select_cases(data)?;
    let golden_bytes = golden_gen::golden_file(name, bytes, &cases)?;
    check_golden_with_core(bytes, &golden_bytes)?;
    let golden_cases = card_cases(&golden_bytes)?;
    Ok((golden_bytes, golden_cases))
}

/// The golden cases of a golden file as the card lists them.
pub fn card_cases(golden_bytes: &[u8]) -> Result<Vec<CardCase>> {
    let gfile =
        golden::GoldenFile::parse(golden_bytes).map_err(|e| anyhow::anyhow!("golden file: {e}"))?;
    Ok(gfile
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
        .collect())
}

/// Training facts from `--checkpoint`, else the `checkpoint` beside `--model`, else the card
/// this export replaces (`NAME.json` beside `--out`: a re-export after an arithmetic-contract
/// change keeps the facts of a training run whose checkpoint is gone).
fn training_facts(args: &Args, data: &Dataset) -> Result<Option<TrainingFacts>> {
    let ck_path = args
        .checkpoint
        .clone()
        .or_else(|| Some(args.model.with_file_name("checkpoint")).filter(|p| p.exists()));
    let Some(p) = ck_path else {
        return previous_training_facts(&args.out.with_extension("json"));
    };
    let ck = Checkpoint::load(&p)?;
    let trained_on = ck.config.validation.carve(&data.train).0.len();
    Ok(Some(TrainingFacts {
        steps: ck.step,
        epochs: ck.step as f64 * ck.config.batch as f64 / trained_on.max(1) as f64,
        seed: ck.config.seed,
        lr: ck.config.lr,
        batch: ck.config.batch,
        wall_s: ck.wall_s,
        selected: selected_step(&args.model)?,
        warm_start: read_json_if_present(
            &args.model.with_file_name(INIT_FILE),
            "init.json of svin-train train --init",
        )?,
        qat: ck.config.qat,
        wall_weight: ck.config.wall_weight,
    }))
}

/// For a run's best model, the step and validation accuracy of the line saved beside it.
fn selected_step(model: &Path) -> Result<Option<SelectedStep>> {
    if model.file_name() != Some(BEST_MODEL_FILE.as_ref()) {
        return Ok(None);
    }
    read_json_if_present(
        &model.with_file_name(BEST_LINE_FILE),
        "best.json of svin-train train",
    )
}

/// `path` parsed as JSON, `None` when there is no such file; a file that does not parse is
/// an error naming it and `what` it should be.
fn read_json_if_present<T: serde::de::DeserializeOwned>(
    path: &Path,
    what: &str,
) -> Result<Option<T>> {
    if !path.exists() {
        return Ok(None);
    }
    let bytes = svin_worlds::fs::read_file(path)?;
    let v = serde_json::from_slice(&bytes)
        .with_context(|| format!("{}: not a {what}", path.display()))?;
    Ok(Some(v))
}

/// The `training` object of an existing card, if there is one.
fn previous_training_facts(card: &Path) -> Result<Option<TrainingFacts>> {
    #[derive(serde::Deserialize)]
    struct Previous {
        training: Option<TrainingFacts>,
    }
    let prev: Option<Previous> = read_json_if_present(card, "model card")?;
    Ok(prev.and_then(|p| p.training))
}

/// Everything of the card but its metrics, golden cases and training facts.
fn card_of(name: &str, args: &Args, m: &FloatModel, data: &Dataset, bytes: &[u8]) -> Card {
    Card {
        name: name.to_string(),
        file: format!("{name}.svin"),
        file_bytes: bytes.len(),
        model_crc: format!("{:#010x}", golden::file_crc(bytes)),
        dataset: args
            .dataset
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        dataset_generator: data.meta.generator.clone(),
        dataset_seed: data.meta.seed,
        dataset_maps: data.maps.len(),
        dataset_demos: (data.train.len(), data.test.len()),
        training: None,
        update: format!("{:?}", m.update),
        k: m.iterations,
        gamma: m.gamma,
        beta: m.beta,
        step_weights: m.step_weights,
        inputs: m.map_channels.iter().map(|c| format!("{c:?}")).collect(),
        units: m.units(),
        architecture: arch(m),
        weights: m.layers.iter().map(|l| l.weights.len()).sum(),
        scales: args.scales.name().to_string(),
        bias_correction_demos: args.bias_correction,
        contract_version: svin_core::CONTRACT_VERSION,
        worst_case: card_bound::worst_case(bytes).ok(),
        metrics: None,
        golden: Vec::new(),
    }
}

/// Draws the plan figures of two held-out demos into `fig_dir`.
fn write_figures(fig_dir: &Path, name: &str, data: &Dataset, bytes: &[u8]) -> Result<()> {
    std::fs::create_dir_all(fig_dir).with_context(|| format!("creating {}", fig_dir.display()))?;
    for (i, frac) in [0usize, 1].into_iter().enumerate() {
        let d = &data.test[data.test.len() * frac / 3];
        let out = fig_dir.join(format!("{name}-demo-{i}.png"));
        let title = format!("{name}: held-out demo, svin-core Q16.16 (reward, value, policy)");
        figure::plan_figure(&out, title, data, d, bytes)?;
        println!("wrote {}", out.display());
    }
    Ok(())
}

/// Refuses (unless `--force`) every output of `name` that exists: the model file, its card,
/// its golden file, and with `--figures` its figures.
fn check_outputs(args: &Args, name: &str) -> Result<()> {
    let dir = args.out.parent().unwrap_or(Path::new(".")).to_path_buf();
    outputs::check_new_file(&args.out, "--out", args.force)?;
    let card = [format!("{name}.json"), format!("{name}.md")];
    let golden = format!("golden/{name}.golden");
    let beside: Vec<&str> = card.iter().map(String::as_str).chain([&*golden]).collect();
    outputs::check_new_in_dir(&dir, &beside, "--out", args.force)?;
    if let Some(fig_dir) = &args.figures {
        let figs = [format!("{name}-demo-0.png"), format!("{name}-demo-1.png")];
        let figs: Vec<&str> = figs.iter().map(String::as_str).collect();
        outputs::check_new_in_dir(fig_dir, &figs, "--figures", args.force)?;
    }
    Ok(())
}

/// Writes the model file, its golden file and its card (JSON and Markdown).
fn write_outputs(out: &Path, card: &Card, bytes: &[u8], golden_bytes: &[u8]) -> Result<()> {
    let dir = out.parent().unwrap_or(Path::new(".")).to_path_buf();
    let name = &card.name;
    std::fs::create_dir_all(dir.join("golden"))
        .with_context(|| format!("creating {}", dir.join("golden").display()))?;
    atomic_write_bytes(out, bytes)?;
    atomic_write_bytes(
        &dir.join("golden").join(format!("{name}.golden")),
        golden_bytes,
    )?;
    let json = serde_json::to_vec_pretty(card).context("encoding card")?;
    atomic_write_bytes(&dir.join(format!("{name}.json")), &json)?;
    atomic_write_bytes(
        &dir.join(format!("{name}.md")),
        card_markdown(card).as_bytes(),
    )
}

/// The closing summary on stdout.
fn print_summary(out: &Path, card: &Card) {
    println!(
        "wrote {} ({} bytes), {}.json/.md, golden/{}.golden ({} cases, svin-core matches the reference on all)",
        out.display(),
        card.file_bytes,
        card.name,
        card.name,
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
}

/// The model file of `m`: int8 weights by `--scales`, biases corrected on
/// `--bias-correction` training demos.
fn quantize(args: &Args, m: &FloatModel, data: &Dataset) -> Result<Vec<u8>> {
    let mut layers = quant::quantize_layers(m, args.scales)?;
    if args.bias_correction > 0 {
        let (h, w) = (m.grid_height, m.grid_width);
        let demos = held_out_sample(&data.train, Some(args.bias_correction));
        let inputs: Vec<Vec<f32>> = demos
            .iter()
            .map(|d| {
                let mut x = Vec::new();
                let goal = (usize::from(d.goal.0), usize::from(d.goal.1));
                svin_nn::net::make_input(&data.maps[d.map].layers, h, w, Some(goal), &mut x);
                x
            })
            .collect();
        let shifts = crate::quant_bias::correct_biases(m, &mut layers, &inputs, (h, w))?;
        println!(
            "bias correction on {} training demos: largest shift per layer {shifts:?}",
            inputs.len()
        );
    }
    quant::encode_model(quant::model_config(m)?, &layers)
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
    check_outputs(&args, &name)?;
    let bytes = quantize(&args, &m, &data)
        .with_context(|| format!("quantizing {}", args.model.display()))?;
    let (golden_bytes, golden_cases) = golden_vectors(&name, &bytes, &data)?;
    let metrics = if args.no_metrics {
        None
    } else {
        let demos = held_out_sample(&data.test, args.max_test);
        Some(deployed_metrics(&m, &bytes, &data, &demos, args.quiet)?)
    };
    let card = Card {
        training: training_facts(&args, &data)?,
        metrics,
        golden: golden_cases,
        ..card_of(&name, &args, &m, &data, &bytes)
    };
    if let Some(fig_dir) = &args.figures {
        write_figures(fig_dir, &name, &data, &bytes)?;
    }
    write_outputs(&args.out, &card, &bytes, &golden_bytes)?;
    print_summary(&args.out, &card);
    Ok(())
}
