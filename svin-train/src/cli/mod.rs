//! One module per subcommand; each defines its clap `Args` and a `run`. Shared by
//! them (and by `svin-lab`): [`outputs`] (existing outputs need `--force`),
//! [`progress`] (a bar on a terminal, plain lines otherwise) and [`names`] (option
//! values read by name, the valid ones listed).

pub mod bench;
pub mod eval;
pub mod eval_model;
pub mod eval_svin;
pub mod export;
pub mod gen;
pub mod golden;
pub mod names;
pub mod outputs;
pub mod plan;
pub mod plan_global;
pub mod progress;
pub mod render;
pub mod train;
pub mod train_log;
