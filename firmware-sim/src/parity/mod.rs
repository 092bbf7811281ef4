//! Cross-target parity: the Cortex-M4F firmware under QEMU against this host's svin-core run
//! of the same golden files (`firmware-sim qemu`, `tests/parity_qemu.rs`). The host check
//! itself is `svin_golden::host`.

pub mod bound_table;
pub mod doc_figures;
pub mod measure;
pub mod qemu;
pub mod report;
pub mod slices;
