//! The workspace types of the shipped model families: svin-core's generic
//! `Workspace<S, H, W, LINES>` at the grid sizes and line-buffer heights the shipped models
//! need. These are the product's deployed configurations: the C API's `SvinWorkspaceKind`
//! names them, and Rust flight software (the Cortex-M4F firmware) links them directly.

use svin_core::{Workspace, I16F16};

/// Line rows of the shipped grid-world net conv1x1(2->16), conv1x1(16->1): 1*2 + 1*16.
pub const GRID_WORLD_LINES: usize = 18;
/// Line rows of the largest shipped terrain net conv5x5(3->16), conv3x3(16->16),
/// conv3x3(16->8), conv1x1(8->1): 5*3 + 3*16 + 3*16 + 1*8.
pub const TERRAIN_LINES: usize = 119;

/// Grid world 32x32, f32.
pub type GridWorldF32 = Workspace<f32, 32, 32, GRID_WORLD_LINES>;
/// Grid world 32x32, Q16.16.
pub type GridWorldQ16 = Workspace<I16F16, 32, 32, GRID_WORLD_LINES>;
/// Terrain 64x64, f32.
pub type TerrainF32 = Workspace<f32, 64, 64, TERRAIN_LINES>;
/// Terrain 64x64, Q16.16: the flight configuration (pinned at <= 128 KiB by a test).
pub type TerrainQ16 = Workspace<I16F16, 64, 64, TERRAIN_LINES>;
