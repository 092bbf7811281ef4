//! One module per subcommand; each defines its clap `Args` and a `run`. Shared by
//! them (and by `svin-lab`): [`outputs`] (existing outputs need `--force`) and
//! [`names`] (option values read by name, the valid ones listed); progress is
//! [`svin_host::progress`], which the simulator shares.

pub mod bench;
pub mod eval;
pub mod eval_model;
pub mod eval_svin;
pub mod export;
pub mod gen;
pub mod gen_drives;
pub mod gen_world_tif;
pub mod golden;
pub mod names;
pub mod outputs;
pub mod plan;
pub mod plan_global;
pub mod render;
pub mod render_routes;
pub mod route;
pub mod route_input;
pub mod route_output;
pub mod train;
pub mod train_log;
pub mod upgrade;
