//! Code shared by the root parity tests and `firmware-sim` (which includes
//! this folder with `#[path]`): golden-file checks on the host and the
//! self-made fixture.
pub mod fixture;
pub mod host;
pub mod qemu;
