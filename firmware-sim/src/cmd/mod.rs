//! The parity subcommands of the binary: `check` (host) and `qemu` (Cortex-M4F firmware).

pub mod check;
pub mod golden_source;
pub mod qemu;
