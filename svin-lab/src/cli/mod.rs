//! One module per subcommand of `svin-lab`; each defines its clap `Args` and a `run`.

pub mod augment;
pub mod ceiling;
pub mod ceiling_mix;
pub mod ceiling_regress;
pub mod drives_ceiling;
pub mod drives_ceiling_report;
pub mod failures;
pub mod frontier;
pub mod inspect;
pub mod stats;
