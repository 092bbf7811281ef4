//! One module per subcommand; each defines its clap `Args` and a `run`.

pub mod bench;
pub mod ceiling;
pub mod eval;
pub mod eval_svin;
pub mod export;
pub mod gen;
pub mod golden;
pub mod plan;
pub mod plan_global;
pub mod render;
pub mod train;
pub mod train_log;
