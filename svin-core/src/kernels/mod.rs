//! Hot kernels of the planner, each a set of free functions over slices and arrays, beside
//! the literal reference they must match bit for bit.

pub(crate) mod conv;
pub(crate) mod vi_arith;
#[cfg(feature = "fixed")]
pub(crate) mod vi_div;
pub(crate) mod vi_fast;
pub(crate) mod vi_ops;
pub(crate) mod vi_reference;
pub(crate) mod vi_rows;
#[cfg(all(test, feature = "fixed"))]
mod vi_tests;
