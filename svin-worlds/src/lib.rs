//! svin-worlds: the worlds Rover SVIN learns and plans on, and their datasets.
//!
//! - [`gridworld`] and [`terrain`]: seeded grid-world and Mars-like terrain generators;
//! - [`planner`]: the expert (Dijkstra on the hidden cost) whose paths are the demonstrations;
//! - [`Dataset`] and its file format ([`dataset_file`], `.svds`, whose compact value grids
//!   [`quantize`] rounds to), `.npy` maps ([`npy`]) and the VIN `.npz` interchange format
//!   ([`vin`]);
//! - [`fs`]: atomic file writes, so no command leaves a partial file behind.

mod dataset;
pub mod dataset_file;
pub mod fs;
pub mod gridworld;
pub mod npy;
pub mod planner;
pub mod quantize;
pub mod terrain;
pub mod test_sets;
pub mod units;
pub mod vin;

pub use dataset::*;
pub use dataset_file::{load_dataset, save_dataset};
