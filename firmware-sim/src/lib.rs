//! Host side of Rover SVIN's firmware-sim: the closed replanning simulator ([`sim`]), the
//! Cortex-M4F parity run under QEMU ([`parity`]) and the real-time app's report ([`rt`]).
//! The binary (`src/main.rs`) dispatches to them and to the host golden check
//! (`svin_golden::host`).

pub mod parity;
pub mod rt;
pub mod sim;
