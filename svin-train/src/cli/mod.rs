//! One module per subcommand; each defines its clap `Args` and a `run`.

use std::path::PathBuf;

pub mod bench;
pub mod eval;
pub mod eval_model;
pub mod eval_svin;
pub mod export;
pub mod gen;
pub mod golden;
pub mod plan;
pub mod plan_global;
pub mod render;
pub mod train;
pub mod train_log;

/// `--model` and `--dataset` of the commands that measure a model on a dataset (`eval`,
/// `export`).
#[derive(clap::Args, Debug)]
pub struct ModelOnDataset {
    /// Model file: float model JSON (`model.json` from `svin-train train`); `eval` also
    /// takes an exported `.svin`.
    #[arg(long)]
    pub model: PathBuf,
    /// Dataset file (ours, or a VIN `.npz`); for `export`, the one the model was trained
    /// on (its held-out split is evaluated).
    #[arg(long)]
    pub dataset: PathBuf,
}
