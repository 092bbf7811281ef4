//! svin-train: training of Rover SVIN's reward networks from demonstrations, their
//! metrics, the quantizer and the export of `.svin` model files with their cards and
//! golden vectors, and the `svin-train` command line.

pub mod adam;
pub mod batch_order;
pub mod bench;
pub mod checkpoint;
pub mod cli;

pub mod quant;
pub mod quant_bias;
pub mod schedule;
pub mod selection;
pub mod train;
pub mod wall_loss;
