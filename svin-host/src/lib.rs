//! svin-host: Rover SVIN's planner on the host.
//!
//! - [`deployed`]: the one std-side adapter of svin-core, the deployed planner, that the
//!   evaluator, the exporter, the parity tests and the simulator all plan through;
//! - [`global`]: the ground-side global value map of a whole orbital world and its
//!   `.svgl` file;
//! - [`progress`]: progress of the long host commands, a bar on a terminal and plain
//!   lines otherwise.

pub mod deployed;
pub mod global;
pub mod progress;
