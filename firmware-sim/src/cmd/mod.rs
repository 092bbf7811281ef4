//! The parity subcommands of the binary: `check` (host), `qemu` (Cortex-M4F firmware) and
//! `rt` (the real-time app on the Cortex-M4F).

pub mod check;
pub mod golden_source;
pub mod qemu;
pub mod rt;
