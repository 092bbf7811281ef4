//! svin-train: datasets, expert planners, differentiable SVIN/VIN training,
//! metrics, figures and quantized export for Rover SVIN.

pub mod augment;
pub mod batch_order;
pub mod bench;
pub mod cli;
pub mod data;
pub mod deployed;
pub mod figures;
pub mod float_plan;
pub mod global;
pub mod golden_gen;
pub mod io;
pub mod metrics;
pub mod model;
pub mod nn;
pub mod planner;
pub mod quant;
pub mod quant_bias;
pub mod reference;
pub mod regress;
pub mod schedule;
pub mod selection;
pub mod simd;
pub mod train;
pub mod vi;
pub mod wall_loss;
