//! svin-nn: the float model of Rover SVIN and its differentiable value iteration.
//!
//! - [`model`]: the float model (layers, VI settings) that training updates and export
//!   quantizes; [`float_model`] its JSON file;
//! - [`net`]: the reward network's forward and backward passes (gemm);
//! - [`vi`]: bounded soft/hard value iteration with its backward pass;
//! - [`float_plan`]: planning with a float model (the trainer's evaluations and the float
//!   baselines of the simulator); [`PlanOut`] what a planner gives back for scoring;
//! - [`simd`]: the AVX-512/AVX2/baseline dispatch of the hot loops.

pub mod float_model;
pub mod float_plan;
pub mod loss;
pub mod model;
pub mod net;
mod plan_out;
pub mod simd;
pub mod vi;

pub use float_model::{load_float_model, save_float_model};
pub use plan_out::PlanOut;
