//! svin-core: the onboard Soft Value Iteration Network planner.
#![no_std]
#![forbid(unsafe_code)]

pub mod golden;
pub mod model;

/// Most value-iteration updates a model may ask for.
pub const MAX_ITERATIONS: u16 = 1024;

/// Action offsets (d_row, d_col) in DESIGN.md section 3 order:
/// stay, N, NE, E, SE, S, SW, W, NW.
pub const ACTIONS: [(i8, i8); 9] = [
    (0, 0),
    (-1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
    (1, 0),
    (1, -1),
    (0, -1),
    (-1, -1),
];
