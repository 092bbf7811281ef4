//! svin-host: Rover SVIN's planner on the host.
//!
//! - [`deployed`]: the one std-side adapter of svin-core, the deployed planner, that the
//!   evaluator, the exporter, the parity tests and the simulator all plan through;
//! - [`conventions`]: what a model's input channels mean in physical units;
//! - [`global`]: the ground-side global value map of a whole orbital world and its
//!   `.svgl` file;
//! - [`m4f`]: the worst case of a plan on the Cortex-M4F, the per-trip costs fitted under
//!   QEMU and the bounds they give;
//! - [`route`]: a route from a start to a goal on a terrain model under a slope limit;
//! - [`progress`]: progress of the long host commands, a bar on a terminal and plain
//!   lines otherwise;
//! - [`threads`]: the worker pool of a command's `--threads`.

pub mod conventions;
pub mod deployed;
pub mod global;
pub mod m4f;
pub mod progress;
pub mod route;
pub mod threads;
